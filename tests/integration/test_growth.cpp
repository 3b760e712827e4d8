// SPDX-License-Identifier: GPL-3.0-or-later
// Growing aggregates (physics.md §6–10): validity, reproducibility, resume
// after a stop or a SIGKILL, numerical-failure handling.
#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/core/error.hpp"
#include "dustgrow/growth/growth.hpp"
#include "dustgrow/growth/sampling.hpp"
#include "dustgrow/growth/settling.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include "run_command.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <numeric>
#include <thread>
#include <vector>

#ifndef DUSTGROW_TEST_THREADS
#define DUSTGROW_TEST_THREADS 1
#endif

namespace dustgrow {
namespace {

/// Shortened windows keep each growth to seconds.
GrowthParameters quick(GrowthMethod method, RadiusDistribution distribution, double temperature,
                       std::uint32_t n, std::uint64_t seed = 1) {
    GrowthParameters p;
    p.method = method;
    p.distribution = distribution;
    p.temperature_K = temperature;
    p.n_monomers = n;
    p.seed = seed;
    p.physics.settle_time_s = temperature > 100 ? 5e-6 : 2e-5;
    // A sticking aggregate restructures when relaxed (its monomers start at
    // tangency, at rest); after 2e-5 s a monomer can still be on its way back
    // into contact, so it gets the time to settle.
    p.physics.relax_time_s = method == GrowthMethod::sticking ? 6e-5 : 2e-5;
    return p;
}

GrowthState grow(const GrowthParameters& p, GrowthControl control = {}) {
    GrowthState state = start_growth(p);
    EXPECT_EQ(continue_growth(state, control), GrowthStatus::complete);
    return state;
}

bool same_bits(const AlignedVector& a, const AlignedVector& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

/// Everything the growth computes, compared bit for bit; only wall-clock
/// times are left out (they are not a function of the inputs).
void expect_identical(const GrowthState& a, const GrowthState& b) {
    EXPECT_EQ(canonical_text(a.parameters), canonical_text(b.parameters));
    EXPECT_EQ(a.phase, b.phase);
    const ParticleState& p = a.particles;
    const ParticleState& q = b.particles;
    for (const auto member :
         {&ParticleState::x, &ParticleState::y, &ParticleState::z, &ParticleState::vx,
          &ParticleState::vy, &ParticleState::vz, &ParticleState::wx, &ParticleState::wy,
          &ParticleState::wz, &ParticleState::radius_cm, &ParticleState::fx, &ParticleState::ty}) {
        EXPECT_TRUE(same_bits(p.*member, q.*member));
    }
    ASSERT_EQ(a.contacts.size(), b.contacts.size());
    for (std::size_t k = 0; k < a.contacts.size(); ++k) {
        EXPECT_EQ(a.contacts[k].a, b.contacts[k].a);
        EXPECT_EQ(a.contacts[k].b, b.contacts[k].b);
        EXPECT_EQ(a.contacts[k].distance_cm, b.contacts[k].distance_cm);
        EXPECT_EQ(a.contacts[k].loading, b.contacts[k].loading);
    }
    ASSERT_EQ(a.collisions.size(), b.collisions.size());
    for (std::size_t k = 0; k < a.collisions.size(); ++k) {
        const CollisionRecord& x = a.collisions[k];
        const CollisionRecord& y = b.collisions[k];
        EXPECT_EQ(x.index, y.index);
        EXPECT_EQ(x.projectile_radius_cm, y.projectile_radius_cm);
        EXPECT_EQ(x.speed_cm_s, y.speed_cm_s);
        EXPECT_EQ(x.offset_1_cm, y.offset_1_cm);
        EXPECT_EQ(x.offset_2_cm, y.offset_2_cm);
        EXPECT_EQ(x.attempts, y.attempts);
        EXPECT_EQ(x.misses, y.misses);
        EXPECT_EQ(x.ejections, y.ejections);
        EXPECT_EQ(x.dt_retries, y.dt_retries);
        EXPECT_EQ(x.steps, y.steps);
        EXPECT_EQ(x.time_to_first_contact_s, y.time_to_first_contact_s);
    }
    EXPECT_EQ(a.relax_steps_done, b.relax_steps_done);
}

bool all_finite(const ParticleState& p) {
    for (const auto member : {&ParticleState::x, &ParticleState::y, &ParticleState::z,
                              &ParticleState::vx, &ParticleState::vy, &ParticleState::vz,
                              &ParticleState::wx, &ParticleState::wy, &ParticleState::wz}) {
        for (const double v : p.*member) {
            if (!std::isfinite(v)) {
                return false;
            }
        }
    }
    return true;
}

// N = 20 at 3 K and 1000 K, both distributions, both methods: connected, N
// monomers, all values finite, one table row per collision.
TEST(Growth, SmallAggregatesOfEveryKind) {
    for (const GrowthMethod method : {GrowthMethod::collision, GrowthMethod::sticking}) {
        for (const RadiusDistribution distribution :
             {RadiusDistribution::constant, RadiusDistribution::lognormal}) {
            for (const double temperature : {3.0, 1000.0}) {
                const GrowthState s = grow(quick(method, distribution, temperature, 20));
                const std::string what = std::string(to_string(method)) + " " +
                                         std::string(to_string(distribution)) + " " +
                                         std::to_string(temperature);
                EXPECT_EQ(s.phase, GrowthPhase::complete) << what;
                EXPECT_EQ(s.particles.size(), 20u) << what;
                EXPECT_EQ(s.collisions.size(), s.collisions_total()) << what;
                EXPECT_TRUE(is_connected(s.particles)) << what;
                EXPECT_TRUE(all_finite(s.particles)) << what;
                EXPECT_GT(s.relax_steps_done, 0u) << what;
                // Centred on the centre of mass, at rest up to the relaxation's jitter.
                EXPECT_LT(norm(centre_of_mass(s.particles)), 1e-12) << what;
                for (const CollisionRecord& r : s.collisions) {
                    EXPECT_GT(r.projectile_radius_cm, 0.0) << what;
                    if (method == GrowthMethod::collision) {
                        EXPECT_GT(r.speed_cm_s, 0.0) << what;
                        EXPECT_GT(r.steps, 0u) << what;
                    }
                }
                if (distribution == RadiusDistribution::lognormal) {
                    const auto [lo, hi] = s.particles.radius_range();
                    EXPECT_LT(lo, hi) << what;
                }
            }
        }
    }
}

// Sticking without relaxation: every new monomer is tangent to the one it hit
// and touches nothing else, so ANC = 2(N − 1)/N exactly.
TEST(Growth, SequentialStickingIsExactlyTangent) {
    for (const RadiusDistribution distribution :
         {RadiusDistribution::constant, RadiusDistribution::lognormal}) {
        GrowthParameters p = quick(GrowthMethod::sticking, distribution, 3.0, 60, 5);
        p.relax = false;
        const GrowthState s = grow(p);
        const ParticleState& m = s.particles;
        std::size_t contacts = 0;
        for (std::size_t j = 1; j < m.size(); ++j) {
            // Monomer j (added after monomers 0..j−1) touches exactly one earlier one.
            std::size_t touching = 0;
            for (std::size_t i = 0; i < j; ++i) {
                const double ratio =
                    norm(m.position(j) - m.position(i)) / (m.radius_cm[i] + m.radius_cm[j]);
                EXPECT_GE(ratio, 1.0 - 1e-12);
                touching += ratio < 1.0 + 1e-12;
            }
            EXPECT_EQ(touching, 1u) << "monomer " << j;
            contacts += touching;
        }
        const double n = static_cast<double>(m.size());
        EXPECT_DOUBLE_EQ(2.0 * static_cast<double>(contacts) / n, 2.0 * (n - 1) / n);
    }
}

ForceLoopOptions forced_threads(int threads) {
    ForceLoopOptions o;
    o.threads = threads;
    o.pairs_per_chunk = 16;
    o.min_pairs_for_threads = 0;
    return o;
}

// Same seed: identical results for 1 and 2 threads (work split into many
// chunks so the threads really share the force loop); another seed differs.
/// The reproducibility and resume tests run with both accuracy profiles.
class GrowthProfiles : public ::testing::TestWithParam<Profile> {};

INSTANTIATE_TEST_SUITE_P(Profiles, GrowthProfiles, ::testing::Values(Profile::paper, Profile::fast),
                         [](const ::testing::TestParamInfo<Profile>& param) {
                             return std::string(to_string(param.param));
                         });

TEST_P(GrowthProfiles, ResultsDependOnTheSeedOnlyNotOnThreads) {
    GrowthParameters p = quick(GrowthMethod::collision, RadiusDistribution::lognormal, 30.0, 7, 42);
    p.physics.settle_time_s = 1e-5;
    apply_profile(p.physics, GetParam());
    GrowthControl one;
    one.force_loop = forced_threads(1);
    GrowthControl two;
    two.force_loop = forced_threads(DUSTGROW_TEST_THREADS);
    const GrowthState a = grow(p, one);
    const GrowthState b = grow(p, two);
    expect_identical(a, b);
    // Through files too: written, read back, still identical.
    const std::string dir = testing::fresh_directory("reproducible");
    write_growth_file(dir + "/a.h5", a, {1, 0.0});
    write_growth_file(dir + "/b.h5", b, {2, 0.0});
    expect_identical(read_growth_file(dir + "/a.h5"), read_growth_file(dir + "/b.h5"));
    GrowthParameters other = p;
    other.seed = 43;
    const GrowthState c = grow(other, one);
    EXPECT_NE(c.particles.x[5], a.particles.x[5]);
    EXPECT_NE(c.collisions[0].speed_cm_s, a.collisions[0].speed_cm_s);
}

// A collision's integration advanced a few steps at a time (the resumable
// state machine an engine with many collisions in flight drives) is the
// integration run in one go, bit for bit, for any split.
TEST_P(GrowthProfiles, CollisionsAdvancedInChunksAreTheSame) {
    GrowthParameters p = quick(GrowthMethod::collision, RadiusDistribution::lognormal, 30.0, 7, 5);
    p.physics.settle_time_s = 1e-5;
    apply_profile(p.physics, GetParam());
    const GrowthState whole = grow(p, GrowthControl{});
    std::uint64_t steps = 0;
    for (const CollisionRecord& c : whole.collisions) {
        steps += c.steps;
    }
    ASSERT_GT(steps, 5000u);
    for (const std::uint64_t chunk : {std::uint64_t{1}, std::uint64_t{7}, std::uint64_t{1000}}) {
        GrowthControl control;
        control.advance_steps = chunk;
        expect_identical(whole, grow(p, control));
    }
}

// The batched engine (issue 17) grows the same aggregate however its
// collisions' steps are split and when stopped after K collisions, written,
// read back and continued; it draws the CPU engine's projectiles, and its
// identity says which engine grew it.
TEST_P(GrowthProfiles, BatchedEngineGrowthsAreReproducibleAndResumable) {
    GrowthParameters p = quick(GrowthMethod::collision, RadiusDistribution::lognormal, 30.0, 6, 5);
    p.physics.settle_time_s = 1e-5;
    apply_profile(p.physics, GetParam());
    GrowthParameters batched = p;
    batched.physics.engine = Engine::batched;
    const GrowthState whole = grow(batched);
    ASSERT_EQ(whole.phase, GrowthPhase::complete);
    ASSERT_EQ(whole.collisions.size(), 4u);
    EXPECT_TRUE(is_connected(whole.particles));
    for (const std::uint64_t chunk : {std::uint64_t{7}, std::uint64_t{1000}}) {
        GrowthControl control;
        control.advance_steps = chunk;
        expect_identical(whole, grow(batched, control));
    }
    const std::string dir =
        testing::fresh_directory("batched-" + std::string(to_string(GetParam())));
    GrowthState state = start_growth(batched);
    GrowthControl control;
    control.stop_after_collisions = 2;
    control.checkpoint = [&](const GrowthState& s) { write_growth_file(dir + "/c.h5", s, {}); };
    ASSERT_EQ(continue_growth(state, control), GrowthStatus::stopped);
    GrowthState resumed = read_growth_file(dir + "/c.h5");
    EXPECT_EQ(resumed.parameters.physics.engine, Engine::batched);
    control.stop_after_collisions.reset();
    ASSERT_EQ(continue_growth(resumed, control), GrowthStatus::complete);
    expect_identical(whole, resumed);
    // The CPU engine draws the same first projectile (the draws are keyed
    // without the engine); the identities differ by the engine line only.
    const GrowthState cpu = grow(p);
    EXPECT_EQ(cpu.collisions[0].projectile_radius_cm, whole.collisions[0].projectile_radius_cm);
    EXPECT_EQ(cpu.collisions[0].speed_cm_s, whole.collisions[0].speed_cm_s);
    EXPECT_EQ(draw_identity(p), draw_identity(batched));
    EXPECT_NE(task_identity(p), task_identity(batched));
    EXPECT_NE(canonical_text(batched).find("\nengine = batched\n"), std::string::npos);
    EXPECT_EQ(canonical_text(p).find("engine"), std::string::npos);
}

// Growths held in flight together on one batched engine (GrowthBatch): each
// is the growth alone, bit for bit, for any company, number and split of the
// steps; a growth that throws (a numerical failure after 3 halvings) ends
// alone and the others finish; a growth stopped in the batch resumes alone.
TEST(GrowthBatch, EachGrowthInFlightIsTheGrowthAlone) {
    std::vector<GrowthParameters> all;
    for (std::uint32_t k = 0; k < 5; ++k) {
        GrowthParameters p =
            quick(GrowthMethod::collision,
                  k % 2 == 0 ? RadiusDistribution::constant : RadiusDistribution::lognormal,
                  k % 3 == 0 ? 3.0 : 1000.0, 4 + k % 3, 20 + k);
        p.physics.settle_time_s = k % 3 == 0 ? 1e-5 : 3e-6;
        if (k == 3) {
            apply_profile(p.physics, Profile::fast);
        }
        p.physics.engine = Engine::batched;
        all.push_back(p);
    }
    std::vector<GrowthState> alone;
    for (const GrowthParameters& p : all) {
        alone.push_back(grow(p));
    }
    for (const std::uint64_t steps : {std::uint64_t{1000}, std::uint64_t{16384}}) {
        for (const std::size_t count : {std::size_t{1}, all.size()}) {
            GrowthBatch batch(BatchBackend::host, steps);
            std::vector<GrowthState> states;
            states.reserve(count);
            const GrowthControl control;
            for (std::size_t k = 0; k < count; ++k) {
                states.push_back(start_growth(all[all.size() - count + k]));
            }
            for (GrowthState& s : states) {
                batch.add(s, control);
            }
            const std::vector<GrowthBatch::Outcome> outcomes = batch.run();
            ASSERT_EQ(outcomes.size(), count);
            if (count > 1) {
                EXPECT_GT(batch.most_in_flight(), 1u); // they really shared the batch
            }
            for (std::size_t k = 0; k < count; ++k) {
                SCOPED_TRACE("growth " + std::to_string(k) + " of " + std::to_string(count) + ", " +
                             std::to_string(steps) + " steps a round");
                ASSERT_FALSE(outcomes[k].error);
                EXPECT_EQ(outcomes[k].status, GrowthStatus::complete);
                expect_identical(alone[all.size() - count + k], states[k]);
            }
        }
    }
    // Two in flight at a time, each next one added as one ends (a worker's
    // refill): every growth as alone.
    {
        GrowthBatch batch(BatchBackend::host, 4096);
        std::vector<GrowthState> states;
        states.reserve(all.size());
        const GrowthControl control;
        std::vector<std::size_t> finished;
        batch.on_finished = [&](std::size_t k, const GrowthBatch::Outcome& outcome) {
            EXPECT_FALSE(outcome.error);
            finished.push_back(k);
            if (states.size() < all.size()) {
                states.push_back(start_growth(all[states.size()]));
                batch.add(states.back(), control);
            }
        };
        for (std::size_t k = 0; k < 2; ++k) {
            states.push_back(start_growth(all[k]));
            batch.add(states.back(), control);
        }
        const std::vector<GrowthBatch::Outcome> outcomes = batch.run();
        ASSERT_EQ(outcomes.size(), all.size());
        EXPECT_EQ(finished.size(), all.size());
        for (std::size_t k = 0; k < all.size(); ++k) {
            SCOPED_TRACE("refilled growth " + std::to_string(k));
            expect_identical(alone[k], states[k]);
        }
    }
    // One growth that fails numerically (a step far too long, 3 halvings
    // do not save it) among others that finish.
    GrowthParameters doomed = all[0];
    doomed.physics.dt_factor = 20.0; // an unstable step still after 3 halvings
    GrowthBatch batch;
    std::vector<GrowthState> states = {start_growth(all[0]), start_growth(doomed),
                                       start_growth(all[2])};
    const GrowthControl control;
    for (GrowthState& s : states) {
        batch.add(s, control);
    }
    const std::vector<GrowthBatch::Outcome> outcomes = batch.run();
    ASSERT_TRUE(outcomes[1].error);
    EXPECT_THROW(std::rethrow_exception(outcomes[1].error), NumericalError);
    ASSERT_FALSE(outcomes[0].error);
    ASSERT_FALSE(outcomes[2].error);
    expect_identical(alone[0], states[0]);
    expect_identical(alone[2], states[2]);
    // A CPU-engine growth is refused.
    GrowthState cpu =
        start_growth(quick(GrowthMethod::collision, RadiusDistribution::constant, 3.0, 4));
    EXPECT_THROW(batch.add(cpu, control), InputError);
    // Stopped after 2 collisions in the batch, continued alone.
    GrowthBatch stopping;
    GrowthControl two;
    two.stop_after_collisions = 2;
    GrowthState first = start_growth(all[4]);
    stopping.add(first, two);
    const std::vector<GrowthBatch::Outcome> stopped = stopping.run();
    ASSERT_FALSE(stopped[0].error);
    EXPECT_EQ(stopped[0].status, GrowthStatus::stopped);
    EXPECT_EQ(first.collisions.size(), 2u);
    EXPECT_EQ(continue_growth(first, GrowthControl{}), GrowthStatus::complete);
    expect_identical(alone[4], first);
}

// A step so long that every placement misses (the projectile passes
// through the target in a step) loops over placements: a stop request is
// heard between them, on either engine.
TEST(Growth, AStopIsHeardBetweenPlacementsThatAllMiss) {
    for (const Engine engine : {Engine::cpu, Engine::batched}) {
        GrowthParameters p =
            quick(GrowthMethod::collision, RadiusDistribution::constant, 3.0, 4, 20);
        p.physics.dt_factor = 40.0;
        p.physics.engine = engine;
        GrowthState state = start_growth(p);
        std::atomic<bool> stop{false};
        int polls = 0;
        GrowthControl control;
        control.stop_requested = &stop;
        control.poll = [&] { stop = ++polls >= 50; };
        int misses = 0;
        control.on_event = [&](std::uint32_t, const std::string& event) {
            misses += event.find("placement missed") != std::string::npos;
        };
        EXPECT_EQ(continue_growth(state, control), GrowthStatus::stopped);
        EXPECT_GE(misses, 45);
        EXPECT_TRUE(state.collisions.empty());
    }
}

void resume_after_a_stop(Profile profile, Engine engine);

// Stopped after K collisions, saved, read back and continued: bit-identical
// to the uninterrupted growth. The same for a stop during the relaxation.
// On both engines (the batched one relaxes on the engine too, resumed from
// the saved step: its history table rebuilt from the saved contacts).
TEST_P(GrowthProfiles, ResumeAfterAStopIsBitIdentical) {
    for (const Engine engine : {Engine::cpu, Engine::batched}) {
        SCOPED_TRACE(std::string("engine ") + std::string(to_string(engine)));
        resume_after_a_stop(GetParam(), engine);
    }
}

void resume_after_a_stop(Profile profile, Engine engine) {
    const std::string dir = testing::fresh_directory("resume-" + std::string(to_string(profile)) +
                                                     "-" + std::string(to_string(engine)));
    GrowthParameters p = quick(GrowthMethod::collision, RadiusDistribution::lognormal, 3.0, 10, 7);
    p.physics.relax_time_s = 1e-4;
    apply_profile(p.physics, profile);
    p.physics.engine = engine;
    const GrowthState reference = grow(p);

    GrowthState state = start_growth(p);
    GrowthControl control;
    control.stop_after_collisions = 4;
    control.checkpoint = [&](const GrowthState& s) {
        write_growth_file(dir + "/c.h5", s, {});
        if (s.phase == GrowthPhase::relaxing && s.relax_steps_done == 0) {
            // The checkpoint taken at the switch to relaxing, kept aside.
            write_growth_file(dir + "/switch.h5", s, {});
        }
    };
    ASSERT_EQ(continue_growth(state, control), GrowthStatus::stopped);
    GrowthState resumed = read_growth_file(dir + "/c.h5");
    ASSERT_EQ(resumed.collisions.size(), 4u);
    control.stop_after_collisions.reset();
    // Stop again part way through the relaxation: 20 stop checks (of 1024
    // steps each) after the last collision, early enough for both profiles.
    std::atomic<bool> stop{false};
    control.stop_requested = &stop;
    bool relaxing_now = false;
    int polls = 0;
    control.on_collision = [&](const GrowthState& s, const CollisionRecord&) {
        relaxing_now = s.collisions_remaining() == 0;
    };
    control.poll = [&] {
        if (relaxing_now && ++polls == 20) {
            stop = true;
        }
    };
    control.relax_checkpoint_interval_s = 0.0;
    ASSERT_EQ(continue_growth(resumed, control), GrowthStatus::stopped);
    GrowthState relaxing = read_growth_file(dir + "/c.h5");
    ASSERT_EQ(relaxing.phase, GrowthPhase::relaxing);
    ASSERT_GT(relaxing.relax_steps_done, 0u);
    ASSERT_LT(relaxing.relax_steps_done, relaxing.relax_steps_total);
    stop = false;
    control.poll = nullptr;
    control.on_collision = nullptr;
    ASSERT_EQ(continue_growth(relaxing, control), GrowthStatus::complete);
    expect_identical(relaxing, reference);
    // Resumed from the checkpoint at the switch to relaxing: the same again.
    GrowthState from_switch = read_growth_file(dir + "/switch.h5");
    ASSERT_EQ(from_switch.phase, GrowthPhase::relaxing);
    ASSERT_EQ(from_switch.relax_steps_done, 0u);
    control.checkpoint = nullptr;
    ASSERT_EQ(continue_growth(from_switch, control), GrowthStatus::complete);
    expect_identical(from_switch, reference);
}

// accuracy.md's stability cases for whole growths under the fast profile:
// stiff and soft springs (dt follows k), the hottest gas with the widest
// radii, each a complete, connected, finite aggregate or a named failure.
TEST(Growth, FastProfileSurvivesTheStabilityCases) {
    struct Case {
        const char* name;
        RadiusDistribution distribution;
        double temperature, stiffness_factor;
    };
    const Case cases[] = {
        {"stiffness x100", RadiusDistribution::constant, 3.0, 100.0},
        {"stiffness x0.01", RadiusDistribution::constant, 3.0, 0.01},
        {"1000 K lognormal", RadiusDistribution::lognormal, 1000.0, 1.0},
        {"3 K lognormal", RadiusDistribution::lognormal, 3.0, 1.0},
    };
    for (const Case& c : cases) {
        GrowthParameters p = quick(GrowthMethod::collision, c.distribution, c.temperature, 8, 5);
        apply_profile(p.physics, Profile::fast);
        // The paper's windows: the early end rule has something to cut.
        p.physics.settle_time_s = paper_profile().settle_time_s;
        p.physics.relax_time_s = 1e-3;
        p.physics.stiffness_const *= c.stiffness_factor;
        try {
            GrowthState s = start_growth(p);
            ASSERT_EQ(continue_growth(s, {}), GrowthStatus::complete) << c.name;
            EXPECT_EQ(s.particles.size(), 8u) << c.name;
            EXPECT_TRUE(is_connected(s.particles)) << c.name;
            EXPECT_TRUE(all_finite(s.particles)) << c.name;
            const auto [r_min, r_max] = s.particles.radius_range();
            std::printf("%-18s complete, r %.3g..%.3g cm\n", c.name, r_min, r_max);
        } catch (const NumericalError& e) {
            EXPECT_NE(std::string(e.what()).find("numerical failure"), std::string::npos) << c.name;
            std::printf("%-18s named error: %s\n", c.name, e.what());
        }
    }
}

// A numerical failure is detected during the run and the collision redone
// with dt halved (recorded in the table); a failure that persists through
// three halvings is a named error, and nothing non-finite is ever saved.
TEST(Growth, NumericalFailuresAreRetriedThenNamed) {
    GrowthParameters p = quick(GrowthMethod::collision, RadiusDistribution::constant, 3.0, 6, 3);
    p.physics.dt_factor = 2.0; // unstable contacts: needs one halving
    // Every retry is reported as it happens, with the halvings so far and why.
    std::map<std::uint32_t, std::vector<std::uint32_t>> reported;
    std::map<std::uint32_t, std::uint64_t> failed_steps;
    GrowthControl control;
    control.on_retry = [&](std::uint32_t index, std::uint32_t halvings, std::uint64_t steps,
                           const std::string& failure) {
        reported[index].push_back(halvings);
        failed_steps[index] += steps;
        EXPECT_FALSE(failure.empty());
        EXPECT_GT(steps, 0u);
    };
    const GrowthState recovered = grow(p, control);
    for (const CollisionRecord& r : recovered.collisions) {
        EXPECT_GE(r.dt_retries, 1u);
        EXPECT_LE(r.dt_retries, 3u);
        std::vector<std::uint32_t> expected(r.dt_retries);
        std::iota(expected.begin(), expected.end(), 1u);
        EXPECT_EQ(reported[r.index], expected) << "collision " << r.index;
        // Every step is counted: the failed runs' steps as retried, the steps
        // of missed placements and ejected attempts as discarded.
        EXPECT_EQ(r.retried_steps, failed_steps[r.index]) << "collision " << r.index;
        EXPECT_EQ(r.discarded_steps > 0, r.misses + r.ejections > 0) << "collision " << r.index;
    }
    EXPECT_EQ(reported[0].size(), std::size_t{recovered.relax_dt_retries});
    EXPECT_EQ(recovered.relax_retried_steps, failed_steps[0]);
    EXPECT_TRUE(is_connected(recovered.particles));

    p.physics.dt_factor = 16.0; // still unstable after three halvings
    GrowthState state = start_growth(p);
    try {
        continue_growth(state, {});
        FAIL() << "no error";
    } catch (const NumericalError& e) {
        const std::string message = e.what();
        for (const char* part :
             {"collision 1", "projectile radius 1e-05 cm", "speed", "target radii", "3 halvings"}) {
            EXPECT_NE(message.find(part), std::string::npos) << message;
        }
    }
    // Through the command: exit status 1, and the file keeps the last good state.
    const std::string dir = testing::fresh_directory("failure");
    const auto r = testing::run_dustgrow("grow --n-monomers 6 --seed 3 --dt-factor 16 "
                                         "--settle-time-s 2e-5 --relax-time-s 2e-5 --out " +
                                         dir + "/f.h5");
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find("numerical failure in collision 1"), std::string::npos) << r.err;
    // ... after a warning for each halving, naming what failed.
    for (const char* part : {"collision 1: numerical failure (", "steps redone with dt / 2",
                             "steps redone with dt / 4", "steps redone with dt / 8"}) {
        EXPECT_NE(r.err.find(part), std::string::npos) << part << "\n" << r.err;
    }
    const GrowthState saved = read_growth_file(dir + "/f.h5");
    EXPECT_TRUE(all_finite(saved.particles));
    EXPECT_EQ(saved.collisions.size(), 0u);
}

// The final relaxation on the batched engine (its own force association)
// against the CPU engine's, from the same sticking aggregate (no collision
// before it): a stable one ends with the same contacts and positions within
// 1e-6 r0 (5e-8 r0 measured: the relaxation damps the round-off apart); an
// unstable one (dt × 16) fails at the same steps with the same E_low rise
// (to 1e-9 relative), is retried with dt halved 3 times and then named.
TEST(Growth, BatchedEngineRelaxesAsTheCpuEngineToRoundOff) {
    GrowthParameters p = quick(GrowthMethod::sticking, RadiusDistribution::constant, 3.0, 6, 3);
    for (const Friction friction : {Friction::clamped, Friction::coordinated}) {
        SCOPED_TRACE(std::string(to_string(friction)));
        GrowthParameters q = p;
        q.physics.friction = friction;
        GrowthParameters batched = q;
        batched.physics.engine = Engine::batched;
        const GrowthState cpu = grow(q);
        const GrowthState engine = grow(batched);
        ASSERT_EQ(cpu.particles.size(), engine.particles.size());
        EXPECT_EQ(cpu.relax_steps_done, engine.relax_steps_done);
        EXPECT_GT(engine.relax_steps_done, 0u);
        double largest = 0.0;
        for (std::size_t i = 0; i < cpu.particles.size(); ++i) {
            largest =
                std::max(largest, norm(cpu.particles.position(i) - engine.particles.position(i)));
        }
        EXPECT_LT(largest, 1e-6 * p.physics.radius_cm);
        // Not the CPU loop's bits: the engine ran it (sticking has no collision
        // before the relaxation, so nothing else could differ).
        EXPECT_GT(largest, 0.0);
        ASSERT_EQ(cpu.contacts.size(), engine.contacts.size());
        for (std::size_t k = 0; k < cpu.contacts.size(); ++k) {
            EXPECT_EQ(cpu.contacts[k].a, engine.contacts[k].a);
            EXPECT_EQ(cpu.contacts[k].b, engine.contacts[k].b);
        }
    }

    struct Retries {
        std::vector<std::uint64_t> steps;
        std::vector<double> rise_erg;
        std::string error;
    };
    const auto unstable = [](GrowthParameters q) {
        q.physics.dt_factor = 16.0;
        Retries r;
        GrowthControl control;
        control.on_retry = [&](std::uint32_t index, std::uint32_t halvings, std::uint64_t steps,
                               const std::string& failure) {
            EXPECT_EQ(index, 0u); // the relaxation
            EXPECT_EQ(halvings, r.steps.size() + 1);
            r.steps.push_back(steps);
            const std::size_t at = failure.find("E_low rose ");
            r.rise_erg.push_back(at == std::string::npos ? 0.0
                                                         : std::stod(failure.substr(at + 11)));
        };
        GrowthState state = start_growth(q);
        try {
            continue_growth(state, control);
        } catch (const NumericalError& e) {
            r.error = e.what();
        }
        return r;
    };
    GrowthParameters batched = p;
    batched.physics.engine = Engine::batched;
    const Retries a = unstable(p);
    const Retries b = unstable(batched);
    ASSERT_EQ(a.steps.size(), 3u);
    EXPECT_EQ(a.steps, b.steps);
    ASSERT_EQ(b.rise_erg.size(), 3u);
    EXPECT_GT(a.rise_erg[0], 0.0);
    EXPECT_NEAR(b.rise_erg[0], a.rise_erg[0], 1e-9 * a.rise_erg[0]);
    for (const std::string& error : {a.error, b.error}) {
        EXPECT_NE(error.find("numerical failure in the final relaxation at step"),
                  std::string::npos)
            << error;
        EXPECT_NE(error.find("after 3 halvings of dt: "), std::string::npos) << error;
        EXPECT_EQ(error.find(": step "), std::string::npos) << error; // the step named once
    }
}

// A collision growth's final relaxation with Friction::coordinated (its
// monomers with up to four contacts): the batched engine counts each
// monomer's contacts in its history table at every evaluation, the CPU loop
// in its previous list, and the two relaxations of the same state stay
// together to round-off growth. (The relaxation starts at rest, so its first
// evaluation has no friction; a collision's first evaluation, which has, is
// BatchCollisions.ACollisionsFirstEvaluationCountsTheContactsItStartsWith.)
TEST(Growth, BatchedCoordinatedRelaxationFollowsTheCpuEngine) {
    GrowthParameters p = quick(GrowthMethod::collision, RadiusDistribution::constant, 3.0, 6, 4);
    p.physics.settle_time_s = 1e-5;
    p.physics.friction = Friction::coordinated;
    // The state as the relaxation starts (the checkpoint taken then).
    std::optional<GrowthState> start;
    GrowthControl control;
    control.checkpoint = [&start](const GrowthState& s) {
        if (s.phase == GrowthPhase::relaxing && s.relax_steps_done == 0 && !start) {
            start = s;
        }
    };
    grow(p, control);
    ASSERT_TRUE(start.has_value());
    const GrowthState& before = *start;
    ASSERT_EQ(before.collisions.size(), 4u);
    std::size_t most = 0;
    for (std::size_t i = 0; i < before.particles.size(); ++i) {
        std::size_t n = 0;
        for (const Contact& c : before.contacts) {
            n += c.a == i || c.b == i ? 1 : 0;
        }
        most = std::max(most, n);
    }
    ASSERT_GE(most, 2u) << "no monomer with several contacts: the share plays no part";
    GrowthState cpu = before;
    GrowthState engine = before;
    engine.parameters.physics.engine = Engine::batched;
    ASSERT_EQ(continue_growth(cpu, {}), GrowthStatus::complete);
    ASSERT_EQ(continue_growth(engine, {}), GrowthStatus::complete);
    EXPECT_EQ(cpu.relax_steps_done, engine.relax_steps_done);
    double largest = 0.0;
    for (std::size_t i = 0; i < cpu.particles.size(); ++i) {
        largest = std::max(largest, norm(cpu.particles.position(i) - engine.particles.position(i)));
    }
    EXPECT_LT(largest, 1e-9 * p.physics.radius_cm);
    EXPECT_GT(largest, 0.0); // the engine ran it
}

/// Starts `dustgrow ARGS` in the background and returns its process id.
pid_t spawn(const std::string& arguments) {
    const pid_t pid = fork();
    if (pid == 0) {
        const std::string command =
            std::string("exec ") + DUSTGROW_EXECUTABLE + " " + arguments + " >/dev/null 2>&1";
        execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    return pid;
}

// SIGKILL at random instants (mid-collision and mid-relaxation), then the same
// command with --resume: bit-identical to an uninterrupted run. SIGTERM: exit
// status 3, resumable.
TEST_P(GrowthProfiles, ResumeAfterSigkillAndSigtermIsBitIdentical) {
    const std::string profile(to_string(GetParam()));
    const std::string dir = testing::fresh_directory("sigkill-" + profile);
    const std::string options = "--n-monomers 7 --distribution lognormal --seed 11 "
                                "--settle-time-s 5e-5 --relax-time-s 1e-4 --profile " +
                                profile + " --checkpoint-interval-s 0.05 --out ";
    const auto reference = testing::run_dustgrow("grow " + options + dir + "/reference.h5");
    ASSERT_EQ(reference.status, 0) << reference.err;
    const GrowthState expected = read_growth_file(dir + "/reference.h5");
    const double wall = expected.collisions.empty() ? 1.0 : [&] {
        double total = expected.relax_wall_s;
        for (const CollisionRecord& r : expected.collisions) {
            total += r.wall_s;
        }
        return total;
    }();

    RandomStream rng(2026, 12, 12, 0);
    for (int trial = 0; trial < 5; ++trial) {
        const std::string out = dir + "/killed" + std::to_string(trial) + ".h5";
        const pid_t pid = spawn("grow " + options + out);
        const auto delay = std::chrono::duration<double>(rng.uniform(0.05, 0.95) * wall);
        std::this_thread::sleep_for(delay);
        kill(pid, SIGKILL);
        testing::wait_for_exit(pid);
        const auto resumed = testing::run_dustgrow("grow --resume " + options + out);
        ASSERT_EQ(resumed.status, 0) << resumed.err;
        expect_identical(read_growth_file(out), expected);
    }

    const std::string out = dir + "/terminated.h5";
    const pid_t pid = spawn("grow " + options + out);
    // After its first checkpoint: its signal handlers are in place.
    ASSERT_TRUE(testing::wait_for_file(out));
    std::this_thread::sleep_for(std::chrono::duration<double>(0.25 * wall));
    const auto sent = std::chrono::steady_clock::now();
    kill(pid, SIGTERM);
    const int status = testing::wait_for_exit(pid);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
        GTEST_SKIP() << "the run finished before SIGTERM arrived";
    }
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 3);
    EXPECT_LT(seconds, 30.0);
    const auto resumed = testing::run_dustgrow("grow --resume " + options + out);
    ASSERT_EQ(resumed.status, 0) << resumed.err;
    expect_identical(read_growth_file(out), expected);
}

// A relaxation spans ~1e8 steps (~1e5 energy windows). On a lognormal
// aggregate the first wave's model let E_low creep up linearly (~5e-22 erg
// per step, ~4e-14 erg over a relaxation: far above ε) where friction met the
// step-to-step chatter of the literal switch and friction. With the clamped
// discrete forms the fitted trend of E_low, extrapolated over the whole
// relaxation, stays below ε; the literal ones on the same aggregate (both
// with the rolling couple) still creep past it, so the chatter is the creep
// and the fit can see it.
TEST(ModelRevision, NoEnergyCreepOverALognormalRelaxation) {
    GrowthParameters p;
    p.distribution = RadiusDistribution::lognormal;
    p.n_monomers = 12;
    p.seed = 2;
    p.physics.settle_time_s = 5e-5;
    GrowthState state = start_growth(p);
    GrowthControl control;
    control.stop_after_collisions = 9;
    ASSERT_EQ(continue_growth(state, control), GrowthStatus::stopped);
    ParticleState start = state.particles;
    for (std::size_t i = 0; i < start.size(); ++i) {
        start.set_velocity(i, {});
        start.set_spin(i, {});
    }
    const auto [r_min, r_max] = start.radius_range();
    const double tolerance = 1e-3 * contact_binding_energy_erg(p.physics, r_min);
    double extrapolated[2] = {};
    for (const Hysteresis hysteresis : {Hysteresis::clamped, Hysteresis::literal}) {
        PhysicsParameters physics = p.physics;
        physics.hysteresis = hysteresis;
        physics.friction =
            hysteresis == Hysteresis::literal ? Friction::literal : Friction::clamped;
        const StiffnessAndStep springs = stiffness_and_step(physics, r_min, r_max, 1.0);
        System system(start, pair_coefficients(physics, springs), springs.dt_s, {}, state.contacts);
        system.prepare();
        // E_low at every check of 400 windows; the trend is fitted over the
        // second half, after the transient of the start from rest.
        constexpr int windows = 400;
        std::vector<double> energy;
        for (int w = 0; w < windows; ++w) {
            for (std::uint64_t k = 0; k < FailureWatch::energy_window; ++k) {
                system.step();
            }
            energy.push_back(system.energy().lower_bound());
        }
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        const double n = windows / 2;
        for (int w = windows / 2; w < windows; ++w) {
            const double x = static_cast<double>(w) * FailureWatch::energy_window;
            const double y = energy[w] - energy[windows / 2];
            sx += x;
            sy += y;
            sxx += x * x;
            sxy += x * y;
        }
        const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        const double relaxation_steps = std::ceil(p.physics.relax_time_s / springs.dt_s);
        extrapolated[hysteresis == Hysteresis::literal] = slope * relaxation_steps;
        std::printf("%s: E_low trend %.3e erg/step, x %.3g relaxation steps = %.3e erg "
                    "(tolerance %.3e erg)\n",
                    std::string(to_string(hysteresis)).c_str(), slope, relaxation_steps,
                    slope * relaxation_steps, tolerance);
    }
    EXPECT_LT(extrapolated[0], tolerance);
    EXPECT_GT(extrapolated[1], tolerance);
}

// Issue 14, item 7: lognormal radii with σ = 3 (~1e-14 … 1e-8 cm), sticking
// and a 1e-13 s relaxation, the six tasks of a campaign with seed 1. The
// last failed for good (three halvings of dt, each creating more: "E_low rose
// 6.8e-52 erg above its running minimum -4.6e-38 erg; tolerance 6.6e-52
// erg"): its monomer of 7.5e-13 cm, placed on one of 7e-10 cm with an
// overlap of ~1 ulp of its coordinate, is pushed by its spring while x += v Δt
// rounds to no change. That is rounding of the integration, which the rule
// now counts (W, FailureWatch); every task completes, and the rise the old
// rule failed on is what W says rounding created.
TEST(ModelRevision, ExtremeRadiiDoNotFailOnRounding) {
    const std::uint64_t seeds[] = {6876241479410831394ull,  17448681356467297798ull,
                                   4355135846245576022ull,  8970162533349399151ull,
                                   14630795039733465759ull, 17780007396621594784ull};
    for (const std::uint64_t seed : seeds) {
        GrowthParameters p;
        p.method = GrowthMethod::sticking;
        p.distribution = RadiusDistribution::lognormal;
        p.temperature_K = 1.0;
        p.n_monomers = 6;
        p.seed = seed;
        p.physics.lognormal_sigma = 3.0;
        p.physics.relax_time_s = 1e-13;
        GrowthState state = start_growth(p);
        ASSERT_NO_THROW(continue_growth(state, {})) << "seed " << seed;
        const EnergyWatch& watch = state.relax_energy;
        const auto [r_min, r_max] = state.particles.radius_range();
        const double binding = 1e-3 * contact_binding_energy_erg(p.physics, r_min);
        const double old_floor = std::max(binding, 64.0 * 0x1p-52 * std::abs(watch.minimum_erg));
        std::printf("seed %llu: radii %.2e … %.2e cm, %u dt retries; largest rise of E_low "
                    "%.3e erg, rounding of the integration W %.3e erg, 1e-3 |U(h_min)| %.3e "
                    "erg, 64 ulp of E_low %.3e erg\n",
                    static_cast<unsigned long long>(seed), r_min, r_max, state.relax_dt_retries,
                    watch.largest_rise_erg, watch.rounding_work_erg, binding,
                    64.0 * 0x1p-52 * std::abs(watch.minimum_erg));
        EXPECT_EQ(state.phase, GrowthPhase::complete);
        if (seed == seeds[5]) {
            EXPECT_EQ(state.relax_dt_retries, 0u);
            EXPECT_GT(watch.largest_rise_erg, 100.0 * old_floor);
            EXPECT_NEAR(watch.largest_rise_erg, watch.rounding_work_erg,
                        1e-3 * watch.rounding_work_erg);
        }
    }
}

/// The files of model revision 1 (tests/data/first-wave, written by the first
/// wave's code) and a fresh directory holding copies of them.
std::string first_wave_copy(const std::string& name) {
    const std::string dir = testing::fresh_directory(name);
    const std::string command = "cp " DUSTGROW_SOURCE_DIR "/tests/data/first-wave/* '" + dir + "'";
    EXPECT_EQ(std::system(command.c_str()), 0);
    return dir;
}

// Files of the first wave read back as model revision 1 (their task identity
// holds, so their canonical text is unchanged); they never resume with this
// code, which names the revisions; and the same parameters draw the same
// projectiles as they did (the draw identity leaves the model lines out), so
// old and new results can be compared collision by collision.
TEST(ModelRevision, FirstWaveFilesAreReadComparedAndNeverResumed) {
    const std::string dir = first_wave_copy("first_wave_growth");
    const std::string file = dir + "/first-wave-growing.h5";
    const GrowthState old = read_growth_file(file);
    EXPECT_EQ(old.parameters.physics.model_revision, 1u);
    EXPECT_EQ(old.parameters.physics.hysteresis, Hysteresis::literal);
    EXPECT_EQ(canonical_text(old.parameters).find("model_revision"), std::string::npos);
    ASSERT_EQ(old.collisions.size(), 1u);

    GrowthParameters p;
    p.distribution = RadiusDistribution::lognormal;
    p.n_monomers = 4;
    p.seed = 1;
    p.temperature_K = 3.0;
    p.physics.settle_time_s = 2e-5;
    p.physics.relax_time_s = 1e-5;
    EXPECT_NE(task_identity(p), task_identity(old.parameters));
    EXPECT_EQ(draw_identity(p), task_identity(old.parameters));
    const std::string difference =
        parameter_difference(canonical_text(old.parameters), canonical_text(p));
    EXPECT_NE(difference.find("model_revision = 2"), std::string::npos) << difference;
    EXPECT_NE(difference.find("model revision 1"), std::string::npos) << difference;

    GrowthState now = start_growth(p);
    GrowthControl control;
    control.stop_after_collisions = 1;
    ASSERT_EQ(continue_growth(now, control), GrowthStatus::stopped);
    const CollisionRecord& a = old.collisions[0];
    const CollisionRecord& b = now.collisions[0];
    EXPECT_EQ(a.projectile_radius_cm, b.projectile_radius_cm);
    EXPECT_EQ(a.speed_cm_s, b.speed_cm_s);
    EXPECT_EQ(a.offset_1_cm, b.offset_1_cm);
    EXPECT_EQ(a.offset_2_cm, b.offset_2_cm);
    EXPECT_EQ(a.attempts, b.attempts);
    // The physics changed: the trajectories differ.
    EXPECT_NE(old.particles.x, now.particles.x);

    // The library never continues it either.
    GrowthState copy = old;
    EXPECT_THROW(continue_growth(copy, {}), InputError);

    const std::string before = testing::read_file(file);
    const auto r = testing::run_dustgrow(
        "grow --resume --n-monomers 4 --distribution lognormal --seed 1 --temperature-K 3 "
        "--settle-time-s 2e-5 --relax-time-s 1e-5 --out " +
        file);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("model revision 1"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("model_revision"), std::string::npos) << r.err;
    EXPECT_EQ(testing::read_file(file), before);
    // Reading for measurement still works.
    const auto m = testing::run_dustgrow("measure --allow-checkpoints --metrics anc " + file);
    EXPECT_EQ(m.status, 0) << m.err;
}

// A campaign archive and ledger of the first wave are refused, untouched,
// with the revisions named.
TEST(ModelRevision, FirstWaveCampaignIsNotExtended) {
    const std::string dir = first_wave_copy("first_wave_campaign");
    const std::string archive = testing::read_file(dir + "/first-wave.h5");
    const std::string ledger = testing::read_file(dir + "/first-wave.h5.ledger");
    const auto r = testing::run_dustgrow("campaign run " + dir + "/first-wave.toml --archive " +
                                         dir + "/first-wave.h5");
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("model revision 1"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("model_revision = 2"), std::string::npos) << r.err;
    EXPECT_EQ(testing::read_file(dir + "/first-wave.h5"), archive);
    EXPECT_EQ(testing::read_file(dir + "/first-wave.h5.ledger"), ledger);
    // Its summary and status (from the first wave's ledger format) are still read.
    const auto summary = testing::run_dustgrow("campaign summary " + dir + "/first-wave.h5");
    EXPECT_EQ(summary.status, 0) << summary.err;
    const auto status = testing::run_dustgrow("campaign status " + dir + "/first-wave.h5");
    EXPECT_EQ(status.status, 0) << status.err;
    EXPECT_NE(status.out.find("tasks: 1 done, 0 failed, 0 running, 0 pending, of 1"),
              std::string::npos)
        << status.out;
    EXPECT_NE(summary.out.find("collision  constant     3        1000     1"), std::string::npos)
        << summary.out;
}

} // namespace
} // namespace dustgrow
