// SPDX-License-Identifier: GPL-3.0-or-later
// The campaign ledger: replay, torn tails, corruption, crash accounting; the
// binary encoding of results.
#include "run_command.hpp"

#include "dustgrow/archive/campaign_archive.hpp"
#include "dustgrow/campaign/ledger.hpp"
#include "dustgrow/campaign/manifest.hpp"
#include "dustgrow/campaign/serialize.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

namespace dustgrow::campaign {
namespace {

TaskRecord sample_record(std::uint64_t id) {
    TaskRecord t;
    t.coordinates = {GrowthMethod::collision, RadiusDistribution::lognormal, 300.0, 5, 2};
    t.seed = 0xfeedfacecafebeefULL;
    t.parameters_text = "a = 1\nb = 2\n";
    TaskResult& r = t.result;
    r.task_id = id;
    r.positions_cm = {
        0.1, -0.0, 1e-300, std::numeric_limits<double>::denorm_min(), 2.5, 3, 4, 5, 6, 7, 8, 9,
        10,  11,   12};
    r.radii_cm = {1e-5, 2e-5, 3e-5, 4e-5, 5e-5};
    r.metrics.push_back({Metric::p_fes, 0.123456789012345678, "", 4.5e-5});
    r.metrics.push_back({Metric::p_ch, std::nullopt, "Qhull precision error", std::nullopt});
    r.collisions = 3;
    r.misses = 4;
    r.ejections = 1;
    r.dt_retries = 2;
    r.steps = 123456789012ULL;
    r.retried_steps = 4567;
    r.discarded_steps = 890;
    r.rigid_approach_steps = 77;
    r.growth_wall_s = 1.5;
    r.metrics_wall_s = 0.25;
    return t;
}

void expect_equal(const TaskRecord& a, const TaskRecord& b) {
    EXPECT_EQ(a.coordinates.method, b.coordinates.method);
    EXPECT_EQ(a.coordinates.distribution, b.coordinates.distribution);
    EXPECT_EQ(a.coordinates.temperature_K, b.coordinates.temperature_K);
    EXPECT_EQ(a.coordinates.n_monomers, b.coordinates.n_monomers);
    EXPECT_EQ(a.coordinates.replica, b.coordinates.replica);
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.parameters_text, b.parameters_text);
    EXPECT_EQ(a.result.task_id, b.result.task_id);
    ASSERT_EQ(a.result.positions_cm.size(), b.result.positions_cm.size());
    for (std::size_t i = 0; i < a.result.positions_cm.size(); ++i) {
        EXPECT_EQ(std::signbit(a.result.positions_cm[i]), std::signbit(b.result.positions_cm[i]));
        EXPECT_EQ(a.result.positions_cm[i], b.result.positions_cm[i]);
    }
    EXPECT_EQ(a.result.radii_cm, b.result.radii_cm);
    ASSERT_EQ(a.result.metrics.size(), b.result.metrics.size());
    for (std::size_t i = 0; i < a.result.metrics.size(); ++i) {
        EXPECT_EQ(a.result.metrics[i].metric, b.result.metrics[i].metric);
        EXPECT_EQ(a.result.metrics[i].value, b.result.metrics[i].value);
        EXPECT_EQ(a.result.metrics[i].reason, b.result.metrics[i].reason);
        EXPECT_EQ(a.result.metrics[i].radius_cm, b.result.metrics[i].radius_cm);
    }
    EXPECT_EQ(a.result.steps, b.result.steps);
    EXPECT_EQ(a.result.retried_steps, b.result.retried_steps);
    EXPECT_EQ(a.result.discarded_steps, b.result.discarded_steps);
    EXPECT_EQ(a.result.rigid_approach_steps, b.result.rigid_approach_steps);
    EXPECT_EQ(a.result.growth_wall_s, b.result.growth_wall_s);
}

TEST(Serialize, RecordRoundTripIsExact) {
    const TaskRecord t = sample_record(42);
    ByteWriter out;
    encode(out, t);
    ByteReader in(out.bytes());
    expect_equal(decode_task_record(in), t);
    EXPECT_TRUE(in.at_end());
    // Every truncation is detected, but for the record without its last
    // field (rigid_approach_steps, appended later): a record written before
    // it existed, read with 0 there.
    const std::size_t older = out.bytes().size() - sizeof(std::uint64_t);
    for (std::size_t cut = 0; cut < out.bytes().size(); cut += 7) {
        if (cut == older) {
            continue;
        }
        ByteReader partial(std::string_view(out.bytes()).substr(0, cut));
        EXPECT_THROW(decode_task_record(partial), Error) << cut;
    }
    ByteReader old_record(std::string_view(out.bytes()).substr(0, older));
    TaskRecord expected = t;
    expected.result.rigid_approach_steps = 0;
    expect_equal(decode_task_record(old_record), expected);
    EXPECT_TRUE(old_record.at_end());
}

TEST(Ledger, ReplaysWhatWasRecorded) {
    const std::string dir = testing::fresh_directory("ledger_replay");
    const std::string path = dir + "/c.ledger";
    {
        Ledger ledger = Ledger::open(path, "physics\n", "demo");
        ledger.record_run("manifest", "m.toml", 3);
        ledger.record_started(1, 2);
        ledger.record_started(2, 3);
        ledger.record_finished(sample_record(1));
        ledger.record_stopped(2);
    }
    const LedgerState s = Ledger::read(path);
    EXPECT_EQ(s.physics_text, "physics\n");
    EXPECT_EQ(s.campaign_name, "demo");
    EXPECT_EQ(s.last_manifest_text, "manifest");
    EXPECT_EQ(s.runs, 1u);
    EXPECT_EQ(s.records, 6u);
    ASSERT_EQ(s.results.count(1), 1u);
    expect_equal(s.results.at(1), sample_record(1));
    EXPECT_EQ(s.starts.at(2), 1u);
    EXPECT_TRUE(s.stalls.empty()); // task 2 was stopped, not interrupted
}

// A start without an end is a job death while the task ran: a stall (a
// retry used) before its first checkpoint, an interruption (no retry) after.
TEST(Ledger, StartsWithoutAnEndAreStallsOrInterruptions) {
    const std::string dir = testing::fresh_directory("ledger_crash");
    const std::string path = dir + "/c.ledger";
    {
        Ledger ledger = Ledger::open(path, "p", "c");
        ledger.record_run("m", "s", 1);
        ledger.record_started(7, 0); // then the run dies
    }
    {
        Ledger ledger = Ledger::open(path, "p", "c");
        EXPECT_EQ(ledger.state().stalls.at(7), 1u);
        ledger.record_run("m", "s", 1);
        ledger.record_started(7, 0); // dies again
    }
    {
        Ledger ledger = Ledger::open(path, "p", "c");
        ledger.record_run("m", "s", 1);
        ledger.record_started(7, 0);
        ledger.record_progress(7, 3); // a checkpoint, then the job is killed
    }
    const LedgerState s = Ledger::read(path);
    EXPECT_EQ(s.stalls.at(7), 2u); // the kill after progress costs no retry
    EXPECT_EQ(s.interruptions.at(7), 1u);
    EXPECT_EQ(s.starts.at(7), 3u);
}

TEST(Ledger, TornTailIsCutAndCorruptionIsRefused) {
    const std::string dir = testing::fresh_directory("ledger_torn");
    const std::string path = dir + "/c.ledger";
    {
        Ledger ledger = Ledger::open(path, "p", "c");
        ledger.record_run("m", "s", 1);
        ledger.record_finished(sample_record(5));
    }
    const std::string whole = testing::read_file(path);
    // Every torn length of the last record: replayed without it, then cut.
    const LedgerState full = Ledger::read(path);
    for (std::size_t cut = 1; cut < 40; cut += 3) {
        std::ofstream(path, std::ios::binary | std::ios::trunc)
            << whole.substr(0, whole.size() - cut);
        const LedgerState torn = Ledger::read(path);
        EXPECT_EQ(torn.results.size(), 0u) << cut;
        EXPECT_EQ(torn.records, full.records - 1) << cut;
        Ledger reopened = Ledger::open(path, "p", "c");
        EXPECT_GT(reopened.state().repaired_bytes, 0u);
        reopened.record_finished(sample_record(5));
        EXPECT_EQ(Ledger::read(path).results.size(), 1u) << cut;
        std::ofstream(path, std::ios::binary | std::ios::trunc) << whole;
    }
    // A flipped byte in the middle (more records after it): refused, file kept.
    std::string corrupt = whole;
    corrupt[20] = static_cast<char>(corrupt[20] ^ 0x5a);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << corrupt;
    EXPECT_THROW(Ledger::open(path, "p", "c"), Error);
    EXPECT_EQ(testing::read_file(path), corrupt);
    // A foreign file.
    std::ofstream(path, std::ios::binary | std::ios::trunc) << "hello, world\n";
    EXPECT_THROW(Ledger::read(path), Error);
}

} // namespace
} // namespace dustgrow::campaign

namespace dustgrow::campaign {
namespace {

// A paper-sized summary (hundreds of groups) is beyond HDF5's 64 KiB limit
// for compact attributes; the archive keeps it in datasets. Trajectories
// round-trip.
TEST(CampaignArchive, LargeSummaryAndTrajectoryRoundTrip) {
    const std::string dir = testing::fresh_directory("archive_large");
    Summary summary;
    for (std::uint32_t n = 2; n < 400; ++n) {
        for (const Metric metric : all_metrics) {
            GroupStatistic g;
            g.group = {GrowthMethod::collision, RadiusDistribution::lognormal, n, 300.0};
            g.metric = metric;
            g.n = 30;
            g.mean = 0.5 + 1e-3 * n;
            g.sd = 0.01;
            g.se = 0.01 / std::sqrt(30.0);
            summary.groups.push_back(g);
        }
    }
    summary.tasks = 1;
    ASSERT_GT(summary_json(summary).size(), 65536u);
    TaskRecord record = sample_record(9);
    record.result.trajectory.push_back({1, {0, 0, 0, 1, 1, 1}, {1e-5, 1e-5}});
    record.result.trajectory.push_back({2, {0, 0, 0, 1, 1, 1, 2, 2, 2}, {1e-5, 1e-5, 1e-5}});
    CampaignHeader header;
    header.campaign_name = "large";
    header.manifest_text = "[campaign]\nname = \"large\"\n";
    header.physics_text = "p\n";
    header.tasks_total = 1;
    const std::string path = dir + "/large.h5";
    write_campaign_archive(path, header, {&record}, summary);
    const CampaignArchive a = read_campaign_archive(path);
    ASSERT_EQ(a.tasks.size(), 1u);
    expect_equal(a.tasks[0], record);
    ASSERT_EQ(a.tasks[0].result.trajectory.size(), 2u);
    EXPECT_EQ(a.tasks[0].result.trajectory[1].positions_cm,
              record.result.trajectory[1].positions_cm);
    EXPECT_EQ(a.header.physics_text, "p\n");
}

} // namespace
} // namespace dustgrow::campaign

namespace dustgrow::campaign {
namespace {

// The committed N = 30 reproduction campaign (docs/results) was made before
// later knobs (the rigid approach) existed: its stored manifest must still
// give the physics text it stores, or `campaign run` would refuse to resume it.
TEST(CampaignArchive, TheCommittedCampaignStillResumesWithThisCode) {
    const std::string path = std::string(DUSTGROW_SOURCE_DIR) + "/docs/results/paper-n30.h5";
    const CampaignArchive archive = read_campaign_archive(path);
    const Manifest manifest =
        parse_manifest(archive.header.manifest_text, archive.header.manifest_source);
    // What the runner compares (runner.cpp, campaign_identity_text).
    EXPECT_EQ(campaign_physics_text(manifest) + "campaign_seed = " + std::to_string(manifest.seed) +
                  "\n",
              archive.header.physics_text);
    // A knob switched on does enter it.
    Manifest rigid = manifest;
    rigid.physics.rigid_approach_radii = 2.0;
    EXPECT_NE(campaign_physics_text(rigid).find("rigid_approach_radii = 2\n"), std::string::npos);
}

} // namespace
} // namespace dustgrow::campaign
