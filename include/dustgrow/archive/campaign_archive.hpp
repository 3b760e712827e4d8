// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The campaign archive (campaign.md §4): one HDF5 file per campaign, written
/// only by the master, always as a whole new file renamed over the old one
/// (so a reader — h5py, h5dump, `dustgrow campaign status` — always sees a
/// complete file, and a crash at any instant leaves the old or the new one).
/// It is derived from the ledger, which is the commit record; a missing or
/// torn archive is rebuilt from it. Layout (schema 1, also in README.md):
///
///   /                  format = "dustgrow campaign", schema_version,
///                      code_version, campaign_name, manifest_text,
///                      manifest_source, physics_text, tasks_total, updated_unix
///   /tasks/<id>        one group per finished task, named by its 16-hex-digit
///                      id, in id order. Attributes: task_id, method,
///                      distribution, temperature_K (0: not applicable),
///                      n_monomers, replica, seed, status (complete | failed),
///                      failure_reason, parameters (canonical text), collisions,
///                      misses, ejections, dt_retries, steps, growth_wall_s,
///                      metrics_wall_s, stalls, resumes.
///                      Datasets positions_cm (N×3), radii_cm (N).
///   /tasks/<id>/metrics  one attribute per computed metric (NaN: undefined,
///                      then <metric>_reason says why) and <metric>_radius_cm
///   /summary           attribute tasks; datasets csv and json (one string
///                      each: the whole summary) and (one row per
///                      group × metric) method, distribution, metric (strings),
///                      n_monomers, temperature_K, n, n_undefined, mean, sd, se
///                      (NaN where undefined)

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/campaign/reducer.hpp"
#include "dustgrow/campaign/task.hpp"

#include <string>
#include <vector>

namespace dustgrow {

inline constexpr const char* campaign_format_name = "dustgrow campaign";
inline constexpr int campaign_schema_version = 1;

struct CampaignHeader {
    std::string campaign_name;
    std::string manifest_text;
    std::string manifest_source;
    std::string physics_text;
    std::uint64_t tasks_total = 0;
};

using ArchivedTask = campaign::TaskRecord;

struct CampaignArchive {
    CampaignHeader header;
    double updated_unix = 0.0;
    std::vector<ArchivedTask> tasks; ///< in id order
};

/// Writes the archive atomically (temporary file, fsync, rename, directory
/// fsync). `tasks` in any order (written in id order).
void write_campaign_archive(const std::string& path, const CampaignHeader& header,
                            const std::vector<const ArchivedTask*>& tasks,
                            const campaign::Summary& summary);

/// What is at a path.
enum class ArchiveKind { missing, campaign, foreign, unreadable };
/// Classifies without throwing; `detail` says why for foreign and unreadable.
ArchiveKind inspect_campaign_archive(const std::string& path, std::string* detail);

/// Reads a whole archive; throws ArchiveError naming the file for anything
/// but a readable campaign archive.
CampaignArchive read_campaign_archive(const std::string& path);

} // namespace dustgrow
