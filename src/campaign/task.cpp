// SPDX-License-Identifier: GPL-3.0-or-later
// Tasks and their identity (campaign.md §2).
#include "dustgrow/campaign/task.hpp"

#include "dustgrow/core/error.hpp"
#include "dustgrow/core/hash.hpp"

#include <cstdio>

namespace dustgrow::campaign {
namespace {

void append_line(std::string& out, std::string_view name, std::string_view value) {
    out.append(name).append(" = ").append(value).append("\n");
}

/// The seed of every task of one replica: a function of (campaign seed,
/// replica) only, so the same replica of two groups shares its random
/// numbers' key prefix (its stream still differs by the growth identity).
std::uint64_t task_seed(std::uint64_t campaign_seed, std::uint32_t replica) {
    std::string text = "dustgrow task seed\n";
    append_line(text, "campaign_seed", std::to_string(campaign_seed));
    append_line(text, "replica", std::to_string(replica));
    return stable_hash64(text);
}

std::string metric_list_text(const std::vector<Metric>& metrics) {
    std::string out;
    for (std::size_t i = 0; i < metrics.size(); ++i) {
        if (i > 0) {
            out += ',';
        }
        out += to_string(metrics[i]);
    }
    return out;
}

} // namespace

std::string task_id_text(std::uint64_t id) {
    char buffer[17];
    std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(id));
    return {buffer, 16};
}

std::string canonical_text(const MetricOptions& o) {
    std::string out;
    append_line(out, "points_fee", std::to_string(o.points_fee));
    append_line(out, "points_ch", std::to_string(o.points_ch));
    append_line(out, "gcs_directions", std::to_string(o.gcs_directions));
    append_line(out, "gcs_method", o.gcs_method == CrossSectionMethod::exact ? "exact" : "grid");
    append_line(out, "gcs_grid_fraction", format_exact(o.gcs_grid_fraction));
    append_line(out, "inertia", o.inertia == InertiaMode::shen ? "shen" : "centres");
    append_line(out, "mvee_tolerance", format_exact(o.mvee_tolerance));
    append_line(out, "contact_tolerance", format_exact(o.contact_tolerance));
    // The seed is not written: it is the task seed, written by the task.
    return out;
}

std::string canonical_text(const Task& task) {
    std::string out = canonical_text(task.growth);
    append_line(out, "seed", std::to_string(task.growth.seed));
    append_line(out, "replica", std::to_string(task.coordinates.replica));
    append_line(out, "coordinate_temperature_K", format_exact(task.coordinates.temperature_K));
    append_line(out, "metrics", metric_list_text(task.metrics));
    out += canonical_text(task.metric_options);
    return out;
}

Task make_task(const TaskCoordinates& coordinates, const PhysicsParameters& physics,
               std::uint64_t campaign_seed, const std::vector<Metric>& metrics,
               const MetricOptions& metric_options) {
    Task task;
    task.coordinates = coordinates;
    const std::uint64_t seed = task_seed(campaign_seed, coordinates.replica);

    GrowthParameters& g = task.growth;
    g.physics = physics;
    g.method = coordinates.method;
    g.distribution = coordinates.distribution;
    g.n_monomers = coordinates.n_monomers;
    g.temperature_K = coordinates.temperature_K;
    if (coordinates.method == GrowthMethod::sticking && coordinates.temperature_K == 0.0) {
        // A sticking task whose set gives no temperature (coordinate 0, "not
        // applicable"). Sticking never reads the temperature (physics.md §9),
        // but GrowthParameters must hold a valid one: 1 K, a placeholder. The
        // coordinate (0) is what the task text and the statistics use.
        g.temperature_K = 1.0;
    }
    g.seed = seed;
    g.relax = true;
    validate(g);

    task.metrics = metrics;
    task.metric_options = metric_options;
    task.metric_options.seed = seed;
    validate(task.metric_options);

    task.id = stable_hash64(canonical_text(task));

    const double n = static_cast<double>(coordinates.n_monomers);
    if (coordinates.method == GrowthMethod::collision) {
        const double spread = coordinates.distribution == RadiusDistribution::lognormal ? 1.3 : 1.0;
        task.expected_cost = n * n * n * spread;
    } else {
        task.expected_cost = n * n * 0.05;
    }
    return task;
}

std::string group_label(const GroupKey& g) {
    std::string label = std::string(to_string(g.method)) + "/" +
                        std::string(to_string(g.distribution)) +
                        "/N=" + std::to_string(g.n_monomers);
    if (g.temperature_K > 0) {
        label += "/T=" + format_exact(g.temperature_K) + "K";
    }
    return label;
}

} // namespace dustgrow::campaign
