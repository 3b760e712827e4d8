// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// What the campaign's ranks share (internal to src/campaign): the message
// tags, the clock, the log, the stop flag and the control every task run
// gets; and the three roles, one file each: master.cpp (rank 0: the lease,
// the ledger, the archive, the live status, the schedule), reducer_rank.cpp
// and worker_rank.cpp. runner.cpp hands each rank its role.

#include "dustgrow/campaign/comm.hpp"
#include "dustgrow/campaign/manifest.hpp"
#include "dustgrow/campaign/runner.hpp"
#include "dustgrow/campaign/task.hpp"
#include "dustgrow/campaign/task_runner.hpp"
#include "dustgrow/campaign/worker_plan.hpp"

#include <atomic>
#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace dustgrow::campaign::roles {

using Clock = std::chrono::steady_clock;

enum Tag : int {
    tag_ready = 1,       // worker → master: a slot is idle (u8 the worker's stop flag, u32 slot)
    tag_task = 2,        // master → worker: u64 id, u32 resumes, str checkpoint image, u32 slot
    tag_exit = 3,        // master → worker or reducer: no more work (for any of its slots)
    tag_stop = 4,        // master → worker: stop the current task now
    tag_progress = 5,    // worker → master: u64 id, u32 done, u32 total, str phase
    tag_checkpoint = 6,  // worker → master: u64 id, u32 done, str image
    tag_result = 7,      // worker → master: TaskResult
    tag_stopped = 8,     // worker → master: u64 id, str image
    tag_note = 9,        // worker → master: str log line
    tag_reduce_add = 10, // master → reducer: TaskMetrics
    tag_reduce_request = 11, // master → reducer: send the summary
    tag_reduce_summary = 12, // reducer → master: Summary
};

inline double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

/// One line on stderr, "[date time] text" (printf format).
[[gnu::format(printf, 1, 2)]] void log_line(const char* format, ...);

/// This machine's name.
std::string host_name();

/// The whole file, or empty when it cannot be read.
std::string read_file(const std::string& path);

/// What an archive must have been made with to be extended by this
/// manifest: physics and metric settings, and the campaign seed.
std::string campaign_identity_text(const Manifest& m);

/// The deadline and signals: one flag that every role checks.
class StopWatch {
public:
    StopWatch(const CampaignRunOptions& options)
        : signal_(options.stop_signal) {
        if (options.stop_after_s) {
            deadline_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(*options.stop_after_s));
        }
    }
    /// Updates and returns the flag.
    bool check() {
        if (!flag_.load() && ((signal_ != nullptr && signal_->load()) ||
                              (deadline_ && Clock::now() >= *deadline_))) {
            flag_.store(true);
        }
        return flag_.load();
    }
    void set() { flag_.store(true); }
    const std::atomic<bool>* flag() const { return &flag_; }

private:
    const std::atomic<bool>* signal_;
    std::optional<Clock::time_point> deadline_;
    std::atomic<bool> flag_{false};
};

/// What every task run gets: threads, the batched engine's back end,
/// trajectory, checkpoint interval, the stop flag, and a poll that (at most
/// every 50 ms) checks signals and the deadline and then does `also`.
TaskRunControl task_control(const CampaignRunOptions& options, BatchBackend backend,
                            bool trajectory, StopWatch& stop, std::function<void()> also = {});

/// The reducer rank (rank 1 of ≥ 3). Returns whether the campaign stopped
/// (rather than completed).
bool reducer_loop(Comm& comm);

/// A worker rank, holding `plan.slots` tasks at once (worker_plan.hpp).
/// Returns whether the campaign stopped (rather than completed).
bool worker_loop(Comm& comm, const std::vector<Task>& tasks, const Manifest& manifest,
                 const CampaignRunOptions& options, StopWatch& stop, const WorkerPlan& plan);

/// Rank 0: plans the workers from every rank's `offers` (by rank), checks
/// the archive and takes the lease, tells the other ranks whether the run
/// goes ahead and their plans (a broadcast every rank takes part in), and
/// runs the campaign.
CampaignRunResult master_rank(const Manifest& manifest, const CampaignRunOptions& options,
                              Comm& comm, const std::vector<Task>& tasks, StopWatch& stop,
                              const std::vector<std::string>& offers);

/// The most monomers of any task (the default tasks in flight on a GPU).
std::uint32_t largest_task(const std::vector<Task>& tasks);

/// Makes the thread's GPU the plan's (cuda back end) and says so on stderr.
void take_device(const WorkerPlan& plan, int rank);

} // namespace dustgrow::campaign::roles
