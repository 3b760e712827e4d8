// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow export` and `dustgrow measure --frames` as a user runs them: the
// files read back by independent readers (ASE, meshio), frames measured as
// the same aggregates written out by hand.
#include "run_command.hpp"

#include "dustgrow/archive/aggregate_file.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace {

using dustgrow::testing::fresh_directory;
using dustgrow::testing::run_bounded;
using dustgrow::testing::run_dustgrow;
using dustgrow::testing::run_dustgrow_bounded;

/// A small aggregate grown with its trajectory (fast profile: seconds).
class ExportCli : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new std::string(fresh_directory("export"));
        const auto r = run_dustgrow_bounded("grow --n-monomers 6 --profile fast --distribution "
                                            "lognormal --seed 3 --trajectory --out " +
                                            *dir_ + "/agg.h5");
        ASSERT_EQ(r.status, 0) << r.out;
    }
    static void TearDownTestSuite() {
        delete dir_;
        dir_ = nullptr;
    }
    static std::string* dir_;
};
std::string* ExportCli::dir_ = nullptr;

TEST_F(ExportCli, FilesReadBackByIndependentReadersEqualTheSource) {
    const std::string d = *dir_;
    for (const std::string& args :
         {"--out " + d + "/agg.xyz", "--out " + d + "/agg.vtk", "--out " + d + "/agg.xdmf",
          "--frames --out " + d + "/frames.xyz", "--frames --out " + d + "/frames.xdmf"}) {
        const auto r = run_dustgrow("export " + d + "/agg.h5 " + args);
        ASSERT_EQ(r.status, 0) << args << ": " << r.err;
    }
    const auto check =
        run_bounded("/usr/bin/python3 " DUSTGROW_SOURCE_DIR "/tests/support/read_exports.py " + d +
                    "/agg.h5 /aggregate " + d + "/agg.xyz " + d + "/agg.vtk " + d + "/agg.xdmf " +
                    d + "/frames.xyz " + d + "/frames.xdmf /trajectory");
    EXPECT_EQ(check.status, 0) << check.out;
}

TEST_F(ExportCli, OneFrameAndTheFormatFromTheExtension) {
    const std::string d = *dir_;
    const auto r = run_dustgrow("export " + d + "/agg.h5 --frame 2 --out " + d + "/f2.vtk");
    ASSERT_EQ(r.status, 0) << r.err;
    const std::string text = dustgrow::testing::read_file(d + "/f2.vtk");
    EXPECT_NE(text.find("POINTS 4 double"), std::string::npos) << text; // 2 + 2 collisions
    const auto none = run_dustgrow("export " + d + "/agg.h5 --frame 99 --out " + d + "/f99.vtk");
    EXPECT_EQ(none.status, 2);
    EXPECT_NE(none.err.find("--frame = 99"), std::string::npos) << none.err;
    EXPECT_NE(none.err.find("collisions 1, 2, 3, 4"), std::string::npos) << none.err;
    EXPECT_FALSE(std::filesystem::exists(d + "/f99.vtk"));
}

TEST_F(ExportCli, BadRequestsAreRefusedAndNothingIsWritten) {
    const std::string d = *dir_;
    {
        std::FILE* f = std::fopen((d + "/pair.txt").c_str(), "w");
        std::fputs("0 0 0 1e-5\n2e-5 0 0 1e-5\n", f);
        std::fclose(f);
    }
    struct Case {
        std::string args;
        std::string says;
    };
    for (const Case& c : {
             Case{d + "/agg.h5 --out " + d + "/x.obj", "--format"},
             Case{d + "/agg.h5 --format ply --out " + d + "/x.ply", "--format = ply"},
             Case{d + "/pair.txt --out " + d + "/x.xdmf", "HDF5"},
             Case{d + "/pair.txt --frames --out " + d + "/x.xyz", "trajectory"},
             Case{d + "/pair.txt --task 0123abcd --out " + d + "/x.xyz", "campaign archive"},
             Case{d + "/agg.h5 --frames --out " + d + "/x.vtk", "one aggregate"},
             Case{d + "/missing.h5 --out " + d + "/x.xyz", "missing.h5"},
             Case{d + "/agg.h5 --out " + d + "/no/such/dir/x.xyz", "x.xyz"},
         }) {
        const auto r = run_dustgrow("export " + c.args);
        EXPECT_EQ(r.status, 2) << c.args << ": " << r.err;
        EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << ": " << r.err;
    }
    for (const char* name : {"x.obj", "x.ply", "x.xdmf", "x.xyz", "x.vtk"}) {
        EXPECT_FALSE(std::filesystem::exists(d + "/" + name)) << name;
    }
    // An existing file is replaced only with --force.
    ASSERT_EQ(run_dustgrow("export " + d + "/pair.txt --out " + d + "/pair.vtk").status, 0);
    const auto again = run_dustgrow("export " + d + "/pair.txt --out " + d + "/pair.vtk");
    EXPECT_EQ(again.status, 2);
    EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
    EXPECT_EQ(run_dustgrow("export " + d + "/pair.txt --out " + d + "/pair.vtk --force").status, 0);
}

// Every frame measured by --frames equals the same positions and radii
// written out as a text file and measured as such.
TEST_F(ExportCli, MeasureFramesMeasuresEveryStoredCollision) {
    const std::string d = *dir_;
    const auto frames =
        run_dustgrow("measure --frames --csv --metrics anc,p_fes,p_gcs " + d + "/agg.h5");
    ASSERT_EQ(frames.status, 0) << frames.err;
    const dustgrow::GrowthState state = dustgrow::read_growth_file(d + "/agg.h5");
    ASSERT_EQ(state.trajectory.size(), 4u);
    std::size_t line_start = frames.out.find('\n') + 1;
    EXPECT_EQ(frames.out.substr(0, line_start),
              "file,task,collision,n_monomers,r_eff_cm,anc,anc_radius_cm,anc_reason,p_fes,"
              "p_fes_radius_cm,p_fes_reason,p_gcs,p_gcs_radius_cm,p_gcs_reason\n");
    for (const dustgrow::TrajectoryFrame& frame : state.trajectory) {
        const std::string text = d + "/frame" + std::to_string(frame.collision) + ".txt";
        std::FILE* f = std::fopen(text.c_str(), "w");
        for (std::size_t i = 0; i < frame.radii_cm.size(); ++i) {
            std::fprintf(f, "%.17g %.17g %.17g %.17g\n", frame.positions_cm[3 * i],
                         frame.positions_cm[3 * i + 1], frame.positions_cm[3 * i + 2],
                         frame.radii_cm[i]);
        }
        std::fclose(f);
        const auto one = run_dustgrow("measure --csv --metrics anc,p_fes,p_gcs " + text);
        ASSERT_EQ(one.status, 0) << one.err;
        const std::string want = one.out.substr(one.out.find('\n') + 1);
        const std::size_t end = frames.out.find('\n', line_start);
        const std::string got = frames.out.substr(line_start, end + 1 - line_start);
        line_start = end + 1;
        // file,task,collision, then the same columns as the text file's row
        const std::string prefix = d + "/agg.h5,," + std::to_string(frame.collision) + ",";
        ASSERT_EQ(got.substr(0, prefix.size()), prefix) << got;
        EXPECT_EQ(got.substr(prefix.size()), want.substr(want.find(',') + 1))
            << "collision " << frame.collision;
    }
    // Frames of a file without a trajectory, a task of a file that is no archive.
    ASSERT_EQ(
        run_dustgrow_bounded("grow --n-monomers 3 --profile fast --out " + d + "/plain.h5").status,
        0);
    const auto none = run_dustgrow("measure --frames " + d + "/plain.h5");
    EXPECT_EQ(none.status, 2);
    EXPECT_NE(none.err.find("no trajectory"), std::string::npos) << none.err;
    const auto task = run_dustgrow("measure --task 0123abcd " + d + "/plain.h5");
    EXPECT_EQ(task.status, 2);
    EXPECT_NE(task.err.find("--task = 0123abcd"), std::string::npos) << task.err;
}

} // namespace
