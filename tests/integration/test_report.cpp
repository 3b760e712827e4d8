// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow campaign report` on small archives made here (complete, partial,
// with failed tasks), checked by tests/support/check_report.py against
// `campaign summary --json`; bad input; and the archive's aggregates by task
// id for `export` and `measure`.
#include "run_command.hpp"

#include "dustgrow/archive/aggregate_source.hpp"
#include "dustgrow/archive/campaign_archive.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;
using dustgrow::testing::fresh_directory;
using dustgrow::testing::run_bounded;
using dustgrow::testing::run_dustgrow;
using dustgrow::testing::run_dustgrow_bounded;

void write(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
}

/// tests/data/report-tiny.toml, grown once by the fixture test
/// CampaignReport.MakeArchive (read only here: tests that change an archive
/// copy it first).
const std::string tiny_archive = DUSTGROW_REPORT_ARCHIVE;

std::string tiny_manifest() {
    return dustgrow::testing::read_file(DUSTGROW_SOURCE_DIR "/tests/data/report-tiny.toml");
}

class CampaignReport : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new std::string(fresh_directory("report"));
        ASSERT_TRUE(fs::exists(tiny_archive)) << "the fixture CampaignReport.MakeArchive makes it";
    }
    static void TearDownTestSuite() {
        delete dir_;
        dir_ = nullptr;
    }
    /// Runs the checker on a report folder against the archive's summary.
    static void check(const std::string& archive, const std::string& report,
                      const std::string& extra) {
        const auto summary = run_dustgrow("campaign summary --json " + archive);
        ASSERT_EQ(summary.status, 0) << summary.err;
        write(report + ".summary.json", summary.out);
        const auto c =
            run_bounded("/usr/bin/python3 " DUSTGROW_SOURCE_DIR "/tests/support/check_report.py " +
                        report + " " + report + ".summary.json " + extra);
        EXPECT_EQ(c.status, 0) << c.out;
    }
    static std::string* dir_;
};
std::string* CampaignReport::dir_ = nullptr;

TEST_F(CampaignReport, WritesEveryFigureWithTheSummaryAsItsData) {
    const std::string out = *dir_ + "/report";
    const auto r = run_dustgrow_bounded("campaign report " + tiny_archive + " --out " + out);
    ASSERT_EQ(r.status, 0) << r.out;
    check(tiny_archive, out, "--expect-failed 0 --expect-trajectory");
    // Run again: the earlier report is replaced, and nothing is left beside it.
    const auto again =
        run_dustgrow_bounded("campaign report " + tiny_archive + " --frames-tasks 0 --out " + out);
    ASSERT_EQ(again.status, 0) << again.out;
    EXPECT_FALSE(fs::exists(out + "/growth.png")); // this time without the trajectories
    EXPECT_TRUE(fs::exists(out + "/index.html"));
    for (const auto& entry : fs::directory_iterator(*dir_)) {
        const std::string name = entry.path().filename().string();
        EXPECT_EQ(name.find(".report."), std::string::npos) << "left behind: " << name;
    }
}

// A partial campaign with a failed task: a larger manifest on a copy of the
// archive (retries = 0) adds two 3000-monomer sticking tasks, which take far
// longer than this test waits. The first run is killed (kill -9) while the
// first of them runs, before its first checkpoint: on the next run that task
// is failed (a job death before any checkpoint, more often than retries).
// That run stops after 2 s with the other one unfinished.
TEST_F(CampaignReport, PartialCampaignsWithFailuresShowWhatIsDone) {
    const std::string partial = *dir_ + "/partial";
    fs::create_directories(partial);
    for (const char* suffix : {"", ".ledger"}) {
        fs::copy_file(tiny_archive + suffix, partial + "/tiny.h5" + suffix);
    }
    std::string bigger = tiny_manifest();
    bigger.replace(bigger.find("seed = 5\n"), 9, "seed = 5\nretries = 0\n");
    bigger.insert(bigger.find("[metrics]"), "[[extra]]\nmethod = [\"sticking\"]\n"
                                            "distribution = [\"constant\"]\n"
                                            "n_monomers = [3000]\nreplicas = 2\n");
    write(partial + "/bigger.toml", bigger);
    const std::string archive = partial + "/tiny.h5";
    const std::string run = std::string(DUSTGROW_EXECUTABLE) + " campaign run " + partial +
                            "/bigger.toml --archive " + archive + " --checkpoint-s 100000";
    const pid_t pid = fork();
    if (pid == 0) {
        setpgid(0, 0);
        const std::string line = "exec " + run + " >" + partial + "/first.log 2>&1";
        execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    setpgid(pid, pid);
    // Wait (with a watchdog) until a task is in flight, then kill the job.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    bool running = false;
    while (!running && std::chrono::steady_clock::now() < deadline) {
        const auto status = run_dustgrow("campaign status --json " + archive);
        running = status.out.find("\"tasks_running\": 1") != std::string::npos;
        if (!running) {
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
    }
    ::kill(-pid, SIGKILL);
    dustgrow::testing::wait_for_exit(pid, 60);
    ASSERT_TRUE(running) << dustgrow::testing::read_file(partial + "/first.log");
    const auto second = run_bounded(run + " --stop-after 2");
    ASSERT_EQ(second.status, 3) << second.out; // stopped, resumable
    const dustgrow::CampaignArchive a = dustgrow::read_campaign_archive(archive);
    ASSERT_EQ(a.header.tasks_total, 14u);
    ASSERT_EQ(a.tasks.size(), 13u); // 12 done, 1 failed, 1 not finished
    std::size_t failed = 0;
    for (const auto& t : a.tasks) {
        failed += t.result.failed ? 1 : 0;
    }
    ASSERT_EQ(failed, 1u);
    const auto r = run_dustgrow_bounded("campaign report " + archive + " --out " + partial +
                                        "/report --frames-tasks 2");
    ASSERT_EQ(r.status, 0) << r.out;
    check(archive, partial + "/report", "--expect-failed 1 --expect-trajectory");
    const std::string page = dustgrow::testing::read_file(partial + "/report/index.html");
    EXPECT_NE(page.find("of 14 tasks"), std::string::npos);
    EXPECT_NE(page.find("a partial campaign"), std::string::npos);
    EXPECT_NE(page.find("Failed tasks"), std::string::npos);
}

TEST_F(CampaignReport, FailedTasksAreListedWithTheirReasons) {
    const std::string d = *dir_ + "/unstable";
    fs::create_directories(d);
    write(d + "/unstable.toml", R"(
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
replicas = 2
[metrics]
compute = ["anc", "p_fes"]
)");
    const auto run = run_dustgrow_bounded("campaign run " + d + "/unstable.toml --archive " + d +
                                          "/unstable.h5");
    ASSERT_EQ(run.status, 0) << run.out;
    std::size_t failed = 0;
    for (const auto& t : dustgrow::read_campaign_archive(d + "/unstable.h5").tasks) {
        failed += t.result.failed ? 1 : 0;
    }
    ASSERT_GE(failed, 2u);
    const auto r =
        run_dustgrow_bounded("campaign report " + d + "/unstable.h5 --out " + d + "/report");
    ASSERT_EQ(r.status, 0) << r.out;
    check(d + "/unstable.h5", d + "/report", "--expect-failed " + std::to_string(failed));
    EXPECT_NE(dustgrow::testing::read_file(d + "/report/index.html").find("numerical failure"),
              std::string::npos);
}

TEST_F(CampaignReport, BadInputIsRefusedAndNothingIsWritten) {
    const std::string d = *dir_ + "/bad";
    fs::create_directories(d);
    write(d + "/notes.txt", "not an archive\n");
    write(d + "/empty.h5", "");
    ASSERT_EQ(
        run_dustgrow_bounded("grow --n-monomers 3 --profile fast --out " + d + "/agg.h5").status,
        0);
    fs::create_directories(d + "/taken");
    write(d + "/taken/mine.txt", "someone's file\n");
    // A python without its site packages lacks NumPy, h5py and matplotlib.
    write(d + "/bare-python", "#!/bin/sh\nexec /usr/bin/python3 -S \"$@\"\n");
    fs::permissions(d + "/bare-python", fs::perms::owner_all);
    // An archive with no finished task: a manifest whose only task cannot
    // finish within the --stop-after of one second.
    write(d + "/slow.toml", "[campaign]\nname = \"slow\"\n[grid]\nmethod = [\"sticking\"]\n"
                            "distribution = [\"constant\"]\nn_monomers = [3000]\nreplicas = 1\n");
    ASSERT_EQ(run_dustgrow_bounded("campaign run " + d + "/slow.toml --archive " + d +
                                   "/slow.h5 --stop-after 1")
                  .status,
              3);
    const std::string tiny = tiny_archive;
    struct Case {
        std::string args;
        std::string says;
    };
    for (const Case& c : {
             Case{d + "/notes.txt --out " + d + "/r1", "not a"},
             Case{d + "/empty.h5 --out " + d + "/r2", "empty.h5"},
             Case{d + "/agg.h5 --out " + d + "/r3", "not a dustgrow campaign archive"},
             Case{d + "/missing.h5 --out " + d + "/r4", "no such file"},
             Case{d + "/slow.h5 --out " + d + "/r5", "no finished task"},
             Case{tiny + " --out " + d + "/no/such/r6", "does not exist"},
             Case{tiny + " --out /proc/dustgrow-report", "/proc"},
             Case{tiny + " --out " + d + "/taken", "no dustgrow report"},
             Case{tiny + " --out " + d + "/r7 --python " + d + "/bare-python", "matplotlib"},
             Case{tiny + " --out " + d + "/r8 --group collision/99/3", "--group"},
         }) {
        const auto r = run_dustgrow_bounded("campaign report " + c.args);
        EXPECT_EQ(r.status, 2) << c.args << ": " << r.out;
        EXPECT_NE(r.out.find(c.says), std::string::npos) << c.args << ": " << r.out;
    }
    for (const char* name : {"r1", "r2", "r3", "r4", "r5", "r7", "r8"}) {
        EXPECT_FALSE(fs::exists(d + "/" + name)) << name;
    }
    EXPECT_FALSE(fs::exists("/proc/dustgrow-report"));
    EXPECT_EQ(dustgrow::testing::read_file(d + "/taken/mine.txt"), "someone's file\n");
    for (const auto& entry : fs::directory_iterator(d)) {
        EXPECT_NE(entry.path().filename().string().front(), '.') << "left behind: " << entry.path();
    }
}

// The archive's aggregates by task id, for export and measure (written here,
// not beside the shared archive).
TEST_F(CampaignReport, ArchiveTasksExportAndMeasureByTheirId) {
    const std::string archive = tiny_archive;
    const std::vector<std::string> ids = dustgrow::archive_task_ids(archive);
    ASSERT_EQ(ids.size(), 12u);
    std::string with_trajectory;
    for (const std::string& id : ids) {
        dustgrow::AggregateSelection s;
        s.task = id;
        s.frames = true;
        try {
            if (!dustgrow::load_aggregates(archive, s).empty()) {
                with_trajectory = id;
                break;
            }
        } catch (const dustgrow::Error&) {
        }
    }
    ASSERT_FALSE(with_trajectory.empty());
    const std::string d = *dir_ + "/tasks";
    fs::create_directories(d);
    const std::string prefix = with_trajectory.substr(0, 6);
    for (const std::string& args :
         {"--task " + prefix + " --out " + d + "/task.xyz",
          "--task " + prefix + " --out " + d + "/task.vtk",
          "--task " + prefix + " --out " + d + "/task.xdmf",
          "--task " + prefix + " --frames --out " + d + "/task-frames.xyz",
          "--task " + prefix + " --frames --out " + d + "/task-frames.xdmf"}) {
        const auto r = run_dustgrow("export " + archive + " " + args);
        ASSERT_EQ(r.status, 0) << args << ": " << r.err;
    }
    const auto read =
        run_bounded("/usr/bin/python3 " DUSTGROW_SOURCE_DIR "/tests/support/read_exports.py " +
                    archive + " /tasks/" + with_trajectory + " " + d + "/task.xyz " + d +
                    "/task.vtk " + d + "/task.xdmf " + d + "/task-frames.xyz " + d +
                    "/task-frames.xdmf /tasks/" + with_trajectory + "/trajectory");
    EXPECT_EQ(read.status, 0) << read.out;
    // measure: the task's final aggregate gives the archive's metric values
    // (same seed for the P_gcs directions), and its frames one row each.
    const dustgrow::CampaignArchive a = dustgrow::read_campaign_archive(archive);
    const auto& task = *std::find_if(a.tasks.begin(), a.tasks.end(), [&](const auto& t) {
        return dustgrow::campaign::task_id_text(t.result.task_id) == with_trajectory;
    });
    const auto m = run_dustgrow("measure --json --metrics anc,p_fes,p_gcs --seed " +
                                std::to_string(task.seed) + " --task " + prefix + " " + archive);
    ASSERT_EQ(m.status, 0) << m.err;
    ASSERT_EQ(task.result.metrics.size(), 3u);
    for (const auto& v : task.result.metrics) {
        ASSERT_TRUE(v.value.has_value());
        std::string key = "\"";
        key += dustgrow::to_string(v.metric);
        key += "\": {\"value\": ";
        const std::size_t at = m.out.find(key);
        ASSERT_NE(at, std::string::npos) << key << "\n" << m.out;
        EXPECT_EQ(std::stod(m.out.substr(at + key.size())), *v.value) << key;
    }
    const auto frames =
        run_dustgrow("measure --json --frames --metrics anc --task " + prefix + " " + archive);
    ASSERT_EQ(frames.status, 0) << frames.err;
    EXPECT_NE(frames.out.find("\"task\": \"" + with_trajectory + "\""), std::string::npos);
    EXPECT_NE(frames.out.find("\"collision\": 1"), std::string::npos) << frames.out;
    // Unknown and malformed ids.
    for (const std::string& bad :
         {std::string("zz"), std::string("ffffffffffffffff"), with_trajectory.substr(0, 2)}) {
        const auto r = run_dustgrow("measure --task " + bad + " " + archive);
        EXPECT_EQ(r.status, 2) << bad << ": " << r.err;
        EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
    }
    const auto missing = run_dustgrow("export " + archive + " --out " + d + "/whole.xyz");
    EXPECT_EQ(missing.status, 2);
    EXPECT_NE(missing.err.find("--task"), std::string::npos) << missing.err;
}

} // namespace
