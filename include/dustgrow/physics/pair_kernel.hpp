// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The stateless pair-force kernel of physics.md §3 (paper §2.1): van der Waals
/// (Hamaker sphere-sphere with the h_min clamp), the half-overlap hysteretic
/// spring with the clamped loading switch (§3.2), kinetic sliding friction and
/// rolling friction as a couple (§3.4–3.5). Pure functions of two monomers'
/// state and the run's coefficients, marked DUSTGROW_HD so the CPU loop and a
/// GPU loop evaluate the same expressions. Terms whose coefficient is zero are
/// skipped.
///
/// Conventions: a and b are the two monomers, separation = x_b − x_a,
/// n̂ = separation/d, gap h = d − (r_a + r_b), overlap δ = −h. Forces are those
/// on a; b receives the opposite linear force.

#include "dustgrow/core/host_device.hpp"
#include "dustgrow/core/portable_log.hpp"
#include "dustgrow/core/vec3.hpp"
#include "dustgrow/physics/hysteresis.hpp"

#include <cmath>
#include <cstdint>

namespace dustgrow {

/// PairCoefficients::exact_index when every pair may be culled.
inline constexpr std::uint32_t no_exact_index = 0xffffffffu;

/// Coefficients of the pair forces for one run (one collision).
struct PairCoefficients {
    double hamaker_erg = 0.0;  ///< A; 0 switches van der Waals off
    double h_min_cm = 0.0;     ///< gap below which the van der Waals force is held constant
    double mu_slide = 0.0;     ///< μ_s; 0 switches sliding friction off
    double mu_roll = 0.0;      ///< μ_r; 0 switches rolling friction off
    double k_in_dyn_cm = 0.0;  ///< spring constant while approaching (loading)
    double k_out_dyn_cm = 0.0; ///< spring constant otherwise (unloading)
    /// How the spring switches between k_in and k_out (physics.md §3.2).
    Hysteresis hysteresis = Hysteresis::clamped;
    /// The discrete form of sliding and rolling friction.
    Friction friction = Friction::clamped;
    /// Δt of the run, which the clamped switch needs (the surplus may stop the
    /// approach within one step); System keeps it equal to its time step,
    /// halvings included.
    double time_step_s = 0.0;
    /// The van der Waals cut-off, a fast-path knob (0 = off): a pair that does
    /// not include particle `exact_index` feels no van der Waals force once its
    /// surface gap exceeds vdw_cutoff_radii × the larger radius. The force
    /// loop then walks a neighbour list instead of every pair.
    double vdw_cutoff_radii = 0.0;
    std::uint32_t exact_index = no_exact_index; ///< the free projectile, never culled
};

/// Square of the centre distance beyond which a culled pair feels no van der
/// Waals force: (r_a + r_b + cutoff · max(r_a, r_b))².
DUSTGROW_HD inline double vdw_cutoff_distance_squared(double radius_a_cm, double radius_b_cm,
                                                      double cutoff_radii) {
    const double larger = radius_a_cm > radius_b_cm ? radius_a_cm : radius_b_cm;
    const double reach = radius_a_cm + radius_b_cm + cutoff_radii * larger;
    return reach * reach;
}

/// Which terms a kernel call evaluates. RuntimeTerms decides from the
/// coefficients (a zero coefficient skips its term); FixedTerms fixes the
/// choice at compile time for loops specialised to a run's terms (they must
/// agree with the coefficients, and then give the same bits).
struct RuntimeTerms {
    static DUSTGROW_HD bool vdw(const PairCoefficients& c) { return c.hamaker_erg != 0.0; }
    static DUSTGROW_HD bool slide(const PairCoefficients& c) { return c.mu_slide != 0.0; }
    static DUSTGROW_HD bool roll(const PairCoefficients& c) { return c.mu_roll != 0.0; }
};

template <bool Vdw, bool Slide, bool Roll>
struct FixedTerms {
    static constexpr DUSTGROW_HD bool vdw(const PairCoefficients&) { return Vdw; }
    static constexpr DUSTGROW_HD bool slide(const PairCoefficients&) { return Slide; }
    static constexpr DUSTGROW_HD bool roll(const PairCoefficients&) { return Roll; }
};

/// Floor below which a tangential or rolling velocity is treated as zero, so
/// that its direction is never computed from round-off.
inline constexpr double friction_speed_floor_cm_s = 1.0e-13;

/// Friction::coordinated's share of a pair whose monomers had `contacts_a`
/// and `contacts_b` contacts at the previous force evaluation: the larger,
/// at least 1. Each contact's clamp stops its own slip within one step; a
/// monomer with n contacts receives n such impulses at once, which reverse
/// its slip (and feed energy in) once n > 2 unless each bound is divided by
/// the count (a Gershgorin bound on the contact points' mobility).
DUSTGROW_HD inline double friction_share(double contacts_a, double contacts_b) {
    const double larger = contacts_a > contacts_b ? contacts_a : contacts_b;
    return larger > 1.0 ? larger : 1.0;
}

/// Magnitude of the attractive van der Waals force (§3.1), from the pair's
/// radius sum, difference and cube product (r_a³ r_b³) — the form the force
/// loop evaluates. With z = r_a + r_b + max(h, h_min):
///   F = (A/6)·64 r_a³ r_b³ z / [(z² − (r_a+r_b)²)² (z² − (r_a−r_b)²)²],
/// where z² − (r_a+r_b)² is written as h_c (z + r_a + r_b) to avoid cancellation.
DUSTGROW_HD inline double vdw_force_dyn(double radius_sum_cm, double radius_difference_cm,
                                        double radius_cubed_product, double gap_cm,
                                        double hamaker_erg, double h_min_cm) {
    const double clamped_gap = gap_cm > h_min_cm ? gap_cm : h_min_cm;
    const double z = radius_sum_cm + clamped_gap;
    const double d1 = clamped_gap * (z + radius_sum_cm);
    const double d2 = (z - radius_difference_cm) * (z + radius_difference_cm);
    const double d1d2 = d1 * d2;
    return hamaker_erg * (32.0 / 3.0) * radius_cubed_product * z / (d1d2 * d1d2);
}

/// The same force from the two radii.
DUSTGROW_HD inline double vdw_force_dyn(double radius_a_cm, double radius_b_cm, double gap_cm,
                                        double hamaker_erg, double h_min_cm) {
    const double cubed_a = radius_a_cm * radius_a_cm * radius_a_cm;
    const double cubed_b = radius_b_cm * radius_b_cm * radius_b_cm;
    return vdw_force_dyn(radius_a_cm + radius_b_cm, radius_a_cm - radius_b_cm, cubed_a * cubed_b,
                         gap_cm, hamaker_erg, h_min_cm);
}

/// Square of the centre distance below which the gap is under h_min and the
/// van der Waals force is held at F(h_min): (r_a + r_b + h_min)².
DUSTGROW_HD inline double vdw_near_limit_squared(double radius_sum_cm, double h_min_cm) {
    const double limit = radius_sum_cm + h_min_cm;
    return limit * limit;
}

/// F/d for a pair at or beyond the near limit (h ≥ h_min), from d² alone:
/// there z = d, so F/d = (32/3) A r_a³ r_b³ / [(d² − (r_a+r_b)²)(d² − (r_a−r_b)²)]².
/// No square root: the form the vectorised force loop evaluates on every pair.
/// (d² − (r_a+r_b)² cancels to relative error ~ε(r_a+r_b)/(2h), harmless for h ≥ h_min.)
DUSTGROW_HD inline double vdw_far_force_over_distance(double distance_squared, double radius_sum_cm,
                                                      double radius_difference_cm,
                                                      double radius_cubed_product,
                                                      double hamaker_erg) {
    const double d1 = distance_squared - radius_sum_cm * radius_sum_cm;
    const double d2 = distance_squared - radius_difference_cm * radius_difference_cm;
    const double d1d2 = d1 * d2;
    return hamaker_erg * (32.0 / 3.0) * radius_cubed_product / (d1d2 * d1d2);
}

/// The bracket of the van der Waals potential (below), and the sum of the
/// magnitudes of the parts it adds up (the scale of its rounding).
struct VdwBracket {
    double value = 0.0;
    double magnitude = 0.0;
};

/// Which logarithm the potential takes: the C library's (the CPU engine), or
/// portable_log() (the batched engine, whose E_low must have the same bits
/// on the host and on the GPU; core/portable_log.hpp).
struct LibraryLog {
    DUSTGROW_HD double operator()(double x) const { return std::log(x); }
};
struct PortableLog {
    DUSTGROW_HD double operator()(double x) const { return portable_log(x); }
};

/// With x = 4 r_a r_b / D₂ (and 1 − x = D₁/D₂) the bracket is
/// g(x) = x/(2(1−x)) + x/2 + ln(1−x) = Σ_{n≥3} (1/2 − 1/n) xⁿ; the series is
/// used for small x, where the closed form would cancel to z⁻⁶ from z⁻² terms.
template <class Log = LibraryLog>
DUSTGROW_HD inline VdwBracket vdw_bracket(double radius_a_cm, double radius_b_cm,
                                          double clamped_gap_cm, Log log = {}) {
    const double sum = radius_a_cm + radius_b_cm;
    const double difference = radius_a_cm - radius_b_cm;
    const double z = sum + clamped_gap_cm;
    const double d1 = clamped_gap_cm * (z + sum);
    const double d2 = (z - difference) * (z + difference);
    const double x = 4.0 * radius_a_cm * radius_b_cm / d2;
    VdwBracket out;
    if (x < 0.125) {
        // The series' terms fall (each below 0.19 of the last: x < 1/8 and
        // the coefficients rise at most 1.5-fold), so once a term leaves the
        // sum unchanged every later one does too (rounding is monotonic):
        // stopping there gives the bits of all 37 terms, at a third of the
        // cost at the distances most pairs of an aggregate are at.
        // 0.5 − 1/n for n = 3 … 39, rounded as the expression rounds at run time.
        constexpr double coefficient[37] = {
            0.5 - 1.0 / 3,  0.5 - 1.0 / 4,  0.5 - 1.0 / 5,  0.5 - 1.0 / 6,  0.5 - 1.0 / 7,
            0.5 - 1.0 / 8,  0.5 - 1.0 / 9,  0.5 - 1.0 / 10, 0.5 - 1.0 / 11, 0.5 - 1.0 / 12,
            0.5 - 1.0 / 13, 0.5 - 1.0 / 14, 0.5 - 1.0 / 15, 0.5 - 1.0 / 16, 0.5 - 1.0 / 17,
            0.5 - 1.0 / 18, 0.5 - 1.0 / 19, 0.5 - 1.0 / 20, 0.5 - 1.0 / 21, 0.5 - 1.0 / 22,
            0.5 - 1.0 / 23, 0.5 - 1.0 / 24, 0.5 - 1.0 / 25, 0.5 - 1.0 / 26, 0.5 - 1.0 / 27,
            0.5 - 1.0 / 28, 0.5 - 1.0 / 29, 0.5 - 1.0 / 30, 0.5 - 1.0 / 31, 0.5 - 1.0 / 32,
            0.5 - 1.0 / 33, 0.5 - 1.0 / 34, 0.5 - 1.0 / 35, 0.5 - 1.0 / 36, 0.5 - 1.0 / 37,
            0.5 - 1.0 / 38, 0.5 - 1.0 / 39};
        double power = x * x * x;
        for (int n = 3; n < 40; ++n) {
            const double next = out.value + coefficient[n - 3] * power;
            if (next == out.value) {
                break;
            }
            out.value = next;
            power *= x;
        }
        out.magnitude = out.value; // a sum of positive terms
    } else {
        const double one_minus_x = d1 / d2;
        const double logarithm = log(one_minus_x);
        out.value = 0.5 * x / one_minus_x + 0.5 * x + logarithm;
        out.magnitude = 0.5 * x / one_minus_x + 0.5 * x - logarithm;
    }
    return out;
}

/// Van der Waals potential energy consistent with vdw_force_dyn (§3.1):
///   U(h) = −(A/6)[2 r_a r_b/D₁ + 2 r_a r_b/D₂ + ln(D₁/D₂)] for h ≥ h_min,
///   U(h) = U(h_min) − F(h_min)(h_min − h) below (the bracket: vdw_bracket()),
/// and the sum of the magnitudes of the parts it adds up (the bracket's terms
/// and, below h_min, the held force's linear term): the scale of its rounding,
/// which the energy rule's floor (physics.md §6.3) counts.
struct VdwPotential {
    double energy_erg = 0.0;
    double magnitude_erg = 0.0;
};

template <class Log = LibraryLog>
DUSTGROW_HD inline VdwPotential vdw_potential(double radius_a_cm, double radius_b_cm, double gap_cm,
                                              double hamaker_erg, double h_min_cm, Log log = {}) {
    const double clamped_gap = gap_cm > h_min_cm ? gap_cm : h_min_cm;
    const VdwBracket bracket = vdw_bracket(radius_a_cm, radius_b_cm, clamped_gap, log);
    VdwPotential out;
    out.energy_erg = -(hamaker_erg / 6.0) * bracket.value;
    out.magnitude_erg = (hamaker_erg / 6.0) * bracket.magnitude;
    if (gap_cm < h_min_cm) {
        const double linear =
            vdw_force_dyn(radius_a_cm, radius_b_cm, h_min_cm, hamaker_erg, h_min_cm) *
            (h_min_cm - gap_cm);
        out.energy_erg -= linear;
        out.magnitude_erg += linear;
    }
    return out;
}

/// The energy of vdw_potential() alone.
template <class Log = LibraryLog>
DUSTGROW_HD inline double vdw_potential_erg(double radius_a_cm, double radius_b_cm, double gap_cm,
                                            double hamaker_erg, double h_min_cm, Log log = {}) {
    return vdw_potential(radius_a_cm, radius_b_cm, gap_cm, hamaker_erg, h_min_cm, log).energy_erg;
}

/// A pair's share of E_low's van der Waals part (energy_breakdown(); the
/// batched engine's energy kernel): U(h), and where the cut-off applies to
/// the pair (`culled`: vdw_cutoff_radii > 0 and neither monomer is the exact
/// one) the potential of the cut-off force, shifted to 0 at the cut-off gap
/// and 0 beyond it, so that E_low stays a bound. The magnitude is the
/// unshifted U's.
template <class Log = LibraryLog>
DUSTGROW_HD inline VdwPotential vdw_pair_energy(double radius_a_cm, double radius_b_cm,
                                                double gap_cm, const PairCoefficients& c,
                                                bool culled, Log log = {}) {
    VdwPotential potential =
        vdw_potential(radius_a_cm, radius_b_cm, gap_cm, c.hamaker_erg, c.h_min_cm, log);
    if (culled) {
        // max(f_cut max(r_a, r_b), h_min), as std::max() orders its operands.
        const double larger = radius_a_cm < radius_b_cm ? radius_b_cm : radius_a_cm;
        const double reach = c.vdw_cutoff_radii * larger;
        const double cut = reach < c.h_min_cm ? c.h_min_cm : reach;
        potential.energy_erg =
            gap_cm > cut ? 0.0
                         : potential.energy_erg - vdw_potential_erg(radius_a_cm, radius_b_cm, cut,
                                                                    c.hamaker_erg, c.h_min_cm, log);
    }
    return potential;
}

/// Energy stored in the half-overlap spring (§3.2): k δ²/4.
DUSTGROW_HD inline double spring_energy_erg(double k_dyn_cm, double overlap_cm) {
    return 0.25 * k_dyn_cm * overlap_cm * overlap_cm;
}

/// Position, velocity, spin, radius and mass of one monomer, as the kernel sees it.
struct MonomerKinematics {
    Vec3 position_cm;
    Vec3 velocity_cm_s;
    Vec3 spin_rad_s;
    double radius_cm = 0.0;
    /// The clamped hysteresis needs the pair's reduced mass: set it (0 would
    /// silently make the clamp never bind, i.e. the literal switch).
    double mass_g = 0.0;
};

/// Magnitude of the elastic force |F_el| of a pair with overlap δ > 0
/// (physics.md §3.2), with d and d_prev the centre distances now and at the
/// previous force evaluation (d_prev = ∞ for a pair that was not in contact).
/// The pair is loading (approaching) when d < d_prev.
///   literal: k_in δ/2 while loading, k_out δ/2 otherwise.
///   clamped: k_out δ/2 + [u > 0] min((k_in − k_out) δ/2, μ_ab u/Δt), with
///            u = (d_prev − d)/Δt and μ_ab = m_a m_b/(m_a + m_b): the loading
///            surplus can stop the approach within one step but never reverse
///            it, so a resting contact no longer chatters between the springs.
/// The clamp is evaluated as min(k_in δ/2, k_out δ/2 + μ_ab u/Δt), the same
/// value rearranged, so that where it does not bind it gives the literal
/// switch's bits. Branch-free in the pair's values (selects only).
DUSTGROW_HD inline double elastic_force_dyn(double overlap_cm, double distance_cm,
                                            double previous_distance_cm, double reduced_mass_g,
                                            const PairCoefficients& c) {
    const bool loading = distance_cm < previous_distance_cm;
    const double unloading = 0.5 * c.k_out_dyn_cm * overlap_cm;
    const double full = 0.5 * c.k_in_dyn_cm * overlap_cm;
    // μ_ab u/Δt = μ_ab (d_prev − d)/Δt²: ∞ for d_prev = ∞.
    const double stopping =
        reduced_mass_g * (previous_distance_cm - distance_cm) / (c.time_step_s * c.time_step_s);
    const double clamped = unloading + stopping;
    const double loaded = c.hysteresis == Hysteresis::literal ? full
                          : clamped < full                    ? clamped
                                                              : full;
    return loading ? loaded : unloading;
}

/// Energy stored in the spring for diagnostics (§3.2): |F_el| δ/2, i.e.
/// k δ²/4 with the effective k = 2|F_el|/δ.
DUSTGROW_HD inline double stored_spring_energy_erg(double elastic_dyn, double overlap_cm) {
    return 0.5 * elastic_dyn * overlap_cm;
}

/// Contact part of one pair's interaction.
struct ContactForces {
    Vec3 force_on_a_dyn;      ///< elastic + sliding; b receives the opposite
    Vec3 torque_on_a_dyn_cm;  ///< s_a × F_slide + ℓ n̂ × F_roll
    Vec3 torque_on_b_dyn_cm;  ///< −s_b × F_slide − ℓ n̂ × F_roll
    double elastic_dyn = 0.0; ///< |F_el|
    bool loading = false;     ///< the pair is approaching (d < d_prev)
};

/// What a near pair's forces take from the two monomers' radii and masses
/// alone (and the run's coefficients): constant while the pair stays near,
/// so a force loop may keep them between steps. near_pair_constants()
/// evaluates them with the expressions the one-pair kernel uses, so forces
/// from kept constants have the same bits.
struct NearPairConstants {
    double radius_sum_cm = 0.0;    ///< r_a + r_b
    double reduced_mass_g = 0.0;   ///< μ_ab = m_a m_b/(m_a + m_b)
    double inverse_sum = 0.0;      ///< 1/(r_a + r_b)
    double lever_a = 0.0;          ///< s_a = lever_a (x_b − x_a): r_a/(r_a + r_b)
    double lever_b = 0.0;          ///< s_b = lever_b (x_b − x_a): −r_b/(r_a + r_b)
    double couple_lever = 0.0;     ///< ℓ/d = 2 r_a r_b/(r_a + r_b)²
    double inverse_inertias = 0.0; ///< 1/I_a + 1/I_b, I = 0.4 m r²
    double held_dyn = 0.0;         ///< F(h_min) (0 without van der Waals)
};

template <class Terms = RuntimeTerms>
DUSTGROW_HD inline NearPairConstants near_pair_constants(double radius_a_cm, double radius_b_cm,
                                                         double mass_a_g, double mass_b_g,
                                                         const PairCoefficients& c) {
    NearPairConstants k;
    k.radius_sum_cm = radius_a_cm + radius_b_cm;
    k.reduced_mass_g = mass_a_g * mass_b_g / (mass_a_g + mass_b_g);
    k.inverse_sum = 1.0 / (radius_a_cm + radius_b_cm);
    k.lever_a = radius_a_cm * k.inverse_sum;
    k.lever_b = -radius_b_cm * k.inverse_sum;
    k.couple_lever = 2.0 * radius_a_cm * radius_b_cm * k.inverse_sum * k.inverse_sum;
    k.inverse_inertias =
        2.5 / (mass_a_g * radius_a_cm * radius_a_cm) + 2.5 / (mass_b_g * radius_b_cm * radius_b_cm);
    if (Terms::vdw(c)) {
        const double cubed_a = radius_a_cm * radius_a_cm * radius_a_cm;
        const double cubed_b = radius_b_cm * radius_b_cm * radius_b_cm;
        k.held_dyn = vdw_force_dyn(k.radius_sum_cm, radius_a_cm - radius_b_cm, cubed_a * cubed_b,
                                   c.h_min_cm, c.hamaker_erg, c.h_min_cm);
    }
    return k;
}

/// Velocity and spin of one monomer, what the contact terms need beyond the
/// pair's constants.
struct MonomerMotion {
    Vec3 velocity_cm_s;
    Vec3 spin_rad_s;
};

/// Contact forces (§3.2–3.5) of a pair with overlap δ (0 gives all terms 0).
/// `separation` is x_b − x_a, `distance_cm` its length and `inverse_distance`
/// 1/d; `previous_distance_cm` is the centre distance of the previous force
/// evaluation (the loading/unloading switch, elastic_force_dyn()). Velocities
/// and spins are those available when forces are computed (the half-step
/// values of velocity Verlet).
/// Written with selects rather than branches on per-pair values, so that a
/// loop over pairs vectorises; only coefficients branch (a run-wide switch).
/// `share` (≥ 1) divides the clamped friction's bound, what stops the
/// slip within one step: Friction::coordinated passes the larger contact
/// count of the two monomers, so that the bounds of all the contacts of one
/// monomer together cannot reverse its slip (friction_share()); 1 is the
/// clamped form's bits.
template <class Terms = RuntimeTerms>
DUSTGROW_HD inline ContactForces contact_forces(const NearPairConstants& k, const MonomerMotion& a,
                                                const MonomerMotion& b, const Vec3& separation,
                                                double distance_cm, double inverse_distance,
                                                double overlap_cm, double previous_distance_cm,
                                                const PairCoefficients& c, double share = 1.0) {
    ContactForces out;
    out.loading = distance_cm < previous_distance_cm;
    const double reduced_mass = k.reduced_mass_g; // μ_ab
    const double elastic =
        elastic_force_dyn(overlap_cm, distance_cm, previous_distance_cm, reduced_mass, c);
    out.elastic_dyn = elastic;
    const Vec3 normal = separation * inverse_distance;
    out.force_on_a_dyn = -elastic * normal; // pushes a away from b
    if (!Terms::slide(c) && !Terms::roll(c)) {
        return out;
    }
    // Contact-point vectors from each centre; the contact point splits the
    // centre line in the ratio r_a : r_b.
    const double inverse_sum = k.inverse_sum;
    const Vec3 lever_a = separation * k.lever_a;
    const Vec3 lever_b = separation * k.lever_b;
    Vec3 slide;
    if (Terms::slide(c)) {
        // [fix] b's contact point moves with ω_b × s_b (the reference code used −ω_b × s_a).
        const Vec3 relative = (b.velocity_cm_s + cross(b.spin_rad_s, lever_b)) -
                              (a.velocity_cm_s + cross(a.spin_rad_s, lever_a));
        const Vec3 tangential = relative - dot(relative, normal) * normal;
        const double speed = std::sqrt(norm_squared(tangential));
        // Clamped: at most the force that stops the slip within one step,
        // |v_t|/(κ Δt) with κ = (1/m_a + 1/m_b)(1 + 2.5 (d/(r_a + r_b))²) the
        // contact point's response to a tangential impulse (solid spheres,
        // I = 0.4 m r²): written as a bound on |F|/|v_t|, so that where it does
        // not bind the result is the literal friction's bits.
        const double ratio = distance_cm * inverse_sum; // d/(r_a + r_b)
        const double stop_scale =
            reduced_mass / ((1.0 + 2.5 * ratio * ratio) * c.time_step_s * share);
        const double coulomb_scale = c.mu_slide * elastic / speed;
        const double scale = c.friction == Friction::literal ? coulomb_scale
                             : stop_scale < coulomb_scale    ? stop_scale
                                                             : coulomb_scale;
        slide = tangential * (speed > friction_speed_floor_cm_s ? scale : 0.0);
        out.force_on_a_dyn += slide;
    }
    out.torque_on_a_dyn_cm = cross(lever_a, slide);
    out.torque_on_b_dyn_cm = cross(lever_b, -slide);
    if (Terms::roll(c)) {
        // [fix] A couple with the lever ℓ = 2 d r_a r_b/(r_a + r_b)² (= d/2 for
        // equal radii, where it is the reference code's torque): opposite
        // torques ±ℓ n̂ × F_roll conserve angular momentum and only dissipate.
        const Vec3 couple_lever = separation * k.couple_lever;                 // ℓ n̂
        const Vec3 rolling = cross(a.spin_rad_s - b.spin_rad_s, couple_lever); // ℓ (ω_d × n̂)
        const double speed = std::sqrt(norm_squared(rolling));
        // Clamped: at most what stops the rolling within one step, |w|/(ℓ²
        // (1/I_a + 1/I_b) Δt) for w = ℓ (ω_d × n̂), I = 0.4 m r².
        const double lever_squared = norm_squared(couple_lever);
        const double stop_scale =
            1.0 / (lever_squared * k.inverse_inertias * c.time_step_s * share);
        const double coulomb_scale = c.mu_roll * elastic / speed;
        const double magnitude = c.friction == Friction::literal ? coulomb_scale
                                 : stop_scale < coulomb_scale    ? stop_scale
                                                                 : coulomb_scale;
        const Vec3 roll = rolling * (speed > friction_speed_floor_cm_s ? -magnitude : 0.0);
        const Vec3 couple = cross(couple_lever, roll);
        out.torque_on_a_dyn_cm += couple;
        out.torque_on_b_dyn_cm -= couple;
    }
    return out;
}

/// The same from the two monomers' kinematics (their constants evaluated here).
template <class Terms = RuntimeTerms>
DUSTGROW_HD inline ContactForces
contact_forces(const MonomerKinematics& a, const MonomerKinematics& b, const Vec3& separation,
               double distance_cm, double inverse_distance, double overlap_cm,
               double previous_distance_cm, const PairCoefficients& c) {
    return contact_forces<Terms>(
        near_pair_constants<Terms>(a.radius_cm, b.radius_cm, a.mass_g, b.mass_g, c),
        {a.velocity_cm_s, a.spin_rad_s}, {b.velocity_cm_s, b.spin_rad_s}, separation, distance_cm,
        inverse_distance, overlap_cm, previous_distance_cm, c);
}

/// Everything one pair does to its two monomers.
struct PairForces {
    Vec3 force_on_a_dyn; ///< b receives the opposite
    Vec3 torque_on_a_dyn_cm;
    Vec3 torque_on_b_dyn_cm;
    double distance_cm = 0.0;
    double elastic_dyn = 0.0; ///< |F_el| (0 out of contact)
    bool in_contact = false;
    bool loading = false;
};

/// A pair closer than the near limit (h < h_min, contacts included): the
/// van der Waals force held at F(h_min), and the contact terms while δ > 0.
/// `separation` = x_b − x_a, `distance_squared` its square. Branch-free in
/// the pair's values, like contact_forces().
template <class Terms = RuntimeTerms>
DUSTGROW_HD inline PairForces near_pair_forces(const NearPairConstants& k, const MonomerMotion& a,
                                               const MonomerMotion& b, const Vec3& separation,
                                               double distance_squared, double previous_distance_cm,
                                               const PairCoefficients& c, double share = 1.0) {
    PairForces out;
    const double distance = std::sqrt(distance_squared);
    const double inverse_distance = 1.0 / distance;
    const double radius_sum = k.radius_sum_cm;
    const double gap = distance - radius_sum;
    // Decided from d² (as the force loop sorts its near pairs, before any
    // square root); then δ = r_a + r_b − d ≥ 0.
    const bool touching = distance_squared < radius_sum * radius_sum;
    out.distance_cm = distance;
    out.in_contact = touching;
    const ContactForces contact =
        contact_forces<Terms>(k, a, b, separation, distance, inverse_distance,
                              touching ? -gap : 0.0, previous_distance_cm, c, share);
    out.loading = touching & contact.loading; // not &&: no branch
    out.elastic_dyn = contact.elastic_dyn;
    out.force_on_a_dyn = contact.force_on_a_dyn;
    out.torque_on_a_dyn_cm = contact.torque_on_a_dyn_cm;
    out.torque_on_b_dyn_cm = contact.torque_on_b_dyn_cm;
    if (Terms::vdw(c)) {
        out.force_on_a_dyn += separation * (k.held_dyn * inverse_distance);
    }
    return out;
}

/// The same from the two monomers' kinematics (their constants evaluated here).
template <class Terms = RuntimeTerms>
DUSTGROW_HD inline PairForces near_pair_forces(const MonomerKinematics& a,
                                               const MonomerKinematics& b, const Vec3& separation,
                                               double distance_squared, double previous_distance_cm,
                                               const PairCoefficients& c, double share = 1.0) {
    return near_pair_forces<Terms>(
        near_pair_constants<Terms>(a.radius_cm, b.radius_cm, a.mass_g, b.mass_g, c),
        {a.velocity_cm_s, a.spin_rad_s}, {b.velocity_cm_s, b.spin_rad_s}, separation,
        distance_squared, previous_distance_cm, c, share);
}

/// Whether a pair is near (h < h_min, or in contact when A = 0): the pairs
/// near_pair_forces() handles; all others feel only the far-field force.
DUSTGROW_HD inline bool is_near_pair(double distance_squared, double radius_sum_cm,
                                     const PairCoefficients& c) {
    const double limit = c.hamaker_erg != 0.0 ? vdw_near_limit_squared(radius_sum_cm, c.h_min_cm)
                                              : radius_sum_cm * radius_sum_cm;
    return distance_squared < limit;
}

/// The force on a of a pair that is not near (is_near_pair() false): the
/// van der Waals far field alone, from d² (no torque, no contact).
DUSTGROW_HD inline Vec3 far_pair_force_on_a(double radius_a_cm, double radius_b_cm,
                                            const Vec3& separation, double distance_squared,
                                            double radius_sum_cm, const PairCoefficients& c) {
    if (c.hamaker_erg == 0.0) {
        return {};
    }
    const double cubed_a = radius_a_cm * radius_a_cm * radius_a_cm;
    const double cubed_b = radius_b_cm * radius_b_cm * radius_b_cm;
    return separation * vdw_far_force_over_distance(distance_squared, radius_sum_cm,
                                                    radius_a_cm - radius_b_cm, cubed_a * cubed_b,
                                                    c.hamaker_erg);
}

/// The whole pair interaction (§3.6): van der Waals on every pair, contact
/// terms while δ > 0.
DUSTGROW_HD inline PairForces pair_forces(const MonomerKinematics& a, const MonomerKinematics& b,
                                          double previous_distance_cm, const PairCoefficients& c) {
    const Vec3 separation = b.position_cm - a.position_cm;
    const double distance_squared = norm_squared(separation);
    const double radius_sum = a.radius_cm + b.radius_cm;
    if (is_near_pair(distance_squared, radius_sum, c)) {
        return near_pair_forces(a, b, separation, distance_squared, previous_distance_cm, c);
    }
    PairForces out;
    out.distance_cm = std::sqrt(distance_squared);
    out.force_on_a_dyn =
        far_pair_force_on_a(a.radius_cm, b.radius_cm, separation, distance_squared, radius_sum, c);
    return out;
}

} // namespace dustgrow
