// SPDX-License-Identifier: GPL-3.0-or-later
// Placed collisions on the batched engine (issue 17): each collision's
// events and end state in batches of 1, 7 and 64 of mixed sizes and phases
// are those of the same collision run alone, bit for bit, however the steps
// are split; the events are the ones the CPU path names (a miss, an overlap
// failure, the settle window, the early end); the CUDA back end equals the
// host's where a GPU is present and is a clear error where it is not.
#include "dustgrow/core/error.hpp"
#include "dustgrow/core/random.hpp"
#include "dustgrow/dem/system.hpp"
#include "dustgrow/growth/batch_collisions.hpp"
#include "dustgrow/growth/sampling.hpp"
#include "dustgrow/growth/settling.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include "bits.hpp"
#include "clusters.hpp"
#include "placed_collisions.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace dustgrow {
namespace {

using testing::Aim;
using testing::placed;
using testing::same_bits;
using testing::scenes;
using testing::short_windows;

BatchCollisionRun alone(const BatchCollisionSetup& setup) {
    BatchCollisions batch;
    batch.add(setup);
    batch.advance(std::numeric_limits<std::uint64_t>::max());
    EXPECT_TRUE(batch.ended(0));
    return batch.run(0);
}

/// The run as it stands right after its first evaluation.
BatchCollisionRun alone_snapshot(const BatchCollisionSetup& setup) {
    BatchCollisions batch;
    batch.add(setup);
    return batch.snapshot(0);
}

void expect_same(const BatchCollisionRun& a, const BatchCollisionRun& b, const std::string& what) {
    SCOPED_TRACE(what);
    EXPECT_EQ(a.end, b.end);
    EXPECT_EQ(a.failure, b.failure);
    EXPECT_EQ(a.steps, b.steps);
    EXPECT_EQ(a.first_contact_step, b.first_contact_step);
    EXPECT_EQ(std::memcmp(&a.contact_travel_cm, &b.contact_travel_cm, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&a.energy_change_erg, &b.energy_change_erg, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&a.energy_rise_erg, &b.energy_rise_erg, sizeof(double)), 0);
    const ParticleState& p = a.particles;
    const ParticleState& q = b.particles;
    for (const auto member :
         {&ParticleState::x, &ParticleState::y, &ParticleState::z, &ParticleState::vx,
          &ParticleState::wz, &ParticleState::fx, &ParticleState::ty}) {
        EXPECT_TRUE(same_bits(p.*member, q.*member));
    }
    ASSERT_EQ(a.contacts.size(), b.contacts.size());
    for (std::size_t k = 0; k < a.contacts.size(); ++k) {
        EXPECT_EQ(a.contacts[k].a, b.contacts[k].a);
        EXPECT_EQ(a.contacts[k].b, b.contacts[k].b);
        EXPECT_EQ(a.contacts[k].distance_cm, b.contacts[k].distance_cm);
    }
}

TEST(BatchCollisions, EachCollisionInABatchIsTheCollisionAloneForAnySplitOfTheSteps) {
    const std::vector<BatchCollisionSetup> all = scenes(64);
    std::vector<BatchCollisionRun> single;
    for (const BatchCollisionSetup& s : all) {
        single.push_back(alone(s));
    }
    // The scenes cover every end and the early end rule's closing.
    int settled = 0, missed = 0, failed = 0, early = 0;
    for (std::size_t k = 0; k < all.size(); ++k) {
        const BatchCollisionRun& r = single[k];
        settled += r.end == BatchRunEnd::settled;
        missed += r.end == BatchRunEnd::missed;
        failed += r.end == BatchRunEnd::failed;
        early += r.end == BatchRunEnd::settled && all[k].physics.settle_energy_fraction > 0.0 &&
                 r.steps - r.first_contact_step < all[k].settle_steps;
    }
    EXPECT_GE(settled, 30);
    EXPECT_GE(missed, 5);
    EXPECT_GE(failed, 3);
    EXPECT_GE(early, 2);
    // Batches of 7 (with B systems added in reverse) and of 64 (its systems
    // stepped and their energies computed on 2 threads), advanced in chunks of 1, 37 and 1000
    // steps: every collision as alone.
    for (const std::uint64_t chunk : {std::uint64_t{1}, std::uint64_t{37}, std::uint64_t{1000}}) {
        for (const std::size_t b : {std::size_t{7}, std::size_t{64}}) {
            if (chunk == 1 && b == 64) {
                continue; // the slowest split on the largest batch adds nothing
            }
            BatchCollisions batch;
            if (b == 64) {
                batch.set_threads(2);
            }
            std::vector<std::size_t> order;
            for (std::size_t k = 0; k < b; ++k) {
                order.push_back(b == 7 ? b - 1 - k : k);
                batch.add(all[order.back()]);
            }
            std::uint64_t rounds = 0;
            bool all_ended = false;
            while (!all_ended) {
                batch.advance(chunk);
                ++rounds;
                all_ended = true;
                for (std::uint32_t k = 0; k < b; ++k) {
                    all_ended = all_ended && batch.ended(k);
                }
                ASSERT_LT(rounds, 10'000'000u);
            }
            for (std::uint32_t k = 0; k < b; ++k) {
                expect_same(single[order[k]], batch.run(k),
                            "batch of " + std::to_string(b) + ", chunk " + std::to_string(chunk) +
                                ", collision " + std::to_string(order[k]));
            }
        }
    }
}

// E_low on the engine (batch_monomer_energy(): its own association and
// portable_log()) against the CPU path's energy_breakdown() with glibc's log,
// on every scene (both radius distributions, the cut-off with the exact
// projectile, contacts at the start) and after a few hundred steps.
TEST(BatchCollisions, TheEnginesELowIsTheCpuPathsToRoundOff) {
    const std::vector<BatchCollisionSetup> all = scenes(64);
    int with_contacts = 0;
    int culled = 0;
    for (std::size_t k = 0; k < all.size(); ++k) {
        SCOPED_TRACE("scene " + std::to_string(k));
        BatchCollisions batch;
        batch.add(all[k]);
        for (const std::uint64_t steps : {std::uint64_t{0}, std::uint64_t{300}}) {
            if (steps != 0) {
                batch.advance(steps);
                if (batch.ended(0)) {
                    break;
                }
            }
            const BatchCollisionRun now = batch.snapshot(0);
            const EnergyBreakdown cpu =
                energy_breakdown(now.particles, all[k].coefficients, now.contacts);
            // The engine's E_low at this state: its start (steps 0), or what
            // the watch judged at the pause the step limit made (a fresh batch
            // started from this state measures it).
            BatchCollisionSetup again = all[k];
            again.particles = now.particles;
            BatchCollisions fresh;
            fresh.add(again);
            const double engine = fresh.snapshot(0).energy.start_erg;
            const double scale = cpu.lower_bound_magnitude();
            EXPECT_NEAR(engine, cpu.lower_bound(), 1e-14 * scale)
                << "after " << steps << " steps; E_low " << cpu.lower_bound() << ", its scale "
                << scale;
            with_contacts += now.contacts.empty() ? 0 : 1;
            culled += all[k].coefficients.vdw_cutoff_radii > 0.0 ? 1 : 0;
        }
    }
    EXPECT_GE(with_contacts, 10);
    EXPECT_GE(culled, 10);
}

// Friction::coordinated at a collision's first evaluation: the contact
// counts come from the history the collision starts with (the target's
// contacts), on the engine as on the CPU path's System, which agree to
// round-off; without that history the engine's forces are another's.
TEST(BatchCollisions, ACollisionsFirstEvaluationCountsTheContactsItStartsWith) {
    int shared = 0;
    for (std::size_t k = 0; k < 12; ++k) {
        BatchCollisionSetup setup =
            placed(300 + k, 5 + k % 5, 30.0, Aim::at_target, short_windows(), k % 2 == 1);
        setup.coefficients.friction = Friction::coordinated;
        // The target slips on itself (a collision's start after the last
        // one's settle window; at rest, friction would play no part).
        ParticleState& p = setup.particles;
        RandomStream rng(k, 7, 0, 0);
        for (std::size_t i = 0; i + 1 < p.size(); ++i) {
            p.vx[i] = rng.uniform(-1.0, 1.0);
            p.vy[i] = rng.uniform(-1.0, 1.0);
            p.wz[i] = 1e5 * rng.uniform(-1.0, 1.0);
        }
        PairCoefficients c = setup.coefficients;
        c.time_step_s = setup.dt_s;
        ForceLoop loop;
        ParticleState first = p;
        ContactList none;
        loop.compute(first, c, none, setup.history, HistoryStart::current_distance);
        System cpu(p, c, setup.dt_s, {}, setup.history);
        cpu.prepare();
        const ParticleState engine = alone_snapshot(setup).particles;
        BatchCollisionSetup forgetful = setup;
        forgetful.history.clear();
        const ParticleState without = alone_snapshot(forgetful).particles;
        const testing::TermScales scale = testing::term_scales(p, c);
        bool differs = false;
        SCOPED_TRACE("scene " + std::to_string(k));
        for (std::size_t i = 0; i < p.size(); ++i) {
            EXPECT_LE(norm(engine.force(i) - cpu.particles().force(i)), 1e-13 * scale.force[i]);
            EXPECT_LE(norm(engine.torque(i) - cpu.particles().torque(i)),
                      1e-13 * scale.torque[i] + 1e-300);
            differs =
                differs || norm(without.torque(i) - engine.torque(i)) > 1e-6 * scale.torque[i];
        }
        shared += differs ? 1 : 0;
    }
    EXPECT_GE(shared, 3);
}

TEST(BatchCollisions, EventsAreNamedAsOnTheCpuPath) {
    const PhysicsParameters physics = short_windows();
    // A projectile moving away recedes past the miss distance.
    const BatchCollisionRun miss = alone(placed(7, 5, 30.0, Aim::away, physics));
    EXPECT_EQ(miss.end, BatchRunEnd::missed);
    EXPECT_GT(miss.steps, 0u);
    EXPECT_EQ(miss.steps % batch_sparse_check_every, 0u); // checked every 64 steps
    // A projectile whose approach time runs out on the step of an energy
    // check (step 1024): missed, the check passed on that step's own E_low.
    BatchCollisionSetup late = placed(7, 5, 1e-3, Aim::away, physics);
    late.miss_distance_cm = 1.0; // never receding far enough: the time limit ends it
    late.approach_steps = batch_energy_check_every;
    const BatchCollisionRun timed_out = alone(late);
    EXPECT_EQ(timed_out.end, BatchRunEnd::missed) << timed_out.failure;
    EXPECT_EQ(timed_out.steps, batch_energy_check_every);
    // A slow hit sticks and settles settle_steps after its first contact.
    const BatchCollisionSetup hit_setup = placed(7, 5, 3.0, Aim::at_target, physics);
    const BatchCollisionRun hit = alone(hit_setup);
    ASSERT_EQ(hit.end, BatchRunEnd::settled);
    EXPECT_GT(hit.first_contact_step, 0u);
    EXPECT_EQ(hit.steps, hit.first_contact_step + hit_setup.settle_steps);
    EXPECT_GT(hit.contact_travel_cm, 0.0);
    EXPECT_LE(hit.energy_change_erg, 0.0); // E_low only falls
    // The contacts given back are the end state's overlapping pairs, each
    // once, sorted, with its distance.
    const ParticleState& q = hit.particles;
    std::size_t k = 0;
    for (std::uint32_t a = 0; a < q.size(); ++a) {
        for (std::uint32_t b = a + 1; b < q.size(); ++b) {
            const double d = norm(q.position(b) - q.position(a));
            if (d < q.radius_cm[a] + q.radius_cm[b]) {
                ASSERT_LT(k, hit.contacts.size());
                EXPECT_EQ(hit.contacts[k].a, a);
                EXPECT_EQ(hit.contacts[k].b, b);
                EXPECT_DOUBLE_EQ(hit.contacts[k].distance_cm, d);
                ++k;
            }
        }
    }
    EXPECT_EQ(k, hit.contacts.size());
    // An overlap above 0.5 r_min fails at once, in the CPU path's words with
    // the step and the pair.
    const BatchCollisionRun fail = alone(placed(7, 5, 30.0, Aim::overlapping, physics));
    ASSERT_EQ(fail.end, BatchRunEnd::failed);
    EXPECT_EQ(fail.steps, 1u);
    EXPECT_EQ(fail.failure.rfind("step 1: overlap ", 0), 0u) << fail.failure;
    EXPECT_NE(fail.failure.find(" and 5 exceeds 0.5 r_min = "), std::string::npos) << fail.failure;
    // A step 400 times too long creates energy: the energy rule's failure at
    // the first check, judged on the host.
    const BatchCollisionRun unstable =
        alone(placed(7, 5, 30.0, Aim::at_target, physics, false, 400));
    ASSERT_EQ(unstable.end, BatchRunEnd::failed);
    EXPECT_EQ(unstable.failure.rfind("step 1024: E_low rose ", 0), 0u) << unstable.failure;
    // A stop request ends a running collision at its next energy check.
    BatchCollisions stopping;
    PhysicsParameters long_window = physics;
    long_window.settle_time_s = 1e-5;
    stopping.add(placed(7, 5, 30.0, Aim::at_target, long_window), [] { return true; });
    stopping.advance(std::numeric_limits<std::uint64_t>::max());
    ASSERT_TRUE(stopping.ended(0));
    EXPECT_EQ(stopping.run(0).end, BatchRunEnd::stopped);
    EXPECT_EQ(stopping.run(0).steps, batch_energy_check_every);
    // A run the host ends while another runs on is never stepped again: its
    // system stays at the step its run ended at.
    BatchCollisions two;
    two.add(placed(7, 5, 30.0, Aim::at_target, long_window), [] { return true; });
    two.add(placed(8, 5, 30.0, Aim::at_target, long_window));
    two.advance(5 * batch_energy_check_every);
    ASSERT_TRUE(two.ended(0));
    EXPECT_EQ(two.run(0).end, BatchRunEnd::stopped);
    EXPECT_EQ(two.steps(0), two.run(0).steps);
    EXPECT_EQ(two.steps(0), batch_energy_check_every);
    EXPECT_GT(two.steps(1), 2 * batch_energy_check_every);
}

// The batch resident elsewhere for a whole advance() (the cuda back end's
// device copy, ResidentBatch), emulated in host memory with the host's arrays
// poisoned while the copy is ahead of them: every collision's run, a
// relaxation's checkpoints at its energy checks, its early end and its stop
// are the host loop's bit for bit, so no host read misses a download.
TEST(BatchCollisions, ABatchResidentForAWholeAdvanceGivesTheHostsBits) {
    const std::vector<BatchCollisionSetup> all = scenes(24);
    const auto run_all = [&](bool resident, std::uint64_t chunk) {
        BatchCollisions batch;
        if (resident) {
            batch.emulate_device();
        }
        for (const BatchCollisionSetup& s : all) {
            batch.add(s);
        }
        for (std::uint64_t rounds = 0; batch.running() > 0; ++rounds) {
            batch.advance(chunk);
            EXPECT_LT(rounds, 10'000'000u);
        }
        std::vector<BatchCollisionRun> runs;
        for (std::uint32_t k = 0; k < batch.size(); ++k) {
            runs.push_back(batch.run(k));
        }
        return runs;
    };
    const std::vector<BatchCollisionRun> host = run_all(false, 5000);
    for (const std::uint64_t chunk : {std::uint64_t{37}, std::uint64_t{5000}}) {
        const std::vector<BatchCollisionRun> resident = run_all(true, chunk);
        for (std::size_t k = 0; k < all.size(); ++k) {
            expect_same(host[k], resident[k],
                        "chunk " + std::to_string(chunk) + ", collision " + std::to_string(k));
        }
    }
    // Relaxations of the settled ends: a checkpoint (snapshot) at every
    // energy check, half of them stopped at their third check, the early end
    // rule on for the others.
    struct Relaxed {
        std::vector<BatchCollisionRun> runs;
        std::vector<std::vector<BatchCollisionRun>> checkpoints;
        int rule_inputs_differ = 0;
    };
    const auto relax_all = [&](bool resident) {
        BatchCollisions batch;
        if (resident) {
            batch.emulate_device();
        }
        Relaxed out;
        std::vector<std::uint32_t> from;
        for (std::size_t k = 0; k < all.size(); ++k) {
            if (host[k].end == BatchRunEnd::settled) {
                from.push_back(static_cast<std::uint32_t>(k));
            }
        }
        out.checkpoints.resize(from.size());
        for (std::size_t r = 0; r < from.size(); ++r) {
            BatchCollisionSetup relax = all[from[r]];
            relax.relaxation = true;
            relax.particles = host[from[r]].particles;
            relax.settle_steps = 6000;
            relax.physics.settle_energy_fraction = r % 2 == 0 ? 0.0 : 100.0;
            relax.physics.stable_time_s = 1024 * relax.dt_s;
            std::vector<BatchCollisionRun>* checkpoints = &out.checkpoints[r];
            const bool stops = r % 2 == 0;
            int* rule_inputs_differ = &out.rule_inputs_differ;
            batch.add(
                relax, [checkpoints, stops] { return stops && checkpoints->size() >= 3; },
                [checkpoints, rule_inputs_differ](const BatchCollisions& b, std::uint32_t k) {
                    checkpoints->push_back(b.snapshot(k));
                    // The early end rule's inputs, computed by the kernels,
                    // are the host functions' of the same state, bit for bit.
                    const BatchCollisionState& st = b.state(k);
                    const double internal =
                        internal_kinetic_energy_erg(checkpoints->back().particles);
                    *rule_inputs_differ +=
                        st.graph_signature !=
                                    contact_graph_signature(checkpoints->back().contacts) ||
                                std::memcmp(&internal, &st.internal_kinetic_erg, sizeof(double)) !=
                                    0
                            ? 1
                            : 0;
                });
        }
        while (batch.running() > 0) {
            batch.advance(3000);
        }
        for (std::uint32_t k = 0; k < batch.size(); ++k) {
            out.runs.push_back(batch.run(k));
        }
        return out;
    };
    const Relaxed on_host = relax_all(false);
    const Relaxed resident = relax_all(true);
    ASSERT_GE(on_host.runs.size(), 8u);
    int stopped = 0;
    int early = 0;
    int checkpoints = 0;
    for (std::size_t r = 0; r < on_host.runs.size(); ++r) {
        const std::string what = "relaxation " + std::to_string(r);
        expect_same(on_host.runs[r], resident.runs[r], what);
        EXPECT_EQ(std::memcmp(&on_host.runs[r].energy.rounding_work_erg,
                              &resident.runs[r].energy.rounding_work_erg, sizeof(double)),
                  0)
            << what;
        stopped += on_host.runs[r].end == BatchRunEnd::stopped ? 1 : 0;
        early += on_host.runs[r].settled_early ? 1 : 0;
        ASSERT_EQ(on_host.checkpoints[r].size(), resident.checkpoints[r].size()) << what;
        for (std::size_t c = 0; c < on_host.checkpoints[r].size(); ++c) {
            expect_same(on_host.checkpoints[r][c], resident.checkpoints[r][c],
                        what + ", checkpoint " + std::to_string(c));
            EXPECT_EQ(std::memcmp(&on_host.checkpoints[r][c].energy.rounding_work_erg,
                                  &resident.checkpoints[r][c].energy.rounding_work_erg,
                                  sizeof(double)),
                      0);
            ++checkpoints;
        }
    }
    EXPECT_GE(stopped, 4);
    EXPECT_GE(early, 1);
    EXPECT_EQ(on_host.rule_inputs_differ, 0);
    EXPECT_EQ(resident.rule_inputs_differ, 0);
    EXPECT_GE(checkpoints, 16);
}

TEST(BatchCollisions, CudaBackEndEqualsTheHostOrSaysWhatIsMissing) {
    std::string why;
    if (!batch_backend_available(BatchBackend::cuda, why)) {
        EXPECT_FALSE(why.empty());
        try {
            BatchCollisions batch(BatchBackend::cuda);
            FAIL() << "a cuda back end without a GPU was accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("cuda"), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
        }
        return;
    }
    // A GPU is here: the device runs the host's bits.
    const std::vector<BatchCollisionSetup> all = scenes(12);
    BatchCollisions host;
    BatchCollisions cuda(BatchBackend::cuda);
    for (const BatchCollisionSetup& s : all) {
        host.add(s);
        cuda.add(s);
    }
    host.advance(std::numeric_limits<std::uint64_t>::max());
    cuda.advance(std::numeric_limits<std::uint64_t>::max());
    for (std::uint32_t k = 0; k < all.size(); ++k) {
        expect_same(host.run(k), cuda.run(k), "cuda collision " + std::to_string(k));
    }
}

TEST(BatchCollisions, BadSetupsAreRefused) {
    BatchCollisions batch;
    BatchCollisionSetup lonely = placed(1, 3, 30.0, Aim::at_target, short_windows());
    lonely.particles = testing::random_cluster(1, 1);
    EXPECT_THROW(batch.add(lonely), InputError);
    EXPECT_THROW(parse_batch_backend("opencl"), InputError);
    EXPECT_EQ(parse_batch_backend("cuda"), BatchBackend::cuda);
}

} // namespace
} // namespace dustgrow
