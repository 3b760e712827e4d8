// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The batched engine's per-monomer kernels (issue 17): many independent
/// systems in one structure-of-arrays layout, system s owning monomers
/// [offset[s], offset[s+1]). Each function handles one monomer of one system
/// and is DUSTGROW_HD, so the host back end (a loop over monomers) and the
/// CUDA back end (one block per system, one thread per monomer) run the same
/// source. Plain pointers only: nothing here allocates.
///
/// The engine's own fixed association (not the CPU ForceLoop's): monomer i's
/// force and torque are the sum over j ≠ i in ascending order, starting from
/// +0, of the pair's pair_forces(min(i, j), max(i, j)) on i's side (its far
/// and near branches called directly, the far one without the distance). Both sides
/// of a pair evaluate the same call, so they see the same bits; no thread
/// writes another's monomer, so no atomics and no order of arrival enter.
///
/// The loading history is a fixed table of `slots` entries per monomer: the
/// partner and the centre distance of each pair in contact at the last force
/// evaluation, double-buffered by the system's step parity (evaluation e reads
/// buffer e mod 2 and writes the other). Both sides of a pair store the same
/// distance, so both read the same d_prev.

#include "dustgrow/core/host_device.hpp"
#include "dustgrow/core/vec3.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace dustgrow {

/// A slot of the history table that holds no pair.
inline constexpr std::uint32_t batch_no_partner = 0xffffffffu;

/// Pointers into a batch (host or device memory alike).
struct BatchView {
    std::uint32_t systems = 0;
    const std::uint32_t* offset = nullptr; ///< systems + 1 entries
    double *x = nullptr, *y = nullptr, *z = nullptr;
    double *vx = nullptr, *vy = nullptr, *vz = nullptr;
    double *wx = nullptr, *wy = nullptr, *wz = nullptr;
    double *fx = nullptr, *fy = nullptr, *fz = nullptr;
    double *tx = nullptr, *ty = nullptr, *tz = nullptr;
    const double* radius_cm = nullptr;
    const double* mass_g = nullptr;
    const double* inertia_g_cm2 = nullptr;
    const double* kick_linear = nullptr;            ///< (Δt/2)/m per monomer
    const double* kick_angular = nullptr;           ///< (Δt/2)/I per monomer
    const PairCoefficients* coefficients = nullptr; ///< per system (time_step_s = its Δt)
    std::uint64_t* evaluations = nullptr; ///< force evaluations so far, per system (the parity)
    std::uint32_t slots = 0;              ///< history entries per monomer
    std::uint32_t* partner[2] = {nullptr, nullptr};
    double* distance[2] = {nullptr, nullptr};
    std::uint32_t* overflow =
        nullptr; ///< per system: set when a monomer had more contacts than slots
};

/// Where an evaluation's d_prev comes from (as HistoryStart of the CPU loop).
enum class BatchHistory : std::uint32_t {
    table,            ///< the history table; a pair absent from it has just touched
    current_distance, ///< setting up: every pair from its current distance (u = 0)
};

DUSTGROW_HD inline MonomerKinematics batch_kinematics(const BatchView& v, std::uint32_t i) {
    return {{v.x[i], v.y[i], v.z[i]},
            {v.vx[i], v.vy[i], v.vz[i]},
            {v.wx[i], v.wy[i], v.wz[i]},
            v.radius_cm[i],
            v.mass_g[i]};
}

/// Where batch_monomer_forces() reads the monomers' kinematics: the view
/// itself (the host back end; the device's global memory). The CUDA back end
/// passes a block's copy of its system in shared memory instead, the same
/// values, so the same bits.
struct BatchViewKinematics {
    const BatchView* v;
    DUSTGROW_HD MonomerKinematics operator()(std::uint32_t j) const {
        return batch_kinematics(*v, j);
    }
    /// What a far pair needs: the position and the radius alone.
    DUSTGROW_HD Vec3 position(std::uint32_t j) const { return {v->x[j], v->y[j], v->z[j]}; }
    DUSTGROW_HD double radius(std::uint32_t j) const { return v->radius_cm[j]; }
};

/// Half a kick of monomer i (System::half_kick()'s expressions).
DUSTGROW_HD inline void batch_half_kick(const BatchView& v, std::uint32_t i) {
    const double linear = v.kick_linear[i];
    const double angular = v.kick_angular[i];
    v.vx[i] += linear * v.fx[i];
    v.vy[i] += linear * v.fy[i];
    v.vz[i] += linear * v.fz[i];
    v.wx[i] += angular * v.tx[i];
    v.wy[i] += angular * v.ty[i];
    v.wz[i] += angular * v.tz[i];
}

/// x += v Δt for monomer i of system s (System::step()'s expressions).
DUSTGROW_HD inline void batch_drift(const BatchView& v, std::uint32_t s, std::uint32_t i) {
    const double dt = v.coefficients[s].time_step_s;
    v.x[i] = v.x[i] + dt * v.vx[i];
    v.y[i] = v.y[i] + dt * v.vy[i];
    v.z[i] = v.z[i] + dt * v.vz[i];
}

/// System s's van der Waals cut-off as both force loops apply it (the CPU
/// loop's rule): a pair beyond it is culled unless one of its monomers is the
/// exact one.
struct BatchCutoff {
    bool on = false;
    std::uint32_t exact = no_exact_index; ///< an index into the batch
    DUSTGROW_HD bool culls(std::uint32_t a, std::uint32_t b, double distance_squared,
                           double radius_a_cm, double radius_b_cm,
                           const PairCoefficients& c) const {
        return on && a != exact && b != exact &&
               distance_squared >
                   vdw_cutoff_distance_squared(radius_a_cm, radius_b_cm, c.vdw_cutoff_radii);
    }
};

DUSTGROW_HD inline BatchCutoff batch_cutoff(const BatchView& v, std::uint32_t s) {
    const PairCoefficients& c = v.coefficients[s];
    return {c.hamaker_erg != 0.0 && c.vdw_cutoff_radii > 0.0,
            c.exact_index == no_exact_index ? no_exact_index : v.offset[s] + c.exact_index};
}

/// d_prev of the near pair (i, j) at an evaluation reading table `parity`:
/// j's entry in i's table (∞ for a pair absent from it, which has just
/// touched), or, setting up, its current distance. Both sides of a pair hold
/// the same distance, so either side's table gives the same value.
DUSTGROW_HD inline double batch_previous_distance(const BatchView& v, std::uint32_t parity,
                                                  std::uint32_t i, std::uint32_t j,
                                                  BatchHistory history, double distance_squared) {
    if (history == BatchHistory::current_distance) {
        return std::sqrt(distance_squared);
    }
    const std::uint32_t* partner = v.partner[parity] + static_cast<std::size_t>(i) * v.slots;
    for (std::uint32_t k = 0; k < v.slots && partner[k] != batch_no_partner; ++k) {
        if (partner[k] == j) {
            return v.distance[parity][static_cast<std::size_t>(i) * v.slots + k];
        }
    }
    return static_cast<double>(INFINITY);
}

/// Monomer i's entries in table `parity`: its contacts at the evaluation
/// that wrote it (for a system just added, the pairs of the history it was
/// added with), as the CPU loop counts them in its previous contact list.
DUSTGROW_HD inline std::uint32_t batch_previous_contacts(const BatchView& v, std::uint32_t parity,
                                                         std::uint32_t i) {
    const std::uint32_t* partner = v.partner[parity] + static_cast<std::size_t>(i) * v.slots;
    std::uint32_t count = 0;
    while (count < v.slots && partner[count] != batch_no_partner) {
        ++count;
    }
    return count;
}

/// The friction share of the near pair (i, j) (friction_share(); 1 unless
/// Friction::coordinated with friction on): the larger of the two monomers'
/// contact counts at the previous evaluation.
DUSTGROW_HD inline double batch_friction_share(const BatchView& v, std::uint32_t parity,
                                               std::uint32_t i, std::uint32_t j,
                                               const PairCoefficients& c) {
    if (c.friction != Friction::coordinated || (c.mu_slide == 0.0 && c.mu_roll == 0.0)) {
        return 1.0;
    }
    return friction_share(static_cast<double>(batch_previous_contacts(v, parity, i)),
                          static_cast<double>(batch_previous_contacts(v, parity, j)));
}

/// Partner j at `distance_cm` as monomer i's next entry (`count` so far) of
/// the table an evaluation reading `parity` writes; past the slots, system s
/// is flagged (its history would be incomplete).
DUSTGROW_HD inline void batch_enter_contact(const BatchView& v, std::uint32_t s,
                                            std::uint32_t parity, std::uint32_t i,
                                            std::uint32_t& count, std::uint32_t j,
                                            double distance_cm) {
    if (count < v.slots) {
        const std::size_t e = static_cast<std::size_t>(i) * v.slots + count;
        v.partner[parity ^ 1u][e] = j;
        v.distance[parity ^ 1u][e] = distance_cm;
    } else {
        v.overflow[s] = 1u;
    }
    ++count;
}

/// The rest of monomer i's entries in that table emptied, after its `count`.
DUSTGROW_HD inline void batch_close_contacts(const BatchView& v, std::uint32_t parity,
                                             std::uint32_t i, std::uint32_t count) {
    for (std::uint32_t k = count; k < v.slots; ++k) {
        v.partner[parity ^ 1u][static_cast<std::size_t>(i) * v.slots + k] = batch_no_partner;
    }
}

/// Force, torque and history entries of monomer i of system s: the sum over
/// the system's other monomers in ascending order (see the file's comment).
/// The van der Waals cut-off (vdw_cutoff_radii > 0) culls a pair beyond it
/// unless one of its monomers is the exact one, as the CPU loop does.
template <class Kinematics>
DUSTGROW_HD inline void batch_monomer_forces(const BatchView& v, std::uint32_t s, std::uint32_t i,
                                             BatchHistory history, const Kinematics& kinematics) {
    const std::uint32_t begin = v.offset[s];
    const std::uint32_t end = v.offset[s + 1];
    const PairCoefficients& c = v.coefficients[s];
    const std::uint32_t parity = static_cast<std::uint32_t>(v.evaluations[s] & 1u);
    const BatchCutoff cutoff = batch_cutoff(v, s);
    const MonomerKinematics me = kinematics(i);
    Vec3 force;
    Vec3 torque;
    std::uint32_t contacts = 0;
    for (std::uint32_t j = begin; j < end; ++j) {
        if (j == i) {
            continue;
        }
        // The position and radius first: a far pair needs no more.
        const Vec3 there = kinematics.position(j);
        const double radius_j = kinematics.radius(j);
        const bool first = i < j; // i is the pair's a
        const double radius_a = first ? me.radius_cm : radius_j;
        const double radius_b = first ? radius_j : me.radius_cm;
        const Vec3 separation = first ? there - me.position_cm : me.position_cm - there;
        const double distance_squared = norm_squared(separation);
        if (cutoff.culls(i, j, distance_squared, radius_a, radius_b, c)) {
            continue;
        }
        const double radius_sum = radius_a + radius_b;
        if (!is_near_pair(distance_squared, radius_sum, c)) {
            // pair_forces()'s far branch, without the distance, the other
            // monomer's motion and the history lookup only a near pair
            // needs; its zero torque still added, as the whole call added it
            // (the sums' bits, signed zeros included).
            const Vec3 f = far_pair_force_on_a(radius_a, radius_b, separation, distance_squared,
                                               radius_sum, c);
            if (first) {
                force += f;
            } else {
                force -= f;
            }
            torque += Vec3{0.0, 0.0, 0.0};
            continue;
        }
        const MonomerKinematics other = kinematics(j);
        const MonomerKinematics& a = first ? me : other;
        const MonomerKinematics& b = first ? other : me;
        const double previous = batch_previous_distance(v, parity, i, j, history, distance_squared);
        const PairForces f = near_pair_forces(a, b, separation, distance_squared, previous, c,
                                              batch_friction_share(v, parity, i, j, c));
        if (first) {
            force += f.force_on_a_dyn;
            torque += f.torque_on_a_dyn_cm;
        } else {
            force -= f.force_on_a_dyn;
            torque += f.torque_on_b_dyn_cm;
        }
        if (f.in_contact) {
            batch_enter_contact(v, s, parity, i, contacts, j, f.distance_cm);
        }
    }
    batch_close_contacts(v, parity, i, contacts);
    v.fx[i] = force.x;
    v.fy[i] = force.y;
    v.fz[i] = force.z;
    v.tx[i] = torque.x;
    v.ty[i] = torque.y;
    v.tz[i] = torque.z;
}

/// Every monomer's batch_monomer_forces() of system s at once, each pair
/// evaluated once instead of on both sides: the host back end's loop. Rows
/// i = begin, begin + 1, … evaluate their pairs (i, j > i) in ascending j and
/// add each to both monomers at once; so monomer j receives its pairs with
/// k < j from the rows before its own, in ascending k, and then its own row's,
/// which is batch_monomer_forces()'s order: the same operations in the same
/// order on every sum and history entry, the same bits (tested against the
/// per-monomer kernels, which the CUDA back end runs). `contacts`: a scratch
/// of at least the system's monomers.
inline void batch_system_forces(const BatchView& v, std::uint32_t s, BatchHistory history,
                                std::uint32_t* contacts) {
    const std::uint32_t begin = v.offset[s];
    const std::uint32_t end = v.offset[s + 1];
    const PairCoefficients& c = v.coefficients[s];
    const std::uint32_t parity = static_cast<std::uint32_t>(v.evaluations[s] & 1u);
    const BatchCutoff cutoff = batch_cutoff(v, s);
    for (std::uint32_t i = begin; i < end; ++i) {
        v.fx[i] = 0.0;
        v.fy[i] = 0.0;
        v.fz[i] = 0.0;
        v.tx[i] = 0.0;
        v.ty[i] = 0.0;
        v.tz[i] = 0.0;
        contacts[i - begin] = 0;
    }
    const auto add = [&](std::uint32_t i, const Vec3& force, const Vec3& torque, bool plus) {
        if (plus) {
            v.fx[i] += force.x;
            v.fy[i] += force.y;
            v.fz[i] += force.z;
        } else {
            v.fx[i] -= force.x;
            v.fy[i] -= force.y;
            v.fz[i] -= force.z;
        }
        v.tx[i] += torque.x;
        v.ty[i] += torque.y;
        v.tz[i] += torque.z;
    };
    const Vec3 zero{0.0, 0.0, 0.0};
    for (std::uint32_t i = begin; i < end; ++i) {
        const Vec3 here{v.x[i], v.y[i], v.z[i]};
        const double radius_i = v.radius_cm[i];
        for (std::uint32_t j = i + 1; j < end; ++j) {
            const double radius_j = v.radius_cm[j];
            const Vec3 separation = Vec3{v.x[j], v.y[j], v.z[j]} - here;
            const double distance_squared = norm_squared(separation);
            if (cutoff.culls(i, j, distance_squared, radius_i, radius_j, c)) {
                continue;
            }
            const double radius_sum = radius_i + radius_j;
            if (!is_near_pair(distance_squared, radius_sum, c)) {
                const Vec3 f = far_pair_force_on_a(radius_i, radius_j, separation, distance_squared,
                                                   radius_sum, c);
                add(i, f, zero, true);
                add(j, f, zero, false);
                continue;
            }
            const double previous =
                batch_previous_distance(v, parity, i, j, history, distance_squared);
            const PairForces f = near_pair_forces(batch_kinematics(v, i), batch_kinematics(v, j),
                                                  separation, distance_squared, previous, c,
                                                  batch_friction_share(v, parity, i, j, c));
            add(i, f.force_on_a_dyn, f.torque_on_a_dyn_cm, true);
            add(j, f.force_on_a_dyn, f.torque_on_b_dyn_cm, false);
            if (f.in_contact) {
                batch_enter_contact(v, s, parity, i, contacts[i - begin], j, f.distance_cm);
                batch_enter_contact(v, s, parity, j, contacts[j - begin], i, f.distance_cm);
            }
        }
    }
    for (std::uint32_t i = begin; i < end; ++i) {
        batch_close_contacts(v, parity, i, contacts[i - begin]);
    }
}

/// batch_monomer_forces() reading the view.
DUSTGROW_HD inline void batch_monomer_forces(const BatchView& v, std::uint32_t s, std::uint32_t i,
                                             BatchHistory history) {
    batch_monomer_forces(v, s, i, history, BatchViewKinematics{&v});
}

} // namespace dustgrow
