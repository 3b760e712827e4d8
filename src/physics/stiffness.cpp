// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/physics/stiffness.hpp"

#include "dustgrow/core/constants.hpp"
#include "dustgrow/core/error.hpp"

#include <algorithm>
#include <cmath>

namespace dustgrow {

double reference_speed_cm_s(double projectile_speed_cm_s) {
    return std::max(1.0, projectile_speed_cm_s);
}

StiffnessAndStep stiffness_and_step(const PhysicsParameters& p, double r_min_cm, double r_max_cm,
                                    double reference_speed) {
    require_positive("r_min_cm", r_min_cm);
    require_positive("r_max_cm", r_max_cm);
    require_positive("reference_speed_cm_s", reference_speed);
    const double volume_factor = 4.0 / 3.0 * constants::pi * p.density_g_cm3; // (4/3)πρ
    StiffnessAndStep s;
    s.k_in_dyn_cm = p.stiffness_const * volume_factor / (p.max_overlap * p.max_overlap) * r_max_cm *
                    reference_speed * reference_speed;
    s.k_out_dyn_cm = p.k_out_over_k_in * s.k_in_dyn_cm;
    const double elastic_max = s.k_in_dyn_cm * p.max_overlap * r_min_cm;
    const double vdw_max = vdw_force_dyn(r_max_cm, r_min_cm, p.h_min_cm, p.hamaker_erg, p.h_min_cm);
    s.k_eff_dyn_cm = std::max(elastic_max, vdw_max) / (p.max_overlap * r_min_cm);
    const double smallest_mass = volume_factor * r_min_cm * r_min_cm * r_min_cm;
    s.dt_s = p.dt_factor * std::sqrt(smallest_mass / s.k_eff_dyn_cm);
    return s;
}

std::uint64_t steps_within_bound(const std::string& what, double time_s, double dt_s,
                                 std::uint64_t max_steps) {
    const double steps = std::ceil(time_s / dt_s);
    if (!(steps <= static_cast<double>(max_steps))) {
        throw InputError("max_steps", std::to_string(max_steps),
                         ">= " + format_exact(steps) + " (" + what + " would take up to " +
                             format_exact(steps) + " steps, " + format_exact(time_s) +
                             " s at dt = " + format_exact(dt_s) +
                             " s, which cannot finish in reasonable time: check the physics "
                             "options, or raise --max-steps to run it anyway)");
    }
    return static_cast<std::uint64_t>(steps);
}

PairCoefficients pair_coefficients(const PhysicsParameters& p, const StiffnessAndStep& springs) {
    PairCoefficients c;
    c.hamaker_erg = p.hamaker_erg;
    c.h_min_cm = p.h_min_cm;
    c.mu_slide = p.mu_slide;
    c.mu_roll = p.mu_roll;
    c.k_in_dyn_cm = springs.k_in_dyn_cm;
    c.k_out_dyn_cm = springs.k_out_dyn_cm;
    c.vdw_cutoff_radii = p.vdw_cutoff_radii;
    c.hysteresis = p.hysteresis;
    c.friction = p.friction;
    c.time_step_s = springs.dt_s; // a System sets its own (halved) step
    return c;
}

} // namespace dustgrow
