// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// What a worker does with one task: grow the aggregate (from a checkpoint
/// when there is one), measure it, and report checkpoints on the way.

#include "dustgrow/campaign/task.hpp"
#include "dustgrow/growth/batch_backend.hpp"

#include <atomic>
#include <exception>
#include <functional>
#include <memory>
#include <string>

namespace dustgrow {
struct GrowthState;
struct GrowthControl;
enum class GrowthStatus;
} // namespace dustgrow

namespace dustgrow::campaign {

struct TaskRunControl {
    int threads = 1;
    bool record_trajectory = false; ///< keep the aggregate after every collision
    /// A checkpoint goes out after a collision (or during the relaxation)
    /// once this much wall time has passed since the last one; 0: after
    /// every collision.
    double checkpoint_interval_s = 10.0;
    const std::atomic<bool>* stop_requested = nullptr;
    /// Where a batched-engine growth's kernels run (the same bits either way).
    BatchBackend batch_backend = BatchBackend::host;
    /// Called often (every 1024 steps); may set the stop flag.
    std::function<void()> poll;
    /// A checkpoint as an aggregate-file image, with the collisions done.
    std::function<void(const std::string& image, std::uint32_t collisions_done)> checkpoint;
    /// After each collision and during the relaxation (about once a second).
    std::function<void(std::uint32_t collisions_done, std::uint32_t collisions_total,
                       const char* phase)>
        progress;
};

enum class TaskOutcome { finished, stopped };

struct TaskRun {
    TaskOutcome outcome = TaskOutcome::finished;
    TaskResult result;            ///< when finished (possibly failed)
    std::string checkpoint_image; ///< when stopped: where to continue
    std::string checkpoint_note;  ///< why a given checkpoint was not used (empty: used or none)
};

/// run_task() in two halves, for an engine that holds many tasks' growths in
/// flight at once (GrowthBatch): the growth's state and control (from the
/// checkpoint when it is this task's), then the run from how the growth
/// ended (the metrics measured here).
class TaskExecution {
public:
    TaskExecution(const Task& task, const std::string& checkpoint_image, std::uint32_t resumes,
                  TaskRunControl control);
    ~TaskExecution();
    TaskExecution(const TaskExecution&) = delete;
    TaskExecution& operator=(const TaskExecution&) = delete;

    GrowthState& state();
    const GrowthControl& growth_control() const;
    /// The growth ended with `status`, or threw `error` (a dustgrow Error
    /// fails the task; anything else is rethrown).
    TaskRun finish(GrowthStatus status, std::exception_ptr error);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// Runs the task to completion, or until the stop flag is set. A
/// numerical failure is a finished, failed result with its reason.
/// `checkpoint_image` (may be empty) is used only if it belongs to this
/// task (same parameters and seed); otherwise the task starts afresh and
/// `checkpoint_note` says why.
TaskRun run_task(const Task& task, const std::string& checkpoint_image, std::uint32_t resumes,
                 const TaskRunControl& control);

} // namespace dustgrow::campaign
