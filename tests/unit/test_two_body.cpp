// SPDX-License-Identifier: GPL-3.0-or-later
// Two-body collisions against closed forms (physics.md §3–5, accuracy.md).
#include "dustgrow/core/error.hpp"
#include "dustgrow/core/random.hpp"
#include "dustgrow/dem/two_body.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace dustgrow {
namespace {

TwoBodySetup elastic(double k_ratio, double speed_cm_s) {
    TwoBodySetup s;
    s.physics.hamaker_erg = 0.0;
    s.physics.mu_slide = 0.0;
    s.physics.mu_roll = 0.0;
    s.physics.k_out_over_k_in = k_ratio;
    s.speed_cm_s = speed_cm_s;
    return s;
}

// A = 0, μ = 0: the rebound speed ratio is √(k_out/k_in).
TEST(TwoBody, RestitutionIsTheSquareRootOfTheStiffnessRatio) {
    for (const double k_ratio : {0.2, 0.4, 1.0}) {
        for (const double speed : {0.05, 0.3, 1.0, 5.0, 30.0}) {
            for (const double r2 : {1e-5, 2.3e-5}) {
                TwoBodySetup s = elastic(k_ratio, speed);
                s.radius_2_cm = r2;
                const TwoBodyResult r = run_two_body(s);
                ASSERT_EQ(r.outcome, TwoBodyOutcome::separated);
                ASSERT_TRUE(r.restitution.has_value());
                EXPECT_NEAR(*r.restitution, std::sqrt(k_ratio), 1e-3)
                    << "k_ratio " << k_ratio << " speed " << speed << " r2 " << r2;
            }
        }
    }
}

// The clamped switch (physics.md §3.2) keeps the restitution: A = 0, μ = 0,
// head on (scale-free without cohesion, so the step and the contact phase are
// varied, not the speed), within 1e-3 of √c at f_dt = 0.01 and 0.05, and
// by little from the literal switch's (the clamp binds only near the turning
// point, where the surplus would reverse the approach within a step).
TEST(TwoBody, ClampedHysteresisKeepsTheRestitution) {
    const double k_ratio = 0.4;
    for (const double factor : {0.01, 0.05}) {
        RandomStream rng(2027, 3, static_cast<std::uint64_t>(factor * 1e4), 0);
        double largest_error = 0.0;
        double largest_change = 0.0;
        for (int phase = 0; phase < 40; ++phase) {
            TwoBodySetup s = elastic(k_ratio, 1.0);
            s.physics.dt_factor = factor;
            const double dt = make_two_body_scene(s).springs.dt_s;
            s.gap_cm = rng.uniform01() * s.speed_cm_s * dt; // contact within the first step
            const TwoBodyResult clamped = run_two_body(s);
            s.physics.hysteresis = Hysteresis::literal;
            const TwoBodyResult literal = run_two_body(s);
            ASSERT_TRUE(clamped.restitution.has_value());
            ASSERT_TRUE(literal.restitution.has_value());
            const double error = std::abs(*clamped.restitution - std::sqrt(k_ratio));
            EXPECT_LT(error, 1e-3) << "dt_factor " << factor << " phase " << phase;
            largest_error = std::max(largest_error, error);
            largest_change =
                std::max(largest_change, std::abs(*clamped.restitution - *literal.restitution));
        }
        std::printf("dt_factor %g: clamped restitution within %.2e of sqrt(c), at most %.2e "
                    "from the literal switch's\n",
                    factor, largest_error, largest_change);
        EXPECT_LT(largest_change, factor == 0.01 ? 2e-4 : 3e-3);
    }
}

// A = 0, no friction, k_out = k_in: the energy error after the collision,
// averaged over random contact phases, is second order in dt; every run at
// the default dt factor stays below 5e-5 of the kinetic energy.
TEST(TwoBody, EnergyErrorIsSecondOrderInTheTimeStep) {
    const std::vector<double> factors = {0.04, 0.02, 0.01, 0.005, 0.0025};
    const int phases = 100;
    std::vector<double> mean_error;
    for (const double factor : factors) {
        RandomStream rng(2026, 1, static_cast<std::uint64_t>(factor * 1e6), 0);
        double sum = 0.0;
        for (int k = 0; k < phases; ++k) {
            TwoBodySetup s = elastic(1.0, 1.0);
            s.physics.dt_factor = factor;
            const double dt = make_two_body_scene(s).springs.dt_s;
            s.gap_cm = rng.uniform01() * s.speed_cm_s * dt; // contact within the first step
            const TwoBodyResult r = run_two_body(s);
            ASSERT_EQ(r.outcome, TwoBodyOutcome::separated);
            sum += r.energy_drift_rel;
            if (factor == 0.01) {
                EXPECT_LT(r.energy_drift_rel, 5e-5) << "phase " << k;
            }
        }
        mean_error.push_back(sum / phases);
    }
    // Least-squares slope of log(error) against log(dt factor).
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = static_cast<double>(factors.size());
    for (std::size_t i = 0; i < factors.size(); ++i) {
        const double x = std::log(factors[i]);
        const double y = std::log(mean_error[i]);
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    EXPECT_GE(slope, 1.5);
    for (std::size_t i = 0; i < factors.size(); ++i) {
        std::printf("dt_factor %-7g mean relative energy error %.3e\n", factors[i], mean_error[i]);
    }
    std::printf("fitted log-log slope %.3f\n", slope);
}

// With cohesion a slow head-on collision sticks, and the pair comes to rest
// with its overlap in the rest band of the hysteretic spring,
// 2 F_vdW(h_min)/k_in ≤ δ ≤ 2 F_vdW(h_min)/k_out.
TEST(TwoBody, CohesiveCollisionRestsInsideTheHysteresisBand) {
    struct Case {
        double r1, r2, speed;
    };
    for (const Profile profile : {Profile::paper, Profile::fast})
        for (const Case& c :
             {Case{1e-5, 1e-5, 0.1}, Case{1e-5, 1e-5, 1.0}, Case{4.2e-6, 2.3e-5, 0.3}}) {
            TwoBodySetup s;
            apply_profile(s.physics, profile);
            s.radius_1_cm = c.r1;
            s.radius_2_cm = c.r2;
            s.speed_cm_s = c.speed;
            const TwoBodyResult r = run_two_body(s);
            ASSERT_EQ(r.outcome, TwoBodyOutcome::stuck);
            EXPECT_FALSE(r.restitution.has_value());
            const double pull = vdw_force_dyn(c.r1, c.r2, s.physics.h_min_cm, s.physics.hamaker_erg,
                                              s.physics.h_min_cm);
            const double low = 2.0 * pull / r.k_in_dyn_cm;
            const double high = 2.0 * pull / r.k_out_dyn_cm;
            EXPECT_GE(r.final_overlap_cm, low * (1.0 - 1e-6)) << c.r1 << " " << c.speed;
            EXPECT_LE(r.final_overlap_cm, high * (1.0 + 1e-6)) << c.r1 << " " << c.speed;
            // At rest: what is left is the step-to-step jitter of the hysteretic
            // switch, a few kicks of the contact force, ≪ the impact speed.
            EXPECT_LT(r.final_relative_speed_cm_s, 1e-2 * c.speed) << c.r1 << " " << c.speed;
            EXPECT_LT(r.energy_final_erg, r.energy_initial_erg);
            // The clamped switch (physics.md §3.2) lets a resting contact creep
            // to the top of the band at a speed ∝ dt: there by the end.
            EXPECT_NEAR(r.final_overlap_cm, high, 1e-3 * high) << c.r1 << " " << c.speed;
            // The literal switch rests anywhere inside the band.
            s.physics.hysteresis = Hysteresis::literal;
            const TwoBodyResult lit = run_two_body(s);
            ASSERT_EQ(lit.outcome, TwoBodyOutcome::stuck);
            EXPECT_GE(lit.final_overlap_cm, low * (1.0 - 1e-6)) << c.r1 << " " << c.speed;
            EXPECT_LE(lit.final_overlap_cm, high * (1.0 + 1e-6)) << c.r1 << " " << c.speed;
        }
}

/// Contact-point relative velocity of the pair (§3.3) and its tangential part.
struct ContactKinematics {
    Vec3 tangential;
    double elastic_force;
    double kappa; ///< 1/m_a + 1/m_b + |s_a|²/I_a + |s_b|²/I_b
    Vec3 relative_spin;
    double rolling_rate_factor; ///< ℓ (1/I_a + 1/I_b), ℓ = 2 d r_a r_b/(r_a + r_b)²
};

ContactKinematics contact_kinematics(const System& system) {
    const ParticleState& p = system.particles();
    const Vec3 separation = p.position(1) - p.position(0);
    const double d = norm(separation);
    const Vec3 n = separation * (1.0 / d);
    const double sum = p.radius_cm[0] + p.radius_cm[1];
    const Vec3 lever_a = separation * (p.radius_cm[0] / sum);
    const Vec3 lever_b = separation * (-p.radius_cm[1] / sum);
    const Vec3 relative =
        (p.velocity(1) + cross(p.spin(1), lever_b)) - (p.velocity(0) + cross(p.spin(0), lever_a));
    ContactKinematics k;
    k.tangential = relative - dot(relative, n) * n;
    EXPECT_EQ(system.contacts().size(), 1u);
    const Contact& c = system.contacts().front();
    k.elastic_force = c.elastic_dyn;
    k.kappa = 1 / p.mass_g[0] + 1 / p.mass_g[1] + norm_squared(lever_a) / p.inertia_g_cm2[0] +
              norm_squared(lever_b) / p.inertia_g_cm2[1];
    k.relative_spin = p.spin(0) - p.spin(1);
    const double lever = 2.0 * d * p.radius_cm[0] * p.radius_cm[1] / (sum * sum);
    k.rolling_rate_factor = lever * (1 / p.inertia_g_cm2[0] + 1 / p.inertia_g_cm2[1]);
    return k;
}

/// A pair held in contact by van der Waals at the rest overlap of a spring
/// with k_in = k_out, at rest; callers then set velocities and spins.
TwoBodyScene resting_pair(double r1, double r2, double mu_slide, double mu_roll) {
    TwoBodySetup s;
    s.radius_1_cm = r1;
    s.radius_2_cm = r2;
    s.speed_cm_s = 0.0;
    s.gap_cm = 0.0;
    s.physics.k_out_over_k_in = 1.0;
    s.physics.mu_slide = mu_slide;
    s.physics.mu_roll = mu_roll;
    TwoBodyScene scene = make_two_body_scene(s);
    const double pull =
        vdw_force_dyn(r1, r2, s.physics.h_min_cm, s.physics.hamaker_erg, s.physics.h_min_cm);
    const double overlap = 2.0 * pull / scene.springs.k_in_dyn_cm;
    ParticleState& p = scene.system.modify_particles();
    p.set_position(0, {0, 0, 0});
    p.set_position(1, {r1 + r2 - overlap, 0, 0});
    p.set_velocity(0, {});
    p.set_velocity(1, {});
    return scene;
}

/// Change of the tangential contact-point speed |v_t| while the pair slips,
/// measured and as kinetic friction predicts (−μ_s |F_el| κ dt per step, the
/// force averaged over the step as velocity Verlet does). Steps until the
/// contact ends or |v_t| falls to 20 friction kicks, where it starts to chatter.
struct Slip {
    double measured = 0.0;
    double predicted = 0.0;
    int steps = 0;
};

Slip measure_slip(System& system, double mu_slide) {
    Slip slip;
    ContactKinematics before = contact_kinematics(system);
    const double dt = system.dt_s();
    while (true) {
        system.step();
        if (system.contacts().empty()) {
            return slip;
        }
        const ContactKinematics after = contact_kinematics(system);
        if (norm(after.tangential) < 20.0 * mu_slide * after.kappa * after.elastic_force * dt) {
            return slip;
        }
        slip.measured += norm(after.tangential) - norm(before.tangential);
        slip.predicted -= mu_slide * dt * 0.5 *
                          (before.kappa * before.elastic_force + after.kappa * after.elastic_force);
        ++slip.steps;
        before = after;
    }
}

// While slipping, kinetic Coulomb friction decelerates the tangential
// contact-point velocity at |d v_t/dt| = μ_s |F_el| κ.
TEST(TwoBody, SlidingDecaysAtTheCoulombRate) {
    for (const double r2 : {1e-5, 2.3e-5}) {
        TwoBodyScene scene = resting_pair(1e-5, r2, 0.1, 0.0);
        System& system = scene.system;
        const double u = 0.5;
        ParticleState& p = system.modify_particles();
        const double m1 = p.mass_g[0];
        const double m2 = p.mass_g[1];
        p.set_velocity(0, {0, -u * m2 / (m1 + m2), 0});
        p.set_velocity(1, {0, u * m1 / (m1 + m2), 0});
        system.prepare();
        const Slip slip = measure_slip(system, 0.1);
        EXPECT_GT(slip.steps, 100);
        EXPECT_NEAR(slip.measured / slip.predicted, 1.0, 1e-3) << "r2 = " << r2;
        // Friction removed the tangential velocity almost entirely.
        EXPECT_LT(norm(contact_kinematics(system).tangential), 0.05 * u);
    }
}

// The same during an oblique impact: while the contact slips, the tangential
// contact-point speed falls at μ_s |F_el| κ. Here the centre line turns while
// the normal force grows, which by itself raises |v_t| by ≈0.5 % of the
// friction's effect over the slipping phase (measured with μ_s = 0), hence
// 1e-2 rather than the 1e-3 of the resting pair above.
TEST(TwoBody, ObliqueImpactSlipsAtTheCoulombRate) {
    for (const double r2 : {1e-5, 2.3e-5}) {
        TwoBodySetup s;
        s.radius_2_cm = r2;
        s.speed_cm_s = 1.0;
        s.impact_parameter_cm = 0.6 * (s.radius_1_cm + r2);
        s.physics.mu_roll = 0.0;
        TwoBodyScene scene = make_two_body_scene(s);
        System& system = scene.system;
        system.prepare();
        while (system.contacts().empty()) {
            system.step();
        }
        const Slip slip = measure_slip(system, s.physics.mu_slide);
        EXPECT_GT(slip.steps, 50) << "r2 = " << r2;
        EXPECT_NEAR(slip.measured / slip.predicted, 1.0, 1e-2) << "r2 = " << r2;
    }
}

// Rolling friction (§3.4–3.5): a couple ±ℓ n̂ × F_roll, so the relative spin
// ω_a − ω_b decays at μ_r |F_el| ℓ (1/I_a + 1/I_b), and the torques oppose it;
// for equal radii ℓ = d/2 = |s_a| = |s_b| (the reference code's rate).
TEST(TwoBody, RollingFrictionSlowsTheRelativeSpinAtItsRate) {
    for (const double r2 : {1e-5, 2e-5, 5e-5}) {
        TwoBodyScene scene = resting_pair(1e-5, r2, 0.0, 1e-5);
        System& system = scene.system;
        ParticleState& p = system.modify_particles();
        p.set_spin(0, {0, 2e4, 1e4});
        p.set_spin(1, {0, -1e4, 0});
        system.prepare();
        const Vec3 spin0 = contact_kinematics(system).relative_spin;
        EXPECT_LT(dot(system.particles().torque(0), spin0), 0.0);
        EXPECT_GT(dot(system.particles().torque(1), spin0), 0.0);
        ContactKinematics before = contact_kinematics(system);
        double measured = 0.0;
        double predicted = 0.0;
        const double dt = system.dt_s();
        for (int step = 0; step < 3000; ++step) {
            system.step();
            const ContactKinematics after = contact_kinematics(system);
            measured += norm(after.relative_spin) - norm(before.relative_spin);
            predicted -= 1e-5 * dt * 0.5 *
                         (before.elastic_force * before.rolling_rate_factor +
                          after.elastic_force * after.rolling_rate_factor);
            before = after;
        }
        ASSERT_LT(measured, 0.0);
        EXPECT_NEAR(measured / predicted, 1.0, 1e-3);
        // The spin direction is kept: only its magnitude decays.
        const Vec3 spin1 = contact_kinematics(system).relative_spin;
        EXPECT_NEAR(dot(spin1, spin0) / (norm(spin1) * norm(spin0)), 1.0, 1e-12);
    }
}

// [fix] of physics.md §3.4–3.5: for radii 1 : 2 and 1 : 5 a spinning pair held
// in contact by cohesion keeps its total angular momentum over 1e6 steps
// (|ΔL|/|L| ≤ 1e-12) with sliding and rolling friction on; the reference
// code's rolling torques, not opposite for unequal radii, drifted L_z by 7 %
// in 3e6 steps. Rolling friction only dissipates: the rotational energy of
// the relative spin never grows (sliding off, so rolling is all that acts on it).
TEST(TwoBody, RollingCoupleConservesAngularMomentumForUnequalRadii) {
    for (const double r2 : {2e-5, 5e-5}) {
        TwoBodyScene scene = resting_pair(1e-5, r2, 0.1, 1e-5);
        System& system = scene.system;
        ParticleState& p = system.modify_particles();
        p.set_spin(0, {1e3, 2e4, 1e4});
        p.set_spin(1, {0, -1e4, 3e3});
        system.prepare();
        const Vec3 l0 = system.angular_momentum();
        double worst = 0.0;
        for (int step = 1; step <= 1000000; ++step) {
            system.step();
            if (step % 1000 == 0) {
                ASSERT_EQ(system.contacts().size(), 1u) << "r2 " << r2 << " step " << step;
                worst = std::max(worst, norm(system.angular_momentum() - l0) / norm(l0));
            }
        }
        EXPECT_LE(worst, 1e-12) << "r2 " << r2;
        std::printf("radii 1 : %g: largest |dL|/|L| over 1e6 steps %.2e\n", r2 / 1e-5, worst);
    }
    for (const double r2 : {2e-5, 5e-5}) {
        TwoBodyScene scene = resting_pair(1e-5, r2, 0.0, 1e-5);
        System& system = scene.system;
        ParticleState& p = system.modify_particles();
        // Co-rotating, the case in which the reference torques fed energy in.
        p.set_spin(0, {0, 0, 2e4});
        p.set_spin(1, {0, 0, 1e4});
        system.prepare();
        const auto spin_energy = [&] {
            const ParticleState& q = system.particles();
            return 0.5 * q.inertia_g_cm2[0] * norm_squared(q.spin(0)) +
                   0.5 * q.inertia_g_cm2[1] * norm_squared(q.spin(1));
        };
        double last = spin_energy();
        for (int step = 0; step < 20000; ++step) {
            system.step();
            const double now = spin_energy();
            ASSERT_LE(now, last * (1.0 + 1e-15)) << "r2 " << r2 << " step " << step;
            last = now;
        }
    }
}

// Oblique impacts: linear and angular momentum are conserved to round-off,
// for equal and unequal radii (rolling friction acts as a couple, §3.5).
TEST(TwoBody, ObliqueImpactsConserveMomentum) {
    struct Case {
        double r2, impact_fraction, mu_roll, hamaker;
    };
    for (const Case& c : {Case{1e-5, 0.5, 1e-5, 4.7e-12}, Case{1e-5, 0.9, 1e-5, 0.0},
                          Case{2.3e-5, 0.6, 1e-5, 4.7e-12}, Case{4.2e-6, 0.3, 1e-5, 4.7e-12}}) {
        TwoBodySetup s;
        s.radius_2_cm = c.r2;
        s.speed_cm_s = 2.0;
        s.impact_parameter_cm = c.impact_fraction * (s.radius_1_cm + c.r2);
        s.physics.mu_roll = c.mu_roll;
        s.physics.hamaker_erg = c.hamaker;
        TwoBodyScene scene = make_two_body_scene(s);
        System& system = scene.system;
        system.prepare();
        const ParticleState& p = system.particles();
        const Vec3 p0 = system.linear_momentum();
        const Vec3 l0 = system.angular_momentum();
        const double p_scale =
            p.mass_g[0] * norm(p.velocity(0)) + p.mass_g[1] * norm(p.velocity(1));
        const double l_scale = p.mass_g[0] * norm(p.position(0)) * norm(p.velocity(0)) +
                               p.mass_g[1] * norm(p.position(1)) * norm(p.velocity(1));
        bool touched = false;
        double max_spin = 0.0;
        for (int step = 0; step < 20000; ++step) {
            system.step();
            touched = touched || !system.contacts().empty();
            max_spin = std::max(max_spin, norm(p.spin(0)));
            if (step % 100 == 0) {
                ASSERT_LT(norm(system.linear_momentum() - p0), 1e-13 * p_scale) << step;
                ASSERT_LT(norm(system.angular_momentum() - l0), 1e-12 * l_scale) << step;
            }
        }
        EXPECT_TRUE(touched);
        EXPECT_GT(max_spin, 0.0); // friction spun the monomers up
    }
}

// accuracy.md: stiff and soft springs, a 100 cm/s impact, the extreme radii of
// the paper, a 5-σ 1000 K projectile: a physical result or a named error.
TEST(TwoBody, StiffAndExtremeCasesEndPhysicallyOrWithANamedError) {
    struct Case {
        const char* name;
        double r1, r2, speed, stiffness_factor;
    };
    const Case cases[] = {
        {"stiffness x100", 1e-5, 1e-5, 1.0, 100.0},
        {"stiffness x0.01", 1e-5, 1e-5, 1.0, 0.01},
        {"100 cm/s head-on", 1e-5, 1e-5, 100.0, 1.0},
        {"0.042 um onto 0.23 um", 4.2e-6, 2.3e-5, 1.0, 1.0},
        {"0.23 um onto 0.042 um", 2.3e-5, 4.2e-6, 1.0, 1.0},
        {"5-sigma 1000 K, 0.042 um", 4.2e-6, 2.3e-5, 70.0, 1.0},
    };
    for (const Profile profile : {Profile::paper, Profile::fast})
        for (const Case& c : cases) {
            TwoBodySetup s;
            apply_profile(s.physics, profile); // the fast paths must survive them too
            s.radius_1_cm = c.r1;
            s.radius_2_cm = c.r2;
            s.speed_cm_s = c.speed;
            s.physics.stiffness_const *= c.stiffness_factor;
            try {
                const TwoBodyResult r = run_two_body(s);
                for (const double v : {r.final_overlap_cm, r.max_overlap_cm, r.energy_initial_erg,
                                       r.energy_final_erg, r.energy_drift_rel}) {
                    EXPECT_TRUE(std::isfinite(v)) << c.name;
                }
                EXPECT_LT(r.max_overlap_cm, 0.5 * std::min(c.r1, c.r2)) << c.name;
                EXPECT_TRUE(r.touched) << c.name;
                // The model only dissipates.
                EXPECT_LE(r.energy_final_erg,
                          r.energy_initial_erg + 1e-4 * std::abs(r.energy_initial_erg))
                    << c.name;
                if (r.restitution) {
                    EXPECT_GT(*r.restitution, 0.0) << c.name;
                    EXPECT_LE(*r.restitution, 1.0) << c.name;
                }
                std::printf("%-26s %-9s steps %-9llu max overlap %.3e cm\n", c.name,
                            to_string(r.outcome), static_cast<unsigned long long>(r.steps),
                            r.max_overlap_cm);
            } catch (const NumericalError& e) {
                EXPECT_NE(std::string(e.what()).find("numerical failure"), std::string::npos)
                    << c.name;
                std::printf("%-26s named error: %s\n", c.name, e.what());
            }
        }
}

// Swapping which monomer is which mirrors the collision: same outcome,
// restitution and overlaps (the corrected contact-point velocity is symmetric).
TEST(TwoBody, LabellingOfTheMonomersDoesNotMatter) {
    TwoBodySetup s;
    s.radius_1_cm = 4.2e-6;
    s.radius_2_cm = 2.3e-5;
    s.speed_cm_s = 40.0;
    s.impact_parameter_cm = 1e-5;
    s.time_s = 2e-7; // the impact and its rebound (or capture), ~2e5 steps
    TwoBodySetup swapped = s;
    std::swap(swapped.radius_1_cm, swapped.radius_2_cm);
    const TwoBodyResult a = run_two_body(s);
    const TwoBodyResult b = run_two_body(swapped);
    EXPECT_EQ(a.outcome, b.outcome);
    EXPECT_NEAR(a.max_overlap_cm, b.max_overlap_cm, 1e-9 * a.max_overlap_cm);
    EXPECT_NEAR(a.energy_final_erg, b.energy_final_erg, 1e-9 * std::abs(a.energy_initial_erg));
    ASSERT_EQ(a.restitution.has_value(), b.restitution.has_value());
    if (a.restitution) {
        EXPECT_NEAR(*a.restitution, *b.restitution, 1e-9);
    }
}

TEST(TwoBody, BadInputNamesTheValue) {
    TwoBodySetup s;
    s.radius_1_cm = -1e-5;
    EXPECT_THROW(run_two_body(s), InputError);
    s = {};
    s.impact_parameter_cm = 1.0;
    try {
        run_two_body(s);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_EQ(e.parameter(), "impact_parameter_cm");
    }
    s = {};
    s.speed_cm_s = 0.0;
    s.physics.hamaker_erg = 0.0;
    EXPECT_THROW(run_two_body(s), InputError);
    s = {};
    s.time_s = -1.0;
    EXPECT_THROW(run_two_body(s), InputError);
}

TEST(TwoBody, FixedTimeRunsExactlyThatLong) {
    TwoBodySetup s;
    s.time_s = 1e-6;
    const TwoBodyResult r = run_two_body(s);
    EXPECT_EQ(r.steps, static_cast<std::uint64_t>(std::ceil(1e-6 / r.dt_s)));
}

} // namespace
} // namespace dustgrow
