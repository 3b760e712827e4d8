// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow export`: aggregates as files the usual viewers open (OVITO, ASE,
// ParaView): extended XYZ, legacy VTK, and an XDMF sidecar of the HDF5 file.
#include "command_support.hpp"
#include "commands.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/archive/aggregate_source.hpp"
#include "dustgrow/core/text.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace dustgrow::app {

namespace {

struct ExportOptions {
    std::string file;
    std::string format; ///< xyz | vtk | xdmf; empty: from --out's extension
    std::string out;
    std::string task;
    bool frames = false;
    long long frame = -1; ///< one trajectory frame (after this collision)
    bool force = false;
};

const std::map<std::string, std::string>& option_names() {
    static const std::map<std::string, std::string> names = {
        {"format", "--format"}, {"task", "--task"}, {"frames", "--frames"},
        {"frame", "--frame"},   {"out", "--out"},
    };
    return names;
}

std::string extension_of(const std::string& path) {
    return std::filesystem::path(path).extension().string();
}

std::string format_from_extension(const std::string& out) {
    const std::string e = extension_of(out);
    if (e == ".xyz" || e == ".extxyz") {
        return "xyz";
    }
    if (e == ".vtk") {
        return "vtk";
    }
    if (e == ".xdmf" || e == ".xmf") {
        return "xdmf";
    }
    throw InputError("format", "(from --out " + out + ")",
                     "xyz, vtk or xdmf: give --format, or end --out in .xyz, .vtk or .xdmf");
}

std::string quoted(const std::string& text) {
    std::string q;
    for (const char c : text) {
        q += (c == '"' || c == '\n') ? '\'' : c;
    }
    return q;
}

/// Extended XYZ (one block per aggregate): species X (a dummy element, which
/// ASE and OVITO accept), positions and radius in cm.
std::string extended_xyz(const std::vector<SourcedAggregate>& aggregates) {
    std::ostringstream out;
    for (const SourcedAggregate& a : aggregates) {
        out << a.radii_cm.size() << "\n"
            << "Properties=species:S:1:pos:R:3:radius:R:1 pbc=\"F F F\" units=cm "
            << "source=\"" << quoted(a.label) << "\"";
        if (a.collision) {
            out << " collision=" << *a.collision;
        }
        out << "\n";
        for (std::size_t i = 0; i < a.radii_cm.size(); ++i) {
            const Vec3& x = a.positions_cm[i];
            out << "X " << format_exact(x.x) << " " << format_exact(x.y) << " " << format_exact(x.z)
                << " " << format_exact(a.radii_cm[i]) << "\n";
        }
    }
    return out.str();
}

/// Legacy VTK (ASCII): the centres as points, one vertex cell each, and the
/// radius as a point scalar (ParaView: Point Gaussian or Glyph, scaled by it).
std::string legacy_vtk(const SourcedAggregate& a) {
    const std::size_t n = a.radii_cm.size();
    std::ostringstream out;
    out << "# vtk DataFile Version 3.0\n"
        << "dustgrow aggregate " << quoted(a.label) << " (cm)\n"
        << "ASCII\nDATASET UNSTRUCTURED_GRID\n"
        << "POINTS " << n << " double\n";
    for (const Vec3& x : a.positions_cm) {
        out << format_exact(x.x) << " " << format_exact(x.y) << " " << format_exact(x.z) << "\n";
    }
    out << "CELLS " << n << " " << 2 * n << "\n";
    for (std::size_t i = 0; i < n; ++i) {
        out << "1 " << i << "\n";
    }
    out << "CELL_TYPES " << n << "\n";
    for (std::size_t i = 0; i < n; ++i) {
        out << "1\n";
    }
    out << "POINT_DATA " << n << "\nSCALARS radius_cm double 1\nLOOKUP_TABLE default\n";
    for (const double r : a.radii_cm) {
        out << format_exact(r) << "\n";
    }
    return out.str();
}

/// One XDMF grid pointing at the HDF5 datasets (`file` relative to the XDMF).
std::string xdmf_grid(const SourcedAggregate& a, const std::string& file,
                      const std::string& indent) {
    const std::size_t n = a.radii_cm.size();
    const std::string name =
        a.collision ? "collision_" + std::to_string(*a.collision) : std::string("aggregate");
    std::ostringstream out;
    out << indent << "<Grid Name=\"" << name << "\" GridType=\"Uniform\">\n";
    if (a.collision) {
        out << indent << "  <Time Value=\"" << *a.collision << "\"/>\n";
    }
    out << indent << "  <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
        << "\" NodesPerElement=\"1\">\n"
        << indent << "    <DataItem Dimensions=\"" << n
        << " 1\" NumberType=\"Int\" Precision=\"4\" Format=\"XML\">";
    for (std::size_t i = 0; i < n; ++i) {
        out << (i > 0 ? " " : "") << i;
    }
    out << "</DataItem>\n"
        << indent << "  </Topology>\n"
        << indent << "  <Geometry GeometryType=\"XYZ\">\n"
        << indent << "    <DataItem Dimensions=\"" << n
        << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << file << ":"
        << a.hdf5_group << "/positions_cm</DataItem>\n"
        << indent << "  </Geometry>\n"
        << indent << "  <Attribute Name=\"radius_cm\" AttributeType=\"Scalar\" Center=\"Node\">\n"
        << indent << "    <DataItem Dimensions=\"" << n
        << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << file << ":" << a.hdf5_group
        << "/radii_cm</DataItem>\n"
        << indent << "  </Attribute>\n"
        << indent << "</Grid>\n";
    return out.str();
}

/// The XDMF sidecar: one grid, or a temporal collection of the frames
/// (Time = the collision), positions and radii read from the HDF5 file.
std::string xdmf(const std::vector<SourcedAggregate>& aggregates, const std::string& out_path) {
    const SourcedAggregate& first = aggregates.front();
    namespace fs = std::filesystem;
    const fs::path dir = fs::absolute(fs::path(out_path)).parent_path();
    std::string file = fs::absolute(fs::path(first.hdf5_file)).lexically_normal().string();
    const fs::path relative = fs::path(file).lexically_relative(dir);
    if (!relative.empty()) {
        file = relative.string();
    }
    if (file.find_first_of(":<>&\"") != std::string::npos) {
        throw InputError("out", out_path,
                         "a place from which the HDF5 file's path has no ':', '<', '>', '&' or "
                         "'\"' (XDMF separates the file from the dataset by ':')");
    }
    std::ostringstream out;
    out << "<?xml version=\"1.0\" ?>\n"
        << "<!-- dustgrow aggregate " << quoted(first.label)
        << ": positions and radius in cm, read from the HDF5 file -->\n"
        << "<Xdmf Version=\"3.0\">\n  <Domain>\n";
    if (aggregates.size() == 1 && !first.collision) {
        out << xdmf_grid(first, file, "    ");
    } else {
        out << "    <Grid Name=\"trajectory\" GridType=\"Collection\" "
               "CollectionType=\"Temporal\">\n";
        for (const SourcedAggregate& a : aggregates) {
            out << xdmf_grid(a, file, "      ");
        }
        out << "    </Grid>\n";
    }
    out << "  </Domain>\n</Xdmf>\n";
    return out.str();
}

int run_export(ExportOptions& o) {
    const std::string name = "dustgrow export";
    const std::string format = o.format.empty() ? format_from_extension(o.out) : o.format;
    if (format != "xyz" && format != "vtk" && format != "xdmf") {
        throw InputError("format", o.format, "xyz, vtk or xdmf");
    }
    if (o.frames && o.frame >= 0) {
        throw InputError("frame", std::to_string(o.frame),
                         "either --frames (every frame) or --frame K (one), not both");
    }
    if (format == "vtk" && o.frames) {
        throw InputError("frames", "with --format vtk",
                         "--frame K: a legacy VTK file holds one aggregate (xyz and xdmf hold "
                         "the whole trajectory)");
    }
    if (std::filesystem::exists(o.out) && !o.force) {
        std::fprintf(stderr, "%s: %s exists; pass --force to replace it\n", name.c_str(),
                     o.out.c_str());
        return exit_bad_input;
    }
    AggregateSelection selection;
    selection.task = o.task;
    selection.frames = o.frames || o.frame >= 0;
    std::vector<SourcedAggregate> aggregates;
    try {
        aggregates = load_aggregates(o.file, selection);
    } catch (const InputError&) {
        throw;
    } catch (const Error& e) {
        std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
        return exit_bad_input;
    }
    if (o.frame >= 0) {
        std::vector<SourcedAggregate> one;
        std::string stored;
        for (SourcedAggregate& a : aggregates) {
            stored += (stored.empty() ? "" : ", ") + std::to_string(*a.collision);
            if (static_cast<long long>(*a.collision) == o.frame) {
                one.push_back(std::move(a));
            }
        }
        if (one.empty()) {
            throw InputError("frame", std::to_string(o.frame),
                             "a stored frame of " + o.file + " (collisions " + stored + ")");
        }
        aggregates = std::move(one);
    }
    if (format == "xdmf" && aggregates.front().hdf5_file.empty()) {
        throw InputError("format", "xdmf",
                         "xyz or vtk for " + o.file +
                             ": an XDMF sidecar points into an HDF5 file, and this is none");
    }
    if (!aggregates.front().status.empty() && aggregates.front().status != "complete" &&
        !selection.frames) {
        std::fprintf(stderr,
                     "%s: note: %s is a checkpoint (status '%s'), not a finished "
                     "aggregate\n",
                     name.c_str(), o.file.c_str(), aggregates.front().status.c_str());
    }
    const std::string content = format == "xyz"   ? extended_xyz(aggregates)
                                : format == "vtk" ? legacy_vtk(aggregates.front())
                                                  : xdmf(aggregates, o.out);
    try {
        write_file_atomically(o.out, content);
    } catch (const Error& e) {
        std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
        return exit_bad_input;
    }
    std::fprintf(stderr, "%s: wrote %s (%s, %zu aggregate%s, %zu monomers%s)\n", name.c_str(),
                 o.out.c_str(), format.c_str(), aggregates.size(),
                 aggregates.size() == 1 ? "" : "s", aggregates.back().radii_cm.size(),
                 aggregates.size() == 1 ? "" : " in the last");
    return exit_ok;
}

} // namespace

CommandAction add_export_command(CLI::App& app) {
    auto options = std::make_shared<ExportOptions>();
    ExportOptions& o = *options;
    CLI::App* cmd = app.add_subcommand(
        "export",
        "Aggregates for viewers: extended XYZ with a radius column (OVITO, ASE), legacy VTK "
        "points with a radius array, or an XDMF sidecar of the HDF5 file (ParaView); lengths "
        "in cm");
    cmd->add_option("file", o.file,
                    "a dustgrow aggregate file (HDF5 or x y z r text), a DDSCAT .targ, or a "
                    "campaign archive (with --task)")
        ->required();
    cmd->add_option("--out", o.out, "the file to write (never replaced without --force)")
        ->required();
    cmd->add_option("--format", o.format,
                    "xyz | vtk | xdmf (default: from --out's extension: .xyz/.extxyz, .vtk, "
                    ".xdmf/.xmf)");
    cmd->add_option("--task", o.task,
                    "the campaign archive's task: its 16-hex-digit id or a unique prefix "
                    "(campaign status and the archive's /tasks groups name them)");
    cmd->add_flag("--frames", o.frames,
                  "the whole trajectory (the aggregate after every stored collision): one "
                  "XYZ block, or one XDMF time step, per frame");
    cmd->add_option("--frame", o.frame, "only the trajectory frame after collision K");
    cmd->add_flag("--force", o.force, "replace an existing --out");
    return [options, cmd]() -> int {
        if (!cmd->parsed()) {
            return -1;
        }
        return run_reporting_errors("dustgrow export", option_names(),
                                    [&] { return run_export(*options); });
    };
}

} // namespace dustgrow::app
