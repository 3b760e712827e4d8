// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/dem/system.hpp"

#include "dustgrow/core/error.hpp"
#include "dustgrow/physics/parameters.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace dustgrow {

System::System(ParticleState particles, const PairCoefficients& coefficients, double dt_s,
               ForceLoopOptions options, ContactList history)
    : particles_(std::move(particles))
    , coefficients_(coefficients)
    , dt_s_(dt_s)
    , force_loop_(options)
    , contacts_(std::move(history)) {
    set_time_step(dt_s);
}

void System::restore(ParticleState particles, ContactList contacts, std::uint64_t steps) {
    particles_ = std::move(particles);
    contacts_ = std::move(contacts);
    contacts_from_loop_ = false;
    steps_ = steps;
    update_kick_factors();
    prepared_ = true;
}

void System::update_kick_factors() {
    const std::size_t n = particles_.size();
    const double half_dt = 0.5 * dt_s_;
    kick_linear_.resize(n);
    kick_angular_.resize(n);
    drift_error_x_.resize(n);
    drift_error_y_.resize(n);
    drift_error_z_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        kick_linear_[i] = half_dt / particles_.mass_g[i];
        kick_angular_[i] = half_dt / particles_.inertia_g_cm2[i];
    }
}

void System::set_coefficients(const PairCoefficients& coefficients) {
    coefficients_ = coefficients;
    coefficients_.time_step_s = dt_s_;
    prepared_ = false;
}

void System::set_time_step(double dt_s) {
    require_positive("dt_s", dt_s);
    dt_s_ = dt_s;
    coefficients_.time_step_s = dt_s; // the clamped hysteresis uses the step actually taken
    update_kick_factors();
}

void System::prepare() {
    update_kick_factors();
    force_loop_.compute(particles_, coefficients_, contacts_, scratch_contacts_,
                        HistoryStart::current_distance);
    std::swap(contacts_, scratch_contacts_);
    contacts_from_loop_ = true;
    prepared_ = true;
}

void System::half_kick() {
    ParticleState& p = particles_;
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i) {
        const double linear = kick_linear_[i];
        const double angular = kick_angular_[i];
        p.vx[i] += linear * p.fx[i];
        p.vy[i] += linear * p.fy[i];
        p.vz[i] += linear * p.fz[i];
        p.wx[i] += angular * p.tx[i];
        p.wy[i] += angular * p.ty[i];
        p.wz[i] += angular * p.tz[i];
    }
}

void System::step() {
    if (!prepared_) {
        prepare();
    }
    half_kick();
    ParticleState& p = particles_;
    const std::size_t n = p.size();
    // x += v Δt, and what rounding left out of the displacement: e = v Δt −
    // (x_new − x), exact (Fast2Sum) while |x| ≥ |v Δt|. The kicks give the
    // velocities the work ½(F_old + F_new)·v Δt; the positions moved by
    // v Δt − e, so the step's rounding created ½(F_old + F_new)·e of energy.
    // The kicks' own rounding, half an ulp of each velocity component per
    // half kick, is bounded by 2⁻⁵² Σ (m v² + I ω²) at the half-step values.
    double work_old = 0.0;
    double kinetic = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double dx = dt_s_ * p.vx[i];
        const double dy = dt_s_ * p.vy[i];
        const double dz = dt_s_ * p.vz[i];
        const double x = p.x[i] + dx;
        const double y = p.y[i] + dy;
        const double z = p.z[i] + dz;
        drift_error_x_[i] = dx - (x - p.x[i]);
        drift_error_y_[i] = dy - (y - p.y[i]);
        drift_error_z_[i] = dz - (z - p.z[i]);
        p.x[i] = x;
        p.y[i] = y;
        p.z[i] = z;
        work_old +=
            p.fx[i] * drift_error_x_[i] + p.fy[i] * drift_error_y_[i] + p.fz[i] * drift_error_z_[i];
        kinetic += p.mass_g[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]) +
                   p.inertia_g_cm2[i] * (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
    }
    // contacts_ is the force loop's own last list unless restore() gave it.
    force_loop_.compute(particles_, coefficients_, contacts_, scratch_contacts_,
                        contacts_from_loop_ ? HistoryStart::continued
                                            : HistoryStart::newly_touching);
    contacts_from_loop_ = true;
    std::swap(contacts_, scratch_contacts_);
    double work_new = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        work_new +=
            p.fx[i] * drift_error_x_[i] + p.fy[i] * drift_error_y_[i] + p.fz[i] * drift_error_z_[i];
    }
    rounding_work_erg_ = 0.5 * (work_old + work_new) + 0x1p-52 * kinetic;
    half_kick();
    ++steps_;
}

EnergyBreakdown System::energy() const {
    return energy_breakdown(particles_, coefficients_, contacts_);
}

EnergyBreakdown energy_breakdown(const ParticleState& p, const PairCoefficients& pc,
                                 const ContactList& contacts) {
    const std::size_t n = p.size();
    EnergyBreakdown e;
    for (std::size_t i = 0; i < n; ++i) {
        e.translational_erg += 0.5 * p.mass_g[i] * norm_squared(p.velocity(i));
        e.rotational_erg += 0.5 * p.inertia_g_cm2[i] * norm_squared(p.spin(i));
    }
    if (pc.hamaker_erg != 0.0) {
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = i + 1; j < n; ++j) {
                const double ri = p.radius_cm[i];
                const double rj = p.radius_cm[j];
                const double gap = norm(p.position(j) - p.position(i)) - (ri + rj);
                const bool culled =
                    pc.vdw_cutoff_radii > 0.0 && i != pc.exact_index && j != pc.exact_index;
                const VdwPotential potential = vdw_pair_energy(ri, rj, gap, pc, culled);
                e.vdw_erg += potential.energy_erg;
                e.vdw_magnitude_erg += potential.magnitude_erg;
            }
        }
    }
    for (const Contact& c : contacts) {
        const double overlap = p.radius_cm[c.a] + p.radius_cm[c.b] - c.distance_cm;
        e.spring_erg += stored_spring_energy_erg(c.elastic_dyn, overlap);
        e.spring_unloading_erg += spring_energy_erg(pc.k_out_dyn_cm, overlap);
    }
    return e;
}

Vec3 System::linear_momentum() const {
    Vec3 total;
    for (std::size_t i = 0; i < particles_.size(); ++i) {
        total += particles_.mass_g[i] * particles_.velocity(i);
    }
    return total;
}

Vec3 System::angular_momentum() const {
    Vec3 total;
    const ParticleState& p = particles_;
    for (std::size_t i = 0; i < p.size(); ++i) {
        total += p.mass_g[i] * cross(p.position(i), p.velocity(i));
        total += p.inertia_g_cm2[i] * p.spin(i);
    }
    return total;
}

bool System::all_finite() const {
    const ParticleState& p = particles_;
    for (const AlignedVector* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz}) {
        for (const double value : *v) {
            if (!std::isfinite(value)) {
                return false;
            }
        }
    }
    return true;
}

} // namespace dustgrow
