// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The batched engine (issue 17), host back end: B independent systems of any
/// sizes in one structure-of-arrays layout (batch_kernel.hpp), each stepped
/// with velocity Verlet (physics.md §5, System's expressions) through the
/// per-monomer kernels that the CUDA back end runs as well, but for the
/// forces, which the host evaluates a pair at a time, each pair once
/// (batch_system_forces(): the per-monomer kernels' bits, tested).
///
/// Determinism: a system's trajectory depends on its own state and
/// coefficients only, never on B, on which systems share the batch, on how
/// many steps one call takes, or on the order systems are stepped. Its forces
/// agree with the CPU ForceLoop's to round-off (the engine's association is
/// its own: batch_kernel.hpp).
///
/// The event checks of a collision (first contact, settle window, early end,
/// miss, the failure watch, stop requests) are the growth layer's, on top of
/// this engine: growth/batch_collisions.hpp.

#include "dustgrow/dem/batch_kernel.hpp"
#include "dustgrow/dem/force_loop.hpp"
#include "dustgrow/dem/particles.hpp"

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

namespace dustgrow {

class BatchEngine {
public:
    /// `slots`: history entries per monomer (contacts a monomer may have at
    /// once; 12 spheres of one size touch one at most without overlapping
    /// much, and an overflow is reported, never silent).
    explicit BatchEngine(std::uint32_t slots = 16);

    /// Adds a system (its forces are evaluated at once, every pair's history
    /// from its current distance, as System does before its first step);
    /// returns its index. `coefficients.time_step_s` is set to dt_s.
    /// `history`: the pairs in contact before (System's contact list at its
    /// first evaluation), which that evaluation reads only for
    /// Friction::coordinated's contact counts, as the CPU loop does.
    std::uint32_t add(const ParticleState& particles, PairCoefficients coefficients, double dt_s,
                      const ContactList& history = {});
    /// Adds a system as it stood after a force evaluation: its forces and
    /// torques are those in `particles`, and `history` (the pairs in contact
    /// at that evaluation, sorted, with their distances: contacts() of the
    /// system then) is the table the next evaluation reads. No evaluation;
    /// the system steps on as it would have (System::restore()).
    std::uint32_t add_restored(const ParticleState& particles, PairCoefficients coefficients,
                               double dt_s, const ContactList& history);

    std::uint32_t systems() const noexcept {
        return static_cast<std::uint32_t>(offset_.size() - 1);
    }

    /// Advances every system by `steps` velocity-Verlet steps.
    void step(std::uint64_t steps);
    /// Advances system s only.
    void step_system(std::uint32_t s, std::uint64_t steps);

    /// System s's monomers (positions, velocities, spins, forces, torques).
    ParticleState particles(std::uint32_t s) const;
    /// System s's pairs in contact at its last force evaluation, sorted (a, b)
    /// with a < b, as the CPU loop lists them (loading and |F_el| not kept).
    ContactList contacts(std::uint32_t s) const;
    /// Steps system s took through step() and step_system() (not those of
    /// the collision kernels of growth/batch_collisions.hpp, which count
    /// their own in each system's BatchCollisionState).
    std::uint64_t steps_taken(std::uint32_t s) const { return steps_[s]; }
    /// System s's monomers are [first_monomer(s), first_monomer(s + 1)) of the view.
    std::uint32_t first_monomer(std::uint32_t s) const { return offset_[s]; }
    /// Whether a monomer of system s ever had more contacts than slots (its
    /// history is then incomplete and the system must not be trusted).
    bool overflowed(std::uint32_t s) const { return overflow_[s] != 0; }

    /// Drops the systems whose `keep` entry is false; the others keep their
    /// order and their whole state (the history table's partners re-based),
    /// bit for bit, and are renumbered from 0. `also`: a caller's
    /// arrays laid out as the engine's monomers, compacted alike.
    void keep_only(const std::vector<bool>& keep, std::initializer_list<AlignedVector*> also = {});
    /// System s's coefficients (time_step_s: its Δt).
    const PairCoefficients& coefficients(std::uint32_t s) const { return coefficients_[s]; }

    /// The view the kernels take (host memory).
    BatchView view();
    /// Sizes of the view's arrays: monomers of all systems (offset.back()).
    std::uint32_t monomers() const noexcept { return offset_.back(); }
    std::uint32_t slots() const noexcept { return slots_; }
    /// Counts `steps` more steps of every system, for a back end that advanced
    /// the view itself (cuda_step()).
    void count_external_steps(std::uint64_t steps) {
        for (std::uint64_t& taken : steps_) {
            taken += steps;
        }
    }

private:
    /// add() and add_restored() without the first evaluation.
    std::uint32_t append(const ParticleState& particles, PairCoefficients coefficients,
                         double dt_s);
    void evaluate(std::uint32_t s, BatchHistory history);
    /// `history` as system s's table for its next evaluation (both sides of
    /// each pair, partners ascending, as an evaluation writes them).
    void seed_history(std::uint32_t s, const ContactList& history);
    /// Throws InputError unless s names a system.
    void require_system(std::uint32_t s) const;

    std::uint32_t slots_;
    std::vector<std::uint32_t> offset_{0};
    AlignedVector x_, y_, z_, vx_, vy_, vz_, wx_, wy_, wz_, fx_, fy_, fz_, tx_, ty_, tz_;
    AlignedVector radius_, mass_, inertia_, kick_linear_, kick_angular_;
    std::vector<PairCoefficients> coefficients_;
    std::vector<std::uint64_t> evaluations_;
    std::vector<std::uint64_t> steps_;
    std::vector<std::uint32_t> partner_[2];
    AlignedVector distance_[2];
    std::vector<std::uint32_t> overflow_;
    std::vector<std::uint32_t> contacts_; ///< evaluate()'s contact counts (largest system)
};

} // namespace dustgrow
