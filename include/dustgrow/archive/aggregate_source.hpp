// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// Aggregates wherever they are stored: an aggregate file (HDF5, text or
/// DDSCAT target), one task of a campaign archive, or the trajectory frames
/// (the aggregate after every collision) of either. What `dustgrow measure`
/// and `dustgrow export` read, with where each came from (the HDF5 file and
/// group, which an XDMF sidecar points at).

#include "dustgrow/core/vec3.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dustgrow {

/// Which aggregates of a file.
struct AggregateSelection {
    /// A campaign archive's task: its 16-hex-digit id or a unique prefix of at
    /// least 4 digits. Required for an archive, refused for any other file.
    std::string task;
    /// Every trajectory frame instead of the final aggregate.
    bool frames = false;
};

struct SourcedAggregate {
    std::string label;      ///< "agg.h5", "paper.h5 task 0123…", "… collision 12"
    std::string hdf5_file;  ///< the HDF5 file holding it (empty for text and .targ)
    std::string hdf5_group; ///< its group there (positions_cm, radii_cm inside)
    std::string task_id;    ///< the archive task (empty otherwise)
    std::optional<std::uint32_t> collision; ///< the trajectory frame (after this collision)
    /// dustgrow aggregate files: their status attribute (complete, growing,
    /// relaxing); archive tasks: "complete"; foreign files: empty.
    std::string status;
    std::vector<Vec3> positions_cm;
    std::vector<double> radii_cm;
};

/// The selected aggregates of `path`, in collision order for frames. Throws
/// ArchiveError naming the file (foreign or corrupt content, a missing or
/// ambiguous task, a failed task, no trajectory) and InputError for a
/// selection the file cannot have (a task of a file that is no archive,
/// frames of a text file).
std::vector<SourcedAggregate> load_aggregates(const std::string& path,
                                              const AggregateSelection& selection);

/// The task ids of a campaign archive (in id order); throws ArchiveError for
/// anything else.
std::vector<std::string> archive_task_ids(const std::string& path);

} // namespace dustgrow
