// SPDX-License-Identifier: GPL-3.0-or-later
// The early end rule of the settle window (a fast-path knob): the internal
// kinetic energy against closed forms, and constructed cases in which the rule
// must not fire (projectile unbound, contact graph changing, energy high).
#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/growth/growth.hpp"
#include "dustgrow/growth/settling.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

namespace dustgrow {
namespace {

constexpr double rho = 2.25;

TEST(Settling, InternalEnergyOfRigidMotionIsZero) {
    ParticleState p;
    const Vec3 positions[] = {
        {0, 0, 0}, {2e-5, 0, 0}, {2e-5, 2e-5, 0}, {1e-5, 3e-5, 1.5e-5}, {-1e-5, 1e-5, 2e-5}};
    const double radii[] = {1e-5, 1e-5, 0.8e-5, 1.2e-5, 0.9e-5};
    const Vec3 v{1.0, -2.0, 0.5};
    const Vec3 w{3e4, -2e4, 5e4};
    Vec3 centre;
    double mass = 0.0;
    for (int i = 0; i < 5; ++i) {
        const double m = sphere_mass_g(radii[i], rho);
        centre = centre + m * positions[i];
        mass += m;
    }
    centre = (1.0 / mass) * centre;
    double total = 0.0;
    for (int i = 0; i < 5; ++i) {
        const Vec3 vi = v + cross(w, positions[i] - centre);
        p.add(positions[i], vi, w, radii[i], rho);
        total += 0.5 * p.mass_g[i] * dot(vi, vi) + 0.5 * p.inertia_g_cm2[i] * dot(w, w);
    }
    EXPECT_LT(internal_kinetic_energy_erg(p), 1e-10 * total);
}

TEST(Settling, InternalEnergyOfTwoSpheresRecedingIsTheirRelativeEnergy) {
    ParticleState p;
    const double u = 0.7;
    p.add({-1e-5, 0, 0}, {-u, 0, 0}, {}, 1e-5, rho);
    p.add({1e-5, 0, 0}, {u, 0, 0}, {}, 1e-5, rho);
    const double expected = p.mass_g[0] * u * u; // 2 × ½ m u², no rigid part
    EXPECT_NEAR(internal_kinetic_energy_erg(p), expected, 1e-12 * expected);
    // Moving together with the same velocity: nothing internal.
    ParticleState q;
    q.add({-1e-5, 0, 0}, {u, 0.2, 0}, {}, 1e-5, rho);
    q.add({1e-5, 0, 0}, {u, 0.2, 0}, {}, 1e-5, rho);
    EXPECT_LT(internal_kinetic_energy_erg(q), 1e-12 * q.mass_g[0] * u * u);
}

PhysicsParameters knob_on() {
    PhysicsParameters physics;
    physics.settle_energy_fraction = 0.01;
    physics.min_contact_time_s = 1e-6;
    physics.stable_time_s = 2e-6;
    return physics;
}

/// Three monomers at rest; monomer 2 is the projectile.
ParticleState resting_trimer() {
    ParticleState p;
    p.add({0, 0, 0}, {}, {}, 1e-5, rho);
    p.add({2e-5, 0, 0}, {}, {}, 1e-5, rho);
    p.add({4e-5, 0, 0}, {}, {}, 1e-5, rho);
    return p;
}

constexpr double dt = 1e-9; // min contact 1000 steps, stable 2000 steps

TEST(Settling, NeverWhileTheProjectileIsUnbound) {
    SettleRule rule(knob_on(), 1e-5, dt);
    ParticleState p = resting_trimer();
    p.vx[2] = 5.0; // flying away, never touching
    const ContactList target_only = {{0, 1, 2e-5, false}};
    for (std::uint64_t step = 1; step <= 20000; ++step) {
        ASSERT_FALSE(rule.settled(step, p, target_only, 2)) << step;
    }
}

TEST(Settling, NeverWhileTheContactGraphChanges) {
    SettleRule rule(knob_on(), 1e-5, dt);
    const ParticleState p = resting_trimer(); // no internal energy at all
    const ContactList a = {{0, 1, 2e-5, false}, {1, 2, 2e-5, false}};
    const ContactList b = {{1, 2, 2e-5, false}};
    for (std::uint64_t step = 1; step <= 20000; ++step) {
        // A contact that opens and closes every 1500 steps (< stable time).
        ASSERT_FALSE(rule.settled(step, p, (step / 1500) % 2 == 0 ? a : b, 2)) << step;
    }
}

TEST(Settling, NeverWhileTheInternalEnergyIsHigh) {
    SettleRule rule(knob_on(), 1e-5, dt);
    ParticleState p = resting_trimer();
    // The projectile rattles against its neighbour with ~10× the energy limit.
    const double limit = 0.01 * rule.binding_energy_erg();
    p.vx[2] = std::sqrt(2.0 * 10.0 * limit / p.mass_g[2]);
    p.vx[1] = -p.vx[2];
    const ContactList touching = {{0, 1, 2e-5, false}, {1, 2, 2e-5, false}};
    for (std::uint64_t step = 1; step <= 20000; ++step) {
        ASSERT_FALSE(rule.settled(step, p, touching, 2)) << step;
    }
}

TEST(Settling, EndsOnceTouchingStableAndQuiet) {
    SettleRule rule(knob_on(), 1e-5, dt);
    const ParticleState p = resting_trimer();
    const ContactList touching = {{0, 1, 2e-5, false}, {1, 2, 2e-5, false}};
    std::uint64_t first = 0;
    for (std::uint64_t step = 1; step <= 5000 && first == 0; ++step) {
        if (rule.settled(step, p, touching, 2)) {
            first = step;
        }
    }
    EXPECT_GE(first, 2001u); // after the stable time (2000 steps) since the first call
    EXPECT_LT(first, 2001u + 64u);
    SettleRule off(PhysicsParameters{}, 1e-5, dt); // the paper: never early
    EXPECT_FALSE(off.enabled());
    for (std::uint64_t step = 1; step <= 5000; ++step) {
        ASSERT_FALSE(off.settled(step, p, touching, 2));
    }
}

// A growth with the rule: connected, reproducible to the bit, and cheaper
// than the fixed window.
TEST(Settling, GrowthWithTheRuleIsConnectedReproducibleAndCheaper) {
    GrowthParameters p;
    p.n_monomers = 6;
    p.temperature_K = 3.0;
    p.physics.settle_time_s = 2e-4;
    p.physics.relax_time_s = 2e-5;
    const auto grow = [](const GrowthParameters& q) {
        GrowthState s = start_growth(q);
        EXPECT_EQ(continue_growth(s, GrowthControl{}), GrowthStatus::complete);
        return s;
    };
    const auto steps = [](const GrowthState& s) {
        std::uint64_t total = 0;
        for (const CollisionRecord& r : s.collisions) {
            total += r.steps;
        }
        return total;
    };
    const GrowthState fixed = grow(p);
    p.physics.settle_energy_fraction = 0.01;
    const GrowthState early = grow(p);
    const GrowthState again = grow(p);
    EXPECT_TRUE(is_connected(early.particles));
    EXPECT_LT(steps(early), steps(fixed));
    ASSERT_EQ(early.particles.size(), again.particles.size());
    for (std::size_t i = 0; i < early.particles.size(); ++i) {
        EXPECT_EQ(early.particles.x[i], again.particles.x[i]);
        EXPECT_EQ(early.particles.y[i], again.particles.y[i]);
        EXPECT_EQ(early.particles.z[i], again.particles.z[i]);
    }
}

} // namespace
} // namespace dustgrow

namespace dustgrow {
namespace {

// The rule in the relaxation: it ends before relax_time_s, and a stop in the
// middle of the relaxation continues (through the aggregate file) to the
// same bits as an uninterrupted run.
TEST(Settling, RelaxationEndsEarlyAndResumesBitIdentically) {
    GrowthParameters p;
    p.n_monomers = 5;
    p.temperature_K = 3.0;
    p.physics.settle_time_s = 5e-5;
    p.physics.relax_time_s = 2e-3;
    p.physics.settle_energy_fraction = 0.01;
    GrowthState whole = start_growth(p);
    ASSERT_EQ(continue_growth(whole, GrowthControl{}), GrowthStatus::complete);
    GrowthParameters fixed_parameters = p;
    fixed_parameters.physics.settle_energy_fraction = 0.0;
    GrowthState fixed = start_growth(fixed_parameters);
    ASSERT_EQ(continue_growth(fixed, GrowthControl{}), GrowthStatus::complete);
    EXPECT_LT(whole.relax_steps_done, fixed.relax_steps_done / 2);
    EXPECT_EQ(whole.relax_steps_done, whole.relax_steps_total);
    EXPECT_GT(whole.relax_stable_since_step, 0u);

    // The same growth, stopped a few blocks into the relaxation.
    std::atomic<bool> stop{false};
    GrowthState part = start_growth(p);
    GrowthControl control;
    control.stop_requested = &stop;
    int relaxing_polls = 0;
    const GrowthState* watched = &part;
    control.poll = [&] {
        if (watched->phase == GrowthPhase::relaxing && ++relaxing_polls == 3) {
            stop.store(true);
        }
    };
    ASSERT_EQ(continue_growth(part, control), GrowthStatus::stopped);
    ASSERT_EQ(part.phase, GrowthPhase::relaxing);
    ASSERT_GT(part.relax_steps_done, 0u);
    GrowthState resumed = read_growth_image(growth_file_image(part, {}), "part");
    EXPECT_EQ(resumed.relax_stable_since_step, part.relax_stable_since_step);
    EXPECT_EQ(resumed.relax_graph_signature, part.relax_graph_signature);
    ASSERT_EQ(continue_growth(resumed, GrowthControl{}), GrowthStatus::complete);
    EXPECT_EQ(resumed.relax_steps_done, whole.relax_steps_done);
    for (std::size_t i = 0; i < whole.particles.size(); ++i) {
        EXPECT_EQ(resumed.particles.x[i], whole.particles.x[i]);
        EXPECT_EQ(resumed.particles.y[i], whole.particles.y[i]);
        EXPECT_EQ(resumed.particles.z[i], whole.particles.z[i]);
    }
}

} // namespace
} // namespace dustgrow
