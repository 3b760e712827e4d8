// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow collide` as a user runs it: exit statuses, messages, JSON keys.
#include "run_command.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <regex>
#include <string>
#include <vector>

namespace {

using Invocation = dustgrow::testing::Invocation;

Invocation run(const std::string& arguments) {
    return dustgrow::testing::run_dustgrow(arguments);
}

TEST(CollideCli, JsonHasExactlyTheDocumentedKeys) {
    const Invocation r = run("collide --json --hamaker-erg 0 --mu-slide 0 --mu-roll 0");
    ASSERT_EQ(r.status, 0) << r.err;
    const std::regex key("\"([a-z_]+)\":");
    std::vector<std::string> keys;
    for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), key);
         it != std::sregex_iterator(); ++it) {
        keys.push_back((*it)[1]);
    }
    const std::vector<std::string> expected = {"profile",
                                               "dt_factor",
                                               "hysteresis",
                                               "friction",
                                               "dt_s",
                                               "steps",
                                               "k_in_dyn_cm",
                                               "k_out_dyn_cm",
                                               "outcome",
                                               "restitution",
                                               "final_overlap_cm",
                                               "max_overlap_cm",
                                               "energy_initial_erg",
                                               "energy_final_erg",
                                               "energy_drift_rel"};
    EXPECT_EQ(keys, expected);
    EXPECT_NE(r.out.find("\"outcome\": \"separated\""), std::string::npos);
    // Restitution √0.4 of the paper's k-ratio.
    const std::smatch m = [&] {
        std::smatch match;
        std::regex_search(r.out, match, std::regex("\"restitution\": ([0-9.e-]+)"));
        return match;
    }();
    ASSERT_EQ(m.size(), 2u);
    EXPECT_NEAR(std::stod(m[1]), 0.632456, 1e-3);
}

TEST(CollideCli, TableAndStuckOutcome) {
    const Invocation r = run("collide --time-s 2e-6");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("outcome"), std::string::npos);
    EXPECT_NE(r.out.find("stuck"), std::string::npos);
    EXPECT_NE(r.out.find("restitution        null"), std::string::npos);
}

TEST(CollideCli, BadInputExitsWithStatusTwoAndNamesTheValue) {
    struct Case {
        const char* arguments;
        const char* must_contain;
    };
    const Case cases[] = {
        {"--r1-cm -1e-5", "--r1-cm = -1e-05 is outside the allowed range (0, inf)"},
        {"--r2-cm 0", "--r2-cm = 0 is outside the allowed range (0, inf)"},
        {"--mu-slide -0.1", "--mu-slide = -0.1 is outside the allowed range [0, inf)"},
        {"--mu-roll -1", "--mu-roll = -1 is outside the allowed range [0, inf)"},
        {"--hamaker-erg -4.7e-12", "--hamaker-erg = -4.7e-12 is outside the allowed range"},
        {"--k-ratio 0", "--k-ratio = 0 is outside the allowed range (0, 1]"},
        {"--k-ratio 1.5", "--k-ratio = 1.5 is outside the allowed range (0, 1]"},
        {"--dt-factor 0", "--dt-factor = 0 is outside the allowed range (0, inf)"},
        {"--dt-factor -0.01", "--dt-factor = -0.01 is outside the allowed range (0, inf)"},
        {"--stiffness-const 0", "--stiffness-const = 0 is outside the allowed range"},
        {"--speed-cm-s -1", "--speed-cm-s = -1 is outside the allowed range [0, inf)"},
        {"--time-s 0", "--time-s = 0 is outside the allowed range (0, inf)"},
        {"--threads 0", "--threads = 0 is outside the allowed range [1, inf)"},
        {"--impact-parameter-cm 1", "--impact-parameter-cm = 1 is outside the allowed range"},
        {"--no-such-option", "--no-such-option"},
        {"--r1-cm abc", "abc"},
    };
    for (const Case& c : cases) {
        const Invocation r = run(std::string("collide ") + c.arguments);
        EXPECT_EQ(r.status, 2) << c.arguments;
        EXPECT_NE(r.err.find(c.must_contain), std::string::npos) << c.arguments << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.arguments << ": " << r.err;
        EXPECT_TRUE(r.out.empty()) << c.arguments;
    }
}

TEST(CollideCli, HelpAndVersion) {
    const Invocation help = run("collide --help");
    EXPECT_EQ(help.status, 0);
    EXPECT_NE(help.out.find("--impact-parameter-cm"), std::string::npos);
    const Invocation version = run("--version");
    EXPECT_EQ(version.status, 0);
    EXPECT_NE(version.out.find("dustgrow"), std::string::npos);
    EXPECT_EQ(run("").status, 2); // a subcommand is required
}

} // namespace
