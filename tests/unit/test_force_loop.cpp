// SPDX-License-Identifier: GPL-3.0-or-later
// The production force loop against the plain reference summation, thread
// invariance of forces and trajectories, and conservation laws.
#include "dustgrow/core/random.hpp"
#include "dustgrow/dem/force_loop.hpp"
#include "dustgrow/dem/system.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include "bits.hpp"
#include "clusters.hpp"
#include "reference_force_loop.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#ifndef DUSTGROW_TEST_THREADS
#define DUSTGROW_TEST_THREADS 1
#endif

namespace dustgrow {
namespace {

constexpr int many_threads = DUSTGROW_TEST_THREADS;

PairCoefficients paper_coefficients(const ParticleState& s, double v_ref = 1.0) {
    const auto [r_min, r_max] = s.radius_range();
    const PhysicsParameters p = paper_profile();
    return pair_coefficients(p, stiffness_and_step(p, r_min, r_max, v_ref));
}

using testing::forced_parallel;
using testing::same_bits;
using testing::same_forces;

struct Configuration {
    const char* name;
    ParticleState state;
};

std::vector<Configuration> configurations() {
    return {{"cluster50", testing::random_cluster(50, 1)},
            {"lognormal80", testing::random_cluster(80, 2, true)},
            {"lattice64", testing::lattice(64, 1.999)},
            {"gas64", testing::lattice(64, 2.5)}};
}

TEST(ForceLoop, AgreesWithThePlainReferenceSummation) {
    for (Configuration& config : configurations()) {
        ParticleState& s = config.state;
        const PairCoefficients c = paper_coefficients(s);
        // Both loops start without history; evaluate twice so the second call
        // uses the history of the first in both.
        ForceLoop loop(forced_parallel(1));
        ContactList previous, next;
        testing::ReferenceForceLoop reference;
        std::vector<testing::ReferenceMonomer> m = testing::to_reference(s);
        for (int pass = 0; pass < 2; ++pass) {
            loop.compute(s, c, previous, next, HistoryStart::newly_touching);
            std::swap(previous, next);
            reference.compute(m, c);
        }
        for (std::size_t i = 0; i < s.size(); ++i) {
            // Round-off of sums of pair terms: relative to the sum of their magnitudes.
            EXPECT_LE(norm(s.force(i) - m[i].force_dyn), 1e-13 * m[i].force_magnitude_sum)
                << config.name << " monomer " << i;
            EXPECT_LE(norm(s.torque(i) - m[i].torque_dyn_cm), 1e-13 * m[i].torque_magnitude_sum)
                << config.name << " monomer " << i;
        }
        // The contact list holds exactly the overlapping pairs, sorted.
        std::size_t overlapping = 0;
        for (std::size_t i = 0; i < s.size(); ++i) {
            for (std::size_t j = i + 1; j < s.size(); ++j) {
                overlapping +=
                    norm(s.position(j) - s.position(i)) < s.radius_cm[i] + s.radius_cm[j];
            }
        }
        EXPECT_EQ(previous.size(), overlapping) << config.name;
        EXPECT_TRUE(
            std::is_sorted(previous.begin(), previous.end(), [](const auto& x, const auto& y) {
                return x.a < y.a || (x.a == y.a && x.b < y.b);
            }));
    }
}

// Friction::coordinated: each contact's clamps divided by the larger contact
// count of its monomers at the previous evaluation. The production loop
// agrees with the reference (which counts from its dense history); with no
// history (every count 0, a share of 1) it gives the clamped form's bits.
TEST(ForceLoop, CoordinatedFrictionAgreesWithTheReference) {
    for (Configuration& config : configurations()) {
        ParticleState s = config.state;
        // Slow relative motion, so that the clamps bind.
        for (std::size_t i = 0; i < s.size(); ++i) {
            const double phase = static_cast<double>(i);
            s.set_velocity(i, {1e-4 * std::sin(phase), 1e-4 * std::cos(phase), 0.0});
            s.set_spin(i, {0.0, 3.0 * std::sin(2.0 * phase), 3.0 * std::cos(3.0 * phase)});
        }
        PairCoefficients c = paper_coefficients(s);
        PairCoefficients clamped = c;
        c.friction = Friction::coordinated;
        ForceLoop loop(forced_parallel(1));
        ForceLoop clamped_loop(forced_parallel(1));
        ContactList previous, next, clamped_previous, clamped_next;
        testing::ReferenceForceLoop reference;
        std::vector<testing::ReferenceMonomer> m = testing::to_reference(s);
        ParticleState t = s;
        for (int pass = 0; pass < 2; ++pass) {
            loop.compute(s, c, previous, next, HistoryStart::newly_touching);
            std::swap(previous, next);
            clamped_loop.compute(t, clamped, clamped_previous, clamped_next,
                                 HistoryStart::newly_touching);
            std::swap(clamped_previous, clamped_next);
            reference.compute(m, c);
            if (pass == 0) {
                EXPECT_TRUE(same_forces(s, t)) << config.name;
            }
        }
        bool shared = false;
        for (std::size_t i = 0; i < s.size(); ++i) {
            EXPECT_LE(norm(s.force(i) - m[i].force_dyn), 1e-13 * m[i].force_magnitude_sum)
                << config.name << " monomer " << i;
            EXPECT_LE(norm(s.torque(i) - m[i].torque_dyn_cm), 1e-13 * m[i].torque_magnitude_sum)
                << config.name << " monomer " << i;
            shared = shared || norm(s.torque(i) - t.torque(i)) > 1e-6 * m[i].torque_magnitude_sum;
        }
        // Where monomers have several contacts, the share changed the torques.
        std::printf("%s: %zu contacts, share changed the torques: %s\n", config.name,
                    previous.size(), shared ? "yes" : "no");
        EXPECT_EQ(shared, previous.size() > s.size() / 2) << config.name;
    }
}

// A shaken aggregate: every evaluation moves each monomer at random by up to
// 8 % of r0 (and the outer ones outward and back), so pairs enter and leave
// contact and the near band (0 ≤ gap < h_min, the held force only) every few
// evaluations. The loop carries only its contact list from one evaluation to
// the next; at every evaluation its forces, torques, contacts (pairs, loading
// switch, distances) agree with the plain reference, which keeps a dense
// history of every pair and evaluates each one with pair_forces().
TEST(ForceLoop, PairsEnteringAndLeavingContactAgreeWithTheReferenceEveryStep) {
    for (const bool lognormal : {false, true}) {
        ParticleState s = testing::random_cluster(40, 9, lognormal, 2e-2, 30.0);
        const PairCoefficients c = paper_coefficients(s, 30.0);
        const double r0 = s.radius_cm[0];
        RandomStream rng(5, 1, lognormal ? 1 : 0, 0);
        ForceLoop loop(forced_parallel(1));
        ContactList previous, next;
        testing::ReferenceForceLoop reference;
        std::vector<testing::ReferenceMonomer> m = testing::to_reference(s);
        std::size_t contact_changes = 0;
        std::size_t held_pairs_seen = 0;
        for (int step = 0; step < 300; ++step) {
            for (std::size_t i = 0; i < s.size(); ++i) {
                const double breathe = i >= 30 ? 0.02 * std::sin(0.2 * step) : 0.0;
                const Vec3 p = s.position(i) * (1.0 + breathe) +
                               testing::random_direction(rng) * (0.08 * r0 * rng.uniform01());
                s.x[i] = p.x;
                s.y[i] = p.y;
                s.z[i] = p.z;
                m[i].position_cm = p;
            }
            loop.compute(s, c, previous, next, HistoryStart::newly_touching);
            reference.compute(m, c);
            for (std::size_t i = 0; i < s.size(); ++i) {
                ASSERT_LE(norm(s.force(i) - m[i].force_dyn), 1e-13 * m[i].force_magnitude_sum)
                    << "step " << step << " monomer " << i;
                ASSERT_LE(norm(s.torque(i) - m[i].torque_dyn_cm), 1e-13 * m[i].torque_magnitude_sum)
                    << "step " << step << " monomer " << i;
            }
            // The contacts are exactly the overlapping pairs, with the
            // reference's switch and distances.
            std::size_t k = 0;
            for (std::uint32_t i = 0; i < s.size(); ++i) {
                for (std::uint32_t j = i + 1; j < s.size(); ++j) {
                    const Vec3 separation = m[j].position_cm - m[i].position_cm;
                    const double d2 = norm_squared(separation);
                    const double sum = m[i].radius_cm + m[j].radius_cm;
                    if (d2 >= sum * sum) {
                        held_pairs_seen += d2 < (sum + c.h_min_cm) * (sum + c.h_min_cm);
                        continue;
                    }
                    ASSERT_LT(k, next.size()) << "step " << step;
                    const Contact& contact = next[k++];
                    ASSERT_EQ(contact.a, i);
                    ASSERT_EQ(contact.b, j);
                    const PairForces f = pair_forces({m[i].position_cm, m[i].velocity_cm_s,
                                                      m[i].spin_rad_s, m[i].radius_cm, m[i].mass_g},
                                                     {m[j].position_cm, m[j].velocity_cm_s,
                                                      m[j].spin_rad_s, m[j].radius_cm, m[j].mass_g},
                                                     std::numeric_limits<double>::infinity(), c);
                    EXPECT_EQ(contact.distance_cm, f.distance_cm);
                }
            }
            ASSERT_EQ(k, next.size()) << "step " << step;
            // Pairs that touched now but not before, or before but not now.
            std::size_t common = 0;
            for (std::size_t a = 0, b = 0; a < previous.size() && b < next.size();) {
                if (previous[a].a == next[b].a && previous[a].b == next[b].b) {
                    ++common;
                    ++a;
                    ++b;
                } else if (previous[a].a < next[b].a ||
                           (previous[a].a == next[b].a && previous[a].b < next[b].b)) {
                    ++a;
                } else {
                    ++b;
                }
            }
            if (step > 0) {
                contact_changes += previous.size() + next.size() - 2 * common;
            }
            std::swap(previous, next);
        }
        EXPECT_GT(contact_changes, 300u) << (lognormal ? "lognormal" : "constant");
        EXPECT_GT(held_pairs_seen, 300u) << (lognormal ? "lognormal" : "constant");
    }
}

// The loop keeps its touching pairs between evaluations, with their
// constants and (HistoryStart::continued) their distances in place. A shaken
// aggregate whose contacts stay put for stretches of evaluations and then
// change (jumps, and a monomer's radius and mass changed midway): one loop
// stepping on gives, at every evaluation, the bits of a new loop that rebuilds
// everything from the previous contact list, for every cut-off path and
// thread count.
TEST(ForceLoop, KeptContactsGiveTheBitsOfAFullRebuildEveryEvaluation) {
    for (const bool lognormal : {false, true}) {
        for (const double cutoff : {0.0, 3.0}) {
            for (const int threads : {1, many_threads}) {
                const std::string name = std::string(lognormal ? "lognormal" : "constant") +
                                         " cutoff " + std::to_string(cutoff) + " threads " +
                                         std::to_string(threads);
                ParticleState s = testing::random_cluster(40, 9, lognormal, 2e-2, 30.0);
                PairCoefficients c = paper_coefficients(s, 30.0);
                c.vdw_cutoff_radii = cutoff;
                const double r0 = s.radius_cm[0];
                RandomStream rng(6, 2, lognormal ? 1 : 0, threads);
                ForceLoop kept(forced_parallel(threads));
                ContactList kept_previous, kept_next;
                ContactList fresh_previous, fresh_next;
                std::uint64_t evaluations = 0;
                for (int step = 0; step < 200; ++step) {
                    // Still for stretches (tiny jitter: the same contacts), a jump every
                    // 8th evaluation (contacts enter and leave).
                    const double amplitude = step % 8 == 7 ? 0.08 * r0 : 1e-6 * r0;
                    for (std::size_t i = 0; i < s.size(); ++i) {
                        const Vec3 p = s.position(i) + testing::random_direction(rng) *
                                                           (amplitude * rng.uniform01());
                        s.x[i] = p.x;
                        s.y[i] = p.y;
                        s.z[i] = p.z;
                    }
                    // A monomer changes: the kept constants must go, whether
                    // or not the pairs change with it (at step 100 they do not).
                    if (step == 100 || step == 150) {
                        const double scale = step == 100 ? 1.0 + 1e-12 : 1.25;
                        for (const std::size_t i : {std::size_t{3}, std::size_t{17}}) {
                            s.radius_cm[i] *= scale;
                            s.mass_g[i] *= scale * scale * scale;
                        }
                    }
                    ParticleState fresh_state = s;
                    kept.compute(s, c, kept_previous, kept_next,
                                 step == 0 ? HistoryStart::current_distance
                                           : HistoryStart::continued);
                    ForceLoop fresh(forced_parallel(threads));
                    fresh.compute(fresh_state, c, fresh_previous, fresh_next,
                                  step == 0 ? HistoryStart::current_distance
                                            : HistoryStart::newly_touching);
                    ++evaluations;
                    ASSERT_TRUE(testing::same_forces(s, fresh_state)) << name << " step " << step;
                    ASSERT_EQ(kept_next.size(), fresh_next.size()) << name << " step " << step;
                    for (std::size_t k = 0; k < kept_next.size(); ++k) {
                        const Contact& x = kept_next[k];
                        const Contact& y = fresh_next[k];
                        ASSERT_TRUE(
                            x.a == y.a && x.b == y.b && x.loading == y.loading &&
                            std::memcmp(&x.distance_cm, &y.distance_cm, sizeof(double)) == 0 &&
                            std::memcmp(&x.elastic_dyn, &y.elastic_dyn, sizeof(double)) == 0)
                            << name << " step " << step << " contact " << k;
                    }
                    std::swap(kept_previous, kept_next);
                    std::swap(fresh_previous, fresh_next);
                }
                // Both ways were taken: kept pairs reused, and rebuilt when they changed.
                const std::uint64_t rebuilds = kept.contact_set_rebuilds();
                const std::uint64_t chunk_evaluations = evaluations * kept.chunk_count();
                EXPECT_GT(rebuilds, 25u) << name;
                EXPECT_LT(rebuilds, chunk_evaluations / 2) << name;
            }
        }
    }
}

// Each pair's force in the loop is the bits the one-pair kernel gives: for a
// lone pair, far, near and in contact, the loop's forces are pair_forces().
TEST(ForceLoop, ALonePairGetsExactlyTheKernelsForce) {
    const double r1 = 1e-5;
    const double r2 = 2.3e-5;
    const Vec3 line = Vec3{1.0, 0.01, -0.02} * (1.0 / norm(Vec3{1.0, 0.01, -0.02}));
    for (const double gap : {3e-5, 6e-6, 2e-6, -1e-8}) {
        ParticleState s;
        s.add({}, {0.2, 0.1, 0}, {0, 0, 3e4}, r1, 2.25);
        s.add(line * (r1 + r2 + gap), {-0.2, 0.3, 0}, {1e4, 0, 0}, r2, 2.25);
        const PairCoefficients c = paper_coefficients(s);
        ForceLoop loop;
        ContactList previous, next;
        loop.compute(s, c, previous, next, HistoryStart::newly_touching);
        const PairForces f = pair_forces(s.kinematics(0), s.kinematics(1),
                                         std::numeric_limits<double>::infinity(), c);
        EXPECT_EQ(s.force(0), f.force_on_a_dyn) << gap;
        EXPECT_EQ(s.force(1), -f.force_on_a_dyn) << gap;
        EXPECT_EQ(s.torque(0), f.torque_on_a_dyn_cm) << gap;
        EXPECT_EQ(s.torque(1), f.torque_on_b_dyn_cm) << gap;
        EXPECT_EQ(next.size(), gap < 0 ? 1u : 0u);
    }
}

// Loading history: a pair that has just touched is approaching (k_in); a pair
// found in contact when setting up starts from its current distance (k_out).
TEST(ForceLoop, HistoryStartsAsTheCallerSays) {
    ParticleState s;
    s.add({}, {}, {}, 1e-5, 2.25);
    s.add({2e-5 - 1e-8, 0, 0}, {}, {}, 1e-5, 2.25);
    const PairCoefficients c = paper_coefficients(s);
    ForceLoop loop;
    ContactList previous, next;
    loop.compute(s, c, previous, next, HistoryStart::newly_touching);
    ASSERT_EQ(next.size(), 1u);
    EXPECT_TRUE(next[0].loading);
    loop.compute(s, c, previous, next, HistoryStart::current_distance);
    ASSERT_EQ(next.size(), 1u);
    EXPECT_FALSE(next[0].loading);
    // With history, a pair moving apart unloads and one moving together loads.
    previous = next;
    previous[0].distance_cm -= 1e-12;
    loop.compute(s, c, previous, next, HistoryStart::newly_touching);
    EXPECT_FALSE(next[0].loading);
    previous[0].distance_cm += 2e-12;
    loop.compute(s, c, previous, next, HistoryStart::newly_touching);
    EXPECT_TRUE(next[0].loading);
}

TEST(ForceLoop, WithoutCohesionOnlyContactsPush) {
    ParticleState s = testing::lattice(27, 2.5); // nobody touches
    PairCoefficients c = paper_coefficients(s);
    c.hamaker_erg = 0.0;
    ForceLoop loop;
    ContactList previous, next;
    loop.compute(s, c, previous, next, HistoryStart::newly_touching);
    EXPECT_TRUE(next.empty());
    for (std::size_t i = 0; i < s.size(); ++i) {
        EXPECT_EQ(s.force(i), Vec3{});
        EXPECT_EQ(s.torque(i), Vec3{});
    }
}

TEST(ForceLoop, ForcesAreBitIdenticalForAnyThreadCount) {
    for (Configuration& config : configurations()) {
        const PairCoefficients c = paper_coefficients(config.state);
        for (const bool forced : {true, false}) {
            ParticleState one = config.state;
            ParticleState two = config.state;
            ForceLoop serial(forced ? forced_parallel(1) : ForceLoopOptions{});
            ForceLoopOptions options = forced ? forced_parallel(many_threads) : ForceLoopOptions{};
            options.threads = many_threads;
            ForceLoop threaded(options);
            ContactList p1, n1, p2, n2;
            serial.compute(one, c, p1, n1, HistoryStart::newly_touching);
            threaded.compute(two, c, p2, n2, HistoryStart::newly_touching);
            EXPECT_EQ(serial.chunk_count(), threaded.chunk_count());
            EXPECT_TRUE(same_forces(one, two)) << config.name << (forced ? " forced" : "");
            if (forced) {
                EXPECT_GT(serial.chunk_count(), 4u) << config.name;
            }
        }
    }
}

TEST(ForceLoop, TrajectoriesAreBitIdenticalForAnyThreadCount) {
    ParticleState start = testing::random_cluster(50, 3);
    const PairCoefficients c = paper_coefficients(start);
    const double dt = stiffness_and_step(paper_profile(), 1e-5, 1e-5, 1.0).dt_s;
    System one(start, c, dt, forced_parallel(1));
    System two(start, c, dt, forced_parallel(many_threads));
    for (int step = 0; step < 10000; ++step) {
        one.step();
        two.step();
    }
    const ParticleState& a = one.particles();
    const ParticleState& b = two.particles();
    EXPECT_TRUE(same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z));
    EXPECT_TRUE(same_bits(a.vx, b.vx) && same_bits(a.vy, b.vy) && same_bits(a.vz, b.vz));
    EXPECT_TRUE(same_bits(a.wx, b.wx) && same_bits(a.wy, b.wy) && same_bits(a.wz, b.wz));
    EXPECT_EQ(one.contacts().size(), two.contacts().size());
    // The trajectory went somewhere: contacts exist and monomers moved.
    EXPECT_GT(one.contacts().size(), 20u);
    EXPECT_NE(a.x[10], start.x[10]);
}

// Equal radii: every term conserves linear and angular momentum (the rolling
// torques are a pure couple only for equal radii, see the README).
TEST(ForceLoop, ClusterConservesMomentumToRoundOff) {
    ParticleState start = testing::random_cluster(40, 4, false, 1e-3, 0.5);
    const PairCoefficients c = paper_coefficients(start);
    const double dt = stiffness_and_step(paper_profile(), 1e-5, 1e-5, 1.0).dt_s;
    System system(start, c, dt);
    const Vec3 p0 = system.linear_momentum();
    const Vec3 l0 = system.angular_momentum();
    double p_scale = 0.0;
    double l_scale = 0.0;
    for (std::size_t i = 0; i < start.size(); ++i) {
        p_scale += start.mass_g[i] * norm(start.velocity(i));
        l_scale += start.mass_g[i] * norm(start.position(i)) * norm(start.velocity(i)) +
                   start.inertia_g_cm2[i] * norm(start.spin(i));
    }
    for (int step = 0; step < 5000; ++step) {
        system.step();
    }
    EXPECT_LT(norm(system.linear_momentum() - p0), 1e-12 * p_scale);
    EXPECT_LT(norm(system.angular_momentum() - l0), 1e-12 * l_scale);
    EXPECT_TRUE(system.all_finite());
}

} // namespace
} // namespace dustgrow
