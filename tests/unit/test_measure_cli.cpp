// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow measure` as a user runs it.
#include "run_command.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <string>

namespace {

using dustgrow::testing::fresh_directory;
using dustgrow::testing::run_dustgrow;

const std::string bam16 =
    dustgrow::testing::shared_directory() + "/reference/ddscat/BAM2.16.1.targ";

#define REQUIRE_REFERENCE_DATA()                                                                   \
    if (dustgrow::testing::shared_directory().empty()) {                                           \
        GTEST_SKIP() << "reference data ../shared/reference not found (set DUSTGROW_SHARED_DIR)";  \
    }

TEST(MeasureCli, JsonHasTheDocumentedShape) {
    REQUIRE_REFERENCE_DATA();
    const auto r = run_dustgrow("measure --json " + bam16);
    ASSERT_EQ(r.status, 0) << r.err;
    for (const char* key :
         {"\"file\": ", "\"n_monomers\": 16", "\"r_eff_cm\": ", "\"metrics\": {",
          "\"anc\": {\"value\": 5.25", "\"fractal_dim\": {", "\"box_counts\": [1, ", "\"p_abc\": {",
          "\"alpha\": [1.7098", "\"p_kbm\": {", "\"p_fes\": {", "\"p_fee\": {", "\"p_ch\": {",
          "\"p_gcs\": {", "\"S_cm2\": ", "\"radius_cm\": "}) {
        EXPECT_NE(r.out.find(key), std::string::npos) << key << "\n" << r.out;
    }
    EXPECT_EQ(r.out.front(), '[');
}

/// Two touching unit spheres as an `x y z r` file.
std::string pair_file(const std::string& dir) {
    const std::string path = dir + "/pair.txt";
    std::ofstream(path) << "# two touching spheres\n0 0 0 1\n2 0 0 1\n";
    return path;
}

TEST(MeasureCli, CsvTableAndSelection) {
    const std::string pair = pair_file(fresh_directory("measure_csv"));
    const auto csv = run_dustgrow("measure --csv --metrics anc,p_fes " + pair + " " + pair);
    ASSERT_EQ(csv.status, 0) << csv.err;
    EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), 3);
    EXPECT_EQ(
        csv.out.substr(0, csv.out.find('\n')),
        "file,n_monomers,r_eff_cm,anc,anc_radius_cm,anc_reason,p_fes,p_fes_radius_cm,p_fes_reason");
    // N = 2, r_eff = 2^(1/3), ANC = 1, P_fes = 3/4 with R = 2.
    EXPECT_TRUE(std::regex_search(
        csv.out, std::regex(R"(pair\.txt,2,1\.2599\d*,1,,,0\.7(5|49999\d*),2,\n)")))
        << csv.out;
    const auto table = run_dustgrow("measure --metrics p_gcs --gcs-method grid " + pair);
    ASSERT_EQ(table.status, 0) << table.err;
    EXPECT_NE(table.out.find("p_gcs"), std::string::npos);
    EXPECT_EQ(table.out.find("p_fee"), std::string::npos); // only what was asked
}

TEST(MeasureCli, BadInputExitsWithStatusTwo) {
    const std::string dir = fresh_directory("measure_cli");
    const std::string pair = pair_file(dir);
    { std::ofstream(dir + "/empty.txt") << ""; }
    { std::ofstream(dir + "/nan.txt") << "0 0 0 1\n1 nan 0 1\n"; }
    { std::ofstream(dir + "/negative.txt") << "0 0 0 -1\n"; }
    struct Case {
        std::string arguments;
        const char* must_contain;
    };
    const Case cases[] = {
        {"--metrics anc,p_xyz " + pair, "p_xyz"},
        {dir + "/missing.h5", "missing.h5"},
        {dir + "/empty.txt", "no monomers"},
        {dir + "/nan.txt", "not finite"},
        {dir + "/negative.txt", "not positive"},
        {"--points-fee 2 " + pair, "--points-fee = 2 is outside the allowed range [4, inf)"},
        {"--gcs-method raster " + pair, "--gcs-method = raster"},
        {"--inertia mass " + pair, "--inertia = mass"},
        {"", "files"},
    };
    for (const Case& c : cases) {
        const auto r = run_dustgrow("measure " + c.arguments);
        EXPECT_EQ(r.status, 2) << c.arguments << ": " << r.err;
        EXPECT_NE(r.err.find(c.must_contain), std::string::npos) << c.arguments << ": " << r.err;
    }
}

TEST(MeasureCli, CheckpointsAreRefusedUnlessAsked) {
    const std::string dir = fresh_directory("measure_checkpoint");
    const std::string file = dir + "/partial.h5";
    const auto grow =
        run_dustgrow("grow --method sticking --n-monomers 20 --stop-after-collisions 5 "
                     "--out " +
                     file);
    ASSERT_EQ(grow.status, 3) << grow.err;
    const auto refused = run_dustgrow("measure " + file);
    EXPECT_EQ(refused.status, 2);
    EXPECT_NE(refused.err.find("is a checkpoint (status 'growing')"), std::string::npos)
        << refused.err;
    const auto allowed = run_dustgrow("measure --allow-checkpoints --metrics anc " + file);
    EXPECT_EQ(allowed.status, 0) << allowed.err;
    EXPECT_NE(allowed.out.find("6 monomers"), std::string::npos) << allowed.out;
}

// What no growth can produce is refused, naming the pair and the overlap
// (coincident centres; an overlap beyond 0.5 r_min), unless asked to measure
// foreign data anyway; the bound of the fractal dimension makes a two-monomer
// set with radii 1e7 apart end at once, with the metric undefined.
TEST(MeasureCli, ImpossibleAggregatesAndUnboundedMetrics) {
    const std::string dir = fresh_directory("measure_impossible");
    std::ofstream(dir + "/coincident.txt") << "0 0 0 1e-5\n0 0 0 1e-5\n";
    std::ofstream(dir + "/overlap.txt") << "0 0 0 1e-5\n1e-5 0 0 1e-5\n";
    const auto coincident = run_dustgrow("measure " + dir + "/coincident.txt");
    EXPECT_EQ(coincident.status, 2);
    EXPECT_NE(coincident.err.find("monomers 0 and 1 = coincident centres"), std::string::npos)
        << coincident.err;
    const auto overlap = run_dustgrow("measure " + dir + "/overlap.txt");
    EXPECT_EQ(overlap.status, 2);
    EXPECT_NE(overlap.err.find("overlap 1e-05 cm (1 r_min)"), std::string::npos) << overlap.err;
    EXPECT_NE(overlap.err.find("--allow-overlaps"), std::string::npos) << overlap.err;
    const auto anyway =
        run_dustgrow("measure --allow-overlaps --metrics anc " + dir + "/overlap.txt");
    EXPECT_EQ(anyway.status, 0) << anyway.err;

    std::ofstream(dir + "/span.txt") << "0 0 0 1e-5\n1.0000001e-5 0 0 1e-12\n";
    const auto span = run_dustgrow("measure --json --metrics fractal_dim " + dir + "/span.txt");
    EXPECT_EQ(span.status, 0) << span.err;
    EXPECT_NE(span.out.find("\"value\": null"), std::string::npos) << span.out;
    EXPECT_NE(span.out.find("max_box_tests_per_level"), std::string::npos) << span.out;
}

// Values out of range are refused with the range, never silently changed.
TEST(MeasureCli, OutOfRangeValuesAreRefused) {
    const std::string dir = fresh_directory("measure_ranges");
    std::ofstream(dir + "/a.txt") << "0 0 0 1e-5\n2e-5 0 0 1e-5\n";
    std::ofstream(dir + "/huge.txt") << "0 0 0 1e-5\n1e400 0 0 1e-5\n";
    const auto twice = run_dustgrow("measure --metrics anc,anc " + dir + "/a.txt");
    EXPECT_EQ(twice.status, 2);
    EXPECT_NE(twice.err.find("anc is listed twice"), std::string::npos) << twice.err;
    const auto huge = run_dustgrow("measure " + dir + "/huge.txt");
    EXPECT_EQ(huge.status, 2);
    EXPECT_NE(huge.err.find("'1e400' is outside the range of a double"), std::string::npos)
        << huge.err;
    for (const std::string seed : {"-1", "99999999999999999999999", "1.5", "+3", "0x10"}) {
        const auto bad = run_dustgrow("measure --seed " + seed + " " + dir + "/a.txt");
        EXPECT_EQ(bad.status, 2) << seed;
        EXPECT_NE(bad.err.find("--seed = " + seed +
                               " is outside the allowed range [0, "
                               "18446744073709551615]"),
                  std::string::npos)
            << bad.err;
    }
    const auto largest =
        run_dustgrow("measure --metrics anc --seed 18446744073709551615 " + dir + "/a.txt");
    EXPECT_EQ(largest.status, 0) << largest.err;
}

// A file that is not one: an HDF5 file of another program (h5py writes its
// string attributes as variable-length strings) and a dustgrow file whose
// HDF5 header was overwritten are named as such, without binary junk.
TEST(MeasureCli, ForeignAndDamagedFilesAreNamed) {
    const std::string dir = fresh_directory("measure_foreign");
    const std::string h5py = dir + "/h5py.h5";
    const int written =
        std::system(("/usr/bin/python3 -c \"import h5py; f = h5py.File('" + h5py +
                     "', 'w'); f.attrs['format'] = 'something else'; f['x'] = [1.0]\" 2>/dev/null")
                        .c_str());
    if (written == 0) {
        const auto r = run_dustgrow("measure " + h5py);
        EXPECT_EQ(r.status, 2);
        EXPECT_NE(r.err.find("not a dustgrow aggregate file"), std::string::npos) << r.err;
    } else {
        ADD_FAILURE() << "h5py is missing (tools/install-deps --tools installs it)";
    }
    const std::string grown = dir + "/grown.h5";
    ASSERT_EQ(run_dustgrow("grow --method sticking --n-monomers 5 --out " + grown).status, 0);
    std::string bytes = dustgrow::testing::read_file(grown);
    for (std::size_t k = 0; k < 64; ++k) {
        bytes[k] = static_cast<char>(0x11 * k + 1);
    }
    std::ofstream(dir + "/damaged.h5", std::ios::binary) << bytes;
    const auto damaged = run_dustgrow("measure " + dir + "/damaged.h5");
    EXPECT_EQ(damaged.status, 2);
    EXPECT_NE(damaged.err.find("binary content at byte"), std::string::npos) << damaged.err;
    EXPECT_LT(damaged.err.size(), 400u) << damaged.err;
}

} // namespace
