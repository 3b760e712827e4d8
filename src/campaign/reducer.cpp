// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/campaign/reducer.hpp"

#include "dustgrow/core/error.hpp"
#include "dustgrow/core/json.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <iterator>
#include <string_view>
#include <tuple>
#include <utility>

namespace dustgrow::campaign {
namespace {

constexpr std::size_t metric_count = std::size(all_metrics);

/// Position of `metric` in `all_metrics` (the output order of metrics).
std::size_t metric_index(Metric metric) {
    for (std::size_t i = 0; i < metric_count; ++i) {
        if (all_metrics[i] == metric) {
            return i;
        }
    }
    throw InputError("metric", std::to_string(static_cast<int>(metric)), "one of all_metrics");
}

/// One metric of one group while merging: its defined values in task-id
/// order and how many tasks left it undefined.
struct MetricAccumulator {
    bool seen = false;
    std::vector<double> values;
    std::uint64_t undefined = 0;
};

using GroupAccumulator = std::array<MetricAccumulator, metric_count>;

GroupStatistic statistic_of(const GroupKey& group, Metric metric, const MetricAccumulator& acc) {
    GroupStatistic s;
    s.group = group;
    s.metric = metric;
    s.n = acc.values.size();
    s.n_undefined = acc.undefined;
    if (s.n == 0) {
        return s; // mean stays 0.0 and is written as undefined
    }
    double sum = 0.0;
    for (const double x : acc.values) {
        sum += x;
    }
    const auto n = static_cast<double>(s.n);
    s.mean = sum / n;
    if (s.n >= 2) {
        double squares = 0.0;
        for (const double x : acc.values) {
            const double d = x - s.mean;
            squares += d * d;
        }
        const double sd = std::sqrt(squares / (n - 1.0));
        s.sd = sd;
        s.se = sd / std::sqrt(n);
    }
    return s;
}

/// Whether a group statistic can be a point of a temperature fit.
bool usable_for_slope(const GroupStatistic& s) {
    return s.group.temperature_K > 0.0 && s.n >= 2 && s.se && std::isfinite(*s.se) && *s.se > 0.0;
}

TemperatureSlope fit_slope(const std::vector<const GroupStatistic*>& groups) {
    TemperatureSlope fit;
    const GroupStatistic& first = *groups.front();
    fit.method = first.group.method;
    fit.distribution = first.group.distribution;
    fit.n_monomers = first.group.n_monomers;
    fit.metric = first.metric;

    std::vector<std::array<double, 3>> points; // x = ln T, y = mean, w = 1/se²
    for (const GroupStatistic* s : groups) {
        if (usable_for_slope(*s)) {
            const double se = *s->se;
            points.push_back({std::log(s->group.temperature_K), s->mean, 1.0 / (se * se)});
        }
    }
    fit.temperatures = points.size();
    if (points.size() < 2) {
        return fit;
    }
    double sw = 0.0;
    double swx = 0.0;
    double swy = 0.0;
    for (const auto& [x, y, w] : points) {
        sw += w;
        swx += w * x;
        swy += w * y;
    }
    const double x_mean = swx / sw;
    const double y_mean = swy / sw;
    double sxx = 0.0;
    double sxy = 0.0;
    for (const auto& [x, y, w] : points) {
        const double dx = x - x_mean;
        sxx += w * dx * dx;
        sxy += w * dx * (y - y_mean);
    }
    if (!(sxx > 0.0) || !std::isfinite(sxx)) {
        return fit;
    }
    fit.slope = sxy / sxx;
    fit.uncertainty = 1.0 / std::sqrt(sxx);
    return fit;
}

DistributionRatio ratio_of(const GroupStatistic& constant, const GroupStatistic& lognormal) {
    DistributionRatio r;
    r.method = constant.group.method;
    r.n_monomers = constant.group.n_monomers;
    r.temperature_K = constant.group.temperature_K;
    r.metric = constant.metric;
    if (!constant.se || !lognormal.se || constant.mean == 0.0 || lognormal.mean == 0.0) {
        return r;
    }
    const double ratio = constant.mean / lognormal.mean;
    const double rc = *constant.se / constant.mean;
    const double rl = *lognormal.se / lognormal.mean;
    r.ratio = ratio;
    r.uncertainty = std::abs(ratio) * std::sqrt(rc * rc + rl * rl);
    return r;
}

std::string number_cell(std::optional<double> value) {
    return value ? format_exact(*value) : std::string();
}

std::string temperature_cell(double temperature_K) {
    return temperature_K == 0.0 ? std::string() : format_exact(temperature_K);
}

std::optional<double> defined_mean(const GroupStatistic& s) {
    return s.n > 0 ? std::optional<double>(s.mean) : std::nullopt;
}

std::optional<double> temperature_value(double temperature_K) {
    return temperature_K == 0.0 ? std::nullopt : std::optional<double>(temperature_K);
}

long long as_integer(std::uint64_t value) {
    return static_cast<long long>(value);
}

/// `value` with `digits` significant digits (printf %g).
std::string significant(double value, int digits) {
    char text[64];
    std::snprintf(text, sizeof text, "%.*g", digits, value);
    return text;
}

std::string mean_pm(double mean, std::optional<double> se) {
    std::string out = significant(mean, 4);
    if (se) {
        out += "\u00b1" + significant(*se, 2);
    }
    return out;
}

/// Display width of UTF-8 text (code points; the table uses no wide ones).
std::size_t display_width(std::string_view text) {
    std::size_t width = 0;
    for (const char ch : text) {
        if ((static_cast<unsigned char>(ch) & 0xC0) != 0x80) {
            ++width;
        }
    }
    return width;
}

/// `text` left-aligned in a field of `width` columns, plus one space.
std::string cell(std::string_view text, std::size_t width) {
    std::string out(text);
    const std::size_t w = display_width(text);
    if (w < width) {
        out.append(width - w, ' ');
    }
    return out + ' ';
}

std::string trim_right(std::string line) {
    while (!line.empty() && line.back() == ' ') {
        line.pop_back();
    }
    return line;
}

std::string temperature_text(double temperature_K) {
    return temperature_K == 0.0 ? std::string("-") : significant(temperature_K, 6);
}

constexpr std::size_t method_width = 10;
constexpr std::size_t distribution_width = 12;
constexpr std::size_t n_monomers_width = 8;
constexpr std::size_t temperature_width = 8;
constexpr std::size_t count_width = 6;
constexpr std::size_t metric_width = 16;

} // namespace

void Reducer::add(TaskMetrics task) {
    const std::uint64_t id = task.task_id;
    tasks_.insert_or_assign(id, std::move(task));
}

Summary Reducer::summarize() const {
    // Merge in task-id order (the order of the map).
    std::map<GroupKey, GroupAccumulator> merged;
    for (const auto& [id, task] : tasks_) {
        GroupAccumulator& group = merged[task.group];
        for (const auto& [metric, value] : task.values) {
            MetricAccumulator& acc = group[metric_index(metric)];
            acc.seen = true;
            acc.values.push_back(value);
        }
        for (const Metric metric : task.undefined) {
            MetricAccumulator& acc = group[metric_index(metric)];
            acc.seen = true;
            ++acc.undefined;
        }
    }

    Summary summary;
    summary.tasks = tasks_.size();
    for (const auto& [key, group] : merged) {
        for (std::size_t i = 0; i < metric_count; ++i) {
            if (group[i].seen) {
                summary.groups.push_back(statistic_of(key, all_metrics[i], group[i]));
            }
        }
    }

    // Temperature fits per (method, distribution, N, metric), over the groups
    // with a temperature.
    using FitKey = std::tuple<GrowthMethod, RadiusDistribution, std::uint32_t, std::size_t>;
    std::map<FitKey, std::vector<const GroupStatistic*>> fits;
    for (const GroupStatistic& s : summary.groups) {
        if (s.group.temperature_K > 0.0) {
            fits[{s.group.method, s.group.distribution, s.group.n_monomers, metric_index(s.metric)}]
                .push_back(&s);
        }
    }
    for (const auto& [key, groups] : fits) {
        summary.slopes.push_back(fit_slope(groups));
    }

    // Ratios constant/lognormal per (method, N, T, metric) where both exist.
    using RatioKey = std::tuple<GrowthMethod, std::uint32_t, double, std::size_t>;
    std::map<RatioKey, std::pair<const GroupStatistic*, const GroupStatistic*>> pairs;
    for (const GroupStatistic& s : summary.groups) {
        auto& pair = pairs[{s.group.method, s.group.n_monomers, s.group.temperature_K,
                            metric_index(s.metric)}];
        if (s.group.distribution == RadiusDistribution::constant) {
            pair.first = &s;
        } else if (s.group.distribution == RadiusDistribution::lognormal) {
            pair.second = &s;
        }
    }
    for (const auto& [key, pair] : pairs) {
        if (pair.first && pair.second) {
            summary.ratios.push_back(ratio_of(*pair.first, *pair.second));
        }
    }
    return summary;
}

std::string summary_csv(const Summary& summary) {
    std::string out =
        "statistic,method,distribution,n_monomers,temperature_K,metric,n,value,sd,se\n";
    for (const GroupStatistic& s : summary.groups) {
        out += "group,";
        out += to_string(s.group.method);
        out += ',';
        out += to_string(s.group.distribution);
        out += ',' + std::to_string(s.group.n_monomers);
        out += ',' + temperature_cell(s.group.temperature_K);
        out += ',';
        out += to_string(s.metric);
        out += ',' + std::to_string(s.n);
        out += ',' + number_cell(defined_mean(s));
        out += ',' + number_cell(s.sd);
        out += ',' + number_cell(s.se) + '\n';
    }
    for (const TemperatureSlope& f : summary.slopes) {
        out += "slope_ln_T,";
        out += to_string(f.method);
        out += ',';
        out += to_string(f.distribution);
        out += ',' + std::to_string(f.n_monomers) + ",,";
        out += to_string(f.metric);
        out += ',' + std::to_string(f.temperatures);
        out += ',' + number_cell(f.slope) + ',';
        out += ',' + number_cell(f.uncertainty) + '\n';
    }
    for (const DistributionRatio& r : summary.ratios) {
        out += "ratio_constant_lognormal,";
        out += to_string(r.method);
        out += ",constant/lognormal," + std::to_string(r.n_monomers);
        out += ',' + temperature_cell(r.temperature_K);
        out += ',';
        out += to_string(r.metric);
        out += ",," + number_cell(r.ratio) + ',';
        out += ',' + number_cell(r.uncertainty) + '\n';
    }
    return out;
}

std::string summary_json(const Summary& summary) {
    std::vector<std::string> groups;
    groups.reserve(summary.groups.size());
    for (const GroupStatistic& s : summary.groups) {
        JsonObject o;
        o.string("method", to_string(s.group.method))
            .string("distribution", to_string(s.group.distribution))
            .integer("n_monomers", s.group.n_monomers)
            .number("temperature_K", temperature_value(s.group.temperature_K))
            .string("metric", to_string(s.metric))
            .integer("n", as_integer(s.n))
            .integer("n_undefined", as_integer(s.n_undefined))
            .number("mean", defined_mean(s))
            .number("sd", s.sd)
            .number("se", s.se);
        groups.push_back(o.str());
    }
    std::vector<std::string> slopes;
    slopes.reserve(summary.slopes.size());
    for (const TemperatureSlope& f : summary.slopes) {
        JsonObject o;
        o.string("method", to_string(f.method))
            .string("distribution", to_string(f.distribution))
            .integer("n_monomers", f.n_monomers)
            .string("metric", to_string(f.metric))
            .integer("temperatures", as_integer(f.temperatures))
            .number("slope", f.slope)
            .number("uncertainty", f.uncertainty);
        slopes.push_back(o.str());
    }
    std::vector<std::string> ratios;
    ratios.reserve(summary.ratios.size());
    for (const DistributionRatio& r : summary.ratios) {
        JsonObject o;
        o.string("method", to_string(r.method))
            .integer("n_monomers", r.n_monomers)
            .number("temperature_K", temperature_value(r.temperature_K))
            .string("metric", to_string(r.metric))
            .number("ratio", r.ratio)
            .number("uncertainty", r.uncertainty);
        ratios.push_back(o.str());
    }
    JsonObject root;
    root.integer("tasks", as_integer(summary.tasks))
        .raw("groups", json_array(groups))
        .raw("temperature_slopes", json_array(slopes))
        .raw("ratios", json_array(ratios));
    return root.str();
}

std::string summary_table(const Summary& summary, const std::vector<Metric>& metrics) {
    const auto shown = [&](Metric m) {
        return std::find(metrics.begin(), metrics.end(), m) != metrics.end();
    };
    std::string out;

    // Groups: one row each, one column per requested metric.
    std::string header = cell("method", method_width) + cell("distribution", distribution_width) +
                         cell("N", n_monomers_width) + cell("T [K]", temperature_width) +
                         cell("n", count_width);
    for (const Metric m : metrics) {
        header += cell(to_string(m), metric_width);
    }
    out += trim_right(header) + '\n';
    for (std::size_t i = 0; i < summary.groups.size();) {
        const GroupKey& key = summary.groups[i].group;
        std::size_t end = i;
        std::uint64_t n = 0;
        while (end < summary.groups.size() && summary.groups[end].group == key) {
            n = std::max(n, summary.groups[end].n);
            ++end;
        }
        std::string row = cell(to_string(key.method), method_width) +
                          cell(to_string(key.distribution), distribution_width) +
                          cell(std::to_string(key.n_monomers), n_monomers_width) +
                          cell(temperature_text(key.temperature_K), temperature_width) +
                          cell(std::to_string(n), count_width);
        for (const Metric m : metrics) {
            std::string text = "-"; // not measured in this group
            for (std::size_t j = i; j < end; ++j) {
                const GroupStatistic& s = summary.groups[j];
                if (s.metric == m) {
                    text = s.n == 0 ? std::string("undef") : mean_pm(s.mean, s.se);
                }
            }
            row += cell(text, metric_width);
        }
        out += trim_right(row) + '\n';
        i = end;
    }

    std::vector<const TemperatureSlope*> slopes;
    for (const TemperatureSlope& f : summary.slopes) {
        if (f.slope && shown(f.metric)) {
            slopes.push_back(&f);
        }
    }
    if (!slopes.empty()) {
        out += "\nTemperature sensitivity d(mean)/d ln T\n";
        out += trim_right(cell("method", method_width) + cell("distribution", distribution_width) +
                          cell("N", n_monomers_width) + cell("metric", metric_width) +
                          cell("points", count_width) + cell("slope", metric_width)) +
               '\n';
        for (const TemperatureSlope* f : slopes) {
            out += trim_right(cell(to_string(f->method), method_width) +
                              cell(to_string(f->distribution), distribution_width) +
                              cell(std::to_string(f->n_monomers), n_monomers_width) +
                              cell(to_string(f->metric), metric_width) +
                              cell(std::to_string(f->temperatures), count_width) +
                              cell(mean_pm(*f->slope, f->uncertainty), metric_width)) +
                   '\n';
        }
    }

    std::vector<const DistributionRatio*> ratios;
    for (const DistributionRatio& r : summary.ratios) {
        if (r.ratio && shown(r.metric)) {
            ratios.push_back(&r);
        }
    }
    if (!ratios.empty()) {
        out += "\nConstant / lognormal\n";
        out += trim_right(cell("method", method_width) + cell("N", n_monomers_width) +
                          cell("T [K]", temperature_width) + cell("metric", metric_width) +
                          cell("ratio", metric_width)) +
               '\n';
        for (const DistributionRatio* r : ratios) {
            out += trim_right(cell(to_string(r->method), method_width) +
                              cell(std::to_string(r->n_monomers), n_monomers_width) +
                              cell(temperature_text(r->temperature_K), temperature_width) +
                              cell(to_string(r->metric), metric_width) +
                              cell(mean_pm(*r->ratio, r->uncertainty), metric_width)) +
                   '\n';
        }
    }
    return out;
}

} // namespace dustgrow::campaign
