// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow campaign`: validate, run, summary, status (campaign.md).
#include "command_support.hpp"
#include "commands.hpp"
#include "slurm_support.hpp"

#include "dustgrow/archive/campaign_archive.hpp"
#include "dustgrow/campaign/comm.hpp"
#include "dustgrow/campaign/ledger.hpp"
#include "dustgrow/campaign/manifest.hpp"
#include "dustgrow/campaign/runner.hpp"
#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/core/json.hpp"
#include "dustgrow/core/text.hpp"
#include "dustgrow/core/time.hpp"
#include "dustgrow/growth/batch_backend.hpp"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

namespace dustgrow::app {

namespace {

using namespace dustgrow::campaign;

std::atomic<bool> stop_signal{false};

extern "C" void request_campaign_stop(int) {
    stop_signal.store(true);
}

struct CampaignOptions {
    std::string manifest;
    std::string archive;
    int threads = 1;
    double checkpoint_s = 10.0;
    std::string stop_after;
    double archive_interval_s = 5.0;
    std::uint32_t in_flight = 0; ///< 0: the default (1; with --gpu chosen from the device)
    bool gpu = false;
    bool csv = false;
    bool json = false;
    double watch_s = 0.0;
    std::string other_archive;
    SubmitOptions submit;
    bool dry_run = false;
};

std::string jobs_path(const std::string& archive) {
    return archive + ".slurm-jobs";
}

std::vector<std::string> recorded_jobs(const std::string& archive) {
    std::vector<std::string> ids;
    std::ifstream in(jobs_path(archive));
    for (std::string line; std::getline(in, line);) {
        if (!line.empty()) {
            ids.push_back(line);
        }
    }
    return ids;
}

Manifest load(const std::string& path) {
    return path.empty() ? default_manifest() : load_manifest(path);
}

/// "90", "90s", "15m", "2h", "1d" or "HH:MM:SS" / "MM:SS" → seconds.
double parse_duration(const std::string& text) {
    const auto bad = [&] {
        return InputError("--stop-after", text,
                          "a duration > 0: SECONDS, Ns, Nm, Nh, Nd, MM:SS or HH:MM:SS (minutes "
                          "and seconds 0 to 59)");
    };
    try {
        double seconds = 0.0;
        if (text.find(':') != std::string::npos) {
            std::vector<std::string> parts;
            std::stringstream stream(text);
            for (std::string part; std::getline(stream, part, ':');) {
                parts.push_back(part);
            }
            if (text.back() == ':' || parts.size() < 2 || parts.size() > 3) {
                throw bad();
            }
            for (std::size_t k = 0; k < parts.size(); ++k) {
                const std::string& part = parts[k];
                if (part.empty() || part.find_first_not_of("0123456789") != std::string::npos) {
                    throw bad();
                }
                const double v = std::stod(part);
                if (k > 0 && v >= 60.0) {
                    throw bad();
                }
                seconds = seconds * 60.0 + v;
            }
        } else {
            std::size_t used = 0;
            seconds = std::stod(text, &used);
            const std::string unit = text.substr(used);
            const std::map<std::string, double> units = {
                {"", 1.0}, {"s", 1.0}, {"m", 60.0}, {"h", 3600.0}, {"d", 86400.0}};
            const auto u = units.find(unit);
            if (u == units.end()) {
                throw bad();
            }
            seconds *= u->second;
        }
        if (!(seconds > 0) || !std::isfinite(seconds)) {
            throw bad();
        }
        return seconds;
    } catch (const std::logic_error&) {
        throw bad();
    }
}

void print_groups(const Manifest& m, const std::vector<Task>& tasks) {
    std::printf("manifest %s: campaign '%s', seed %llu, archive %s\n", m.source.c_str(),
                m.name.c_str(), static_cast<unsigned long long>(m.seed), m.archive.c_str());
    std::printf("physics profile %s; metrics:", m.profile.c_str());
    for (const Metric metric : m.metrics) {
        std::printf(" %s", std::string(to_string(metric)).c_str());
    }
    std::printf("\n");
    std::map<GroupKey, std::uint64_t> groups;
    for (const Task& t : tasks) {
        ++groups[group_of(t.coordinates)];
    }
    std::printf("%-10s %-10s %8s %14s %9s\n", "method", "radii", "N", "T (K)", "replicas");
    for (const auto& [g, count] : groups) {
        std::printf("%-10s %-10s %8u %14s %9llu\n", std::string(to_string(g.method)).c_str(),
                    std::string(to_string(g.distribution)).c_str(), g.n_monomers,
                    g.temperature_K > 0 ? format_exact(g.temperature_K).c_str() : "-",
                    static_cast<unsigned long long>(count));
    }
    std::printf("%zu groups, %zu tasks\n", groups.size(), tasks.size());
}

int run_validate(const CampaignOptions& o) {
    const Manifest m = load(o.manifest);
    print_groups(m, expand_tasks(m));
    return exit_ok;
}

/// Recomputes the summary from the per-task results of an archive (the tasks
/// of its manifest; results of tasks since removed from it stay outside).
Summary summary_of(const CampaignArchive& a) {
    std::set<std::uint64_t> ids;
    try {
        for (const Task& t : expand_tasks(parse_archived_manifest(
                 a.header.manifest_text, a.header.manifest_source, a.header.physics_text))) {
            ids.insert(t.id);
        }
    } catch (const Error&) {
        for (const ArchivedTask& t : a.tasks) {
            ids.insert(t.result.task_id);
        }
    }
    Reducer reducer;
    for (const ArchivedTask& t : a.tasks) {
        if (!t.result.failed && ids.count(t.result.task_id) > 0) {
            reducer.add(task_metrics(t.result, group_of(t.coordinates)));
        }
    }
    return reducer.summarize();
}

std::vector<Metric> metrics_of(const CampaignArchive& a) {
    try {
        return parse_archived_manifest(a.header.manifest_text, a.header.manifest_source,
                                       a.header.physics_text)
            .metrics;
    } catch (const Error&) {
        return {std::begin(all_metrics), std::end(all_metrics)};
    }
}

int run_summary(const CampaignOptions& o) {
    const CampaignArchive a = read_campaign_archive(o.archive);
    const Summary s = summary_of(a);
    if (o.csv) {
        std::fputs(summary_csv(s).c_str(), stdout);
    } else if (o.json) {
        std::printf("%s\n", summary_json(s).c_str());
    } else {
        std::size_t failed = 0;
        for (const ArchivedTask& t : a.tasks) {
            failed += t.result.failed ? 1 : 0;
        }
        std::printf("campaign '%s' (%s): %zu of %llu tasks finished, %zu failed\n\n",
                    a.header.campaign_name.c_str(), o.archive.c_str(), a.tasks.size(),
                    static_cast<unsigned long long>(a.header.tasks_total), failed);
        std::fputs(summary_table(s, metrics_of(a)).c_str(), stdout);
    }
    return exit_ok;
}

std::string age_text(double then) {
    const double age = unix_now() - then;
    char text[64];
    if (age < 120) {
        std::snprintf(text, sizeof text, "%.0f s ago", age);
    } else if (age < 7200) {
        std::snprintf(text, sizeof text, "%.0f min ago", age / 60);
    } else {
        std::snprintf(text, sizeof text, "%.1f h ago", age / 3600);
    }
    return text;
}

/// This machine's host name.
std::string this_host() {
    char name[256] = {};
    ::gethostname(name, sizeof name - 1);
    return name;
}

/// The live status if there is one; the state says whether its writer is
/// still there: "running" from a master on this host whose process is gone,
/// or one not heard of for a minute, is not running.
std::optional<LiveStatus> read_live(const CampaignPaths& paths) {
    std::ifstream in(paths.live, std::ios::binary);
    if (!in) {
        return std::nullopt;
    }
    const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    try {
        LiveStatus live = decode_live_status(bytes);
        if (live.state == "running" && live.host == this_host() && live.pid > 0 &&
            ::kill(static_cast<pid_t>(live.pid), 0) != 0 && errno == ESRCH) {
            live.state = "not running (master pid " + std::to_string(live.pid) + " gone)";
        } else if (live.state == "running" && unix_now() - live.updated_unix > 60.0) {
            live.state = "not running (no heartbeat since " + age_text(live.updated_unix) + ")";
        }
        return live;
    } catch (const Error&) {
        return std::nullopt;
    }
}

/// Which tasks are finished (and whether failed), by id: from the ledger
/// when there is one (the commit record, always current), else from the
/// archive (rewritten from the ledger every few seconds).
std::map<std::uint64_t, bool> finished_tasks(const CampaignArchive& a, const CampaignPaths& paths) {
    std::map<std::uint64_t, bool> failed;
    if (std::filesystem::exists(paths.ledger)) {
        try {
            for (const auto& [id, record] : Ledger::read(paths.ledger).results) {
                failed[id] = record.result.failed;
            }
            return failed;
        } catch (const Error&) {
            failed.clear(); // unreadable: the archive's view
        }
    }
    for (const ArchivedTask& t : a.tasks) {
        failed[t.result.task_id] = t.result.failed;
    }
    return failed;
}

/// Counts (no live status): done and failed per group against the manifest's
/// task list, from `finished` (finished_tasks()).
LiveStatus status_from_records(const CampaignArchive& a,
                               const std::map<std::uint64_t, bool>& finished) {
    LiveStatus s;
    s.campaign = a.header.campaign_name;
    s.state = "not running";
    s.updated_unix = a.updated_unix;
    std::map<GroupKey, LiveStatus::Group> groups;
    try {
        const Manifest m = parse_archived_manifest(a.header.manifest_text, a.header.manifest_source,
                                                   a.header.physics_text);
        for (const Task& t : expand_tasks(m)) {
            LiveStatus::Group& g = groups[group_of(t.coordinates)];
            ++g.total;
            const auto f = finished.find(t.id);
            if (f != finished.end()) {
                ++(f->second ? g.failed : g.done);
            }
        }
    } catch (const Error&) {
        for (const ArchivedTask& t : a.tasks) {
            LiveStatus::Group& g = groups[group_of(t.coordinates)];
            ++g.total;
            ++(t.result.failed ? g.failed : g.done);
        }
    }
    for (auto& [key, g] : groups) {
        g.label = group_label(key);
        g.pending = g.total - g.done - g.failed;
        s.total += g.total;
        s.done += g.done;
        s.failed += g.failed;
        s.pending += g.pending;
        s.groups.push_back(g);
    }
    for (const ArchivedTask& t : a.tasks) {
        if (t.result.failed) {
            s.failures.push_back(task_id_text(t.result.task_id) + ": " + t.result.failure_reason);
        }
    }
    return s;
}

/// The counts of `records` (from the ledger: the truth) with what only the
/// live status knows: the master's state and identity, its workers and the
/// tasks in flight (only while it runs), the throughput.
LiveStatus merge_live(LiveStatus records, const LiveStatus& live) {
    LiveStatus s = records;
    s.state = live.state;
    s.host = live.host;
    s.pid = live.pid;
    s.ranks = live.ranks;
    s.started_unix = live.started_unix;
    s.updated_unix = live.updated_unix;
    s.run_now = live.run_now;
    s.failures = records.failures.size() >= live.failures.size() ? records.failures : live.failures;
    if (live.state != "running") {
        return s; // nothing is in flight
    }
    s.throughput_per_hour = live.throughput_per_hour;
    s.eta_s = live.eta_s;
    s.workers = live.workers;
    s.running = 0;
    s.pending = 0;
    for (LiveStatus::Group& g : s.groups) {
        for (const LiveStatus::Group& l : live.groups) {
            if (l.label == g.label) {
                g.running = std::min(l.running, g.total - g.done - g.failed);
            }
        }
        g.pending = g.total - g.done - g.failed - g.running;
        s.running += g.running;
        s.pending += g.pending;
    }
    return s;
}

void print_status(const std::string& archive, const CampaignArchive& a, const LiveStatus& s,
                  const Summary& summary) {
    std::printf("campaign '%s' — %s (archive updated %s)\n", s.campaign.c_str(), archive.c_str(),
                age_text(a.updated_unix).c_str());
    if (s.host.empty()) {
        std::printf("state: %s\n", s.state.c_str());
    } else {
        std::printf("state: %s (master pid %ld on %s, %d rank(s), last update %s)\n",
                    s.state.c_str(), s.pid, s.host.c_str(), s.ranks,
                    age_text(s.updated_unix).c_str());
    }
    std::printf("tasks: %llu done, %llu failed, %llu running, %llu pending, of %llu",
                static_cast<unsigned long long>(s.done), static_cast<unsigned long long>(s.failed),
                static_cast<unsigned long long>(s.running),
                static_cast<unsigned long long>(s.pending),
                static_cast<unsigned long long>(s.total));
    if (s.throughput_per_hour > 0) {
        std::printf("; %.3g tasks/h", s.throughput_per_hour);
    }
    if (s.eta_s && s.state == "running") {
        std::printf("; ~%s left", clock_text(*s.eta_s).c_str());
    }
    std::printf("\n\n%-40s %6s %6s %6s %8s %8s\n", "group", "total", "done", "failed", "running",
                "pending");
    for (const LiveStatus::Group& g : s.groups) {
        std::printf(
            "%-40s %6llu %6llu %6llu %8llu %8llu\n", g.label.c_str(),
            static_cast<unsigned long long>(g.total), static_cast<unsigned long long>(g.done),
            static_cast<unsigned long long>(g.failed), static_cast<unsigned long long>(g.running),
            static_cast<unsigned long long>(g.pending));
    }
    if (!s.workers.empty()) {
        // A rank with several slots (tasks in flight) shows each busy slot
        // and counts its idle ones on one line.
        std::map<int, std::pair<std::uint32_t, std::uint32_t>> slots; // rank: (slots, idle)
        for (const LiveStatus::Worker& w : s.workers) {
            ++slots[w.rank].first;
            slots[w.rank].second += w.busy ? 0 : 1;
        }
        std::printf("\nworkers:\n");
        for (const LiveStatus::Worker& w : s.workers) {
            const bool many = slots[w.rank].first > 1;
            const std::string where =
                "rank " + std::to_string(w.rank) + (many ? " slot " + std::to_string(w.slot) : "");
            if (w.busy) {
                std::printf("  %s: task %s (%s, replica %u), collision %u/%u, %s; heartbeat "
                            "%s\n",
                            where.c_str(), w.task.c_str(), w.group.c_str(), w.replica, w.collision,
                            w.collisions_total, w.phase.c_str(),
                            age_text(w.heartbeat_unix).c_str());
            } else if (!many) {
                std::printf("  %s: idle; heartbeat %s\n", where.c_str(),
                            age_text(w.heartbeat_unix).c_str());
            }
        }
        for (const auto& [rank, count] : slots) {
            if (count.first > 1 && count.second > 0) {
                std::printf("  rank %d: %u of its %u slots idle\n", rank, count.second,
                            count.first);
            }
        }
    }
    if (!s.failures.empty()) {
        std::printf("\nfailures:\n");
        for (const std::string& f : s.failures) {
            std::printf("  %s\n", f.c_str());
        }
    }
    std::printf("\ncurrent summary (%llu tasks):\n%s",
                static_cast<unsigned long long>(summary.tasks),
                summary_table(summary, metrics_of(a)).c_str());
}

int run_status(const CampaignOptions& o) {
    const CampaignPaths paths = CampaignPaths::of(o.archive);
    while (true) {
        const CampaignArchive a = read_campaign_archive(o.archive);
        const Summary summary = summary_of(a);
        LiveStatus s = status_from_records(a, finished_tasks(a, paths));
        if (const std::optional<LiveStatus> live = read_live(paths)) {
            s = merge_live(std::move(s), *live);
        }
        const std::vector<std::string> ids = recorded_jobs(o.archive);
        std::string unreachable;
        const std::vector<SlurmJob> jobs =
            ids.empty() ? std::vector<SlurmJob>{} : slurm_job_states(ids, unreachable);
        if (o.json) {
            std::string live = to_json(s);
            live.pop_back(); // reopen the object to add the archive, SLURM and summary
            std::string slurm = "null";
            if (!ids.empty()) {
                std::vector<std::string> list;
                for (const SlurmJob& job : jobs) {
                    JsonObject j;
                    j.string("id", job.id).string("state", job.state).string("detail", job.detail);
                    list.push_back(j.str());
                }
                JsonObject sl;
                sl.boolean("reachable", unreachable.empty());
                sl.optional_string("why_not", unreachable);
                sl.raw("jobs", json_array(list));
                slurm = sl.str();
            }
            std::printf("%s,\"archive\":%s,\"archive_updated_unix\":%s,\"slurm\":%s,"
                        "\"summary\":%s}\n",
                        live.c_str(), json_quote(o.archive).c_str(),
                        format_exact(a.updated_unix).c_str(), slurm.c_str(),
                        summary_json(summary).c_str());
        } else {
            if (o.watch_s > 0 && ::isatty(STDOUT_FILENO) != 0) {
                std::printf("\033[H\033[2J");
            }
            print_status(o.archive, a, s, summary);
            if (!ids.empty()) {
                if (!unreachable.empty()) {
                    std::printf("\nSLURM jobs %s...: %s\n", ids.front().c_str(),
                                unreachable.c_str());
                } else {
                    std::printf("\nSLURM jobs:\n");
                    for (const SlurmJob& j : jobs) {
                        std::printf("  %s  %-12s %s\n", j.id.c_str(), j.state.c_str(),
                                    j.detail.c_str());
                    }
                }
            }
        }
        std::fflush(stdout);
        if (o.watch_s <= 0 || stop_signal.load()) {
            return exit_ok;
        }
        const bool finished = s.state == "complete" || s.state == "stopped";
        if (finished) {
            return exit_ok;
        }
        for (int i = 0; i < static_cast<int>(o.watch_s * 10) && !stop_signal.load(); ++i) {
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        if (!o.json) {
            std::printf("\n");
        }
    }
}

int run_run(const CampaignOptions& o) {
    // First of all: a signal that comes while MPI starts must not kill us.
    std::signal(SIGINT, request_campaign_stop);
    std::signal(SIGTERM, request_campaign_stop);
    std::signal(SIGUSR1, request_campaign_stop);
    std::unique_ptr<Comm> comm;
    if (launched_by_mpi()) {
        comm = mpi_comm();
        if (!comm) {
            std::fprintf(stderr, "dustgrow campaign run: started by an MPI launcher, but this "
                                 "dustgrow was built without MPI (DUSTGROW_ENABLE_MPI)\n");
            return exit_bad_input;
        }
    } else {
        comm = single_process_comm();
    }
    const int rank = comm->rank();
    const auto fail = [&](int status, const std::string& message) {
        if (rank == 0 || comm->size() == 1) {
            std::fprintf(stderr, "dustgrow campaign run: %s\n", message.c_str());
        }
        return status;
    };
    Manifest manifest;
    CampaignRunOptions options;
    try {
        manifest = load(o.manifest);
        if (o.threads < 1) {
            throw InputError("--threads", std::to_string(o.threads), "[1, inf)");
        }
        if (!(o.checkpoint_s >= 0)) {
            throw InputError("--checkpoint-s", format_exact(o.checkpoint_s), ">= 0");
        }
        if (!(o.archive_interval_s >= 0)) {
            throw InputError("--archive-interval-s", format_exact(o.archive_interval_s), ">= 0");
        }
        if (!o.stop_after.empty()) {
            options.stop_after_s = parse_duration(o.stop_after);
        }
        if (o.in_flight > 100000) {
            throw InputError("--in-flight", std::to_string(o.in_flight), "[1, 100000]");
        }
        // 0: the default (1 on the CPU; on a GPU, chosen from the device).
        options.in_flight = o.in_flight;
        if (o.gpu || o.in_flight > 1) {
            const std::string flag = o.gpu ? "--gpu" : "--in-flight";
            if (manifest.physics.engine != Engine::batched) {
                return fail(exit_bad_input,
                            flag + " runs the batched engine: the manifest's [physics] engine is "
                                   "\"cpu\"; set engine = \"batched\" (part of every task's "
                                   "identity: a campaign of the other engine is other tasks)");
            }
        }
        if (o.gpu) {
            options.batch_backend = BatchBackend::cuda;
            // Under MPI each rank's GPUs are seen by that rank (worker_plan.hpp).
            if (std::string why;
                comm->size() == 1 && !batch_backend_available(BatchBackend::cuda, why)) {
                return fail(exit_bad_input, "--gpu: " + why +
                                                "; --in-flight K runs the same tasks on the CPU "
                                                "with the same results");
            }
        }
    } catch (const ManifestError& e) {
        return fail(exit_bad_input, e.what());
    } catch (const InputError& e) {
        return fail(exit_bad_input, e.parameter() + " = " + e.value() +
                                        " is outside the allowed range " + e.allowed());
    }
    options.archive = o.archive;
    options.threads = o.threads;
    options.checkpoint_interval_s = o.checkpoint_s;
    options.archive_interval_s = o.archive_interval_s;
    options.stop_signal = &stop_signal;
    options.terminal = rank == 0 && ::isatty(STDERR_FILENO) != 0;

    CampaignRunResult result;
    try {
        result = run_campaign(manifest, options, *comm);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "dustgrow campaign run (rank %d): %s\n", rank, e.what());
        if (comm->size() > 1) {
            abort_all(exit_failure);
        }
        return exit_failure;
    }
    if (result.outcome == CampaignOutcome::refused) {
        return fail(exit_bad_input, result.message);
    }
    if (rank != 0) {
        return result.outcome == CampaignOutcome::stopped ? exit_stopped : exit_ok;
    }
    if (result.outcome == CampaignOutcome::stopped) {
        std::fprintf(stderr,
                     "dustgrow campaign run: stopped with %llu of %llu tasks finished (%llu this "
                     "run); run the same command to resume\n",
                     static_cast<unsigned long long>(result.tasks_done + result.tasks_failed),
                     static_cast<unsigned long long>(result.tasks_total),
                     static_cast<unsigned long long>(result.tasks_run_now));
        return exit_stopped;
    }
    std::printf("campaign '%s' complete: %llu tasks (%llu run now), %llu failed; archive %s\n\n",
                manifest.name.c_str(), static_cast<unsigned long long>(result.tasks_total),
                static_cast<unsigned long long>(result.tasks_run_now),
                static_cast<unsigned long long>(result.tasks_failed), result.archive.c_str());
    std::fputs(summary_table(result.summary, manifest.metrics).c_str(), stdout);
    return exit_ok;
}

int run_submit(CampaignOptions& o) {
    SubmitOptions& x = o.submit;
    const Manifest manifest = load(o.manifest);
    expand_tasks(manifest); // the whole manifest is checked before anything is submitted
    for (const auto& [name, value] : {std::pair<const char*, std::uint32_t>{"--nodes", x.nodes},
                                      {"--ntasks-per-node", x.ntasks_per_node},
                                      {"--cpus-per-task", x.cpus_per_task},
                                      {"--chain", x.chain}}) {
        if (value < 1) {
            throw InputError(name, std::to_string(value), "[1, inf)");
        }
    }
    if (x.in_flight > 100000) {
        throw InputError("--in-flight", std::to_string(x.in_flight), "[1, 100000]");
    }
    if ((x.gpus_per_node > 0 || x.in_flight > 1) && manifest.physics.engine != Engine::batched) {
        throw InputError(x.gpus_per_node > 0 ? "--gpus-per-node" : "--in-flight",
                         std::to_string(x.gpus_per_node > 0 ? x.gpus_per_node : x.in_flight),
                         "0 (or 1 for --in-flight) while the manifest's [physics] engine is "
                         "\"cpu\": the batched engine holds tasks in flight and runs on GPUs; "
                         "set engine = \"batched\"");
    }
    parse_walltime(x.time);
    x.campaign_name = manifest.name;
    x.manifest = o.manifest.empty() ? "" : std::filesystem::absolute(o.manifest).string();
    x.archive = std::filesystem::absolute(o.archive.empty() ? manifest.archive : o.archive);
    x.workdir = std::filesystem::current_path();
    x.dustgrow = std::filesystem::read_symlink("/proc/self/exe");
    if (o.dry_run) {
        std::fputs(render_sbatch(x).c_str(), stdout);
        return exit_ok;
    }
    const std::string script = x.archive + ".sbatch";
    const std::vector<std::string> ids = submit_jobs(x, script);
    {
        std::ofstream record(jobs_path(x.archive), std::ios::app);
        for (const std::string& id : ids) {
            record << id << "\n";
        }
    }
    std::printf("submitted %s (campaign '%s', archive %s) as job", script.c_str(),
                manifest.name.c_str(), x.archive.c_str());
    std::printf(ids.size() > 1 ? "s" : "");
    for (const std::string& id : ids) {
        std::printf(" %s", id.c_str());
    }
    std::printf("%s\n", ids.size() > 1 ? " (chained with --dependency=afterany)" : "");
    std::printf("follow it with: dustgrow campaign status %s --watch\n", x.archive.c_str());
    return exit_ok;
}

/// The first difference between two tasks' results, or empty (run facts,
/// such as wall times and retries, are not compared).
std::string result_difference(const ArchivedTask& x, const ArchivedTask& y) {
    const TaskResult& a = x.result;
    const TaskResult& b = y.result;
    if (x.parameters_text != y.parameters_text || x.seed != y.seed) {
        return "parameters or seed";
    }
    if (a.failed != b.failed || a.failure_reason != b.failure_reason) {
        return "status (" + std::string(a.failed ? "failed" : "complete") + " vs " +
               (b.failed ? "failed" : "complete") + ")";
    }
    if (a.positions_cm != b.positions_cm) {
        return "positions_cm";
    }
    if (a.radii_cm != b.radii_cm) {
        return "radii_cm";
    }
    if (a.collisions != b.collisions || a.misses != b.misses || a.ejections != b.ejections ||
        a.dt_retries != b.dt_retries || a.steps != b.steps || a.retried_steps != b.retried_steps ||
        a.discarded_steps != b.discarded_steps ||
        a.rigid_approach_steps != b.rigid_approach_steps) {
        return "growth statistics";
    }
    if (a.metrics.size() != b.metrics.size()) {
        return "the metrics computed";
    }
    for (std::size_t i = 0; i < a.metrics.size(); ++i) {
        if (a.metrics[i].metric != b.metrics[i].metric ||
            a.metrics[i].value != b.metrics[i].value ||
            a.metrics[i].radius_cm != b.metrics[i].radius_cm) {
            return std::string("metric ") + std::string(to_string(a.metrics[i].metric));
        }
    }
    if (a.trajectory.size() != b.trajectory.size()) {
        return "trajectory";
    }
    for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
        if (a.trajectory[i].positions_cm != b.trajectory[i].positions_cm) {
            return "trajectory after collision " + std::to_string(a.trajectory[i].collision);
        }
    }
    return {};
}

int run_diff(const CampaignOptions& o) {
    const CampaignArchive a = read_campaign_archive(o.archive);
    const CampaignArchive b = read_campaign_archive(o.other_archive);
    std::map<std::uint64_t, const ArchivedTask*> in_b;
    for (const ArchivedTask& t : b.tasks) {
        in_b[t.result.task_id] = &t;
    }
    std::vector<std::string> differences;
    std::size_t same = 0;
    for (const ArchivedTask& t : a.tasks) {
        const auto other = in_b.find(t.result.task_id);
        if (other == in_b.end()) {
            differences.push_back("task " + task_id_text(t.result.task_id) + " only in " +
                                  o.archive);
            continue;
        }
        if (std::string d = result_difference(t, *other->second); !d.empty()) {
            differences.push_back("task " + task_id_text(t.result.task_id) + ": " + d + " differ");
        } else {
            ++same;
        }
        in_b.erase(other);
    }
    for (const auto& [id, t] : in_b) {
        differences.push_back("task " + task_id_text(id) + " only in " + o.other_archive);
    }
    if (differences.empty()) {
        std::printf("identical: %zu tasks, bit for bit (positions, radii, statistics, metrics)\n",
                    same);
        return exit_ok;
    }
    std::printf("%zu tasks identical, %zu differences:\n", same, differences.size());
    for (std::size_t i = 0; i < differences.size() && i < 20; ++i) {
        std::printf("  %s\n", differences[i].c_str());
    }
    return exit_failure;
}

/// run_reporting_errors, with a bad manifest or archive as bad input too
/// (nothing was run).
int reporting(const std::string& name, const std::function<int()>& body) {
    return run_reporting_errors(name, {}, [&] {
        try {
            return body();
        } catch (const ManifestError& e) {
            std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
        } catch (const ArchiveError& e) {
            std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
        }
        return static_cast<int>(exit_bad_input);
    });
}

} // namespace

CommandAction add_campaign_command(CLI::App& app) {
    auto options = std::make_shared<CampaignOptions>();
    CampaignOptions& o = *options;
    CLI::App* cmd = app.add_subcommand(
        "campaign", "Whole parameter campaigns: a manifest of (method, distribution, T, N, "
                    "replica) tasks run across MPI ranks into one crash-safe HDF5 archive");
    cmd->require_subcommand(1);

    CLI::App* validate =
        cmd->add_subcommand("validate", "Check a manifest and print its groups and task count");
    validate->add_option("manifest", o.manifest,
                         "manifest (TOML); default: the embedded demo manifest");

    CLI::App* run = cmd->add_subcommand(
        "run", "Run or resume a campaign (under mpirun -np P for any P, or alone); exit status 3 "
               "when stopped by a signal or --stop-after (run the same command to resume)");
    run->add_option("manifest", o.manifest, "manifest (TOML); default: the embedded demo manifest");
    run->add_option("--archive", o.archive, "archive file (default: the manifest's)");
    run->add_option("--threads", o.threads,
                    "OpenMP threads per worker (results do not depend "
                    "on it)")
        ->capture_default_str();
    run->add_option("--checkpoint-s", o.checkpoint_s,
                    "send a worker's checkpoint after a collision once this many seconds have "
                    "passed since its last one (0: after every collision)")
        ->capture_default_str();
    run->add_option("--stop-after", o.stop_after,
                    "stop cleanly (resumable, exit status 3) after this long: SECONDS, 90s, "
                    "15m, 2h or HH:MM:SS");
    run->add_option("--archive-interval-s", o.archive_interval_s,
                    "least time between rewrites of the archive (finished tasks are durable in "
                    "the ledger at once)")
        ->capture_default_str();
    run->add_option("--in-flight", o.in_flight,
                    "tasks each worker holds at once, their collisions integrated together on "
                    "the batched engine (needs [physics] engine = \"batched\"; without mpirun "
                    "the one process is the worker, under mpirun every worker rank; the results "
                    "are those of one task at a time, bit for bit); default 1, and with --gpu "
                    "one wave of the device's resident blocks, at most half its memory; with "
                    "--gpu it applies to the ranks that have a GPU")
        ->check(CLI::Range(1u, 100000u));
    run->add_flag("--gpu", o.gpu,
                  "run the batched engine on the GPU (CUDA): without mpirun on this machine's; "
                  "under mpirun each worker rank in turn takes a GPU of its machine that no "
                  "other rank took and holds --in-flight tasks there, while the worker ranks "
                  "left without one run one task at a time on the CPU beside them; the same "
                  "results as on the CPU, bit for bit; exit 2 when no worker rank has a usable "
                  "GPU, never a silent CPU fallback");

    CLI::App* submit = cmd->add_subcommand(
        "submit", "Render slurm/campaign.sbatch.in for this campaign and submit it with sbatch "
                  "(requeueable, signalled 300 s before the walltime, launched with srun)");
    submit->add_option("manifest", o.manifest,
                       "manifest (TOML); default: the embedded demo manifest");
    submit->add_option("--archive", o.archive, "archive file (default: the manifest's)");
    submit->add_option("--nodes", o.submit.nodes, "nodes per job")->capture_default_str();
    submit
        ->add_option("--ntasks-per-node", o.submit.ntasks_per_node,
                     "MPI ranks per node (rank 0 master, rank 1 reducer, the rest workers)")
        ->capture_default_str();
    submit
        ->add_option("--cpus-per-task", o.submit.cpus_per_task,
                     "cores per rank = OpenMP threads per worker")
        ->capture_default_str();
    submit->add_option("--time", o.submit.time, "walltime per job, HH:MM:SS")
        ->capture_default_str();
    submit->add_option("--partition", o.submit.partition, "SLURM partition");
    submit->add_option("--account", o.submit.account, "SLURM account");
    submit->add_option("--qos", o.submit.qos, "SLURM QOS");
    submit
        ->add_option("--chain", o.submit.chain,
                     "submit J jobs, each after the previous one ends (afterany)")
        ->capture_default_str();
    submit->add_option("--mpi", o.submit.mpi, "srun --mpi plugin (pmix for Open MPI)")
        ->capture_default_str();
    submit
        ->add_option("--gpus-per-node", o.submit.gpus_per_node,
                     "GPUs per node (#SBATCH --gpus-per-node) and campaign run --gpu: one worker "
                     "rank per GPU holds tasks in flight there, the other workers run on the CPU "
                     "beside them (needs [physics] engine = \"batched\")")
        ->check(CLI::Range(0u, 64u))
        ->capture_default_str();
    submit
        ->add_option("--in-flight", o.submit.in_flight,
                     "campaign run --in-flight: tasks each worker (with --gpus-per-node: each "
                     "GPU worker) holds at once; default that of campaign run")
        ->check(CLI::Range(1u, 100000u));
    submit->add_flag("--dry-run", o.dry_run, "print the job script; submit nothing");

    CLI::App* summary = cmd->add_subcommand(
        "summary", "Ensemble statistics of an archive, recomputed from its per-task results");
    summary->add_option("archive", o.archive, "campaign archive")->required();
    summary->add_flag("--csv", o.csv, "CSV (one table: groups, slopes, ratios)");
    summary->add_flag("--json", o.json, "JSON");

    CLI::App* diff = cmd->add_subcommand(
        "diff", "Compare two archives' per-task results bit for bit (exit status 1 when they "
                "differ); wall times and retries are not compared");
    diff->add_option("archive", o.archive, "campaign archive")->required();
    diff->add_option("other", o.other_archive, "another campaign archive")->required();

    CLI::App* status = cmd->add_subcommand(
        "status", "Progress of a campaign (safe while it runs): tasks per group, workers, "
                  "failures, throughput, the current summary");
    status->add_option("archive", o.archive, "campaign archive")->required();
    status->add_flag("--json", o.json, "JSON");
    status->add_option("--watch", o.watch_s, "refresh every this many seconds until it ends")
        ->expected(0, 1)
        ->default_str("5");

    const CommandAction report = add_campaign_report(*cmd);

    return [options, cmd, validate, run, submit, summary, diff, status, report]() -> int {
        if (!cmd->parsed()) {
            return -1;
        }
        CampaignOptions& opts = *options;
        if (validate->parsed()) {
            return reporting("dustgrow campaign validate", [&] { return run_validate(opts); });
        }
        if (run->parsed()) {
            return reporting("dustgrow campaign run", [&] { return run_run(opts); });
        }
        if (submit->parsed()) {
            return reporting("dustgrow campaign submit", [&] { return run_submit(opts); });
        }
        if (summary->parsed()) {
            if (opts.csv && opts.json) {
                std::fprintf(stderr, "dustgrow campaign summary: give --csv or --json, not both\n");
                return exit_bad_input;
            }
            return reporting("dustgrow campaign summary", [&] { return run_summary(opts); });
        }
        if (diff->parsed()) {
            return reporting("dustgrow campaign diff", [&] { return run_diff(opts); });
        }
        if (status->parsed()) {
            if (status->count("--watch") > 0 && opts.watch_s <= 0) {
                opts.watch_s = 5.0;
            }
            std::signal(SIGINT, request_campaign_stop);
            return reporting("dustgrow campaign status", [&] { return run_status(opts); });
        }
        if (const int reported = report(); reported >= 0) {
            return reported;
        }
        return exit_bad_input;
    };
}

} // namespace dustgrow::app
