// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// Growth of one aggregate (physics.md §6–9): by sequential collisions or by
/// sequential sticking, then the final relaxation. The whole state of a
/// growth is a GrowthState; continue_growth() advances it and can stop at any
/// collision boundary (or during relaxation) and be continued from a saved
/// copy with bit-identical results.

#include "dustgrow/dem/force_loop.hpp"
#include "dustgrow/dem/particles.hpp"
#include "dustgrow/growth/batch_backend.hpp"
#include "dustgrow/growth/failure_watch.hpp"
#include "dustgrow/growth/parameters.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

namespace dustgrow {

/// One row of the per-collision table.
struct CollisionRecord {
    std::uint32_t index = 0; ///< 1, 2, ...: collision k adds monomer k + 2 (sticking: k + 1)
    double projectile_radius_cm = 0.0;
    double speed_cm_s = 0.0;  ///< drawn relative speed (0 for sticking)
    double offset_1_cm = 0.0; ///< offsets (u₁, u₂) of the accepted placement
    double offset_2_cm = 0.0;
    std::uint32_t attempts = 0; ///< attempts with fresh draws (1 + ejections)
    std::uint32_t misses = 0; ///< placements that missed (collision) or offsets rejected (sticking)
    std::uint32_t ejections = 0;  ///< attempts that ended with a monomer ejected
    std::uint32_t dt_retries = 0; ///< dt halvings after numerical failures
    std::uint64_t steps = 0;      ///< integration steps of the accepted run
    /// Steps of runs that failed numerically and were redone with dt halved.
    std::uint64_t retried_steps = 0;
    /// Steps of runs whose outcome was thrown away: missed placements and
    /// attempts that ejected a monomer. steps + retried_steps +
    /// discarded_steps is every step the collision cost.
    std::uint64_t discarded_steps = 0;
    double time_to_first_contact_s = 0.0; ///< stepped (after any short approach)
    /// The short approach (0 when off): how far along its line the projectile
    /// started beyond the paper's start, and the time that stretch would take.
    double approach_skipped_cm = 0.0;
    double approach_skipped_s = 0.0;
    /// The rigid approach (0 when off): its far-field steps, in every run of
    /// the collision (accepted, retried, discarded; each costs one pass over
    /// the target's monomers, not over its pairs), and the simulated time it
    /// covered in the accepted run (part of time_to_first_contact_s).
    std::uint64_t rigid_approach_steps = 0;
    double rigid_approach_s = 0.0;
    /// How far the projectile's centre moved, in the system's centre-of-mass
    /// frame, from its first contact to the end of the accepted run (0 for
    /// sticking; NaN in files written before it was recorded): an observable
    /// of the paired single collisions (accuracy.md).
    double contact_travel_cm = 0.0;
    /// E_low at the end of the accepted run minus at its start (physics.md §6.3;
    /// ≤ 0 in the continuous model).
    double energy_change_erg = 0.0;
    /// The accepted run's largest rise of E_low above its running minimum
    /// (what the energy rule judges), and its largest rise between two
    /// consecutive checks (1024 steps apart).
    double energy_rise_erg = 0.0;
    double energy_window_rise_erg = 0.0;
    double wall_s = 0.0; ///< wall-clock time (not a function of the inputs)
};

enum class GrowthPhase { growing, relaxing, complete };
std::string_view to_string(GrowthPhase phase);

/// What a growth needs to continue from a frame: the whole aggregate
/// (velocities, spins, the forces and torques of the last evaluation) and the
/// contact history, as a checkpoint after that collision holds them.
struct FrameState {
    ParticleState particles;
    ContactList contacts;
};

/// The monomers after one collision (with --trajectory); with
/// --trajectory-state also the full state, so that the next collision can be
/// run again from it (restart_at_frame).
struct TrajectoryFrame {
    std::uint32_t collision = 0;
    std::vector<double> positions_cm; ///< N×3, row major
    std::vector<double> radii_cm;
    std::optional<FrameState> state;
};

/// Everything needed to continue a growth.
struct GrowthState {
    GrowthParameters parameters;
    GrowthPhase phase = GrowthPhase::growing;
    /// The aggregate. While relaxing with relax_steps_done > 0 its forces and
    /// torques are those of the last step (needed to continue exactly).
    ParticleState particles;
    /// Contact history (loading switch) of the last force evaluation.
    ContactList contacts;
    std::vector<CollisionRecord> collisions;
    std::uint64_t relax_steps_done = 0;
    std::uint64_t relax_steps_total = 0;
    /// The energy rule of the relaxation in progress (its start, running
    /// minimum and largest rises), continued exactly on resume.
    EnergyWatch relax_energy;
    /// Halvings of the relaxation's dt after numerical failures, and the
    /// steps of the failed runs.
    std::uint32_t relax_dt_retries = 0;
    std::uint64_t relax_retried_steps = 0;
    /// The early end rule during relaxation (settle_energy_fraction > 0),
    /// sampled every 1024 steps: the contact graph's signature and the step
    /// since which it is unchanged (0: not sampled yet).
    std::uint64_t relax_graph_signature = 0;
    std::uint64_t relax_stable_since_step = 0;
    /// The aggregate (at rest) and contacts when the relaxation started: a
    /// failed relaxation is redone from here.
    ParticleState relax_start_particles;
    ContactList relax_start_contacts;
    double relax_wall_s = 0.0;
    std::vector<TrajectoryFrame> trajectory;

    /// Collisions still to do (0 once growing is over).
    std::uint32_t collisions_remaining() const;
    std::uint32_t collisions_total() const;
};

/// The initial state (physics.md §6.1 for collisions: two monomers on the y
/// axis with surfaces 2.02e-6 cm apart; one monomer for sticking).
GrowthState start_growth(const GrowthParameters& parameters);

/// The growth as it was right after collision `collision` of `stored`, from
/// that frame's full state (a checkpoint of that instant), to continue with
/// `parameters`: the same growth (the same draws: equal without_knobs
/// canonical text) with any accuracy knobs and model switches. Throws
/// InputError naming what differs, or that the frame holds no full state.
GrowthState restart_at_frame(const GrowthState& stored, std::uint32_t collision,
                             const GrowthParameters& parameters);

/// How to run, not what to compute: nothing here changes the result.
struct GrowthControl {
    /// Threads and work split of the force loop (results do not depend on them).
    ForceLoopOptions force_loop;
    /// Call `checkpoint` after every this many collisions.
    std::uint32_t checkpoint_every = 1;
    /// During relaxation, call `checkpoint` when this much wall time has passed.
    double relax_checkpoint_interval_s = 60.0;
    /// Stop (resumable) once this many collisions are done in total.
    std::optional<std::uint32_t> stop_after_collisions;
    /// Checked regularly; when set, growth stops at the last consistent state.
    const std::atomic<bool>* stop_requested = nullptr;
    /// Called just before each check of `stop_requested` (every 1024 steps):
    /// where a front end looks for stop messages or deadlines and sets the flag.
    std::function<void()> poll;
    bool record_trajectory = false;
    /// With record_trajectory: every frame keeps the full state too.
    bool record_trajectory_state = false;
    std::function<void(const GrowthState&)> checkpoint;
    std::function<void(const GrowthState&, const CollisionRecord&)> on_collision;
    std::function<void(const GrowthState&)> on_relax_progress;
    /// Called when a collision (index, from 1) or the final relaxation (index
    /// 0) failed numerically and is redone with dt halved: the halvings so far
    /// (1 to 3), the steps the failed run took, and what went wrong.
    std::function<void(std::uint32_t index, std::uint32_t halvings, std::uint64_t steps,
                       const std::string& failure)>
        on_retry;
    /// What a collision (index from 1) or the relaxation (0) is doing, for a
    /// log: the step and steps it plans when it starts, each miss and each
    /// ejection with the steps it threw away.
    std::function<void(std::uint32_t index, const std::string& event)> on_event;
    /// A collision or relaxation that would take more steps than this is
    /// refused before it starts (InputError naming the numbers): what cannot
    /// finish. The stability cases of accuracy.md take at most ~3e8.
    std::uint64_t max_steps = default_max_steps;
    /// A collision's integration advances this many steps at a time, each
    /// advance a resumable state-machine call (0: all at once). The results
    /// do not depend on it, bit for bit: the form an engine holding many
    /// collisions in flight drives (issue 17).
    std::uint64_t advance_steps = 0;
    /// With physics.engine = batched: where its kernels run (the same bits
    /// either way). The cuda back end without a usable GPU is an InputError
    /// naming what is missing, never a silent fallback.
    BatchBackend batch_backend = BatchBackend::host;
};

enum class GrowthStatus { complete, stopped };

/// Advances the growth until it is complete or asked to stop. On a stop the
/// state is the last consistent one (a collision boundary, or a relaxation
/// step) and `checkpoint` has been called with it. Throws NumericalError when
/// a collision still fails after 3 halvings of dt, naming the collision, the
/// radii and the speed.
GrowthStatus continue_growth(GrowthState& state, const GrowthControl& control);

/// Many growths held in flight together on one batched engine (issue 17):
/// each growth is continue_growth() (the same code: its attempts,
/// placements, retries and checkpoints), suspended while a placed collision
/// of it runs in the shared batch of collisions (growth/batch_collisions.hpp),
/// and resumed when the run has ended. The batch is advanced
/// `advance_steps` steps at a time, every collision of every growth in it at
/// once; ended runs leave it. A growth's result does not depend on which
/// growths share the batch, on their number, on `advance_steps` or on the
/// back end, bit for bit: each collision's run is the run alone. The final
/// relaxations are runs of the batch too, in flight beside the collisions.
class GrowthBatch {
public:
    explicit GrowthBatch(BatchBackend backend = BatchBackend::host,
                         std::uint64_t advance_steps = 16384);
    ~GrowthBatch();
    GrowthBatch(const GrowthBatch&) = delete;
    GrowthBatch& operator=(const GrowthBatch&) = delete;

    /// Adds a growth; `state` and `control` must outlive run(). Throws
    /// InputError unless its physics.engine is batched. May be called while
    /// run() runs (from on_finished or between_rounds, never from a growth's
    /// own callbacks): the growth joins the batch at once.
    void add(GrowthState& state, const GrowthControl& control);

    struct Outcome {
        GrowthStatus status = GrowthStatus::stopped;
        std::exception_ptr error; ///< what the growth threw (then status is meaningless)
    };
    /// Called as soon as growth k (counted from 0 in the order added) has
    /// ended, while the others go on: where a worker reports a task and
    /// adds the next one.
    std::function<void(std::size_t k, const Outcome& outcome)> on_finished;
    /// Called before each round of run() (one advance of every collision in
    /// flight), outside every growth: where a worker takes the tasks that
    /// arrived while the others went on.
    std::function<void()> between_rounds;
    /// Advances every growth added until each is complete, stopped or has
    /// thrown; their outcomes in the order added. One growth's exception
    /// does not end the others.
    std::vector<Outcome> run();
    /// Host threads of the batch (BatchCollisions::set_threads: the host back
    /// end's steps and energies, a system per thread; the results do not
    /// depend on it).
    void set_threads(int threads);
    /// The most collisions that were in flight at once in the last run().
    std::uint32_t most_in_flight() const { return most_in_flight_; }

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::uint32_t most_in_flight_ = 0;
};

/// Whether every monomer is connected to every other through pairs with
/// d_ij < factor (r_i + r_j) (§6.2.7 uses 1.01).
bool is_connected(const ParticleState& particles, double factor = 1.01);

} // namespace dustgrow
