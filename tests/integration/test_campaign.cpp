// SPDX-License-Identifier: GPL-3.0-or-later
// The campaign runner end to end (label mpi): rank counts, kill -9 of any
// rank at random instants, SIGTERM, torn and foreign archives, status while
// running, the reducer against an independent computation, bad manifests.
#include "run_command.hpp"

#include "dustgrow/archive/campaign_archive.hpp"
#include "dustgrow/campaign/ledger.hpp"
#include "dustgrow/campaign/runner.hpp"
#include "dustgrow/campaign/worker_plan.hpp"
#include "dustgrow/core/random.hpp"
#include "dustgrow/growth/batch_backend.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <dirent.h>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace dustgrow {
namespace {

using campaign::CampaignPaths;
using campaign::Ledger;
using campaign::LedgerState;

// Twelve small tasks: 2 distributions × 2 temperatures × 2 replicas by
// collision (N = 4) and 2 × 2 by sticking (N = 5), short windows.
const char* small_manifest = R"(
[campaign]
name = "test"
seed = 7

[physics]
settle_time_s = 2.0e-5
relax_time_s = 5.0e-5

[grid]
method = ["collision"]
distribution = ["constant", "lognormal"]
temperature_K = [3, 1000]
n_monomers = [4]
replicas = 2

[[extra]]
method = ["sticking"]
n_monomers = [5]
replicas = 2

[metrics]
points_fee = 512
)";

constexpr std::size_t small_tasks = 12;

std::string write_manifest(const std::string& dir, const std::string& name,
                           const std::string& text) {
    const std::string path = dir + "/" + name;
    std::ofstream(path) << text;
    return path;
}

std::string mpirun(int ranks) {
    std::string command =
        std::string(DUSTGROW_MPIEXEC) + " --oversubscribe -np " + std::to_string(ranks) + " ";
    if (::geteuid() == 0) {
        command += "--allow-run-as-root ";
    }
    return command;
}

/// The command line of a run: `ranks` 0 means without mpirun.
std::string run_line(int ranks, const std::string& manifest, const std::string& archive,
                     const std::string& extra = "") {
    const std::string args = " campaign run " + manifest + " --archive " + archive +
                             " --checkpoint-s 0 --archive-interval-s 0.5 " + extra;
    return ranks == 0 ? std::string(DUSTGROW_EXECUTABLE) + args
                      : mpirun(ranks) + DUSTGROW_EXECUTABLE + args;
}

int shell(const std::string& command) {
    const int raw = std::system(command.c_str());
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

pid_t spawn_shell(const std::string& command, const std::string& log) {
    const pid_t pid = fork();
    if (pid == 0) {
        setpgid(0, 0); // its own process group: signals reach only it
        const std::string line = "exec " + command + " >>" + log + " 2>&1";
        execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    setpgid(pid, pid);
    return pid;
}

/// Waits for a child (of its own process group) with a watchdog
/// (testing::wait_for_exit: mpirun can hang when a rank dies during start-up).
/// Returns the exit status, -1 for a signal or the watchdog.
int wait_status(pid_t pid, double timeout_s = 300.0) {
    const int status = testing::wait_for_exit(pid, timeout_s);
    return status >= 0 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Polls `ready` every 20 ms until it holds (true) or `timeout_s` passes
/// (false, and the test fails naming `what`).
template <class Ready>
bool wait_until(Ready ready, const std::string& what, double timeout_s = 120.0) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!ready()) {
        if (std::chrono::steady_clock::now() > deadline) {
            ADD_FAILURE() << "timed out after " << timeout_s << " s waiting for " << what;
            return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
}

/// The ledger of an archive as it is now (empty when it does not exist yet).
LedgerState ledger_now(const std::string& archive) {
    const std::string path = CampaignPaths::of(archive).ledger;
    if (!std::ifstream(path).good()) {
        return {};
    }
    try {
        return Ledger::read(path);
    } catch (const Error&) {
        return {}; // being created
    }
}

std::uint64_t total_starts(const LedgerState& s) {
    std::uint64_t total = 0;
    for (const auto& [id, n] : s.starts) {
        total += n;
    }
    return total;
}

/// Waits until the campaign of `archive` has started its run number `run`
/// (1, 2, ...) and handed out a task in it: a kill is then drawn after the
/// start, never before the campaign exists (a kill during MPI start-up can
/// hang mpiexec).
bool wait_for_a_started_task(const std::string& archive, std::uint64_t run,
                             std::uint64_t starts_before) {
    return wait_until(
        [&] {
            const LedgerState s = ledger_now(archive);
            return s.runs >= run && total_starts(s) > starts_before;
        },
        "run " + std::to_string(run) + " of " + archive + " to start a task");
}

/// Per-task results that are functions of the task (not the run facts).
void expect_same_results(const CampaignArchive& a, const CampaignArchive& b,
                         const std::string& what) {
    ASSERT_EQ(a.tasks.size(), b.tasks.size()) << what;
    for (std::size_t i = 0; i < a.tasks.size(); ++i) {
        const campaign::TaskRecord& x = a.tasks[i];
        const campaign::TaskRecord& y = b.tasks[i];
        ASSERT_EQ(x.result.task_id, y.result.task_id) << what;
        EXPECT_EQ(x.seed, y.seed) << what;
        EXPECT_EQ(x.parameters_text, y.parameters_text) << what;
        EXPECT_EQ(x.result.failed, y.result.failed) << what;
        EXPECT_EQ(x.result.positions_cm, y.result.positions_cm) << what << " task " << i;
        EXPECT_EQ(x.result.radii_cm, y.result.radii_cm) << what;
        EXPECT_EQ(x.result.collisions, y.result.collisions) << what;
        EXPECT_EQ(x.result.misses, y.result.misses) << what;
        EXPECT_EQ(x.result.ejections, y.result.ejections) << what;
        EXPECT_EQ(x.result.steps, y.result.steps) << what;
        ASSERT_EQ(x.result.metrics.size(), y.result.metrics.size()) << what;
        for (std::size_t m = 0; m < x.result.metrics.size(); ++m) {
            EXPECT_EQ(x.result.metrics[m].metric, y.result.metrics[m].metric) << what;
            EXPECT_EQ(x.result.metrics[m].value, y.result.metrics[m].value) << what;
            EXPECT_EQ(x.result.metrics[m].radius_cm, y.result.metrics[m].radius_cm) << what;
        }
    }
}

std::string summary_csv_of(const std::string& archive) {
    const auto r = testing::run_dustgrow("campaign summary --csv " + archive);
    EXPECT_EQ(r.status, 0) << r.err;
    return r.out;
}

/// One uninterrupted single-process run of the small campaign, made once.
class Campaign : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new std::string(testing::fresh_directory("campaign"));
        manifest_ = new std::string(write_manifest(*dir_, "small.toml", small_manifest));
        const std::string archive = *dir_ + "/reference.h5";
        ASSERT_EQ(shell(run_line(0, *manifest_, archive) + " >/dev/null 2>" + *dir_ + "/ref.log"),
                  0)
            << testing::read_file(*dir_ + "/ref.log");
        reference_ = new CampaignArchive(read_campaign_archive(archive));
        reference_csv_ = new std::string(summary_csv_of(archive));
    }
    /// The small campaign on the batched engine, and its archive from one
    /// uninterrupted single-process run (made once, on first use).
    static const std::string& batched_manifest() {
        if (batched_manifest_ == nullptr) {
            std::string text = small_manifest;
            text.replace(text.find("[physics]\n"), 10, "[physics]\nengine = \"batched\"\n");
            batched_manifest_ = new std::string(write_manifest(*dir_, "batched.toml", text));
        }
        return *batched_manifest_;
    }
    static const CampaignArchive& batched_reference() {
        if (batched_reference_ == nullptr) {
            const std::string whole = *dir_ + "/batched-whole.h5";
            const std::string log = *dir_ + "/batched-whole.log";
            EXPECT_EQ(shell(run_line(0, batched_manifest(), whole) + " >/dev/null 2>" + log), 0)
                << testing::read_file(log);
            batched_reference_ = new CampaignArchive(read_campaign_archive(whole));
        }
        return *batched_reference_;
    }
    static std::string* dir_;
    static std::string* manifest_;
    static CampaignArchive* reference_;
    static std::string* reference_csv_;
    static std::string* batched_manifest_;
    static CampaignArchive* batched_reference_;
};
std::string* Campaign::batched_manifest_ = nullptr;
CampaignArchive* Campaign::batched_reference_ = nullptr;
std::string* Campaign::dir_ = nullptr;
std::string* Campaign::manifest_ = nullptr;
CampaignArchive* Campaign::reference_ = nullptr;
std::string* Campaign::reference_csv_ = nullptr;

TEST_F(Campaign, ReferenceIsCompleteAndResumingItDoesNothing) {
    ASSERT_EQ(reference_->tasks.size(), small_tasks);
    for (const campaign::TaskRecord& t : reference_->tasks) {
        EXPECT_FALSE(t.result.failed) << t.result.failure_reason;
        EXPECT_EQ(t.result.radii_cm.size(), t.coordinates.n_monomers);
        EXPECT_EQ(t.result.metrics.size(), 8u);
    }
    const std::string archive = *dir_ + "/reference.h5";
    const LedgerState before = Ledger::read(CampaignPaths::of(archive).ledger);
    const auto again =
        testing::run_dustgrow("campaign run " + *manifest_ + " --archive " + archive);
    EXPECT_EQ(again.status, 0) << again.err;
    EXPECT_NE(again.out.find("0 run now"), std::string::npos) << again.out;
    const LedgerState after = Ledger::read(CampaignPaths::of(archive).ledger);
    EXPECT_EQ(after.starts, before.starts);
    EXPECT_EQ(after.finished_records, small_tasks);
}

TEST_F(Campaign, AnyRankCountGivesIdenticalResults) {
    for (int ranks = 1; ranks <= 4; ++ranks) {
        const std::string archive = *dir_ + "/np" + std::to_string(ranks) + ".h5";
        const std::string log = *dir_ + "/np" + std::to_string(ranks) + ".log";
        ASSERT_EQ(shell(run_line(ranks, *manifest_, archive) + " >" + log + " 2>&1"), 0)
            << testing::read_file(log);
        expect_same_results(read_campaign_archive(archive), *reference_,
                            "np " + std::to_string(ranks));
        EXPECT_EQ(summary_csv_of(archive), *reference_csv_) << "np " << ranks;
    }
}

/// The rank processes under an mpirun (children with OMPI_COMM_WORLD_RANK).
std::map<int, pid_t> ranks_of(pid_t launcher) {
    std::map<int, pid_t> ranks;
    DIR* proc = opendir("/proc");
    while (dirent* entry = readdir(proc)) {
        const pid_t pid = static_cast<pid_t>(std::atoi(entry->d_name));
        if (pid <= 0) {
            continue;
        }
        std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
        std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
        const std::size_t close = text.rfind(')');
        if (close == std::string::npos) {
            continue;
        }
        std::istringstream rest(text.substr(close + 2));
        char state;
        pid_t parent;
        rest >> state >> parent;
        if (parent != launcher) {
            continue;
        }
        const std::string environ = testing::read_file("/proc/" + std::to_string(pid) + "/environ");
        const std::string key = std::string("OMPI_COMM_WORLD_RANK=");
        const std::size_t at = environ.find(key);
        if (at != std::string::npos) {
            ranks[std::atoi(environ.c_str() + at + key.size())] = pid;
        }
    }
    closedir(proc);
    return ranks;
}

enum class Victim { master, worker, all };

void kill_and_resume(Victim victim, const std::string& dir, const std::string& manifest,
                     const CampaignArchive& reference) {
    const char* names[] = {"master", "worker", "all"};
    const std::string name = names[static_cast<int>(victim)];
    RandomStream rng(2026, 1212, static_cast<std::uint64_t>(victim), 0);
    for (int trial = 0; trial < 5; ++trial) {
        const std::string archive = dir + "/kill-" + name + std::to_string(trial) + ".h5";
        const std::string log = dir + "/kill-" + name + std::to_string(trial) + ".log";
        const pid_t launcher = spawn_shell(run_line(4, manifest, archive), log);
        ASSERT_TRUE(wait_for_a_started_task(archive, 1, 0)) << testing::read_file(log);
        const double delay = rng.uniform(0.0, 3.0);
        std::this_thread::sleep_for(std::chrono::duration<double>(delay));
        const std::map<int, pid_t> ranks = ranks_of(launcher);
        if (ranks.size() == 4) {
            if (victim == Victim::master) {
                ::kill(ranks.at(0), SIGKILL);
            } else if (victim == Victim::worker) {
                ::kill(ranks.at(2 + trial % 2), SIGKILL);
            } else {
                for (const auto& [rank, pid] : ranks) {
                    ::kill(pid, SIGKILL);
                }
                ::kill(launcher, SIGKILL);
            }
        }
        wait_status(launcher);
        std::this_thread::sleep_for(std::chrono::milliseconds(200)); // let orphans go
        const CampaignPaths paths = CampaignPaths::of(archive);
        const LedgerState at_kill = Ledger::read(paths.ledger);
        // The archive is readable at once, whatever the instant.
        EXPECT_NO_THROW(read_campaign_archive(archive)) << name << " trial " << trial;
        // Resume (with another rank count) to completion.
        ASSERT_EQ(
            shell(run_line(trial % 2 == 0 ? 0 : 3, manifest, archive) + " >>" + log + " 2>&1"), 0)
            << testing::read_file(log);
        const LedgerState done = Ledger::read(paths.ledger);
        EXPECT_EQ(done.finished_records, small_tasks) << name << ": a task finished twice";
        for (const auto& [id, record] : at_kill.results) {
            EXPECT_EQ(done.starts.at(id), at_kill.starts.at(id))
                << name << ": finished task " << campaign::task_id_text(id) << " was run again";
        }
        expect_same_results(read_campaign_archive(archive), reference,
                            "kill " + name + " trial " + std::to_string(trial) + " at " +
                                std::to_string(delay) + " s");
    }
}

// A campaign on the batched engine (issue 17; engine = "batched", its host
// back end): it completes, a worker killed with SIGKILL mid-run loses
// nothing, and the resumed archive equals an uninterrupted run bit for bit;
// so do runs holding 3 tasks in flight in one process, stopped and resumed.
// Its tasks are other tasks than the CPU engine's (the engine is part of the
// identity) with the same seeds.
TEST_F(Campaign, BatchedEngineCampaignResumesAfterKillAndRepeatsItself) {
    const std::string& manifest = batched_manifest();
    const CampaignArchive& reference = batched_reference();
    ASSERT_EQ(reference.tasks.size(), small_tasks);
    for (std::size_t i = 0; i < small_tasks; ++i) {
        EXPECT_FALSE(reference.tasks[i].result.failed) << reference.tasks[i].result.failure_reason;
        EXPECT_NE(reference.tasks[i].result.task_id, reference_->tasks[i].result.task_id);
    }
    const std::string archive = *dir_ + "/batched-killed.h5";
    const std::string log = *dir_ + "/batched-killed.log";
    const pid_t launcher = spawn_shell(run_line(4, manifest, archive), log);
    ASSERT_TRUE(wait_for_a_started_task(archive, 1, 0)) << testing::read_file(log);
    const std::map<int, pid_t> ranks = ranks_of(launcher);
    if (ranks.size() == 4) {
        ::kill(ranks.at(2), SIGKILL);
    }
    wait_status(launcher);
    std::this_thread::sleep_for(std::chrono::milliseconds(200)); // let orphans go
    EXPECT_NO_THROW(read_campaign_archive(archive));
    ASSERT_EQ(shell(run_line(3, manifest, archive) + " >>" + log + " 2>&1"), 0)
        << testing::read_file(log);
    EXPECT_EQ(Ledger::read(CampaignPaths::of(archive).ledger).finished_records, small_tasks);
    expect_same_results(read_campaign_archive(archive), reference, "batched, worker killed");

    // Three tasks in flight in one process (their collisions on one batched
    // engine): the same archive; stopped by SIGTERM once a task has started
    // and resumed with two in flight: the same again.
    const std::string flight = *dir_ + "/batched-in-flight.h5";
    ASSERT_EQ(shell(run_line(0, manifest, flight, "--in-flight 3") + " >/dev/null 2>>" + log), 0)
        << testing::read_file(log);
    expect_same_results(read_campaign_archive(flight), reference, "batched, 3 in flight");
    const std::string stopped = *dir_ + "/batched-in-flight-stopped.h5";
    const pid_t pid = spawn_shell(run_line(0, manifest, stopped, "--in-flight 3"), log);
    ASSERT_TRUE(wait_for_a_started_task(stopped, 1, 0)) << testing::read_file(log);
    ::kill(pid, SIGTERM);
    const int status = wait_status(pid);
    EXPECT_TRUE(status == 3 || status == 0) << status << testing::read_file(log);
    ASSERT_EQ(shell(run_line(0, manifest, stopped, "--in-flight 2") + " >>" + log + " 2>&1"), 0)
        << testing::read_file(log);
    expect_same_results(read_campaign_archive(stopped), reference, "batched, 3 then 2 in flight");
    // --in-flight needs the batched engine; --gpu a GPU (exit 2, named).
    const auto cpu = testing::run_dustgrow("campaign run " + *manifest_ + " --archive " + *dir_ +
                                           "/never.h5 --in-flight 3");
    EXPECT_EQ(cpu.status, 2) << cpu.err;
    EXPECT_NE(cpu.err.find("engine = \"batched\""), std::string::npos) << cpu.err;
    std::string why;
    if (!batch_backend_available(BatchBackend::cuda, why)) {
        const auto gpu = testing::run_dustgrow("campaign run " + manifest + " --archive " + *dir_ +
                                               "/never.h5 --gpu");
        EXPECT_EQ(gpu.status, 2) << gpu.err;
        EXPECT_NE(gpu.err.find("--gpu: " + why), std::string::npos) << gpu.err;
    }
    EXPECT_FALSE(std::ifstream(*dir_ + "/never.h5").good());
}

TEST_F(Campaign, KillMasterAtRandomInstantsLosesNothing) {
    kill_and_resume(Victim::master, *dir_, *manifest_, *reference_);
}

TEST_F(Campaign, KillWorkerAtRandomInstantsLosesNothing) {
    kill_and_resume(Victim::worker, *dir_, *manifest_, *reference_);
}

TEST_F(Campaign, KillAllRanksAtRandomInstantsLosesNothing) {
    kill_and_resume(Victim::all, *dir_, *manifest_, *reference_);
}

// Without mpirun: SIGTERM to the process. Under mpirun: SIGTERM to the ranks
// (as srun and SLURM deliver it), and SIGUSR1 to mpirun, which forwards it
// (SIGTERM to Open MPI's mpirun itself makes mpirun exit with its own status 1).
TEST_F(Campaign, SigtermStopsWithStatus3AndResumes) {
    for (const int how : {0, 1, 2}) {
        const int ranks = how == 0 ? 0 : 3;
        const std::string archive = *dir_ + "/term" + std::to_string(how) + ".h5";
        const std::string log = *dir_ + "/term" + std::to_string(how) + ".log";
        const pid_t launcher = spawn_shell(run_line(ranks, *manifest_, archive), log);
        // After the campaign started (its signal handlers are in place).
        ASSERT_TRUE(wait_for_a_started_task(archive, 1, 0)) << testing::read_file(log);
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        const auto sent = std::chrono::steady_clock::now();
        if (how == 0) {
            ::kill(launcher, SIGTERM);
        } else if (how == 1) {
            for (const auto& [rank, pid] : ranks_of(launcher)) {
                ::kill(pid, SIGTERM);
            }
        } else {
            ::kill(launcher, SIGUSR1);
        }
        const int status = wait_status(launcher);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
        EXPECT_LT(seconds, 30.0);
        if (status == 0) {
            GTEST_SKIP() << "the campaign finished before SIGTERM arrived";
        }
        EXPECT_EQ(status, 3) << testing::read_file(log);
        const LedgerState stopped = Ledger::read(CampaignPaths::of(archive).ledger);
        EXPECT_LT(stopped.results.size(), small_tasks);
        ASSERT_EQ(shell(run_line(ranks, *manifest_, archive) + " >>" + log + " 2>&1"), 0)
            << testing::read_file(log);
        const LedgerState resumed = Ledger::read(CampaignPaths::of(archive).ledger);
        for (const auto& [id, stalls] : resumed.stalls) {
            EXPECT_EQ(stalls, 0u) << "a stop counted as a stall for " << campaign::task_id_text(id);
        }
        expect_same_results(read_campaign_archive(archive), *reference_,
                            "signal case " + std::to_string(how));
    }
}

TEST_F(Campaign, StopAfterDeadlineExitsWith3AndResumes) {
    const std::string archive = *dir_ + "/deadline.h5";
    const auto start = std::chrono::steady_clock::now();
    const auto stopped = testing::run_dustgrow("campaign run " + *manifest_ + " --archive " +
                                               archive + " --checkpoint-s 0 --stop-after 1.5s");
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(stopped.status, 3) << stopped.err;
    EXPECT_LT(seconds, 10.0);
    EXPECT_NE(stopped.err.find("run the same command to resume"), std::string::npos) << stopped.err;
    const auto resumed = testing::run_dustgrow("campaign run " + *manifest_ + " --archive " +
                                               archive + " --checkpoint-s 0");
    ASSERT_EQ(resumed.status, 0) << resumed.err;
    expect_same_results(read_campaign_archive(archive), *reference_, "--stop-after");
    const auto bad = testing::run_dustgrow("campaign run " + *manifest_ + " --archive " + archive +
                                           " --stop-after soon");
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("--stop-after = soon"), std::string::npos) << bad.err;
    for (const char* duration : {"25:99:99", "1:60", "1:2:3:4", "-5", "1::2", "0"}) {
        const auto refused = testing::run_dustgrow("campaign run " + *manifest_ + " --archive " +
                                                   archive + " --stop-after " + duration);
        EXPECT_EQ(refused.status, 2) << duration;
        EXPECT_NE(refused.err.find(std::string("--stop-after = ") + duration +
                                   " is outside the allowed range"),
                  std::string::npos)
            << refused.err;
    }
    // The manifest renamed: the archive keeps its campaign's name; refused.
    std::string text = testing::read_file(*manifest_);
    text.replace(text.find("name = \"test\""), 13, "name = \"renamed\"");
    const std::string renamed = write_manifest(*dir_, "renamed.toml", text);
    const std::string before = testing::read_file(archive);
    const auto rename = testing::run_dustgrow("campaign run " + renamed + " --archive " + archive);
    EXPECT_EQ(rename.status, 2);
    EXPECT_NE(rename.err.find("holds the campaign 'test', the manifest names 'renamed'"),
              std::string::npos)
        << rename.err;
    EXPECT_EQ(testing::read_file(archive), before);
}

// A numerical failure is a recorded result with its reason; the campaign goes
// on. A task in flight, before its first checkpoint, whenever the job died,
// more often than `retries`, is failed too.
TEST_F(Campaign, FailuresAreRecordedAndTheCampaignGoesOn) {
    const std::string unstable = write_manifest(*dir_, "unstable.toml", R"(
[campaign]
name = "unstable"
seed = 3
[physics]
dt_factor = 16
settle_time_s = 2.0e-5
relax_time_s = 2.0e-5
[grid]
method = ["collision"]
distribution = ["constant"]
temperature_K = [3]
n_monomers = [3]
replicas = 2
[[extra]]
method = ["sticking"]
n_monomers = [3]
replicas = 1
[metrics]
compute = ["anc", "p_fes"]
)");
    const std::string archive = *dir_ + "/unstable.h5";
    const auto r = testing::run_dustgrow("campaign run " + unstable + " --archive " + archive);
    ASSERT_EQ(r.status, 0) << r.err;
    const CampaignArchive a = read_campaign_archive(archive);
    ASSERT_EQ(a.tasks.size(), 3u);
    std::size_t failed = 0;
    for (const campaign::TaskRecord& t : a.tasks) {
        if (t.result.failed) {
            ++failed;
            EXPECT_NE(t.result.failure_reason.find("numerical failure"), std::string::npos)
                << t.result.failure_reason;
            EXPECT_TRUE(t.result.radii_cm.empty());
        }
    }
    EXPECT_GE(failed, 2u); // both collision tasks
    EXPECT_NE(r.out.find(std::to_string(failed) + " failed"), std::string::npos) << r.out;
    const auto status = testing::run_dustgrow("campaign status " + archive);
    EXPECT_NE(status.out.find("numerical failure"), std::string::npos) << status.out;
    // Running again does not retry them blindly.
    const auto again = testing::run_dustgrow("campaign run " + unstable + " --archive " + archive);
    EXPECT_NE(again.out.find("0 run now"), std::string::npos) << again.out;

    // retries = 0: a task in flight when its (only) process is killed, before
    // any checkpoint of it (--checkpoint-s 1000), fails. (With checkpoint
    // progress a kill costs no retry: the ledger tests cover that.) The kill
    // comes once a task has started.
    std::string text = testing::read_file(*manifest_);
    text.replace(text.find("seed = 7"), 8, "seed = 7\nretries = 0");
    const std::string fragile = write_manifest(*dir_, "fragile.toml", text);
    const std::string crashed = *dir_ + "/crashed.h5";
    const pid_t pid = spawn_shell(std::string(DUSTGROW_EXECUTABLE) + " campaign run " + fragile +
                                      " --archive " + crashed + " --checkpoint-s 1000",
                                  *dir_ + "/crashed.log");
    ASSERT_TRUE(wait_for_a_started_task(crashed, 1, 0));
    ::kill(pid, SIGKILL);
    wait_status(pid);
    const LedgerState at_kill = Ledger::read(CampaignPaths::of(crashed).ledger);
    ASSERT_LT(at_kill.results.size(), small_tasks);
    const auto resumed = testing::run_dustgrow("campaign run " + fragile + " --archive " + crashed);
    ASSERT_EQ(resumed.status, 0) << resumed.err;
    const CampaignArchive c = read_campaign_archive(crashed);
    ASSERT_EQ(c.tasks.size(), small_tasks);
    std::size_t crash_failures = 0;
    for (const campaign::TaskRecord& t : c.tasks) {
        if (t.result.failed) {
            ++crash_failures;
            EXPECT_NE(t.result.failure_reason.find("died 1 times while this task ran"),
                      std::string::npos)
                << t.result.failure_reason;
            EXPECT_EQ(t.result.stalls, 1u);
        }
    }
    // The one task in flight at the kill (none if it fell between two tasks).
    EXPECT_LE(Ledger::read(CampaignPaths::of(crashed).ledger).stalls.size(), 1u);
    EXPECT_EQ(crash_failures, Ledger::read(CampaignPaths::of(crashed).ledger).stalls.size());
}

// The first wave counted every job death before a task's first checkpoint as
// its worker's crash: repeated kills of the master failed innocent tasks for
// good. Now five master kills at random instants after the start (some before
// any checkpoint) lose nothing; a task that ends the job every time it runs
// is failed after `retries` such runs, and the others finish; tasks failed by
// the old rule run again.
TEST_F(Campaign, RepeatedMasterKillsLoseNothing) {
    const std::string archive = *dir_ + "/repeated.h5";
    const std::string log = *dir_ + "/repeated.log";
    RandomStream rng(2026, 1215, 0, 0);
    for (std::uint64_t run = 1; run <= 5; ++run) {
        const std::uint64_t before = total_starts(ledger_now(archive));
        const pid_t launcher = spawn_shell(run_line(3, *manifest_, archive), log);
        ASSERT_TRUE(wait_for_a_started_task(archive, run, before)) << testing::read_file(log);
        std::this_thread::sleep_for(std::chrono::duration<double>(rng.uniform(0.0, 1.5)));
        const std::map<int, pid_t> ranks = ranks_of(launcher);
        ASSERT_EQ(ranks.count(0), 1u);
        ::kill(ranks.at(0), SIGKILL);
        wait_status(launcher);
        std::this_thread::sleep_for(std::chrono::milliseconds(200)); // let orphans go
    }
    ASSERT_EQ(shell(run_line(3, *manifest_, archive) + " >>" + log + " 2>&1"), 0)
        << testing::read_file(log);
    const CampaignArchive a = read_campaign_archive(archive);
    for (const campaign::TaskRecord& t : a.tasks) {
        EXPECT_FALSE(t.result.failed) << t.result.failure_reason;
    }
    expect_same_results(a, *reference_, "five master kills");
    const auto diff =
        testing::run_dustgrow("campaign diff " + archive + " " + *dir_ + "/reference.h5");
    EXPECT_EQ(diff.status, 0) << diff.out << diff.err;
}

// After a kill -9 of the master `campaign status` says at once that it is not
// running (the lock's host is this one and its pid is gone), and its counts
// are the ledger's.
TEST_F(Campaign, StatusAfterAMasterKillIsTheTruth) {
    const std::string archive = *dir_ + "/killed-status.h5";
    const std::string log = *dir_ + "/killed-status.log";
    const pid_t pid = spawn_shell(run_line(0, *manifest_, archive), log);
    const std::string live = CampaignPaths::of(archive).live;
    ASSERT_TRUE(wait_until(
        [&] { return ledger_now(archive).results.size() >= 2 && std::ifstream(live).good(); },
        "two finished tasks and a live status"))
        << testing::read_file(log);
    ::kill(pid, SIGKILL);
    wait_status(pid);
    const LedgerState ledger = ledger_now(archive);
    const auto status = testing::run_dustgrow("campaign status " + archive);
    ASSERT_EQ(status.status, 0) << status.err;
    EXPECT_NE(status.out.find("state: not running (master pid " + std::to_string(pid) + " gone)"),
              std::string::npos)
        << status.out;
    EXPECT_NE(status.out.find("tasks: " + std::to_string(ledger.results.size()) +
                              " done, 0 failed, 0 running, " +
                              std::to_string(small_tasks - ledger.results.size()) + " pending"),
              std::string::npos)
        << status.out;
    EXPECT_EQ(status.out.find("workers:"), std::string::npos) << status.out;
}

// A metric that runs long (P_gcs over 10⁶ directions) honours a stop request:
// SIGTERM while measuring stops the campaign with status 3 within seconds,
// and nothing is recorded for the task.
TEST_F(Campaign, ALongMetricStopsOnSigterm) {
    const std::string manifest = write_manifest(*dir_, "slow-metric.toml", R"(
[campaign]
name = "slow"
seed = 5
[physics]
relax_time_s = 1.0e-8
[grid]
method = ["sticking"]
distribution = ["constant"]
n_monomers = [300]
replicas = 1
[metrics]
compute = ["p_gcs"]
gcs_directions = 1000000
)");
    const std::string archive = *dir_ + "/slow-metric.h5";
    const std::string log = *dir_ + "/slow-metric.log";
    const pid_t pid = spawn_shell(run_line(0, manifest, archive), log);
    ASSERT_TRUE(wait_until(
        [&] {
            const auto s = testing::run_dustgrow("campaign status --json " + archive);
            return s.out.find("\"measuring\"") != std::string::npos;
        },
        "the task to be measuring"))
        << testing::read_file(log);
    const auto sent = std::chrono::steady_clock::now();
    ::kill(pid, SIGTERM);
    const int status = wait_status(pid, 60.0);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
    EXPECT_EQ(status, 3) << testing::read_file(log);
    EXPECT_LT(seconds, 30.0);
    EXPECT_TRUE(ledger_now(archive).results.empty());
}

TEST_F(Campaign, ATaskThatEndsTheJobEveryTimeIsFailedAfterItsRetries) {
    std::string text = testing::read_file(*manifest_);
    text.replace(text.find("seed = 7"), 8, "seed = 7\nretries = 2");
    // A task far longer than the others, handed out first (largest expected
    // cost): the kill always finds it in flight.
    text.replace(text.find("[metrics]"), 9,
                 "[[extra]]\nmethod = [\"collision\"]\ndistribution = [\"constant\"]\n"
                 "temperature_K = [3]\nn_monomers = [10]\nreplicas = 1\n\n[metrics]");
    const std::string manifest = write_manifest(*dir_, "killer.toml", text);
    const std::string archive = *dir_ + "/killer.h5";
    const std::string log = *dir_ + "/killer.log";
    // The job "dies" each time the first task handed out has started, before
    // its first checkpoint (--checkpoint-s 1000): that task is always the same
    // (largest expected cost first), as a task that kills its job would be.
    std::uint64_t victim = 0;
    for (std::uint64_t run = 1; run <= 3; ++run) {
        const pid_t pid =
            spawn_shell(std::string(DUSTGROW_EXECUTABLE) + " campaign run " + manifest +
                            " --archive " + archive + " --checkpoint-s 1000",
                        log);
        ASSERT_TRUE(wait_for_a_started_task(archive, run, run - 1)) << testing::read_file(log);
        ::kill(pid, SIGKILL);
        wait_status(pid);
        const LedgerState s = ledger_now(archive);
        ASSERT_EQ(s.starts.size(), 1u);
        victim = s.starts.begin()->first;
        EXPECT_EQ(s.starts.at(victim), run);
        EXPECT_TRUE(s.results.empty());
    }
    const auto finished = testing::run_dustgrow("campaign run " + manifest + " --archive " +
                                                archive + " --checkpoint-s 1000");
    ASSERT_EQ(finished.status, 0) << finished.err;
    const CampaignArchive a = read_campaign_archive(archive);
    ASSERT_EQ(a.tasks.size(), small_tasks + 1);
    for (const campaign::TaskRecord& t : a.tasks) {
        if (t.result.task_id == victim) {
            EXPECT_EQ(t.coordinates.n_monomers, 10u);
            EXPECT_TRUE(t.result.failed);
            EXPECT_NE(t.result.failure_reason.find("died 3 times while this task ran"),
                      std::string::npos)
                << t.result.failure_reason;
            EXPECT_NE(t.result.failure_reason.find("retries = 2"), std::string::npos);
        } else {
            EXPECT_FALSE(t.result.failed) << t.result.failure_reason;
        }
    }

    // A task failed by the first wave's rule ("its worker crashed ...") runs again.
    const std::string again = *dir_ + "/old-rule.h5";
    ASSERT_EQ(shell(run_line(0, *manifest_, again) + " >/dev/null 2>&1"), 0);
    campaign::TaskRecord wrongly = reference_->tasks.front();
    wrongly.result = campaign::TaskResult{};
    wrongly.result.task_id = reference_->tasks.front().result.task_id;
    wrongly.result.failed = true;
    wrongly.result.failure_reason = "its worker crashed 3 times while running it (retries = 2)";
    {
        LedgerState stored = Ledger::read(CampaignPaths::of(again).ledger);
        Ledger ledger = Ledger::open(CampaignPaths::of(again).ledger, stored.physics_text,
                                     stored.campaign_name);
        ledger.record_finished(wrongly);
    }
    const auto rerun = testing::run_dustgrow("campaign run " + *manifest_ + " --archive " + again);
    ASSERT_EQ(rerun.status, 0) << rerun.err;
    EXPECT_NE(rerun.out.find("1 run now"), std::string::npos) << rerun.out;
    expect_same_results(read_campaign_archive(again), *reference_, "old-rule failure rerun");
}

TEST_F(Campaign, TornArchiveIsRebuiltForeignFileIsUntouched) {
    // A torn archive beside its ledger: rebuilt, nothing re-run.
    const std::string archive = *dir_ + "/torn.h5";
    ASSERT_EQ(shell(run_line(0, *manifest_, archive) + " >/dev/null 2>&1"), 0);
    const std::string whole = testing::read_file(archive);
    std::ofstream(archive, std::ios::binary | std::ios::trunc) << whole.substr(0, whole.size() / 2);
    std::string detail;
    EXPECT_EQ(inspect_campaign_archive(archive, &detail), ArchiveKind::unreadable);
    const auto repaired =
        testing::run_dustgrow("campaign run " + *manifest_ + " --archive " + archive);
    EXPECT_EQ(repaired.status, 0) << repaired.err;
    EXPECT_NE(repaired.err.find("rebuilding it from the ledger"), std::string::npos)
        << repaired.err;
    EXPECT_NE(repaired.out.find("0 run now"), std::string::npos) << repaired.out;
    expect_same_results(read_campaign_archive(archive), *reference_, "rebuilt");

    // A torn ledger tail (a crash mid-append) is cut off.
    const std::string ledger = CampaignPaths::of(archive).ledger;
    std::ofstream(ledger, std::ios::binary | std::ios::app) << std::string("\x40\x00\x00", 3);
    const auto cut = testing::run_dustgrow("campaign run " + *manifest_ + " --archive " + archive);
    EXPECT_EQ(cut.status, 0) << cut.err;
    EXPECT_NE(cut.err.find("torn last record"), std::string::npos) << cut.err;

    // A torn file without a ledger: refused, untouched.
    const std::string lonely = *dir_ + "/lonely.h5";
    std::ofstream(lonely, std::ios::binary) << whole.substr(0, whole.size() / 3);
    const auto refused =
        testing::run_dustgrow("campaign run " + *manifest_ + " --archive " + lonely);
    EXPECT_EQ(refused.status, 2);
    EXPECT_NE(refused.err.find("no ledger"), std::string::npos) << refused.err;
    EXPECT_EQ(testing::read_file(lonely), whole.substr(0, whole.size() / 3));

    // A foreign HDF5 file: refused, untouched, nothing created beside it.
    const std::string foreign = *dir_ + "/foreign.h5";
    const hid_t f = H5Fcreate(foreign.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    H5Gclose(H5Gcreate2(f, "/data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    H5Fclose(f);
    const std::string before = testing::read_file(foreign);
    const auto foreign_run =
        testing::run_dustgrow("campaign run " + *manifest_ + " --archive " + foreign);
    EXPECT_EQ(foreign_run.status, 2);
    EXPECT_NE(foreign_run.err.find("not a dustgrow campaign archive"), std::string::npos)
        << foreign_run.err;
    EXPECT_EQ(testing::read_file(foreign), before);
    EXPECT_FALSE(std::ifstream(CampaignPaths::of(foreign).ledger).good());
    const auto foreign_summary = testing::run_dustgrow("campaign summary " + foreign);
    EXPECT_EQ(foreign_summary.status, 2);
}

long long json_integer(const std::string& json, const std::string& key) {
    const std::regex pattern("\"" + key + "\":\\s*(-?[0-9]+)");
    std::smatch match;
    if (!std::regex_search(json, match, pattern)) {
        ADD_FAILURE() << key << " missing in " << json.substr(0, 400);
        return -1;
    }
    return std::stoll(match[1]);
}

bool parses_as_json(const std::string& text, const std::string& dir) {
    const std::string path = dir + "/status.json";
    std::ofstream(path) << text;
    return shell("/usr/bin/python3 -c 'import json,sys; json.load(open(sys.argv[1]))' " + path) ==
           0;
}

TEST_F(Campaign, StatusWhileRunningAddsUpAndMatchesTheSummaryAfter) {
    const std::string archive = *dir_ + "/status.h5";
    const std::string log = *dir_ + "/status.log";
    const pid_t launcher = spawn_shell(run_line(3, *manifest_, archive), log);
    int samples = 0;
    for (int i = 0; i < 40; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(250));
        if (!std::ifstream(CampaignPaths::of(archive).live).good()) {
            continue;
        }
        const auto status = testing::run_dustgrow("campaign status --json " + archive);
        ASSERT_EQ(status.status, 0) << status.err;
        ASSERT_TRUE(parses_as_json(status.out, *dir_)) << status.out;
        EXPECT_EQ(json_integer(status.out, "tasks_done") +
                      json_integer(status.out, "tasks_failed") +
                      json_integer(status.out, "tasks_running") +
                      json_integer(status.out, "tasks_pending"),
                  json_integer(status.out, "tasks_total"));
        EXPECT_EQ(json_integer(status.out, "tasks_total"), static_cast<long long>(small_tasks));
        ++samples;
    }
    EXPECT_EQ(wait_status(launcher), 0) << testing::read_file(log);
    EXPECT_GT(samples, 3);
    const auto status = testing::run_dustgrow("campaign status --json " + archive);
    ASSERT_EQ(status.status, 0) << status.err;
    EXPECT_NE(status.out.find("\"state\": \"complete\""), std::string::npos) << status.out;
    EXPECT_EQ(json_integer(status.out, "tasks_done"), static_cast<long long>(small_tasks));
    const auto summary = testing::run_dustgrow("campaign summary --json " + archive);
    EXPECT_EQ(json_integer(summary.out, "tasks"), json_integer(status.out, "tasks_done"));
    const auto text = testing::run_dustgrow("campaign status " + archive);
    EXPECT_EQ(text.status, 0) << text.err;
    EXPECT_NE(text.out.find("12 done, 0 failed, 0 running, 0 pending"), std::string::npos)
        << text.out;
}

/// The summary against an independent computation from the per-task results.
TEST_F(Campaign, SummaryEqualsAnIndependentComputation) {
    std::map<std::string, std::vector<double>> values; // "method,dist,N,T,metric"
    for (const campaign::TaskRecord& t : reference_->tasks) {
        for (const campaign::MetricValue& m : t.result.metrics) {
            if (!m.value) {
                continue;
            }
            std::ostringstream key;
            key << to_string(t.coordinates.method) << "," << to_string(t.coordinates.distribution)
                << "," << t.coordinates.n_monomers << ","
                << (t.coordinates.temperature_K > 0 ? format_exact(t.coordinates.temperature_K)
                                                    : "")
                << "," << to_string(m.metric);
            values[key.str()].push_back(*m.value);
        }
    }
    std::istringstream csv(*reference_csv_);
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line, "statistic,method,distribution,n_monomers,temperature_K,metric,n,value,sd,se");
    std::size_t checked = 0;
    while (std::getline(csv, line)) {
        if (line.rfind("group,", 0) != 0) {
            continue;
        }
        std::vector<std::string> cells;
        std::stringstream row(line);
        for (std::string cell; std::getline(row, cell, ',');) {
            cells.push_back(cell);
        }
        cells.resize(10);
        const std::string key =
            cells[1] + "," + cells[2] + "," + cells[3] + "," + cells[4] + "," + cells[5];
        ASSERT_EQ(values.count(key), 1u) << key;
        const std::vector<double>& v = values[key];
        double mean = 0.0;
        for (const double x : v) {
            mean += x;
        }
        mean /= static_cast<double>(v.size());
        double squares = 0.0;
        for (const double x : v) {
            squares += (x - mean) * (x - mean);
        }
        const double sd = std::sqrt(squares / static_cast<double>(v.size() - 1));
        EXPECT_EQ(std::stoul(cells[6]), v.size()) << key;
        EXPECT_NEAR(std::stod(cells[7]), mean, 1e-12 * std::abs(mean) + 1e-300) << key;
        if (v.size() >= 2) {
            EXPECT_NEAR(std::stod(cells[8]), sd, 1e-9 * sd + 1e-15) << key;
            EXPECT_NEAR(std::stod(cells[9]), sd / std::sqrt(static_cast<double>(v.size())),
                        1e-9 * sd + 1e-15)
                << key;
        }
        ++checked;
    }
    EXPECT_EQ(checked, values.size());
}

TEST_F(Campaign, BadManifestsAreRejectedBeforeAnyWorkAndTheArchiveIsUntouched) {
    const std::string archive = *dir_ + "/reference.h5";
    const CampaignPaths paths = CampaignPaths::of(archive);
    const std::string archive_before = testing::read_file(archive);
    const std::string ledger_before = testing::read_file(paths.ledger);
    const std::string base = small_manifest;
    const auto replaced = [&](const std::string& from, const std::string& to) {
        std::string text = base;
        const std::size_t at = text.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return text.replace(at, from.size(), to);
    };
    const std::vector<std::pair<std::string, std::string>> cases = {
        {replaced("replicas = 2\n\n[[extra]]", "replicas = 2\ntemperture_K = 4\n\n[[extra]]"),
         "temperature_K"},
        {replaced("n_monomers = [4]", "n_monomers = []"), "n_monomers"},
        {replaced("temperature_K = [3, 1000]", "temperature_K = [-3, 1000]"), "-3"},
        {replaced("replicas = 2\n\n[[extra]]", "replicas = 0\n\n[[extra]]"), "replicas"},
        {replaced("relax_time_s = 5.0e-5", "relax_time_s = 5.0e-5\nhamaker_erg = 5.0e-12"),
         "hamaker_erg"},
    };
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const std::string manifest =
            write_manifest(*dir_, "bad" + std::to_string(i) + ".toml", cases[i].first);
        const auto r = testing::run_dustgrow("campaign run " + manifest + " --archive " + archive);
        EXPECT_EQ(r.status, 2) << "case " << i << ": " << r.err;
        EXPECT_NE(r.err.find(cases[i].second), std::string::npos) << "case " << i << ": " << r.err;
        EXPECT_EQ(testing::read_file(archive), archive_before) << "case " << i;
        EXPECT_EQ(testing::read_file(paths.ledger), ledger_before) << "case " << i;
        const auto v = testing::run_dustgrow("campaign validate " + manifest);
        EXPECT_EQ(v.status, i + 1 == cases.size() ? 0 : 2) << "case " << i << ": " << v.err;
    }
}

// Worker ranks holding tasks in flight (campaign run --in-flight under
// mpirun; the GPU worker's shape, on the host back end): 4 ranks, 3 tasks in
// flight on each of the 2 workers, give the archive of one process running
// one task at a time, bit for bit. With 3 ranks and 4 in flight the status
// shows the worker's 4 slots while it runs; stopped then (SIGUSR1 to mpirun)
// and resumed with 4 ranks and 2 in flight: the same archive again. --gpu
// under mpirun with no GPU on any worker: exit 2 naming the host and why.
TEST_F(Campaign, WorkerRanksHoldTasksInFlightWithTheSameResults) {
    const std::string& manifest = batched_manifest();
    const CampaignArchive& reference = batched_reference();
    ASSERT_EQ(reference.tasks.size(), small_tasks);
    const std::string log = *dir_ + "/slots.log";
    const std::string four = *dir_ + "/slots-np4.h5";
    ASSERT_EQ(shell(run_line(4, manifest, four, "--in-flight 3") + " >>" + log + " 2>&1"), 0)
        << testing::read_file(log);
    expect_same_results(read_campaign_archive(four), reference, "np 4, 3 in flight each");
    EXPECT_NE(testing::read_file(log).find(" slot "), std::string::npos) << testing::read_file(log);

    const std::string stopped = *dir_ + "/slots-stopped.h5";
    const pid_t launcher = spawn_shell(run_line(3, manifest, stopped, "--in-flight 4"), log);
    std::string seen;
    const bool shown = wait_until(
        [&] {
            if (!std::ifstream(CampaignPaths::of(stopped).live).good()) {
                return false;
            }
            const auto status = testing::run_dustgrow("campaign status --json " + stopped);
            std::set<int> slots;
            const std::regex slot("\"rank\": 2, \"slot\": ([0-9]+), \"busy\": (true|false)");
            bool busy = false;
            for (std::sregex_iterator m(status.out.begin(), status.out.end(), slot), end; m != end;
                 ++m) {
                slots.insert(std::stoi((*m)[1].str()));
                busy = busy || (*m)[2].str() == "true";
            }
            seen = status.out;
            return status.out.find("\"state\": \"running\"") != std::string::npos &&
                   slots == std::set<int>{0, 1, 2, 3} && busy;
        },
        "the status of " + stopped + " to show rank 2's four slots, one busy");
    EXPECT_TRUE(shown) << seen;
    ::kill(launcher, SIGUSR1); // mpirun forwards it to the ranks: a stop
    const int status = wait_status(launcher);
    EXPECT_TRUE(status == 3 || status == 0) << status << testing::read_file(log);
    ASSERT_EQ(shell(run_line(4, manifest, stopped, "--in-flight 2") + " >>" + log + " 2>&1"), 0)
        << testing::read_file(log);
    EXPECT_EQ(Ledger::read(CampaignPaths::of(stopped).ledger).finished_records, small_tasks);
    expect_same_results(read_campaign_archive(stopped), reference,
                        "np 3 with 4 in flight, stopped, then np 4 with 2");

    std::string why;
    if (!batch_backend_available(BatchBackend::cuda, why)) {
        const std::string never = *dir_ + "/slots-never.h5";
        const std::string gpu_log = *dir_ + "/slots-gpu.log";
        EXPECT_EQ(shell(run_line(3, manifest, never, "--gpu") + " >" + gpu_log + " 2>&1"), 2);
        const std::string text = testing::read_file(gpu_log);
        EXPECT_NE(
            text.find("--gpu: no worker rank has a usable GPU; " + campaign::own_offer(false).host),
            std::string::npos)
            << text;
        EXPECT_NE(text.find(why), std::string::npos) << text;
        EXPECT_FALSE(std::ifstream(never).good());
        EXPECT_FALSE(std::ifstream(CampaignPaths::of(never).ledger).good());
    }
}

} // namespace
} // namespace dustgrow
