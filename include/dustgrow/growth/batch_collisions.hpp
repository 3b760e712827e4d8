// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// Placed collisions integrated on the batched engine (issue 17): many at
/// once, each a system of a BatchEngine with its event checks evaluated after
/// every step by the kernels of batch_events.hpp, on the host or on the GPU,
/// so that the host acts only at events and at the energy checks (every 1024
/// steps of a system). What a collision's run gives back is what the CPU
/// path's CollisionIntegration gives (growth.cpp): how it ended, its steps,
/// the first contact, the projectile's travel and the energy rule's record.
///
/// Determinism: a collision's run depends only on its own setup, never on
/// which collisions share the batch, on their number, on how many steps each
/// advance() takes, or on the back end (the CUDA kernels run the same source
/// without FMA contraction, E_low's included, whose logarithm is
/// portable_log(), never a library's).

#include "dustgrow/core/error.hpp"
#include "dustgrow/dem/batch_engine.hpp"
#include "dustgrow/dem/particles.hpp"
#include "dustgrow/growth/batch_backend.hpp"
#include "dustgrow/growth/batch_events.hpp"
#include "dustgrow/growth/batch_residence.hpp"
#include "dustgrow/growth/failure_watch.hpp"
#include "dustgrow/physics/parameters.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dustgrow {

/// The early end rule of a final relaxation (relax() in growth.cpp): the
/// contact graph's signature at the last energy check and the step since
/// which it has not changed (0: not yet sampled).
struct BatchRelaxRule {
    std::uint64_t graph_signature = 0;
    std::uint64_t stable_since_step = 0;
};

/// One placed collision: the system (the projectile last) and its limits;
/// or, with `relaxation`, a final relaxation (§7) of settle_steps steps.
struct BatchCollisionSetup {
    ParticleState particles;
    PairCoefficients coefficients; ///< exact_index: the projectile (never culled)
    double dt_s = 0.0;
    PhysicsParameters physics; ///< the energy rule's scale and the early end rule
    double miss_distance_cm = 0.0;
    std::uint64_t settle_steps = 0; ///< a relaxation: the step at which it ends
    std::uint64_t approach_steps = 0;
    bool relaxation = false;
    /// The pairs in contact before the run (the CPU path's System history):
    /// the first evaluation's contact counts for Friction::coordinated.
    ContactList history;
    /// Resuming a relaxation: the steps it had taken, the pairs in contact at
    /// its last force evaluation (the particles then carry that evaluation's
    /// forces), the energy rule's state and the early end rule's, as a
    /// snapshot() gave them. Without `restore` the run starts afresh.
    std::uint64_t start_step = 0;
    std::optional<ContactList> restore;
    std::optional<EnergyWatch> energy;
    BatchRelaxRule relax_rule;
};

enum class BatchRunEnd { running, settled, missed, failed, stopped };

/// How a collision's run ended (the CPU path's CollisionIntegration keeps
/// the same record).
struct BatchCollisionRun {
    BatchRunEnd end = BatchRunEnd::running;
    std::string failure; ///< "step N: …" or "end: …", as the CPU path words it
    std::uint64_t steps = 0;
    std::uint64_t first_contact_step = 0;
    double contact_travel_cm = 0.0;
    double energy_change_erg = 0.0;
    double energy_rise_erg = 0.0;
    double energy_window_rise_erg = 0.0;
    /// The end state, for a settled run: the particles with the forces of
    /// the last evaluation, and the pairs in contact (distances; the batched
    /// engine keeps neither the loading flag nor |F_el|).
    ParticleState particles;
    ContactList contacts;
    /// The energy rule's state at the end (a relaxation's checkpoint), and
    /// its early end rule's; whether that rule ended it.
    EnergyWatch energy;
    BatchRelaxRule relax_rule;
    bool settled_early = false;
};

class BatchCollisions {
public:
    explicit BatchCollisions(BatchBackend backend = BatchBackend::host, std::uint32_t slots = 16);

    /// Adds a collision (its forces evaluated at once, every pair's history
    /// from its current distance, as System::prepare()); returns its index.
    /// `stop` is asked at each of its energy checks (every 1024 steps) while
    /// it runs; when it answers true, the collision ends `stopped`.
    /// A relaxation's `at_check` is called at each of its energy checks that
    /// passed (with this batch and its current index), before `stop`: where
    /// its owner takes a checkpoint (snapshot()). A relaxation that stops
    /// ends with its snapshot in its run (particles, contacts, energy, rule).
    std::uint32_t add(const BatchCollisionSetup& setup, std::function<bool()> stop = {},
                      std::function<void(const BatchCollisions&, std::uint32_t)> at_check = {});
    std::uint32_t size() const { return engine_.systems(); }
    /// Collisions still running.
    std::uint32_t running() const;

    /// Advances every collision still running by at most `max_steps` steps, or
    /// to its end. On the cuda back end the batch lives on the device for the
    /// whole call (batch_residence.hpp); between calls the host holds it. A
    /// device failure throws Error with CUDA's words; the batch is then
    /// unusable (its host copy may be behind the runs' records).
    void advance(std::uint64_t max_steps);
    /// For tests: the host back end's kernels run on a copy of the batch kept
    /// as the cuda back end keeps the device's (ResidentBatch over host
    /// memory), the host's arrays poisoned whenever that copy is ahead, so
    /// that a host read the residence did not make current is seen.
    void emulate_device();
    /// Host threads of the host back end (the systems stepped and their E_low
    /// computed a system per thread; each system's alone, so the same bits
    /// for any count). The cuda back end's host work is serial.
    void set_threads(int threads);

    /// Drops the collisions whose `keep` entry is false (taking their runs
    /// with them); the others keep their order and their state, bit for bit,
    /// and are renumbered from 0. Returns the new index of each old one
    /// (none for a dropped one).
    std::vector<std::optional<std::uint32_t>> keep_only(const std::vector<bool>& keep);

    bool ended(std::uint32_t k) const { return runs_[k].end != BatchRunEnd::running; }
    const BatchCollisionRun& run(std::uint32_t k) const { return runs_[k]; }
    BatchCollisionRun& run(std::uint32_t k) { return runs_[k]; }
    std::uint64_t steps(std::uint32_t k) const { return state_[k].step; }
    /// The engine's kernel state of collision k (for tests and diagnostics).
    const BatchCollisionState& state(std::uint32_t k) const { return state_[k]; }
    /// Run k as it stands at an energy check (in at_check): its particles
    /// with their forces, its contacts, steps, energy rule and relaxation rule.
    BatchCollisionRun snapshot(std::uint32_t k) const;

private:
    BatchCollisionView collision_view();
    /// Steps the running systems until each needs the host (host or GPU).
    void run_kernels();
    /// Makes the host's copy of system k's arrays current (a download from
    /// the residence, while the batch lives there and k has moved since).
    void host_current(std::uint32_t k) const;
    /// "the cuda back end WHAT: ERROR", for a residence's failure.
    Error back_end_error(const std::string& what, const std::string& error) const;
    /// The host's part after the kernels: failures, energy checks, stops, ends.
    void judge(std::uint32_t k);
    void finish(std::uint32_t k);
    /// W of run k: what earlier energy checks added up, plus the monomers' since.
    double rounding_work(std::uint32_t k) const;
    /// E_low's parts of system k now (the kernels' batch_monomer_energy() on
    /// the host), into its state.
    void measure_energy(std::uint32_t k);
    /// At an energy check: the monomers' W (summed and restarted by the
    /// kernels) into the run's (so a relaxation resumed at a check adds up as
    /// an uninterrupted one).
    void fold_rounding_work(std::uint32_t k);
    /// W of run k where it paused for the host (the kernels' sum of its
    /// monomers then): rounding_work(k) without reading the monomers.
    double paused_rounding_work(std::uint32_t k) const;
    /// A relaxation's early end rule at an energy check: whether it has settled.
    bool relaxation_settled(std::uint32_t k);
    /// E_low's parts of system k where it last paused (its state's energy_parts).
    EnergyBreakdown energy(std::uint32_t k) const;

    BatchBackend backend_;
    BatchEngine engine_;
    /// Where the batch lives during advance() (cuda, or emulate_device()).
    std::unique_ptr<BatchResidence> residence_;
    bool resident_ = false;                        ///< inside advance(), with a residence
    bool emulated_ = false;                        ///< emulate_device()
    mutable std::vector<std::uint8_t> host_stale_; ///< per system, while resident_
    std::vector<BatchCollisionState> state_;
    AlignedVector drift_error_x_, drift_error_y_, drift_error_z_, work_old_, kinetic_,
        rounding_work_;
    AlignedVector monomer_energy_[batch_energy_parts];
    std::vector<FailureWatch> watch_;
    std::vector<BatchCollisionRun> runs_;
    std::vector<std::function<bool()>> stop_;
    std::vector<std::function<void(const BatchCollisions&, std::uint32_t)>> at_check_;
    std::vector<double> rounding_folded_; ///< per run: W of its earlier energy checks
    /// Per run, a relaxation's: the early end rule's state, and its settings.
    std::vector<BatchRelaxRule> relax_rule_;
    struct RelaxLimits {
        bool enabled = false;
        double energy_limit_erg = 0.0;
        std::uint64_t stable_steps = 0;
    };
    std::vector<RelaxLimits> relax_limits_;
    int threads_ = 1;
};

/// The CUDA back end's part (src/cuda/batch_engine.cu, built with nvcc): the
/// batch resident in the current device's memory, whose run() steps every
/// system while batch_collision_runs() holds for it (one block of
/// `threads_per_block` threads per system) and then computes E_low's parts
/// where wanted. Without CUDA: empty.
std::unique_ptr<BatchResidence> cuda_residence(unsigned threads_per_block);

} // namespace dustgrow
