// SPDX-License-Identifier: GPL-3.0-or-later
// The one-pair kernel against closed forms (physics.md §3).
#include "dustgrow/core/error.hpp"
#include "dustgrow/core/random.hpp"
#include "dustgrow/physics/pair_kernel.hpp"
#include "dustgrow/physics/parameters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace dustgrow {
namespace {

constexpr double hamaker = 4.7e-12;

struct RadiusPair {
    double a;
    double b;
};
const RadiusPair radius_pairs[] = {{1.0e-5, 1.0e-5}, {4.2e-6, 2.3e-5}};

double central_difference(double ra, double rb, double h, double step, double h_min) {
    return (vdw_potential_erg(ra, rb, h + step, hamaker, h_min) -
            vdw_potential_erg(ra, rb, h - step, hamaker, h_min)) /
           (2.0 * step);
}

// F_vdW = dU/dh (the force along increasing gap is −dU/dh), h from 1e-3 r to
// 10 r, with the clamp moved out of the way.
TEST(VanDerWaals, ForceIsTheGapDerivativeOfThePotential) {
    const double tiny_h_min = 1.0e-12;
    for (const RadiusPair& r : radius_pairs) {
        const double r_small = std::min(r.a, r.b);
        for (int k = 0; k <= 200; ++k) {
            const double h = r_small * std::pow(10.0, -3.0 + 4.0 * k / 200.0);
            const double force = vdw_force_dyn(r.a, r.b, h, hamaker, tiny_h_min);
            const double derivative = central_difference(r.a, r.b, h, 1e-6 * h, tiny_h_min);
            EXPECT_NEAR(derivative / force, 1.0, 1e-6) << "h = " << h << " ra = " << r.a;
        }
    }
}

// Across the h_min switch: above it the formula, below it the constant force
// F(h_min) with U continued linearly; the derivative is continuous there.
TEST(VanDerWaals, ForceAndPotentialAgreeAcrossTheHminSwitch) {
    const double h_min = 5.0e-6;
    for (const RadiusPair& r : radius_pairs) {
        const double at_switch = vdw_force_dyn(r.a, r.b, h_min, hamaker, h_min);
        for (const double h :
             {-2e-7, -1e-8, 0.0, 1e-6, 4.9e-6, 4.999e-6, 5.0e-6, 5.001e-6, 5.1e-6, 6e-6, 1e-5}) {
            const double force = vdw_force_dyn(r.a, r.b, h, hamaker, h_min);
            if (h <= h_min) {
                EXPECT_EQ(force, at_switch) << "h = " << h;
            }
            const double derivative = central_difference(r.a, r.b, h, 1e-8 * h_min, h_min);
            EXPECT_NEAR(derivative / force, 1.0, 1e-6) << "h = " << h << " ra = " << r.a;
        }
    }
}

// physics.md §11: 6.34e-8 dyn at h_min between equal monomers, 3.22e-6 dyn
// at h = 1e-6 cm (the unclamped formula).
TEST(VanDerWaals, MagnitudesOfThePaperProfile) {
    EXPECT_NEAR(vdw_force_dyn(1e-5, 1e-5, 5e-6, hamaker, 5e-6), 6.34e-8, 0.005e-8);
    EXPECT_NEAR(vdw_force_dyn(1e-5, 1e-5, 1e-6, hamaker, 1e-12), 3.22e-6, 0.005e-6);
    // Symmetric in the two radii.
    EXPECT_DOUBLE_EQ(vdw_force_dyn(4.2e-6, 2.3e-5, 3e-6, hamaker, 5e-6),
                     vdw_force_dyn(2.3e-5, 4.2e-6, 3e-6, hamaker, 5e-6));
}

// Far field: F → (32/3) A r_a³ r_b³ / z⁷ and U → −(16/9) A r_a³ r_b³ / z⁶.
TEST(VanDerWaals, FarFieldPowerLaws) {
    for (const RadiusPair& r : radius_pairs) {
        const double z = 3000.0 * (r.a + r.b);
        const double h = z - r.a - r.b;
        const double cubes = r.a * r.a * r.a * r.b * r.b * r.b;
        const double force = vdw_force_dyn(r.a, r.b, h, hamaker, 5e-6);
        const double energy = vdw_potential_erg(r.a, r.b, h, hamaker, 5e-6);
        EXPECT_NEAR(force / (32.0 / 3.0 * hamaker * cubes / std::pow(z, 7)), 1.0, 1e-5);
        EXPECT_NEAR(energy / (-16.0 / 9.0 * hamaker * cubes / std::pow(z, 6)), 1.0, 1e-5);
    }
}

// The square-root-free far-field form the force loop uses equals the z-form
// of §3.1 beyond the near limit (z = d there), to round-off.
TEST(VanDerWaals, FarFieldFormMatchesTheFormula) {
    const double h_min = 5.0e-6;
    for (const RadiusPair& r : radius_pairs) {
        const double sum = r.a + r.b;
        const double cubes = r.a * r.a * r.a * r.b * r.b * r.b;
        for (int k = 0; k <= 100; ++k) {
            const double h = h_min * std::pow(10.0, 3.0 * k / 100.0);
            const double d = sum + h;
            ASSERT_GE(d * d, vdw_near_limit_squared(sum, h_min));
            const double far = vdw_far_force_over_distance(d * d, sum, r.a - r.b, cubes, hamaker);
            EXPECT_NEAR(far * d / vdw_force_dyn(r.a, r.b, h, hamaker, h_min), 1.0, 1e-13)
                << "h = " << h;
        }
    }
}

// The far-field series of the potential's bracket stops once a term leaves
// the sum unchanged: the bits of all 37 terms (the full sum is written out
// here), for random radii and gaps across the series' range (x < 1/8), and
// the same energies through vdw_potential().
TEST(VanDerWaals, TheShortenedSeriesGivesTheBitsOfTheWholeOne) {
    RandomStream rng(2026, 1217, 0, 0);
    int series = 0;
    for (int k = 0; k < 20000; ++k) {
        const double ra = 1e-5 * std::exp(rng.uniform(-1.5, 1.5));
        const double rb = 1e-5 * std::exp(rng.uniform(-1.5, 1.5));
        const double gap = (ra + rb) * std::exp(rng.uniform(std::log(0.3), std::log(300.0)));
        const double sum = ra + rb;
        const double difference = ra - rb;
        const double z = sum + gap;
        const double x = 4.0 * ra * rb / ((z - difference) * (z + difference));
        if (!(x < 0.125)) {
            continue;
        }
        ++series;
        double whole = 0.0;
        double power = x * x * x;
        for (int n = 3; n < 40; ++n) {
            whole += (0.5 - 1.0 / n) * power;
            power *= x;
        }
        const VdwBracket b = vdw_bracket(ra, rb, gap);
        ASSERT_EQ(std::memcmp(&b.value, &whole, sizeof whole), 0)
            << "x = " << x << ": " << b.value << " against " << whole;
        ASSERT_EQ(std::memcmp(&b.magnitude, &whole, sizeof whole), 0);
    }
    EXPECT_GT(series, 10000);
}

constexpr double density = 2.25;

MonomerKinematics at(Vec3 position, double radius) {
    return {position, {}, {}, radius, sphere_mass_g(radius, density)};
}

MonomerKinematics moving(Vec3 position, Vec3 velocity, Vec3 spin, double radius) {
    return {position, velocity, spin, radius, sphere_mass_g(radius, density)};
}

PairCoefficients coefficients() {
    PairCoefficients c;
    c.hamaker_erg = hamaker;
    c.h_min_cm = 5e-6;
    c.mu_slide = 0.1;
    c.mu_roll = 1e-5;
    c.k_in_dyn_cm = 28.0;
    c.k_out_dyn_cm = 11.2;
    c.time_step_s = 1.8e-10;
    return c;
}

TEST(Contact, HysteresisSwitchesOnTheDistanceOfThePreviousStep) {
    PairCoefficients c = coefficients();
    c.hamaker_erg = 0.0;
    c.hysteresis = Hysteresis::literal;
    const double r = 1e-5;
    const double overlap = 1e-7;
    const MonomerKinematics a = at({}, r);
    const MonomerKinematics b = at({2 * r - overlap, 0, 0}, r);
    const double d = b.position_cm.x;
    const double realized_overlap = 2 * r - d; // what the placement gave in floating point
    EXPECT_NEAR(realized_overlap, overlap, 1e-12 * overlap);
    const PairForces approaching = pair_forces(a, b, d + 1e-12, c);
    EXPECT_TRUE(approaching.in_contact);
    EXPECT_TRUE(approaching.loading);
    EXPECT_DOUBLE_EQ(approaching.force_on_a_dyn.x, -0.5 * c.k_in_dyn_cm * realized_overlap);
    const PairForces receding = pair_forces(a, b, d - 1e-12, c);
    EXPECT_FALSE(receding.loading);
    EXPECT_DOUBLE_EQ(receding.force_on_a_dyn.x, -0.5 * c.k_out_dyn_cm * realized_overlap);
    // Standing still counts as not approaching.
    EXPECT_FALSE(pair_forces(a, b, d, c).loading);
    // Out of contact with A = 0: nothing at all.
    const PairForces apart = pair_forces(a, at({2 * r + 1e-9, 0, 0}, r), 0.0, c);
    EXPECT_FALSE(apart.in_contact);
    EXPECT_EQ(apart.force_on_a_dyn, Vec3{});
    EXPECT_EQ(apart.torque_on_a_dyn_cm, Vec3{});
}

// physics.md §3.2, clamped: |F_el| = k_out δ/2 + [u > 0] min((k_in − k_out) δ/2,
// μ_ab u/Δt), u = (d_prev − d)/Δt. A fast approach gets the whole surplus (the
// literal switch's bits), a slow one only what stops it within one step, a
// pair at rest or receding none, and a pair that was not in contact before
// (d_prev = ∞) all of it.
TEST(Contact, ClampedSwitchNeverMoreThanStopsTheApproach) {
    PairCoefficients c = coefficients();
    c.hamaker_erg = 0.0;
    c.mu_slide = 0.0;
    c.mu_roll = 0.0;
    PairCoefficients literal = c;
    literal.hysteresis = Hysteresis::literal;
    const double ra = 1e-5;
    const double rb = 2e-5;
    const MonomerKinematics a = at({}, ra);
    const MonomerKinematics b = at({ra + rb - 1e-8, 0, 0}, rb);
    const double d = b.position_cm.x;
    const double overlap = ra + rb - d;
    const double reduced = a.mass_g * b.mass_g / (a.mass_g + b.mass_g);
    const double dt = c.time_step_s;
    const double surplus = 0.5 * (c.k_in_dyn_cm - c.k_out_dyn_cm) * overlap;
    const double unloading = 0.5 * c.k_out_dyn_cm * overlap;
    // The approach speed at which the clamp starts to bind.
    const double binding_speed = surplus * dt / reduced;
    for (const double fraction : {1e-3, 0.1, 0.5, 0.999}) {
        const double previous = d + fraction * binding_speed * dt;
        const double u = (previous - d) / dt; // as represented
        const PairForces f = pair_forces(a, b, previous, c);
        const double expected = unloading + reduced * u / dt;
        EXPECT_TRUE(f.loading);
        EXPECT_NEAR(f.elastic_dyn, expected, 1e-9 * expected) << fraction;
        EXPECT_NEAR(-f.force_on_a_dyn.x, f.elastic_dyn, 1e-15 * f.elastic_dyn);
        // The surplus alone stops the approach within one step, never more:
        // the relative speed change it gives in Δt is at most u.
        EXPECT_LE((f.elastic_dyn - unloading) * dt / reduced, u * (1.0 + 1e-9)) << fraction;
    }
    for (const double fraction : {1.001, 10.0, 1e6}) {
        const double previous = d + fraction * binding_speed * dt;
        const PairForces f = pair_forces(a, b, previous, c);
        EXPECT_EQ(f.elastic_dyn, pair_forces(a, b, previous, literal).elastic_dyn) << fraction;
        EXPECT_EQ(f.elastic_dyn, 0.5 * c.k_in_dyn_cm * overlap) << fraction;
    }
    const double infinity = std::numeric_limits<double>::infinity();
    EXPECT_EQ(pair_forces(a, b, infinity, c).elastic_dyn, 0.5 * c.k_in_dyn_cm * overlap);
    EXPECT_EQ(pair_forces(a, b, d, c).elastic_dyn, unloading);
    EXPECT_FALSE(pair_forces(a, b, d, c).loading);
    EXPECT_EQ(pair_forces(a, b, d - 1e-12, c).elastic_dyn, unloading);
}

/// Two monomers of 1e-5 and 2e-5 cm overlapping by 1e-8 cm, a at rest: the
/// elastic force, the contact point's response to a tangential impulse κ,
/// and the slip speed that one step's Coulomb impulse μ_s |F_el| Δt κ stops.
struct SlipScene {
    double ra, rb, d;
    MonomerKinematics a;
    double elastic, kappa, binding_speed;
};
SlipScene slip_scene(const PairCoefficients& c) {
    const double ra = 1e-5;
    const double rb = 2e-5;
    const double d = ra + rb - 1e-8;
    const MonomerKinematics a = at({}, ra);
    const double elastic = 0.5 * c.k_out_dyn_cm * (ra + rb - d);
    const double kappa = (1.0 / a.mass_g + 1.0 / at({}, rb).mass_g) *
                         (1.0 + 2.5 * (d / (ra + rb)) * (d / (ra + rb)));
    return {ra, rb, d, a, elastic, kappa, c.mu_slide * elastic * kappa * c.time_step_s};
}

// Clamped friction: a slip slower than one step's Coulomb impulse gets the
// force that stops it within the step, |v_t|/(κ Δt); a faster one the Coulomb
// force μ_s |F_el|, with the literal friction's bits.
TEST(Contact, ClampedFrictionNeverReversesASlip) {
    PairCoefficients c = coefficients();
    c.hamaker_erg = 0.0;
    c.mu_roll = 0.0;
    PairCoefficients literal = c;
    literal.friction = Friction::literal;
    const auto [ra, rb, d, a, elastic, kappa, binding_speed] = slip_scene(c);
    for (const double fraction : {1e-3, 0.3, 0.999, 1.001, 30.0}) {
        const MonomerKinematics b = moving({d, 0, 0}, {0, fraction * binding_speed, 0}, {}, rb);
        const PairForces f = pair_forces(a, b, d, c);
        const PairForces g = pair_forces(a, b, d, literal);
        EXPECT_NEAR(g.force_on_a_dyn.y, c.mu_slide * elastic, 1e-12 * c.mu_slide * elastic);
        if (fraction < 1.0) {
            const double stop = fraction * binding_speed / (kappa * c.time_step_s);
            EXPECT_NEAR(f.force_on_a_dyn.y, stop, 1e-9 * stop) << fraction;
            // The impulse of one step stops the slip, no more.
            EXPECT_LE(f.force_on_a_dyn.y * c.time_step_s * kappa,
                      fraction * binding_speed * (1.0 + 1e-9));
        } else {
            EXPECT_EQ(f.force_on_a_dyn, g.force_on_a_dyn) << fraction;
            EXPECT_EQ(f.torque_on_a_dyn_cm, g.torque_on_a_dyn_cm) << fraction;
        }
    }
}

// Coordinated friction: the clamp's bound divided by the share, the larger
// contact count of the two monomers (at least 1); a share of 1 is the clamped
// form's bits, a fast slip still gets the Coulomb force.
TEST(Contact, CoordinatedFrictionDividesTheClampByTheShare) {
    EXPECT_EQ(friction_share(0.0, 0.0), 1.0);
    EXPECT_EQ(friction_share(1.0, 0.0), 1.0);
    EXPECT_EQ(friction_share(3.0, 5.0), 5.0);
    EXPECT_EQ(friction_share(6.0, 2.0), 6.0);
    PairCoefficients c = coefficients();
    c.hamaker_erg = 0.0;
    const auto [ra, rb, d, a, elastic, kappa, binding_speed] = slip_scene(c);
    const Vec3 separation{d, 0, 0};
    for (const double fraction : {1e-3, 0.1, 0.3, 2.0, 30.0}) {
        const MonomerKinematics b = moving(separation, {0, fraction * binding_speed, 0}, {}, rb);
        const NearPairConstants k = near_pair_constants(ra, rb, a.mass_g, b.mass_g, c);
        const MonomerMotion ma{a.velocity_cm_s, a.spin_rad_s};
        const MonomerMotion mb{b.velocity_cm_s, b.spin_rad_s};
        const PairForces clamped = near_pair_forces(k, ma, mb, separation, d * d, d, c);
        const PairForces one = near_pair_forces(k, ma, mb, separation, d * d, d, c, 1.0);
        EXPECT_EQ(one.force_on_a_dyn, clamped.force_on_a_dyn) << fraction;
        EXPECT_EQ(one.torque_on_a_dyn_cm, clamped.torque_on_a_dyn_cm) << fraction;
        EXPECT_EQ(one.torque_on_b_dyn_cm, clamped.torque_on_b_dyn_cm) << fraction;
        const double share = 4.0;
        const PairForces shared = near_pair_forces(k, ma, mb, separation, d * d, d, c, share);
        const double coulomb = c.mu_slide * elastic;
        if (fraction < 1.0) {
            // Both clamps bind: the shared one stops the slip in `share` steps.
            const double stop = fraction * binding_speed / (kappa * c.time_step_s * share);
            EXPECT_NEAR(shared.force_on_a_dyn.y, stop, 1e-9 * stop) << fraction;
            EXPECT_NEAR(shared.force_on_a_dyn.y, clamped.force_on_a_dyn.y / share, 1e-12 * stop)
                << fraction;
        } else if (fraction < share) {
            // Only the shared clamp binds.
            EXPECT_NEAR(clamped.force_on_a_dyn.y, coulomb, 1e-12 * coulomb) << fraction;
            EXPECT_NEAR(shared.force_on_a_dyn.y, fraction / share * coulomb, 1e-9 * coulomb)
                << fraction;
        } else {
            // Neither binds: the Coulomb force, the same bits.
            EXPECT_EQ(shared.force_on_a_dyn, clamped.force_on_a_dyn) << fraction;
            EXPECT_NEAR(shared.force_on_a_dyn.y, coulomb, 1e-12 * coulomb) << fraction;
        }
    }
}

TEST(Contact, VanDerWaalsIsHeldAtHminInContact) {
    const PairCoefficients c = coefficients();
    const double r = 1e-5;
    const double d = 2 * r - 1e-7;
    const double overlap = 2 * r - d;
    const PairForces f = pair_forces(at({}, r), at({d, 0, 0}, r), 0.0, c);
    const double expected =
        vdw_force_dyn(r, r, c.h_min_cm, hamaker, c.h_min_cm) - 0.5 * c.k_out_dyn_cm * overlap;
    EXPECT_NEAR(f.force_on_a_dyn.x, expected, 1e-15 * std::abs(expected) + 1e-25);
}

// [fix] of physics.md §3.3: b's contact point moves with v_b + ω_b × s_b.
// Radii 2:1, ω_b = ω ẑ, n̂ = x̂: b's contact point moves at −ω r_b' ŷ, the
// reference code's −ω_b × s_a would say −ω r_a' ŷ. With v_a = −1.5 ω r_b' ŷ
// the true tangential velocity is +0.5 ω r_b' ŷ: friction on a is along +ŷ.
TEST(Contact, SlidingUsesTheCorrectedContactPointVelocity) {
    PairCoefficients c = coefficients();
    c.hamaker_erg = 0.0;
    c.mu_roll = 0.0;
    const double ra = 2e-5;
    const double rb = 1e-5;
    const double overlap = 1e-8;
    const double d = ra + rb - overlap;
    const double lever_b = d * rb / (ra + rb);
    const double omega = 1.0 / lever_b; // ω r_b' = 1 cm/s
    MonomerKinematics a = at({}, ra);
    a.velocity_cm_s = {0, -1.5, 0};
    c.hysteresis = Hysteresis::literal; // d = d_prev: k_out either way
    MonomerKinematics b = at({d, 0, 0}, rb);
    b.spin_rad_s = {0, 0, omega};
    const PairForces f = pair_forces(a, b, d, c);
    const double elastic = 0.5 * c.k_out_dyn_cm * overlap;
    EXPECT_NEAR(f.force_on_a_dyn.y, c.mu_slide * elastic, 1e-12 * elastic);
    EXPECT_NEAR(f.force_on_a_dyn.z, 0.0, 1e-20);
    // Torques: s_a × F_slide on a, s_b × (−F_slide) on b, both along +ẑ here.
    const double lever_a = d * ra / (ra + rb);
    EXPECT_NEAR(f.torque_on_a_dyn_cm.z, lever_a * c.mu_slide * elastic, 1e-12 * lever_a * elastic);
    EXPECT_NEAR(f.torque_on_b_dyn_cm.z, lever_b * c.mu_slide * elastic, 1e-12 * lever_b * elastic);
}

// Swapping a and b must give the opposite force and swapped torques: true of
// the corrected formula for any radii (the reference code's was not).
TEST(Contact, SwappingThePairMirrorsTheResult) {
    const PairCoefficients c = coefficients();
    const double ra = 2.3e-5;
    const double rb = 4.2e-6;
    MonomerKinematics a = moving({1e-6, -2e-6, 3e-7}, {0.3, -0.2, 0.5}, {1e4, -3e4, 2e4}, ra);
    MonomerKinematics b =
        moving({1e-6 + 2.5e-5, 4e-6, -2e-6}, {-0.4, 0.1, 0.2}, {-2e4, 5e3, 1e4}, rb);
    // Put b just inside contact along the line of centres.
    const Vec3 line = b.position_cm - a.position_cm;
    b.position_cm = a.position_cm + line * ((ra + rb - 3e-9) / norm(line));
    const double d = norm(b.position_cm - a.position_cm);
    const PairForces ab = pair_forces(a, b, d + 1e-10, c);
    const PairForces ba = pair_forces(b, a, d + 1e-10, c);
    ASSERT_TRUE(ab.in_contact);
    const double scale = norm(ab.force_on_a_dyn);
    const double torque_scale = norm(ab.torque_on_a_dyn_cm) + norm(ab.torque_on_b_dyn_cm);
    EXPECT_NEAR(norm(ab.force_on_a_dyn + ba.force_on_a_dyn), 0.0, 1e-13 * scale);
    EXPECT_NEAR(norm(ab.torque_on_a_dyn_cm - ba.torque_on_b_dyn_cm), 0.0, 1e-13 * torque_scale);
    EXPECT_NEAR(norm(ab.torque_on_b_dyn_cm - ba.torque_on_a_dyn_cm), 0.0, 1e-13 * torque_scale);
}

// Rolling friction (§3.4–3.5): the torques reduce the relative spin ω_a − ω_b.
TEST(Contact, RollingTorqueOpposesRelativeSpin) {
    PairCoefficients c = coefficients();
    c.mu_slide = 0.0;
    const double r = 1e-5;
    const double overlap = 5e-9;
    MonomerKinematics a = at({}, r);
    MonomerKinematics b = at({2 * r - overlap, 0, 0}, r);
    a.spin_rad_s = {0.0, 3e4, 1e4};
    b.spin_rad_s = {0.0, -1e4, 2e4};
    const Vec3 relative = a.spin_rad_s - b.spin_rad_s;
    const PairForces f = pair_forces(a, b, 2 * r - overlap, c);
    EXPECT_LT(dot(f.torque_on_a_dyn_cm, relative), 0.0);
    EXPECT_GT(dot(f.torque_on_b_dyn_cm, relative), 0.0);
    // Magnitude μ_r |F_el| |s|, perpendicular to n̂, no linear force.
    const double elastic = 0.5 * c.k_out_dyn_cm * overlap;
    const double lever = 0.5 * (2 * r - overlap);
    EXPECT_NEAR(norm(f.torque_on_a_dyn_cm), c.mu_roll * elastic * lever, 1e-12 * elastic * lever);
    EXPECT_NEAR(f.torque_on_a_dyn_cm.x, 0.0, 1e-30);
    const double vdw = vdw_force_dyn(r, r, c.h_min_cm, hamaker, c.h_min_cm);
    EXPECT_NEAR(f.force_on_a_dyn.x, vdw - elastic, 1e-12 * vdw);
    EXPECT_NEAR(f.force_on_a_dyn.y, 0.0, 1e-30);
    // A pure twist about n̂ feels no rolling friction.
    a.spin_rad_s = {5e4, 0, 0};
    b.spin_rad_s = {};
    EXPECT_EQ(pair_forces(a, b, 2 * r - overlap, c).torque_on_a_dyn_cm, Vec3{});
}

/// The reference code's torques (physics.md §3.4 before the fix): F_roll from
/// the spin times the lever s_a, applied with the levers s_a and s_b.
struct OldRolling {
    Vec3 torque_a, torque_b;
};
OldRolling old_rolling_torques(const MonomerKinematics& a, const MonomerKinematics& b,
                               double elastic, double mu_roll) {
    const Vec3 separation = b.position_cm - a.position_cm;
    const double sum = a.radius_cm + b.radius_cm;
    const Vec3 lever_a = separation * (a.radius_cm / sum);
    const Vec3 lever_b = separation * (-b.radius_cm / sum);
    const Vec3 rolling = cross(a.spin_rad_s - b.spin_rad_s, lever_a);
    const Vec3 roll = rolling * (-mu_roll * elastic / norm(rolling));
    return {cross(lever_a, roll), cross(lever_b, roll)};
}

// [fix] §3.4–3.5: for equal radii the couple with ℓ = d/2 is the reference
// form, to round-off.
TEST(Contact, RollingCoupleEqualsTheReferenceFormForEqualRadii) {
    PairCoefficients c = coefficients();
    c.mu_slide = 0.0;
    RandomStream rng(17, 2, 0, 0);
    for (int k = 0; k < 200; ++k) {
        const double r = 1e-5 * std::exp(0.3 * rng.normal());
        const Vec3 n = Vec3{rng.normal(), rng.normal(), rng.normal()};
        const double d = 2 * r * (1.0 - 1e-3 * rng.uniform01());
        MonomerKinematics a =
            moving({}, {}, Vec3{rng.normal(), rng.normal(), rng.normal()} * 1e4, r);
        MonomerKinematics b =
            moving(n * (d / norm(n)), {}, Vec3{rng.normal(), rng.normal(), rng.normal()} * 1e4, r);
        const PairForces f = pair_forces(a, b, std::numeric_limits<double>::infinity(), c);
        ASSERT_TRUE(f.in_contact);
        const OldRolling old = old_rolling_torques(a, b, f.elastic_dyn, c.mu_roll);
        const double scale = norm(old.torque_a);
        EXPECT_LE(norm(f.torque_on_a_dyn_cm - old.torque_a), 1e-14 * scale) << k;
        EXPECT_LE(norm(f.torque_on_b_dyn_cm - old.torque_b), 1e-14 * scale) << k;
    }
}

// [fix] §3.4–3.5: for any radii the rolling torques are a couple (opposite,
// so angular momentum is kept) whose power −ℓ μ_r |F_el| |ω_d × n̂| is never
// positive. The reference form fed energy in for co-rotating monomers of
// radii 1 : 3 with ω_a = 2 ω_b.
TEST(Contact, RollingCoupleIsOppositeAndOnlyDissipates) {
    PairCoefficients c = coefficients();
    c.mu_slide = 0.0;
    RandomStream rng(18, 2, 0, 0);
    for (int k = 0; k < 500; ++k) {
        const double ra = 1e-5 * std::exp(0.8 * rng.normal());
        const double rb = 1e-5 * std::exp(0.8 * rng.normal());
        const Vec3 n = Vec3{rng.normal(), rng.normal(), rng.normal()};
        const double d = (ra + rb) * (1.0 - 1e-3 * rng.uniform01());
        const MonomerKinematics a =
            moving({}, {}, Vec3{rng.normal(), rng.normal(), rng.normal()} * 1e4, ra);
        const MonomerKinematics b =
            moving(n * (d / norm(n)), {}, Vec3{rng.normal(), rng.normal(), rng.normal()} * 1e4, rb);
        const PairForces f = pair_forces(a, b, std::numeric_limits<double>::infinity(), c);
        ASSERT_TRUE(f.in_contact);
        EXPECT_EQ(f.torque_on_a_dyn_cm, -f.torque_on_b_dyn_cm) << k;
        const double power =
            dot(f.torque_on_a_dyn_cm, a.spin_rad_s) + dot(f.torque_on_b_dyn_cm, b.spin_rad_s);
        const Vec3 normal = n * (1.0 / norm(n));
        const double lever = 2.0 * d * ra * rb / ((ra + rb) * (ra + rb));
        const double expected =
            -lever * c.mu_roll * f.elastic_dyn * norm(cross(a.spin_rad_s - b.spin_rad_s, normal));
        EXPECT_LT(power, 0.0) << k;
        EXPECT_NEAR(power, expected, 1e-10 * std::abs(expected)) << k;
    }
    // The counterexample of the reference form.
    const double ra = 1e-5;
    const double rb = 3e-5;
    const MonomerKinematics a = moving({}, {}, {0, 0, 2e4}, ra);
    const MonomerKinematics b = moving({ra + rb - 1e-8, 0, 0}, {}, {0, 0, 1e4}, rb);
    const PairForces f = pair_forces(a, b, std::numeric_limits<double>::infinity(), c);
    const OldRolling old = old_rolling_torques(a, b, f.elastic_dyn, c.mu_roll);
    EXPECT_GT(dot(old.torque_a, a.spin_rad_s) + dot(old.torque_b, b.spin_rad_s), 0.0);
    EXPECT_LT(dot(f.torque_on_a_dyn_cm, a.spin_rad_s) + dot(f.torque_on_b_dyn_cm, b.spin_rad_s),
              0.0);
}

TEST(Contact, ZeroCoefficientsSwitchTermsOff) {
    PairCoefficients c = coefficients();
    c.mu_slide = 0.0;
    c.mu_roll = 0.0;
    const double r = 1e-5;
    MonomerKinematics a = moving({}, {0, 1, 0}, {1e4, 2e4, 3e4}, r);
    MonomerKinematics b = moving({2 * r - 1e-8, 0, 0}, {0, -1, 0}, {}, r);
    const PairForces f = pair_forces(a, b, 1.0, c);
    EXPECT_EQ(f.torque_on_a_dyn_cm, Vec3{});
    EXPECT_EQ(f.torque_on_b_dyn_cm, Vec3{});
    EXPECT_EQ(f.force_on_a_dyn.y, 0.0);
    EXPECT_EQ(f.force_on_a_dyn.z, 0.0);
}

TEST(Parameters, ValidateNamesTheBadValueAndRange) {
    PhysicsParameters p;
    EXPECT_NO_THROW(validate(p));
    p.k_out_over_k_in = 0.0;
    try {
        validate(p);
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.parameter(), "k_out_over_k_in");
        EXPECT_EQ(e.value(), "0");
        EXPECT_EQ(e.allowed(), "(0, 1]");
    }
    p = {};
    p.mu_roll = -1e-5;
    EXPECT_THROW(validate(p), InputError);
    p = {};
    p.dt_factor = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(validate(p), InputError);
    p = {};
    EXPECT_EQ(parse_friction("coordinated"), Friction::coordinated);
    EXPECT_EQ(to_string(Friction::coordinated), "coordinated");
    p.friction = Friction::coordinated;
    EXPECT_NO_THROW(validate(p));
    p.engine = Engine::batched; // its kernels count the contacts in its history table
    EXPECT_NO_THROW(validate(p));
    try {
        parse_friction("shared");
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.allowed(), "clamped, literal, coordinated");
    }
}

} // namespace
} // namespace dustgrow
