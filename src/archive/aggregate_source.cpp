// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/archive/aggregate_source.hpp"

#include "hdf5_support.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/archive/campaign_archive.hpp"
#include "dustgrow/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace dustgrow {

namespace {

/// The names of a group's members, in name order (empty when it is absent).
std::vector<std::string> members(const hdf5::File& f, const std::string& group) {
    std::vector<std::string> names;
    if (!hdf5::exists(f, group)) {
        return names;
    }
    const hdf5::Handle g(H5Gopen2(f.handle.get(), group.c_str(), H5P_DEFAULT), H5Gclose);
    if (!g.valid()) {
        throw ArchiveError(f.path + ": cannot open group " + group);
    }
    H5G_info_t info{};
    if (H5Gget_info(g.get(), &info) < 0) {
        throw ArchiveError(f.path + ": cannot list group " + group);
    }
    for (hsize_t i = 0; i < info.nlinks; ++i) {
        const ssize_t size = H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i,
                                                nullptr, 0, H5P_DEFAULT);
        if (size < 0) {
            throw ArchiveError(f.path + ": cannot list group " + group);
        }
        std::string name(static_cast<std::size_t>(size) + 1, '\0');
        H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                           H5P_DEFAULT);
        name.resize(static_cast<std::size_t>(size));
        names.push_back(std::move(name));
    }
    std::sort(names.begin(), names.end());
    return names;
}

/// Reads `group`/positions_cm (N×3) and radii_cm (N) into `a`, checking them
/// as every reader does.
void read_monomers(const hdf5::File& f, const std::string& group, SourcedAggregate& a) {
    std::vector<hsize_t> dims;
    a.radii_cm = hdf5::read_doubles(f, group + "/radii_cm", &dims);
    const std::size_t n = a.radii_cm.size();
    if (dims.size() != 1 || n == 0) {
        throw ArchiveError(f.path + ": " + group + "/radii_cm is not a non-empty list of radii");
    }
    const std::vector<double> xyz = hdf5::read_doubles(f, group + "/positions_cm", &dims);
    if (dims.size() != 2 || dims[0] != n || dims[1] != 3) {
        throw ArchiveError(f.path + ": " + group + "/positions_cm does not have " +
                           std::to_string(n) + "x3 values");
    }
    a.positions_cm.clear();
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3 x{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
        if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z) ||
            !std::isfinite(a.radii_cm[i]) || !(a.radii_cm[i] > 0.0)) {
            throw ArchiveError(f.path + ": " + group + ": monomer " + std::to_string(i) +
                               " has a non-finite position or a radius that is not positive");
        }
        a.positions_cm.push_back(x);
    }
}

/// The frames below `trajectory` ("…/trajectory"), each a group collision_K.
std::vector<SourcedAggregate> read_frames(const hdf5::File& f, const std::string& trajectory,
                                          const SourcedAggregate& base) {
    std::vector<SourcedAggregate> out;
    for (const std::string& name : members(f, trajectory)) {
        constexpr std::string_view prefix = "collision_";
        if (name.compare(0, prefix.size(), prefix) != 0) {
            continue;
        }
        SourcedAggregate a = base;
        a.hdf5_group = trajectory + "/" + name;
        a.collision = static_cast<std::uint32_t>(std::stoul(name.substr(prefix.size())));
        a.label = base.label + " collision " + std::to_string(*a.collision);
        read_monomers(f, a.hdf5_group, a);
        out.push_back(std::move(a));
    }
    return out;
}

std::string resolve_task(const std::string& path, const std::vector<std::string>& ids,
                         const std::string& wanted) {
    const auto bad = [&](const std::string& why) {
        return ArchiveError(path + ": task '" + wanted + "' " + why +
                            " (dustgrow campaign status " + path +
                            " lists the groups; the ids "
                            "are the names of the archive's /tasks groups)");
    };
    if (wanted.size() < 4 || wanted.size() > 16 ||
        wanted.find_first_not_of("0123456789abcdef") != std::string::npos) {
        throw InputError("task", wanted,
                         "a task id: 16 lower-case hex digits, or a unique prefix of 4 or more");
    }
    std::vector<std::string> matches;
    for (const std::string& id : ids) {
        if (id.compare(0, wanted.size(), wanted) == 0) {
            matches.push_back(id);
        }
    }
    if (matches.empty()) {
        throw bad("is not among its " + std::to_string(ids.size()) + " finished tasks");
    }
    if (matches.size() > 1) {
        throw bad("is ambiguous: " + std::to_string(matches.size()) + " tasks start with it (" +
                  matches[0] + ", " + matches[1] + (matches.size() > 2 ? ", …" : "") + ")");
    }
    return matches.front();
}

std::vector<SourcedAggregate> load_from_archive(const std::string& path,
                                                const AggregateSelection& selection) {
    if (selection.task.empty()) {
        throw InputError("task", "(none)",
                         "a task id of the campaign archive " + path +
                             " (16 hex digits, or a unique prefix of 4 or more): an archive "
                             "holds many aggregates");
    }
    hdf5::quiet();
    const hdf5::File f = hdf5::open_file_read_only(path);
    const std::string id = resolve_task(path, members(f, "/tasks"), selection.task);
    const std::string group = "/tasks/" + id;
    if (hdf5::get_string(f, group, "status") != "complete") {
        throw ArchiveError(path + ": task " + id + " failed (" +
                           hdf5::get_string(f, group, "failure_reason") + "): it has no aggregate");
    }
    SourcedAggregate base;
    base.label = path + " task " + id;
    base.hdf5_file = path;
    base.task_id = id;
    base.status = "complete";
    if (selection.frames) {
        std::vector<SourcedAggregate> frames = read_frames(f, group + "/trajectory", base);
        if (frames.empty()) {
            throw ArchiveError(path + ": task " + id +
                               " has no trajectory (the manifest's [output] trajectory was off "
                               "for it)");
        }
        return frames;
    }
    base.hdf5_group = group;
    read_monomers(f, group, base);
    return {std::move(base)};
}

} // namespace

std::vector<std::string> archive_task_ids(const std::string& path) {
    std::string detail;
    if (inspect_campaign_archive(path, &detail) != ArchiveKind::campaign) {
        throw ArchiveError(path + ": not a dustgrow campaign archive" +
                           (detail.empty() ? std::string() : " (" + detail + ")"));
    }
    hdf5::quiet();
    const hdf5::File f = hdf5::open_file_read_only(path);
    return members(f, "/tasks");
}

std::vector<SourcedAggregate> load_aggregates(const std::string& path,
                                              const AggregateSelection& selection) {
    std::string detail;
    if (inspect_campaign_archive(path, &detail) == ArchiveKind::campaign) {
        return load_from_archive(path, selection);
    }
    if (!selection.task.empty()) {
        throw InputError("task", selection.task,
                         "a campaign archive's task; " + path +
                             " is no campaign archive, "
                             "so leave out --task");
    }
    // Everything else through the one reader (it names what is wrong).
    const Aggregate whole = load_aggregate(path);
    SourcedAggregate base;
    base.label = path;
    base.status = whole.status;
    if (whole.format == "dustgrow-hdf5") {
        base.hdf5_file = path;
    }
    if (selection.frames) {
        if (whole.format != "dustgrow-hdf5") {
            throw InputError("frames", path,
                             "a dustgrow HDF5 file or a campaign archive (this " + whole.format +
                                 " file holds no trajectory)");
        }
        const hdf5::File f = hdf5::open_file_read_only(path);
        std::vector<SourcedAggregate> frames = read_frames(f, "/trajectory", base);
        if (frames.empty()) {
            throw ArchiveError(path + ": no trajectory (grow with --trajectory to store one)");
        }
        return frames;
    }
    base.hdf5_group = whole.format == "dustgrow-hdf5" ? "/aggregate" : "";
    base.positions_cm = whole.positions_cm;
    base.radii_cm = whole.radii_cm;
    return {std::move(base)};
}

} // namespace dustgrow
