// SPDX-License-Identifier: GPL-3.0-or-later
// The rigid approach (growth/rigid_approach.hpp): against the approach
// stepped in full, against the closed form of a spinning dimer, and the
// conservation laws it keeps by construction.
#include "dustgrow/dem/system.hpp"
#include "dustgrow/growth/rigid_approach.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include "clusters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace dustgrow {
namespace {

constexpr double never = std::numeric_limits<double>::infinity();

RigidApproachLimits limits(double switch_radii, double min_step_s = 0.0) {
    return {switch_radii, min_step_s, never, never};
}

/// Smallest surface gap of the last particle to the others, over the larger radius.
double gap_radii(const ParticleState& s) {
    const std::size_t p = s.size() - 1;
    double smallest = never;
    for (std::size_t j = 0; j < p; ++j) {
        const double gap = norm(s.position(j) - s.position(p)) - s.radius_cm[j] - s.radius_cm[p];
        smallest = std::min(smallest, gap / std::max(s.radius_cm[j], s.radius_cm[p]));
    }
    return smallest;
}

Vec3 momentum(const ParticleState& s) {
    Vec3 out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        out += s.mass_g[i] * s.velocity(i);
    }
    return out;
}

Vec3 angular_momentum(const ParticleState& s) { // about the origin
    Vec3 out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        out += s.mass_g[i] * cross(s.position(i), s.velocity(i)) + s.inertia_g_cm2[i] * s.spin(i);
    }
    return out;
}

// A projectile 3 K-slow and one 20 cm/s fast, head-on and oblique, falling
// onto a single monomer from 8 r0: rigidly to a gap of 1 r0 and then stepped
// in full, the first contact (its time, the relative velocity and position)
// agrees with the approach stepped in full at the paper's dt / 4 to η² (the
// relative error of a Verlet step of η of the far field's time scale).
TEST(RigidApproach, AgreesWithTheApproachSteppedInFull) {
    const PhysicsParameters physics = paper_profile();
    const double r0 = physics.radius_cm;
    for (const double speed : {0.3, 20.0}) {
        for (const double offset : {0.0, 1.2}) {
            ParticleState start;
            const double rp = 0.8 * r0;
            start.add({0, 0, 0}, {}, {}, r0, physics.density_g_cm3);
            const double mt = start.mass_g[0];
            const double mp = sphere_mass_g(rp, physics.density_g_cm3);
            start.set_velocity(0, Vec3{-speed * mp / (mp + mt), 0, 0});
            start.add({-(r0 + rp + 8.0 * r0), offset * r0, 0}, {speed * mt / (mp + mt), 0, 0}, {},
                      rp, physics.density_g_cm3);
            const StiffnessAndStep springs = stiffness_and_step(physics, rp, r0, speed);
            const double dt = springs.dt_s / 4.0;
            // Stepped in full: to the switch gap, then to first contact.
            System full(start, pair_coefficients(physics, springs), dt);
            full.prepare();
            while (full.contacts().empty()) {
                full.step();
            }
            const double t_contact_full = static_cast<double>(full.steps()) * dt;
            const ParticleState& f = full.particles();
            const Vec3 x_full = f.position(1) - f.position(0);
            const Vec3 v_full = f.velocity(1) - f.velocity(0);
            // Rigidly to the switch gap, then stepped in full.
            ParticleState rigid = start;
            const RigidApproach approach = rigid_approach(rigid, physics, limits(1.0, dt), {});
            ASSERT_EQ(approach.end, RigidApproachEnd::switched);
            ASSERT_GT(approach.steps, 10u);
            EXPECT_LT(approach.steps * 100, full.steps()) << "the far step is not larger";
            System rest(rigid, pair_coefficients(physics, springs), dt);
            rest.prepare();
            while (rest.contacts().empty()) {
                rest.step();
            }
            const double t_contact = approach.time_s + static_cast<double>(rest.steps()) * dt;
            const ParticleState& q = rest.particles();
            const double eta2 = rigid_approach_step_fraction * rigid_approach_step_fraction;
            std::printf("speed %g offset %g: %llu far steps, %llu full; contact time %.3e, "
                        "velocity %.3e, position %.3e r0 off\n",
                        speed, offset, static_cast<unsigned long long>(approach.steps),
                        static_cast<unsigned long long>(full.steps()),
                        t_contact / t_contact_full - 1.0,
                        norm(q.velocity(1) - q.velocity(0) - v_full) / norm(v_full),
                        norm(q.position(1) - q.position(0) - x_full) / r0);
            EXPECT_NEAR(t_contact, t_contact_full, 2.0 * dt + eta2 * t_contact_full)
                << "speed " << speed << " offset " << offset;
            EXPECT_LT(norm(q.velocity(1) - q.velocity(0) - v_full), eta2 * norm(v_full));
            EXPECT_LT(norm(q.position(1) - q.position(0) - x_full), eta2 * r0);
        }
    }
}

// Without cohesion nothing pulls: the projectile flies straight (exactly),
// and a dimer spinning about a principal axis perpendicular to its own turns
// as the closed form says, its monomers' spins equal to the body's.
TEST(RigidApproach, ASpinningDimerTurnsAsTheClosedFormSays) {
    PhysicsParameters physics = paper_profile();
    physics.hamaker_erg = 0.0;
    const double r0 = physics.radius_cm;
    const double omega = 2.0e3; // rad/s about z
    ParticleState s;
    s.add({-r0, 0, 0}, {0, -omega * r0, 0}, {0, 0, omega}, r0, physics.density_g_cm3);
    s.add({r0, 0, 0}, {0, omega * r0, 0}, {0, 0, omega}, r0, physics.density_g_cm3);
    const Vec3 velocity{0.5, 0, 0};
    s.add({-60.0 * r0, 0, 3.0 * r0}, velocity, {1, 2, 3}, r0, physics.density_g_cm3);
    const Vec3 projectile_start = s.position(2);
    RigidApproachLimits bounded = limits(1.0);
    bounded.time_limit_s = 5.0e-4; // a missed approach, after 1 rad
    const RigidApproach approach = rigid_approach(s, physics, bounded, {});
    EXPECT_EQ(approach.end, RigidApproachEnd::missed);
    const double t = approach.time_s;
    ASSERT_GE(t, 5.0e-4);
    EXPECT_GE(approach.steps, 40u); // about 1/η steps per radian
    const double angle = omega * t;
    const Vec3 arm{r0 * std::cos(angle), r0 * std::sin(angle), 0};
    EXPECT_LT(norm(s.position(1) - arm), 1e-12 * r0);
    EXPECT_LT(norm(s.position(0) + arm), 1e-12 * r0);
    EXPECT_LT(norm(s.velocity(1) - omega * Vec3{-arm.y, arm.x, 0}), 1e-12 * omega * r0);
    EXPECT_LT(norm(s.spin(0) - Vec3{0, 0, omega}), 1e-12 * omega);
    EXPECT_NEAR(s.position(2).x, projectile_start.x + velocity.x * t, 1e-13 * 60.0 * r0);
    EXPECT_EQ(s.velocity(2), velocity);
    EXPECT_EQ(s.spin(2), (Vec3{1, 2, 3}));
}

// A random 30-monomer cluster with internal motion and spins, pulled by a
// projectile: total momentum and angular momentum are kept to round-off;
// the target moved rigidly (every distance within it kept).
TEST(RigidApproach, KeepsMomentumAngularMomentumAndTheTargetsShape) {
    const PhysicsParameters physics = paper_profile();
    const double r0 = physics.radius_cm;
    ParticleState s = testing::random_cluster(30, 11, true);
    const std::size_t n = s.size();
    s.add({-30.0 * r0, 2.0 * r0, r0}, {3.0, 0, 0}, {}, r0, physics.density_g_cm3);
    const ParticleState before = s;
    const RigidApproach approach = rigid_approach(s, physics, limits(1.0), {});
    ASSERT_EQ(approach.end, RigidApproachEnd::switched);
    ASSERT_GT(approach.steps, 100u);
    EXPECT_LT(gap_radii(s), 1.0);
    const Vec3 p0 = momentum(before);
    const Vec3 p1 = momentum(s);
    const double p_scale = s.mass_g[n] * 3.0;
    EXPECT_LT(norm(p1 - p0), 1e-12 * p_scale);
    const Vec3 l0 = angular_momentum(before);
    const Vec3 l1 = angular_momentum(s);
    EXPECT_LT(norm(l1 - l0), 1e-11 * s.mass_g[n] * 3.0 * 30.0 * r0);
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = i + 1; j < n; ++j) {
            const double d0 = norm(before.position(i) - before.position(j));
            EXPECT_NEAR(norm(s.position(i) - s.position(j)), d0, 1e-13 * d0);
        }
    }
    // The pull did something: the projectile sped up.
    EXPECT_GT(norm(s.velocity(n)), 3.0 * (1.0 + 1e-6));
}

// Starting within the switch gap: nothing moves, every bit kept; a stop
// request leaves the particles unchanged; a receding projectile misses.
TEST(RigidApproach, NoStepsKeepEveryBitAndStopsAndMissesAreReported) {
    const PhysicsParameters physics = paper_profile();
    const double r0 = physics.radius_cm;
    ParticleState s = testing::random_cluster(8, 3);
    s.add({0, 0, 12.0 * r0}, {0, 0, -1.0}, {}, r0, physics.density_g_cm3);
    {
        ParticleState copy = s;
        const RigidApproach a = rigid_approach(copy, physics, limits(1000.0), {});
        EXPECT_EQ(a.end, RigidApproachEnd::switched);
        EXPECT_EQ(a.steps, 0u);
        EXPECT_EQ(copy.x, s.x);
        EXPECT_EQ(copy.vx, s.vx);
        EXPECT_EQ(copy.wz, s.wz);
    }
    {
        ParticleState copy = s;
        const RigidApproach a = rigid_approach(copy, physics, limits(0.5), [] { return true; });
        EXPECT_EQ(a.end, RigidApproachEnd::stopped);
        EXPECT_EQ(copy.x, s.x);
        EXPECT_EQ(copy.vy, s.vy);
    }
    {
        ParticleState copy = s;
        copy.set_velocity(8, {0, 0, 50.0}); // away, faster than the pull can turn
        RigidApproachLimits l = limits(0.5);
        l.miss_distance_cm = 40.0 * r0;
        const RigidApproach a = rigid_approach(copy, physics, l, {});
        EXPECT_EQ(a.end, RigidApproachEnd::missed);
        EXPECT_GT(norm(copy.position(8)), 30.0 * r0);
    }
}

} // namespace
} // namespace dustgrow
