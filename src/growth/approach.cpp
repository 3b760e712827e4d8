// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/growth/approach.hpp"

#include "dustgrow/growth/sampling.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace dustgrow {

double target_potential_erg(const ParticleState& target, const Vec3& position,
                            double projectile_radius, const PhysicsParameters& physics) {
    double energy = 0.0;
    for (std::size_t j = 0; j < target.size(); ++j) {
        const double gap =
            norm(target.position(j) - position) - (projectile_radius + target.radius_cm[j]);
        energy += vdw_potential_erg(projectile_radius, target.radius_cm[j], gap,
                                    physics.hamaker_erg, physics.h_min_cm);
    }
    return energy;
}

double target_pull_dyn(const ParticleState& target, const Vec3& position, double projectile_radius,
                       const PhysicsParameters& physics) {
    Vec3 force;
    for (std::size_t j = 0; j < target.size(); ++j) {
        const Vec3 separation = target.position(j) - position;
        const double distance = norm(separation);
        const double gap = distance - (projectile_radius + target.radius_cm[j]);
        force += separation * (vdw_force_dyn(projectile_radius, target.radius_cm[j], gap,
                                             physics.hamaker_erg, physics.h_min_cm) /
                               distance);
    }
    return norm(force);
}

ShortApproach short_approach(const ParticleState& target, const PhysicsParameters& physics,
                             const Vec3& start, const Vec3& direction, double projectile_radius,
                             double projectile_mass, double target_mass, double speed,
                             double tolerance) {
    ShortApproach out;
    out.speed_cm_s = speed;
    if (physics.hamaker_erg == 0.0 || !(tolerance > 0.0) || !(speed > 0.0)) {
        return out;
    }
    const std::optional<RayHit> hit = first_touch(start, direction, target, projectile_radius);
    if (!hit) {
        return out;
    }
    const double r0 = physics.radius_cm;
    const double furthest = hit->t_cm - r0;
    if (furthest <= 0.0) {
        return out;
    }
    const double reduced_mass = projectile_mass * target_mass / (projectile_mass + target_mass);
    const double significant = tolerance * speed * speed / r0; // acceleration, cm/s²
    const auto pulled = [&](double s) {
        return target_pull_dyn(target, start + direction * s, projectile_radius, physics) /
                   reduced_mass >=
               significant;
    };
    const double u0 = target_potential_erg(target, start, projectile_radius, physics);
    const auto speed_at = [&](double s) {
        const double u =
            target_potential_erg(target, start + direction * s, projectile_radius, physics);
        return std::sqrt(std::max(0.0, speed * speed - 2.0 * (u - u0) / reduced_mass));
    };
    if (pulled(0.0)) {
        return out;
    }
    // March in steps of r₀/16 to the first point where the pull is
    // significant, then bisect within the step.
    const double step = r0 / 16.0;
    double low = 0.0;
    double high = furthest;
    for (double s = step; s < furthest; s += step) {
        if (pulled(s)) {
            high = s;
            break;
        }
        low = s;
    }
    if (high < furthest || pulled(furthest)) {
        for (int i = 0; i < 40 && high - low > 1e-6 * r0; ++i) {
            const double middle = 0.5 * (low + high);
            (pulled(middle) ? high : low) = middle;
        }
    }
    const double advance = high < furthest ? low : furthest;
    // The skipped time, ∫ ds / v(s), by the trapezoid rule on ≥ 64 intervals.
    const int intervals = std::max(64, static_cast<int>(std::ceil(advance / step)));
    const double h = advance / intervals;
    double time = 0.0;
    double previous = 1.0 / speed_at(0.0);
    for (int i = 1; i <= intervals; ++i) {
        const double current = 1.0 / speed_at(h * i);
        time += 0.5 * h * (previous + current);
        previous = current;
    }
    out.advance_cm = advance;
    out.speed_cm_s = speed_at(advance);
    out.skipped_time_s = time;
    return out;
}

} // namespace dustgrow
