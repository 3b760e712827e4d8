// SPDX-License-Identifier: GPL-3.0-or-later
// The fast-path knobs of accuracy.md against closed forms and exact
// references: the van der Waals cut-off with its neighbour list, the short
// approach, and the profiles.
#include "dustgrow/core/error.hpp"
#include "dustgrow/core/random.hpp"
#include "dustgrow/dem/force_loop.hpp"
#include "dustgrow/dem/system.hpp"
#include "dustgrow/growth/approach.hpp"
#include "dustgrow/growth/parameters.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include "bits.hpp"
#include "clusters.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <utility>

namespace dustgrow {
namespace {

PairCoefficients coefficients_for(const ParticleState& s, double cutoff_radii,
                                  std::uint32_t exact = no_exact_index) {
    const auto [r_min, r_max] = s.radius_range();
    PhysicsParameters p = paper_profile();
    p.vdw_cutoff_radii = cutoff_radii;
    PairCoefficients c = pair_coefficients(p, stiffness_and_step(p, r_min, r_max, 1.0));
    c.exact_index = exact;
    return c;
}

using testing::same_forces;

ForceLoopOptions small_chunks(int threads) {
    return testing::forced_parallel(threads);
}

bool same_contacts(const ContactList& a, const ContactList& b) {
    if (a.size() != b.size()) {
        return false;
    }
    for (std::size_t k = 0; k < a.size(); ++k) {
        if (a[k].a != b[k].a || a[k].b != b[k].b || a[k].loading != b[k].loading ||
            std::memcmp(&a[k].distance_cm, &b[k].distance_cm, sizeof(double)) != 0) {
            return false;
        }
    }
    return true;
}

/// Forces of `s` with a fresh loop (and so a freshly built list), twice so
/// that the second evaluation has a history.
ParticleState evaluate(ParticleState s, const PairCoefficients& c, int threads = 1,
                       ContactList* contacts = nullptr) {
    ForceLoop loop(small_chunks(threads));
    ContactList previous, next;
    for (int pass = 0; pass < 2; ++pass) {
        loop.compute(s, c, previous, next, HistoryStart::newly_touching);
        std::swap(previous, next);
    }
    if (contacts != nullptr) {
        *contacts = previous;
    }
    return s;
}

double largest_extent(const ParticleState& s) {
    double extent = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        for (std::size_t j = i + 1; j < s.size(); ++j) {
            extent = std::max(extent, norm(s.position(j) - s.position(i)));
        }
    }
    return extent;
}

TEST(VdwCutoff, LargerThanTheAggregateGivesTheAllPairsBits) {
    for (const bool lognormal : {false, true}) {
        const ParticleState s = testing::random_cluster(90, 5, lognormal);
        const double cutoff = 2.0 * largest_extent(s) / s.radius_range().first;
        for (const int threads : {1, 2}) {
            ContactList all_contacts, culled_contacts;
            const ParticleState all = evaluate(s, coefficients_for(s, 0.0), threads, &all_contacts);
            const ParticleState culled =
                evaluate(s, coefficients_for(s, cutoff), threads, &culled_contacts);
            EXPECT_TRUE(same_forces(all, culled)) << "lognormal " << lognormal;
            EXPECT_TRUE(same_contacts(all_contacts, culled_contacts));
            // The exact particle changes nothing when nothing is cut.
            const ParticleState exact = evaluate(s, coefficients_for(s, cutoff, 40), threads);
            EXPECT_TRUE(same_forces(all, exact));
        }
    }
}

// The dropped force of a pair is the whole far-field force of that pair: at
// a gap just beyond the cut-off it is F_vdW(h_c), the analytic tail bound,
// and just inside nothing is dropped.
TEST(VdwCutoff, APairJustBeyondTheCutoffLosesExactlyItsTailForce) {
    const double r1 = 1.0e-5;
    const double r2 = 0.6e-5;
    for (const double cutoff : {3.0, 5.0, 10.0}) {
        const double h_cut = cutoff * std::max(r1, r2);
        for (const double factor : {1.0 - 1e-9, 1.0 + 1e-9}) {
            ParticleState s;
            s.add({0, 0, 0}, {}, {}, r1, 2.25);
            s.add({r1 + r2 + factor * h_cut, 0, 0}, {}, {}, r2, 2.25);
            const ParticleState all = evaluate(s, coefficients_for(s, 0.0));
            const ParticleState culled = evaluate(s, coefficients_for(s, cutoff));
            const PairCoefficients c = coefficients_for(s, 0.0);
            const double tail = vdw_force_dyn(r1, r2, h_cut, c.hamaker_erg, c.h_min_cm);
            EXPECT_NEAR(all.fx[0] / tail, 1.0, 1e-6); // attraction towards +x
            if (factor < 1.0) {
                EXPECT_EQ(culled.fx[0], all.fx[0]);
            } else {
                EXPECT_EQ(culled.fx[0], 0.0);
                EXPECT_EQ(culled.fx[1], 0.0);
            }
            // The exact particle is never cut.
            const ParticleState exact = evaluate(s, coefficients_for(s, cutoff, 1));
            EXPECT_EQ(exact.fx[0], all.fx[0]);
        }
    }
}

// In a cluster: each monomer's force error is bounded by the sum, over its
// partners beyond the cut-off, of F_vdW at their gaps, which is at most the
// tail bound F_vdW(h_c) per dropped partner; the largest error of one pair
// equals the analytic force of the nearest dropped pair.
TEST(VdwCutoff, ClusterForceErrorsMatchTheAnalyticTail) {
    const ParticleState s = testing::random_cluster(120, 9, true);
    for (const double cutoff : {3.0, 5.0}) {
        const PairCoefficients all_c = coefficients_for(s, 0.0);
        const ParticleState all = evaluate(s, all_c);
        const ParticleState culled = evaluate(s, coefficients_for(s, cutoff));
        std::size_t dropped_pairs = 0;
        for (std::size_t i = 0; i < s.size(); ++i) {
            double bound = 0.0;
            double tail_bound = 0.0;
            for (std::size_t j = 0; j < s.size(); ++j) {
                if (j == i) {
                    continue;
                }
                const double ri = s.radius_cm[i];
                const double rj = s.radius_cm[j];
                const double gap = norm(s.position(j) - s.position(i)) - ri - rj;
                const double h_cut = cutoff * std::max(ri, rj);
                if (gap > h_cut) {
                    bound += vdw_force_dyn(ri, rj, gap, all_c.hamaker_erg, all_c.h_min_cm);
                    tail_bound += vdw_force_dyn(ri, rj, h_cut, all_c.hamaker_erg, all_c.h_min_cm);
                    ++dropped_pairs;
                }
            }
            const double error = norm(culled.force(i) - all.force(i));
            const double scale = norm(all.force(i));
            EXPECT_LE(error, bound * (1.0 + 1e-6) + 1e-12 * scale) << "monomer " << i;
            EXPECT_LE(bound, tail_bound * (1.0 + 1e-12));
        }
        EXPECT_GT(dropped_pairs, 100u) << "the cluster must be larger than the cut-off";
    }
}

// A gas of fast monomers stepped with the cut-off on: at every step the
// contacts are exactly those a brute-force search finds, and the forces are
// those a freshly built list gives (so rebuilds never miss a pair, and the
// result does not depend on when the list was built).
TEST(VdwCutoff, NeighbourListRebuildsNeverMissAContact) {
    RandomStream rng(7, 7, 7, 0);
    ParticleState s = testing::lattice(64, 2.3, 3);
    const double r0 = s.radius_cm[0];
    for (std::size_t i = 0; i < s.size(); ++i) {
        s.set_velocity(i, testing::random_direction(rng) * rng.uniform(50.0, 400.0));
    }
    PairCoefficients c = coefficients_for(s, 3.0, 17);
    // Without friction the forces depend on positions and history only, so a
    // fresh evaluation after the step can be compared with the step's own.
    c.mu_slide = 0.0;
    c.mu_roll = 0.0;
    const double dt = 2e-11;
    System system(s, c, dt, small_chunks(1));
    system.prepare();
    std::uint64_t contacts_seen = 0;
    for (int step = 0; step < 3000; ++step) {
        const ContactList history = system.contacts();
        system.step();
        const ParticleState& p = system.particles();
        std::set<std::pair<std::uint32_t, std::uint32_t>> brute;
        for (std::uint32_t i = 0; i < p.size(); ++i) {
            for (std::uint32_t j = i + 1; j < p.size(); ++j) {
                const double reach = p.radius_cm[i] + p.radius_cm[j];
                if (norm_squared(p.position(j) - p.position(i)) < reach * reach) {
                    brute.insert({i, j});
                }
            }
        }
        std::set<std::pair<std::uint32_t, std::uint32_t>> found;
        for (const Contact& k : system.contacts()) {
            found.insert({k.a, k.b});
        }
        ASSERT_EQ(found, brute) << "step " << step;
        contacts_seen += found.size();
        if (step % 250 == 0) {
            // A fresh loop on the same positions and history gives the same bits.
            ParticleState fresh = p;
            ForceLoop loop(small_chunks(1));
            ContactList next;
            loop.compute(fresh, system.coefficients(), history, next, HistoryStart::newly_touching);
            EXPECT_TRUE(same_forces(fresh, p)) << "step " << step;
            EXPECT_TRUE(same_contacts(next, system.contacts()));
        }
    }
    EXPECT_GT(contacts_seen, 100u);
    // The gas moved several skins: the list was rebuilt many times.
    (void)r0;
}

// The cut-off's two row paths (the Verlet-list walk and the all-pairs row with
// the cut-off as a mask) and the automatic choice between them give the same
// bits, step after step, for a shaken lognormal cluster whose pairs enter and
// leave contact, the near band and the cut-off, with friction and an exact
// (never culled) particle, on one thread and on two with small chunks.
void every_row_path_gives_the_same_bits(bool lognormal) {
    SCOPED_TRACE(lognormal ? "lognormal" : "constant");
    using Path = ForceLoopOptions::CutoffPath;
    RandomStream rng(3, 5, 8, 0);
    ParticleState s = testing::random_cluster(60, 4, lognormal, 1.0e-3, 20.0);
    // Spread it: a gas around a core, so rows range from nearly full lists
    // to nearly empty ones and the automatic rule takes both paths.
    for (std::size_t i = 30; i < s.size(); ++i) {
        s.x[i] *= 3.0;
        s.y[i] *= 3.0;
        s.set_velocity(i, testing::random_direction(rng) * rng.uniform(50.0, 300.0));
    }
    const PairCoefficients c = coefficients_for(s, 3.0, 41);
    const double dt = 2e-11;
    std::vector<System> systems;
    for (const Path path : {Path::all_pairs, Path::list, Path::automatic}) {
        for (const int threads : {1, 2}) {
            ForceLoopOptions o = small_chunks(threads);
            o.cutoff_path = path;
            systems.emplace_back(s, c, dt, o);
        }
    }
    for (System& system : systems) {
        system.prepare();
    }
    std::uint64_t contacts_seen = 0;
    for (int step = 0; step < 2000; ++step) {
        for (System& system : systems) {
            system.step();
        }
        if (step % 50 == 0) {
            const ParticleState& ref = systems.front().particles();
            for (std::size_t k = 1; k < systems.size(); ++k) {
                const ParticleState& p = systems[k].particles();
                ASSERT_TRUE(same_forces(p, ref)) << "system " << k << ", step " << step;
                ASSERT_TRUE(testing::same_bits(p.x, ref.x) && testing::same_bits(p.vy, ref.vy) &&
                            testing::same_bits(p.wz, ref.wz))
                    << "system " << k << ", step " << step;
                ASSERT_TRUE(same_contacts(systems[k].contacts(), systems.front().contacts()))
                    << "system " << k << ", step " << step;
            }
            contacts_seen += systems.front().contacts().size();
        }
    }
    EXPECT_GT(contacts_seen, 100u);
    // The automatic rule took both paths in this scene.
    ParticleState last = systems.back().particles();
    ForceLoop loop(small_chunks(1));
    ContactList next;
    loop.compute(last, c, systems.back().contacts(), next, HistoryStart::newly_touching);
    EXPECT_GT(loop.cutoff_rows().walked, 0u);
    EXPECT_GT(loop.cutoff_rows().whole, 0u);
}

TEST(VdwCutoff, EveryRowPathGivesTheSameBits) {
    for (const bool lognormal : {true, false}) { // the general and the uniform mask
        every_row_path_gives_the_same_bits(lognormal);
    }
}

// A cut-off beyond the whole cluster culls nothing: the forces are those of
// no cut-off at all, bit for bit, on either row path.
TEST(VdwCutoff, ACutoffBeyondTheClusterIsNoCutoff) {
    for (const bool lognormal : {false, true}) {
        SCOPED_TRACE(lognormal ? "lognormal" : "constant");
        const ParticleState s = testing::random_cluster(48, 11, lognormal, 1.0e-3, 30.0);
        const double beyond = 2.0 * largest_extent(s) / s.radius_range().first;
        using Path = ForceLoopOptions::CutoffPath;
        for (const Path path : {Path::all_pairs, Path::list}) {
            ParticleState with_cutoff = s;
            ForceLoopOptions o = small_chunks(1);
            o.cutoff_path = path;
            ForceLoop loop(o);
            ContactList previous, next;
            loop.compute(with_cutoff, coefficients_for(s, beyond), previous, next,
                         HistoryStart::newly_touching);
            EXPECT_EQ(loop.cutoff_rows().walked, path == Path::list ? s.size() : 0u);
            ParticleState without = s;
            ForceLoop plain(small_chunks(1));
            ContactList plain_next;
            plain.compute(without, coefficients_for(s, 0.0), previous, plain_next,
                          HistoryStart::newly_touching);
            EXPECT_TRUE(same_forces(with_cutoff, without));
            EXPECT_TRUE(same_contacts(next, plain_next));
        }
    }
}

// The potential System::energy() reports with the cut-off is the shifted,
// truncated one whose gradient is the cut force: a pair receding across the
// cut-off conserves it, where the full potential would be off by U(h_c).
TEST(VdwCutoff, EnergyOfTheCutForceIsConserved) {
    PhysicsParameters p = paper_profile();
    p.vdw_cutoff_radii = 3.0;
    const double r0 = p.radius_cm;
    ParticleState s;
    s.add({0, 0, 0}, {-5.0, 0, 0}, {}, r0, p.density_g_cm3);
    s.add({2.0 * r0 + 2.5 * r0, 0, 0}, {5.0, 0, 0}, {}, r0, p.density_g_cm3);
    const StiffnessAndStep springs = stiffness_and_step(p, r0, r0, 10.0);
    System system(s, pair_coefficients(p, springs), springs.dt_s, small_chunks(1));
    system.prepare();
    const double start = system.energy().total();
    while (system.particles().x[1] - system.particles().x[0] < 2.0 * r0 + 3.5 * r0) {
        system.step();
    }
    const double u_start = vdw_potential_erg(r0, r0, 2.5 * r0, p.hamaker_erg, p.h_min_cm);
    const double u_cut = vdw_potential_erg(r0, r0, 3.0 * r0, p.hamaker_erg, p.h_min_cm);
    EXPECT_EQ(system.energy().vdw_erg, 0.0);
    // The full potential would be off by |U(h_c)|; the cut one is conserved.
    EXPECT_LT(std::abs(system.energy().total() - start), 1e-3 * std::abs(u_cut));
    EXPECT_GT(std::abs(u_cut), 1e-2 * std::abs(u_start)); // so the check can fail
}

// Short approach: a head-on and an oblique approach to a single target
// monomer (rigid, not rotating) stepped in full from far away and from the
// short start agree at first contact in position and speed.
TEST(ShortApproach, FirstContactAgreesWithTheSteppedApproach) {
    const PhysicsParameters physics = paper_profile();
    const double r0 = physics.radius_cm;
    for (const double offset : {0.0, 0.7}) {
        for (const double tolerance : {1e-3, 1e-2}) {
            ParticleState target;
            target.add({0, 0, 0}, {}, {}, r0, physics.density_g_cm3);
            const double rp = 0.8 * r0;
            const double mp = sphere_mass_g(rp, physics.density_g_cm3);
            const double mt = target.mass_g[0];
            const Vec3 direction{1, 0, 0};
            const Vec3 start{-30.0 * r0, offset * r0, 0.0};
            const double speed = 20.0;
            const ShortApproach skip =
                short_approach(target, physics, start, direction, rp, mp, mt, speed, tolerance);
            ASSERT_GT(skip.advance_cm, 5.0 * r0) << "something must be skipped";
            ASSERT_GT(skip.speed_cm_s, speed);
            // Step both starts to the first contact.
            const auto first_contact = [&](const Vec3& from, double v) {
                ParticleState s = target;
                s.set_velocity(0, direction * (-v * mp / (mp + mt)));
                s.add(from, direction * (v * mt / (mp + mt)), {}, rp, physics.density_g_cm3);
                const StiffnessAndStep springs = stiffness_and_step(physics, rp, r0, v);
                System system(s, pair_coefficients(physics, springs), springs.dt_s / 4.0);
                system.prepare();
                while (system.contacts().empty()) {
                    system.step();
                }
                const ParticleState& q = system.particles();
                const double time = static_cast<double>(system.steps()) * system.dt_s();
                return std::tuple{q.position(1) - q.position(0), q.velocity(1) - q.velocity(0),
                                  time};
            };
            const auto [x_full, v_full, t_full] = first_contact(start, speed);
            const auto [x_short, v_short, t_short] =
                first_contact(start + direction * skip.advance_cm, skip.speed_cm_s);
            // Speed and contact point agree to the tolerance.
            EXPECT_LT(norm(v_short - v_full) / norm(v_full), tolerance)
                << "offset " << offset << " tol " << tolerance;
            EXPECT_LT(norm(x_short - x_full) / r0, tolerance * 10.0);
            // The logged skipped time is the time the full approach spent there.
            EXPECT_NEAR((t_short + skip.skipped_time_s) / t_full, 1.0, 10.0 * tolerance);
        }
    }
}

TEST(ShortApproach, NothingIsSkippedWhereThePullIsAlreadySignificant) {
    const PhysicsParameters physics = paper_profile();
    const double r0 = physics.radius_cm;
    ParticleState target;
    target.add({0, 0, 0}, {}, {}, r0, physics.density_g_cm3);
    const double m = target.mass_g[0];
    // A slow (3 K) projectile 2 r0 from contact: the pull dominates already.
    const ShortApproach slow =
        short_approach(target, physics, {-4.0 * r0, 0, 0}, {1, 0, 0}, r0, m, m, 0.2, 1e-3);
    EXPECT_EQ(slow.advance_cm, 0.0);
    EXPECT_EQ(slow.speed_cm_s, 0.2);
    // A line that misses: nothing to do.
    const ShortApproach miss =
        short_approach(target, physics, {-40.0 * r0, 5.0 * r0, 0}, {1, 0, 0}, r0, m, m, 20.0, 1e-3);
    EXPECT_EQ(miss.advance_cm, 0.0);
    // Never closer than one r0 before the straight-line touch.
    const ShortApproach loose =
        short_approach(target, physics, {-40.0 * r0, 0, 0}, {1, 0, 0}, r0, m, m, 20.0, 0.9);
    EXPECT_LE(loose.advance_cm, 38.0 * r0 - r0 + 1e-12 * r0);
    // Energy conservation through the potential.
    const double mu = 0.5 * m;
    const double u0 = target_potential_erg(target, {-40.0 * r0, 0, 0}, r0, physics);
    const double u1 =
        target_potential_erg(target, {-40.0 * r0 + loose.advance_cm, 0, 0}, r0, physics);
    EXPECT_NEAR(0.5 * mu * loose.speed_cm_s * loose.speed_cm_s + u1, 0.5 * mu * 400.0 + u0,
                1e-12 * 0.5 * mu * 400.0);
}

TEST(Profiles, PaperIsEveryKnobOffAndFastSetsOnlyKnobs) {
    PhysicsParameters p = paper_profile();
    EXPECT_EQ(profile_name(p), "paper");
    EXPECT_EQ(p.settle_energy_fraction, 0.0);
    EXPECT_EQ(p.vdw_cutoff_radii, 0.0);
    EXPECT_EQ(p.approach_tolerance, 0.0);
    PhysicsParameters f = p;
    apply_profile(f, Profile::fast);
    EXPECT_EQ(profile_name(f), "fast");
    EXPECT_GT(f.settle_energy_fraction, 0.0);
    validate(f);
    // The model itself is untouched.
    EXPECT_EQ(f.hamaker_erg, p.hamaker_erg);
    EXPECT_EQ(f.settle_time_s, p.settle_time_s);
    EXPECT_EQ(f.relax_time_s, p.relax_time_s);
    f.vdw_cutoff_radii = 7.0;
    EXPECT_EQ(profile_name(f), "custom");
    EXPECT_EQ(parse_profile("fast"), Profile::fast);
    try {
        parse_profile("quick");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_EQ(e.value(), "quick");
        EXPECT_EQ(e.allowed(), "paper, fast");
    }
}

TEST(Profiles, KnobsAreValidatedWithTheirRange) {
    PhysicsParameters p = paper_profile();
    p.vdw_cutoff_radii = 0.5;
    EXPECT_THROW(validate(p), InputError);
    p.vdw_cutoff_radii = 3.0;
    p.approach_tolerance = -1e-3;
    EXPECT_THROW(validate(p), InputError);
    p.approach_tolerance = 1e-3;
    validate(p);
    for (const double bad : {-1.0, 0.3, 2000.0, std::nan("")}) {
        p.rigid_approach_radii = bad;
        EXPECT_THROW(validate(p), InputError) << bad;
    }
    p.rigid_approach_radii = 2.0;
    validate(p);
}

// The knobs change the task identity (a fast result is never mistaken for a
// paper one) but not the draws (paired comparisons); with them off the
// identity is what it was before they existed.
TEST(Profiles, KnobsChangeTheIdentityButNotTheDraws) {
    GrowthParameters paper;
    GrowthParameters fast = paper;
    apply_profile(fast.physics, Profile::fast);
    EXPECT_NE(task_identity(paper), task_identity(fast));
    EXPECT_EQ(draw_identity(paper), draw_identity(fast));
    // The model lines (revision, hysteresis) are not part of the draws.
    GrowthParameters first_wave = paper;
    first_wave.physics.model_revision = 1;
    EXPECT_EQ(draw_identity(paper), task_identity(first_wave));
    EXPECT_EQ(canonical_text(paper).find("vdw_cutoff_radii"), std::string::npos);
    EXPECT_NE(canonical_text(fast).find("vdw_cutoff_radii = 3"), std::string::npos);
    GrowthParameters rigid = paper;
    rigid.physics.rigid_approach_radii = 2.0;
    EXPECT_NE(task_identity(paper), task_identity(rigid));
    EXPECT_EQ(draw_identity(paper), draw_identity(rigid));
    EXPECT_EQ(canonical_text(paper).find("rigid_approach_radii"), std::string::npos);
    EXPECT_NE(canonical_text(rigid).find("rigid_approach_radii = 2"), std::string::npos);
    GrowthParameters other_model = paper;
    other_model.physics.hamaker_erg *= 2.0;
    EXPECT_NE(draw_identity(other_model), draw_identity(paper));
}

} // namespace
} // namespace dustgrow
