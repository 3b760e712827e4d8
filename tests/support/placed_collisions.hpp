// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// Placed collisions for the batched engine's tests and tools/gpu-check:
// small random targets and a projectile just short of touching them, with
// the CPU path's coefficients and step and short windows (in steps), so that
// a collision takes thousands of steps, not millions.
#include "clusters.hpp"

#include "dustgrow/core/random.hpp"
#include "dustgrow/growth/batch_collisions.hpp"
#include "dustgrow/growth/sampling.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace dustgrow::testing {

inline constexpr double placed_r0 = 1.0e-5;

enum class Aim { at_target, away, overlapping };

/// A target of n monomers at rest (random_cluster) and a projectile of r0
/// upstream of it, just short of touching it, moving at `speed` towards it (or
/// away from it), with the CPU path's coefficients, step and limits.
inline BatchCollisionSetup placed(std::uint64_t seed, std::size_t n, double speed, Aim aim,
                                  PhysicsParameters physics, bool lognormal = false,
                                  double dt_scale = 1.0) {
    ParticleState p = random_cluster(n, seed, lognormal, 1e-3, 0.0);
    const Vec3 com = centre_of_mass(p);
    double reach = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        reach = std::max(reach, norm(p.position(i) - com) + p.radius_cm[i]);
    }
    RandomStream rng(seed, 13, 0, 0);
    const Vec3 direction = random_direction(rng);
    // Aimed at the monomer farthest upstream, starting 0.03 r0 (or, where
    // another monomer is nearer, more) short of touching any monomer.
    std::size_t front = 0;
    for (std::size_t i = 1; i < p.size(); ++i) {
        if (dot(p.position(i) - p.position(front), direction) < 0.0) {
            front = i;
        }
    }
    Vec3 start = p.position(front) - direction * (p.radius_cm[front] + 1.03 * placed_r0);
    if (aim == Aim::overlapping) { // pressed 0.6 r0 into the front monomer
        start = p.position(front) - direction * (p.radius_cm[front] + 0.4 * placed_r0);
    }
    for (bool clear = aim == Aim::overlapping; !clear;) {
        clear = true;
        for (std::size_t i = 0; i < p.size(); ++i) {
            if (norm(start - p.position(i)) < p.radius_cm[i] + 1.03 * placed_r0) {
                start -= direction * (0.01 * placed_r0);
                clear = false;
            }
        }
    }
    p.add(start, direction * (aim == Aim::at_target ? speed : -speed), {}, placed_r0,
          physics.density_g_cm3);
    const auto [r_min, r_max] = p.radius_range();
    const StiffnessAndStep springs =
        stiffness_and_step(physics, r_min, r_max, reference_speed_cm_s(speed));
    BatchCollisionSetup s;
    s.coefficients = pair_coefficients(physics, springs);
    s.coefficients.exact_index = static_cast<std::uint32_t>(n);
    s.dt_s = springs.dt_s * dt_scale;
    // Windows in steps (short, so that the test takes seconds): settle 3000
    // steps; the early end's least contact and stable times 300 steps each.
    physics.settle_time_s = 3000.0 * s.dt_s;
    if (physics.settle_energy_fraction > 0.0) {
        physics.min_contact_time_s = 300.0 * s.dt_s;
        physics.stable_time_s = 300.0 * s.dt_s;
    }
    s.physics = physics;
    s.miss_distance_cm = 2.0 * (reach + 4.0 * placed_r0);
    s.settle_steps = static_cast<std::uint64_t>(std::ceil(physics.settle_time_s / s.dt_s));
    s.approach_steps = static_cast<std::uint64_t>(std::ceil(50000.0 * s.dt_s / s.dt_s));
    s.particles = std::move(p);
    return s;
}

inline PhysicsParameters short_windows() {
    return paper_profile(); // placed() shortens the windows
}

/// The mixed scenes: sizes 3 to 9, both radius distributions, hits and
/// misses, the paper profile, the cut-off and the early end rule, and one
/// failure (a step 40 times too long).
inline std::vector<BatchCollisionSetup> scenes(std::size_t count) {
    std::vector<BatchCollisionSetup> out;
    for (std::size_t k = 0; out.size() < count; ++k) {
        PhysicsParameters physics = short_windows();
        if (k % 5 == 3) {
            physics.vdw_cutoff_radii = 1.0;
        }
        if (k % 7 == 4) { // the early end rule, with windows it can close within
            physics.settle_energy_fraction = 100.0;
        }
        const Aim aim = k % 6 == 5 ? Aim::away : Aim::at_target;
        const double dt_scale = k % 11 == 7 ? 400.0 : 1.0;
        out.push_back(placed(100 + k, 3 + k % 7, 30.0 + 10.0 * static_cast<double>(k % 4), aim,
                             physics, k % 2 == 1, dt_scale));
    }
    return out;
}

} // namespace dustgrow::testing
