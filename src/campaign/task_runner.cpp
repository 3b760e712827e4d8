// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/campaign/task_runner.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/growth/growth.hpp"

#include <chrono>

namespace dustgrow::campaign {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

MonomerSet monomers_of(const ParticleState& p) {
    MonomerSet set;
    for (std::size_t i = 0; i < p.size(); ++i) {
        set.centres_cm.push_back(p.position(i));
        set.radii_cm.push_back(p.radius_cm[i]);
    }
    return set;
}

TaskResult result_of(const Task& task, const GrowthState& state) {
    TaskResult r;
    r.task_id = task.id;
    r.collisions = static_cast<std::uint32_t>(state.collisions.size());
    for (const CollisionRecord& c : state.collisions) {
        r.misses += c.misses;
        r.ejections += c.ejections;
        r.dt_retries += c.dt_retries;
        r.steps += c.steps;
        r.retried_steps += c.retried_steps;
        r.discarded_steps += c.discarded_steps;
        r.rigid_approach_steps += c.rigid_approach_steps;
        r.growth_wall_s += c.wall_s;
    }
    r.retried_steps += state.relax_retried_steps;
    r.dt_retries += state.relax_dt_retries;
    r.steps += state.relax_steps_done;
    r.growth_wall_s += state.relax_wall_s;
    return r;
}

} // namespace

TaskRun run_task(const Task& task, const std::string& checkpoint_image, std::uint32_t resumes,
                 const TaskRunControl& control) {
    TaskRun run;
    GrowthState state;
    bool resumed = false;
    if (!checkpoint_image.empty()) {
        try {
            state =
                read_growth_image(checkpoint_image, "checkpoint of task " + task_id_text(task.id));
            if (canonical_text(state.parameters) != canonical_text(task.growth) ||
                state.parameters.seed != task.growth.seed) {
                run.checkpoint_note = "the checkpoint belongs to other parameters; starting afresh";
            } else {
                resumed = true;
            }
        } catch (const Error& e) {
            run.checkpoint_note =
                std::string("unreadable checkpoint (") + e.what() + "); starting afresh";
        }
    }
    if (!resumed) {
        state = start_growth(task.growth);
    }

    RunProvenance provenance;
    provenance.threads = control.threads;
    auto last_checkpoint = Clock::now();
    GrowthControl g;
    g.force_loop.threads = control.threads;
    g.checkpoint_every = 1;
    g.relax_checkpoint_interval_s = std::max(control.checkpoint_interval_s, 1.0);
    g.stop_requested = control.stop_requested;
    g.poll = control.poll;
    std::string stop_image;
    g.checkpoint = [&](const GrowthState& s) {
        const bool stopping = control.stop_requested != nullptr && control.stop_requested->load();
        if (stopping) {
            stop_image = growth_file_image(s, provenance);
            return;
        }
        if (control.checkpoint && seconds_since(last_checkpoint) >= control.checkpoint_interval_s) {
            control.checkpoint(growth_file_image(s, provenance),
                               static_cast<std::uint32_t>(s.collisions.size()));
            last_checkpoint = Clock::now();
        }
    };
    g.on_collision = [&](const GrowthState& s, const CollisionRecord&) {
        if (control.progress) {
            control.progress(static_cast<std::uint32_t>(s.collisions.size()), s.collisions_total(),
                             "growing");
        }
    };
    g.on_relax_progress = [&](const GrowthState& s) {
        if (control.progress) {
            control.progress(static_cast<std::uint32_t>(s.collisions.size()), s.collisions_total(),
                             "relaxing");
        }
    };
    g.record_trajectory = control.record_trajectory;

    GrowthStatus status;
    try {
        status = continue_growth(state, g);
    } catch (const Error& e) {
        // A numerical failure after its dt retries, or another failure of this
        // task alone (all attempts ejected, say): recorded, not retried.
        run.outcome = TaskOutcome::finished;
        run.result = result_of(task, state);
        run.result.failed = true;
        run.result.failure_reason = e.what();
        run.result.resumes = resumes;
        return run;
    }
    if (status == GrowthStatus::stopped) {
        run.outcome = TaskOutcome::stopped;
        run.checkpoint_image =
            stop_image.empty() ? growth_file_image(state, provenance) : std::move(stop_image);
        return run;
    }

    run.result = result_of(task, state);
    run.result.resumes = resumes;
    const ParticleState& p = state.particles;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3 x = p.position(i);
        run.result.positions_cm.insert(run.result.positions_cm.end(), {x.x, x.y, x.z});
        run.result.radii_cm.push_back(p.radius_cm[i]);
    }
    for (const TrajectoryFrame& frame : state.trajectory) {
        run.result.trajectory.push_back({frame.collision, frame.positions_cm, frame.radii_cm});
    }
    const auto measuring = Clock::now();
    if (control.progress) {
        control.progress(static_cast<std::uint32_t>(state.collisions.size()),
                         state.collisions_total(), "measuring");
    }
    const MonomerSet set = monomers_of(p);
    // Metrics honour stop requests too: a stop while measuring checkpoints the
    // grown aggregate (complete), and the resumed task measures it again.
    const StopToken stop([&control] {
        if (control.poll) {
            control.poll();
        }
        return control.stop_requested != nullptr && control.stop_requested->load();
    });
    for (const Metric metric : task.metrics) {
        MetricResult m;
        try {
            m = compute_metric(metric, set, task.metric_options, stop);
        } catch (const Stopped&) {
            run.outcome = TaskOutcome::stopped;
            run.result = TaskResult{};
            run.checkpoint_image = growth_file_image(state, provenance);
            return run;
        } catch (const Error& e) {
            m = MetricResult::undefined(e.what());
        }
        MetricValue v;
        v.metric = metric;
        v.value = m.value;
        v.reason = m.reason;
        v.radius_cm = m.radius_cm;
        run.result.metrics.push_back(std::move(v));
    }
    run.result.metrics_wall_s = seconds_since(measuring);
    return run;
}

} // namespace dustgrow::campaign
