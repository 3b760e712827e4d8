// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// A plain reference implementation of the force loop, written straight from
// physics.md §3 and independent of the production kernel: array of structs,
// a dense N×N history, the paper's formula F(z) with a square root for every
// pair, every contact term evaluated whatever its coefficient, no OpenMP.
// It is the baseline of the force-loop benchmark and the independent
// computation the tests compare the production loop with.

#include "dustgrow/core/vec3.hpp"
#include "dustgrow/dem/particles.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace dustgrow::testing {

struct ReferenceMonomer {
    Vec3 position_cm;
    Vec3 velocity_cm_s;
    Vec3 spin_rad_s;
    Vec3 force_dyn;
    Vec3 torque_dyn_cm;
    double radius_cm = 0.0;
    double mass_g = 0.0;
    /// Σ over pairs of |force| and |torque| on this monomer: the scale of
    /// the round-off a sum of them can carry.
    double force_magnitude_sum = 0.0;
    double torque_magnitude_sum = 0.0;
};

inline std::vector<ReferenceMonomer> to_reference(const ParticleState& s) {
    std::vector<ReferenceMonomer> out(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
        out[i].position_cm = s.position(i);
        out[i].velocity_cm_s = s.velocity(i);
        out[i].spin_rad_s = s.spin(i);
        out[i].radius_cm = s.radius_cm[i];
        out[i].mass_g = s.mass_g[i];
    }
    return out;
}

class ReferenceForceLoop {
public:
    /// History: the distance of the previous evaluation for pairs in contact
    /// then, +inf otherwise (a pair that has just touched is approaching).
    void compute(std::vector<ReferenceMonomer>& m, const PairCoefficients& c) {
        const std::size_t n = m.size();
        if (history_.size() != n * n) {
            history_.assign(n * n, std::numeric_limits<double>::infinity());
        }
        for (ReferenceMonomer& monomer : m) {
            monomer.force_dyn = {};
            monomer.torque_dyn_cm = {};
            monomer.force_magnitude_sum = 0.0;
            monomer.torque_magnitude_sum = 0.0;
        }
        // Friction::coordinated: each monomer's contacts at the previous
        // evaluation (a finite history) divide its pairs' friction clamps.
        std::vector<double> contacts(n, 0.0);
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = i + 1; j < n; ++j) {
                if (std::isfinite(history_[i * n + j])) {
                    contacts[i] += 1.0;
                    contacts[j] += 1.0;
                }
            }
        }
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = i + 1; j < n; ++j) {
                const double share = c.friction == Friction::coordinated
                                         ? std::max({1.0, contacts[i], contacts[j]})
                                         : 1.0;
                pair(m[i], m[j], history_[i * n + j], c, share);
            }
        }
    }

private:
    static void pair(ReferenceMonomer& a, ReferenceMonomer& b, double& history,
                     const PairCoefficients& c, double share) {
        const double ra = a.radius_cm;
        const double rb = b.radius_cm;
        const Vec3 d = b.position_cm - a.position_cm;
        const double distance = std::sqrt(dot(d, d));
        const Vec3 n = d * (1.0 / distance);
        const double h = distance - (ra + rb);
        // §3.1, literally: z = r_a + r_b + max(h, h_min).
        const double z = ra + rb + std::max(h, c.h_min_cm);
        const double d1 = z * z - (ra + rb) * (ra + rb);
        const double d2 = z * z - (ra - rb) * (ra - rb);
        const double vdw =
            c.hamaker_erg / 6.0 * 64.0 * (ra * ra * ra) * (rb * rb * rb) * z / (d1 * d1 * d2 * d2);
        Vec3 force = vdw * n;
        Vec3 torque_a;
        Vec3 torque_b;
        if (h < 0.0) {
            const double overlap = -h;
            double elastic = 0.0;
            if (c.hysteresis == Hysteresis::literal) {
                const double k = distance < history ? c.k_in_dyn_cm : c.k_out_dyn_cm;
                elastic = 0.5 * k * overlap;
            } else {
                // §3.2 as written: k_out δ/2 + [u > 0] min((k_in − k_out) δ/2, μ_ab u/Δt).
                const double dt = c.time_step_s;
                const double u = (history - distance) / dt;
                const double reduced_mass = a.mass_g * b.mass_g / (a.mass_g + b.mass_g);
                const double surplus =
                    u > 0.0 ? std::min(0.5 * (c.k_in_dyn_cm - c.k_out_dyn_cm) * overlap,
                                       reduced_mass * u / dt)
                            : 0.0;
                elastic = 0.5 * c.k_out_dyn_cm * overlap + surplus;
            }
            force -= elastic * n;
            const Vec3 sa = d * (ra / (ra + rb));
            const Vec3 sb = d * (-rb / (ra + rb));
            const Vec3 v_rel = (b.velocity_cm_s + cross(b.spin_rad_s, sb)) -
                               (a.velocity_cm_s + cross(a.spin_rad_s, sa));
            const Vec3 v_t = v_rel - dot(v_rel, n) * n;
            const double v_t_norm = std::sqrt(dot(v_t, v_t));
            // Clamped friction: at most the force that stops the slip within
            // Δt, |v_t|/(κ Δt), κ = 1/m_a + 1/m_b + |s_a|²/I_a + |s_b|²/I_b.
            const double inertia_a = 0.4 * a.mass_g * ra * ra;
            const double inertia_b = 0.4 * b.mass_g * rb * rb;
            const double kappa = 1.0 / a.mass_g + 1.0 / b.mass_g +
                                 dot(d * (ra / (ra + rb)), d * (ra / (ra + rb))) / inertia_a +
                                 dot(d * (rb / (ra + rb)), d * (rb / (ra + rb))) / inertia_b;
            double slide_magnitude = c.mu_slide * elastic;
            if (c.friction != Friction::literal) {
                slide_magnitude =
                    std::min(slide_magnitude, v_t_norm / (kappa * c.time_step_s * share));
            }
            const Vec3 slide =
                v_t_norm > friction_speed_floor_cm_s ? (slide_magnitude / v_t_norm) * v_t : Vec3{};
            // §3.4–3.5: the rolling couple with lever ℓ = 2 d r_a r_b/(r_a + r_b)².
            const double lever = 2.0 * distance * ra * rb / ((ra + rb) * (ra + rb));
            const Vec3 w = cross(a.spin_rad_s - b.spin_rad_s, n);
            const double w_norm = std::sqrt(dot(w, w));
            double roll_magnitude = c.mu_roll * elastic;
            if (c.friction != Friction::literal) {
                // What stops the rolling ℓ|ω_d × n̂| within Δt (coordinated:
                // within `share` steps).
                roll_magnitude =
                    std::min(roll_magnitude, w_norm / (lever * (1.0 / inertia_a + 1.0 / inertia_b) *
                                                       c.time_step_s * share));
            }
            const Vec3 roll = lever * w_norm > friction_speed_floor_cm_s
                                  ? (-roll_magnitude / w_norm) * w
                                  : Vec3{};
            force += slide;
            torque_a = cross(sa, slide) + lever * cross(n, roll);
            torque_b = -1.0 * cross(sb, slide) - lever * cross(n, roll);
            history = distance;
        } else {
            history = std::numeric_limits<double>::infinity();
        }
        a.force_dyn += force;
        b.force_dyn -= force;
        a.torque_dyn_cm += torque_a;
        b.torque_dyn_cm += torque_b;
        const double magnitude = std::sqrt(dot(force, force));
        a.force_magnitude_sum += magnitude;
        b.force_magnitude_sum += magnitude;
        a.torque_magnitude_sum += std::sqrt(dot(torque_a, torque_a));
        b.torque_magnitude_sum += std::sqrt(dot(torque_b, torque_b));
    }

    std::vector<double> history_;
};

} // namespace dustgrow::testing
