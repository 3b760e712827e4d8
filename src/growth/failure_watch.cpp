// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/growth/failure_watch.hpp"

#include "dustgrow/core/error.hpp"
#include "dustgrow/growth/settling.hpp"

#include <algorithm>
#include <cmath>

namespace dustgrow {

double energy_tolerance_erg(double binding_tolerance_erg, double term_magnitude_erg,
                            double rounding_work_erg) {
    // 64 units in the last place of the sum of the magnitudes E_low adds up,
    // and what the integration's rounding can have created.
    constexpr double rounding = 64.0 * 0x1p-52;
    return std::max(binding_tolerance_erg, rounding * term_magnitude_erg + rounding_work_erg);
}

FailureWatch::FailureWatch(const System& system, const PhysicsParameters& physics,
                           std::optional<EnergyWatch> resume)
    : r_min_(system.particles().radius_range().first)
    , binding_tolerance_erg_(1e-3 * contact_binding_energy_erg(physics, r_min_)) {
    if (resume) {
        energy_ = *resume;
    } else {
        const double start = system.energy().lower_bound();
        energy_.start_erg = start;
        energy_.minimum_erg = start;
        energy_.last_erg = start;
    }
}

std::string FailureWatch::check(const System& system) {
    const ParticleState& p = system.particles();
    energy_.rounding_work_erg += system.rounding_work_erg();
    for (const Contact& c : system.contacts()) {
        const double overlap = p.radius_cm[c.a] + p.radius_cm[c.b] - c.distance_cm;
        if (!(overlap <= 0.5 * r_min_)) {
            return "overlap " + format_exact(overlap) + " cm of monomers " + std::to_string(c.a) +
                   " and " + std::to_string(c.b) +
                   " exceeds 0.5 r_min = " + format_exact(0.5 * r_min_) + " cm";
        }
    }
    if (system.steps() % finite_every == 0 && !system.all_finite()) {
        return "a position, velocity or spin is not finite";
    }
    if (system.steps() % energy_window == 0) {
        return check_energy(system);
    }
    return {};
}

FailureWatch::FailureWatch(double r_min_cm, const PhysicsParameters& physics, double start_erg)
    : r_min_(r_min_cm)
    , binding_tolerance_erg_(1e-3 * contact_binding_energy_erg(physics, r_min_)) {
    energy_.start_erg = start_erg;
    energy_.minimum_erg = start_erg;
    energy_.last_erg = start_erg;
}

FailureWatch::FailureWatch(double r_min_cm, const PhysicsParameters& physics,
                           const EnergyWatch& resume)
    : r_min_(r_min_cm)
    , binding_tolerance_erg_(1e-3 * contact_binding_energy_erg(physics, r_min_))
    , energy_(resume) {}

std::string FailureWatch::check_energy(const System& system) {
    return check_energy(system.energy());
}

std::string FailureWatch::check_energy(const EnergyBreakdown& breakdown) {
    const double energy = breakdown.lower_bound();
    if (!std::isfinite(energy)) {
        return "the energy is not finite";
    }
    const double rise = energy - energy_.minimum_erg;
    energy_.largest_rise_erg = std::max(energy_.largest_rise_erg, rise);
    energy_.largest_window_rise_erg =
        std::max(energy_.largest_window_rise_erg, energy - energy_.last_erg);
    energy_.last_erg = energy;
    const double tolerance = energy_tolerance_erg(
        binding_tolerance_erg_, breakdown.lower_bound_magnitude(),
        std::max(0.0, energy_.rounding_work_erg - energy_.rounding_work_at_minimum_erg));
    // Without cohesion (A = 0) the rule has no energy scale and is off.
    if (binding_tolerance_erg_ > 0.0 && rise > tolerance) {
        return "E_low rose " + format_exact(rise) + " erg above its running minimum " +
               format_exact(energy_.minimum_erg) + " erg (E_low can only fall; tolerance " +
               format_exact(tolerance) + " erg)";
    }
    if (energy < energy_.minimum_erg) {
        energy_.minimum_erg = energy;
        energy_.rounding_work_at_minimum_erg = energy_.rounding_work_erg;
    }
    return {};
}

} // namespace dustgrow
