// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// A placed collision's integration on the batched engine (issue 17): the
/// per-monomer and per-system kernels that step a system of
/// dem/batch_kernel.hpp and evaluate the collision's event checks after every
/// step, so that a back end (a loop on the host, one block per system on the
/// GPU) runs until an event without the host. They mirror
/// CollisionIntegration::advance() (growth.cpp) and FailureWatch::check()
/// check for check, in the same order:
///   1. an overlap above ½ r_min of any pair in contact: a failure;
///   2. every 64 steps, a position, velocity or spin that is not finite: a failure;
///   3. every 1024 steps the energy rule (E_low against its running minimum):
///      the system pauses (`energy_due`) with E_low's parts computed where it
///      ran (batch_monomer_energy(), with portable_log(), so the host and the
///      GPU give the same bits) and the host judges them;
///   4. the early end rule (settling.hpp's SettleRule, where enabled);
///   5. the projectile's first contact, then the settle window (or the early
///      end) closing: the run has settled;
///   6. before any contact, every 64 steps, the miss (the projectile farther
///      than the miss distance from the target's centre of mass, or the
///      approach's time used up).
/// Stop requests are the host's, at the energy checks (every 1024 steps), as
/// on the CPU path. A final relaxation (BatchCollisionState::relaxation)
/// runs checks 1–3 to its step count; its early end rule (relax() in
/// growth.cpp: the contact graph unchanged and the internal kinetic energy
/// small, sampled every 1024 steps) is the host's at the energy checks.
///
/// What the batched association changes against the CPU path (besides its
/// forces, batch_kernel.hpp): W, the energy the integration's rounding
/// created (failure_watch.hpp), is added up per monomer over the steps and,
/// at each energy check, summed over monomers into the run's total, the
/// monomers' sums restarting (so a relaxation resumed at a check adds up as
/// an uninterrupted one; the CPU path sums over monomers each step); E_low's
/// parts are summed per monomer over its pairs with later monomers, then over
/// monomers (the CPU path: over all pairs in one sum), with portable_log()
/// for glibc's log; the contact graph's change
/// (the early end rule) is seen per monomer, as a change of its partners between two evaluations,
/// instead of as a change of the list's hash.

#include "dustgrow/core/host_device.hpp"
#include "dustgrow/core/vec3.hpp"
#include "dustgrow/dem/batch_kernel.hpp"
#include "dustgrow/growth/graph_signature.hpp"
#include "dustgrow/growth/internal_energy.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace dustgrow {

/// How a system's run stands (BatchCollisionState::outcome).
enum BatchOutcome : std::uint32_t {
    batch_running = 0,
    batch_settled = 1,
    batch_missed = 2,
    batch_failed_overlap = 3,    ///< check 1 (the host names the pair)
    batch_failed_not_finite = 4, ///< check 2
};

/// One system's collision: its setup (set by the host, constant) and its
/// state (advanced by the kernels; all of it is saved with the system).
struct BatchCollisionState {
    // Setup.
    std::uint32_t projectile = 0; ///< the projectile's monomer, an index into the batch
    double half_r_min_cm = 0.0;   ///< ½ the smallest radius: the overlap limit
    std::uint64_t settle_steps = 0;
    std::uint64_t approach_steps = 0; ///< steps before a projectile still away is a miss
    double miss_distance_cm = 0.0;
    std::uint32_t early_end = 0; ///< the early end rule is on
    double energy_limit_erg = 0.0;
    std::uint64_t min_contact_steps = 0;
    std::uint64_t stable_steps = 0;
    /// A final relaxation (§7) rather than a collision: no projectile; it
    /// runs until step reaches settle_steps (checks 1–3 only; its early end
    /// rule is the host's, at the energy checks).
    std::uint32_t relaxation = 0;
    // State.
    std::uint64_t step = 0;  ///< steps taken
    std::uint64_t limit = 0; ///< the host's: pause once step reaches it
    std::uint32_t outcome = batch_running;
    std::uint32_t energy_due = 0; ///< a multiple of 1024 steps reached: the host judges E_low
    std::uint32_t touched = 0;
    std::uint64_t first_contact_step = 0;
    double at_contact_cm[3] = {0.0, 0.0, 0.0}; ///< the projectile relative to the centre of mass
    double contact_travel_cm = 0.0;
    std::uint32_t have_graph = 0;
    std::uint64_t graph_since = 0;
    std::uint32_t have_contact_since = 0;
    std::uint64_t contact_since = 0;
    // Set by the monomers of a step, read and cleared by the system's check.
    std::uint32_t overlap_seen = 0;
    std::uint32_t not_finite_seen = 0;
    std::uint32_t graph_changed = 0;
    /// E_low's parts where the system paused for the host (an energy check
    /// or its end: batch_energy_wanted()), indexed by BatchEnergyPart.
    double energy_parts[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
    /// W of the monomers at that pause, summed in their order from +0
    /// (batch_system_rounding_work()); at an energy check the monomers' sums
    /// restart there, and the host adds this to the run's total.
    double monomer_rounding_work_erg = 0.0;
    /// A relaxation's early end rule's inputs at its energy checks
    /// (batch_relaxation_rule_inputs()): the contact graph's signature and
    /// the internal kinetic energy, so the host needs none of its arrays.
    std::uint64_t graph_signature = 0;
    double internal_kinetic_erg = 0.0;
};

/// E_low's parts (EnergyBreakdown's fields of the same names).
enum BatchEnergyPart : std::uint32_t {
    batch_translational = 0,    ///< Σ ½ m v²
    batch_rotational = 1,       ///< Σ ½ I ω²
    batch_vdw = 2,              ///< Σ over pairs of U (the cut-off's where it applies)
    batch_vdw_magnitude = 3,    ///< Σ over pairs of the magnitudes of U's parts
    batch_spring_unloading = 4, ///< Σ over contacts of k_out δ²/4
    batch_energy_parts = 5,
};

/// The collision layer's arrays beside a BatchView: per system its state,
/// per monomer what the rounding work needs.
struct BatchCollisionView {
    BatchCollisionState* state = nullptr;
    double *drift_error_x = nullptr, *drift_error_y = nullptr, *drift_error_z = nullptr;
    double* work_old = nullptr;      ///< F_old · e of the step in progress
    double* kinetic = nullptr;       ///< m v² + I ω² at the half step
    double* rounding_work = nullptr; ///< W of the monomer, added up since launch
    /// Per part (BatchEnergyPart), the monomer's share of E_low (scratch of
    /// batch_monomer_energy(), summed by batch_system_energy_part()).
    double* monomer_energy[batch_energy_parts] = {nullptr, nullptr, nullptr, nullptr, nullptr};
};

/// Checks 2 and 6 come every this many steps; check 3 every 1024.
inline constexpr std::uint64_t batch_sparse_check_every = 64;
inline constexpr std::uint64_t batch_energy_check_every = 1024;

/// The first half kick and the drift of monomer i of system s, with what the
/// rounding work needs (System::step()'s expressions, per monomer).
DUSTGROW_HD inline void batch_collision_drift(const BatchView& v, const BatchCollisionView& c,
                                              std::uint32_t s, std::uint32_t i) {
    batch_half_kick(v, i);
    const double dt = v.coefficients[s].time_step_s;
    const double dx = dt * v.vx[i];
    const double dy = dt * v.vy[i];
    const double dz = dt * v.vz[i];
    const double x = v.x[i] + dx;
    const double y = v.y[i] + dy;
    const double z = v.z[i] + dz;
    const double ex = dx - (x - v.x[i]);
    const double ey = dy - (y - v.y[i]);
    const double ez = dz - (z - v.z[i]);
    v.x[i] = x;
    v.y[i] = y;
    v.z[i] = z;
    c.drift_error_x[i] = ex;
    c.drift_error_y[i] = ey;
    c.drift_error_z[i] = ez;
    c.work_old[i] = v.fx[i] * ex + v.fy[i] * ey + v.fz[i] * ez;
    c.kinetic[i] = v.mass_g[i] * (v.vx[i] * v.vx[i] + v.vy[i] * v.vy[i] + v.vz[i] * v.vz[i]) +
                   v.inertia_g_cm2[i] * (v.wx[i] * v.wx[i] + v.wy[i] * v.wy[i] + v.wz[i] * v.wz[i]);
}

/// After the step's force evaluation (evaluations already counted): monomer
/// i's rounding work, its second half kick, and its share of checks 1, 2 and
/// the contact graph's change. `step` is the step just completed.
DUSTGROW_HD inline void batch_collision_kick_and_check(const BatchView& v,
                                                       const BatchCollisionView& c, std::uint32_t s,
                                                       std::uint32_t i, std::uint64_t step) {
    const double work_new =
        v.fx[i] * c.drift_error_x[i] + v.fy[i] * c.drift_error_y[i] + v.fz[i] * c.drift_error_z[i];
    c.rounding_work[i] += 0.5 * (c.work_old[i] + work_new) + 0x1p-52 * c.kinetic[i];
    batch_half_kick(v, i);
    BatchCollisionState& st = c.state[s];
    const std::uint32_t parity = static_cast<std::uint32_t>(v.evaluations[s] & 1u);
    const std::uint32_t* now = v.partner[parity] + static_cast<std::size_t>(i) * v.slots;
    const std::uint32_t* before = v.partner[parity ^ 1u] + static_cast<std::size_t>(i) * v.slots;
    const double* distance = v.distance[parity] + static_cast<std::size_t>(i) * v.slots;
    bool changed = false;
    for (std::uint32_t k = 0; k < v.slots; ++k) {
        const std::uint32_t j = now[k];
        changed = changed || j != before[k];
        if (j == batch_no_partner) {
            break;
        }
        const double overlap = v.radius_cm[i] + v.radius_cm[j] - distance[k];
        if (!(overlap <= st.half_r_min_cm)) {
            st.overlap_seen = 1u;
        }
    }
    if (changed) {
        st.graph_changed = 1u;
    }
    if (step % batch_sparse_check_every == 0) {
        const double values[9] = {v.x[i],  v.y[i],  v.z[i],  v.vx[i], v.vy[i],
                                  v.vz[i], v.wx[i], v.wy[i], v.wz[i]};
        for (const double value : values) {
            if (!std::isfinite(value)) {
                st.not_finite_seen = 1u;
            }
        }
    }
}

/// The centre of mass of monomers [begin, end) of a view (sampling.hpp's
/// centre_of_mass(), the same sums).
DUSTGROW_HD inline Vec3 batch_centre_of_mass(const BatchView& v, std::uint32_t begin,
                                             std::uint32_t end) {
    Vec3 weighted;
    double mass = 0.0;
    for (std::uint32_t i = begin; i < end; ++i) {
        weighted += v.mass_g[i] * Vec3{v.x[i], v.y[i], v.z[i]};
        mass += v.mass_g[i];
    }
    return weighted * (1.0 / mass);
}

/// Monomer i of a view as internal_kinetic_energy() takes it.
struct BatchSpheres {
    const BatchView* v;
    std::uint32_t begin;
    DUSTGROW_HD SphereMotion operator()(std::size_t k) const {
        const std::size_t i = begin + k;
        return {v->mass_g[i],
                v->inertia_g_cm2[i],
                {v->x[i], v->y[i], v->z[i]},
                {v->vx[i], v->vy[i], v->vz[i]},
                {v->wx[i], v->wy[i], v->wz[i]}};
    }
};

/// The system's checks after its step (one thread per system): counts the
/// step and sets outcome or energy_due (the file's comment, checks 1–6).
DUSTGROW_HD inline void batch_collision_events(const BatchView& v, const BatchCollisionView& c,
                                               std::uint32_t s) {
    BatchCollisionState& st = c.state[s];
    const std::uint64_t step = ++st.step;
    const std::uint32_t begin = v.offset[s];
    const std::uint32_t end = v.offset[s + 1];
    const bool overlap = st.overlap_seen != 0u;
    const bool not_finite = st.not_finite_seen != 0u;
    const bool graph_changed = st.graph_changed != 0u;
    st.overlap_seen = 0u;
    st.not_finite_seen = 0u;
    st.graph_changed = 0u;
    if (overlap) {
        st.outcome = batch_failed_overlap;
        return;
    }
    if (step % batch_sparse_check_every == 0 && not_finite) {
        st.outcome = batch_failed_not_finite;
        return;
    }
    if (step % batch_energy_check_every == 0) {
        st.energy_due = 1u;
    }
    if (st.relaxation != 0u) {
        if (step >= st.settle_steps) {
            st.outcome = batch_settled;
        }
        return;
    }
    const std::uint32_t p = st.projectile;
    const bool projectile_touches =
        v.partner[static_cast<std::uint32_t>(v.evaluations[s] & 1u)][std::size_t{p} * v.slots] !=
        batch_no_partner;
    bool settled_early = false;
    if (st.early_end != 0u) {
        if (st.have_graph == 0u || graph_changed) {
            st.graph_since = step;
            st.have_graph = 1u;
        }
        if (!projectile_touches) {
            st.have_contact_since = 0u;
        } else {
            if (st.have_contact_since == 0u) {
                st.contact_since = step;
                st.have_contact_since = 1u;
            }
            if (step - st.contact_since >= st.min_contact_steps &&
                step - st.graph_since >= st.stable_steps && step % batch_sparse_check_every == 0) {
                settled_early = internal_kinetic_energy(end - begin, BatchSpheres{&v, begin}) <
                                st.energy_limit_erg;
            }
        }
    }
    const auto relative_position = [&] {
        return Vec3{v.x[p], v.y[p], v.z[p]} - batch_centre_of_mass(v, begin, end);
    };
    if (st.touched == 0u && projectile_touches) {
        st.touched = 1u;
        st.first_contact_step = step;
        const Vec3 at = relative_position();
        st.at_contact_cm[0] = at.x;
        st.at_contact_cm[1] = at.y;
        st.at_contact_cm[2] = at.z;
    }
    if (st.touched != 0u) {
        if (step - st.first_contact_step >= st.settle_steps || settled_early) {
            const Vec3 at{st.at_contact_cm[0], st.at_contact_cm[1], st.at_contact_cm[2]};
            st.contact_travel_cm = norm(relative_position() - at);
            st.outcome = batch_settled;
        }
    } else if (step % batch_sparse_check_every == 0) {
        const double distance =
            norm(Vec3{v.x[p], v.y[p], v.z[p]} - batch_centre_of_mass(v, begin, p));
        if (distance > st.miss_distance_cm || step >= st.approach_steps) {
            st.outcome = batch_missed;
        }
    }
}

/// Whether the host needs system s's E_low where it paused: an energy check
/// is due or the run has settled (its end's check), and no failure was
/// found on the device (the host then ends the run without E_low).
DUSTGROW_HD inline bool batch_energy_wanted(const BatchCollisionState& st) {
    const bool failed = st.outcome == batch_failed_overlap || st.outcome == batch_failed_not_finite;
    return !failed && (st.energy_due != 0u || st.outcome == batch_settled);
}

/// Monomer i's shares of system s's E_low, into c.monomer_energy: its kinetic
/// energies, the van der Waals energy of its pairs (i, j) with j > i (the
/// cut-off's potential where it applies, as energy_breakdown() on the CPU
/// path) and the unloading springs of its contacts at the last force
/// evaluation with partners j > i; each summed over j ascending from +0.
/// The logarithm is portable_log(), so that the host and the GPU give the
/// same bits (glibc's and CUDA's log differ in the last place).
DUSTGROW_HD inline void batch_monomer_energy(const BatchView& v, const BatchCollisionView& c,
                                             std::uint32_t s, std::uint32_t i) {
    const std::uint32_t begin = v.offset[s];
    const std::uint32_t end = v.offset[s + 1];
    const PairCoefficients& pc = v.coefficients[s];
    const Vec3 velocity{v.vx[i], v.vy[i], v.vz[i]};
    const Vec3 spin{v.wx[i], v.wy[i], v.wz[i]};
    c.monomer_energy[batch_translational][i] = 0.5 * v.mass_g[i] * norm_squared(velocity);
    c.monomer_energy[batch_rotational][i] = 0.5 * v.inertia_g_cm2[i] * norm_squared(spin);
    double vdw = 0.0;
    double magnitude = 0.0;
    if (pc.hamaker_erg != 0.0) {
        const Vec3 at{v.x[i], v.y[i], v.z[i]};
        const double ri = v.radius_cm[i];
        const bool cut_off = pc.vdw_cutoff_radii > 0.0;
        const bool exact_i = i - begin == pc.exact_index;
        for (std::uint32_t j = i + 1; j < end; ++j) {
            const double rj = v.radius_cm[j];
            const double gap = norm(Vec3{v.x[j], v.y[j], v.z[j]} - at) - (ri + rj);
            const bool culled = cut_off && !exact_i && j - begin != pc.exact_index;
            const VdwPotential potential = vdw_pair_energy(ri, rj, gap, pc, culled, PortableLog{});
            vdw += potential.energy_erg;
            magnitude += potential.magnitude_erg;
        }
    }
    c.monomer_energy[batch_vdw][i] = vdw;
    c.monomer_energy[batch_vdw_magnitude][i] = magnitude;
    const std::uint32_t parity = static_cast<std::uint32_t>(v.evaluations[s] & 1u);
    const std::uint32_t* partner = v.partner[parity] + static_cast<std::size_t>(i) * v.slots;
    const double* distance = v.distance[parity] + static_cast<std::size_t>(i) * v.slots;
    double springs = 0.0;
    for (std::uint32_t k = 0; k < v.slots && partner[k] != batch_no_partner; ++k) {
        const std::uint32_t j = partner[k];
        if (j > i) {
            const double overlap = v.radius_cm[i] + v.radius_cm[j] - distance[k];
            springs += spring_energy_erg(pc.k_out_dyn_cm, overlap);
        }
    }
    c.monomer_energy[batch_spring_unloading][i] = springs;
}

/// One part of system s's E_low: the monomers' shares (batch_monomer_energy(),
/// all of them computed first) summed in ascending order from +0.
DUSTGROW_HD inline void batch_system_energy_part(const BatchView& v, const BatchCollisionView& c,
                                                 std::uint32_t s, std::uint32_t part) {
    double sum = 0.0;
    for (std::uint32_t i = v.offset[s]; i < v.offset[s + 1]; ++i) {
        sum += c.monomer_energy[part][i];
    }
    c.state[s].energy_parts[part] = sum;
}

/// W of system s's monomers into its state (the monomers in ascending order
/// from +0), where batch_energy_wanted() holds; one thread per system, after
/// every monomer's step. The monomers' sums restart at an energy check
/// (batch_restart_rounding_work(), after this): the host folds the sum into
/// the run's total then, so a relaxation resumed at a check adds up as an
/// uninterrupted one.
DUSTGROW_HD inline void batch_system_rounding_work(const BatchView& v, const BatchCollisionView& c,
                                                   std::uint32_t s) {
    double sum = 0.0;
    for (std::uint32_t i = v.offset[s]; i < v.offset[s + 1]; ++i) {
        sum += c.rounding_work[i];
    }
    c.state[s].monomer_rounding_work_erg = sum;
}

/// Monomer i's W restarted, at an energy check of its system (after
/// batch_system_rounding_work() has summed it).
DUSTGROW_HD inline void batch_restart_rounding_work(const BatchCollisionView& c, std::uint32_t s,
                                                    std::uint32_t i) {
    if (c.state[s].energy_due != 0u) {
        c.rounding_work[i] = 0.0;
    }
}

/// contact_graph_signature() (settling.hpp) of system s's pairs in contact at
/// its last force evaluation, from the history table: the same hash of the
/// same sorted list (a < b, local indices) that BatchEngine::contacts() gives.
DUSTGROW_HD inline std::uint64_t batch_graph_signature(const BatchView& v, std::uint32_t s) {
    const std::uint32_t begin = v.offset[s];
    const std::uint32_t end = v.offset[s + 1];
    const std::uint32_t parity = static_cast<std::uint32_t>(v.evaluations[s] & 1u);
    const auto each_contact = [&](auto&& f) {
        for (std::uint32_t i = begin; i < end; ++i) {
            const std::uint32_t* partner =
                v.partner[parity] + static_cast<std::size_t>(i) * v.slots;
            for (std::uint32_t k = 0; k < v.slots && partner[k] != batch_no_partner; ++k) {
                if (partner[k] > i) { // each pair once, ascending: sorted
                    f(i - begin, partner[k] - begin);
                }
            }
        }
    };
    std::uint64_t count = 0;
    each_contact([&](std::uint32_t, std::uint32_t) { ++count; });
    std::uint64_t signature = graph_signature_start(count);
    each_contact([&](std::uint32_t a, std::uint32_t b) {
        signature = graph_signature_add(signature, a, b);
    });
    return signature;
}

/// A relaxation's early end rule's inputs (relax() in growth.cpp), at an
/// energy check of system s: its contact graph's signature and its internal
/// kinetic energy, into its record. One thread per system.
DUSTGROW_HD inline void batch_relaxation_rule_inputs(const BatchView& v,
                                                     const BatchCollisionView& c, std::uint32_t s) {
    BatchCollisionState& st = c.state[s];
    if (st.relaxation == 0u || st.energy_due == 0u) {
        return;
    }
    const std::uint32_t begin = v.offset[s];
    st.graph_signature = batch_graph_signature(v, s);
    st.internal_kinetic_erg =
        internal_kinetic_energy(v.offset[s + 1] - begin, BatchSpheres{&v, begin});
}

/// Whether system s steps on: running, no energy check due, below its limit.
DUSTGROW_HD inline bool batch_collision_runs(const BatchCollisionState& st) {
    return st.outcome == batch_running && st.energy_due == 0u && st.step < st.limit;
}

} // namespace dustgrow
