// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow grow` bad input: exit status 2, a message naming the value, and
// nothing already on disk touched.
#include "run_command.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/growth/batch_backend.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace {

using dustgrow::testing::fresh_directory;
using dustgrow::testing::read_file;
using dustgrow::testing::run_dustgrow;

const std::string quick = " --settle-time-s 1e-6 --relax-time-s 1e-6 ";

TEST(GrowCli, BadInputExitsWithStatusTwoAndNamesTheValue) {
    const std::string dir = fresh_directory("grow_cli");
    struct Case {
        std::string arguments;
        const char* must_contain;
    };
    const Case cases[] = {
        {"--n-monomers 1", "--n-monomers = 1 is outside the allowed range [2, 100000]"},
        {"--temperature-K 0", "--temperature-K = 0 is outside the allowed range (0, inf)"},
        {"--temperature-K -5", "--temperature-K = -5 is outside the allowed range (0, inf)"},
        {"--distribution gaussian", "--distribution = gaussian is outside the allowed range "
                                    "{constant, lognormal}"},
        {"--method ballistic", "--method = ballistic is outside the allowed range"},
        {"--dt-factor 0", "--dt-factor = 0 is outside the allowed range (0, inf)"},
        {"--k-ratio 2", "--k-ratio = 2 is outside the allowed range (0, 1]"},
        {"--no-relax", "--no-relax is for --method sticking only"},
        {"--seed -1", "--seed = -1 is outside the allowed range [0, 18446744073709551615]"},
        {"--seed 99999999999999999999999",
         "--seed = 99999999999999999999999 is outside the allowed range [0, "
         "18446744073709551615]"},

        {"--threads 0", "--threads = 0 is outside the allowed range [1, inf)"},
        {"--profile quick", "--profile = quick is outside the allowed range paper, fast"},
        {"--vdw-cutoff-radii 0.5",
         "--vdw-cutoff-radii = 0.5 is outside the allowed range 0 (off) or [1, inf)"},
        {"--approach-tolerance -1",
         "--approach-tolerance = -1 is outside the allowed range [0, 1) (0 = off)"},
        {"--profile fast --dt-factor 0", "--dt-factor = 0 is outside the allowed range"},
    };
    for (const Case& c : cases) {
        const auto r = run_dustgrow("grow --out " + dir + "/a.h5 " + c.arguments + quick);
        EXPECT_EQ(r.status, 2) << c.arguments << ": " << r.err;
        EXPECT_NE(r.err.find(c.must_contain), std::string::npos) << c.arguments << ": " << r.err;
    }
    const auto unwritable = run_dustgrow("grow --n-monomers 3 --out /nonexistent/dir/a.h5" + quick);
    EXPECT_EQ(unwritable.status, 2);
    EXPECT_NE(unwritable.err.find("/nonexistent/dir/a.h5"), std::string::npos) << unwritable.err;
    const auto suffix = run_dustgrow("grow --out " + dir + "/a.dat" + quick);
    EXPECT_EQ(suffix.status, 2);
    EXPECT_NE(suffix.err.find("must end in .h5"), std::string::npos);
    EXPECT_EQ(run_dustgrow("grow --n-monomers 3").status, 2); // --out is required
    const auto engine = run_dustgrow("grow --out " + dir + "/a.h5 --engine gpu" + quick);
    EXPECT_EQ(engine.status, 2) << engine.err;
    EXPECT_NE(engine.err.find("--engine"), std::string::npos) << engine.err;
    // --engine cuda without a usable GPU (or built without CUDA): exit 2, what
    // is missing named, nothing written; never a silent CPU fallback.
    std::string why;
    if (!dustgrow::batch_backend_available(dustgrow::BatchBackend::cuda, why)) {
        const auto cuda = run_dustgrow("grow --out " + dir + "/cuda.h5 --engine cuda" + quick);
        EXPECT_EQ(cuda.status, 2) << cuda.err;
        EXPECT_NE(cuda.err.find("--engine cuda: " + why), std::string::npos) << cuda.err;
        EXPECT_FALSE(std::ifstream(dir + "/cuda.h5").good());
    }
}

TEST(GrowCli, ExistingFilesAreNeverOverwrittenOrMixed) {
    const std::string dir = fresh_directory("grow_existing");
    const std::string out = dir + "/a.h5";
    const auto first = run_dustgrow("grow --method sticking --n-monomers 5 --out " + out + quick);
    ASSERT_EQ(first.status, 0) << first.err;
    const std::string before = read_file(out);
    // Without --resume an existing file is refused.
    const auto again = run_dustgrow("grow --method sticking --n-monomers 5 --out " + out + quick);
    EXPECT_EQ(again.status, 2);
    EXPECT_NE(again.err.find("pass --resume"), std::string::npos) << again.err;
    // --resume with other parameters names the difference.
    const auto other =
        run_dustgrow("grow --method sticking --n-monomers 6 --resume --out " + out + quick);
    EXPECT_EQ(other.status, 2);
    EXPECT_NE(other.err.find("n_monomers = 5"), std::string::npos) << other.err;
    const auto seed = run_dustgrow(
        "grow --method sticking --n-monomers 5 --seed 7 --resume --out " + out + quick);
    EXPECT_EQ(seed.status, 2);
    EXPECT_NE(seed.err.find("seed"), std::string::npos) << seed.err;
    // A foreign file given to --resume.
    const std::string foreign = dir + "/foreign.h5";
    { std::ofstream(foreign) << "not hdf5 at all\n"; }
    const auto corrupt = run_dustgrow("grow --resume --out " + foreign + quick);
    EXPECT_EQ(corrupt.status, 2);
    EXPECT_NE(corrupt.err.find("cannot resume"), std::string::npos) << corrupt.err;
    EXPECT_EQ(read_file(foreign), "not hdf5 at all\n");
    EXPECT_EQ(read_file(out), before);
    // The same options with --resume: already complete, nothing changes.
    const auto done =
        run_dustgrow("grow --method sticking --n-monomers 5 --resume --out " + out + quick);
    EXPECT_EQ(done.status, 0) << done.err;
}

} // namespace

namespace {

// Every run records its profile and knob values; knobs given beside a
// profile win over it, and the profile is then called "custom".
TEST(GrowCli, TheProfileAndItsKnobsAreRecorded) {
    const std::string dir = fresh_directory("grow_profile");
    const std::string base = "grow --n-monomers 3 --settle-time-s 1e-5 --relax-time-s 1e-5 ";
    const auto fast = run_dustgrow(base + "--profile fast --out " + dir + "/fast.h5");
    ASSERT_EQ(fast.status, 0) << fast.err;
    EXPECT_NE(fast.err.find("profile fast: dt_factor 0.01, settle_energy_fraction 0.01"),
              std::string::npos)
        << fast.err;
    EXPECT_NE(fast.err.find("vdw_cutoff_radii 3, approach_tolerance 0.001"), std::string::npos);
    const auto custom =
        run_dustgrow(base + "--profile fast --vdw-cutoff-radii 10 --out " + dir + "/custom.h5");
    ASSERT_EQ(custom.status, 0) << custom.err;
    EXPECT_NE(custom.err.find("profile custom:"), std::string::npos) << custom.err;
    EXPECT_NE(custom.err.find("vdw_cutoff_radii 10,"), std::string::npos) << custom.err;
    const auto paper = run_dustgrow(base + "--out " + dir + "/paper.h5");
    ASSERT_EQ(paper.status, 0) << paper.err;
    EXPECT_NE(paper.err.find("profile paper: dt_factor 0.01, settle_energy_fraction 0,"),
              std::string::npos)
        << paper.err;
    // The file records them too (its parameters are checked on resume: a
    // fast file cannot be continued as a paper run).
    const auto mixed = run_dustgrow(base + "--resume --out " + dir + "/fast.h5");
    EXPECT_EQ(mixed.status, 2) << mixed.err;
}

// Runs that make no progress say so: a hopeless growth (projectiles at
// 1e5 K bounce off) logs its plan and every attempt with its reason, then
// fails naming the attempts; a sequential-sticking growth off a terminal logs
// a line per tenth of the growth, not per monomer.
TEST(GrowCli, AttemptsAndPlansAreLogged) {
    const std::string dir = fresh_directory("grow_log");
    const auto hopeless = run_dustgrow("grow --temperature-K 1e5 --n-monomers 3 --out " + dir +
                                       "/h.h5 --settle-time-s 1e-6 --relax-time-s 1e-6");
    EXPECT_EQ(hopeless.status, 1) << hopeless.err;
    EXPECT_NE(hopeless.err.find("collision 1: dt "), std::string::npos) << hopeless.err;
    EXPECT_NE(hopeless.err.find("the settle window takes"), std::string::npos) << hopeless.err;
    EXPECT_NE(hopeless.err.find("collision 1: attempt 1: "), std::string::npos) << hopeless.err;
    EXPECT_NE(hopeless.err.find("collision 1: attempt 100: "), std::string::npos)
        << hopeless.err.substr(0, 2000);
    EXPECT_NE(hopeless.err.find("100 attempts all ejected a monomer"), std::string::npos)
        << hopeless.err.substr(hopeless.err.size() > 2000 ? hopeless.err.size() - 2000 : 0);
    // What cannot finish is refused before it starts, with the numbers.
    const auto bounded =
        run_dustgrow("grow --n-monomers 3 --max-steps 1000 --out " + dir + "/b.h5" + quick);
    EXPECT_EQ(bounded.status, 2);
    EXPECT_NE(bounded.err.find("--max-steps = 1000 is outside the allowed range >= "),
              std::string::npos)
        << bounded.err;
    EXPECT_NE(bounded.err.find("collision 1 would take up to"), std::string::npos) << bounded.err;
    const auto stiff =
        run_dustgrow("grow --n-monomers 3 --stiffness-const 1e16 --out " + dir + "/k.h5" + quick);
    EXPECT_EQ(stiff.status, 2);
    EXPECT_NE(stiff.err.find("raise --max-steps to run it anyway"), std::string::npos) << stiff.err;
    const auto sticking =
        run_dustgrow("grow --method sticking --n-monomers 300 --no-relax --out " + dir + "/s.h5");
    ASSERT_EQ(sticking.status, 0) << sticking.err;
    std::size_t lines = 0;
    for (const char c : sticking.err) {
        lines += c == '\n';
    }
    EXPECT_LE(lines, 13u) << sticking.err;
    EXPECT_EQ(sticking.err.find("v 0 cm/s"), std::string::npos) << sticking.err;
    EXPECT_NE(sticking.err.find("sticking: 299/299 monomers added"), std::string::npos)
        << sticking.err;
}

// An archive or file on a full disk: the message says so.
TEST(GrowCli, AFullDiskIsNamed) {
    const std::string dir = fresh_directory("grow_full");
    const std::string mount = dir + "/small";
    ASSERT_EQ(std::system(("mkdir -p " + mount).c_str()), 0);
    if (std::system(("mount -t tmpfs -o size=48k tmpfs " + mount + " 2>/dev/null").c_str()) != 0) {
        GTEST_SKIP() << "cannot mount a small tmpfs here (needs root and mount rights)";
    }
    const auto full = run_dustgrow("grow --method sticking --n-monomers 3000 --no-relax --out " +
                                   mount + "/big.h5");
    std::system(("umount " + mount).c_str());
    EXPECT_NE(full.status, 0);
    EXPECT_NE(full.err.find("No space left on device"), std::string::npos) << full.err;
}

// Restartable targets: a frame stored with --trajectory-state continues the
// growth bit for bit (the same parameters), and with another accuracy knob
// draws the same next projectile (the paired single collision of
// accuracy.md). Frames without their state, another growth, a frame with
// nothing after it are refused, naming the option.
TEST(GrowCli, FullStateFramesRestartTheGrowth) {
    const std::string dir = fresh_directory("grow_restart");
    const std::string growth = " --n-monomers 6 --profile fast --distribution lognormal --seed 3";
    ASSERT_EQ(run_dustgrow("grow" + growth + " --trajectory-state --out " + dir + "/a.h5").status,
              0);
    const auto again =
        run_dustgrow("grow" + growth + " --from " + dir + "/a.h5 --frame 2 --out " + dir + "/b.h5");
    ASSERT_EQ(again.status, 0) << again.err;
    const dustgrow::GrowthState a = dustgrow::read_growth_file(dir + "/a.h5");
    const dustgrow::GrowthState b = dustgrow::read_growth_file(dir + "/b.h5");
    ASSERT_EQ(a.particles.size(), b.particles.size());
    for (std::size_t i = 0; i < a.particles.size(); ++i) {
        EXPECT_EQ(a.particles.position(i), b.particles.position(i)) << i;
        EXPECT_EQ(a.particles.velocity(i), b.particles.velocity(i)) << i;
        EXPECT_EQ(a.particles.spin(i), b.particles.spin(i)) << i;
    }
    ASSERT_EQ(a.collisions.size(), b.collisions.size());
    for (std::size_t k = 0; k < a.collisions.size(); ++k) {
        EXPECT_EQ(a.collisions[k].steps, b.collisions[k].steps) << k;
        EXPECT_EQ(a.collisions[k].energy_change_erg, b.collisions[k].energy_change_erg) << k;
        EXPECT_EQ(a.collisions[k].contact_travel_cm, b.collisions[k].contact_travel_cm) << k;
        // From first contact to rest the projectile moves, but by less than
        // the size of the aggregate it sticks to.
        EXPECT_GT(a.collisions[k].contact_travel_cm, 0.0) << k;
        EXPECT_LT(a.collisions[k].contact_travel_cm, 6 * 2e-5) << k;
    }
    ASSERT_TRUE(a.trajectory.at(1).state.has_value());
    // With another time step: the next collision draws what the stored one drew.
    const auto knob =
        run_dustgrow("grow" + growth + " --dt-factor 0.005 --from " + dir +
                     "/a.h5 --frame 2 --stop-after-collisions 3 --out " + dir + "/c.h5");
    ASSERT_EQ(knob.status, 3) << knob.err; // stopped after collision 3, resumable
    const dustgrow::GrowthState c = dustgrow::read_growth_file(dir + "/c.h5");
    ASSERT_EQ(c.collisions.size(), 3u);
    EXPECT_EQ(c.collisions[2].projectile_radius_cm, a.collisions[2].projectile_radius_cm);
    EXPECT_EQ(c.collisions[2].speed_cm_s, a.collisions[2].speed_cm_s);
    EXPECT_EQ(c.collisions[2].offset_1_cm, a.collisions[2].offset_1_cm);
    EXPECT_EQ(c.collisions[2].offset_2_cm, a.collisions[2].offset_2_cm);
    EXPECT_NE(c.collisions[2].steps, a.collisions[2].steps); // the knob did act
    // Refusals.
    ASSERT_EQ(run_dustgrow("grow" + growth + " --trajectory --out " + dir + "/plain.h5").status, 0);
    struct Case {
        std::string arguments;
        const char* says;
    };
    for (const Case& c2 : {
             Case{growth + " --from " + dir + "/plain.h5 --frame 2 --out " + dir + "/x1.h5",
                  "--trajectory-state"},
             Case{" --n-monomers 6 --profile fast --distribution lognormal --seed 4 --from " + dir +
                      "/a.h5 --frame 2 --out " + dir + "/x2.h5",
                  "same growth"},
             Case{growth + " --from " + dir + "/a.h5 --frame 4 --out " + dir + "/x3.h5",
                  "nothing is left"},
             Case{growth + " --from " + dir + "/a.h5 --frame 9 --out " + dir + "/x4.h5",
                  "--frame = 9"},
             Case{growth + " --frame 2 --out " + dir + "/x5.h5", "--from"},
             Case{growth + " --from " + dir + "/a.h5 --frame 2 --out " + dir + "/b.h5",
                  "must not exist"},
         }) {
        const auto r = run_dustgrow("grow" + c2.arguments);
        EXPECT_EQ(r.status, 2) << c2.arguments << ": " << r.err;
        EXPECT_NE(r.err.find(c2.says), std::string::npos) << c2.arguments << ": " << r.err;
    }
    for (const char* name : {"x1.h5", "x2.h5", "x3.h5", "x4.h5", "x5.h5"}) {
        EXPECT_FALSE(std::ifstream(dir + "/" + name).good()) << name;
    }
}

} // namespace
