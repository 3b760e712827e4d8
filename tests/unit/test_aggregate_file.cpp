// SPDX-License-Identifier: GPL-3.0-or-later
// The aggregate file and the text format: round trips, atomic replacement,
// and clear errors for foreign, corrupt and invalid files.
#include "dustgrow/archive/aggregate_file.hpp"

#include "run_command.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstring>
#include <dirent.h>
#include <fstream>

namespace dustgrow {
namespace {

/// A small sticking aggregate with a few collisions and a contact history.
GrowthState small_state() {
    GrowthParameters p;
    p.method = GrowthMethod::sticking;
    p.distribution = RadiusDistribution::lognormal;
    p.n_monomers = 7;
    p.seed = 99;
    p.relax = false;
    GrowthState state = start_growth(p);
    GrowthControl control;
    control.record_trajectory = true;
    EXPECT_EQ(continue_growth(state, control), GrowthStatus::complete);
    state.contacts.push_back({0, 3, 1.9e-5, true, 3.5e-8});
    state.contacts.push_back({2, 5, 2.1e-5, false, 1.25e-8});
    state.particles.fx[1] = 1.5e-7;
    state.particles.tz[4] = -2.5e-13;
    state.relax_steps_done = 12345;
    state.relax_wall_s = 1.25;
    state.relax_retried_steps = 777;
    state.relax_energy = {-1.0e-11, -1.5e-11, -1.4e-11, 2.5e-17, 1.5e-17, 3.5e-23, 1.25e-23};
    for (CollisionRecord& r : state.collisions) {
        r.retried_steps = 1000 + r.index;
        r.discarded_steps = 2000 + r.index;
        r.energy_rise_erg = 1e-18 * r.index;
        r.energy_window_rise_erg = 0.5e-18 * r.index;
        r.rigid_approach_steps = r.index == 2 ? 0 : 300 + r.index;
        r.rigid_approach_s = 1e-6 * r.index;
    }
    return state;
}

bool same_bits(const AlignedVector& a, const AlignedVector& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(AggregateFile, RoundTripIsExact) {
    const std::string dir = testing::fresh_directory("roundtrip");
    const GrowthState state = small_state();
    write_growth_file(dir + "/a.h5", state, {2, 3.5});
    const GrowthState back = read_growth_file(dir + "/a.h5");
    EXPECT_EQ(canonical_text(back.parameters), canonical_text(state.parameters));
    EXPECT_EQ(back.parameters.seed, state.parameters.seed);
    EXPECT_EQ(back.phase, state.phase);
    const ParticleState& a = state.particles;
    const ParticleState& b = back.particles;
    for (const auto member : {&ParticleState::x, &ParticleState::y, &ParticleState::z,
                              &ParticleState::vx, &ParticleState::wz, &ParticleState::radius_cm,
                              &ParticleState::mass_g, &ParticleState::fx, &ParticleState::tz}) {
        EXPECT_TRUE(same_bits(a.*member, b.*member));
    }
    ASSERT_EQ(back.contacts.size(), 2u);
    EXPECT_EQ(back.contacts[1].b, 5u);
    EXPECT_EQ(back.contacts[0].loading, true);
    EXPECT_EQ(back.contacts[1].distance_cm, 2.1e-5);
    EXPECT_EQ(back.contacts[0].elastic_dyn, 3.5e-8);
    EXPECT_EQ(back.contacts[1].elastic_dyn, 1.25e-8);
    EXPECT_EQ(back.parameters.physics.model_revision, current_model_revision);
    EXPECT_EQ(back.parameters.physics.hysteresis, Hysteresis::clamped);
    EXPECT_EQ(back.relax_retried_steps, 777u);
    EXPECT_EQ(back.relax_energy.start_erg, -1.0e-11);
    EXPECT_EQ(back.relax_energy.minimum_erg, -1.5e-11);
    EXPECT_EQ(back.relax_energy.last_erg, -1.4e-11);
    EXPECT_EQ(back.relax_energy.largest_rise_erg, 2.5e-17);
    EXPECT_EQ(back.relax_energy.largest_window_rise_erg, 1.5e-17);
    EXPECT_EQ(back.relax_energy.rounding_work_erg, 3.5e-23);
    EXPECT_EQ(back.relax_energy.rounding_work_at_minimum_erg, 1.25e-23);
    ASSERT_EQ(back.collisions.size(), state.collisions.size());
    for (std::size_t k = 0; k < state.collisions.size(); ++k) {
        EXPECT_EQ(back.collisions[k].projectile_radius_cm,
                  state.collisions[k].projectile_radius_cm);
        EXPECT_EQ(back.collisions[k].offset_2_cm, state.collisions[k].offset_2_cm);
        EXPECT_EQ(back.collisions[k].misses, state.collisions[k].misses);
        EXPECT_EQ(back.collisions[k].retried_steps, state.collisions[k].retried_steps);
        EXPECT_EQ(back.collisions[k].discarded_steps, state.collisions[k].discarded_steps);
        EXPECT_EQ(back.collisions[k].energy_rise_erg, state.collisions[k].energy_rise_erg);
        EXPECT_EQ(back.collisions[k].energy_window_rise_erg,
                  state.collisions[k].energy_window_rise_erg);
        EXPECT_EQ(back.collisions[k].rigid_approach_steps,
                  state.collisions[k].rigid_approach_steps);
        EXPECT_EQ(back.collisions[k].rigid_approach_s, state.collisions[k].rigid_approach_s);
        EXPECT_EQ(back.collisions[k].index, k + 1);
    }
    EXPECT_EQ(back.relax_steps_done, 12345u);
    ASSERT_EQ(back.trajectory.size(), state.trajectory.size());
    EXPECT_EQ(back.trajectory.back().positions_cm, state.trajectory.back().positions_cm);
    // The reader every later command uses gives the same monomers.
    const Aggregate aggregate = load_aggregate(dir + "/a.h5");
    EXPECT_EQ(aggregate.format, "dustgrow-hdf5");
    ASSERT_EQ(aggregate.radii_cm.size(), 7u);
    EXPECT_EQ(aggregate.positions_cm[3], a.position(3));
    // Nothing but the file is left in the directory (no temporary files).
    int entries = 0;
    DIR* d = opendir(dir.c_str());
    while (dirent* e = readdir(d)) {
        entries += e->d_name[0] != '.';
    }
    closedir(d);
    EXPECT_EQ(entries, 1);
}

TEST(AggregateFile, TextFormatRoundTripsAndNamesBadLines) {
    const std::string dir = testing::fresh_directory("text");
    const GrowthState state = small_state();
    write_aggregate_text(dir + "/a.txt", state.particles, "a test\nsecond line");
    const Aggregate a = load_aggregate(dir + "/a.txt");
    EXPECT_EQ(a.format, "text");
    ASSERT_EQ(a.radii_cm.size(), state.particles.size());
    for (std::size_t i = 0; i < a.radii_cm.size(); ++i) {
        EXPECT_EQ(a.positions_cm[i], state.particles.position(i)); // round-trip precision
        EXPECT_EQ(a.radii_cm[i], state.particles.radius_cm[i]);
    }
    struct Case {
        const char* content;
        const char* message;
    };
    for (const Case& c : {Case{"# x y z r\n0 0 0 1e-5\n1 2 3\n", "line 3: expected 4 numbers"},
                          Case{"0 0 0 1e-5 7\n", "line 1: more than 4 values"},
                          Case{"0 0 0 -1e-5\n", "radius -1e-05 is not positive"},
                          Case{"0 nan 0 1e-5\n", "not finite"},
                          Case{"# only comments\n\n", "no monomers"}, Case{"", "no monomers"}}) {
        std::ofstream(dir + "/bad.txt") << c.content;
        try {
            load_aggregate(dir + "/bad.txt");
            ADD_FAILURE() << "no error for " << c.content;
        } catch (const ArchiveError& e) {
            EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("bad.txt"), std::string::npos) << e.what();
        }
    }
    EXPECT_THROW(load_aggregate(dir + "/missing.txt"), ArchiveError);
}

TEST(AggregateFile, ForeignAndCorruptFilesAreClearErrors) {
    const std::string dir = testing::fresh_directory("foreign");
    // A valid HDF5 file that is not a dustgrow aggregate.
    const std::string foreign = dir + "/foreign.h5";
    const hid_t file = H5Fcreate(foreign.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t group = H5Gcreate2(file, "/something", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(group);
    H5Fclose(file);
    for (const auto& load : {+[](const std::string& p) { load_aggregate(p); },
                             +[](const std::string& p) { read_growth_file(p); }}) {
        try {
            load(foreign);
            ADD_FAILURE() << "no error";
        } catch (const ArchiveError& e) {
            EXPECT_NE(std::string(e.what()).find("not a dustgrow aggregate file"),
                      std::string::npos)
                << e.what();
        }
    }
    // A dustgrow file cut short, and one with its middle overwritten.
    write_growth_file(dir + "/good.h5", small_state(), {});
    const std::string good = testing::read_file(dir + "/good.h5");
    std::ofstream(dir + "/truncated.h5", std::ios::binary) << good.substr(0, good.size() / 2);
    std::string scrambled = good;
    for (std::size_t k = good.size() / 3; k < good.size() / 3 + 2000 && k < good.size(); ++k) {
        scrambled[k] = static_cast<char>(k * 7);
    }
    std::ofstream(dir + "/scrambled.h5", std::ios::binary) << scrambled;
    for (const char* name : {"/truncated.h5", "/scrambled.h5"}) {
        EXPECT_THROW(read_growth_file(dir + name), ArchiveError) << name;
    }
    EXPECT_THROW(load_aggregate(dir + "/truncated.h5"), ArchiveError);
}

TEST(AggregateFile, AnUnsortedContactHistoryIsCorrupt) {
    const std::string dir = testing::fresh_directory("unsorted");
    GrowthState state = small_state();
    std::swap(state.contacts[0], state.contacts[1]);
    write_growth_file(dir + "/a.h5", state, {});
    try {
        read_growth_file(dir + "/a.h5");
        FAIL() << "no error";
    } catch (const ArchiveError& e) {
        EXPECT_NE(std::string(e.what()).find("not sorted"), std::string::npos) << e.what();
    }
}

TEST(AggregateFile, FailedWritesLeaveTheOldFile) {
    const std::string dir = testing::fresh_directory("unwritable");
    EXPECT_THROW(write_growth_file(dir + "/no/such/dir/a.h5", small_state(), {}), ArchiveError);
    write_growth_file(dir + "/a.h5", small_state(), {});
    const std::string before = testing::read_file(dir + "/a.h5");
    // A directory in the way of the rename: the write fails, the file stays.
    EXPECT_THROW(write_file_atomically(dir, "x"), ArchiveError);
    EXPECT_EQ(testing::read_file(dir + "/a.h5"), before);
}

} // namespace
} // namespace dustgrow
