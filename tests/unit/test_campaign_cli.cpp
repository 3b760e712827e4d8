// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow campaign validate` and `submit` (without running a campaign):
// groups and counts, the rendered job script, chaining through a stand-in
// sbatch, a clear error without sbatch.
#include "run_command.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sys/stat.h>
#include <sys/wait.h>

namespace dustgrow {
namespace {

TEST(CampaignCli, ValidatePrintsGroupsAndTaskCount) {
    const auto demo = testing::run_dustgrow("campaign validate");
    EXPECT_EQ(demo.status, 0) << demo.err;
    EXPECT_NE(demo.out.find("(embedded demo manifest)"), std::string::npos) << demo.out;
    EXPECT_NE(demo.out.find("6 groups, 18 tasks"), std::string::npos) << demo.out;
    const auto paper =
        testing::run_dustgrow("campaign validate " DUSTGROW_SOURCE_DIR "/campaigns/paper.toml");
    EXPECT_EQ(paper.status, 0) << paper.err;
    EXPECT_NE(paper.out.find("38 groups, 1140 tasks"), std::string::npos) << paper.out;
    const auto missing = testing::run_dustgrow("campaign validate /nonexistent/m.toml");
    EXPECT_EQ(missing.status, 2);
    EXPECT_NE(missing.err.find("/nonexistent/m.toml"), std::string::npos) << missing.err;
}

TEST(CampaignCli, DryRunRendersAPreemptibleJob) {
    const auto r = testing::run_dustgrow(
        "campaign submit --dry-run --nodes 2 --ntasks-per-node 8 --cpus-per-task 4 --time "
        "02:00:00 --partition preempt --account astro --qos low --archive /tmp/x/demo.h5");
    ASSERT_EQ(r.status, 0) << r.err;
    for (const char* line :
         {"#SBATCH --nodes=2", "#SBATCH --ntasks-per-node=8", "#SBATCH --cpus-per-task=4",
          "#SBATCH --time=02:00:00", "#SBATCH --signal=B:USR1@300", "#SBATCH --requeue",
          "#SBATCH --open-mode=append", "#SBATCH --partition=preempt", "#SBATCH --account=astro",
          "#SBATCH --qos=low", "export OMP_NUM_THREADS=4", "srun --mpi=pmix",
          "--archive '/tmp/x/demo.h5' --threads 4 --stop-after 6960s", "scontrol requeue"}) {
        EXPECT_NE(r.out.find(line), std::string::npos) << line << "\n" << r.out;
    }
    // GPUs: one line for SLURM, --gpu (and --in-flight) for the run; only for
    // a campaign on the batched engine.
    const std::string dir = testing::fresh_directory("submit-gpu");
    std::string text = testing::read_file(DUSTGROW_SOURCE_DIR "/campaigns/demo.toml");
    ASSERT_NE(text.find("[physics]\n"), std::string::npos);
    text.replace(text.find("[physics]\n"), 10, "[physics]\nengine = \"batched\"\n");
    std::ofstream(dir + "/gpu.toml") << text;
    const auto gpu = testing::run_dustgrow("campaign submit " + dir +
                                           "/gpu.toml --dry-run --gpus-per-node 2 --in-flight 512 "
                                           "--time 02:00:00 --archive /tmp/x/gpu.h5");
    ASSERT_EQ(gpu.status, 0) << gpu.err;
    EXPECT_NE(gpu.out.find("#SBATCH --gpus-per-node=2\n"), std::string::npos) << gpu.out;
    EXPECT_NE(gpu.out.find("--stop-after 6960s --gpu --in-flight 512 &"), std::string::npos)
        << gpu.out;
    EXPECT_EQ(r.out.find("--gpu"), std::string::npos) << r.out;
    const auto cpu = testing::run_dustgrow("campaign submit --dry-run --gpus-per-node 1");
    EXPECT_EQ(cpu.status, 2);
    EXPECT_NE(cpu.err.find("--gpus-per-node = 1"), std::string::npos) << cpu.err;
    EXPECT_NE(cpu.err.find("engine = \"batched\""), std::string::npos) << cpu.err;
    const auto bad = testing::run_dustgrow("campaign submit --dry-run --time soon");
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("--time = soon"), std::string::npos) << bad.err;
    const auto zero = testing::run_dustgrow("campaign submit --dry-run --nodes 0");
    EXPECT_EQ(zero.status, 2);
    EXPECT_NE(zero.err.find("--nodes = 0"), std::string::npos) << zero.err;
}

TEST(CampaignCli, ChainSubmitsWithAfteranyAndRecordsTheJobs) {
    const std::string dir = testing::fresh_directory("submit_chain");
    // A stand-in sbatch that records its arguments and answers job ids.
    const std::string fake = dir + "/bin/sbatch";
    ASSERT_EQ(std::system(("mkdir -p " + dir + "/bin").c_str()), 0);
    std::ofstream(fake) << "#!/bin/sh\necho \"$@\" >>" << dir << "/calls\nn=$(wc -l <" << dir
                        << "/calls)\necho $((100 + n))\n";
    ::chmod(fake.c_str(), 0755);
    const std::string command = "PATH=" + dir + "/bin:$PATH " + DUSTGROW_EXECUTABLE +
                                " campaign submit --chain 3 --time 01:00:00 --archive " + dir +
                                "/d.h5 >" + dir + "/out 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << testing::read_file(dir + "/out");
    EXPECT_NE(testing::read_file(dir + "/out").find("as jobs 101 102 103"), std::string::npos)
        << testing::read_file(dir + "/out");
    const std::string calls = testing::read_file(dir + "/calls");
    EXPECT_NE(calls.find("--parsable " + dir + "/d.h5.sbatch"), std::string::npos) << calls;
    EXPECT_NE(calls.find("--dependency=afterany:101"), std::string::npos) << calls;
    EXPECT_NE(calls.find("--dependency=afterany:102"), std::string::npos) << calls;
    EXPECT_EQ(testing::read_file(dir + "/d.h5.slurm-jobs"), "101\n102\n103\n");
    EXPECT_NE(testing::read_file(dir + "/d.h5.sbatch").find("#SBATCH --requeue"),
              std::string::npos);
}

// Values that go into the job script are checked against what SLURM accepts,
// and paths are quoted: a hostile partition name is refused (nothing
// submitted), and a manifest path with spaces, quotes and $(...) reaches
// the job intact and never runs.
TEST(CampaignCli, SubmitValuesAreCheckedAndPathsNeverRun) {
    const std::string dir = testing::fresh_directory("submit_hostile");
    const auto hostile = testing::run_dustgrow(
        "campaign submit --dry-run --partition 'a b;rm -rf /' --archive " + dir + "/h.h5");
    EXPECT_EQ(hostile.status, 2);
    EXPECT_NE(hostile.err.find("--partition = 'a b;rm -rf /' is outside the allowed range"),
              std::string::npos)
        << hostile.err;
    EXPECT_TRUE(hostile.out.empty()) << hostile.out;
    for (const std::string option :
         {"--account 'x$(id)'", "--qos 'a\nb'", "--mpi 'pmix;ls'", "--time '1e3'"}) {
        const auto bad = testing::run_dustgrow("campaign submit --dry-run " + option);
        EXPECT_EQ(bad.status, 2) << option << ": " << bad.out;
    }

    // A stand-in sbatch that runs the job script's srun line through sh, with
    // srun itself printing its arguments one per line.
    const std::string odd = dir + "/my campaign $(touch " + dir + "/pwned) 'q' \"x\"";
    std::filesystem::create_directories(dir + "/bin");
    std::filesystem::create_directories(odd);
    const std::string manifest = odd + "/m.toml";
    std::ofstream(manifest) << testing::read_file(DUSTGROW_SOURCE_DIR "/campaigns/demo.toml");
    std::ofstream(dir + "/bin/sbatch")
        << "#!/bin/sh\nscript=\"$2\"\ncp \"$script\" " << dir << "/job\necho 7\n";
    std::ofstream(dir + "/bin/srun")
        << "#!/bin/sh\nfor a in \"$@\"; do echo \"$a\"; done >" << dir << "/srun-args\n";
    ::chmod((dir + "/bin/sbatch").c_str(), 0755);
    ::chmod((dir + "/bin/srun").c_str(), 0755);
    // Quote the manifest path for this shell; dustgrow gets it as one argument.
    std::string quoted = "'";
    for (const char c : manifest) {
        if (c == '\'') {
            quoted.append("'\\''");
        } else {
            quoted.push_back(c);
        }
    }
    quoted += "'";
    const std::string command = "cd " + dir + " && PATH=" + dir + "/bin:$PATH " +
                                DUSTGROW_EXECUTABLE + " campaign submit " + quoted + " --archive " +
                                dir + "/s.h5 >" + dir + "/out 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << testing::read_file(dir + "/out");
    // Run the srun line of the script as the job would (srun is the stand-in).
    const std::string job = testing::read_file(dir + "/job");
    const std::size_t at = job.find("srun --mpi=");
    ASSERT_NE(at, std::string::npos) << job;
    // The srun command, its continuation line joined.
    std::string line;
    for (std::size_t k = at; k < job.size() && job.compare(k, 3, " &\n") != 0; ++k) {
        if (job[k] == '\\' && k + 1 < job.size() && job[k + 1] == '\n') {
            ++k;
            line.push_back(' ');
        } else {
            line.push_back(job[k]);
        }
    }
    std::ofstream(dir + "/run.sh") << "PATH=" << dir << "/bin:$PATH\n" << line << "\n";
    ASSERT_EQ(std::system(("sh " + dir + "/run.sh").c_str()), 0);
    const std::string args = testing::read_file(dir + "/srun-args");
    EXPECT_NE(args.find("\n" + manifest + "\n"), std::string::npos) << args;
    EXPECT_FALSE(std::ifstream(dir + "/pwned").good()) << "the $(...) in the path ran";
}

TEST(CampaignCli, SubmitWithoutSbatchSaysSo) {
    const std::string dir = testing::fresh_directory("submit_none");
    const std::string command = "PATH=/nonexistent " DUSTGROW_EXECUTABLE
                                " campaign submit --archive " +
                                dir + "/none.h5 2>" + dir + "/err";
    const int raw = std::system(command.c_str());
    EXPECT_EQ(WEXITSTATUS(raw), 1);
    const std::string err = testing::read_file(dir + "/err");
    EXPECT_NE(err.find("sbatch not found"), std::string::npos) << err;
    EXPECT_FALSE(std::ifstream(dir + "/none.h5.slurm-jobs").good());
}

} // namespace
} // namespace dustgrow
