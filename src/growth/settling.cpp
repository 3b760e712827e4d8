// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/growth/settling.hpp"

#include "dustgrow/core/vec3.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <algorithm>
#include <cmath>

namespace dustgrow {

namespace {

/// x = J⁻¹ b for a 3×3 matrix (adjugate over determinant); zero when J is
/// singular (a single sphere has no rigid rotation to remove beyond its spin).
Vec3 solve(const double j[3][3], const Vec3& b) {
    const double a00 = j[1][1] * j[2][2] - j[1][2] * j[2][1];
    const double a01 = j[0][2] * j[2][1] - j[0][1] * j[2][2];
    const double a02 = j[0][1] * j[1][2] - j[0][2] * j[1][1];
    const double a10 = j[1][2] * j[2][0] - j[1][0] * j[2][2];
    const double a11 = j[0][0] * j[2][2] - j[0][2] * j[2][0];
    const double a12 = j[0][2] * j[1][0] - j[0][0] * j[1][2];
    const double a20 = j[1][0] * j[2][1] - j[1][1] * j[2][0];
    const double a21 = j[0][1] * j[2][0] - j[0][0] * j[2][1];
    const double a22 = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    const double det = j[0][0] * a00 + j[0][1] * a10 + j[0][2] * a20;
    if (!(std::abs(det) > 0.0)) {
        return {};
    }
    return {(a00 * b.x + a01 * b.y + a02 * b.z) / det, (a10 * b.x + a11 * b.y + a12 * b.z) / det,
            (a20 * b.x + a21 * b.y + a22 * b.z) / det};
}

} // namespace

double internal_kinetic_energy_erg(const ParticleState& p) {
    const std::size_t n = p.size();
    double mass = 0.0;
    Vec3 momentum;
    Vec3 centre;
    double total = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double m = p.mass_g[i];
        mass += m;
        momentum = momentum + m * p.velocity(i);
        centre = centre + m * p.position(i);
        total += 0.5 * m * dot(p.velocity(i), p.velocity(i)) +
                 0.5 * p.inertia_g_cm2[i] * dot(p.spin(i), p.spin(i));
    }
    if (!(mass > 0.0)) {
        return 0.0;
    }
    const Vec3 v_cm = (1.0 / mass) * momentum;
    centre = (1.0 / mass) * centre;
    Vec3 angular;
    double j[3][3] = {};
    for (std::size_t i = 0; i < n; ++i) {
        const double m = p.mass_g[i];
        const Vec3 r = p.position(i) - centre;
        angular = angular + m * cross(r, p.velocity(i) - v_cm) + p.inertia_g_cm2[i] * p.spin(i);
        const double rr = dot(r, r);
        const double own = p.inertia_g_cm2[i];
        const double c[3] = {r.x, r.y, r.z};
        for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) {
                j[a][b] += m * ((a == b ? rr : 0.0) - c[a] * c[b]) + (a == b ? own : 0.0);
            }
        }
    }
    const double rigid = 0.5 * mass * dot(v_cm, v_cm) + 0.5 * dot(angular, solve(j, angular));
    return std::max(0.0, total - rigid);
}

std::uint64_t contact_graph_signature(const ContactList& contacts) {
    std::uint64_t signature = 0xcbf29ce484222325ULL ^ contacts.size();
    for (const Contact& c : contacts) {
        signature =
            (signature ^ ((static_cast<std::uint64_t>(c.a) << 32) | c.b)) * 0x100000001b3ULL;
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
