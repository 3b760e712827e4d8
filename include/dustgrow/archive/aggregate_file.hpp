// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The aggregate file (HDF5) and the plain-text exchange format; the one
/// reader every later command uses. Layout (schema 1), also in README.md and
/// in each object's `description` and `units` attributes:
///
///   /                      format, schema_version, code_version, status
///                          (growing | relaxing | complete), provenance
///   /parameters            every parameter of the growth as attributes, and
///                          their canonical text
///   /aggregate             positions_cm (N×3), radii_cm (N), velocities_cm_s
///                          (N×3), spins_rad_s (N×3)
///   /collisions            the per-collision table, one 1-D dataset per column
///   /state                 what a resume needs beyond /aggregate: forces,
///                          torques, the contact history, relaxation progress
///   /trajectory/collision_K  positions_cm and radii_cm after collision K
///                          (with --trajectory)

#include "dustgrow/core/error.hpp"
#include "dustgrow/core/vec3.hpp"
#include "dustgrow/growth/growth.hpp"

#include <string>
#include <vector>

namespace dustgrow {

inline constexpr int aggregate_schema_version = 1;
inline constexpr const char* aggregate_format_name = "dustgrow aggregate";

/// A file that cannot be read or written as asked (I/O failure, foreign or
/// corrupt content). The message names the file and what is wrong.
class ArchiveError : public Error {
public:
    using Error::Error;
};

/// Facts about the run that wrote a file: recorded, but not a function of the
/// parameters (so excluded from reproducibility comparisons).
struct RunProvenance {
    int threads = 1;
    double total_wall_s = 0.0;
};

/// Writes the state as an aggregate file, atomically: a temporary file in the
/// same directory is written, flushed and fsync'd, then renamed over `path`,
/// and the directory is fsync'd. A crash at any instant leaves either the old
/// or the new file, never a torn one.
void write_growth_file(const std::string& path, const GrowthState& state,
                       const RunProvenance& provenance);

/// Reads a state written by write_growth_file (to resume it).
GrowthState read_growth_file(const std::string& path);

/// The same file as bytes (an HDF5 file image, written in memory): how a
/// worker sends a checkpoint to the master, which writes it as a file.
std::string growth_file_image(const GrowthState& state, const RunProvenance& provenance);
/// Reads a state from such an image; `name` is used in messages.
GrowthState read_growth_image(const std::string& image, const std::string& name);

/// Centres and radii of an aggregate, from any supported format.
struct Aggregate {
    std::vector<Vec3> positions_cm;
    std::vector<double> radii_cm;
    std::string format; ///< "dustgrow-hdf5", "text" or "ddscat-targ"
    /// For dustgrow files the status attribute: "complete", or "growing" /
    /// "relaxing" for a checkpoint (not yet the final aggregate); empty otherwise.
    std::string status;
};

/// Loads an aggregate from a dustgrow HDF5 file, a DDSCAT multisphere target
/// (`.targ`: count on line 1, 5 header lines, then `x y z a …` per sphere) or
/// an `x y z r` text file (cm; blank lines and lines starting with '#' ignored). Throws
/// ArchiveError naming the file and the problem for foreign, corrupt or invalid content (non-finite
/// values, radii ≤ 0, no monomers).
Aggregate load_aggregate(const std::string& path);

/// Writes `x y z r` per line (cm, round-trip precision) after a '#' header,
/// atomically like write_growth_file.
void write_aggregate_text(const std::string& path, const ParticleState& particles,
                          const std::string& header);

/// Writes `content` to `path` atomically (temporary file, fsync, rename,
/// directory fsync).
void write_file_atomically(const std::string& path, const std::string& content);

} // namespace dustgrow
