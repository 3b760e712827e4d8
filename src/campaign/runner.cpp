// SPDX-License-Identifier: GPL-3.0-or-later
// The campaign runner: master, reducer and worker roles (campaign.md §3–§5).
#include "dustgrow/campaign/runner.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/archive/campaign_archive.hpp"
#include "dustgrow/campaign/ledger.hpp"
#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/campaign/task_runner.hpp"
#include "dustgrow/core/json.hpp"
#include "dustgrow/core/text.hpp"
#include "dustgrow/core/time.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <deque>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace dustgrow::campaign {

CampaignPaths CampaignPaths::of(const std::string& archive) {
    return {archive, archive + ".ledger", archive + ".lock", archive + ".live",
            archive + ".checkpoints"};
}

std::string encode(const LiveStatus& s) {
    ByteWriter out;
    out.str("dustgrow live status 1");
    out.str(s.campaign);
    out.str(s.state);
    out.str(s.host);
    out.u64(static_cast<std::uint64_t>(s.pid));
    out.u32(static_cast<std::uint32_t>(s.ranks));
    out.f64(s.started_unix);
    out.f64(s.updated_unix);
    for (const std::uint64_t v : {s.total, s.done, s.failed, s.running, s.pending, s.run_now}) {
        out.u64(v);
    }
    out.f64(s.throughput_per_hour);
    out.optional_f64(s.eta_s);
    out.u64(s.groups.size());
    for (const LiveStatus::Group& g : s.groups) {
        out.str(g.label);
        for (const std::uint64_t v : {g.total, g.done, g.failed, g.running, g.pending}) {
            out.u64(v);
        }
    }
    out.u64(s.workers.size());
    for (const LiveStatus::Worker& w : s.workers) {
        out.u32(static_cast<std::uint32_t>(w.rank));
        out.boolean(w.busy);
        out.str(w.task);
        out.str(w.group);
        out.u32(w.replica);
        out.u32(w.collision);
        out.u32(w.collisions_total);
        out.str(w.phase);
        out.f64(w.task_started_unix);
        out.f64(w.heartbeat_unix);
    }
    out.u64(s.failures.size());
    for (const std::string& f : s.failures) {
        out.str(f);
    }
    return out.take();
}

LiveStatus decode_live_status(const std::string& bytes) {
    ByteReader in(bytes);
    if (in.str() != "dustgrow live status 1") {
        throw Error("not a dustgrow live status file");
    }
    LiveStatus s;
    s.campaign = in.str();
    s.state = in.str();
    s.host = in.str();
    s.pid = static_cast<long>(in.u64());
    s.ranks = static_cast<int>(in.u32());
    s.started_unix = in.f64();
    s.updated_unix = in.f64();
    for (std::uint64_t* v : {&s.total, &s.done, &s.failed, &s.running, &s.pending, &s.run_now}) {
        *v = in.u64();
    }
    s.throughput_per_hour = in.f64();
    s.eta_s = in.optional_f64();
    const std::uint64_t groups = in.u64();
    for (std::uint64_t i = 0; i < groups; ++i) {
        LiveStatus::Group g;
        g.label = in.str();
        for (std::uint64_t* v : {&g.total, &g.done, &g.failed, &g.running, &g.pending}) {
            *v = in.u64();
        }
        s.groups.push_back(std::move(g));
    }
    const std::uint64_t workers = in.u64();
    for (std::uint64_t i = 0; i < workers; ++i) {
        LiveStatus::Worker w;
        w.rank = static_cast<int>(in.u32());
        w.busy = in.boolean();
        w.task = in.str();
        w.group = in.str();
        w.replica = in.u32();
        w.collision = in.u32();
        w.collisions_total = in.u32();
        w.phase = in.str();
        w.task_started_unix = in.f64();
        w.heartbeat_unix = in.f64();
        s.workers.push_back(std::move(w));
    }
    const std::uint64_t failures = in.u64();
    for (std::uint64_t i = 0; i < failures; ++i) {
        s.failures.push_back(in.str());
    }
    return s;
}

std::string to_json(const LiveStatus& s) {
    std::vector<std::string> groups;
    for (const LiveStatus::Group& g : s.groups) {
        JsonObject o;
        o.string("group", g.label);
        o.integer("total", static_cast<long long>(g.total));
        o.integer("done", static_cast<long long>(g.done));
        o.integer("failed", static_cast<long long>(g.failed));
        o.integer("running", static_cast<long long>(g.running));
        o.integer("pending", static_cast<long long>(g.pending));
        groups.push_back(o.str());
    }
    std::vector<std::string> workers;
    for (const LiveStatus::Worker& w : s.workers) {
        JsonObject o;
        o.integer("rank", w.rank);
        o.boolean("busy", w.busy);
        o.optional_string("task", w.task);
        o.optional_string("group", w.group);
        o.integer("replica", w.replica);
        o.integer("collision", w.collision);
        o.integer("collisions_total", w.collisions_total);
        o.optional_string("phase", w.phase);
        o.number("task_started_unix",
                 w.busy ? std::optional<double>(w.task_started_unix) : std::nullopt);
        o.number("last_heartbeat_unix", w.heartbeat_unix);
        workers.push_back(o.str());
    }
    std::vector<std::string> failures;
    for (const std::string& f : s.failures) {
        failures.push_back(json_quote(f));
    }
    JsonObject o;
    o.string("campaign", s.campaign);
    o.string("state", s.state);
    o.string("host", s.host);
    o.integer("pid", s.pid);
    o.integer("ranks", s.ranks);
    o.number("started_unix", s.started_unix);
    o.number("updated_unix", s.updated_unix);
    o.integer("tasks_total", static_cast<long long>(s.total));
    o.integer("tasks_done", static_cast<long long>(s.done));
    o.integer("tasks_failed", static_cast<long long>(s.failed));
    o.integer("tasks_running", static_cast<long long>(s.running));
    o.integer("tasks_pending", static_cast<long long>(s.pending));
    o.integer("tasks_run_this_session", static_cast<long long>(s.run_now));
    o.number("throughput_tasks_per_hour", s.throughput_per_hour);
    o.number("eta_s", s.eta_s);
    o.raw("groups", json_array(groups));
    o.raw("workers", json_array(workers));
    o.raw("failures", json_array(failures));
    return o.str();
}

namespace {

using Clock = std::chrono::steady_clock;

enum Tag : int {
    tag_ready = 1,           // worker → master: idle (u8: worker's own stop flag)
    tag_task = 2,            // master → worker: u64 id, u32 resumes, str checkpoint image
    tag_exit = 3,            // master → worker or reducer: no more work
    tag_stop = 4,            // master → worker: stop the current task now
    tag_progress = 5,        // worker → master: u64 id, u32 done, u32 total, str phase
    tag_checkpoint = 6,      // worker → master: u64 id, u32 done, str image
    tag_result = 7,          // worker → master: TaskResult
    tag_stopped = 8,         // worker → master: u64 id, str image
    tag_note = 9,            // worker → master: str log line
    tag_reduce_add = 10,     // master → reducer: TaskMetrics
    tag_reduce_request = 11, // master → reducer: send the summary
    tag_reduce_summary = 12, // reducer → master: Summary
};

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

void log_line(const char* format, ...) {
    char when[32];
    const std::time_t now = std::time(nullptr);
    std::tm local{};
    localtime_r(&now, &local);
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", &local);
    char text[2048];
    va_list args;
    va_start(args, format);
    std::vsnprintf(text, sizeof text, format, args);
    va_end(args);
    std::fprintf(stderr, "[%s] %s\n", when, text);
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return {};
    }
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string host_name() {
    char name[256] = {};
    ::gethostname(name, sizeof name - 1);
    return name;
}

/// A lock from another host not renewed for this long is stale.
constexpr double stale_lock_s = 600.0;

/// Whether a process of this host is running (a zombie, killed but not yet
/// reaped, is not).
bool process_alive(long pid) {
    if (pid <= 0 || (::kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM)) {
        return false;
    }
    const std::string stat = read_file("/proc/" + std::to_string(pid) + "/stat");
    const std::size_t close = stat.rfind(')');
    if (close != std::string::npos && close + 2 < stat.size()) {
        const char state = stat[close + 2];
        return state != 'Z' && state != 'X';
    }
    return true;
}

/// What an archive must have been made with to be extended by this
/// manifest: physics and metric settings, and the campaign seed.
std::string campaign_identity_text(const Manifest& m) {
    return campaign_physics_text(m) + "campaign_seed = " + std::to_string(m.seed) + "\n";
}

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

/// What every task run gets: threads, trajectory, checkpoint interval, the
/// stop flag, and a poll that (at most every 50 ms) checks signals and the
/// deadline and then does `also`.
TaskRunControl task_control(const CampaignRunOptions& options, bool trajectory, StopWatch& stop,
                            std::function<void()> also = {}) {
    TaskRunControl control;
    control.threads = options.threads;
    control.record_trajectory = trajectory;
    control.checkpoint_interval_s = options.checkpoint_interval_s;
    control.stop_requested = stop.flag();
    control.poll = [&stop, also = std::move(also), last = Clock::now()]() mutable {
        if (seconds_since(last) < 0.05) {
            return;
        }
        last = Clock::now();
        stop.check();
        if (also) {
            also();
        }
    };
    return control;
}

// ---------------------------------------------------------------------------
// The reducer role.

/// Returns whether the campaign stopped (rather than completed).
bool reducer_loop(Comm& comm) {
    Reducer reducer;
    while (true) {
        std::optional<Message> m = comm.poll();
        if (!m) {
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            continue;
        }
        if (m->tag == tag_reduce_add) {
            ByteReader in(m->bytes);
            reducer.add(decode_task_metrics(in));
        } else if (m->tag == tag_reduce_request) {
            ByteWriter out;
            encode(out, reducer.summarize());
            comm.send(m->source, tag_reduce_summary, out.bytes());
        } else if (m->tag == tag_exit) {
            ByteReader in(m->bytes);
            return in.boolean();
        }
    }
}

// ---------------------------------------------------------------------------
// The worker role.

/// Returns whether the campaign stopped (rather than completed).
bool worker_loop(Comm& comm, const std::vector<Task>& tasks, const Manifest& manifest,
                 const CampaignRunOptions& options, StopWatch& stop) {
    std::map<std::uint64_t, const Task*> by_id;
    for (const Task& t : tasks) {
        by_id[t.id] = &t;
    }
    const auto send_ready = [&] {
        ByteWriter out;
        out.boolean(stop.check());
        comm.send(0, tag_ready, out.bytes());
    };
    send_ready();
    while (true) {
        std::optional<Message> m = comm.poll();
        if (!m) {
            stop.check();
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            continue;
        }
        if (m->tag == tag_exit) {
            ByteReader in(m->bytes);
            return in.boolean();
        }
        if (m->tag == tag_stop) {
            stop.set();
            continue;
        }
        if (m->tag != tag_task) {
            continue;
        }
        ByteReader in(m->bytes);
        const std::uint64_t id = in.u64();
        const std::uint32_t resumes = in.u32();
        const std::string image = in.str();
        const auto found = by_id.find(id);
        if (found == by_id.end()) {
            throw Error("internal error: the master sent unknown task " + task_id_text(id));
        }
        TaskRunControl control = task_control(
            options, manifest.records_trajectory(found->second->coordinates.replica), stop, [&] {
                if (comm.poll(0, tag_stop)) {
                    stop.set();
                }
            });
        control.checkpoint = [&](const std::string& bytes, std::uint32_t done) {
            ByteWriter out;
            out.u64(id);
            out.u32(done);
            out.str(bytes);
            comm.send(0, tag_checkpoint, out.bytes());
        };
        control.progress = [&](std::uint32_t done, std::uint32_t total, const char* phase) {
            ByteWriter out;
            out.u64(id);
            out.u32(done);
            out.u32(total);
            out.str(phase);
            comm.send(0, tag_progress, out.bytes());
        };
        TaskRun run = run_task(*found->second, image, resumes, control);
        if (!run.checkpoint_note.empty()) {
            ByteWriter out;
            out.str("task " + task_id_text(id) + ": " + run.checkpoint_note);
            comm.send(0, tag_note, out.bytes());
        }
        if (run.outcome == TaskOutcome::finished) {
            ByteWriter out;
            encode(out, run.result);
            comm.send(0, tag_result, out.bytes());
        } else {
            ByteWriter out;
            out.u64(id);
            out.str(run.checkpoint_image);
            comm.send(0, tag_stopped, out.bytes());
        }
        send_ready();
    }
}

// ---------------------------------------------------------------------------
// The master role.

struct WorkerView {
    int rank = 0;
    bool busy = false;
    bool exited = false;
    std::uint64_t task = 0;
    std::uint32_t collisions_done = 0;
    std::uint32_t collisions_total = 0;
    std::string phase;
    double started_unix = 0.0;
    double heartbeat_unix = 0.0;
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
           const std::vector<Task>& tasks, StopWatch& stop)
        : manifest_(manifest)
        , options_(options)
        , comm_(comm)
        , tasks_(tasks)
        , stop_(stop)
        , paths_(CampaignPaths::of(options.archive.empty() ? manifest.archive : options.archive)) {
        for (const Task& t : tasks_) {
            by_id_[t.id] = &t;
        }
    }

    ~Master() { release_lock(); }

    /// Checks the archive and ledger, takes the lock, rebuilds the archive.
    /// Returns an error message (nothing touched) or empty.
    std::string prepare();
    CampaignRunResult run();

private:
    bool single() const { return comm_.size() == 1; }
    bool separate_reducer() const { return comm_.size() >= 3; }
    int first_worker() const { return comm_.size() >= 3 ? 2 : 1; }

    std::string acquire_lock();
    void renew_lock();
    void release_lock();

    std::optional<const Task*> next_task();
    std::string checkpoint_path(std::uint64_t id) const {
        return paths_.checkpoints + "/" + task_id_text(id) + ".h5";
    }
    std::uint32_t resumes_of(std::uint64_t id) const;
    void started(const Task& task, int rank);
    void checkpoint(std::uint64_t id, const std::string& image, std::uint32_t collisions);
    void finished(TaskResult result, int rank);
    void stopped(std::uint64_t id, const std::string& image);
    void reducer_add(const TaskRecord& record);
    Summary reducer_summary();
    void maintain(bool force);
    void write_archive();
    void write_live(const char* state);
    void show_progress(bool final_line);
    void run_inline();
    void run_distributed();

    const Manifest& manifest_;
    const CampaignRunOptions& options_;
    Comm& comm_;
    const std::vector<Task>& tasks_;
    StopWatch& stop_;
    CampaignPaths paths_;
    std::map<std::uint64_t, const Task*> by_id_;
    std::optional<Ledger> ledger_;
    bool locked_ = false;
    std::deque<const Task*> pending_;
    std::map<int, WorkerView> workers_;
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

std::string Master::acquire_lock() {
    const std::string me = host_name() + " " + std::to_string(::getpid());
    for (int attempt = 0; attempt < 2; ++attempt) {
        const int fd = ::open(paths_.lock.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
        if (fd >= 0) {
            const std::string text = me + " " + format_exact(unix_now()) + "\n";
            const bool written =
                ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
            ::fsync(fd);
            ::close(fd);
            if (!written) {
                std::remove(paths_.lock.c_str());
                return paths_.lock + ": cannot write the lock file";
            }
            locked_ = true;
            return {};
        }
        if (errno != EEXIST) {
            return paths_.lock + ": cannot create the lock file: " + std::strerror(errno);
        }
        std::istringstream in(read_file(paths_.lock));
        std::string host;
        long pid = 0;
        double renewed = 0.0;
        in >> host >> pid >> renewed;
        const bool same_host = host == host_name();
        const bool alive = same_host ? process_alive(pid) : unix_now() - renewed < stale_lock_s;
        if (alive) {
            return paths_.archive + " is in use by another campaign run (" + paths_.lock +
                   ": host " + host + ", pid " + std::to_string(pid) +
                   "); wait for it to finish, or remove the lock file if that run is gone";
        }
        log_line("taking over the stale lock %s (host %s, pid %ld is gone)", paths_.lock.c_str(),
                 host.c_str(), pid);
        std::remove(paths_.lock.c_str());
    }
    return paths_.lock + ": another run took the lock at the same moment";
}

void Master::renew_lock() {
    if (!locked_) {
        return;
    }
    std::istringstream in(read_file(paths_.lock));
    std::string host;
    long pid = 0;
    in >> host >> pid;
    if (host != host_name() || pid != ::getpid()) {
        log_line("LOST THE LOCK %s to host %s pid %ld: stopping so that only one run writes",
                 paths_.lock.c_str(), host.c_str(), pid);
        locked_ = false;
        stop_.set();
        return;
    }
    write_file_atomically(paths_.lock, host_name() + " " + std::to_string(::getpid()) + " " +
                                           format_exact(unix_now()) + "\n");
    last_lock_ = Clock::now();
}

void Master::release_lock() {
    if (locked_) {
        std::remove(paths_.lock.c_str());
        locked_ = false;
    }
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
    if (std::string refused = acquire_lock(); !refused.empty()) {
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

void Master::started(const Task& task, int rank) {
    ledger_->record_started(task.id, rank);
    WorkerView& w = workers_[rank];
    w.rank = rank;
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

void Master::finished(TaskResult result, int rank) {
    const Task& task = *by_id_.at(result.task_id);
    const auto stalls = ledger_->state().stalls.find(task.id);
    result.stalls = stalls == ledger_->state().stalls.end() ? 0 : stalls->second;
    const TaskRecord record{task.coordinates, task.growth.seed, canonical_text(task), result};
    ledger_->record_finished(record); // durable from here on
    std::remove(checkpoint_path(task.id).c_str());
    reducer_add(record);
    ++run_now_;
    archive_dirty_ = true;
    WorkerView& w = workers_[rank];
    w.busy = false;
    w.heartbeat_unix = unix_now();
    const std::string label =
        group_label(group_of(task.coordinates)) + "/r" + std::to_string(task.coordinates.replica);
    if (result.failed) {
        ++failed_now_;
        failures_.push_back(task_id_text(task.id) + " " + label + ": " + result.failure_reason);
        log_line("task %s (%s) FAILED: %s", task_id_text(task.id).c_str(), label.c_str(),
                 result.failure_reason.c_str());
    } else if (!options_.terminal) {
        log_line("task %s (%s) done on rank %d: %u collisions, %.3g s growing, %.3g s measuring",
                 task_id_text(task.id).c_str(), label.c_str(), rank, result.collisions,
                 result.growth_wall_s, result.metrics_wall_s);
    }
}

void Master::stopped(std::uint64_t id, const std::string& image) {
    if (!image.empty()) {
        write_file_atomically(checkpoint_path(id), image);
    }
    ledger_->record_stopped(id);
    for (auto& [rank, w] : workers_) {
        if (w.busy && w.task == id) {
            w.busy = false;
        }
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
    for (const auto& [rank, w] : workers_) {
        LiveStatus::Worker v;
        v.rank = rank;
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
    for (const auto& [rank, w] : workers_) {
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

void Master::run_inline() {
    WorkerView& self = workers_[0];
    self.rank = 0;
    while (!stop_.check()) {
        const std::optional<const Task*> next = next_task();
        if (!next) {
            break;
        }
        const Task& task = **next;
        const std::uint64_t id = task.id;
        const std::uint32_t resumes = resumes_of(id);
        started(task, 0);
        // The live status, the lock and the archive are kept up to date while
        // the task runs (also while it measures, which reports no collisions).
        TaskRunControl control =
            task_control(options_, manifest_.records_trajectory(task.coordinates.replica), stop_,
                         [this] { maintain(false); });
        control.checkpoint = [&](const std::string& image, std::uint32_t collisions) {
            checkpoint(id, image, collisions);
            maintain(false);
        };
        control.progress = [&](std::uint32_t done, std::uint32_t total, const char* phase) {
            self.collisions_done = done;
            self.collisions_total = total;
            self.phase = phase;
            self.heartbeat_unix = unix_now();
            maintain(false);
        };
        const std::string image = read_file(checkpoint_path(id));
        TaskRun run = run_task(task, image, resumes, control);
        if (!run.checkpoint_note.empty()) {
            log_line("task %s: %s", task_id_text(id).c_str(), run.checkpoint_note.c_str());
        }
        if (run.outcome == TaskOutcome::finished) {
            finished(std::move(run.result), 0);
        } else {
            stopped(id, run.checkpoint_image);
        }
        maintain(false);
    }
}

void Master::run_distributed() {
    for (int r = first_worker(); r < comm_.size(); ++r) {
        workers_[r].rank = r;
    }
    bool stopping = false;
    std::optional<Clock::time_point> stop_time;
    while (true) {
        if (!stopping && stop_.check()) {
            stopping = true;
            stop_time = Clock::now();
            log_line("stopping: asking the workers to checkpoint");
            for (auto& [rank, w] : workers_) {
                if (!w.exited) {
                    comm_.send(rank, tag_stop, {});
                }
            }
        }
        bool all_exited = true;
        for (const auto& [rank, w] : workers_) {
            all_exited = all_exited && w.exited;
        }
        if (all_exited) {
            break;
        }
        if (stopping && seconds_since(*stop_time) > options_.grace_s) {
            log_line("the grace period of %.0f s is over; leaving the workers that did not answer",
                     options_.grace_s);
            for (auto& [rank, w] : workers_) {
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
        WorkerView& w = workers_[m->source];
        w.heartbeat_unix = unix_now();
        ByteReader in(m->bytes);
        switch (m->tag) {
        case tag_ready: {
            if (in.boolean()) {
                stop_.set(); // a worker was signalled: the whole campaign stops
            }
            const std::optional<const Task*> next =
                stopping || stop_.check() ? std::nullopt : next_task();
            if (!next) {
                ByteWriter out;
                out.boolean(stop_.check());
                comm_.send(m->source, tag_exit, out.bytes());
                w.exited = true;
                break;
            }
            const Task& task = **next;
            ByteWriter out;
            out.u64(task.id);
            out.u32(resumes_of(task.id));
            out.str(read_file(checkpoint_path(task.id)));
            started(task, m->source);
            comm_.send(m->source, tag_task, out.bytes());
            break;
        }
        case tag_progress: {
            in.u64();
            w.collisions_done = in.u32();
            w.collisions_total = in.u32();
            w.phase = in.str();
            break;
        }
        case tag_checkpoint: {
            const std::uint64_t id = in.u64();
            w.collisions_done = in.u32();
            checkpoint(id, in.str(), w.collisions_done);
            break;
        }
        case tag_result:
            finished(decode_task_result(in), m->source);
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
    release_lock();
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

CampaignRunResult run_campaign(const Manifest& manifest, const CampaignRunOptions& options,
                               Comm& comm) {
    StopWatch stop(options);
    const std::vector<Task> tasks = expand_tasks(manifest);
    if (comm.rank() == 0) {
        Master master(manifest, options, comm, tasks, stop);
        std::string refused;
        try {
            refused = master.prepare();
        } catch (const Error& e) {
            refused = e.what();
        }
        ByteWriter verdict;
        verdict.str(refused);
        comm.broadcast(verdict.bytes());
        if (!refused.empty()) {
            CampaignRunResult result;
            result.outcome = CampaignOutcome::refused;
            result.message = refused;
            return result;
        }
        return master.run();
    }
    const std::string verdict = comm.broadcast({});
    ByteReader in(verdict);
    CampaignRunResult result;
    result.message = in.str();
    if (!result.message.empty()) {
        result.outcome = CampaignOutcome::refused;
        return result;
    }
    const bool stopped = comm.rank() == 1 && comm.size() >= 3
                             ? reducer_loop(comm)
                             : worker_loop(comm, tasks, manifest, options, stop);
    result.outcome = stopped ? CampaignOutcome::stopped : CampaignOutcome::complete;
    return result;
}

} // namespace dustgrow::campaign
