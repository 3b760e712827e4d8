// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/archive/aggregate_file.hpp"

#include "atomic_file.hpp"
#include "hdf5_support.hpp"

#include "dustgrow/config.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace dustgrow {

namespace {

std::string directory_of(const std::string& path) {
    const std::size_t slash = path.rfind('/');
    if (slash == std::string::npos) {
        return ".";
    }
    return slash == 0 ? "/" : path.substr(0, slash);
}

void fsync_path(const std::string& path, bool directory) {
    const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
    if (fd < 0) {
        throw ArchiveError(path + ": cannot open to sync: " + std::strerror(errno));
    }
    const int status = ::fsync(fd);
    ::close(fd);
    if (status != 0) {
        throw ArchiveError(path + ": fsync failed: " + std::strerror(errno));
    }
}

} // namespace

namespace archive_detail {

std::string temporary_path(const std::string& path) {
    return path + ".tmp." + std::to_string(::getpid());
}

void commit_temporary(const std::string& temporary, const std::string& path) {
    try {
        fsync_path(temporary, false);
        if (std::rename(temporary.c_str(), path.c_str()) != 0) {
            throw ArchiveError(path +
                               ": cannot rename the new file into place: " + std::strerror(errno));
        }
        fsync_path(directory_of(path), true);
    } catch (...) {
        std::remove(temporary.c_str());
        throw;
    }
}

} // namespace archive_detail

namespace {

std::vector<double> interleave(const AlignedVector& x, const AlignedVector& y,
                               const AlignedVector& z) {
    std::vector<double> out;
    out.reserve(3 * x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
        out.insert(out.end(), {x[i], y[i], z[i]});
    }
    return out;
}

template <class Record, class T>
std::vector<T> column(const std::vector<Record>& rows, T Record::*member) {
    std::vector<T> out;
    out.reserve(rows.size());
    for (const Record& r : rows) {
        out.push_back(r.*member);
    }
    return out;
}

void write_parameters(const hdf5::File& f, const GrowthParameters& p) {
    const std::string g = "/parameters";
    hdf5::create_group(f, g);
    hdf5::set_attribute(f, g, "description",
                        std::string("every parameter the aggregate is a function of (with the "
                                    "seed); cgs units as the names say"));
    hdf5::set_attribute(f, g, "method", std::string(to_string(p.method)));
    hdf5::set_attribute(f, g, "distribution", std::string(to_string(p.distribution)));
    hdf5::set_attribute(f, g, "temperature_K", p.temperature_K);
    hdf5::set_attribute(f, g, "n_monomers", static_cast<std::uint64_t>(p.n_monomers));
    hdf5::set_attribute(f, g, "seed", p.seed);
    hdf5::set_attribute(f, g, "task_identity", task_identity(p));
    hdf5::set_attribute(f, g, "relax", static_cast<std::int64_t>(p.relax ? 1 : 0));
    const PhysicsParameters& x = p.physics;
    hdf5::set_attribute(f, g, "density_g_cm3", x.density_g_cm3);
    hdf5::set_attribute(f, g, "radius_cm", x.radius_cm);
    hdf5::set_attribute(f, g, "lognormal_sigma", x.lognormal_sigma);
    hdf5::set_attribute(f, g, "hamaker_erg", x.hamaker_erg);
    hdf5::set_attribute(f, g, "h_min_cm", x.h_min_cm);
    hdf5::set_attribute(f, g, "mu_slide", x.mu_slide);
    hdf5::set_attribute(f, g, "mu_roll", x.mu_roll);
    hdf5::set_attribute(f, g, "k_out_over_k_in", x.k_out_over_k_in);
    hdf5::set_attribute(f, g, "stiffness_const", x.stiffness_const);
    hdf5::set_attribute(f, g, "max_overlap", x.max_overlap);
    hdf5::set_attribute(f, g, "dt_factor", x.dt_factor);
    hdf5::set_attribute(f, g, "settle_time_s", x.settle_time_s);
    hdf5::set_attribute(f, g, "relax_time_s", x.relax_time_s);
    hdf5::set_attribute(f, g, "settle_energy_fraction", x.settle_energy_fraction);
    hdf5::set_attribute(f, g, "min_contact_time_s", x.min_contact_time_s);
    hdf5::set_attribute(f, g, "stable_time_s", x.stable_time_s);
    hdf5::set_attribute(f, g, "vdw_cutoff_radii", x.vdw_cutoff_radii);
    hdf5::set_attribute(f, g, "approach_tolerance", x.approach_tolerance);
    hdf5::set_attribute(f, g, "rigid_approach_radii", x.rigid_approach_radii);
    hdf5::set_attribute(f, g, "hysteresis", std::string(to_string(x.hysteresis)));
    hdf5::set_attribute(f, g, "friction", std::string(to_string(x.friction)));
    hdf5::set_attribute(f, g, "engine", std::string(to_string(x.engine)));
    hdf5::set_attribute(f, g, "model_revision", static_cast<std::uint64_t>(x.model_revision));
    hdf5::set_attribute(f, g, "profile", std::string(profile_name(x)));
    hdf5::set_attribute(f, g, "canonical_text", canonical_text(p));
}

GrowthParameters read_parameters(const hdf5::File& f) {
    const std::string g = "/parameters";
    GrowthParameters p;
    try {
        p.method = parse_growth_method(hdf5::get_string(f, g, "method"));
        p.distribution = parse_radius_distribution(hdf5::get_string(f, g, "distribution"));
    } catch (const InputError& e) {
        throw ArchiveError(f.path + ": /parameters: " + e.what());
    }
    p.temperature_K = hdf5::get_double(f, g, "temperature_K");
    p.n_monomers = static_cast<std::uint32_t>(hdf5::get_u64(f, g, "n_monomers"));
    p.seed = hdf5::get_u64(f, g, "seed");
    p.relax = hdf5::get_i64(f, g, "relax") != 0;
    PhysicsParameters& x = p.physics;
    x.density_g_cm3 = hdf5::get_double(f, g, "density_g_cm3");
    x.radius_cm = hdf5::get_double(f, g, "radius_cm");
    x.lognormal_sigma = hdf5::get_double(f, g, "lognormal_sigma");
    x.hamaker_erg = hdf5::get_double(f, g, "hamaker_erg");
    x.h_min_cm = hdf5::get_double(f, g, "h_min_cm");
    x.mu_slide = hdf5::get_double(f, g, "mu_slide");
    x.mu_roll = hdf5::get_double(f, g, "mu_roll");
    x.k_out_over_k_in = hdf5::get_double(f, g, "k_out_over_k_in");
    x.stiffness_const = hdf5::get_double(f, g, "stiffness_const");
    x.max_overlap = hdf5::get_double(f, g, "max_overlap");
    x.dt_factor = hdf5::get_double(f, g, "dt_factor");
    x.settle_time_s = hdf5::get_double(f, g, "settle_time_s");
    x.relax_time_s = hdf5::get_double(f, g, "relax_time_s");
    x.settle_energy_fraction = hdf5::get_double(f, g, "settle_energy_fraction");
    x.min_contact_time_s = hdf5::get_double(f, g, "min_contact_time_s");
    x.stable_time_s = hdf5::get_double(f, g, "stable_time_s");
    // Knobs newer than the format's first files: absent means off.
    if (hdf5::has_attribute(f, g, "vdw_cutoff_radii")) {
        x.vdw_cutoff_radii = hdf5::get_double(f, g, "vdw_cutoff_radii");
    }
    if (hdf5::has_attribute(f, g, "approach_tolerance")) {
        x.approach_tolerance = hdf5::get_double(f, g, "approach_tolerance");
    }
    if (hdf5::has_attribute(f, g, "rigid_approach_radii")) {
        x.rigid_approach_radii = hdf5::get_double(f, g, "rigid_approach_radii");
    }
    // Files of the first wave have neither: model revision 1, whose spring
    // switch was the literal one.
    x.model_revision = hdf5::has_attribute(f, g, "model_revision")
                           ? static_cast<std::uint32_t>(hdf5::get_u64(f, g, "model_revision"))
                           : 1U;
    x.hysteresis = Hysteresis::literal;
    x.friction = Friction::literal;
    try {
        if (hdf5::has_attribute(f, g, "hysteresis")) {
            x.hysteresis = parse_hysteresis(hdf5::get_string(f, g, "hysteresis"));
        }
        if (hdf5::has_attribute(f, g, "friction")) {
            x.friction = parse_friction(hdf5::get_string(f, g, "friction"));
        }
        if (hdf5::has_attribute(f, g, "engine")) { // files before it: the CPU loop's
            x.engine = parse_engine(hdf5::get_string(f, g, "engine"));
        }
    } catch (const InputError& e) {
        throw ArchiveError(f.path + ": /parameters: " + e.what());
    }
    if (hdf5::get_u64(f, g, "task_identity") != task_identity(p)) {
        throw ArchiveError(f.path + ": /parameters do not match their task identity (corrupt)");
    }
    return p;
}

void write_collisions(const hdf5::File& f, const std::vector<CollisionRecord>& rows) {
    const std::string g = "/collisions";
    hdf5::create_group(f, g);
    hdf5::set_attribute(f, g, "description",
                        std::string("per-collision table, one dataset per column, row k = "
                                    "collision k+1; for sticking each row is one addition"));
    const hsize_t n = rows.size();
    hdf5::write_u32(f, g + "/index", column(rows, &CollisionRecord::index), {n},
                    "collision number; collision k adds monomer k+2 (sticking: k+1)");
    hdf5::write_doubles(f, g + "/projectile_radius_cm",
                        column(rows, &CollisionRecord::projectile_radius_cm), {n}, "cm",
                        "radius of the added monomer");
    hdf5::write_doubles(f, g + "/speed_cm_s", column(rows, &CollisionRecord::speed_cm_s), {n},
                        "cm/s", "drawn Maxwell-Boltzmann relative speed (0 for sticking)");
    hdf5::write_doubles(f, g + "/offset_1_cm", column(rows, &CollisionRecord::offset_1_cm), {n},
                        "cm", "offset u1 of the accepted placement");
    hdf5::write_doubles(f, g + "/offset_2_cm", column(rows, &CollisionRecord::offset_2_cm), {n},
                        "cm", "offset u2 of the accepted placement");
    hdf5::write_u32(f, g + "/attempts", column(rows, &CollisionRecord::attempts), {n},
                    "attempts with fresh draws (1 + ejections)");
    hdf5::write_u32(f, g + "/misses", column(rows, &CollisionRecord::misses), {n},
                    "placements that missed (collision) or offsets that missed (sticking)");
    hdf5::write_u32(f, g + "/ejections", column(rows, &CollisionRecord::ejections), {n},
                    "attempts after which a monomer was ejected");
    hdf5::write_u32(f, g + "/dt_retries", column(rows, &CollisionRecord::dt_retries), {n},
                    "halvings of dt after numerical failures");
    hdf5::write_u64(f, g + "/steps", column(rows, &CollisionRecord::steps),
                    "integration steps of the accepted run");
    hdf5::write_u64(f, g + "/retried_steps", column(rows, &CollisionRecord::retried_steps),
                    "integration steps of runs that failed numerically and were redone with dt "
                    "halved");
    hdf5::write_u64(f, g + "/discarded_steps", column(rows, &CollisionRecord::discarded_steps),
                    "integration steps of missed placements and of attempts that ejected a "
                    "monomer (steps + retried_steps + discarded_steps: every step of the "
                    "collision)");
    hdf5::write_doubles(f, g + "/time_to_first_contact_s",
                        column(rows, &CollisionRecord::time_to_first_contact_s), {n}, "s",
                        "simulated time from launch to the projectile's first contact");
    hdf5::write_doubles(f, g + "/approach_skipped_cm",
                        column(rows, &CollisionRecord::approach_skipped_cm), {n}, "cm",
                        "short approach: distance the start was moved along the line (0 = off)");
    hdf5::write_doubles(f, g + "/approach_skipped_s",
                        column(rows, &CollisionRecord::approach_skipped_s), {n}, "s",
                        "short approach: the time the skipped stretch would have taken");
    // The rigid approach's columns, where it ran (absent: it did not).
    if (std::any_of(rows.begin(), rows.end(),
                    [](const CollisionRecord& r) { return r.rigid_approach_steps > 0; })) {
        hdf5::write_u64(f, g + "/rigid_approach_steps",
                        column(rows, &CollisionRecord::rigid_approach_steps),
                        "rigid approach: its far-field steps in every run of the collision (each "
                        "one pass over the target's monomers; not in steps)");
        hdf5::write_doubles(f, g + "/rigid_approach_s",
                            column(rows, &CollisionRecord::rigid_approach_s), {n}, "s",
                            "rigid approach: the simulated time it covered in the accepted run "
                            "(part of time_to_first_contact_s)");
    }
    hdf5::write_doubles(f, g + "/contact_travel_cm",
                        column(rows, &CollisionRecord::contact_travel_cm), {n}, "cm",
                        "how far the projectile's centre moved from its first contact to the end "
                        "of the accepted run, in the centre-of-mass frame (0 for sticking)");
    hdf5::write_doubles(f, g + "/energy_change_erg",
                        column(rows, &CollisionRecord::energy_change_erg), {n}, "erg",
                        "E_low = KE + U_vdW + sum k_out delta^2/4 at the end of the accepted run "
                        "minus at its start");
    hdf5::write_doubles(f, g + "/energy_rise_erg", column(rows, &CollisionRecord::energy_rise_erg),
                        {n}, "erg",
                        "the accepted run's largest rise of E_low above its running minimum "
                        "(what the energy rule judges)");
    hdf5::write_doubles(f, g + "/energy_window_rise_erg",
                        column(rows, &CollisionRecord::energy_window_rise_erg), {n}, "erg",
                        "the accepted run's largest rise of E_low between two checks 1024 steps "
                        "apart");
    hdf5::write_doubles(f, g + "/wall_s", column(rows, &CollisionRecord::wall_s), {n}, "s",
                        "wall-clock time of the collision (not a function of the inputs)");
}

std::vector<CollisionRecord> read_collisions(const hdf5::File& f) {
    const std::string g = "/collisions";
    const auto index = hdf5::read_u32(f, g + "/index");
    const std::size_t n = index.size();
    const auto doubles = [&](const char* name) {
        auto v = hdf5::read_doubles(f, g + "/" + name);
        if (v.size() != n) {
            throw ArchiveError(f.path + ": " + g + "/" + name + " has the wrong length");
        }
        return v;
    };
    const auto u32 = [&](const char* name) {
        auto v = hdf5::read_u32(f, g + "/" + name);
        if (v.size() != n) {
            throw ArchiveError(f.path + ": " + g + "/" + name + " has the wrong length");
        }
        return v;
    };
    const auto radius = doubles("projectile_radius_cm");
    const auto speed = doubles("speed_cm_s");
    const auto u1 = doubles("offset_1_cm");
    const auto u2 = doubles("offset_2_cm");
    const auto attempts = u32("attempts");
    const auto misses = u32("misses");
    const auto ejections = u32("ejections");
    const auto retries = u32("dt_retries");
    const auto steps = hdf5::read_u64(f, g + "/steps");
    const auto contact = doubles("time_to_first_contact_s");
    const auto energy = doubles("energy_change_erg");
    const auto wall = doubles("wall_s");
    if (steps.size() != n) {
        throw ArchiveError(f.path + ": " + g + "/steps has the wrong length");
    }
    const auto optional_u64 = [&](const char* name) {
        if (!hdf5::exists(f, g + "/" + name)) {
            return std::vector<std::uint64_t>(n, 0); // older files
        }
        auto v = hdf5::read_u64(f, g + "/" + name);
        if (v.size() != n) {
            throw ArchiveError(f.path + ": " + g + "/" + name + " has the wrong length");
        }
        return v;
    };
    const auto optional_doubles = [&](const char* name) {
        return hdf5::exists(f, g + "/" + name) ? doubles(name) : std::vector<double>(n, 0.0);
    };
    const auto retried = optional_u64("retried_steps");
    const auto discarded = optional_u64("discarded_steps");
    const auto rise = optional_doubles("energy_rise_erg");
    const auto window_rise = optional_doubles("energy_window_rise_erg");
    const auto rigid_steps = optional_u64("rigid_approach_steps");
    const auto rigid_s = optional_doubles("rigid_approach_s");
    const bool short_approach = hdf5::exists(f, g + "/approach_skipped_s");
    const auto skipped_cm =
        short_approach ? doubles("approach_skipped_cm") : std::vector<double>(n, 0.0);
    const auto skipped_s =
        short_approach ? doubles("approach_skipped_s") : std::vector<double>(n, 0.0);
    // Files written before it was recorded: not known.
    const auto travel = hdf5::exists(f, g + "/contact_travel_cm")
                            ? doubles("contact_travel_cm")
                            : std::vector<double>(n, std::numeric_limits<double>::quiet_NaN());
    std::vector<CollisionRecord> rows(n);
    for (std::size_t k = 0; k < n; ++k) {
        CollisionRecord& r = rows[k];
        r.index = index[k];
        r.contact_travel_cm = travel[k];
        r.projectile_radius_cm = radius[k];
        r.speed_cm_s = speed[k];
        r.offset_1_cm = u1[k];
        r.offset_2_cm = u2[k];
        r.attempts = attempts[k];
        r.misses = misses[k];
        r.ejections = ejections[k];
        r.dt_retries = retries[k];
        r.steps = steps[k];
        r.retried_steps = retried[k];
        r.discarded_steps = discarded[k];
        r.energy_rise_erg = rise[k];
        r.energy_window_rise_erg = window_rise[k];
        r.time_to_first_contact_s = contact[k];
        r.approach_skipped_cm = skipped_cm[k];
        r.approach_skipped_s = skipped_s[k];
        r.rigid_approach_steps = rigid_steps[k];
        r.rigid_approach_s = rigid_s[k];
        r.energy_change_erg = energy[k];
        r.wall_s = wall[k];
    }
    return rows;
}

void write_contacts(const hdf5::File& f, const std::string& prefix, const ContactList& contacts,
                    const std::string& when) {
    std::vector<std::uint32_t> pairs;
    std::vector<double> distances;
    std::vector<double> elastic;
    std::vector<std::uint8_t> loading;
    for (const Contact& c : contacts) {
        pairs.insert(pairs.end(), {c.a, c.b});
        distances.push_back(c.distance_cm);
        elastic.push_back(c.elastic_dyn);
        loading.push_back(c.loading ? 1 : 0);
    }
    const hsize_t m = contacts.size();
    hdf5::write_u32(f, prefix + "contact_pairs", pairs, {m, 2},
                    "monomer pairs (a < b) in contact " + when);
    hdf5::write_doubles(f, prefix + "contact_distance_cm", distances, {m}, "cm",
                        "their centre distances (the loading/unloading history)");
    hdf5::write_u8(f, prefix + "contact_loading", loading,
                   "1 where the pair was approaching (d < d_prev: the loading surplus acted, "
                   "clamped or not), 0 where k_out alone acted");
    hdf5::write_doubles(f, prefix + "contact_elastic_dyn", elastic, {m}, "dyn",
                        "the elastic force |F_el| that acted (its stored energy |F_el| delta/2)");
}

ContactList read_contacts(const hdf5::File& f, const std::string& prefix, std::size_t n) {
    std::vector<hsize_t> dims;
    const auto pairs = hdf5::read_u32(f, prefix + "contact_pairs", &dims);
    const auto distances = hdf5::read_doubles(f, prefix + "contact_distance_cm");
    const auto loading = hdf5::read_u8(f, prefix + "contact_loading");
    // Files of model revision 1 did not store |F_el| (they cannot resume here).
    const bool with_elastic = hdf5::exists(f, prefix + "contact_elastic_dyn");
    const auto elastic = with_elastic ? hdf5::read_doubles(f, prefix + "contact_elastic_dyn")
                                      : std::vector<double>(distances.size(), 0.0);
    if (pairs.size() != 2 * distances.size() || loading.size() != distances.size() ||
        elastic.size() != distances.size()) {
        throw ArchiveError(f.path + ": the contact history datasets disagree in length");
    }
    if (!distances.empty() && (dims.size() != 2 || dims[1] != 2)) {
        throw ArchiveError(f.path + ": " + prefix + "contact_pairs is not an m×2 table");
    }
    ContactList contacts;
    for (std::size_t k = 0; k < distances.size(); ++k) {
        const Contact c{pairs[2 * k], pairs[2 * k + 1], distances[k], loading[k] != 0, elastic[k]};
        if (c.a >= c.b || c.b >= n) {
            throw ArchiveError(f.path + ": contact " + std::to_string(k) + " names no valid pair");
        }
        // The force loop merges this list in (a, b) order.
        if (!contacts.empty() &&
            !(contacts.back().a < c.a || (contacts.back().a == c.a && contacts.back().b < c.b))) {
            throw ArchiveError(f.path + ": the contact history is not sorted by pair (corrupt)");
        }
        contacts.push_back(c);
    }
    return contacts;
}

GrowthPhase parse_phase(const hdf5::File& f, const std::string& text) {
    for (const GrowthPhase phase :
         {GrowthPhase::growing, GrowthPhase::relaxing, GrowthPhase::complete}) {
        if (text == to_string(phase)) {
            return phase;
        }
    }
    throw ArchiveError(f.path + ": unknown status '" + text + "'");
}

void check_is_dustgrow(const hdf5::File& f) {
    std::string format;
    try {
        format = hdf5::has_attribute(f, "/", "format") ? hdf5::get_string(f, "/", "format") : "";
    } catch (const ArchiveError&) {
        format.clear(); // a format attribute that is no string: not ours either
    }
    if (format != aggregate_format_name) {
        throw ArchiveError(f.path + ": not a dustgrow aggregate file (no format attribute '" +
                           aggregate_format_name + "')");
    }
    const std::int64_t schema = hdf5::get_i64(f, "/", "schema_version");
    if (schema < 1 || schema > aggregate_schema_version) {
        throw ArchiveError(f.path + ": schema version " + std::to_string(schema) +
                           " is not supported (this dustgrow reads 1 to " +
                           std::to_string(aggregate_schema_version) + ")");
    }
}

std::vector<double> read_rows(const hdf5::File& f, const std::string& name, std::size_t rows,
                              hsize_t columns) {
    std::vector<hsize_t> dims;
    std::vector<double> data = hdf5::read_doubles(f, name, &dims);
    const bool matrix = columns > 1;
    if ((matrix && (dims.size() != 2 || dims[0] != rows || dims[1] != columns)) ||
        (!matrix && (dims.size() != 1 || dims[0] != rows))) {
        throw ArchiveError(f.path + ": " + name + " does not have " + std::to_string(rows) +
                           (matrix ? "x" + std::to_string(columns) : std::string()) + " values");
    }
    return data;
}

} // namespace

void write_file_atomically(const std::string& path, const std::string& content) {
    const std::string temporary = archive_detail::temporary_path(path);
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) {
            throw ArchiveError(path + ": cannot create the file (is the directory writable?)");
        }
        out << content;
        out.close();
        if (!out) {
            std::remove(temporary.c_str());
            throw ArchiveError(path + ": write failed");
        }
    }
    archive_detail::commit_temporary(temporary, path);
}

namespace {

/// Everything of the aggregate file but closing it.
void write_growth_contents(const hdf5::File& f, const GrowthState& state,
                           const RunProvenance& provenance) {
    hdf5::set_attribute(f, "/", "format", std::string(aggregate_format_name));
    hdf5::set_attribute(f, "/", "schema_version",
                        static_cast<std::int64_t>(aggregate_schema_version));
    hdf5::set_attribute(f, "/", "code_version", std::string("dustgrow ") + DUSTGROW_VERSION);
    hdf5::set_attribute(f, "/", "status", std::string(to_string(state.phase)));
    hdf5::set_attribute(f, "/", "description",
                        std::string("an aggregate grown by dustgrow (growing and relaxing "
                                    "files are checkpoints; see README.md for the layout)"));
    hdf5::set_attribute(f, "/", "provenance_threads",
                        static_cast<std::int64_t>(provenance.threads));
    hdf5::set_attribute(f, "/", "provenance_wall_s", provenance.total_wall_s);
    write_parameters(f, state.parameters);

    const ParticleState& p = state.particles;
    const hsize_t n = p.size();
    hdf5::create_group(f, "/aggregate");
    hdf5::set_attribute(f, "/aggregate", "description",
                        std::string("the monomers; status 'complete': the relaxed aggregate"));
    hdf5::write_doubles(f, "/aggregate/positions_cm", interleave(p.x, p.y, p.z), {n, 3}, "cm",
                        "monomer centres, centred on the centre of mass when complete");
    hdf5::write_doubles(f, "/aggregate/radii_cm", {p.radius_cm.begin(), p.radius_cm.end()}, {n},
                        "cm", "monomer radii");
    hdf5::write_doubles(f, "/aggregate/velocities_cm_s", interleave(p.vx, p.vy, p.vz), {n, 3},
                        "cm/s", "monomer velocities");
    hdf5::write_doubles(f, "/aggregate/spins_rad_s", interleave(p.wx, p.wy, p.wz), {n, 3}, "rad/s",
                        "monomer angular velocities");
    write_collisions(f, state.collisions);

    hdf5::create_group(f, "/state");
    hdf5::set_attribute(f, "/state", "description",
                        std::string("what a resume needs beyond /aggregate"));
    hdf5::write_doubles(f, "/state/forces_dyn", interleave(p.fx, p.fy, p.fz), {n, 3}, "dyn",
                        "forces of the last force evaluation (used while relaxing)");
    hdf5::write_doubles(f, "/state/torques_dyn_cm", interleave(p.tx, p.ty, p.tz), {n, 3}, "dyn cm",
                        "torques of the last force evaluation (used while relaxing)");
    write_contacts(f, "/state/", state.contacts, "at the last force evaluation");
    // Written from the relaxation's first step on (the checkpoint at the
    // switch to relaxing comes before it).
    if (state.phase == GrowthPhase::relaxing && state.relax_start_particles.size() == n) {
        const ParticleState& r = state.relax_start_particles;
        hdf5::write_doubles(f, "/state/relax_start_positions_cm", interleave(r.x, r.y, r.z),
                            {r.size(), 3}, "cm",
                            "the aggregate when the relaxation started (at rest): a failed "
                            "relaxation is redone from here");
        write_contacts(f, "/state/relax_start_", state.relax_start_contacts,
                       "when the relaxation started");
    }
    hdf5::set_attribute(f, "/state", "relax_steps_done", state.relax_steps_done);
    hdf5::set_attribute(f, "/state", "relax_steps_total", state.relax_steps_total);
    const EnergyWatch& watch = state.relax_energy;
    hdf5::set_attribute(f, "/state", "relax_energy_start_erg", watch.start_erg);
    hdf5::set_attribute(f, "/state", "relax_energy_minimum_erg", watch.minimum_erg);
    hdf5::set_attribute(f, "/state", "relax_energy_last_erg", watch.last_erg);
    hdf5::set_attribute(f, "/state", "relax_energy_rise_erg", watch.largest_rise_erg);
    hdf5::set_attribute(f, "/state", "relax_energy_window_rise_erg", watch.largest_window_rise_erg);
    hdf5::set_attribute(f, "/state", "relax_energy_rounding_work_erg", watch.rounding_work_erg);
    hdf5::set_attribute(f, "/state", "relax_energy_rounding_work_at_minimum_erg",
                        watch.rounding_work_at_minimum_erg);
    hdf5::set_attribute(f, "/state", "relax_wall_s", state.relax_wall_s);
    hdf5::set_attribute(f, "/state", "relax_dt_retries",
                        static_cast<std::uint64_t>(state.relax_dt_retries));
    hdf5::set_attribute(f, "/state", "relax_retried_steps", state.relax_retried_steps);
    hdf5::set_attribute(f, "/state", "relax_graph_signature", state.relax_graph_signature);
    hdf5::set_attribute(f, "/state", "relax_stable_since_step", state.relax_stable_since_step);

    if (!state.trajectory.empty()) {
        hdf5::create_group(f, "/trajectory");
        hdf5::set_attribute(f, "/trajectory", "description",
                            std::string("the monomers after each collision"));
        for (const TrajectoryFrame& frame : state.trajectory) {
            char name[64];
            std::snprintf(name, sizeof name, "/trajectory/collision_%06u", frame.collision);
            hdf5::create_group(f, name);
            const hsize_t k = frame.radii_cm.size();
            hdf5::write_doubles(f, std::string(name) + "/positions_cm", frame.positions_cm, {k, 3},
                                "cm", "monomer centres after this collision");
            hdf5::write_doubles(f, std::string(name) + "/radii_cm", frame.radii_cm, {k}, "cm",
                                "monomer radii");
            if (frame.state) { // --trajectory-state: what continuing from here needs
                const ParticleState& q = frame.state->particles;
                const std::string g = std::string(name) + "/state/";
                hdf5::create_group(f, std::string(name) + "/state");
                hdf5::write_doubles(f, g + "velocities_cm_s", interleave(q.vx, q.vy, q.vz), {k, 3},
                                    "cm/s", "monomer velocities after this collision");
                hdf5::write_doubles(f, g + "spins_rad_s", interleave(q.wx, q.wy, q.wz), {k, 3},
                                    "rad/s", "monomer angular velocities after this collision");
                hdf5::write_doubles(f, g + "forces_dyn", interleave(q.fx, q.fy, q.fz), {k, 3},
                                    "dyn", "forces of the last force evaluation");
                hdf5::write_doubles(f, g + "torques_dyn_cm", interleave(q.tx, q.ty, q.tz), {k, 3},
                                    "dyn cm", "torques of the last force evaluation");
                write_contacts(f, g, frame.state->contacts, "after this collision");
            }
        }
    }
}

} // namespace

void write_growth_file(const std::string& path, const GrowthState& state,
                       const RunProvenance& provenance) {
    const std::string temporary = archive_detail::temporary_path(path);
    try {
        hdf5::File f = hdf5::create_file(temporary);
        f.path = path; // messages name the file the user asked for
        write_growth_contents(f, state, provenance);
        f.handle.close(path + ": cannot finish writing the file");
    } catch (...) {
        std::remove(temporary.c_str());
        throw;
    }
    archive_detail::commit_temporary(temporary, path);
}

std::string growth_file_image(const GrowthState& state, const RunProvenance& provenance) {
    hdf5::File f = hdf5::create_memory_file("(checkpoint image)");
    write_growth_contents(f, state, provenance);
    return hdf5::file_image(f);
}

namespace {

/// A ParticleState from N×3 rows (row major) and the radii, as written.
ParticleState build_particles(const std::string& path, const std::vector<double>& positions,
                              const std::vector<double>& velocities,
                              const std::vector<double>& spins, const std::vector<double>& forces,
                              const std::vector<double>& torques, const std::vector<double>& radii,
                              double density_g_cm3) {
    ParticleState p;
    for (std::size_t i = 0; i < radii.size(); ++i) {
        if (!(radii[i] > 0.0) || !std::isfinite(radii[i])) {
            throw ArchiveError(path + ": radius " + format_exact(radii[i]) + " of monomer " +
                               std::to_string(i) + " is not positive");
        }
        p.add({positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]},
              {velocities[3 * i], velocities[3 * i + 1], velocities[3 * i + 2]},
              {spins[3 * i], spins[3 * i + 1], spins[3 * i + 2]}, radii[i], density_g_cm3);
        p.fx[i] = forces[3 * i];
        p.fy[i] = forces[3 * i + 1];
        p.fz[i] = forces[3 * i + 2];
        p.tx[i] = torques[3 * i];
        p.ty[i] = torques[3 * i + 1];
        p.tz[i] = torques[3 * i + 2];
    }
    return p;
}

GrowthState read_growth_contents(const hdf5::File& f) {
    const std::string& path = f.path;
    check_is_dustgrow(f);
    GrowthState state;
    state.parameters = read_parameters(f);
    state.phase = parse_phase(f, hdf5::get_string(f, "/", "status"));
    std::vector<hsize_t> dims;
    const std::vector<double> radii = hdf5::read_doubles(f, "/aggregate/radii_cm", &dims);
    const std::size_t n = radii.size();
    const auto positions = read_rows(f, "/aggregate/positions_cm", n, 3);
    const auto velocities = read_rows(f, "/aggregate/velocities_cm_s", n, 3);
    const auto spins = read_rows(f, "/aggregate/spins_rad_s", n, 3);
    const auto forces = read_rows(f, "/state/forces_dyn", n, 3);
    const auto torques = read_rows(f, "/state/torques_dyn_cm", n, 3);
    state.particles = build_particles(path, positions, velocities, spins, forces, torques, radii,
                                      state.parameters.physics.density_g_cm3);
    state.contacts = read_contacts(f, "/state/", n);
    if (hdf5::exists(f, "/state/relax_start_positions_cm")) {
        const auto start = read_rows(f, "/state/relax_start_positions_cm", n, 3);
        for (std::size_t i = 0; i < n; ++i) {
            state.relax_start_particles.add({start[3 * i], start[3 * i + 1], start[3 * i + 2]}, {},
                                            {}, radii[i], state.parameters.physics.density_g_cm3);
        }
        state.relax_start_contacts = read_contacts(f, "/state/relax_start_", n);
    }
    state.collisions = read_collisions(f);
    state.relax_steps_done = hdf5::get_u64(f, "/state", "relax_steps_done");
    state.relax_steps_total = hdf5::get_u64(f, "/state", "relax_steps_total");
    EnergyWatch& watch = state.relax_energy;
    watch.start_erg = hdf5::get_double(f, "/state", "relax_energy_start_erg");
    // Attributes newer than model revision 1 (whose files cannot resume here).
    const auto optional_double = [&](const char* name, double absent) {
        return hdf5::has_attribute(f, "/state", name) ? hdf5::get_double(f, "/state", name)
                                                      : absent;
    };
    watch.minimum_erg = optional_double("relax_energy_minimum_erg", watch.start_erg);
    watch.last_erg = optional_double("relax_energy_last_erg", watch.start_erg);
    watch.largest_rise_erg = optional_double("relax_energy_rise_erg", 0.0);
    watch.largest_window_rise_erg = optional_double("relax_energy_window_rise_erg", 0.0);
    watch.rounding_work_erg = optional_double("relax_energy_rounding_work_erg", 0.0);
    watch.rounding_work_at_minimum_erg =
        optional_double("relax_energy_rounding_work_at_minimum_erg", 0.0);
    state.relax_wall_s = hdf5::get_double(f, "/state", "relax_wall_s");
    state.relax_dt_retries =
        static_cast<std::uint32_t>(hdf5::get_u64(f, "/state", "relax_dt_retries"));
    state.relax_retried_steps = hdf5::has_attribute(f, "/state", "relax_retried_steps")
                                    ? hdf5::get_u64(f, "/state", "relax_retried_steps")
                                    : 0;
    state.relax_graph_signature = hdf5::get_u64(f, "/state", "relax_graph_signature");
    state.relax_stable_since_step = hdf5::get_u64(f, "/state", "relax_stable_since_step");
    if (hdf5::exists(f, "/trajectory")) {
        for (const CollisionRecord& record : state.collisions) {
            char name[64];
            std::snprintf(name, sizeof name, "/trajectory/collision_%06u", record.index);
            if (!hdf5::exists(f, name)) {
                continue;
            }
            TrajectoryFrame frame;
            frame.collision = record.index;
            frame.radii_cm = hdf5::read_doubles(f, std::string(name) + "/radii_cm");
            frame.positions_cm =
                read_rows(f, std::string(name) + "/positions_cm", frame.radii_cm.size(), 3);
            const std::string g = std::string(name) + "/state/";
            if (hdf5::exists(f, std::string(name) + "/state")) {
                const std::size_t k = frame.radii_cm.size();
                FrameState full;
                full.particles = build_particles(
                    path, frame.positions_cm, read_rows(f, g + "velocities_cm_s", k, 3),
                    read_rows(f, g + "spins_rad_s", k, 3), read_rows(f, g + "forces_dyn", k, 3),
                    read_rows(f, g + "torques_dyn_cm", k, 3), frame.radii_cm,
                    state.parameters.physics.density_g_cm3);
                full.contacts = read_contacts(f, g, k);
                frame.state = std::move(full);
            }
            state.trajectory.push_back(std::move(frame));
        }
    }
    const std::size_t expected = state.parameters.method == GrowthMethod::collision
                                     ? 2 + state.collisions.size()
                                     : 1 + state.collisions.size();
    if (n != expected) {
        throw ArchiveError(path + ": " + std::to_string(n) + " monomers but " +
                           std::to_string(state.collisions.size()) + " collisions recorded");
    }
    return state;
}

} // namespace

GrowthState read_growth_file(const std::string& path) {
    return read_growth_contents(hdf5::open_file_read_only(path));
}

GrowthState read_growth_image(const std::string& image, const std::string& name) {
    const hdf5::File f = hdf5::open_memory_file(image, name);
    return read_growth_contents(f);
}

namespace {

/// Appends the sphere `x y z r` read from line `number`, or throws naming
/// the file and line for a non-finite value or a radius that is not positive.
void add_sphere(Aggregate& a, const std::string& path, long long number, const double (&v)[4]) {
    for (const double value : v) {
        if (!std::isfinite(value)) {
            throw ArchiveError(path + ": line " + std::to_string(number) +
                               ": a value is not finite");
        }
    }
    if (!(v[3] > 0.0)) {
        throw ArchiveError(path + ": line " + std::to_string(number) + ": radius " +
                           format_exact(v[3]) + " is not positive");
    }
    a.positions_cm.push_back({v[0], v[1], v[2]});
    a.radii_cm.push_back(v[3]);
}

/// Throws unless the bytes are text (no NUL, no control characters but tab,
/// newline and carriage return): a damaged or foreign binary file is named as
/// such instead of being parsed line by line.
void require_text(const std::string& path, const std::string& bytes) {
    for (std::size_t k = 0; k < bytes.size(); ++k) {
        const auto c = static_cast<unsigned char>(bytes[k]);
        if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') {
            throw ArchiveError(path + ": not an aggregate file: binary content at byte " +
                               std::to_string(k) +
                               " (neither an HDF5 file, whose signature it lacks, nor text 'x y "
                               "z r'; a damaged dustgrow file?)");
        }
    }
}

Aggregate load_text(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) {
        throw ArchiveError(path + ": cannot open: " + std::strerror(errno));
    }
    const std::string bytes{std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
    require_text(path, bytes);
    std::istringstream in(bytes);
    Aggregate a;
    a.format = "text";
    std::string line;
    for (long long number = 1; std::getline(in, line); ++number) {
        const std::size_t start = line.find_first_not_of(" \t\r");
        if (start == std::string::npos || line[start] == '#') {
            continue;
        }
        double v[4];
        const char* cursor = line.c_str();
        for (int k = 0; k < 4; ++k) {
            char* end = nullptr;
            errno = 0;
            v[k] = std::strtod(cursor, &end);
            if (end != cursor && errno == ERANGE) {
                throw ArchiveError(path + ": line " + std::to_string(number) + ": '" +
                                   std::string(cursor, static_cast<const char*>(end)) +
                                   "' is outside the range of a double (magnitudes up to about "
                                   "1.8e308, or a non-zero value below 2.2e-308)");
            }
            if (end == cursor) {
                throw ArchiveError(path + ": line " + std::to_string(number) +
                                   ": expected 4 numbers 'x y z r' (cm), got '" + line + "'");
            }
            cursor = end;
        }
        while (*cursor == ' ' || *cursor == '\t' || *cursor == '\r') {
            ++cursor;
        }
        if (*cursor != '\0') {
            throw ArchiveError(path + ": line " + std::to_string(number) +
                               ": more than 4 values in '" + line + "'");
        }
        add_sphere(a, path, number, v);
    }
    if (a.radii_cm.empty()) {
        throw ArchiveError(path + ": no monomers (expected lines 'x y z r' in cm)");
    }
    return a;
}

/// A DDSCAT multisphere target (.targ): line 1 starts with the number of
/// spheres, lines 2–5 are headers, then one sphere per line `x y z a …`
/// (further columns are ignored). Units as in the file.
Aggregate load_targ(const std::string& path) {
    std::ifstream in(path);
    if (!in) {
        throw ArchiveError(path + ": cannot open: " + std::strerror(errno));
    }
    Aggregate a;
    a.format = "ddscat-targ";
    std::string line;
    long long count = -1;
    if (!std::getline(in, line) || std::sscanf(line.c_str(), "%lld", &count) != 1 || count < 1) {
        throw ArchiveError(path + ": line 1: expected the number of spheres of a DDSCAT target");
    }
    for (int k = 0; k < 4; ++k) {
        if (!std::getline(in, line)) {
            throw ArchiveError(path + ": ends inside the 5-line DDSCAT header");
        }
    }
    for (long long k = 0; k < count; ++k) {
        const long long number = k + 6;
        double v[4];
        if (!std::getline(in, line) ||
            std::sscanf(line.c_str(), "%lf %lf %lf %lf", &v[0], &v[1], &v[2], &v[3]) != 4) {
            throw ArchiveError(path + ": line " + std::to_string(number) +
                               ": expected 'x y z a' of sphere " + std::to_string(k + 1) + " of " +
                               std::to_string(count));
        }
        add_sphere(a, path, number, v);
    }
    return a;
}

} // namespace

Aggregate load_aggregate(const std::string& path) {
    struct stat info {};
    if (::stat(path.c_str(), &info) != 0) {
        throw ArchiveError(path + ": " + std::strerror(errno));
    }
    if (!S_ISREG(info.st_mode)) {
        throw ArchiveError(path + ": not a regular file");
    }
    hdf5::quiet();
    if (H5Fis_hdf5(path.c_str()) <= 0) {
        const bool targ = path.size() > 5 && path.compare(path.size() - 5, 5, ".targ") == 0;
        return targ ? load_targ(path) : load_text(path);
    }
    const hdf5::File f = hdf5::open_file_read_only(path);
    check_is_dustgrow(f);
    Aggregate a;
    a.format = "dustgrow-hdf5";
    a.status = hdf5::get_string(f, "/", "status");
    a.radii_cm = hdf5::read_doubles(f, "/aggregate/radii_cm");
    const auto positions = read_rows(f, "/aggregate/positions_cm", a.radii_cm.size(), 3);
    for (std::size_t i = 0; i < a.radii_cm.size(); ++i) {
        const Vec3 x{positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]};
        if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z) ||
            !(a.radii_cm[i] > 0.0) || !std::isfinite(a.radii_cm[i])) {
            throw ArchiveError(path + ": monomer " + std::to_string(i) +
                               " has a non-finite position or a radius that is not positive");
        }
        a.positions_cm.push_back(x);
    }
    if (a.radii_cm.empty()) {
        throw ArchiveError(path + ": no monomers");
    }
    return a;
}

void write_aggregate_text(const std::string& path, const ParticleState& particles,
                          const std::string& header) {
    std::ostringstream out;
    std::istringstream lines(header);
    for (std::string line; std::getline(lines, line);) {
        out << "# " << line << "\n";
    }
    out << "# x_cm y_cm z_cm r_cm\n";
    for (std::size_t i = 0; i < particles.size(); ++i) {
        out << format_exact(particles.x[i]) << ' ' << format_exact(particles.y[i]) << ' '
            << format_exact(particles.z[i]) << ' ' << format_exact(particles.radius_cm[i]) << '\n';
    }
    write_file_atomically(path, out.str());
}

} // namespace dustgrow
