// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/growth/rigid_approach.hpp"

#include "dustgrow/core/error.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace dustgrow {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d eigen(const Vec3& v) {
    return {v.x, v.y, v.z};
}

Vec3 vec3(const Vector3d& v) {
    return {v.x(), v.y(), v.z()};
}

/// The projectile's pull at one configuration.
struct FarField {
    Vector3d force = Vector3d::Zero();  ///< on the projectile (dyn); the target feels −force
    Vector3d torque = Vector3d::Zero(); ///< on the target about its centre of mass (dyn cm)
    double gap_cm = std::numeric_limits<double>::infinity();    ///< smallest surface gap
    double gap_radii = std::numeric_limits<double>::infinity(); ///< smallest gap / larger radius
};

} // namespace

RigidApproach rigid_approach(ParticleState& particles, const PhysicsParameters& physics,
                             const RigidApproachLimits& limits,
                             const std::function<bool()>& stop_requested) {
    if (particles.size() < 2) {
        throw InputError("particle count", std::to_string(particles.size()), "[2, inf)");
    }
    const std::size_t target = particles.size() - 1; // monomers 0 … target − 1
    const std::size_t projectile = target;

    // The target as a rigid body: centre of mass X, velocity V, angular
    // momentum L about X, body-frame positions b_i (orientation R = 1 now),
    // and what each monomer does beyond the rigid motion (u_i, σ_i).
    double mass = 0.0;
    Vector3d centre = Vector3d::Zero();
    Vector3d velocity = Vector3d::Zero();
    for (std::size_t i = 0; i < target; ++i) {
        mass += particles.mass_g[i];
        centre += particles.mass_g[i] * eigen(particles.position(i));
        velocity += particles.mass_g[i] * eigen(particles.velocity(i));
    }
    centre /= mass;
    velocity /= mass;
    std::vector<Vector3d> body(target);
    Matrix3d inertia = Matrix3d::Zero();
    Vector3d momentum = Vector3d::Zero(); // angular, about the centre of mass
    double reach = 0.0;
    for (std::size_t i = 0; i < target; ++i) {
        const double m = particles.mass_g[i];
        const Vector3d b = eigen(particles.position(i)) - centre;
        body[i] = b;
        reach = std::max(reach, b.norm());
        inertia += m * (b.squaredNorm() * Matrix3d::Identity() - b * b.transpose()) +
                   particles.inertia_g_cm2[i] * Matrix3d::Identity();
        momentum += m * b.cross(eigen(particles.velocity(i)) - velocity) +
                    particles.inertia_g_cm2[i] * eigen(particles.spin(i));
    }
    const Matrix3d inverse_inertia = inertia.inverse();
    const Vector3d spin0 = inverse_inertia * momentum;
    std::vector<Vector3d> internal_velocity(target);
    std::vector<Vector3d> internal_spin(target);
    for (std::size_t i = 0; i < target; ++i) {
        internal_velocity[i] = eigen(particles.velocity(i)) - velocity - spin0.cross(body[i]);
        internal_spin[i] = eigen(particles.spin(i)) - spin0;
    }
    Matrix3d rotation = Matrix3d::Identity();
    const auto angular_velocity = [&](const Vector3d& l) {
        return Vector3d(rotation * (inverse_inertia * (rotation.transpose() * l)));
    };

    Vector3d position = eigen(particles.position(projectile));
    Vector3d projectile_velocity = eigen(particles.velocity(projectile));
    const double projectile_mass = particles.mass_g[projectile];
    const double projectile_radius = particles.radius_cm[projectile];

    const auto far_field = [&] {
        FarField out;
        for (std::size_t j = 0; j < target; ++j) {
            const Vector3d arm = rotation * body[j];
            const Vector3d separation = centre + arm - position;
            const double distance = separation.norm();
            const double radius = particles.radius_cm[j];
            const double gap = distance - (projectile_radius + radius);
            const Vector3d pull =
                separation * (vdw_force_dyn(projectile_radius, radius, gap, physics.hamaker_erg,
                                            physics.h_min_cm) /
                              distance);
            out.force += pull;
            out.torque -= arm.cross(pull);
            out.gap_cm = std::min(out.gap_cm, gap);
            out.gap_radii = std::min(out.gap_radii, gap / std::max(projectile_radius, radius));
        }
        return out;
    };
    const auto kick = [&](const FarField& f, double half_step) {
        projectile_velocity += f.force * (half_step / projectile_mass);
        velocity -= f.force * (half_step / mass);
        momentum += f.torque * half_step;
    };

    constexpr double eta = rigid_approach_step_fraction;
    RigidApproach out;
    FarField field = far_field();
    while (true) {
        if (field.gap_radii < limits.switch_radii) {
            out.end = RigidApproachEnd::switched;
            break;
        }
        if ((position - centre).norm() > limits.miss_distance_cm ||
            out.time_s >= limits.time_limit_s) {
            out.end = RigidApproachEnd::missed;
            break;
        }
        if (out.steps % 1024 == 0 && stop_requested && stop_requested()) {
            out.end = RigidApproachEnd::stopped;
            return out;
        }
        // The far step, from bounds on the relative speed and acceleration
        // of the projectile and any target monomer.
        const Vector3d spin = angular_velocity(momentum);
        const Vector3d angular_acceleration = angular_velocity(field.torque);
        const double relative_speed = (projectile_velocity - velocity).norm() + spin.norm() * reach;
        const double relative_acceleration =
            field.force.norm() * (1.0 / projectile_mass + 1.0 / mass) +
            angular_acceleration.norm() * reach + spin.squaredNorm() * reach;
        double dt = std::numeric_limits<double>::infinity();
        if (relative_speed > 0.0) {
            dt = eta * field.gap_cm / relative_speed;
        }
        if (relative_acceleration > 0.0) {
            dt = std::min(dt, eta * std::sqrt(field.gap_cm / relative_acceleration));
        }
        if (spin.norm() > 0.0) {
            dt = std::min(dt, eta / spin.norm());
        }
        dt = std::max(dt, limits.min_step_s);
        if (!std::isfinite(dt)) { // nothing moves and nothing pulls: it never arrives
            out.time_s = limits.time_limit_s;
            out.end = RigidApproachEnd::missed;
            break;
        }
        kick(field, 0.5 * dt);
        position += projectile_velocity * dt;
        centre += velocity * dt;
        const Vector3d turn = angular_velocity(momentum) * dt;
        if (const double angle = turn.norm(); angle > 0.0) {
            rotation = Eigen::AngleAxisd(angle, turn / angle).toRotationMatrix() * rotation;
        }
        field = far_field();
        kick(field, 0.5 * dt);
        out.time_s += dt;
        ++out.steps;
    }
    if (out.steps == 0) {
        return out; // nothing moved: the particles keep their bits
    }
    const Vector3d spin = angular_velocity(momentum);
    for (std::size_t i = 0; i < target; ++i) {
        const Vector3d arm = rotation * body[i];
        particles.set_position(i, vec3(centre + arm));
        particles.set_velocity(i,
                               vec3(velocity + spin.cross(arm) + rotation * internal_velocity[i]));
        particles.set_spin(i, vec3(spin + rotation * internal_spin[i]));
    }
    particles.set_position(projectile, vec3(position));
    particles.set_velocity(projectile, vec3(projectile_velocity));
    return out;
}

} // namespace dustgrow
