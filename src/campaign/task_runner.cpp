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

struct TaskExecution::Impl {
    const Task& task;
    std::uint32_t resumes;
    TaskRunControl control;
    TaskRun run;
    GrowthState state;
    RunProvenance provenance;
    Clock::time_point last_checkpoint = Clock::now();
    GrowthControl g;
    std::string stop_image;

    Impl(const Task& t, std::uint32_t r, TaskRunControl c)
        : task(t)
        , resumes(r)
        , control(std::move(c)) {}
};

TaskExecution::TaskExecution(const Task& task, const std::string& checkpoint_image,
                             std::uint32_t resumes, TaskRunControl control)
    : impl_(std::make_unique<Impl>(task, resumes, std::move(control))) {
    Impl& m = *impl_;
    bool resumed = false;
    if (!checkpoint_image.empty()) {
        try {
            m.state =
                read_growth_image(checkpoint_image, "checkpoint of task " + task_id_text(task.id));
            if (canonical_text(m.state.parameters) != canonical_text(task.growth) ||
                m.state.parameters.seed != task.growth.seed) {
                m.run.checkpoint_note =
                    "the checkpoint belongs to other parameters; starting afresh";
            } else {
                resumed = true;
            }
        } catch (const Error& e) {
            m.run.checkpoint_note =
                std::string("unreadable checkpoint (") + e.what() + "); starting afresh";
        }
    }
    if (!resumed) {
        m.state = start_growth(task.growth);
    }
    const TaskRunControl& c = m.control;
    m.provenance.threads = c.threads;
    GrowthControl& g = m.g;
    g.force_loop.threads = c.threads;
    g.checkpoint_every = 1;
    g.relax_checkpoint_interval_s = std::max(c.checkpoint_interval_s, 1.0);
    g.stop_requested = c.stop_requested;
    g.poll = c.poll;
    g.batch_backend = c.batch_backend;
    g.checkpoint = [&m](const GrowthState& s) {
        const bool stopping =
            m.control.stop_requested != nullptr && m.control.stop_requested->load();
        if (stopping) {
            m.stop_image = growth_file_image(s, m.provenance);
            return;
        }
        if (m.control.checkpoint &&
            seconds_since(m.last_checkpoint) >= m.control.checkpoint_interval_s) {
            m.control.checkpoint(growth_file_image(s, m.provenance),
                                 static_cast<std::uint32_t>(s.collisions.size()));
            m.last_checkpoint = Clock::now();
        }
    };
    g.on_collision = [&m](const GrowthState& s, const CollisionRecord&) {
        if (m.control.progress) {
            m.control.progress(static_cast<std::uint32_t>(s.collisions.size()),
                               s.collisions_total(), "growing");
        }
    };
    g.on_relax_progress = [&m](const GrowthState& s) {
        if (m.control.progress) {
            m.control.progress(static_cast<std::uint32_t>(s.collisions.size()),
                               s.collisions_total(), "relaxing");
        }
    };
    g.record_trajectory = c.record_trajectory;
}

TaskExecution::~TaskExecution() = default;

GrowthState& TaskExecution::state() {
    return impl_->state;
}

const GrowthControl& TaskExecution::growth_control() const {
    return impl_->g;
}

TaskRun TaskExecution::finish(GrowthStatus status, std::exception_ptr error) {
    Impl& m = *impl_;
    const Task& task = m.task;
    const TaskRunControl& control = m.control;
    GrowthState& state = m.state;
    TaskRun run = std::move(m.run);
    if (error) {
        try {
            std::rethrow_exception(error);
        } catch (const Error& e) {
            // A numerical failure after its dt retries, or another failure of
            // this task alone (all attempts ejected, say): recorded, not retried.
            run.outcome = TaskOutcome::finished;
            run.result = result_of(task, state);
            run.result.failed = true;
            run.result.failure_reason = e.what();
            run.result.resumes = m.resumes;
            return run;
        }
    }
    if (status == GrowthStatus::stopped) {
        run.outcome = TaskOutcome::stopped;
        run.checkpoint_image =
            m.stop_image.empty() ? growth_file_image(state, m.provenance) : std::move(m.stop_image);
        return run;
    }

    run.result = result_of(task, state);
    run.result.resumes = m.resumes;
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
        MetricResult metric_result;
        try {
            metric_result = compute_metric(metric, set, task.metric_options, stop);
        } catch (const Stopped&) {
            run.outcome = TaskOutcome::stopped;
            run.result = TaskResult{};
            run.checkpoint_image = growth_file_image(state, m.provenance);
            return run;
        } catch (const Error& e) {
            metric_result = MetricResult::undefined(e.what());
        }
        MetricValue v;
        v.metric = metric;
        v.value = metric_result.value;
        v.reason = metric_result.reason;
        v.radius_cm = metric_result.radius_cm;
        run.result.metrics.push_back(std::move(v));
    }
    run.result.metrics_wall_s = seconds_since(measuring);
    return run;
}

TaskRun run_task(const Task& task, const std::string& checkpoint_image, std::uint32_t resumes,
                 const TaskRunControl& control) {
    TaskExecution execution(task, checkpoint_image, resumes, control);
    GrowthStatus status = GrowthStatus::stopped;
    std::exception_ptr error;
    try {
        status = continue_growth(execution.state(), execution.growth_control());
    } catch (const Error&) {
        error = std::current_exception();
    }
    return execution.finish(status, error);
}

} // namespace dustgrow::campaign
