// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The rigid approach (a fast-path knob, accuracy.md; off in the paper
/// profile). Until the projectile comes within `rigid_approach_radii` × the
/// larger radius (surface gap) of some target monomer, the target is moved as
/// one rigid body (its centre of mass and its rotation, under the
/// projectile's pull and the torque of that pull) and the projectile in the
/// target's van der Waals far field: one pass over the target's monomers per
/// step instead of one over its pairs, and a step set by that far field —
///   Δt = η min(h / v_rel, √(h / a_rel), 1 / |Ω|),  η = 0.02,
/// with h the smallest surface gap, v_rel and a_rel bounds on the relative
/// speed and acceleration of the projectile and any target monomer, Ω the
/// target's angular velocity — never smaller than the contact step. The
/// integrator is velocity Verlet for the translations, with the rotation
/// advanced by the exact rotation through Ω Δt (Ω = I(t)⁻¹ L, the inertia
/// tensor I(t) carried with the body). Then the full system takes over.
///
/// What the target's monomers did relative to the rigid motion (their
/// vibrations and spins, and the internal forces between them) is frozen for
/// the approach, carried with the body and handed back unchanged: that, and
/// the far step's discretization, is the knob's error, measured by the paired
/// single collisions (tools/paired-collisions). Total momentum and angular
/// momentum are kept by construction (the projectile's pull and its reaction
/// are opposite). The energy rule (physics.md §6.3) watches the full system
/// only: its running minimum starts when the full system starts. With the
/// short approach (approach_tolerance) as well, the short approach first
/// moves the start along the line and the rigid approach integrates from
/// there.

#include "dustgrow/dem/particles.hpp"
#include "dustgrow/physics/parameters.hpp"

#include <cstdint>
#include <functional>

namespace dustgrow {

/// η of the far-field step.
inline constexpr double rigid_approach_step_fraction = 0.02;

enum class RigidApproachEnd {
    switched, ///< the projectile came within the switch gap: the full system takes over
    missed,   ///< it receded past the miss distance, or the time limit passed
    stopped,  ///< a stop was requested (the particles are then unchanged)
};

struct RigidApproachLimits {
    double switch_radii = 0.0;     ///< physics.rigid_approach_radii (> 0)
    double min_step_s = 0.0;       ///< the contact step: the far step is never smaller
    double miss_distance_cm = 0.0; ///< from the target's centre of mass
    double time_limit_s = 0.0;     ///< a projectile still approaching by then has missed
};

struct RigidApproach {
    RigidApproachEnd end = RigidApproachEnd::switched;
    std::uint64_t steps = 0; ///< far-field steps
    double time_s = 0.0;     ///< simulated time they covered
};

/// Integrates the approach of the last particle (the projectile) to the
/// others (the target) as above. On `switched` and `missed` the particles
/// hold the state reached (positions, velocities, spins; forces untouched);
/// on `stopped` they are unchanged. `stop_requested` is polled every 1024
/// steps. Deterministic: one serial pass in index order.
RigidApproach rigid_approach(ParticleState& particles, const PhysicsParameters& physics,
                             const RigidApproachLimits& limits,
                             const std::function<bool()>& stop_requested);

} // namespace dustgrow
