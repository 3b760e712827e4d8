// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow measure`: the structure metrics of aggregates made anywhere.
#include "command_support.hpp"
#include "commands.hpp"
#include "dustgrow/core/json.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/archive/aggregate_source.hpp"
#include "dustgrow/metrics/metrics.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace dustgrow::app {

namespace {

struct MeasureOptions {
    std::vector<std::string> files;
    std::string metrics = "anc,fractal_dim,p_abc,p_kbm,p_fes,p_fee,p_ch,p_gcs";
    MetricOptions knobs;
    std::string gcs_method = "exact";
    std::string inertia = "shen";
    bool json = false;
    bool csv = false;
    bool allow_checkpoints = false;
    bool allow_overlaps = false;
    std::string task;    ///< a campaign archive's task
    bool frames = false; ///< every trajectory frame instead of the final aggregate
};

const std::map<std::string, std::string>& option_names() {
    static const std::map<std::string, std::string> names = {
        {"metric", "--metrics"},
        {"points_fee", "--points-fee"},
        {"points_ch", "--points-ch"},
        {"gcs_directions", "--gcs-directions"},
        {"gcs_grid_fraction", "--gcs-grid-fraction"},
        {"mvee_tolerance", "--mvee-tolerance"},
        {"contact_tolerance", "--contact-tolerance"},
        {"gcs_method", "--gcs-method"},
        {"inertia", "--inertia"},
        {"task", "--task"},
        {"frames", "--frames"},
    };
    return names;
}

std::vector<Metric> parse_list(const std::string& text) {
    std::vector<Metric> out;
    std::stringstream stream(text);
    for (std::string name; std::getline(stream, name, ',');) {
        if (!name.empty()) {
            const Metric m = parse_metric(name);
            if (std::find(out.begin(), out.end(), m) != out.end()) {
                throw InputError("metrics", text,
                                 "each metric at most once (" + name + " is listed twice)");
            }
            out.push_back(m);
        }
    }
    if (out.empty()) {
        throw InputError("metric", "(none)",
                         "{anc, fractal_dim, p_abc, p_kbm, p_fes, p_fee, p_ch, p_gcs}");
    }
    return out;
}

std::string metric_json(Metric m, const MetricResult& r) {
    JsonObject o;
    o.number("value", r.value).optional_string("reason", r.reason);
    if (r.radius_cm || m == Metric::p_abc || m == Metric::p_kbm || m == Metric::p_fes ||
        m == Metric::p_fee || m == Metric::p_ch || m == Metric::p_gcs) {
        o.number("radius_cm", r.radius_cm);
    }
    if (!r.alpha.empty()) {
        o.numbers("alpha", r.alpha);
    }
    if (!r.semi_axes_cm.empty()) {
        o.numbers("semi_axes_cm", r.semi_axes_cm);
    }
    if (r.centre_cm) {
        o.numbers("centre_cm", {r.centre_cm->x, r.centre_cm->y, r.centre_cm->z});
    }
    if (m == Metric::fractal_dim) {
        std::vector<double> counts(r.box_counts.begin(), r.box_counts.end());
        std::vector<double> levels(r.fit_levels.begin(), r.fit_levels.end());
        o.numbers("box_counts", counts)
            .numbers("box_sizes_cm", r.box_sizes_cm)
            .numbers("fit_levels", levels)
            .number("r_squared", r.r_squared)
            .boolean("estimate", r.estimate);
    }
    if (r.contacts) {
        o.integer("contacts", static_cast<long long>(*r.contacts));
    }
    if (r.points) {
        o.integer("points", static_cast<long long>(*r.points));
    }
    if (r.hull_vertices) {
        o.integer("hull_vertices", static_cast<long long>(*r.hull_vertices));
    }
    if (r.volume_cm3) {
        o.number("volume_cm3", *r.volume_cm3);
    }
    if (m == Metric::p_gcs) {
        o.number("S_cm2", r.area_cm2).number("S_sd_cm2", r.area_sd_cm2);
        if (r.directions) {
            o.integer("directions", static_cast<long long>(*r.directions));
        }
    }
    return o.str();
}

std::string csv_field(const std::string& text) {
    if (text.find_first_of(",\"\n") == std::string::npos) {
        return text;
    }
    std::string quoted = "\"";
    for (const char c : text) {
        quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
    }
    return quoted + "\"";
}

struct Measured {
    std::string file;
    std::string task;
    std::optional<std::uint32_t> collision;
    std::size_t n;
    double r_eff;
    std::vector<std::pair<Metric, MetricResult>> results;
};

int run_measure(MeasureOptions& o) {
    const std::string name = "dustgrow measure";
    const std::vector<Metric> metrics = parse_list(o.metrics);
    if (o.gcs_method == "exact") {
        o.knobs.gcs_method = CrossSectionMethod::exact;
    } else if (o.gcs_method == "grid") {
        o.knobs.gcs_method = CrossSectionMethod::grid;
    } else {
        throw InputError("gcs_method", o.gcs_method, "{exact, grid}");
    }
    if (o.inertia == "shen") {
        o.knobs.inertia = InertiaMode::shen;
    } else if (o.inertia == "centres") {
        o.knobs.inertia = InertiaMode::centres;
    } else {
        throw InputError("inertia", o.inertia, "{shen, centres}");
    }
    validate(o.knobs);
    if (o.json && o.csv) {
        std::fprintf(stderr, "%s: --json and --csv exclude each other\n", name.c_str());
        return exit_bad_input;
    }
    // Read every file first: a bad one stops the command before any work.
    struct Input {
        std::string file;
        std::string task;
        std::optional<std::uint32_t> collision;
        MonomerSet set;
    };
    std::vector<Input> inputs;
    AggregateSelection selection;
    selection.task = o.task;
    selection.frames = o.frames;
    for (const std::string& file : o.files) {
        try {
            std::vector<SourcedAggregate> found = load_aggregates(file, selection);
            const SourcedAggregate& a = found.front();
            // Trajectory frames are finished collisions, also in a checkpoint.
            if (!o.frames && !a.status.empty() && a.status != "complete" && !o.allow_checkpoints) {
                std::fprintf(stderr,
                             "%s: %s is a checkpoint (status '%s'), not a finished aggregate; "
                             "finish it with dustgrow grow --resume, or pass "
                             "--allow-checkpoints\n",
                             name.c_str(), file.c_str(), a.status.c_str());
                return exit_bad_input;
            }
            for (SourcedAggregate& s : found) {
                inputs.push_back({file, s.task_id, s.collision,
                                  MonomerSet{std::move(s.positions_cm), std::move(s.radii_cm)}});
                validate(inputs.back().set);
                if (!o.allow_overlaps) {
                    try {
                        require_physical_overlaps(inputs.back().set);
                    } catch (const InputError& e) {
                        std::fprintf(stderr,
                                     "%s: %s: %s; no growth produces such an aggregate: pass "
                                     "--allow-overlaps to measure it anyway\n",
                                     name.c_str(), s.label.c_str(), e.what());
                        return exit_bad_input;
                    }
                }
            }
        } catch (const InputError&) {
            throw;
        } catch (const Error& e) {
            std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
            return exit_bad_input;
        }
    }
    std::vector<Measured> rows;
    bool sourced = false; // some row is an archive task or a frame
    for (const Input& in : inputs) {
        Measured row{
            in.file, in.task, in.collision, in.set.centres_cm.size(), effective_radius_cm(in.set),
            {}};
        for (const Metric m : metrics) {
            row.results.emplace_back(m, compute_metric(m, in.set, o.knobs));
        }
        sourced = sourced || !in.task.empty() || in.collision.has_value();
        rows.push_back(std::move(row));
    }
    if (o.json) {
        std::string out = "[";
        for (std::size_t k = 0; k < rows.size(); ++k) {
            std::string inner = "{";
            for (std::size_t j = 0; j < rows[k].results.size(); ++j) {
                const auto& [m, r] = rows[k].results[j];
                inner += (j > 0 ? ", " : "") + json_quote(to_string(m)) + ": " + metric_json(m, r);
            }
            inner += "}";
            JsonObject o2;
            o2.string("file", rows[k].file);
            if (!rows[k].task.empty()) {
                o2.string("task", rows[k].task);
            }
            if (rows[k].collision) {
                o2.integer("collision", static_cast<long long>(*rows[k].collision));
            }
            o2.integer("n_monomers", static_cast<long long>(rows[k].n))
                .number("r_eff_cm", rows[k].r_eff)
                .raw("metrics", inner);
            out += (k > 0 ? ",\n " : "") + o2.str();
        }
        std::printf("%s]\n", out.c_str());
        return exit_ok;
    }
    if (o.csv) {
        std::string header =
            sourced ? "file,task,collision,n_monomers,r_eff_cm" : "file,n_monomers,r_eff_cm";
        for (const Metric m : metrics) {
            const std::string n(to_string(m));
            header += "," + n + "," + n + "_radius_cm," + n + "_reason";
        }
        std::printf("%s\n", header.c_str());
        for (const Measured& row : rows) {
            std::string line = csv_field(row.file) + ",";
            if (sourced) {
                line += row.task + "," +
                        (row.collision ? std::to_string(*row.collision) : std::string()) + ",";
            }
            line += std::to_string(row.n) + "," + format_exact(row.r_eff);
            for (const auto& [m, r] : row.results) {
                line += "," + (r.value ? format_exact(*r.value) : std::string()) + "," +
                        (r.radius_cm ? format_exact(*r.radius_cm) : std::string()) + "," +
                        csv_field(r.reason);
            }
            std::printf("%s\n", line.c_str());
        }
        return exit_ok;
    }
    for (const Measured& row : rows) {
        const std::string where =
            row.file + (row.task.empty() ? "" : " task " + row.task) +
            (row.collision ? " collision " + std::to_string(*row.collision) : "");
        std::printf("%s: %zu monomers, r_eff %s cm\n", where.c_str(), row.n,
                    format_exact(row.r_eff).c_str());
        for (const auto& [m, r] : row.results) {
            const std::string value = r.value ? format_exact(*r.value) : "undefined";
            const std::string radius = r.radius_cm ? "R " + format_exact(*r.radius_cm) + " cm" : "";
            std::printf("  %-12s %-24s %-30s %s\n", std::string(to_string(m)).c_str(),
                        value.c_str(), radius.c_str(), r.reason.c_str());
        }
    }
    return exit_ok;
}

} // namespace

CommandAction add_measure_command(CLI::App& app) {
    auto options = std::make_shared<MeasureOptions>();
    MeasureOptions& o = *options;
    CLI::App* cmd = app.add_subcommand(
        "measure", "Structure metrics of aggregates: dustgrow files (HDF5 or x y z r text) "
                   "and DDSCAT multisphere targets (.targ)");
    cmd->add_option("files", o.files, "aggregate files")->required();
    cmd->add_option("--metrics", o.metrics, "comma-separated metric names")->capture_default_str();
    cmd->add_option("--points-fee", o.knobs.points_fee, "Fibonacci points per sphere for p_fee")
        ->capture_default_str();
    cmd->add_option("--points-ch", o.knobs.points_ch, "Fibonacci points per sphere for p_ch")
        ->capture_default_str();
    cmd->add_option("--gcs-directions", o.knobs.gcs_directions,
                    "random isotropic directions averaged by p_gcs")
        ->capture_default_str();
    cmd->add_option("--gcs-method", o.gcs_method,
                    "p_gcs shadow area: exact (union of disks) | grid (the paper's raster)")
        ->capture_default_str();
    cmd->add_option("--gcs-grid-fraction", o.knobs.gcs_grid_fraction,
                    "grid spacing of --gcs-method grid, in units of r_min")
        ->capture_default_str();
    cmd->add_option("--inertia", o.inertia,
                    "p_abc/p_kbm inertia: shen (with each sphere's own inertia) | centres "
                    "(point masses, as the paper's analysis)")
        ->capture_default_str();
    cmd->add_option("--mvee-tolerance", o.knobs.mvee_tolerance,
                    "p_fee: Todd-Yildirim stopping tolerance")
        ->capture_default_str();
    cmd->add_option("--contact-tolerance", o.knobs.contact_tolerance,
                    "anc: spheres touch when d <= (r_i + r_j)(1 + tolerance)")
        ->capture_default_str();
    add_seed_option(*cmd, "--seed", o.knobs.seed, "seed of the p_gcs directions");
    cmd->add_flag("--allow-checkpoints", o.allow_checkpoints,
                  "also measure unfinished (growing or relaxing) dustgrow files");
    cmd->add_flag("--allow-overlaps", o.allow_overlaps,
                  "also measure aggregates no growth produces (two monomers overlapping by "
                  "more than 0.5 r_min, coincident centres): foreign data");
    cmd->add_option("--task", o.task,
                    "with a campaign archive: the task to measure (its 16-hex-digit id or a "
                    "unique prefix)");
    cmd->add_flag("--frames", o.frames,
                  "measure every stored trajectory frame (the aggregate after each collision, "
                  "grown with --trajectory or [output] trajectory) instead of the final "
                  "aggregate; one row per frame, with its collision");
    cmd->add_flag("--json", o.json, "a JSON list, one object per file");
    cmd->add_flag("--csv", o.csv, "CSV, one row per file");
    return [options, cmd]() -> int {
        if (!cmd->parsed()) {
            return -1;
        }
        return run_reporting_errors("dustgrow measure", option_names(),
                                    [&] { return run_measure(*options); });
    };
}

} // namespace dustgrow::app
