// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// Ensemble statistics (campaign.md §6). Results are merged in task-id order,
/// so the summary does not depend on the order tasks finished.

#include "dustgrow/campaign/task.hpp"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace dustgrow::campaign {

/// One task's defined metric values, with its group.
struct TaskMetrics {
    std::uint64_t task_id = 0;
    GroupKey group;
    std::vector<std::pair<Metric, double>> values; ///< defined metrics only
    std::vector<Metric> undefined;                 ///< metrics that were undefined
};

/// n, mean, sample sd (ddof = 1), SE = sd/√n of one metric in one group.
/// sd and se are empty for n < 2.
struct GroupStatistic {
    GroupKey group;
    Metric metric = Metric::anc;
    std::uint64_t n = 0;
    std::uint64_t n_undefined = 0; ///< tasks of the group where the metric was undefined
    double mean = 0.0;
    std::optional<double> sd;
    std::optional<double> se;
};

/// Weighted least-squares slope of the group means against ln T (weights
/// 1/SE²) over the temperatures of one (method, distribution, N, metric),
/// with its standard uncertainty 1/√(Σ w (x − x̄_w)²). Only groups with
/// n ≥ 2 and SE > 0 enter; empty when fewer than two temperatures do.
struct TemperatureSlope {
    GrowthMethod method = GrowthMethod::collision;
    RadiusDistribution distribution = RadiusDistribution::constant;
    std::uint32_t n_monomers = 0;
    Metric metric = Metric::anc;
    std::uint64_t temperatures = 0; ///< points in the fit
    std::optional<double> slope;    ///< d mean / d ln T
    std::optional<double> uncertainty;
};

/// mean(constant)/mean(lognormal) per (method, N, T, metric), with the
/// propagated uncertainty |ratio| √((se_c/m_c)² + (se_l/m_l)²). Empty when a
/// side has n < 2 or the lognormal mean is 0.
struct DistributionRatio {
    GrowthMethod method = GrowthMethod::collision;
    std::uint32_t n_monomers = 0;
    double temperature_K = 0.0;
    Metric metric = Metric::anc;
    std::optional<double> ratio;
    std::optional<double> uncertainty;
};

struct Summary {
    std::vector<GroupStatistic> groups; ///< sorted by group, then metric order
    std::vector<TemperatureSlope> slopes;
    std::vector<DistributionRatio> ratios;
    std::uint64_t tasks = 0; ///< tasks merged
};

/// Collects task metrics (adding a task id twice replaces the first) and
/// computes the summary from all of them, in task-id order.
class Reducer {
public:
    void add(TaskMetrics task);
    std::size_t size() const { return tasks_.size(); }
    Summary summarize() const;

private:
    std::map<std::uint64_t, TaskMetrics> tasks_;
};

/// Exports (campaign.md §6). CSV: one table, header
/// `statistic,method,distribution,n_monomers,temperature_K,metric,n,value,sd,se`
/// where statistic is `group` (value = mean), `slope_ln_T` (n = temperatures,
/// se = its uncertainty) or `ratio_constant_lognormal` (distribution
/// `constant/lognormal`, se = its uncertainty); empty cells for undefined.
std::string summary_csv(const Summary& summary);
/// JSON object {"tasks", "groups": [...], "temperature_slopes": [...], "ratios": [...]}.
std::string summary_json(const Summary& summary);
/// A table for a terminal: one row per group, one column per metric of
/// `metrics` as "mean ± se" (n in the row), then the slopes and ratios.
std::string summary_table(const Summary& summary, const std::vector<Metric>& metrics);

} // namespace dustgrow::campaign
