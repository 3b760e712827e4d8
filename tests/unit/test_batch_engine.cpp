// SPDX-License-Identifier: GPL-3.0-or-later
// The batched engine's host back end (issue 17): forces against the CPU force
// loop, trajectories against System, and a system's bits independent of its
// batch, of the batch's order and of how the steps are split.
#include "dustgrow/core/error.hpp"
#include "dustgrow/dem/batch_engine.hpp"
#include "dustgrow/dem/force_loop.hpp"
#include "dustgrow/dem/system.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include "bits.hpp"
#include "clusters.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace dustgrow {
namespace {

PairCoefficients paper_coefficients(const ParticleState& s, double v_ref = 1.0) {
    const auto [r_min, r_max] = s.radius_range();
    const PhysicsParameters p = paper_profile();
    return pair_coefficients(p, stiffness_and_step(p, r_min, r_max, v_ref));
}

double paper_dt(const ParticleState& s, double v_ref = 1.0) {
    const auto [r_min, r_max] = s.radius_range();
    const PhysicsParameters p = paper_profile();
    return stiffness_and_step(p, r_min, r_max, v_ref).dt_s;
}

struct Scene {
    std::string name;
    ParticleState state;
    PairCoefficients coefficients;
};

/// Contacts, near pairs and far pairs, equal and unequal radii; the paper's
/// coefficients, and the fast profile's van der Waals cut-off with and
/// without an exact monomer.
std::vector<Scene> scenes() {
    std::vector<Scene> out;
    const auto add = [&](std::string name, ParticleState s) {
        const PairCoefficients c = paper_coefficients(s, 30.0);
        out.push_back({name + " paper", s, c});
        PairCoefficients cut = c;
        cut.vdw_cutoff_radii = 3.0;
        out.push_back({name + " cut-off 3", s, cut});
        cut.exact_index = static_cast<std::uint32_t>(s.size() - 1);
        out.push_back({name + " cut-off 3, last exact", s, cut});
        PairCoefficients coordinated = c;
        coordinated.friction = Friction::coordinated;
        out.push_back({name + " coordinated", s, coordinated});
    };
    add("cluster40", testing::random_cluster(40, 3, false, 2e-2, 30.0));
    add("lognormal40", testing::random_cluster(40, 4, true, 2e-2, 30.0));
    // Slow slips, where the friction's clamp (and so Friction::coordinated's
    // share) binds rather than its Coulomb bound.
    add("slow cluster40", testing::random_cluster(40, 5, false, 2e-2, 0.01));
    add("lattice27", testing::lattice(27, 1.999));
    add("gas27", testing::lattice(27, 2.05));
    return out;
}

// Each monomer's force and torque against the CPU loop's, both set up from
// the current distances: round-off only (the two sum in different orders),
// relative to the sum of the magnitudes of the pair terms.
TEST(BatchEngine, ForcesAgreeWithTheCpuLoopToRoundOff) {
    for (Scene& scene : scenes()) {
        ParticleState cpu = scene.state;
        PairCoefficients c = scene.coefficients;
        c.time_step_s = paper_dt(cpu, 30.0);
        ForceLoop loop;
        ContactList previous, next;
        loop.compute(cpu, c, previous, next, HistoryStart::current_distance);
        BatchEngine engine;
        const std::uint32_t s = engine.add(scene.state, c, c.time_step_s);
        const ParticleState batch = engine.particles(s);
        const testing::TermScales scale = testing::term_scales(cpu, c);
        for (std::size_t i = 0; i < cpu.size(); ++i) {
            EXPECT_LE(norm(batch.force(i) - cpu.force(i)), 1e-13 * scale.force[i])
                << scene.name << " monomer " << i;
            EXPECT_LE(norm(batch.torque(i) - cpu.torque(i)), 1e-13 * scale.torque[i] + 1e-300)
                << scene.name << " monomer " << i;
        }
        EXPECT_GT(scale.near_pairs, 0u) << scene.name;
        const ContactList contacts = engine.contacts(s);
        ASSERT_EQ(contacts.size(), next.size()) << scene.name;
        for (std::size_t k = 0; k < contacts.size(); ++k) {
            EXPECT_EQ(contacts[k].a, next[k].a) << scene.name;
            EXPECT_EQ(contacts[k].b, next[k].b) << scene.name;
            EXPECT_EQ(contacts[k].distance_cm, next[k].distance_cm) << scene.name;
        }
        EXPECT_FALSE(engine.overflowed(s));
    }
}

// Friction::coordinated reads each monomer's contacts at the previous
// evaluation: the engine from its history table, which add() seeds from the
// history it is given, the CPU loop from its previous list. A second
// evaluation of each scene with the first one's contacts as that history:
// round-off apart, and (where friction binds) not the clamped form's forces.
TEST(BatchEngine, CoordinatedFrictionCountsTheContactsOfTheHistory) {
    int shared = 0;
    for (const Scene& scene : scenes()) {
        if (scene.coefficients.friction != Friction::coordinated) {
            continue;
        }
        SCOPED_TRACE(scene.name);
        PairCoefficients c = scene.coefficients;
        c.time_step_s = paper_dt(scene.state, 30.0);
        ForceLoop loop;
        ParticleState first = scene.state;
        ContactList none, history;
        loop.compute(first, c, none, history, HistoryStart::current_distance);
        ParticleState cpu = scene.state;
        ContactList next;
        loop.compute(cpu, c, history, next, HistoryStart::current_distance);
        BatchEngine engine;
        const ParticleState batch =
            engine.particles(engine.add(scene.state, c, c.time_step_s, history));
        PairCoefficients clamped = c;
        clamped.friction = Friction::clamped;
        BatchEngine reference;
        const ParticleState plain =
            reference.particles(reference.add(scene.state, clamped, c.time_step_s, history));
        const testing::TermScales scale = testing::term_scales(cpu, c);
        bool differs = false;
        for (std::size_t i = 0; i < cpu.size(); ++i) {
            EXPECT_LE(norm(batch.force(i) - cpu.force(i)), 1e-13 * scale.force[i])
                << "monomer " << i;
            EXPECT_LE(norm(batch.torque(i) - cpu.torque(i)), 1e-13 * scale.torque[i] + 1e-300)
                << "monomer " << i;
            differs = differs || norm(batch.torque(i) - plain.torque(i)) > 1e-6 * scale.torque[i];
        }
        shared += differs ? 1 : 0;
    }
    EXPECT_GE(shared, 2); // the slow cluster and the lattice (six contacts at its centre)
}

// Stepped side by side with System (the same velocity-Verlet expressions and
// loading history), the trajectories stay together to round-off growth.
TEST(BatchEngine, TrajectoriesFollowSystem) {
    for (Scene& scene : scenes()) {
        const double dt = paper_dt(scene.state, 30.0);
        System system(scene.state, scene.coefficients, dt);
        BatchEngine engine;
        const std::uint32_t s = engine.add(scene.state, scene.coefficients, dt);
        for (int k = 0; k < 300; ++k) {
            system.step();
        }
        engine.step(300);
        const ParticleState batch = engine.particles(s);
        const ParticleState& cpu = system.particles();
        const double r0 = cpu.radius_range().first;
        for (std::size_t i = 0; i < cpu.size(); ++i) {
            EXPECT_LE(norm(batch.position(i) - cpu.position(i)), 1e-9 * r0)
                << scene.name << " monomer " << i;
        }
        const ContactList contacts = engine.contacts(s);
        ASSERT_EQ(contacts.size(), system.contacts().size()) << scene.name;
        for (std::size_t k = 0; k < contacts.size(); ++k) {
            EXPECT_EQ(contacts[k].a, system.contacts()[k].a) << scene.name;
            EXPECT_EQ(contacts[k].b, system.contacts()[k].b) << scene.name;
        }
        EXPECT_EQ(engine.steps_taken(s), 300u);
    }
}

bool same_system(const ParticleState& a, const ParticleState& b) {
    using testing::same_bits;
    return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z) &&
           same_bits(a.vx, b.vx) && same_bits(a.vy, b.vy) && same_bits(a.vz, b.vz) &&
           same_bits(a.wx, b.wx) && same_bits(a.wy, b.wy) && same_bits(a.wz, b.wz) &&
           testing::same_forces(a, b);
}

bool same_contacts(const ContactList& a, const ContactList& b) {
    if (a.size() != b.size()) {
        return false;
    }
    for (std::size_t k = 0; k < a.size(); ++k) {
        if (a[k].a != b[k].a || a[k].b != b[k].b ||
            std::memcmp(&a[k].distance_cm, &b[k].distance_cm, sizeof(double)) != 0) {
            return false;
        }
    }
    return true;
}

// Batches of 1, 7 and 64 systems of mixed sizes, distributions and profiles:
// each system's state and contacts after 120 steps are the bits it has when
// stepped alone, whatever shares its batch, in whatever order the systems were
// added, and however the steps are split between calls.
TEST(BatchEngine, ASystemsBitsDoNotDependOnItsBatchOrOnTheStepSplit) {
    std::vector<Scene> systems;
    for (std::size_t k = 0; k < 64; ++k) {
        const std::size_t n = 2 + (k * 7) % 29;
        ParticleState s = testing::random_cluster(n, 100 + k, k % 2 == 1, 2e-2, 30.0);
        PairCoefficients c = paper_coefficients(s, 30.0);
        if (k % 3 == 0) {
            c.vdw_cutoff_radii = 3.0;
        }
        systems.push_back({"system " + std::to_string(k), s, c});
    }
    const auto dt_of = [](const Scene& s) { return paper_dt(s.state, 30.0); };
    std::vector<ParticleState> alone;
    std::vector<ContactList> alone_contacts;
    for (const Scene& scene : systems) {
        BatchEngine engine;
        engine.add(scene.state, scene.coefficients, dt_of(scene));
        engine.step(120);
        alone.push_back(engine.particles(0));
        alone_contacts.push_back(engine.contacts(0));
    }
    // Seven systems, added in reverse, stepped 1 + 50 + 69 steps.
    {
        BatchEngine engine;
        std::vector<std::uint32_t> index(7);
        for (int k = 6; k >= 0; --k) {
            index[k] = engine.add(systems[k].state, systems[k].coefficients, dt_of(systems[k]));
        }
        engine.step(1);
        engine.step(50);
        engine.step(69);
        for (std::size_t k = 0; k < 7; ++k) {
            EXPECT_TRUE(same_system(engine.particles(index[k]), alone[k])) << systems[k].name;
            EXPECT_TRUE(same_contacts(engine.contacts(index[k]), alone_contacts[k]))
                << systems[k].name;
        }
    }
    // All 64, every system stepped separately in chunks of 7 steps and a rest.
    {
        BatchEngine engine;
        for (const Scene& scene : systems) {
            engine.add(scene.state, scene.coefficients, dt_of(scene));
        }
        for (std::uint32_t s = engine.systems(); s-- > 0;) {
            for (int k = 0; k < 120 / 7; ++k) {
                engine.step_system(s, 7);
            }
            engine.step_system(s, 120 % 7);
        }
        std::size_t touching = 0;
        for (std::uint32_t s = 0; s < engine.systems(); ++s) {
            EXPECT_TRUE(same_system(engine.particles(s), alone[s])) << systems[s].name;
            EXPECT_TRUE(same_contacts(engine.contacts(s), alone_contacts[s])) << systems[s].name;
            touching += engine.contacts(s).size();
        }
        EXPECT_GT(touching, 64u);
    }
}

// A monomer with more contacts than the history table holds is reported.
// The host back end's loop (batch_system_forces(): each pair once, added to
// both monomers) against the per-monomer kernels the CUDA back end runs:
// every force, torque and history entry bit for bit, from the table after
// steps (contacts made and lost, the shaken scenes) and from the current
// distances, on every scene (contacts, the cut-off, an exact monomer).
TEST(BatchEngine, EachPairOnceGivesThePerMonomerKernelsBits) {
    int with_contacts = 0;
    for (const Scene& scene : scenes()) {
        for (const BatchHistory history : {BatchHistory::table, BatchHistory::current_distance}) {
            SCOPED_TRACE(scene.name + (history == BatchHistory::table ? ", table" : ", distances"));
            BatchEngine monomers;
            BatchEngine pairs;
            const double dt = 5.0 * paper_dt(scene.state, 30.0); // moves enough in 40 steps
            monomers.add(scene.state, scene.coefficients, dt);
            pairs.add(scene.state, scene.coefficients, dt);
            monomers.step(40);
            pairs.step(40);
            const BatchView a = monomers.view();
            const BatchView b = pairs.view();
            for (std::uint32_t i = 0; i < monomers.monomers(); ++i) {
                batch_monomer_forces(a, 0, i, history);
            }
            std::vector<std::uint32_t> contacts(pairs.monomers());
            batch_system_forces(b, 0, history, contacts.data());
            ++a.evaluations[0];
            ++b.evaluations[0];
            const ParticleState p = monomers.particles(0);
            const ParticleState q = pairs.particles(0);
            for (const auto member : {&ParticleState::fx, &ParticleState::fy, &ParticleState::fz,
                                      &ParticleState::tx, &ParticleState::ty, &ParticleState::tz}) {
                EXPECT_TRUE(testing::same_bits(p.*member, q.*member));
            }
            const ContactList x = monomers.contacts(0);
            const ContactList y = pairs.contacts(0);
            ASSERT_EQ(x.size(), y.size());
            for (std::size_t k = 0; k < x.size(); ++k) {
                EXPECT_EQ(x[k].a, y[k].a);
                EXPECT_EQ(x[k].b, y[k].b);
                EXPECT_EQ(std::memcmp(&x[k].distance_cm, &y[k].distance_cm, sizeof(double)), 0);
            }
            const std::size_t table = std::size_t{monomers.monomers()} * monomers.slots();
            EXPECT_EQ(std::memcmp(a.partner[1], b.partner[1], table * sizeof(std::uint32_t)), 0);
            EXPECT_EQ(std::memcmp(a.partner[0], b.partner[0], table * sizeof(std::uint32_t)), 0);
            with_contacts += x.empty() ? 0 : 1;
        }
    }
    EXPECT_GE(with_contacts, 12);
}

TEST(BatchEngine, MoreContactsThanSlotsIsReported) {
    const ParticleState lattice = testing::lattice(27, 1.999); // the centre touches 6
    const PairCoefficients c = paper_coefficients(lattice);
    BatchEngine small(4);
    const std::uint32_t s = small.add(lattice, c, paper_dt(lattice));
    EXPECT_TRUE(small.overflowed(s));
    BatchEngine enough(6);
    EXPECT_FALSE(enough.overflowed(enough.add(lattice, c, paper_dt(lattice))));
    EXPECT_THROW(BatchEngine{0}, InputError);
    EXPECT_THROW(enough.particles(5), InputError);
}

} // namespace
} // namespace dustgrow
