// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/archive/campaign_archive.hpp"

#include "atomic_file.hpp"
#include "hdf5_support.hpp"

#include "dustgrow/config.hpp"
#include "dustgrow/core/time.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

namespace dustgrow {

using campaign::Summary;
using campaign::TaskResult;

namespace {

constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();

double or_nan(const std::optional<double>& value) {
    return value.value_or(not_a_number);
}

std::optional<double> from_nan(double value) {
    return std::isnan(value) ? std::nullopt : std::optional<double>(value);
}

void write_task(const hdf5::File& f, const ArchivedTask& t) {
    const TaskResult& r = t.result;
    const std::string g = "/tasks/" + campaign::task_id_text(r.task_id);
    hdf5::create_group(f, g);
    const campaign::TaskCoordinates& c = t.coordinates;
    hdf5::set_attribute(f, g, "task_id", r.task_id);
    hdf5::set_attribute(f, g, "method", std::string(to_string(c.method)));
    hdf5::set_attribute(f, g, "distribution", std::string(to_string(c.distribution)));
    hdf5::set_attribute(f, g, "temperature_K", c.temperature_K);
    hdf5::set_attribute(f, g, "n_monomers", static_cast<std::uint64_t>(c.n_monomers));
    hdf5::set_attribute(f, g, "replica", static_cast<std::uint64_t>(c.replica));
    hdf5::set_attribute(f, g, "seed", t.seed);
    hdf5::set_attribute(f, g, "status", std::string(r.failed ? "failed" : "complete"));
    hdf5::set_attribute(f, g, "failure_reason", r.failure_reason);
    hdf5::set_attribute(f, g, "parameters", t.parameters_text);
    hdf5::set_attribute(f, g, "collisions", static_cast<std::uint64_t>(r.collisions));
    hdf5::set_attribute(f, g, "misses", r.misses);
    hdf5::set_attribute(f, g, "ejections", r.ejections);
    hdf5::set_attribute(f, g, "dt_retries", r.dt_retries);
    hdf5::set_attribute(f, g, "steps", r.steps);
    hdf5::set_attribute(f, g, "retried_steps", r.retried_steps);
    hdf5::set_attribute(f, g, "discarded_steps", r.discarded_steps);
    if (r.rigid_approach_steps > 0) { // the rigid approach ran
        hdf5::set_attribute(f, g, "rigid_approach_steps", r.rigid_approach_steps);
    }
    hdf5::set_attribute(f, g, "growth_wall_s", r.growth_wall_s);
    hdf5::set_attribute(f, g, "metrics_wall_s", r.metrics_wall_s);
    hdf5::set_attribute(f, g, "stalls", static_cast<std::uint64_t>(r.stalls));
    hdf5::set_attribute(f, g, "resumes", static_cast<std::uint64_t>(r.resumes));
    const hsize_t n = r.radii_cm.size();
    if (n > 0) { // none for a failed task
        hdf5::write_doubles(f, g + "/positions_cm", r.positions_cm, {n, 3}, "cm",
                            "monomer centres of the relaxed aggregate, centred on its centre of "
                            "mass");
        hdf5::write_doubles(f, g + "/radii_cm", r.radii_cm, {n}, "cm", "monomer radii");
    }
    if (!r.trajectory.empty()) {
        hdf5::create_group(f, g + "/trajectory");
        for (const campaign::Snapshot& frame : r.trajectory) {
            char name[32];
            std::snprintf(name, sizeof name, "/collision_%06u", frame.collision);
            const std::string k = g + "/trajectory" + name;
            hdf5::create_group(f, k);
            const hsize_t count = frame.radii_cm.size();
            hdf5::write_doubles(f, k + "/positions_cm", frame.positions_cm, {count, 3}, "cm",
                                "monomer centres after this collision");
            hdf5::write_doubles(f, k + "/radii_cm", frame.radii_cm, {count}, "cm", "monomer radii");
        }
    }
    const std::string m = g + "/metrics";
    hdf5::create_group(f, m);
    hdf5::set_attribute(f, m, "description",
                        std::string("one attribute per computed metric (NaN: undefined, see "
                                    "<metric>_reason); <metric>_radius_cm is the R of a porosity"));
    for (const campaign::MetricValue& v : r.metrics) {
        const std::string name(to_string(v.metric));
        hdf5::set_attribute(f, m, name, or_nan(v.value));
        if (!v.value) {
            hdf5::set_attribute(f, m, name + "_reason", v.reason);
        }
        if (v.radius_cm) {
            hdf5::set_attribute(f, m, name + "_radius_cm", *v.radius_cm);
        }
    }
}

void write_summary(const hdf5::File& f, const Summary& s) {
    hdf5::create_group(f, "/summary");
    hdf5::set_attribute(f, "/summary", "description",
                        std::string("ensemble statistics per (method, distribution, N, T) and "
                                    "metric (campaign.md §6); csv and json hold slopes and "
                                    "ratios too"));
    hdf5::set_attribute(f, "/summary", "tasks", s.tasks);
    // Datasets, not attributes: a paper-sized summary exceeds HDF5's 64 KiB
    // limit for compact attributes.
    hdf5::write_strings(f, "/summary/csv", {campaign::summary_csv(s)},
                        "the summary as CSV (dustgrow campaign summary --csv)");
    hdf5::write_strings(f, "/summary/json", {campaign::summary_json(s)},
                        "the summary as JSON (dustgrow campaign summary --json)");
    std::vector<std::string> method, distribution, metric;
    std::vector<double> n_monomers, temperature, n, n_undefined, mean, sd, se;
    for (const campaign::GroupStatistic& g : s.groups) {
        method.emplace_back(to_string(g.group.method));
        distribution.emplace_back(to_string(g.group.distribution));
        metric.emplace_back(to_string(g.metric));
        n_monomers.push_back(g.group.n_monomers);
        temperature.push_back(g.group.temperature_K);
        n.push_back(static_cast<double>(g.n));
        n_undefined.push_back(static_cast<double>(g.n_undefined));
        mean.push_back(g.n > 0 ? g.mean : not_a_number);
        sd.push_back(or_nan(g.sd));
        se.push_back(or_nan(g.se));
    }
    const hsize_t rows = s.groups.size();
    hdf5::write_strings(f, "/summary/method", method, "growth method of the group");
    hdf5::write_strings(f, "/summary/distribution", distribution, "radius distribution");
    hdf5::write_strings(f, "/summary/metric", metric, "metric name");
    hdf5::write_doubles(f, "/summary/n_monomers", n_monomers, {rows}, "", "N of the group");
    hdf5::write_doubles(f, "/summary/temperature_K", temperature, {rows}, "K",
                        "temperature of the group (0: not applicable, sticking)");
    hdf5::write_doubles(f, "/summary/n", n, {rows}, "", "tasks where the metric is defined");
    hdf5::write_doubles(f, "/summary/n_undefined", n_undefined, {rows}, "",
                        "tasks where the metric is undefined");
    hdf5::write_doubles(f, "/summary/mean", mean, {rows}, "", "mean over the group");
    hdf5::write_doubles(f, "/summary/sd", sd, {rows}, "",
                        "sample standard deviation (ddof = 1; NaN for n < 2)");
    hdf5::write_doubles(f, "/summary/se", se, {rows}, "", "standard error sd/sqrt(n)");
}

} // namespace

void write_campaign_archive(const std::string& path, const CampaignHeader& header,
                            const std::vector<const ArchivedTask*>& tasks, const Summary& summary) {
    std::vector<const ArchivedTask*> sorted = tasks;
    std::sort(sorted.begin(), sorted.end(), [](const ArchivedTask* a, const ArchivedTask* b) {
        return a->result.task_id < b->result.task_id;
    });
    const std::string temporary = archive_detail::temporary_path(path);
    try {
        hdf5::File f = hdf5::create_file(temporary);
        f.path = path;
        hdf5::set_attribute(f, "/", "format", std::string(campaign_format_name));
        hdf5::set_attribute(f, "/", "schema_version",
                            static_cast<std::int64_t>(campaign_schema_version));
        hdf5::set_attribute(f, "/", "code_version", std::string("dustgrow ") + DUSTGROW_VERSION);
        hdf5::set_attribute(f, "/", "description",
                            std::string("a dustgrow campaign: one group per finished task under "
                                        "/tasks, ensemble statistics under /summary (README.md)"));
        hdf5::set_attribute(f, "/", "campaign_name", header.campaign_name);
        hdf5::set_attribute(f, "/", "manifest_text", header.manifest_text);
        hdf5::set_attribute(f, "/", "manifest_source", header.manifest_source);
        hdf5::set_attribute(f, "/", "physics_text", header.physics_text);
        hdf5::set_attribute(f, "/", "tasks_total", header.tasks_total);
        hdf5::set_attribute(f, "/", "updated_unix", unix_now());
        hdf5::create_group(f, "/tasks");
        for (const ArchivedTask* t : sorted) {
            write_task(f, *t);
        }
        write_summary(f, summary);
        f.handle.close(path + ": cannot finish writing the archive");
    } catch (...) {
        std::remove(temporary.c_str());
        throw;
    }
    archive_detail::commit_temporary(temporary, path);
}

ArchiveKind inspect_campaign_archive(const std::string& path, std::string* detail) {
    if (!std::filesystem::exists(path)) {
        return ArchiveKind::missing;
    }
    try {
        const hdf5::File f = hdf5::open_file_read_only(path);
        if (!hdf5::has_attribute(f, "/", "format") ||
            hdf5::get_string(f, "/", "format") != campaign_format_name) {
            if (detail != nullptr) {
                *detail =
                    "an HDF5 file without format = \"" + std::string(campaign_format_name) + "\"";
            }
            return ArchiveKind::foreign;
        }
        if (hdf5::get_i64(f, "/", "schema_version") != campaign_schema_version) {
            if (detail != nullptr) {
                *detail = "campaign archive schema " +
                          std::to_string(hdf5::get_i64(f, "/", "schema_version")) +
                          ", this dustgrow reads schema " + std::to_string(campaign_schema_version);
            }
            return ArchiveKind::foreign;
        }
        return ArchiveKind::campaign;
    } catch (const ArchiveError& e) {
        if (detail != nullptr) {
            *detail = e.what();
        }
        return ArchiveKind::unreadable;
    }
}

CampaignArchive read_campaign_archive(const std::string& path) {
    std::string detail;
    switch (inspect_campaign_archive(path, &detail)) {
    case ArchiveKind::missing:
        throw ArchiveError(path + ": no such file");
    case ArchiveKind::foreign:
        throw ArchiveError(path + ": not a dustgrow campaign archive (" + detail + ")");
    case ArchiveKind::unreadable:
        throw ArchiveError(detail);
    case ArchiveKind::campaign:
        break;
    }
    const hdf5::File f = hdf5::open_file_read_only(path);
    CampaignArchive a;
    a.header.campaign_name = hdf5::get_string(f, "/", "campaign_name");
    a.header.manifest_text = hdf5::get_string(f, "/", "manifest_text");
    a.header.manifest_source = hdf5::get_string(f, "/", "manifest_source");
    a.header.physics_text = hdf5::get_string(f, "/", "physics_text");
    a.header.tasks_total = hdf5::get_u64(f, "/", "tasks_total");
    a.updated_unix = hdf5::get_double(f, "/", "updated_unix");
    const hdf5::Handle tasks(H5Gopen2(f.handle.get(), "/tasks", H5P_DEFAULT), H5Gclose);
    if (!tasks.valid()) {
        throw ArchiveError(path + ": missing group /tasks");
    }
    H5G_info_t info{};
    H5Gget_info(tasks.get(), &info);
    for (hsize_t i = 0; i < info.nlinks; ++i) {
        char name[64] = {};
        if (H5Lget_name_by_idx(tasks.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name,
                               H5P_DEFAULT) < 0) {
            throw ArchiveError(path + ": cannot list /tasks");
        }
        const std::string g = std::string("/tasks/") + name;
        ArchivedTask t;
        TaskResult& r = t.result;
        r.task_id = hdf5::get_u64(f, g, "task_id");
        t.coordinates.method = parse_growth_method(hdf5::get_string(f, g, "method"));
        t.coordinates.distribution =
            parse_radius_distribution(hdf5::get_string(f, g, "distribution"));
        t.coordinates.temperature_K = hdf5::get_double(f, g, "temperature_K");
        t.coordinates.n_monomers = static_cast<std::uint32_t>(hdf5::get_u64(f, g, "n_monomers"));
        t.coordinates.replica = static_cast<std::uint32_t>(hdf5::get_u64(f, g, "replica"));
        t.seed = hdf5::get_u64(f, g, "seed");
        t.parameters_text = hdf5::get_string(f, g, "parameters");
        r.failed = hdf5::get_string(f, g, "status") == "failed";
        r.failure_reason = hdf5::get_string(f, g, "failure_reason");
        r.collisions = static_cast<std::uint32_t>(hdf5::get_u64(f, g, "collisions"));
        r.misses = hdf5::get_u64(f, g, "misses");
        r.ejections = hdf5::get_u64(f, g, "ejections");
        r.dt_retries = hdf5::get_u64(f, g, "dt_retries");
        r.steps = hdf5::get_u64(f, g, "steps");
        if (hdf5::has_attribute(f, g, "retried_steps")) { // absent in first-wave archives
            r.retried_steps = hdf5::get_u64(f, g, "retried_steps");
            r.discarded_steps = hdf5::get_u64(f, g, "discarded_steps");
        }
        if (hdf5::has_attribute(f, g, "rigid_approach_steps")) {
            r.rigid_approach_steps = hdf5::get_u64(f, g, "rigid_approach_steps");
        }
        r.growth_wall_s = hdf5::get_double(f, g, "growth_wall_s");
        r.metrics_wall_s = hdf5::get_double(f, g, "metrics_wall_s");
        // "crash_retries" in the first wave's archives.
        r.stalls = static_cast<std::uint32_t>(
            hdf5::get_u64(f, g, hdf5::has_attribute(f, g, "stalls") ? "stalls" : "crash_retries"));
        r.resumes = static_cast<std::uint32_t>(hdf5::get_u64(f, g, "resumes"));
        if (hdf5::exists(f, g + "/radii_cm")) {
            r.positions_cm = hdf5::read_doubles(f, g + "/positions_cm");
            r.radii_cm = hdf5::read_doubles(f, g + "/radii_cm");
        }
        for (std::uint32_t k = 0; k <= r.collisions; ++k) {
            char frame_name[32];
            std::snprintf(frame_name, sizeof frame_name, "/trajectory/collision_%06u", k);
            if (hdf5::exists(f, g + frame_name)) {
                campaign::Snapshot frame;
                frame.collision = k;
                frame.positions_cm = hdf5::read_doubles(f, g + frame_name + "/positions_cm");
                frame.radii_cm = hdf5::read_doubles(f, g + frame_name + "/radii_cm");
                r.trajectory.push_back(std::move(frame));
            }
        }
        const std::string m = g + "/metrics";
        for (const Metric metric : all_metrics) {
            const std::string key(to_string(metric));
            if (!hdf5::has_attribute(f, m, key)) {
                continue;
            }
            campaign::MetricValue v;
            v.metric = metric;
            v.value = from_nan(hdf5::get_double(f, m, key));
            if (hdf5::has_attribute(f, m, key + "_reason")) {
                v.reason = hdf5::get_string(f, m, key + "_reason");
            }
            if (hdf5::has_attribute(f, m, key + "_radius_cm")) {
                v.radius_cm = hdf5::get_double(f, m, key + "_radius_cm");
            }
            r.metrics.push_back(std::move(v));
        }
        a.tasks.push_back(std::move(t));
    }
    std::sort(a.tasks.begin(), a.tasks.end(), [](const ArchivedTask& x, const ArchivedTask& y) {
        return x.result.task_id < y.result.task_id;
    });
    return a;
}

} // namespace dustgrow
