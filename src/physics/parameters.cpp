// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/physics/parameters.hpp"

#include "dustgrow/core/constants.hpp"
#include "dustgrow/core/error.hpp"

#include <cmath>
#include <string>

namespace dustgrow {

double sphere_mass_g(double radius_cm, double density_g_cm3) {
    return 4.0 / 3.0 * constants::pi * density_g_cm3 * radius_cm * radius_cm * radius_cm;
}

void require_positive(std::string_view name, double value) {
    if (!(value > 0.0) || !std::isfinite(value)) {
        throw InputError(std::string(name), format_exact(value), "(0, inf)");
    }
}

void require_non_negative(std::string_view name, double value) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
        throw InputError(std::string(name), format_exact(value), "[0, inf)");
    }
}

void validate(const PhysicsParameters& p) {
    require_positive("density_g_cm3", p.density_g_cm3);
    require_positive("radius_cm", p.radius_cm);
    require_non_negative("lognormal_sigma", p.lognormal_sigma);
    require_non_negative("hamaker_erg", p.hamaker_erg);
    require_positive("h_min_cm", p.h_min_cm);
    require_non_negative("mu_slide", p.mu_slide);
    require_non_negative("mu_roll", p.mu_roll);
    if (!(p.k_out_over_k_in > 0.0 && p.k_out_over_k_in <= 1.0)) {
        throw InputError("k_out_over_k_in", format_exact(p.k_out_over_k_in), "(0, 1]");
    }
    require_positive("stiffness_const", p.stiffness_const);
    if (!(p.max_overlap > 0.0 && p.max_overlap < 0.5)) {
        throw InputError("max_overlap", format_exact(p.max_overlap), "(0, 0.5)");
    }
    require_positive("dt_factor", p.dt_factor);
    require_positive("settle_time_s", p.settle_time_s);
    require_positive("relax_time_s", p.relax_time_s);
    require_non_negative("settle_energy_fraction", p.settle_energy_fraction);
    require_positive("min_contact_time_s", p.min_contact_time_s);
    require_positive("stable_time_s", p.stable_time_s);
}

} // namespace dustgrow
