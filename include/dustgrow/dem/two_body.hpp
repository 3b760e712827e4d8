// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "dustgrow/dem/system.hpp"
#include "dustgrow/physics/parameters.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include <cstdint>
#include <optional>
#include <string>

namespace dustgrow {

/// A collision of two monomers (the experiment behind `dustgrow collide`).
/// Monomer 1 starts on the −x side moving +x, monomer 2 on the +x side,
/// offset by the impact parameter along +y; total momentum zero.
struct TwoBodySetup {
    PhysicsParameters physics;
    double radius_1_cm = 1.0e-5;
    double radius_2_cm = 1.0e-5;
    double speed_cm_s = 1.0;          ///< relative speed
    double impact_parameter_cm = 0.0; ///< 0 = head-on
    double gap_cm = 1.0e-6;           ///< initial surface gap
    std::optional<double> time_s;     ///< simulated time; unset: the default stop rule
    int threads = 1;
    /// A run that could take more steps is refused before it starts.
    std::uint64_t max_steps = default_max_steps;
};

/// Default stop rule: end when the monomers have separated for good, or this
/// long after first contact.
inline constexpr double default_time_after_contact_s = 5.0e-4;
/// Without --time-s, a collision that has not touched after this much
/// simulated time is reported as an error (nothing would bring it together).
inline constexpr double approach_time_limit_s = 1.0e-2;

enum class TwoBodyOutcome { stuck, separated };

struct TwoBodyResult {
    double dt_s = 0.0;
    std::uint64_t steps = 0;
    double k_in_dyn_cm = 0.0;
    double k_out_dyn_cm = 0.0;
    TwoBodyOutcome outcome = TwoBodyOutcome::stuck;
    bool touched = false;
    /// Outgoing over incoming relative normal speed, measured just outside
    /// contact; empty when stuck (or when the monomers never touched).
    std::optional<double> restitution;
    double final_overlap_cm = 0.0; ///< r1 + r2 − d at the end (negative: a gap)
    double max_overlap_cm = 0.0;
    double energy_initial_erg = 0.0;
    double energy_final_erg = 0.0;
    /// |E_final − E_initial| / (initial kinetic energy), or / |E_initial| when
    /// the monomers start at rest.
    double energy_drift_rel = 0.0;
    /// |v_2 − v_1| at the end (not part of the CLI output).
    double final_relative_speed_cm_s = 0.0;
};

/// The two monomers of a setup, placed and moving, with the springs and time
/// step of physics.md §4 (v_ref = max(1 cm/s, speed)); forces not yet evaluated.
struct TwoBodyScene {
    System system;
    StiffnessAndStep springs;
};

const char* to_string(TwoBodyOutcome outcome);

/// Throws InputError naming the first value outside its allowed range.
void validate(const TwoBodySetup& setup);

/// Validates the setup and builds its scene.
TwoBodyScene make_two_body_scene(const TwoBodySetup& setup);

/// Runs the collision. Throws InputError for bad input and NumericalError when
/// the integration fails (a NaN, or an overlap above 0.5 r_min).
TwoBodyResult run_two_body(const TwoBodySetup& setup);

} // namespace dustgrow
