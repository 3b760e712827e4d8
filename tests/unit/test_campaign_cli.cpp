// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow campaign validate` and `submit` (without running a campaign):
// groups and counts, the rendered job script, chaining through a stand-in
// sbatch, a clear error without sbatch.
#include "run_command.hpp"

#include <gtest/gtest.h>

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
