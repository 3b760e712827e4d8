// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/growth/growth.hpp"

#include "coroutine_task.hpp"
#include "dustgrow/growth/approach.hpp"
#include "dustgrow/growth/batch_collisions.hpp"
#include "dustgrow/growth/failure_watch.hpp"
#include "dustgrow/growth/rigid_approach.hpp"
#include "dustgrow/growth/settling.hpp"

#include "dustgrow/core/error.hpp"
#include "dustgrow/core/random.hpp"
#include "dustgrow/dem/system.hpp"
#include "dustgrow/growth/sampling.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <coroutine>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>

namespace dustgrow {

std::string_view to_string(GrowthPhase phase) {
    switch (phase) {
    case GrowthPhase::growing:
        return "growing";
    case GrowthPhase::relaxing:
        return "relaxing";
    case GrowthPhase::complete:
        return "complete";
    }
    return "unknown";
}

std::uint32_t GrowthState::collisions_total() const {
    // Collisions start from a dimer, sticking from a single monomer.
    return parameters.n_monomers - (parameters.method == GrowthMethod::collision ? 2 : 1);
}

std::uint32_t GrowthState::collisions_remaining() const {
    return collisions_total() - static_cast<std::uint32_t>(collisions.size());
}

bool is_connected(const ParticleState& p, double factor) {
    const std::size_t n = p.size();
    if (n == 0) {
        return true;
    }
    std::vector<bool> seen(n, false);
    std::vector<std::size_t> queue{0};
    seen[0] = true;
    for (std::size_t head = 0; head < queue.size(); ++head) {
        const std::size_t i = queue[head];
        for (std::size_t j = 0; j < n; ++j) {
            if (seen[j]) {
                continue;
            }
            const double reach = factor * (p.radius_cm[i] + p.radius_cm[j]);
            if (norm_squared(p.position(j) - p.position(i)) < reach * reach) {
                seen[j] = true;
                queue.push_back(j);
            }
        }
    }
    return queue.size() == n;
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

bool stop_requested(const GrowthControl& control) {
    if (control.poll) {
        control.poll();
    }
    return control.stop_requested != nullptr &&
           control.stop_requested->load(std::memory_order_relaxed);
}

/// Random stream of one collision attempt (physics.md §10), keyed by the
/// draw identity: the accuracy knobs do not change the projectiles drawn.
RandomStream stream(const GrowthState& state, std::uint64_t collision, std::uint64_t attempt) {
    return RandomStream(state.parameters.seed, draw_identity(state.parameters), collision, attempt);
}

/// Translates the particles so that their centre of mass is at the origin.
void centre(ParticleState& p) {
    const Vec3 com = centre_of_mass(p);
    for (std::size_t i = 0; i < p.size(); ++i) {
        p.set_position(i, p.position(i) - com);
    }
}

/// Subtracts the centre-of-mass velocity (physics.md §6.2.8); spins and the
/// angular momentum about the centre of mass are kept.
void zero_centre_of_mass_velocity(ParticleState& p) {
    Vec3 momentum;
    double mass = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        momentum += p.mass_g[i] * p.velocity(i);
        mass += p.mass_g[i];
    }
    const Vec3 velocity = momentum * (1.0 / mass);
    for (std::size_t i = 0; i < p.size(); ++i) {
        p.set_velocity(i, p.velocity(i) - velocity);
    }
}

double largest_distance_from_origin(const ParticleState& p) {
    double largest = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        largest = std::max(largest, norm(p.position(i)));
    }
    return largest;
}

/// How one placed collision's run ended, on either engine (the batched one
/// gives the same record), with what only the host's side of it knows.
using RunEnd = BatchRunEnd;
struct CollisionRun : BatchCollisionRun {
    double dt_s = 0.0;
    std::uint64_t rigid_steps = 0; ///< the rigid approach's far-field steps
    double rigid_time_s = 0.0;     ///< and the simulated time they covered
};

/// A run on the batched engine that a growth awaits in a GrowthBatch's
/// shared batch (a placed collision's, or a final relaxation's): the batch's
/// driver advances the batch and asks each run whether it has ended.
class BatchedRun {
public:
    virtual ~BatchedRun() = default;
    /// Takes at most max_steps steps (none in a shared batch); true once the run has ended.
    virtual bool advance(std::uint64_t max_steps) = 0;
    virtual std::uint32_t batch_index() const = 0;
    /// After BatchCollisions::keep_only(): the run's new index there.
    virtual void renumber(const std::vector<std::optional<std::uint32_t>>& map) = 0;
};

/// One placed collision's integration as a resumable state machine: the
/// approach (not counted; with the rigid approach on, its far part on the far
/// field's step, done when the integration is set up), then settle_time_s
/// after the projectile's first contact (§6.2.6). advance(M) takes at most M
/// steps and says whether the run has ended, so that an engine can hold many
/// collisions in flight; however the steps are split, the run is the same, bit
/// for bit (GrowthControl::advance_steps; tested).
class CollisionIntegration final : public BatchedRun {
public:
    /// `shared`: with physics.engine = batched, the batch the run joins (an
    /// engine with many growths in flight advances it); nullptr: a batch of
    /// its own.
    CollisionIntegration(std::uint32_t index, ParticleState particles, const ContactList& history,
                         const PhysicsParameters& physics, double speed_cm_s, double dt_divisor,
                         double miss_distance_cm, double approach_limit_s,
                         const GrowthControl& control, bool announce,
                         BatchCollisions* shared = nullptr);

    /// Takes at most max_steps steps; true once the run has ended (result()).
    /// In a shared batch it takes none (the batch's owner advances it) and
    /// says whether the run has ended there.
    bool advance(std::uint64_t max_steps) override;
    CollisionRun& result() { return run_; }
    /// Whether the run is in a batch another owner advances.
    bool in_shared_batch() const { return batch_ != nullptr && !own_batch_; }
    void renumber(const std::vector<std::optional<std::uint32_t>>& map) override {
        batch_index_ = *map.at(batch_index_);
    }
    std::uint32_t batch_index() const override { return batch_index_; }

private:
    /// Ends the run after its last step: the end checks and the state.
    void finish();
    /// advance() on the batched engine.
    bool advance_batched(std::uint64_t max_steps);

    CollisionRun run_;
    bool ended_ = false;
    const PhysicsParameters& physics_;
    const GrowthControl& control_;
    double miss_distance_cm_ = 0.0;
    std::uint32_t projectile_ = 0;
    /// physics.engine = batched: the run is collision batch_index_ of
    /// *batch_, its own batch of one or a shared one.
    std::optional<BatchCollisions> own_batch_;
    BatchCollisions* batch_ = nullptr;
    std::uint32_t batch_index_ = 0;
    std::optional<System> system_;
    std::optional<FailureWatch> watch_;
    std::optional<SettleRule> early_end_;
    std::uint64_t settle_steps_ = 0;
    std::uint64_t approach_steps_ = 0;
    bool touched_ = false;
    Vec3 at_contact_; // the projectile relative to the system's centre of mass
};

CollisionIntegration::CollisionIntegration(std::uint32_t index, ParticleState particles,
                                           const ContactList& history,
                                           const PhysicsParameters& physics, double speed_cm_s,
                                           double dt_divisor, double miss_distance_cm,
                                           double approach_limit_s, const GrowthControl& control,
                                           bool announce, BatchCollisions* shared)
    : physics_(physics)
    , control_(control)
    , miss_distance_cm_(miss_distance_cm) {
    const auto [r_min, r_max] = particles.radius_range();
    StiffnessAndStep springs =
        stiffness_and_step(physics, r_min, r_max, reference_speed_cm_s(speed_cm_s));
    const double dt = springs.dt_s / dt_divisor;
    run_.dt_s = dt;
    if (physics.rigid_approach_radii > 0.0) {
        const RigidApproach rigid =
            rigid_approach(particles, physics,
                           {physics.rigid_approach_radii, dt, miss_distance_cm, approach_limit_s},
                           [&] { return stop_requested(control); });
        run_.rigid_steps = rigid.steps;
        run_.rigid_time_s = rigid.time_s;
        if (rigid.end == RigidApproachEnd::stopped) {
            run_.end = RunEnd::stopped;
            ended_ = true;
            return;
        }
        if (rigid.end == RigidApproachEnd::missed) {
            run_.end = RunEnd::missed;
            ended_ = true;
            return;
        }
        approach_limit_s -= rigid.time_s;
    }
    const std::string what = "collision " + std::to_string(index);
    const std::uint64_t planned =
        steps_within_bound(what, approach_limit_s + physics.settle_time_s, dt, control.max_steps);
    if (announce && control.on_event) {
        control.on_event(index, "dt " + format_exact(dt) + " s: the settle window takes " +
                                    std::to_string(static_cast<std::uint64_t>(
                                        std::ceil(physics.settle_time_s / dt))) +
                                    " steps, the whole run at most " + std::to_string(planned));
    }
    projectile_ = static_cast<std::uint32_t>(particles.size() - 1);
    PairCoefficients coefficients = pair_coefficients(physics, springs);
    coefficients.exact_index = projectile_; // the free projectile's pairs are never culled
    settle_steps_ = static_cast<std::uint64_t>(std::ceil(physics.settle_time_s / dt));
    approach_steps_ = static_cast<std::uint64_t>(std::ceil(approach_limit_s / dt));
    if (physics.engine == Engine::batched) {
        if (shared == nullptr) {
            own_batch_.emplace(control.batch_backend);
            shared = &*own_batch_;
        }
        batch_ = shared;
        BatchCollisionSetup setup;
        setup.particles = std::move(particles);
        setup.coefficients = coefficients;
        setup.dt_s = dt;
        setup.physics = physics;
        setup.miss_distance_cm = miss_distance_cm;
        setup.settle_steps = settle_steps_;
        setup.approach_steps = approach_steps_;
        setup.history = history;
        batch_index_ = batch_->add(setup, [&control] { return stop_requested(control); });
        return;
    }
    system_.emplace(std::move(particles), coefficients, dt, control.force_loop, history);
    system_->prepare();
    watch_.emplace(*system_, physics);
    early_end_.emplace(physics, r_min, dt); // off in the paper profile
}

bool CollisionIntegration::advance(std::uint64_t max_steps) {
    if (ended_) {
        return true;
    }
    if (batch_) {
        return advance_batched(max_steps);
    }
    System& system = *system_;
    const auto relative_position = [&] {
        const ParticleState& p = system.particles();
        return p.position(projectile_) - centre_of_mass(p);
    };
    for (std::uint64_t taken = 0; taken < max_steps; ++taken) {
        system.step();
        const std::uint64_t step = system.steps();
        if (std::string failure = watch_->check(system); !failure.empty()) {
            run_.end = RunEnd::failed;
            run_.failure = "step " + std::to_string(step) + ": " + failure;
            run_.steps = step;
            ended_ = true;
            return true;
        }
        const bool settled_early =
            early_end_->enabled() &&
            early_end_->settled(step, system.particles(), system.contacts(), projectile_);
        if (!touched_) {
            for (const Contact& c : system.contacts()) {
                if (c.b == projectile_) {
                    touched_ = true;
                    run_.first_contact_step = step;
                    at_contact_ = relative_position();
                    break;
                }
            }
        }
        if (touched_) {
            if (step - run_.first_contact_step >= settle_steps_ || settled_early) {
                run_.contact_travel_cm = norm(relative_position() - at_contact_);
                finish();
                return true;
            }
        } else if (step % 64 == 0) {
            // A miss: the projectile recedes past the miss distance from the
            // target's centre of mass before any contact, or never arrives.
            const ParticleState& p = system.particles();
            const double distance = norm(p.position(projectile_) - centre_of_mass(p, projectile_));
            if (distance > miss_distance_cm_ || step >= approach_steps_) {
                run_.end = RunEnd::missed;
                run_.steps = step;
                ended_ = true;
                return true;
            }
        }
        if (step % 1024 == 0 && stop_requested(control_)) {
            run_.end = RunEnd::stopped;
            ended_ = true;
            return true;
        }
    }
    return false;
}

bool CollisionIntegration::advance_batched(std::uint64_t max_steps) {
    if (own_batch_) {
        own_batch_->advance(max_steps);
    }
    if (!batch_->ended(batch_index_)) {
        return false;
    }
    // The batched run's record is this run's, but for what the host set up.
    static_cast<BatchCollisionRun&>(run_) = std::move(batch_->run(batch_index_));
    ended_ = true;
    return true;
}

void CollisionIntegration::finish() {
    ended_ = true;
    System& system = *system_;
    run_.steps = system.steps();
    if (std::string failure = watch_->check_energy(system); !failure.empty()) {
        run_.end = RunEnd::failed;
        run_.failure = "end: " + failure;
        return;
    }
    if (!system.all_finite()) {
        run_.end = RunEnd::failed;
        run_.failure = "end: a position, velocity or spin is not finite";
        return;
    }
    run_.end = RunEnd::settled;
    run_.energy_change_erg = watch_->energy_change();
    run_.energy_rise_erg = watch_->energy().largest_rise_erg;
    run_.energy_window_rise_erg = watch_->energy().largest_window_rise_erg;
    run_.particles = system.particles();
    run_.contacts = system.contacts();
}

/// A placed collision's run that a growth awaits (GrowthBatch's in-flight
/// runs, or none).
struct PendingRun {
    BatchedRun* integration;
    std::coroutine_handle<> waiting;
};

/// Where a growth's placed collisions run: alone (nullptr), or in the shared
/// batch of a GrowthBatch, whose driver advances it and resumes the growths
/// whose runs have ended.
struct SharedBatch {
    BatchCollisions batch;
    std::vector<PendingRun> pending;
    explicit SharedBatch(BatchBackend backend)
        : batch(backend) {}
};

/// Awaiting it integrates one run of the batched engine (a placed
/// collision's, a relaxation's) or of the CPU engine to its end: at once,
/// GrowthControl::advance_steps steps at a time (0: all at once), when the
/// run is alone; in the shared batch otherwise, the growth suspended until
/// the batch's driver has advanced the run to its end.
template <class Integration, class Result>
struct RunAwaitable {
    std::unique_ptr<Integration> integration;
    SharedBatch* shared;
    std::uint64_t chunk;

    bool await_ready() {
        if (!integration->in_shared_batch()) {
            while (!integration->advance(chunk)) {
            }
            return true;
        }
        return integration->advance(0); // ended before it started (the rigid approach)
    }
    void await_suspend(std::coroutine_handle<> growth) {
        shared->pending.push_back({integration.get(), growth});
    }
    Result await_resume() { return std::move(integration->result()); }
};
using CollisionRunAwaitable = RunAwaitable<CollisionIntegration, CollisionRun>;

CollisionRunAwaitable run_collision(std::uint32_t index, ParticleState particles,
                                    const ContactList& history, const PhysicsParameters& physics,
                                    double speed_cm_s, double dt_divisor, double miss_distance_cm,
                                    double approach_limit_s, const GrowthControl& control,
                                    bool announce, SharedBatch* shared) {
    const std::uint64_t chunk = control.advance_steps == 0
                                    ? std::numeric_limits<std::uint64_t>::max()
                                    : control.advance_steps;
    return {std::make_unique<CollisionIntegration>(index, std::move(particles), history, physics,
                                                   speed_cm_s, dt_divisor, miss_distance_cm,
                                                   approach_limit_s, control, announce,
                                                   shared == nullptr ? nullptr : &shared->batch),
            shared, chunk};
}

/// The final relaxation's run on the batched engine (relax_task()), from its
/// start or from the saved step of `state`, in its own batch or a shared one.
/// At its energy checks it takes the relaxation's checkpoints and progress
/// reports into `state` (as relax() does at its blocks' ends).
class RelaxIntegration final : public BatchedRun {
public:
    RelaxIntegration(GrowthState& state, const GrowthControl& control,
                     const PairCoefficients& coefficients, double dt, BatchCollisions* shared)
        : state_(state)
        , control_(control) {
        if (shared == nullptr) {
            own_batch_.emplace(control.batch_backend);
            shared = &*own_batch_;
        }
        batch_ = shared;
        BatchCollisionSetup setup;
        setup.particles = state.particles;
        setup.coefficients = coefficients;
        setup.dt_s = dt;
        setup.physics = state.parameters.physics;
        setup.settle_steps = state.relax_steps_total;
        setup.relaxation = true;
        setup.history = state.contacts;
        if (state.relax_steps_done > 0) {
            setup.start_step = state.relax_steps_done;
            setup.restore = state.contacts;
            setup.energy = state.relax_energy;
            setup.relax_rule = {state.relax_graph_signature, state.relax_stable_since_step};
        }
        batch_index_ = batch_->add(
            setup, [&control] { return stop_requested(control); },
            [this](const BatchCollisions& batch, std::uint32_t k) { at_check(batch, k); });
    }
    bool advance(std::uint64_t max_steps) override {
        if (own_batch_) {
            own_batch_->advance(max_steps);
        }
        if (!batch_->ended(batch_index_)) {
            return false;
        }
        run_ = std::move(batch_->run(batch_index_));
        return true;
    }
    std::uint32_t batch_index() const override { return batch_index_; }
    void renumber(const std::vector<std::optional<std::uint32_t>>& map) override {
        batch_index_ = *map.at(batch_index_);
    }
    bool in_shared_batch() const { return !own_batch_; }
    BatchCollisionRun& result() { return run_; }

    /// The run's state into the growth's (relax()'s save()).
    static void save(GrowthState& state, const BatchCollisionRun& run) {
        state.particles = run.particles;
        state.contacts = run.contacts;
        state.relax_steps_done = run.steps;
        state.relax_energy = run.energy;
        state.relax_graph_signature = run.relax_rule.graph_signature;
        state.relax_stable_since_step = run.relax_rule.stable_since_step;
    }

private:
    void at_check(const BatchCollisions& batch, std::uint32_t k) {
        if (control_.checkpoint &&
            seconds_since(last_checkpoint_) >= control_.relax_checkpoint_interval_s) {
            save(state_, batch.snapshot(k));
            control_.checkpoint(state_);
            last_checkpoint_ = Clock::now();
        }
        if (control_.on_relax_progress && seconds_since(last_progress_) >= 1.0) {
            state_.relax_steps_done = batch.state(k).step;
            control_.on_relax_progress(state_);
            last_progress_ = Clock::now();
        }
    }

    GrowthState& state_;
    const GrowthControl& control_;
    std::optional<BatchCollisions> own_batch_;
    BatchCollisions* batch_ = nullptr;
    std::uint32_t batch_index_ = 0;
    BatchCollisionRun run_;
    Clock::time_point last_checkpoint_ = Clock::now();
    Clock::time_point last_progress_ = Clock::now();
};

using RelaxRunAwaitable = RunAwaitable<RelaxIntegration, BatchCollisionRun>;

/// One collision of §6.2: gives false if asked to stop before it finished
/// (the state is then unchanged).
detail::Task<bool> collide_once(GrowthState& state, const GrowthControl& control,
                                SharedBatch* shared) {
    const auto start = Clock::now();
    const GrowthParameters& parameters = state.parameters;
    const PhysicsParameters& physics = parameters.physics;
    const auto index = static_cast<std::uint32_t>(state.collisions.size() + 1);

    ParticleState target = state.particles;
    centre(target);
    const double target_radius = largest_distance_from_origin(target);
    double target_mass = 0.0;
    for (const double m : target.mass_g) {
        target_mass += m;
    }
    const double miss_distance = 2.0 * (target_radius + 4.0 * physics.radius_cm);

    CollisionRecord record;
    record.index = index;
    double dt_divisor = 1.0;
    bool announce = true;
    for (std::uint32_t attempt = 0;; ++attempt) {
        constexpr std::uint32_t max_attempts = 100;
        if (attempt == max_attempts) {
            throw Error("collision " + std::to_string(index) + ": " + std::to_string(max_attempts) +
                        " attempts all ejected a monomer");
        }
        RandomStream rng = stream(state, index, attempt);
        const double radius =
            draw_radius(rng, parameters.distribution, physics.radius_cm, physics.lognormal_sigma);
        const double mass = sphere_mass_g(radius, physics.density_g_cm3);
        const double speed = maxwell_boltzmann_speed(rng, parameters.temperature_K, mass);
        record.attempts = attempt + 1;
        record.projectile_radius_cm = radius;
        record.speed_cm_s = speed;
        CollisionRun run;
        while (true) { // placements: a miss redraws direction and offset
            const Placement placement =
                place_projectile(rng, target, target_radius, radius, physics.radius_cm);
            record.offset_1_cm = placement.offset_1_cm;
            record.offset_2_cm = placement.offset_2_cm;
            Vec3 start_cm = placement.position_cm;
            double start_speed = speed;
            if (physics.approach_tolerance > 0.0) {
                const ShortApproach skip =
                    short_approach(target, physics, placement.position_cm, placement.direction,
                                   radius, mass, target_mass, speed, physics.approach_tolerance);
                start_cm += placement.direction * skip.advance_cm;
                start_speed = skip.speed_cm_s;
                record.approach_skipped_cm = skip.advance_cm;
                record.approach_skipped_s = skip.skipped_time_s;
            }
            // Straight-line time to cover the starting distance, four times
            // over, and at least 1e-4 s: a projectile still away by then is
            // treated as a miss.
            const double approach_limit =
                std::max(1e-4, 4.0 * norm(start_cm) / std::max(start_speed, 1e-300));
            ParticleState particles = target;
            const double target_share = -start_speed * mass / (target_mass + mass);
            for (std::size_t i = 0; i < particles.size(); ++i) {
                particles.set_velocity(i,
                                       particles.velocity(i) + placement.direction * target_share);
            }
            particles.add(start_cm,
                          placement.direction * (start_speed * target_mass / (target_mass + mass)),
                          {}, radius, physics.density_g_cm3);
            while (true) { // numerical failures: redo with dt halved
                run = co_await run_collision(index, particles, state.contacts, physics, speed,
                                             dt_divisor, miss_distance, approach_limit, control,
                                             announce, shared);
                announce = false;
                record.rigid_approach_steps += run.rigid_steps;
                if (run.end != RunEnd::failed) {
                    break;
                }
                record.retried_steps += run.steps;
                if (record.dt_retries == 3) {
                    throw NumericalError("numerical failure in collision " + std::to_string(index) +
                                         " (projectile radius " + format_exact(radius) +
                                         " cm, speed " + format_exact(speed) +
                                         " cm/s, target radii " +
                                         format_exact(target.radius_range().first) + " to " +
                                         format_exact(target.radius_range().second) +
                                         " cm) after 3 halvings of dt: " + run.failure);
                }
                ++record.dt_retries;
                dt_divisor *= 2.0;
                if (control.on_retry) {
                    control.on_retry(index, record.dt_retries, run.steps, run.failure);
                }
            }
            if (run.end == RunEnd::stopped) {
                co_return false;
            }
            if (run.end == RunEnd::missed) {
                ++record.misses;
                record.discarded_steps += run.steps;
                if (control.on_event) {
                    control.on_event(index, "attempt " + std::to_string(attempt + 1) +
                                                ": placement missed after " +
                                                std::to_string(run.steps) +
                                                " steps (the projectile receded or never "
                                                "arrived); new direction and offset");
                }
                // Placements that all miss (a step so long that the
                // projectile passes through the target) never end the loop by
                // themselves: a stop request is heard between them, and a
                // bounded count ends the collision with the reason.
                constexpr std::uint32_t max_misses = 100000;
                if (record.misses == max_misses) {
                    throw NumericalError(
                        "collision " + std::to_string(index) + ": " + std::to_string(max_misses) +
                        " placements missed (dt " + format_exact(run.dt_s) +
                        " s; the projectile may pass through the target in a step: is dt_factor " +
                        format_exact(physics.dt_factor) + " too large?)");
                }
                if (stop_requested(control)) {
                    co_return false;
                }
                continue;
            }
            break;
        }
        if (!is_connected(run.particles)) {
            ++record.ejections;
            record.discarded_steps += run.steps;
            if (control.on_event) {
                control.on_event(index, "attempt " + std::to_string(attempt + 1) +
                                            ": a monomer left the aggregate (a bounce or an "
                                            "ejection) after " +
                                            std::to_string(run.steps) + " steps; new draws");
            }
            continue; // redo with new draws
        }
        zero_centre_of_mass_velocity(run.particles);
        record.steps = run.steps;
        record.time_to_first_contact_s =
            run.rigid_time_s + static_cast<double>(run.first_contact_step) * run.dt_s;
        record.rigid_approach_s = run.rigid_time_s;
        record.contact_travel_cm = run.contact_travel_cm;
        record.energy_change_erg = run.energy_change_erg;
        record.energy_rise_erg = run.energy_rise_erg;
        record.energy_window_rise_erg = run.energy_window_rise_erg;
        state.particles = std::move(run.particles);
        state.contacts = std::move(run.contacts);
        break;
    }
    record.wall_s = seconds_since(start);
    state.collisions.push_back(record);
    co_return true;
}

/// One addition of §9: ballistic flight from an isotropic direction with an
/// offset uniform over the target's shadow, stopped at exact tangency.
void stick_once(GrowthState& state) {
    const auto start = Clock::now();
    const GrowthParameters& parameters = state.parameters;
    const PhysicsParameters& physics = parameters.physics;
    const auto index = static_cast<std::uint32_t>(state.collisions.size() + 1);
    ParticleState& target = state.particles;
    centre(target);
    const double target_radius = largest_distance_from_origin(target);
    RandomStream rng = stream(state, index, 0);
    const double radius =
        draw_radius(rng, parameters.distribution, physics.radius_cm, physics.lognormal_sigma);
    const Vec3 direction = isotropic_direction(rng);
    const auto [e1, e2] = perpendicular_basis(direction);
    // The square [−w, w]² covers the shadow of every monomer inflated by r_p.
    const double half_width = target_radius + radius + target.radius_range().second;
    const Vec3 upstream = direction * (-(target_radius + 2.0 * half_width));
    CollisionRecord record;
    record.index = index;
    record.attempts = 1;
    record.projectile_radius_cm = radius;
    while (true) {
        const double u1 = rng.uniform(-half_width, half_width);
        const double u2 = rng.uniform(-half_width, half_width);
        const Vec3 origin = upstream + u1 * e1 + u2 * e2;
        if (const std::optional<RayHit> hit = first_touch(origin, direction, target, radius)) {
            record.offset_1_cm = u1;
            record.offset_2_cm = u2;
            target.add(origin + direction * hit->t_cm, {}, {}, radius, physics.density_g_cm3);
            break;
        }
        ++record.misses;
    }
    record.wall_s = seconds_since(start);
    state.collisions.push_back(record);
}

/// Coefficients and time step of the final relaxation (§7): v_ref = 1 cm/s.
StiffnessAndStep relaxation_springs(const GrowthState& state) {
    const auto [r_min, r_max] = state.particles.radius_range();
    return stiffness_and_step(state.parameters.physics, r_min, r_max, 1.0);
}

/// The start of the final relaxation, on either engine: all linear and
/// angular velocities zeroed (the paper zeroes the angular momentum so that
/// contacts stop changing), and this start kept for retries.
void begin_relaxation(GrowthState& state) {
    if (state.relax_steps_done == 0 && state.relax_dt_retries == 0) {
        for (std::size_t i = 0; i < state.particles.size(); ++i) {
            state.particles.set_velocity(i, {});
            state.particles.set_spin(i, {});
        }
        state.relax_start_particles = state.particles;
        state.relax_start_contacts = state.contacts;
    }
}

/// The relaxation's springs, with its dt after the halvings so far in `dt`;
/// sets its step count and announces a fresh start.
StiffnessAndStep relaxation_attempt(GrowthState& state, const GrowthControl& control, double& dt) {
    const StiffnessAndStep springs = relaxation_springs(state);
    dt = springs.dt_s / std::ldexp(1.0, static_cast<int>(state.relax_dt_retries));
    state.relax_steps_total = steps_within_bound(
        "the final relaxation", state.parameters.physics.relax_time_s, dt, control.max_steps);
    if (state.relax_steps_done == 0 && control.on_event) {
        control.on_event(0, "dt " + format_exact(dt) +
                                " s: " + std::to_string(state.relax_steps_total) + " steps");
    }
    return springs;
}

/// A numerical failure of the relaxation after `steps` steps: named after 3
/// halvings of dt, else redone from its start with dt halved once more.
void retry_relaxation(GrowthState& state, const GrowthControl& control, std::uint64_t steps,
                      const std::string& failure) {
    if (state.relax_dt_retries == 3) {
        throw NumericalError("numerical failure in the final relaxation at step " +
                             std::to_string(steps) + " after 3 halvings of dt: " + failure);
    }
    ++state.relax_dt_retries;
    state.relax_retried_steps += steps;
    if (control.on_retry) {
        control.on_retry(0, state.relax_dt_retries, steps, failure);
    }
    state.relax_stable_since_step = 0;
    state.relax_graph_signature = 0;
    state.particles = state.relax_start_particles;
    state.contacts = state.relax_start_contacts;
    state.relax_steps_done = 0;
}

/// The final relaxation (§7), resumable from any saved step. A numerical
/// failure redoes it from its start with dt halved, at most 3 times, as for
/// collisions (§6.3).
GrowthStatus relax(GrowthState& state, const GrowthControl& control) {
    const PhysicsParameters& physics = state.parameters.physics;
    begin_relaxation(state);
    while (true) {
        double dt = 0.0;
        const StiffnessAndStep springs = relaxation_attempt(state, control, dt);
        const bool starting = state.relax_steps_done == 0;
        System system(state.particles, pair_coefficients(physics, springs), dt, control.force_loop,
                      state.contacts);
        if (starting) {
            system.prepare();
        } else {
            system.restore(state.particles, state.contacts, state.relax_steps_done);
        }
        FailureWatch watch(system, physics,
                           starting ? std::nullopt : std::optional(state.relax_energy));
        state.relax_energy = watch.energy();
        auto last_checkpoint = Clock::now();
        auto last_progress = Clock::now();
        const auto save = [&] {
            state.particles = system.particles();
            state.contacts = system.contacts();
            state.relax_steps_done = system.steps();
            state.relax_energy = watch.energy();
        };
        const auto [r_min, r_max] = state.particles.radius_range();
        const double energy_limit =
            physics.settle_energy_fraction * contact_binding_energy_erg(physics, r_min);
        const auto stable_steps = static_cast<std::uint64_t>(std::ceil(physics.stable_time_s / dt));
        std::string failure;
        bool settled_early = false;
        while (failure.empty() && !settled_early && system.steps() < state.relax_steps_total) {
            const auto start = Clock::now();
            const std::uint64_t block_end =
                std::min(state.relax_steps_total, system.steps() + FailureWatch::energy_window);
            while (failure.empty() && system.steps() < block_end) {
                system.step();
                failure = watch.check(system);
            }
            state.relax_wall_s += seconds_since(start);
            if (!failure.empty()) {
                break;
            }
            if (physics.settle_energy_fraction > 0.0) {
                // The early end rule (a fast-path knob), sampled at block ends.
                const std::uint64_t signature = contact_graph_signature(system.contacts());
                if (state.relax_stable_since_step == 0 ||
                    signature != state.relax_graph_signature) {
                    state.relax_graph_signature = signature;
                    state.relax_stable_since_step = system.steps();
                } else if (system.steps() - state.relax_stable_since_step >= stable_steps &&
                           internal_kinetic_energy_erg(system.particles()) < energy_limit) {
                    settled_early = true;
                    state.relax_steps_total = system.steps();
                    break;
                }
            }
            if (stop_requested(control)) {
                save();
                if (control.checkpoint) {
                    control.checkpoint(state);
                }
                return GrowthStatus::stopped;
            }
            if (control.checkpoint &&
                seconds_since(last_checkpoint) >= control.relax_checkpoint_interval_s) {
                save();
                control.checkpoint(state);
                last_checkpoint = Clock::now();
            }
            if (control.on_relax_progress && seconds_since(last_progress) >= 1.0) {
                state.relax_steps_done = system.steps();
                control.on_relax_progress(state);
                last_progress = Clock::now();
            }
        }
        if (failure.empty()) {
            failure = watch.check_energy(system);
            if (failure.empty() && !system.all_finite()) {
                failure = "a position, velocity or spin is not finite";
            }
        }
        if (failure.empty()) {
            save();
            return GrowthStatus::complete;
        }
        retry_relaxation(state, control, system.steps(), failure);
    }
}

/// The final relaxation: relax() on the CPU engine; on the batched engine the
/// same protocol (velocities zeroed at its start, dt halved from its start
/// after a numerical failure, at most 3 times; its early end rule, its
/// checkpoints and stops at the energy checks, every 1024 steps) with the
/// steps on the engine, alone or in flight with other growths.
detail::Task<GrowthStatus> relax_task(GrowthState& state, const GrowthControl& control,
                                      SharedBatch* shared) {
    const PhysicsParameters& physics = state.parameters.physics;
    if (physics.engine != Engine::batched) {
        co_return relax(state, control);
    }
    begin_relaxation(state);
    while (true) {
        double dt = 0.0;
        const StiffnessAndStep springs = relaxation_attempt(state, control, dt);
        const auto start = Clock::now();
        const std::uint64_t chunk = control.advance_steps == 0
                                        ? std::numeric_limits<std::uint64_t>::max()
                                        : control.advance_steps;
        // A named awaitable: a braced temporary holding a unique_ptr in the
        // co_await expression is destroyed twice by g++ 12.
        RelaxRunAwaitable relaxation{
            std::make_unique<RelaxIntegration>(state, control, pair_coefficients(physics, springs),
                                               dt, shared == nullptr ? nullptr : &shared->batch),
            shared, chunk};
        BatchCollisionRun run = co_await relaxation;
        state.relax_wall_s += seconds_since(start);
        if (run.end == RunEnd::stopped) {
            RelaxIntegration::save(state, run);
            if (control.checkpoint) {
                control.checkpoint(state);
            }
            co_return GrowthStatus::stopped;
        }
        if (run.end == RunEnd::settled) {
            RelaxIntegration::save(state, run);
            if (run.settled_early) {
                state.relax_steps_total = run.steps;
            }
            co_return GrowthStatus::complete;
        }
        // Failed: "step N: what" or "end: what" — the message names the step apart.
        const std::size_t colon = run.failure.find(": ");
        retry_relaxation(state, control, run.steps,
                         colon == std::string::npos ? run.failure : run.failure.substr(colon + 2));
    }
}

} // namespace

GrowthState restart_at_frame(const GrowthState& stored, std::uint32_t collision,
                             const GrowthParameters& parameters) {
    validate(parameters);
    require_current_model(parameters.physics);
    if (draw_identity(parameters) != draw_identity(stored.parameters) ||
        parameters.seed != stored.parameters.seed) {
        GrowthParameters a = stored.parameters;
        GrowthParameters b = parameters;
        a.physics = without_knobs(a.physics);
        b.physics = without_knobs(b.physics);
        std::string difference = parameter_difference(canonical_text(a), canonical_text(b));
        if (parameters.seed != stored.parameters.seed) {
            difference = "the seed: stored " + std::to_string(stored.parameters.seed) +
                         ", requested " + std::to_string(parameters.seed);
        } else if (difference.empty()) {
            difference = "the model switches";
        }
        throw InputError("from", "(the stored growth)",
                         "the same growth as the one stored, with other accuracy knobs at most "
                         "(the draws must be the same); it differs in " +
                             difference);
    }
    const auto frame =
        std::find_if(stored.trajectory.begin(), stored.trajectory.end(),
                     [&](const TrajectoryFrame& f) { return f.collision == collision; });
    if (frame == stored.trajectory.end() || !frame->state || collision > stored.collisions.size()) {
        std::string with_state;
        for (const TrajectoryFrame& f : stored.trajectory) {
            if (f.state) {
                with_state += (with_state.empty() ? "" : ", ") + std::to_string(f.collision);
            }
        }
        throw InputError("frame", std::to_string(collision),
                         with_state.empty()
                             ? std::string("a frame with its full state (none is stored: grow "
                                           "with --trajectory-state)")
                             : "a frame with its full state (collisions " + with_state + ")");
    }
    GrowthState state;
    state.parameters = parameters;
    state.phase = GrowthPhase::growing;
    state.particles = frame->state->particles;
    state.contacts = frame->state->contacts;
    state.collisions.assign(stored.collisions.begin(), stored.collisions.begin() + collision);
    for (const TrajectoryFrame& f : stored.trajectory) {
        if (f.collision <= collision) {
            state.trajectory.push_back(f);
        }
    }
    if (state.collisions_remaining() == 0) {
        throw InputError("frame", std::to_string(collision),
                         "a frame before the last collision (after it nothing is left to grow)");
    }
    return state;
}

GrowthState start_growth(const GrowthParameters& parameters) {
    validate(parameters);
    require_current_model(parameters.physics);
    GrowthState state;
    state.parameters = parameters;
    const PhysicsParameters& physics = parameters.physics;
    RandomStream rng = stream(state, 0, 0);
    const double first =
        draw_radius(rng, parameters.distribution, physics.radius_cm, physics.lognormal_sigma);
    if (parameters.method == GrowthMethod::sticking) {
        state.particles.add({}, {}, {}, first, physics.density_g_cm3);
        return state;
    }
    const double second =
        draw_radius(rng, parameters.distribution, physics.radius_cm, physics.lognormal_sigma);
    // §6.1: on the y axis, surfaces 2.02e-6 cm apart, at rest.
    state.particles.add({0.0, -(first + 1.01e-6), 0.0}, {}, {}, first, physics.density_g_cm3);
    state.particles.add({0.0, second + 1.01e-6, 0.0}, {}, {}, second, physics.density_g_cm3);
    return state;
}

namespace {

/// The growth from its state to its end (or to a stop): continue_growth()'s
/// body, a coroutine so that a GrowthBatch can hold it in flight.
detail::Task<GrowthStatus> grow_task(GrowthState& state, const GrowthControl& control,
                                     SharedBatch* shared) {
    if (control.checkpoint_every == 0) {
        throw InputError("checkpoint_every", "0", "[1, inf)");
    }
    require_current_model(state.parameters.physics);
    while (state.phase == GrowthPhase::growing && state.collisions_remaining() > 0) {
        if (control.stop_after_collisions &&
            state.collisions.size() >= *control.stop_after_collisions) {
            if (control.checkpoint) {
                control.checkpoint(state);
            }
            co_return GrowthStatus::stopped;
        }
        if (stop_requested(control)) {
            if (control.checkpoint) {
                control.checkpoint(state);
            }
            co_return GrowthStatus::stopped;
        }
        if (state.parameters.method == GrowthMethod::collision) {
            if (!co_await collide_once(state, control, shared)) {
                if (control.checkpoint) {
                    control.checkpoint(state);
                }
                co_return GrowthStatus::stopped;
            }
        } else {
            stick_once(state);
        }
        if (control.record_trajectory) {
            TrajectoryFrame frame;
            frame.collision = state.collisions.back().index;
            for (std::size_t i = 0; i < state.particles.size(); ++i) {
                const Vec3 p = state.particles.position(i);
                frame.positions_cm.insert(frame.positions_cm.end(), {p.x, p.y, p.z});
                frame.radii_cm.push_back(state.particles.radius_cm[i]);
            }
            if (control.record_trajectory_state) {
                frame.state = FrameState{state.particles, state.contacts};
            }
            state.trajectory.push_back(std::move(frame));
        }
        if (control.on_collision) {
            control.on_collision(state, state.collisions.back());
        }
        const bool last = state.collisions_remaining() == 0;
        if (control.checkpoint && !last &&
            state.collisions.size() % control.checkpoint_every == 0) {
            control.checkpoint(state);
        }
    }
    if (state.phase == GrowthPhase::growing) {
        centre(state.particles);
        state.phase = state.parameters.relax ? GrowthPhase::relaxing : GrowthPhase::complete;
        if (state.phase == GrowthPhase::relaxing && control.checkpoint) {
            control.checkpoint(state);
        }
    }
    if (state.phase == GrowthPhase::relaxing) {
        if (co_await relax_task(state, control, shared) == GrowthStatus::stopped) {
            co_return GrowthStatus::stopped;
        }
        centre(state.particles);
        state.phase = GrowthPhase::complete;
    }
    co_return GrowthStatus::complete;
}

} // namespace

GrowthStatus continue_growth(GrowthState& state, const GrowthControl& control) {
    detail::Task<GrowthStatus> task = grow_task(state, control, nullptr);
    task.start(); // alone, every run is awaited to its end at once
    return task.take();
}

struct GrowthBatch::Impl {
    SharedBatch shared;
    std::uint64_t advance_steps;
    std::vector<detail::Task<GrowthStatus>> tasks;
    Impl(BatchBackend backend, std::uint64_t steps)
        : shared(backend)
        , advance_steps(steps) {}
};

GrowthBatch::GrowthBatch(BatchBackend backend, std::uint64_t advance_steps)
    : impl_(std::make_unique<Impl>(backend, advance_steps)) {
    if (advance_steps == 0) {
        throw InputError("advance_steps of a growth batch", "0", "[1, 2^64)");
    }
}

GrowthBatch::~GrowthBatch() = default;

void GrowthBatch::set_threads(int threads) {
    impl_->shared.batch.set_threads(threads);
}

void GrowthBatch::add(GrowthState& state, const GrowthControl& control) {
    if (state.parameters.physics.engine != Engine::batched) {
        throw InputError("engine of a batched growth",
                         std::string(to_string(state.parameters.physics.engine)), "batched");
    }
    impl_->tasks.push_back(grow_task(state, control, &impl_->shared));
}

std::vector<GrowthBatch::Outcome> GrowthBatch::run() {
    SharedBatch& shared = impl_->shared;
    std::vector<detail::Task<GrowthStatus>>& tasks = impl_->tasks;
    most_in_flight_ = 0;
    std::vector<Outcome> outcomes;
    std::vector<bool> reported;
    std::size_t started = 0;
    // Reports every growth that has ended since the last call (on_finished
    // may add growths: they start at the next round).
    const auto report = [&] {
        for (std::size_t k = 0; k < started; ++k) {
            if (reported[k] || !tasks[k].done()) {
                continue;
            }
            reported[k] = true;
            try {
                outcomes[k].status = tasks[k].take();
            } catch (...) {
                outcomes[k].error = std::current_exception();
            }
            if (on_finished) {
                on_finished(k, outcomes[k]);
            }
        }
    };
    while (started < tasks.size() || !shared.pending.empty()) {
        if (between_rounds) {
            between_rounds();
        }
        while (started < tasks.size()) {
            outcomes.emplace_back();
            reported.push_back(false);
            tasks[started++].start(); // to its first collision's run (or its end)
        }
        report();
        if (shared.pending.empty()) {
            continue;
        }
        most_in_flight_ = std::max(most_in_flight_, shared.batch.running());
        shared.batch.advance(impl_->advance_steps);
        std::vector<std::coroutine_handle<>> ready;
        std::vector<PendingRun> waiting;
        for (const PendingRun& p : shared.pending) {
            if (p.integration->advance(0)) {
                ready.push_back(p.waiting);
            } else {
                waiting.push_back(p);
            }
        }
        // The ended runs leave the batch (their results were taken above).
        std::vector<bool> keep(shared.batch.size(), false);
        for (const PendingRun& p : waiting) {
            keep[p.integration->batch_index()] = true;
        }
        const auto map = shared.batch.keep_only(keep);
        for (const PendingRun& p : waiting) {
            p.integration->renumber(map);
        }
        shared.pending = std::move(waiting);
        for (const std::coroutine_handle<> growth : ready) {
            growth.resume(); // to its next run, or its end
        }
        report();
    }
    tasks.clear();
    return outcomes;
}

} // namespace dustgrow
