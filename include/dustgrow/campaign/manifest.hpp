// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The campaign manifest (campaign.md §1): TOML read with toml++.

#include "dustgrow/campaign/task.hpp"
#include "dustgrow/core/error.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace dustgrow::campaign {

/// A manifest that cannot be used: TOML syntax, an unknown key (the message
/// names the nearest valid key), a wrong type, a value out of range. The
/// message names the source, the key path (e.g. `grid.temperature_K`) and,
/// where known, the line.
class ManifestError : public Error {
public:
    using Error::Error;
};

/// One Cartesian product of coordinates: [grid] or one [[extra]].
struct TaskSet {
    std::string origin; ///< "grid", "extra[1]", ...
    std::vector<GrowthMethod> methods;
    std::vector<RadiusDistribution> distributions;
    std::vector<double> temperatures_K; ///< {0} for sticking without temperatures
    std::vector<std::uint32_t> n_monomers;
    std::uint32_t replicas = 0;
};

struct Manifest {
    std::string source; ///< file path, or "(embedded demo manifest)"
    std::string text;   ///< the TOML text as read (stored in the archive)
    // [campaign]
    std::string name;
    std::uint64_t seed = 0;
    std::string archive;       ///< default archive path (relative to the working directory)
    std::uint32_t retries = 5; ///< job deaths before a task's first checkpoint it may cause
    // [physics]
    std::string profile = "paper";
    PhysicsParameters physics;
    // [grid], [[extra]]
    std::vector<TaskSet> sets;
    // [metrics]
    std::vector<Metric> metrics; ///< default: all eight
    MetricOptions metric_options;
    // [output]
    bool trajectory = false;
    /// With `trajectory`: record it only for replicas 0 … K − 1 (0: every replica).
    std::uint32_t trajectory_replicas = 0;

    /// Whether the task of this replica keeps the aggregate after every collision.
    [[nodiscard]] bool records_trajectory(std::uint32_t replica) const {
        return trajectory && (trajectory_replicas == 0 || replica < trajectory_replicas);
    }
};

/// Parses and validates; throws ManifestError.
Manifest parse_manifest(std::string_view text, std::string_view source);

/// The manifest an archive stores, with the model revision its physics text
/// records (the first wave's archives: revision 1, the literal switch), so
/// that its tasks get the identities they were stored under.
Manifest parse_archived_manifest(std::string_view text, std::string_view source,
                                 const std::string& physics_text);
/// Reads the file and parses it; throws ManifestError (also for a missing file).
Manifest load_manifest(const std::string& path);
/// The embedded default (campaigns/demo.toml, compiled in).
std::string_view default_manifest_text();
Manifest default_manifest();

/// Every task of the manifest in manifest order (sets in order, then the
/// product method × distribution × temperature × N × replica), duplicates
/// (same id from two sets) removed.
std::vector<Task> expand_tasks(const Manifest& manifest);

/// The canonical text of everything shared by all tasks that changes results
/// (profile, physics parameters, metric options): stored in the archive; a
/// run whose text differs from the archive's is refused, naming the first
/// differing line.
std::string campaign_physics_text(const Manifest& manifest);

} // namespace dustgrow::campaign
