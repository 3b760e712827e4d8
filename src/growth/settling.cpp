// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/growth/settling.hpp"

#include "dustgrow/core/vec3.hpp"
#include "dustgrow/growth/graph_signature.hpp"
#include "dustgrow/growth/internal_energy.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <algorithm>
#include <cmath>

namespace dustgrow {

double internal_kinetic_energy_erg(const ParticleState& p) {
    return internal_kinetic_energy(p.size(), [&p](std::size_t i) {
        return SphereMotion{p.mass_g[i], p.inertia_g_cm2[i], p.position(i), p.velocity(i),
                            p.spin(i)};
    });
}

std::uint64_t contact_graph_signature(const ContactList& contacts) {
    std::uint64_t signature = graph_signature_start(contacts.size());
    for (const Contact& c : contacts) {
        signature = graph_signature_add(signature, c.a, c.b);
    }
    return signature;
}

double contact_binding_energy_erg(const PhysicsParameters& physics, double r_min_cm) {
    return std::abs(vdw_potential_erg(r_min_cm, r_min_cm, physics.h_min_cm, physics.hamaker_erg,
                                      physics.h_min_cm));
}

SettleRule::SettleRule(const PhysicsParameters& physics, double r_min_cm, double dt_s)
    : enabled_(physics.settle_energy_fraction > 0.0) {
    binding_energy_erg_ = contact_binding_energy_erg(physics, r_min_cm);
    energy_limit_erg_ = physics.settle_energy_fraction * binding_energy_erg_;
    min_contact_steps_ = static_cast<std::uint64_t>(std::ceil(physics.min_contact_time_s / dt_s));
    stable_steps_ = static_cast<std::uint64_t>(std::ceil(physics.stable_time_s / dt_s));
}

bool SettleRule::settled(std::uint64_t step, const ParticleState& particles,
                         const ContactList& contacts, std::uint32_t projectile) {
    if (!enabled_) {
        return false;
    }
    const std::uint64_t signature = contact_graph_signature(contacts);
    bool projectile_touches = false;
    for (const Contact& c : contacts) {
        projectile_touches = projectile_touches || c.a == projectile || c.b == projectile;
    }
    if (!have_graph_ || signature != graph_signature_) {
        graph_signature_ = signature;
        graph_since_ = step;
        have_graph_ = true;
    }
    if (!projectile_touches) {
        contact_since_.reset();
        return false;
    }
    if (!contact_since_) {
        contact_since_ = step;
    }
    if (step - *contact_since_ < min_contact_steps_ || step - graph_since_ < stable_steps_) {
        return false;
    }
    // The energy test costs O(N): only every 64 steps.
    if (step % 64 != 0) {
        return false;
    }
    return internal_kinetic_energy_erg(particles) < energy_limit_erg_;
}

} // namespace dustgrow
