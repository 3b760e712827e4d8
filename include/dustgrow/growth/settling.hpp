// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The early end rule of a collision's settle window (accuracy.md, a fast-path
/// knob; off in the paper profile): the window may close before
/// settle_time_s once the projectile has been in contact for at least
/// min_contact_time_s, the contact graph has not changed for stable_time_s,
/// and the internal kinetic energy (after removing the aggregate's rigid
/// translation and rotation) is below settle_energy_fraction of one contact's
/// binding energy |U_vdW(h_min)| between the smallest monomers. The fixed
/// window stays the upper bound. The final relaxation uses the same limits
/// (without the projectile condition), sampled every 1024 steps, with its
/// state in GrowthState so that it resumes exactly.

#include "dustgrow/dem/force_loop.hpp"
#include "dustgrow/dem/particles.hpp"
#include "dustgrow/physics/parameters.hpp"

#include <cstdint>
#include <optional>

namespace dustgrow {

/// Σ ½ m v² + Σ ½ I ω² minus the energy of the rigid motion with the same
/// momentum and angular momentum (about the centre of mass, spins included):
/// ½ M V² + ½ Lᵀ J⁻¹ L with J the inertia tensor of the spheres. Zero for a
/// rigidly moving aggregate; never negative (clamped at round-off).
double internal_kinetic_energy_erg(const ParticleState& particles);

/// A hash of the contact graph (the sorted pair list).
std::uint64_t contact_graph_signature(const ContactList& contacts);

/// One contact's binding energy |U_vdW(h_min)| between two monomers of
/// radius r_min: the scale of the rule's energy limit (× settle_energy_fraction)
/// and of the failure watch's energy-jump tolerance.
double contact_binding_energy_erg(const PhysicsParameters& physics, double r_min_cm);

class SettleRule {
public:
    /// `r_min_cm`: the smallest radius (sets the binding energy); `dt_s`: the step.
    SettleRule(const PhysicsParameters& physics, double r_min_cm, double dt_s);

    bool enabled() const { return enabled_; }
    double binding_energy_erg() const { return binding_energy_erg_; }

    /// Call after every step with the contacts of that step. True when the
    /// collision may end now. `projectile` is the index whose contact counts.
    bool settled(std::uint64_t step, const ParticleState& particles, const ContactList& contacts,
                 std::uint32_t projectile);

private:
    bool enabled_ = false;
    double energy_limit_erg_ = 0.0;
    double binding_energy_erg_ = 0.0;
    std::uint64_t min_contact_steps_ = 0;
    std::uint64_t stable_steps_ = 0;
    std::optional<std::uint64_t> contact_since_;
    std::uint64_t graph_since_ = 0;
    std::uint64_t graph_signature_ = 0;
    bool have_graph_ = false;
};

} // namespace dustgrow
