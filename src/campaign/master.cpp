// SPDX-License-Identifier: GPL-3.0-or-later
// The master rank (campaign.md §3–§5): the lease, the ledger and the archive,
// the schedule of tasks over the workers, checkpoints, the live status and
// the progress line; with one rank it also runs the tasks itself.
#include "lease.hpp"
#include "roles.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/archive/campaign_archive.hpp"
#include "dustgrow/campaign/ledger.hpp"
#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/campaign/task_runner.hpp"
#include "dustgrow/core/json.hpp"
#include "dustgrow/core/text.hpp"
#include "dustgrow/core/time.hpp"
#include "dustgrow/growth/growth.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <thread>
#include <unistd.h>

namespace dustgrow::campaign::roles {

namespace {

/// A place that holds one task at a time: slot `slot` of worker rank `rank`.
struct SlotKey {
    int rank = 0;
    std::uint32_t slot = 0;
    auto operator<=>(const SlotKey&) const = default;
};

struct WorkerView {
    bool busy = false;
    bool drained = false; ///< asked for a task when none was left
    std::uint64_t task = 0;
    std::uint32_t collisions_done = 0;
    std::uint32_t collisions_total = 0;
    std::string phase;
    double started_unix = 0.0;
    double heartbeat_unix = 0.0;
};

struct RankView {
    std::uint32_t slots = 1;
    std::uint32_t drained = 0;
    bool exited = false;
};

/// A result of the first rule for crashes, which counted every job death
/// before a task's first checkpoint as its worker's crash and failed innocent
/// tasks after repeated master kills: such tasks are run again.
bool failed_by_the_old_crash_rule(const LedgerState& state, std::uint64_t id) {
    const auto found = state.results.find(id);
    return found != state.results.end() && found->second.result.failed &&
           found->second.result.failure_reason.rfind("its worker crashed ", 0) == 0;
}

class Master {
public:
    Master(const Manifest& manifest, const CampaignRunOptions& options, Comm& comm,
           const std::vector<Task>& tasks, StopWatch& stop, std::vector<WorkerPlan> plans)
        : manifest_(manifest)
        , options_(options)
        , comm_(comm)
        , tasks_(tasks)
        , stop_(stop)
        , plans_(std::move(plans))
        , paths_(CampaignPaths::of(options.archive.empty() ? manifest.archive : options.archive))
        , lease_(paths_.lock, paths_.archive) {
        for (const Task& t : tasks_) {
            by_id_[t.id] = &t;
        }
    }

    /// Checks the archive and ledger, takes the lock, rebuilds the archive.
    /// Returns an error message (nothing touched) or empty.
    std::string prepare();
    CampaignRunResult run();

private:
    bool single() const { return comm_.size() == 1; }
    bool separate_reducer() const { return comm_.size() >= 3; }
    int first_worker() const { return comm_.size() >= 3 ? 2 : 1; }

    /// Renews the lease; stops the run if another run took it.
    void renew_lock();

    std::optional<const Task*> next_task();
    std::string checkpoint_path(std::uint64_t id) const {
        return paths_.checkpoints + "/" + task_id_text(id) + ".h5";
    }
    std::uint32_t resumes_of(std::uint64_t id) const;
    void started(const Task& task, SlotKey key);
    void checkpoint(std::uint64_t id, const std::string& image, std::uint32_t collisions);
    void finished(TaskResult result);
    void stopped(std::uint64_t id, const std::string& image);
    void reducer_add(const TaskRecord& record);
    Summary reducer_summary();
    void maintain(bool force);
    void write_archive();
    void write_live(const char* state);
    void show_progress(bool final_line);
    void run_inline();
    /// run_inline() with the plan's tasks at once, their growths on one
    /// batched engine (GrowthBatch); they show as slots 0..K-1 of rank 0.
    void run_inline_batched();
    /// The view of the slot running task `id`, if one is.
    WorkerView* view_of(std::uint64_t id);
    /// The control of a task run in this process on slot `slot`: its
    /// checkpoints to the checkpoint folder, its progress into the slot's
    /// view, the live status, the lock and the archive kept up meanwhile.
    TaskRunControl inline_control(const Task& task, std::uint32_t slot, BatchBackend backend);
    /// A task run in this process ended: its note logged, its result or its
    /// checkpoint kept.
    void inline_ended(std::uint64_t id, TaskRun& run);
    void run_distributed();

    const Manifest& manifest_;
    const CampaignRunOptions& options_;
    Comm& comm_;
    const std::vector<Task>& tasks_;
    StopWatch& stop_;
    std::vector<WorkerPlan> plans_; ///< by rank
    CampaignPaths paths_;
    std::map<std::uint64_t, const Task*> by_id_;
    std::optional<Ledger> ledger_;
    Lease lease_;
    std::deque<const Task*> pending_;
    std::map<SlotKey, WorkerView> workers_;
    std::map<int, RankView> ranks_;            ///< the worker ranks (distributed)
    std::map<std::uint64_t, SlotKey> running_; ///< where each task in flight runs
    Reducer local_reducer_;
    std::uint64_t run_now_ = 0;
    std::uint64_t failed_now_ = 0;
    bool archive_dirty_ = true;
    Clock::time_point started_ = Clock::now();
    Clock::time_point last_archive_ = Clock::now() - std::chrono::hours(1);
    Clock::time_point last_live_ = Clock::now() - std::chrono::hours(1);
    Clock::time_point last_lock_ = Clock::now();
    Clock::time_point last_progress_ = Clock::now() - std::chrono::hours(1);
    double started_unix_ = unix_now();
    std::vector<std::string> failures_;
    bool abandoned_ = false; ///< workers left behind after the grace period
};

void Master::renew_lock() {
    if (!lease_.held()) {
        return;
    }
    if (!lease_.renew()) {
        stop_.set();
        return;
    }
    last_lock_ = Clock::now();
}

std::string Master::prepare() {
    const std::string physics = campaign_identity_text(manifest_);
    std::string detail;
    const ArchiveKind kind = inspect_campaign_archive(paths_.archive, &detail);
    const bool have_ledger = std::filesystem::exists(paths_.ledger);
    if (kind == ArchiveKind::foreign) {
        return paths_.archive + " is not a dustgrow campaign archive (" + detail +
               "); it is left untouched: give another --archive";
    }
    if (kind == ArchiveKind::unreadable && !have_ledger) {
        return "cannot read " + paths_.archive + " (" + detail + ") and there is no ledger (" +
               paths_.ledger +
               ") to rebuild it from; it is left untouched: move it away or give "
               "another --archive";
    }
    if (kind == ArchiveKind::campaign) {
        const CampaignArchive stored = read_campaign_archive(paths_.archive);
        const std::string difference = parameter_difference(stored.header.physics_text, physics);
        if (!difference.empty()) {
            return paths_.archive + " holds a campaign with other physics or metric settings (" +
                   difference +
                   "); nothing was run and the archive is untouched: restore the "
                   "manifest or give another --archive";
        }
        if (stored.header.campaign_name != manifest_.name) {
            return paths_.archive + " holds the campaign '" + stored.header.campaign_name +
                   "', the manifest names '" + manifest_.name +
                   "'; nothing was run and the archive is untouched: give the manifest its "
                   "name back, or another --archive";
        }
        if (!have_ledger) {
            return paths_.archive + " has no ledger (" + paths_.ledger +
                   " is missing), so it cannot be extended safely; it is left untouched: "
                   "give another --archive (status and summary still read it)";
        }
    }
    if (have_ledger) {
        const LedgerState stored = Ledger::read(paths_.ledger);
        const std::string difference = parameter_difference(stored.physics_text, physics);
        if (!stored.physics_text.empty() && !difference.empty()) {
            return paths_.ledger + " records a campaign with other physics or metric settings (" +
                   difference +
                   "); nothing was run: restore the manifest or give another "
                   "--archive";
        }
        if (!stored.campaign_name.empty() && stored.campaign_name != manifest_.name) {
            return paths_.ledger + " records the campaign '" + stored.campaign_name +
                   "', the manifest names '" + manifest_.name +
                   "'; nothing was run: give the manifest its name back, or another --archive";
        }
    }
    if (std::string refused = lease_.acquire(); !refused.empty()) {
        return refused;
    }
    ledger_.emplace(Ledger::open(paths_.ledger, physics, manifest_.name));
    if (ledger_->state().repaired_bytes > 0) {
        log_line("%s: cut a torn last record (%llu bytes) left by a crash", paths_.ledger.c_str(),
                 static_cast<unsigned long long>(ledger_->state().repaired_bytes));
    }
    if (kind == ArchiveKind::unreadable) {
        log_line("%s was unreadable (%s); rebuilding it from the ledger", paths_.archive.c_str(),
                 detail.c_str());
    }
    ledger_->record_run(manifest_.text, manifest_.source, comm_.size());
    std::filesystem::create_directories(paths_.checkpoints);

    // Tasks in flight whenever the job died, without checkpoint progress,
    // more often than `retries` are failed now: a task that ends the job every
    // time cannot loop for ever. (A master cannot tell a task that kills the
    // job from a job killed from outside, so only stalls count, never
    // interruptions after progress.)
    for (const Task& t : tasks_) {
        if (!failed_by_the_old_crash_rule(ledger_->state(), t.id) &&
            ledger_->state().results.count(t.id) > 0) {
            continue;
        }
        const auto stalls = ledger_->state().stalls.find(t.id);
        if (stalls != ledger_->state().stalls.end() && stalls->second > manifest_.retries) {
            TaskResult r;
            r.task_id = t.id;
            r.failed = true;
            r.stalls = stalls->second;
            r.failure_reason = "the campaign's job died " + std::to_string(stalls->second) +
                               " times while this task ran, each time before its first "
                               "checkpoint (retries = " +
                               std::to_string(manifest_.retries) + "): it may be what ends the job";
            ledger_->record_finished({t.coordinates, t.growth.seed, canonical_text(t), r});
        }
    }
    std::vector<const Task*> pending;
    for (const Task& t : tasks_) {
        if (ledger_->state().results.count(t.id) == 0 ||
            failed_by_the_old_crash_rule(ledger_->state(), t.id)) {
            pending.push_back(&t);
        }
    }
    std::stable_sort(pending.begin(), pending.end(), [](const Task* a, const Task* b) {
        if (a->expected_cost != b->expected_cost) {
            return a->expected_cost > b->expected_cost;
        }
        return a->id < b->id;
    });
    pending_.assign(pending.begin(), pending.end());
    log_line("campaign %s: %zu tasks, %zu done before, %zu to run; archive %s, %d rank(s)",
             manifest_.name.c_str(), tasks_.size(), tasks_.size() - pending_.size(),
             pending_.size(), paths_.archive.c_str(), comm_.size());
    return {};
}

std::optional<const Task*> Master::next_task() {
    if (pending_.empty()) {
        return std::nullopt;
    }
    const Task* t = pending_.front();
    pending_.pop_front();
    return t;
}

std::uint32_t Master::resumes_of(std::uint64_t id) const {
    if (!std::filesystem::exists(checkpoint_path(id))) {
        return 0;
    }
    const auto starts = ledger_->state().starts.find(id);
    return starts == ledger_->state().starts.end() ? 0 : starts->second;
}

WorkerView* Master::view_of(std::uint64_t id) {
    const auto found = running_.find(id);
    return found == running_.end() ? nullptr : &workers_[found->second];
}

void Master::started(const Task& task, SlotKey key) {
    ledger_->record_started(task.id, key.rank);
    running_[task.id] = key;
    WorkerView& w = workers_[key];
    w.busy = true;
    w.task = task.id;
    w.collisions_done = 0;
    w.collisions_total = 0;
    w.phase = "starting";
    w.started_unix = w.heartbeat_unix = unix_now();
}

void Master::checkpoint(std::uint64_t id, const std::string& image, std::uint32_t collisions) {
    write_file_atomically(checkpoint_path(id), image);
    ledger_->record_progress(id, collisions); // progress: a later job death costs no retry
}

void Master::finished(TaskResult result) {
    const Task& task = *by_id_.at(result.task_id);
    const auto stalls = ledger_->state().stalls.find(task.id);
    result.stalls = stalls == ledger_->state().stalls.end() ? 0 : stalls->second;
    const TaskRecord record{task.coordinates, task.growth.seed, canonical_text(task), result};
    ledger_->record_finished(record); // durable from here on
    std::remove(checkpoint_path(task.id).c_str());
    reducer_add(record);
    ++run_now_;
    archive_dirty_ = true;
    std::string where = "rank 0";
    if (const auto found = running_.find(task.id); found != running_.end()) {
        const SlotKey key = found->second;
        where = "rank " + std::to_string(key.rank);
        if (plans_.at(static_cast<std::size_t>(key.rank)).slots > 1) {
            where += " slot " + std::to_string(key.slot);
        }
        WorkerView& w = workers_[found->second];
        w.busy = false;
        w.heartbeat_unix = unix_now();
        running_.erase(found);
    }
    const std::string label =
        group_label(group_of(task.coordinates)) + "/r" + std::to_string(task.coordinates.replica);
    if (result.failed) {
        ++failed_now_;
        failures_.push_back(task_id_text(task.id) + " " + label + ": " + result.failure_reason);
        log_line("task %s (%s) FAILED: %s", task_id_text(task.id).c_str(), label.c_str(),
                 result.failure_reason.c_str());
    } else if (!options_.terminal) {
        log_line("task %s (%s) done on %s: %u collisions, %.3g s growing, %.3g s measuring",
                 task_id_text(task.id).c_str(), label.c_str(), where.c_str(), result.collisions,
                 result.growth_wall_s, result.metrics_wall_s);
    }
}

void Master::stopped(std::uint64_t id, const std::string& image) {
    if (!image.empty()) {
        write_file_atomically(checkpoint_path(id), image);
    }
    ledger_->record_stopped(id);
    if (WorkerView* w = view_of(id)) {
        w->busy = false;
        running_.erase(id);
    }
}

void Master::reducer_add(const TaskRecord& record) {
    if (record.result.failed || by_id_.count(record.result.task_id) == 0) {
        // Failed tasks have no metrics (they are counted apart); results of
        // tasks no longer in the manifest stay in the archive, outside the summary.
        return;
    }
    const TaskMetrics metrics = task_metrics(record.result, group_of(record.coordinates));
    if (separate_reducer()) {
        ByteWriter out;
        encode(out, metrics);
        comm_.send(1, tag_reduce_add, out.bytes());
    } else {
        local_reducer_.add(metrics);
    }
}

Summary Master::reducer_summary() {
    if (!separate_reducer()) {
        return local_reducer_.summarize();
    }
    comm_.send(1, tag_reduce_request, {});
    while (true) {
        if (std::optional<Message> m = comm_.poll(1, tag_reduce_summary)) {
            ByteReader in(m->bytes);
            return decode_summary(in);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
}

void Master::write_archive() {
    CampaignHeader header;
    header.campaign_name = manifest_.name;
    header.manifest_text = manifest_.text;
    header.manifest_source = manifest_.source;
    header.physics_text = campaign_identity_text(manifest_);
    header.tasks_total = tasks_.size();
    std::vector<const ArchivedTask*> records;
    for (const auto& [id, record] : ledger_->state().results) {
        records.push_back(&record);
    }
    write_campaign_archive(paths_.archive, header, records, reducer_summary());
    archive_dirty_ = false;
    last_archive_ = Clock::now();
}

void Master::write_live(const char* state) {
    LiveStatus live;
    std::map<GroupKey, LiveStatus::Group> groups;
    for (const Task& t : tasks_) {
        LiveStatus::Group& g = groups[group_of(t.coordinates)];
        ++g.total;
        const auto r = ledger_->state().results.find(t.id);
        if (r != ledger_->state().results.end()) {
            ++(r->second.result.failed ? g.failed : g.done);
            ++(r->second.result.failed ? live.failed : live.done);
        }
    }
    for (const auto& [key, w] : workers_) {
        LiveStatus::Worker v;
        v.rank = key.rank;
        v.slot = key.slot;
        v.busy = w.busy;
        v.heartbeat_unix = w.heartbeat_unix;
        if (w.busy) {
            const Task& t = *by_id_.at(w.task);
            ++live.running;
            ++groups[group_of(t.coordinates)].running;
            v.task = task_id_text(w.task);
            v.group = group_label(group_of(t.coordinates));
            v.replica = t.coordinates.replica;
            v.collision = w.collisions_done;
            v.collisions_total = w.collisions_total;
            v.phase = w.phase;
            v.task_started_unix = w.started_unix;
        }
        live.workers.push_back(std::move(v));
    }
    for (auto& [key, g] : groups) {
        g.label = group_label(key);
        g.pending = g.total - g.done - g.failed - g.running;
        live.groups.push_back(g);
    }
    live.campaign = manifest_.name;
    live.state = state;
    live.host = host_name();
    live.pid = ::getpid();
    live.ranks = comm_.size();
    live.started_unix = started_unix_;
    live.updated_unix = unix_now();
    live.total = tasks_.size();
    live.pending = live.total - live.done - live.failed - live.running;
    live.run_now = run_now_;
    const double elapsed = seconds_since(started_);
    const double rate = elapsed > 0 ? static_cast<double>(run_now_) / elapsed : 0.0;
    live.throughput_per_hour = rate * 3600.0;
    if (rate > 0) {
        live.eta_s = static_cast<double>(live.total - live.done - live.failed) / rate;
    }
    live.failures = failures_;
    write_file_atomically(paths_.live, encode(live));
    last_live_ = Clock::now();
}

void Master::show_progress(bool final_line) {
    if (!options_.terminal) {
        return;
    }
    if (!final_line && seconds_since(last_progress_) < 0.5) {
        return;
    }
    last_progress_ = Clock::now();
    std::uint64_t done = 0;
    for (const Task& t : tasks_) {
        done += ledger_->state().results.count(t.id);
    }
    std::uint64_t running = 0;
    for (const auto& [key, w] : workers_) {
        running += w.busy ? 1 : 0;
    }
    const double elapsed = seconds_since(started_);
    const double rate = elapsed > 0 ? static_cast<double>(run_now_) / elapsed : 0.0;
    const double left = static_cast<double>(tasks_.size() - done);
    std::fprintf(stderr,
                 "\r[campaign] %llu/%zu done (%llu failed), %llu running, elapsed %s, "
                 "remaining ~%s   ",
                 static_cast<unsigned long long>(done), tasks_.size(),
                 static_cast<unsigned long long>(failed_now_),
                 static_cast<unsigned long long>(running), clock_text(elapsed).c_str(),
                 clock_text(rate > 0 ? left / rate : -1).c_str());
    if (final_line) {
        std::fprintf(stderr, "\n");
    }
    std::fflush(stderr);
}

void Master::maintain(bool force) {
    if (force || (archive_dirty_ && seconds_since(last_archive_) >= options_.archive_interval_s)) {
        write_archive();
    }
    if (force || seconds_since(last_live_) >= 2.0) {
        write_live("running");
    }
    if (seconds_since(last_lock_) >= 10.0) {
        renew_lock();
    }
    show_progress(false);
}

void Master::run_inline_batched() {
    struct Slot {
        const Task* task = nullptr;
        std::uint32_t key = 0; ///< its slot
        std::unique_ptr<TaskExecution> execution;
    };
    const WorkerPlan& plan = plans_.at(0);
    take_device(plan, 0);
    GrowthBatch batch(plan.backend);
    batch.set_threads(options_.threads);
    std::vector<std::unique_ptr<Slot>> slots; // by the batch's growth index
    std::vector<std::uint32_t> free_keys;
    for (std::uint32_t key = plan.slots; key-- > 0;) {
        free_keys.push_back(key);
        workers_[{0, key}];
    }
    const auto start_next = [&] {
        if (stop_.check() || free_keys.empty()) {
            return;
        }
        const std::optional<const Task*> next = next_task();
        if (!next) {
            return;
        }
        const Task& task = **next;
        auto slot = std::make_unique<Slot>();
        slot->task = &task;
        slot->key = free_keys.back();
        free_keys.pop_back();
        started(task, {0, slot->key});
        slot->execution = std::make_unique<TaskExecution>(
            task, read_file(checkpoint_path(task.id)), resumes_of(task.id),
            inline_control(task, slot->key, plan.backend));
        batch.add(slot->execution->state(), slot->execution->growth_control());
        slots.push_back(std::move(slot));
    };
    batch.on_finished = [&](std::size_t k, const GrowthBatch::Outcome& outcome) {
        Slot& slot = *slots[k];
        TaskRun run = slot.execution->finish(outcome.status, outcome.error);
        inline_ended(slot.task->id, run);
        slot.execution.reset(); // the growth's state is no longer needed
        free_keys.push_back(slot.key);
        maintain(false);
        start_next();
    };
    for (std::uint32_t k = 0; k < plan.slots; ++k) {
        start_next();
    }
    batch.run();
}

void Master::run_inline() {
    const WorkerPlan& plan = plans_.at(0);
    if (plan.slots > 1 || plan.backend == BatchBackend::cuda) {
        run_inline_batched();
        return;
    }
    while (!stop_.check()) {
        const std::optional<const Task*> next = next_task();
        if (!next) {
            break;
        }
        const Task& task = **next;
        const std::uint32_t resumes = resumes_of(task.id);
        started(task, {0, 0});
        TaskRun run = run_task(task, read_file(checkpoint_path(task.id)), resumes,
                               inline_control(task, 0, plan.backend));
        inline_ended(task.id, run);
        maintain(false);
    }
}

TaskRunControl Master::inline_control(const Task& task, std::uint32_t slot, BatchBackend backend) {
    // Kept up also while the task measures, which reports no collisions.
    TaskRunControl control =
        task_control(options_, backend, manifest_.records_trajectory(task.coordinates.replica),
                     stop_, [this] { maintain(false); });
    const std::uint64_t id = task.id;
    control.checkpoint = [this, id](const std::string& image, std::uint32_t collisions) {
        checkpoint(id, image, collisions);
        maintain(false);
    };
    WorkerView& view = workers_[{0, slot}];
    control.progress = [this, &view](std::uint32_t done, std::uint32_t total, const char* phase) {
        view.collisions_done = done;
        view.collisions_total = total;
        view.phase = phase;
        view.heartbeat_unix = unix_now();
        maintain(false);
    };
    return control;
}

void Master::inline_ended(std::uint64_t id, TaskRun& run) {
    if (!run.checkpoint_note.empty()) {
        log_line("task %s: %s", task_id_text(id).c_str(), run.checkpoint_note.c_str());
    }
    if (run.outcome == TaskOutcome::finished) {
        finished(std::move(run.result));
    } else {
        stopped(id, run.checkpoint_image);
    }
}

void Master::run_distributed() {
    for (int r = first_worker(); r < comm_.size(); ++r) {
        const std::uint32_t slots = plans_.at(static_cast<std::size_t>(r)).slots;
        ranks_[r].slots = slots;
        for (std::uint32_t k = 0; k < slots; ++k) {
            workers_[{r, k}];
        }
    }
    bool stopping = false;
    std::optional<Clock::time_point> stop_time;
    while (true) {
        if (!stopping && stop_.check()) {
            stopping = true;
            stop_time = Clock::now();
            log_line("stopping: asking the workers to checkpoint");
            for (auto& [rank, r] : ranks_) {
                if (!r.exited) {
                    comm_.send(rank, tag_stop, {});
                }
            }
        }
        bool all_exited = true;
        for (const auto& [rank, r] : ranks_) {
            all_exited = all_exited && r.exited;
        }
        if (all_exited) {
            break;
        }
        if (stopping && seconds_since(*stop_time) > options_.grace_s) {
            log_line("the grace period of %.0f s is over; leaving the workers that did not answer",
                     options_.grace_s);
            for (auto& [key, w] : workers_) {
                if (w.busy) {
                    ledger_->record_stopped(w.task); // a stop, not a crash: keeps its retries
                    w.busy = false;
                }
            }
            abandoned_ = true;
            break;
        }
        std::optional<Message> m = comm_.poll();
        if (!m) {
            maintain(false);
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            continue;
        }
        ByteReader in(m->bytes);
        // The slot a message is about: named in a request, else by its task.
        const auto view_for = [&](std::uint64_t id) -> WorkerView* {
            WorkerView* w = view_of(id);
            if (w != nullptr) {
                w->heartbeat_unix = unix_now();
            }
            return w;
        };
        switch (m->tag) {
        case tag_ready: {
            if (in.boolean()) {
                stop_.set(); // a worker was signalled: the whole campaign stops
            }
            const SlotKey key{m->source, in.u32()};
            RankView& rank = ranks_.at(m->source);
            WorkerView& w = workers_[key];
            w.heartbeat_unix = unix_now();
            const std::optional<const Task*> next =
                stopping || stop_.check() ? std::nullopt : next_task();
            if (!next) {
                if (!w.drained) {
                    w.drained = true;
                    ++rank.drained;
                }
                if (rank.drained == rank.slots && !rank.exited) {
                    ByteWriter out;
                    out.boolean(stop_.check());
                    comm_.send(m->source, tag_exit, out.bytes());
                    rank.exited = true;
                }
                break;
            }
            const Task& task = **next;
            ByteWriter out;
            out.u64(task.id);
            out.u32(resumes_of(task.id));
            out.str(read_file(checkpoint_path(task.id)));
            out.u32(key.slot);
            started(task, key);
            comm_.send(m->source, tag_task, out.bytes());
            break;
        }
        case tag_progress: {
            if (WorkerView* w = view_for(in.u64())) {
                w->collisions_done = in.u32();
                w->collisions_total = in.u32();
                w->phase = in.str();
            }
            break;
        }
        case tag_checkpoint: {
            const std::uint64_t id = in.u64();
            const std::uint32_t done = in.u32();
            if (WorkerView* w = view_for(id)) {
                w->collisions_done = done;
            }
            checkpoint(id, in.str(), done);
            break;
        }
        case tag_result:
            finished(decode_task_result(in));
            break;
        case tag_stopped: {
            const std::uint64_t id = in.u64();
            stopped(id, in.str());
            break;
        }
        case tag_note:
            log_line("%s", in.str().c_str());
            break;
        default:
            break;
        }
        maintain(false);
    }
}

CampaignRunResult Master::run() {
    // Every rank is in its loop now (after the verdict): the reducer can take
    // what earlier runs finished, and the archive is rebuilt from the ledger.
    for (const auto& [id, record] : ledger_->state().results) {
        reducer_add(record);
    }
    write_archive();
    write_live("running");
    if (single()) {
        run_inline();
    } else {
        run_distributed();
    }
    CampaignRunResult result;
    result.archive = paths_.archive;
    result.tasks_total = tasks_.size();
    for (const Task& t : tasks_) {
        const auto r = ledger_->state().results.find(t.id);
        if (r != ledger_->state().results.end()) {
            ++(r->second.result.failed ? result.tasks_failed : result.tasks_done);
        }
    }
    result.tasks_run_now = run_now_;
    const bool complete = result.tasks_done + result.tasks_failed == result.tasks_total;
    result.outcome = complete ? CampaignOutcome::complete : CampaignOutcome::stopped;
    result.summary = reducer_summary();
    write_archive();
    write_live(complete ? "complete" : "stopped");
    show_progress(true);
    if (separate_reducer()) {
        ByteWriter out;
        out.boolean(!complete);
        comm_.send(1, tag_exit, out.bytes());
    }
    lease_.release();
    if (abandoned_) {
        // Workers still busy cannot be told to exit; everything is durable, so
        // end the whole job now rather than hang in MPI_Finalize.
        std::fflush(stdout);
        std::fflush(stderr);
        abort_all(3);
    }
    return result;
}

} // namespace

CampaignRunResult master_rank(const Manifest& manifest, const CampaignRunOptions& options,
                              Comm& comm, const std::vector<Task>& tasks, StopWatch& stop,
                              const std::vector<std::string>& offers) {
    std::string refused;
    std::vector<WorkerPlan> plans;
    try {
        std::vector<RankOffer> seen;
        for (const std::string& bytes : offers) {
            seen.push_back(decode_rank_offer(bytes));
        }
        WorkerPlanRequest request;
        request.gpu = options.batch_backend == BatchBackend::cuda;
        request.in_flight = options.in_flight;
        request.max_monomers = largest_task(tasks);
        plans = plan_workers(seen, comm.size() >= 3 ? 2 : comm.size() - 1, request);
    } catch (const Error& e) {
        refused =
            std::string(options.batch_backend == BatchBackend::cuda ? "--gpu: " : "") + e.what();
    }
    Master master(manifest, options, comm, tasks, stop, plans);
    if (refused.empty()) {
        try {
            refused = master.prepare();
        } catch (const Error& e) {
            refused = e.what();
        }
    }
    ByteWriter verdict;
    verdict.str(refused);
    verdict.str(encode(plans));
    comm.broadcast(verdict.bytes());
    if (!refused.empty()) {
        CampaignRunResult result;
        result.outcome = CampaignOutcome::refused;
        result.message = refused;
        return result;
    }
    return master.run();
}

} // namespace dustgrow::campaign::roles
