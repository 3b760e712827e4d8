// SPDX-License-Identifier: GPL-3.0-or-later
// The numerics of model revision 2 on resting and constructed scenes
// (physics.md §3.2 clamped hysteresis, §6.3 the accumulated energy rule and
// its rounding floor): what the clamp fixes, and that the rule catches what
// it must.
#include "dustgrow/growth/failure_watch.hpp"
#include "dustgrow/growth/settling.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include "clusters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace dustgrow {
namespace {

struct RestingScene {
    ParticleState particles;
    PairCoefficients coefficients;
    double dt_s = 0.0;
    ContactList history; ///< the contacts the scene starts with (none: a fresh start)
};

constexpr double r0 = 1.0e-5;

/// The rest band 2F_vdW(h_min)/k_in ≤ δ ≤ 2F_vdW(h_min)/k_out of two monomers of radius r0.
struct Band {
    double low_cm, high_cm;
};
Band rest_band(const PhysicsParameters& physics, const StiffnessAndStep& springs) {
    const double pull =
        vdw_force_dyn(r0, r0, physics.h_min_cm, physics.hamaker_erg, physics.h_min_cm);
    return {2.0 * pull / springs.k_in_dyn_cm, 2.0 * pull / springs.k_out_dyn_cm};
}

/// A block of 45 equal monomers at rest (a 4 × 4 × 3 simple-cubic lattice)
/// whose contacts sit at 90 % of the way up the hysteresis band; the pull of
/// the pairs not in contact sets it into slow internal motion, and it
/// compacts to some 120 contacts.
RestingScene resting_cluster(const PhysicsParameters& physics) {
    const StiffnessAndStep springs = stiffness_and_step(physics, r0, r0, 1.0);
    const Band band = rest_band(physics, springs);
    const double overlap = band.low_cm + 0.9 * (band.high_cm - band.low_cm);
    RestingScene scene;
    for (std::size_t k = 0; k < 45; ++k) {
        const Vec3 cell{static_cast<double>(k % 4), static_cast<double>((k / 4) % 4),
                        static_cast<double>(k / 16)};
        scene.particles.add(cell * (2.0 * r0 - overlap), {}, {}, r0, physics.density_g_cm3);
    }
    scene.coefficients = pair_coefficients(physics, springs);
    scene.dt_s = springs.dt_s;
    return scene;
}

/// Two monomers at rest at the top of the band, where k_out δ/2 = F_vdW(h_min):
/// in equilibrium, so E_low stays where it is (up to rounding).
RestingScene resting_pair(const PhysicsParameters& physics) {
    const StiffnessAndStep springs = stiffness_and_step(physics, r0, r0, 1.0);
    RestingScene scene;
    scene.particles.add({}, {}, {}, r0, physics.density_g_cm3);
    scene.particles.add({2.0 * r0 - rest_band(physics, springs).high_cm, 0, 0}, {}, {}, r0,
                        physics.density_g_cm3);
    scene.coefficients = pair_coefficients(physics, springs);
    scene.dt_s = springs.dt_s;
    return scene;
}

/// Adds `energy_erg` of kinetic energy as a rigid translation along x (which
/// leaves the internal motion as it was): ½ M Δ² + P_x Δ = energy.
void inject(System& system, double energy_erg) {
    ParticleState& p = system.modify_particles();
    double mass = 0.0;
    double momentum = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        mass += p.mass_g[i];
        momentum += p.mass_g[i] * p.vx[i];
    }
    const double delta =
        (-momentum + std::sqrt(momentum * momentum + 2.0 * mass * energy_erg)) / mass;
    for (std::size_t i = 0; i < p.size(); ++i) {
        p.vx[i] += delta;
    }
}

struct WatchedRun {
    EnergyWatch energy;
    std::string failure;
    std::uint64_t steps = 0;
    double tolerance_erg = 0.0;
    std::size_t contacts = 0;
};

/// Integrates the scene for `steps` steps under the failure watch (stopping
/// at a failure); `between_checks` runs after every check of the energy rule.
template <class Action>
WatchedRun watch(const RestingScene& scene, const PhysicsParameters& physics, std::uint64_t steps,
                 Action between_checks) {
    System system(scene.particles, scene.coefficients, scene.dt_s, {}, scene.history);
    system.prepare();
    FailureWatch watcher(system, physics);
    WatchedRun run;
    run.tolerance_erg = watcher.binding_tolerance_erg();
    run.contacts = system.contacts().size();
    while (system.steps() < steps) {
        system.step();
        run.failure = watcher.check(system);
        if (!run.failure.empty()) {
            break;
        }
        if (system.steps() % FailureWatch::energy_window == 0) {
            between_checks(system);
        }
    }
    run.energy = watcher.energy();
    run.steps = system.steps();
    return run;
}

WatchedRun watch(const RestingScene& scene, const PhysicsParameters& physics, std::uint64_t steps) {
    return watch(scene, physics, steps, [](System&) {});
}

// The literal switch chatters between k_in and k_out on contacts at rest in
// the upper band and lifts E_low above its running minimum by more than half
// the tolerance (and by more than the tolerance within one window, the first
// wave's rule); the clamped switch on the same scene never raises it.
TEST(ClampedHysteresis, ARestingClusterNeverRaisesElow) {
    PhysicsParameters physics = paper_profile();
    const WatchedRun clamped = watch(resting_cluster(physics), physics, 200000);
    physics.hysteresis = Hysteresis::literal;
    const WatchedRun literal = watch(resting_cluster(physics), physics, 200000);
    std::printf("45 monomers, %zu contacts at the start, 2e5 steps; largest rise of E_low above "
                "its running minimum (within one window): clamped %.3e (%.3e) erg, literal "
                "%.3e (%.3e) erg; tolerance %.3e erg\n",
                clamped.contacts, clamped.energy.largest_rise_erg,
                clamped.energy.largest_window_rise_erg, literal.energy.largest_rise_erg,
                literal.energy.largest_window_rise_erg, clamped.tolerance_erg);
    EXPECT_GT(clamped.contacts, 90u);
    EXPECT_TRUE(clamped.failure.empty()) << clamped.failure;
    EXPECT_LE(clamped.energy.largest_rise_erg, 0.1 * clamped.tolerance_erg);
    EXPECT_GT(literal.energy.largest_rise_erg, 0.5 * literal.tolerance_erg);
    EXPECT_GT(literal.energy.largest_window_rise_erg, literal.tolerance_erg);
}

/// Six monomers at the top of the band, set spinning as a rigid body: the
/// chain folds into a compact cluster whose contacts carry the centrifugal
/// loads, which friction holds in the sliding mode (v_t ≈ 0).
RestingScene spinning_cluster(const PhysicsParameters& physics) {
    const StiffnessAndStep springs = stiffness_and_step(physics, r0, r0, 1.0);
    const double spacing = 2.0 * r0 - rest_band(physics, springs).high_cm;
    RestingScene scene;
    ParticleState& p = scene.particles;
    Vec3 x;
    for (int k = 0; k < 6; ++k) {
        p.add(x, {}, {}, r0, physics.density_g_cm3);
        x += k % 2 == 0 ? Vec3{spacing, 0, 0} : Vec3{0, spacing, 0};
    }
    Vec3 centre;
    for (std::size_t i = 0; i < p.size(); ++i) {
        centre += p.position(i);
    }
    centre = centre * (1.0 / static_cast<double>(p.size()));
    const Vec3 omega{0.0, 0.0, 5000.0}; // rad/s
    for (std::size_t i = 0; i < p.size(); ++i) {
        p.set_velocity(i, cross(omega, p.position(i) - centre));
    }
    scene.coefficients = pair_coefficients(physics, springs);
    scene.dt_s = springs.dt_s;
    return scene;
}

/// The watch started after `settle` steps (the fold), over `steps` more.
WatchedRun watch_after(const RestingScene& scene, const PhysicsParameters& physics,
                       std::uint64_t settle, std::uint64_t steps) {
    System system(scene.particles, scene.coefficients, scene.dt_s);
    system.prepare();
    while (system.steps() < settle) {
        system.step();
    }
    FailureWatch watcher(system, physics);
    WatchedRun run;
    run.tolerance_erg = watcher.binding_tolerance_erg();
    while (system.steps() < settle + steps && run.failure.empty()) {
        system.step();
        run.failure = watcher.check(system);
    }
    run.energy = watcher.energy();
    run.steps = system.steps();
    return run;
}

// physics.md §3.3 stepped literally: a friction force of fixed magnitude
// overshoots every slip slower than one step's impulse, so contacts held at
// v_t ≈ 0 chatter and E_low creeps up (in a real paper-profile collision at
// N = 35, by 3.1e-15 erg = 21 ε over its 5e-4 s settle window: dt halvings
// for nothing). The clamped friction never more than stops a slip within a
// step: no creep on this scene (on that collision 190× less).
TEST(ClampedFriction, ASpinningClusterDoesNotCreep) {
    PhysicsParameters physics = paper_profile();
    const WatchedRun clamped = watch_after(spinning_cluster(physics), physics, 51200, 204800);
    physics.friction = Friction::literal;
    const WatchedRun literal = watch_after(spinning_cluster(physics), physics, 51200, 204800);
    std::printf("spinning 6-monomer cluster, 2e5 steps; largest rise of E_low above its running "
                "minimum: clamped friction %.3e erg, literal %.3e erg\n",
                clamped.energy.largest_rise_erg, literal.energy.largest_rise_erg);
    EXPECT_TRUE(clamped.failure.empty()) << clamped.failure;
    EXPECT_GT(literal.energy.largest_rise_erg, 1e-21);
    EXPECT_LE(clamped.energy.largest_rise_erg, 1e-3 * literal.energy.largest_rise_erg);
}

/// The aggregate after collision 57 of a paper-profile growth at 3 K
/// (tests/data/friction-share/), with its contact history: 59 monomers, 173
/// contacts (3 to 12 a monomer), turning at ~2e3 rad/s, its contacts held
/// in the sliding mode; its springs and step as a collision at 3 K sets them.
RestingScene stored_aggregate(const PhysicsParameters& physics) {
    const std::string path =
        std::string(DUSTGROW_SOURCE_DIR) + "/tests/data/friction-share/n59-3K-constant.txt";
    std::ifstream in(path);
    EXPECT_TRUE(in.good()) << "cannot read " << path;
    RestingScene scene;
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream words(line);
        std::string key;
        std::size_t count = 0;
        if (line.empty() || line[0] == '#' || !(words >> key >> count)) {
            continue;
        }
        for (std::size_t k = 0; k < count && std::getline(in, line); ++k) {
            std::istringstream row(line);
            if (key == "monomers") {
                double q[10] = {};
                for (double& value : q) {
                    row >> value;
                }
                scene.particles.add({q[0], q[1], q[2]}, {q[3], q[4], q[5]}, {q[6], q[7], q[8]},
                                    q[9], physics.density_g_cm3);
            } else if (key == "contacts") {
                Contact c;
                int loading = 0;
                row >> c.a >> c.b >> c.distance_cm >> loading >> c.elastic_dyn;
                c.loading = loading != 0;
                scene.history.push_back(c);
            }
        }
    }
    const auto [r_min, r_max] = scene.particles.radius_range();
    const StiffnessAndStep springs = stiffness_and_step(physics, r_min, r_max, 1.0);
    scene.coefficients = pair_coefficients(physics, springs);
    scene.dt_s = springs.dt_s;
    return scene;
}

// The clamped friction stops each contact's slip within one step, but a
// monomer with n contacts receives n such impulses at once: beyond n = 2 they
// reverse its slip, and E_low creeps up at a rate that no halving of Δt cures
// (the bound scales as 1/Δt). In real paper-profile growths at 3 K this
// redid 14 of the collisions 30–68 and failed collision 69 after three
// halvings (docs/measurements/friction-share.md). The coordinated form
// divides each bound by the larger contact count of the pair's monomers: on
// the stored aggregate E_low only falls.
TEST(CoordinatedFriction, AStoredAggregateDoesNotCreep) {
    PhysicsParameters physics = paper_profile();
    const RestingScene aggregate = stored_aggregate(physics);
    ASSERT_EQ(aggregate.particles.size(), 59u);
    ASSERT_EQ(aggregate.history.size(), 173u);
    constexpr std::uint64_t steps = 256 * FailureWatch::energy_window;
    const WatchedRun clamped = watch(aggregate, physics, steps);
    physics.friction = Friction::coordinated;
    const WatchedRun coordinated = watch(stored_aggregate(physics), physics, steps);
    std::printf("stored 59-monomer aggregate, %llu steps; largest rise of E_low above its running "
                "minimum: clamped friction %.3e erg, coordinated %.3e erg; tolerance %.3e erg\n",
                static_cast<unsigned long long>(steps), clamped.energy.largest_rise_erg,
                coordinated.energy.largest_rise_erg, clamped.tolerance_erg);
    EXPECT_GT(clamped.energy.largest_rise_erg, 0.25 * clamped.tolerance_erg);
    EXPECT_TRUE(coordinated.failure.empty()) << coordinated.failure;
    EXPECT_LE(coordinated.energy.largest_rise_erg, 1e-3 * clamped.tolerance_erg);
}

// Energy injected at a quarter of the tolerance per check window, far below
// what a window-by-window rule would flag, is caught once it adds up to the
// tolerance above the running minimum.
TEST(AccumulatedEnergyRule, CatchesASlowCreep) {
    const PhysicsParameters physics = paper_profile();
    const RestingScene scene = resting_pair(physics);
    const double quarter = 0.25 * watch(scene, physics, 0).tolerance_erg;
    const WatchedRun run = watch(scene, physics, 40 * FailureWatch::energy_window,
                                 [quarter](System& system) { inject(system, quarter); });
    ASSERT_FALSE(run.failure.empty());
    EXPECT_NE(run.failure.find("running minimum"), std::string::npos) << run.failure;
    // Four injections (one after each check) reach the tolerance, to rounding;
    // the fifth exceeds it.
    EXPECT_GE(run.steps, 5 * FailureWatch::energy_window) << run.failure;
    EXPECT_LE(run.steps, 6 * FailureWatch::energy_window) << run.failure;
    EXPECT_LT(run.energy.largest_window_rise_erg, 0.5 * run.tolerance_erg);
}

// A time step beyond the stable one is caught: at f_dt = 2 the contacts'
// ω Δt ≈ 2.1 exceeds velocity Verlet's limit of 2. (At f_dt = 0.8, ω Δt ≈
// 0.84: stable, and with both clamps E_low does not rise there.)
TEST(AccumulatedEnergyRule, CatchesATooLargeTimeStep) {
    PhysicsParameters physics = paper_profile();
    physics.dt_factor = 2.0;
    const RestingScene scene = resting_cluster(physics);
    const WatchedRun run = watch(scene, physics, 100 * FailureWatch::energy_window);
    ASSERT_FALSE(run.failure.empty());
    EXPECT_NE(run.failure.find("running minimum"), std::string::npos) << run.failure;
    std::printf("f_dt = 2: caught at step %llu: %s\n", static_cast<unsigned long long>(run.steps),
                run.failure.c_str());
}

// physics.md §6.3: ε never falls below the rounding of E_low itself, 64 ulp of
// the sum of the magnitudes of its terms. With a monomer of 2.5e-8 cm in the
// scene the smallest pair's 1e-3 |U(h_min)| is ~1e-28 erg, far below the
// rounding of the terms of two monomers of 1e-5 cm (~7e-27 erg): rises
// between the two are judged against the floor and pass.
TEST(AccumulatedEnergyRule, ToleranceHasARoundingFloor) {
    EXPECT_EQ(energy_tolerance_erg(1.5e-16, 1e-12), 1.5e-16);
    EXPECT_EQ(energy_tolerance_erg(1e-60, 1e-10), 64.0 * 0x1p-52 * 1e-10);
    const PhysicsParameters physics = paper_profile();
    RestingScene scene = resting_pair(physics);
    scene.particles.add({0, 20.0 * r0, 0}, {}, {}, 2.5e-8, physics.density_g_cm3);
    const double floor = 64.0 * 0x1p-52 *
                         std::abs(System(scene.particles, scene.coefficients, scene.dt_s)
                                      .energy()
                                      .lower_bound_magnitude());
    const double per_window = 0.05 * floor;
    const WatchedRun run = watch(scene, physics, 8 * FailureWatch::energy_window,
                                 [per_window](System& system) { inject(system, per_window); });
    std::printf("r_min 2.5e-8 cm: 1e-3 |U(h_min)| = %.3e erg, floor %.3e erg, largest rise %.3e "
                "erg\n",
                run.tolerance_erg, floor, run.energy.largest_rise_erg);
    EXPECT_TRUE(run.failure.empty()) << run.failure;
    // Without the floor this would have failed.
    EXPECT_GT(run.energy.largest_rise_erg, run.tolerance_erg);
}

// A monomer of 1e-12 cm touching one of 7e-10 cm (radii a lognormal σ = 3
// draws; issue 14, item 7), overlapping by a few units in the last place of
// its coordinate (~1e-25 cm) as a sticking placement leaves it. Its contact
// spring pushes it out, but x += v Δt rounds to no change for thousands of
// steps (v Δt < ½ ulp(x)) while the force keeps doing work on v: kinetic
// energy from nothing, far above 64 ulp of E_low and above 1e-3 |U(h_min)|,
// and a halved Δt creates as much (x stands still longer). The rule's floor
// counts this rounding of the integration (W), so the run passes; W is what
// was created.
TEST(AccumulatedEnergyRule, ToleranceCountsTheRoundingOfTheIntegration) {
    const PhysicsParameters physics = paper_profile();
    const double big = 7.0e-10;
    const double small = 1.0e-12;
    const StiffnessAndStep springs = stiffness_and_step(physics, small, big, 1.0);
    RestingScene scene;
    scene.particles.add({}, {}, {}, big, physics.density_g_cm3);
    const double touching = big + small;
    const double overlap = 2.0 * (std::nextafter(touching, 1.0) - touching);
    scene.particles.add({touching - overlap, 0, 0}, {}, {}, small, physics.density_g_cm3);
    scene.coefficients = pair_coefficients(physics, springs);
    scene.dt_s = springs.dt_s;
    const std::uint64_t steps = 16 * FailureWatch::energy_window;
    const WatchedRun run = watch(scene, physics, steps);
    scene.dt_s = 0.5 * springs.dt_s;
    const WatchedRun halved = watch(scene, physics, 2 * steps);

    const System start(scene.particles, scene.coefficients, springs.dt_s);
    const double old_floor =
        energy_tolerance_erg(run.tolerance_erg, start.energy().lower_bound_magnitude());
    const double work = run.energy.rounding_work_erg - run.energy.rounding_work_at_minimum_erg;
    std::printf("radii 7e-10 and 1e-12 cm, overlap %.3e cm, %llu steps: largest rise of E_low "
                "%.3e erg (at dt/2: %.3e erg); 1e-3 |U(h_min)| %.3e erg, 64 ulp of the terms "
                "%.3e erg; rounding of the integration W %.3e erg\n",
                overlap, static_cast<unsigned long long>(steps), run.energy.largest_rise_erg,
                halved.energy.largest_rise_erg, run.tolerance_erg,
                energy_tolerance_erg(0.0, start.energy().lower_bound_magnitude()), work);
    EXPECT_TRUE(run.failure.empty()) << run.failure;
    EXPECT_TRUE(halved.failure.empty()) << halved.failure;
    EXPECT_EQ(run.steps, steps);
    // The rule without W would have failed, at either step.
    EXPECT_GT(run.energy.largest_rise_erg, 10.0 * old_floor);
    EXPECT_GT(halved.energy.largest_rise_erg, 10.0 * old_floor);
    // W is what rounding created: the rise, to rounding of its own.
    EXPECT_NEAR(run.energy.largest_rise_erg, work, 1e-3 * work);
}

// W at the paper's radii: over a resting 45-monomer cluster's 2e5 steps it
// stays far below 1e-3 |U(h_min)|, so it never changes a verdict there.
TEST(AccumulatedEnergyRule, RoundingOfTheIntegrationIsNegligibleAtPaperRadii) {
    const PhysicsParameters physics = paper_profile();
    const WatchedRun run = watch(resting_cluster(physics), physics, 200000);
    std::printf("45 monomers of 1e-5 cm, 2e5 steps: W %.3e erg, 1e-3 |U(h_min)| %.3e erg\n",
                run.energy.rounding_work_erg, run.tolerance_erg);
    EXPECT_TRUE(run.failure.empty()) << run.failure;
    EXPECT_NE(run.energy.rounding_work_erg, 0.0);
    EXPECT_LT(std::abs(run.energy.rounding_work_erg), 1e-5 * run.tolerance_erg);
}

} // namespace
} // namespace dustgrow
