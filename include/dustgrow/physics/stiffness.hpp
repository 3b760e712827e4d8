// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "dustgrow/physics/pair_kernel.hpp"
#include "dustgrow/physics/parameters.hpp"

#include <cstdint>
#include <string>

namespace dustgrow {

/// Spring constants and time step of one collision (physics.md §4).
struct StiffnessAndStep {
    double k_in_dyn_cm = 0.0;  ///< k_C (4/3)πρ/ω_max² · r_max · v_ref²
    double k_out_dyn_cm = 0.0; ///< c · k_in
    double k_eff_dyn_cm = 0.0; ///< max(F_el,max, F_v,max) / (ω_max r_min)
    double dt_s = 0.0;         ///< f_dt √((4/3)πρ r_min³ / k_eff)
};

/// v_ref = max(1 cm/s, v_proj) (§4).
double reference_speed_cm_s(double projectile_speed_cm_s);

/// §4 for a particle set whose extreme radii are r_min and r_max. [fix] The
/// caller passes the extremes of the aggregate *including* the new projectile.
/// Throws InputError for non-positive radii or reference speed.
StiffnessAndStep stiffness_and_step(const PhysicsParameters& physics, double r_min_cm,
                                    double r_max_cm, double reference_speed_cm_s);

/// The default bound on the steps of one run (a collision, the relaxation, a
/// two-body collision): what would take longer is refused before it starts.
/// The stability cases of accuracy.md take at most ~3e8 steps.
inline constexpr std::uint64_t default_max_steps = 10000000000ULL;

/// The steps a run of `time_s` takes at `dt_s` (rounded up), or throws
/// InputError("max_steps", ...) when they exceed `max_steps`, naming `what`
/// and the numbers.
std::uint64_t steps_within_bound(const std::string& what, double time_s, double dt_s,
                                 std::uint64_t max_steps);

/// The pair-kernel coefficients of a run with these physics and springs.
PairCoefficients pair_coefficients(const PhysicsParameters& physics,
                                   const StiffnessAndStep& springs);

} // namespace dustgrow
