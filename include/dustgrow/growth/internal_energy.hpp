// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The internal kinetic energy of a set of spheres (settling.hpp's
/// internal_kinetic_energy_erg), written once for the host and the device:
/// the early end rule evaluates it on a ParticleState (SettleRule) and on a
/// system of the batched engine (batch_events.hpp), with the same operations
/// in the same order.

#include "dustgrow/core/host_device.hpp"
#include "dustgrow/core/vec3.hpp"

#include <cmath>
#include <cstddef>

namespace dustgrow {

/// One sphere as the energy needs it.
struct SphereMotion {
    double mass_g;
    double inertia_g_cm2;
    Vec3 position_cm;
    Vec3 velocity_cm_s;
    Vec3 spin_rad_s;
};

/// x = J⁻¹ b for a 3×3 matrix (adjugate over determinant); zero when J is
/// singular (a single sphere has no rigid rotation to remove beyond its spin).
DUSTGROW_HD inline Vec3 solve_3x3(const double j[3][3], const Vec3& b) {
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
    if (!(std::fabs(det) > 0.0)) {
        return {};
    }
    return {(a00 * b.x + a01 * b.y + a02 * b.z) / det, (a10 * b.x + a11 * b.y + a12 * b.z) / det,
            (a20 * b.x + a21 * b.y + a22 * b.z) / det};
}

/// Σ ½ m v² + Σ ½ I ω² minus the energy of the rigid motion with the same
/// momentum and angular momentum (about the centre of mass, spins included):
/// ½ M V² + ½ Lᵀ J⁻¹ L with J the inertia tensor of the spheres. Zero for a
/// rigidly moving set; never negative (clamped at round-off). `sphere(i)`
/// gives sphere i of n as a SphereMotion.
template <class Spheres>
DUSTGROW_HD double internal_kinetic_energy(std::size_t n, const Spheres& sphere) {
    double mass = 0.0;
    Vec3 momentum;
    Vec3 centre;
    double total = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const SphereMotion s = sphere(i);
        const double m = s.mass_g;
        mass += m;
        momentum = momentum + m * s.velocity_cm_s;
        centre = centre + m * s.position_cm;
        total += 0.5 * m * dot(s.velocity_cm_s, s.velocity_cm_s) +
                 0.5 * s.inertia_g_cm2 * dot(s.spin_rad_s, s.spin_rad_s);
    }
    if (!(mass > 0.0)) {
        return 0.0;
    }
    const Vec3 v_cm = (1.0 / mass) * momentum;
    centre = (1.0 / mass) * centre;
    Vec3 angular;
    double j[3][3] = {};
    for (std::size_t i = 0; i < n; ++i) {
        const SphereMotion s = sphere(i);
        const double m = s.mass_g;
        const Vec3 r = s.position_cm - centre;
        angular = angular + m * cross(r, s.velocity_cm_s - v_cm) + s.inertia_g_cm2 * s.spin_rad_s;
        const double rr = dot(r, r);
        const double own = s.inertia_g_cm2;
        const double c[3] = {r.x, r.y, r.z};
        for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) {
                j[a][b] += m * ((a == b ? rr : 0.0) - c[a] * c[b]) + (a == b ? own : 0.0);
            }
        }
    }
    const double rigid = 0.5 * mass * dot(v_cm, v_cm) + 0.5 * dot(angular, solve_3x3(j, angular));
    const double internal = total - rigid;
    return internal > 0.0 ? internal : 0.0;
}

} // namespace dustgrow
