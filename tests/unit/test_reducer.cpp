// SPDX-License-Identifier: GPL-3.0-or-later
// The campaign reducer (campaign.md §6): group statistics, temperature slopes
// and constant/lognormal ratios against independent computations, order
// independence, and the CSV, JSON and table exports.
#include "dustgrow/campaign/reducer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace dustgrow::campaign {
namespace {

GroupKey collision_group(RadiusDistribution distribution, std::uint32_t n_monomers,
                         double temperature_K) {
    return {GrowthMethod::collision, distribution, n_monomers, temperature_K};
}

TaskMetrics task(std::uint64_t id, const GroupKey& group,
                 std::vector<std::pair<Metric, double>> values,
                 std::vector<Metric> undefined = {}) {
    TaskMetrics t;
    t.task_id = id;
    t.group = group;
    t.values = std::move(values);
    t.undefined = std::move(undefined);
    return t;
}

const GroupStatistic* find_group(const Summary& s, const GroupKey& group, Metric metric) {
    for (const GroupStatistic& g : s.groups) {
        if (g.group == group && g.metric == metric) {
            return &g;
        }
    }
    return nullptr;
}

const TemperatureSlope* find_slope(const Summary& s, GrowthMethod method,
                                   RadiusDistribution distribution, std::uint32_t n_monomers,
                                   Metric metric) {
    for (const TemperatureSlope& f : s.slopes) {
        if (f.method == method && f.distribution == distribution && f.n_monomers == n_monomers &&
            f.metric == metric) {
            return &f;
        }
    }
    return nullptr;
}

const DistributionRatio* find_ratio(const Summary& s, GrowthMethod method, std::uint32_t n_monomers,
                                    double temperature_K, Metric metric) {
    for (const DistributionRatio& r : s.ratios) {
        if (r.method == method && r.n_monomers == n_monomers && r.temperature_K == temperature_K &&
            r.metric == metric) {
            return &r;
        }
    }
    return nullptr;
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        lines.push_back(line);
    }
    return lines;
}

std::vector<std::string> cells_of(const std::string& line) {
    std::vector<std::string> cells;
    std::string current;
    for (const char ch : line) {
        if (ch == ',') {
            cells.push_back(current);
            current.clear();
        } else {
            current += ch;
        }
    }
    cells.push_back(current);
    return cells;
}

/// Adds two tasks with values {y − d, y + d}: mean y, sd d√2, se d.
void add_pair(Reducer& reducer, std::uint64_t& next_id, const GroupKey& group, Metric metric,
              double y, double d) {
    reducer.add(task(next_id++, group, {{metric, y - d}}));
    reducer.add(task(next_id++, group, {{metric, y + d}}));
}

TEST(Reducer, GroupStatisticsMatchAHandComputation) {
    const GroupKey g = collision_group(RadiusDistribution::constant, 64, 300.0);
    Reducer reducer;
    // Added out of id order on purpose.
    reducer.add(task(30, g, {{Metric::p_ch, 4.0}, {Metric::anc, 2.5}}));
    reducer.add(task(10, g, {{Metric::p_ch, 1.0}, {Metric::anc, 3.5}}));
    reducer.add(task(20, g, {{Metric::p_ch, 2.0}}, {Metric::anc}));
    EXPECT_EQ(reducer.size(), 3u);
    const Summary s = reducer.summarize();
    EXPECT_EQ(s.tasks, 3u);

    const GroupStatistic* ch = find_group(s, g, Metric::p_ch);
    ASSERT_NE(ch, nullptr);
    const double mean = 7.0 / 3.0;
    const double sd = std::sqrt(
        ((1.0 - mean) * (1.0 - mean) + (2.0 - mean) * (2.0 - mean) + (4.0 - mean) * (4.0 - mean)) /
        2.0);
    EXPECT_EQ(ch->n, 3u);
    EXPECT_EQ(ch->n_undefined, 0u);
    EXPECT_DOUBLE_EQ(ch->mean, mean);
    ASSERT_TRUE(ch->sd.has_value());
    ASSERT_TRUE(ch->se.has_value());
    EXPECT_DOUBLE_EQ(*ch->sd, sd);
    EXPECT_DOUBLE_EQ(*ch->se, sd / std::sqrt(3.0));
    EXPECT_NEAR(*ch->sd, 1.5275252316519468, 1e-15); // sqrt(7/3)

    const GroupStatistic* anc = find_group(s, g, Metric::anc);
    ASSERT_NE(anc, nullptr);
    EXPECT_EQ(anc->n, 2u);
    EXPECT_EQ(anc->n_undefined, 1u);
    EXPECT_DOUBLE_EQ(anc->mean, 3.0);
    ASSERT_TRUE(anc->sd.has_value());
    EXPECT_DOUBLE_EQ(*anc->sd, std::sqrt(0.5));
    EXPECT_DOUBLE_EQ(*anc->se, 0.5);

    // Only the metrics that occur are emitted, in all_metrics order.
    ASSERT_EQ(s.groups.size(), 2u);
    EXPECT_EQ(s.groups[0].metric, Metric::anc);
    EXPECT_EQ(s.groups[1].metric, Metric::p_ch);
    EXPECT_EQ(find_group(s, g, Metric::p_gcs), nullptr);
}

TEST(Reducer, SumsInTaskIdOrder) {
    // Floating-point addition is not associative: these four values sum to 1
    // in id order, to 0 in reverse id order and to 2 in the order they are added.
    const GroupKey g = collision_group(RadiusDistribution::lognormal, 16, 30.0);
    const double v1 = 1e16;
    const double v2 = 1.0;
    const double v3 = -1e16;
    const double v4 = 1.0;
    const double in_id_order = ((v1 + v2) + v3) + v4;
    const double in_reverse_order = ((v4 + v3) + v2) + v1;
    const double in_arrival_order = ((v3 + v1) + v2) + v4;
    // The test distinguishes the orders.
    ASSERT_NE(in_id_order, in_reverse_order);
    ASSERT_NE(in_id_order, in_arrival_order);
    Reducer reducer;
    reducer.add(task(3, g, {{Metric::anc, v3}}));
    reducer.add(task(1, g, {{Metric::anc, v1}}));
    reducer.add(task(2, g, {{Metric::anc, v2}}));
    reducer.add(task(4, g, {{Metric::anc, v4}}));
    const Summary s = reducer.summarize();
    ASSERT_EQ(s.groups.size(), 1u);
    EXPECT_EQ(s.groups[0].mean, in_id_order / 4.0);
}

TEST(Reducer, GroupsSortedByKey) {
    Reducer reducer;
    const GroupKey a{GrowthMethod::sticking, RadiusDistribution::constant, 8, 0.0};
    const GroupKey b{GrowthMethod::collision, RadiusDistribution::lognormal, 8, 10.0};
    const GroupKey c{GrowthMethod::collision, RadiusDistribution::constant, 16, 10.0};
    const GroupKey d{GrowthMethod::collision, RadiusDistribution::constant, 8, 100.0};
    const GroupKey e{GrowthMethod::collision, RadiusDistribution::constant, 8, 10.0};
    std::uint64_t id = 1;
    for (const GroupKey& k : {a, b, c, d, e}) {
        reducer.add(task(id++, k, {{Metric::p_gcs, 0.5}, {Metric::anc, 2.0}}));
    }
    const Summary s = reducer.summarize();
    const std::vector<GroupKey> expected = {e, d, c, b, a};
    ASSERT_EQ(s.groups.size(), 2 * expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
        EXPECT_EQ(s.groups[2 * i].group, expected[i]) << i;
        EXPECT_EQ(s.groups[2 * i].metric, Metric::anc);
        EXPECT_EQ(s.groups[2 * i + 1].group, expected[i]) << i;
        EXPECT_EQ(s.groups[2 * i + 1].metric, Metric::p_gcs);
    }
}

TEST(Reducer, ReAddingATaskIdReplacesIt) {
    const GroupKey g = collision_group(RadiusDistribution::constant, 32, 100.0);
    const GroupKey other = collision_group(RadiusDistribution::lognormal, 32, 100.0);
    Reducer reducer;
    reducer.add(task(1, g, {{Metric::p_abc, 0.2}}));
    reducer.add(task(2, g, {{Metric::p_abc, 0.4}}));
    reducer.add(task(2, g, {{Metric::p_abc, 0.8}}));
    reducer.add(task(3, other, {{Metric::p_abc, 0.1}}));
    reducer.add(task(3, g, {{Metric::p_abc, 0.5}}));
    EXPECT_EQ(reducer.size(), 3u);
    const Summary s = reducer.summarize();
    EXPECT_EQ(s.tasks, 3u);
    EXPECT_EQ(find_group(s, other, Metric::p_abc), nullptr);
    const GroupStatistic* st = find_group(s, g, Metric::p_abc);
    ASSERT_NE(st, nullptr);
    EXPECT_EQ(st->n, 3u);
    EXPECT_DOUBLE_EQ(st->mean, (0.2 + 0.8 + 0.5) / 3.0);
}

TEST(Reducer, SummaryDoesNotDependOnAddOrder) {
    std::mt19937_64 rng(20240611);
    std::uniform_real_distribution<double> value(0.0, 1.0);
    const double temperatures[] = {0.0, 3.0, 30.0, 300.0};
    const std::uint32_t sizes[] = {16, 64};
    std::vector<TaskMetrics> tasks;
    for (std::uint64_t i = 0; i < 50; ++i) {
        TaskMetrics t;
        t.task_id = rng();
        const double temperature = temperatures[rng() % 4];
        t.group = {temperature == 0.0 ? GrowthMethod::sticking : GrowthMethod::collision,
                   rng() % 2 == 0 ? RadiusDistribution::constant : RadiusDistribution::lognormal,
                   sizes[rng() % 2], temperature};
        for (const Metric m : all_metrics) {
            if (rng() % 5 == 0) {
                t.undefined.push_back(m);
            } else {
                t.values.emplace_back(m, value(rng));
            }
        }
        tasks.push_back(t);
    }
    std::vector<TaskMetrics> first = tasks;
    std::vector<TaskMetrics> second = tasks;
    std::shuffle(first.begin(), first.end(), rng);
    std::shuffle(second.begin(), second.end(), rng);
    ASSERT_NE(first.front().task_id, second.front().task_id);

    Reducer a;
    Reducer b;
    for (const TaskMetrics& t : first) {
        a.add(t);
    }
    for (const TaskMetrics& t : second) {
        b.add(t);
    }
    const Summary sa = a.summarize();
    const Summary sb = b.summarize();
    EXPECT_EQ(sa.tasks, 50u);
    EXPECT_FALSE(sa.slopes.empty());
    EXPECT_FALSE(sa.ratios.empty());
    EXPECT_EQ(summary_csv(sa), summary_csv(sb));
    EXPECT_EQ(summary_json(sa), summary_json(sb));
    const std::vector<Metric> shown(std::begin(all_metrics), std::end(all_metrics));
    EXPECT_EQ(summary_table(sa, shown), summary_table(sb, shown));
}

TEST(Reducer, SlopeOfAnExactLineWithEqualErrors) {
    const double d = 0.01;
    const std::vector<double> temperatures = {3.0, 30.0, 300.0, 3000.0};
    Reducer reducer;
    std::uint64_t id = 1;
    for (const double t : temperatures) {
        const double y = 0.3 + 0.05 * std::log(t);
        add_pair(reducer, id, collision_group(RadiusDistribution::constant, 64, t), Metric::p_kbm,
                 y, d);
    }
    // Groups that must not enter the fit: n = 1, and se = 0.
    reducer.add(task(id++, collision_group(RadiusDistribution::constant, 64, 30000.0),
                     {{Metric::p_kbm, 5.0}}));
    reducer.add(
        task(id++, collision_group(RadiusDistribution::constant, 64, 1.0), {{Metric::p_kbm, 7.0}}));
    reducer.add(
        task(id++, collision_group(RadiusDistribution::constant, 64, 1.0), {{Metric::p_kbm, 7.0}}));
    const Summary s = reducer.summarize();

    const GroupStatistic* g3 =
        find_group(s, collision_group(RadiusDistribution::constant, 64, 3.0), Metric::p_kbm);
    ASSERT_NE(g3, nullptr);
    ASSERT_TRUE(g3->se.has_value());
    EXPECT_NEAR(*g3->se, d, 1e-15);
    EXPECT_NEAR(*g3->sd, d * std::sqrt(2.0), 1e-15);

    ASSERT_EQ(s.slopes.size(), 1u);
    const TemperatureSlope& f = s.slopes[0];
    EXPECT_EQ(f.method, GrowthMethod::collision);
    EXPECT_EQ(f.distribution, RadiusDistribution::constant);
    EXPECT_EQ(f.n_monomers, 64u);
    EXPECT_EQ(f.metric, Metric::p_kbm);
    EXPECT_EQ(f.temperatures, 4u);
    ASSERT_TRUE(f.slope.has_value());
    EXPECT_NEAR(*f.slope, 0.05, 1e-12);

    // Equal weights 1/d²: Sxx = Σ (x − x̄)² / d².
    double x_mean = 0.0;
    for (const double t : temperatures) {
        x_mean += std::log(t) / 4.0;
    }
    double sxx = 0.0;
    for (const double t : temperatures) {
        sxx += (std::log(t) - x_mean) * (std::log(t) - x_mean) / (d * d);
    }
    ASSERT_TRUE(f.uncertainty.has_value());
    EXPECT_NEAR(*f.uncertainty, 1.0 / std::sqrt(sxx), 1e-12);
}

TEST(Reducer, WeightedSlopeDiffersFromOrdinary) {
    const std::vector<double> temperatures = {3.0, 30.0, 300.0, 3000.0};
    const std::vector<double> offsets = {0.02, -0.03, 0.01, 0.04}; // off the line
    const std::vector<double> errors = {0.001, 0.02, 0.005, 0.05}; // unequal se
    Reducer reducer;
    std::uint64_t id = 100;
    std::vector<double> ys;
    for (std::size_t i = 0; i < temperatures.size(); ++i) {
        const double y = 0.3 + 0.05 * std::log(temperatures[i]) + offsets[i];
        ys.push_back(y);
        add_pair(reducer, id,
                 {GrowthMethod::sticking, RadiusDistribution::lognormal, 128, temperatures[i]},
                 Metric::p_fee, y, errors[i]);
    }
    const Summary s = reducer.summarize();
    const TemperatureSlope* f =
        find_slope(s, GrowthMethod::sticking, RadiusDistribution::lognormal, 128, Metric::p_fee);
    ASSERT_NE(f, nullptr);
    ASSERT_TRUE(f->slope.has_value());
    EXPECT_EQ(f->temperatures, 4u);

    // Normal equations of y = a + b x with weights w = 1/se².
    double sw = 0.0;
    double swx = 0.0;
    double swy = 0.0;
    double swxx = 0.0;
    double swxy = 0.0;
    double ols_sx = 0.0;
    double ols_sy = 0.0;
    double ols_sxx = 0.0;
    double ols_sxy = 0.0;
    for (std::size_t i = 0; i < ys.size(); ++i) {
        const double x = std::log(temperatures[i]);
        const double w = 1.0 / (errors[i] * errors[i]);
        sw += w;
        swx += w * x;
        swy += w * ys[i];
        swxx += w * x * x;
        swxy += w * x * ys[i];
        ols_sx += x;
        ols_sy += ys[i];
        ols_sxx += x * x;
        ols_sxy += x * ys[i];
    }
    const double det = sw * swxx - swx * swx;
    const double wls_slope = (sw * swxy - swx * swy) / det;
    const double wls_uncertainty = std::sqrt(sw / det);
    const double n = static_cast<double>(ys.size());
    const double ols_slope = (n * ols_sxy - ols_sx * ols_sy) / (n * ols_sxx - ols_sx * ols_sx);

    ASSERT_GT(std::abs(wls_slope - ols_slope), 1e-3); // the weights matter here
    EXPECT_NEAR(*f->slope, wls_slope, 1e-9 * std::abs(wls_slope));
    ASSERT_TRUE(f->uncertainty.has_value());
    EXPECT_NEAR(*f->uncertainty, wls_uncertainty, 1e-9 * wls_uncertainty);
    EXPECT_GT(std::abs(*f->slope - ols_slope), 1e-3);
}

TEST(Reducer, SlopeEmptyWithFewerThanTwoPoints) {
    Reducer reducer;
    std::uint64_t id = 1;
    // One usable temperature, and one with n = 1.
    add_pair(reducer, id, collision_group(RadiusDistribution::lognormal, 8, 10.0), Metric::anc, 2.0,
             0.1);
    reducer.add(
        task(id++, collision_group(RadiusDistribution::lognormal, 8, 100.0), {{Metric::anc, 2.2}}));
    // Sticking without a temperature: no slope entry at all.
    reducer.add(task(id++, {GrowthMethod::sticking, RadiusDistribution::constant, 8, 0.0},
                     {{Metric::anc, 2.0}}));
    reducer.add(task(id++, {GrowthMethod::sticking, RadiusDistribution::constant, 8, 0.0},
                     {{Metric::anc, 2.4}}));
    const Summary s = reducer.summarize();
    ASSERT_EQ(s.slopes.size(), 1u);
    const TemperatureSlope* f =
        find_slope(s, GrowthMethod::collision, RadiusDistribution::lognormal, 8, Metric::anc);
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->temperatures, 1u);
    EXPECT_FALSE(f->slope.has_value());
    EXPECT_FALSE(f->uncertainty.has_value());
    EXPECT_EQ(find_slope(s, GrowthMethod::sticking, RadiusDistribution::constant, 8, Metric::anc),
              nullptr);
}

TEST(Reducer, RatioAndPropagatedUncertainty) {
    const double t = 300.0;
    const double mc = 0.62;
    const double dc = 0.004;
    const double ml = 0.55;
    const double dl = 0.007;
    Reducer reducer;
    std::uint64_t id = 1;
    add_pair(reducer, id, collision_group(RadiusDistribution::constant, 256, t), Metric::p_gcs, mc,
             dc);
    add_pair(reducer, id, collision_group(RadiusDistribution::lognormal, 256, t), Metric::p_gcs, ml,
             dl);
    // A constant group with no lognormal partner: no ratio.
    add_pair(reducer, id, collision_group(RadiusDistribution::constant, 512, t), Metric::p_gcs, mc,
             dc);
    // The lognormal side with n = 1: an empty ratio.
    add_pair(reducer, id, collision_group(RadiusDistribution::constant, 256, 30.0), Metric::p_fes,
             mc, dc);
    reducer.add(task(id++, collision_group(RadiusDistribution::lognormal, 256, 30.0),
                     {{Metric::p_fes, ml}}));
    // A lognormal mean of exactly 0: an empty ratio.
    add_pair(reducer, id, collision_group(RadiusDistribution::constant, 256, 3.0), Metric::p_fes,
             mc, dc);
    add_pair(reducer, id, collision_group(RadiusDistribution::lognormal, 256, 3.0), Metric::p_fes,
             0.0, 1.0);
    const Summary s = reducer.summarize();

    ASSERT_EQ(s.ratios.size(), 3u);
    const DistributionRatio* r = find_ratio(s, GrowthMethod::collision, 256, t, Metric::p_gcs);
    ASSERT_NE(r, nullptr);
    ASSERT_TRUE(r->ratio.has_value());
    ASSERT_TRUE(r->uncertainty.has_value());
    const double ratio = mc / ml;
    const double uncertainty = ratio * std::sqrt((dc / mc) * (dc / mc) + (dl / ml) * (dl / ml));
    EXPECT_NEAR(*r->ratio, ratio, 1e-12);
    EXPECT_NEAR(*r->uncertainty, uncertainty, 1e-12);
    EXPECT_EQ(find_ratio(s, GrowthMethod::collision, 512, t, Metric::p_gcs), nullptr);

    const DistributionRatio* single =
        find_ratio(s, GrowthMethod::collision, 256, 30.0, Metric::p_fes);
    ASSERT_NE(single, nullptr);
    EXPECT_FALSE(single->ratio.has_value());
    EXPECT_FALSE(single->uncertainty.has_value());
    const DistributionRatio* zero = find_ratio(s, GrowthMethod::collision, 256, 3.0, Metric::p_fes);
    ASSERT_NE(zero, nullptr);
    EXPECT_FALSE(zero->ratio.has_value());
}

TEST(Reducer, SingleTaskAndUndefinedMetrics) {
    const GroupKey g = collision_group(RadiusDistribution::constant, 32, 10.0);
    const GroupKey l = collision_group(RadiusDistribution::lognormal, 32, 10.0);
    Reducer reducer;
    reducer.add(task(1, g, {{Metric::fractal_dim, 1.9}}, {Metric::p_ch}));
    reducer.add(task(2, l, {{Metric::fractal_dim, 2.0}}, {Metric::p_ch}));
    reducer.add(task(3, l, {{Metric::fractal_dim, 2.2}}, {Metric::p_ch}));
    const Summary s = reducer.summarize();

    const GroupStatistic* one = find_group(s, g, Metric::fractal_dim);
    ASSERT_NE(one, nullptr);
    EXPECT_EQ(one->n, 1u);
    EXPECT_DOUBLE_EQ(one->mean, 1.9);
    EXPECT_FALSE(one->sd.has_value());
    EXPECT_FALSE(one->se.has_value());

    const GroupStatistic* undefined = find_group(s, l, Metric::p_ch);
    ASSERT_NE(undefined, nullptr);
    EXPECT_EQ(undefined->n, 0u);
    EXPECT_EQ(undefined->n_undefined, 2u);
    EXPECT_FALSE(undefined->se.has_value());

    // The n = 1 constant side makes the ratio empty; one point per fit.
    const DistributionRatio* r =
        find_ratio(s, GrowthMethod::collision, 32, 10.0, Metric::fractal_dim);
    ASSERT_NE(r, nullptr);
    EXPECT_FALSE(r->ratio.has_value());
    const TemperatureSlope* fc = find_slope(s, GrowthMethod::collision,
                                            RadiusDistribution::constant, 32, Metric::fractal_dim);
    ASSERT_NE(fc, nullptr);
    EXPECT_EQ(fc->temperatures, 0u);
    EXPECT_FALSE(fc->slope.has_value());

    // Undefined values appear as empty cells / nulls.
    const std::string csv = summary_csv(s);
    EXPECT_NE(csv.find("group,collision,lognormal,32,10,p_ch,0,,,\n"), std::string::npos) << csv;
    EXPECT_NE(csv.find("group,collision,constant,32,10,fractal_dim,1,1.9,,\n"), std::string::npos)
        << csv;
    const std::string json = summary_json(s);
    EXPECT_NE(json.find("\"metric\": \"p_ch\", \"n\": 0, \"n_undefined\": 2, \"mean\": null, "
                        "\"sd\": null, \"se\": null"),
              std::string::npos)
        << json;
    const std::string table = summary_table(s, {Metric::fractal_dim, Metric::p_ch});
    EXPECT_NE(table.find("undef"), std::string::npos) << table;
    EXPECT_NE(table.find("1.9 "), std::string::npos) << table;
}

/// A summary with every kind of row: groups (one sticking without a
/// temperature), a slope and a ratio.
Summary mixed_summary() {
    Reducer reducer;
    std::uint64_t id = 1;
    for (const double t : {10.0, 100.0}) {
        add_pair(reducer, id, collision_group(RadiusDistribution::constant, 64, t), Metric::p_abc,
                 0.6 + 0.01 * std::log(t), 0.003);
        add_pair(reducer, id, collision_group(RadiusDistribution::lognormal, 64, t), Metric::p_abc,
                 0.5, 0.004);
    }
    add_pair(reducer, id, {GrowthMethod::sticking, RadiusDistribution::constant, 64, 0.0},
             Metric::p_abc, 0.7, 0.002);
    return reducer.summarize();
}

TEST(Reducer, CsvLayout) {
    const Summary s = mixed_summary();
    const std::vector<std::string> lines = lines_of(summary_csv(s));
    ASSERT_EQ(lines.size(), 1 + s.groups.size() + s.slopes.size() + s.ratios.size());
    EXPECT_EQ(lines[0],
              "statistic,method,distribution,n_monomers,temperature_K,metric,n,value,sd,se");
    for (std::size_t i = 1; i < lines.size(); ++i) {
        EXPECT_EQ(cells_of(lines[i]).size(), 10u) << lines[i];
    }

    // The first group row parses back to its statistics exactly.
    const GroupStatistic& g = s.groups[0];
    const std::vector<std::string> row = cells_of(lines[1]);
    EXPECT_EQ(row[0], "group");
    EXPECT_EQ(row[1], "collision");
    EXPECT_EQ(row[2], "constant");
    EXPECT_EQ(row[3], "64");
    EXPECT_EQ(std::stod(row[4]), 10.0);
    EXPECT_EQ(row[5], "p_abc");
    EXPECT_EQ(row[6], "2");
    EXPECT_EQ(std::stod(row[7]), g.mean);
    EXPECT_EQ(std::stod(row[8]), *g.sd);
    EXPECT_EQ(std::stod(row[9]), *g.se);

    // The sticking group has an empty temperature cell.
    bool sticking = false;
    bool slope = false;
    bool ratio = false;
    for (std::size_t i = 1; i < lines.size(); ++i) {
        const std::vector<std::string> c = cells_of(lines[i]);
        if (c[0] == "group" && c[1] == "sticking") {
            sticking = true;
            EXPECT_EQ(c[4], "") << lines[i];
        }
        if (c[0] == "slope_ln_T" && c[2] == "constant") {
            slope = true;
            EXPECT_EQ(c[4], "");
            EXPECT_EQ(c[6], "2");
            EXPECT_NEAR(std::stod(c[7]), 0.01, 1e-12);
            EXPECT_EQ(c[8], "");
            EXPECT_FALSE(c[9].empty());
        }
        if (c[0] == "ratio_constant_lognormal" && c[4] == "100") {
            ratio = true;
            EXPECT_EQ(c[2], "constant/lognormal");
            EXPECT_EQ(c[6], "");
            EXPECT_NEAR(std::stod(c[7]), (0.6 + 0.01 * std::log(100.0)) / 0.5, 1e-12);
            EXPECT_EQ(c[8], "");
            EXPECT_FALSE(c[9].empty());
        }
    }
    EXPECT_TRUE(sticking);
    EXPECT_TRUE(slope);
    EXPECT_TRUE(ratio);
    // Groups first, then slopes, then ratios.
    EXPECT_EQ(cells_of(lines[s.groups.size()])[0], "group");
    EXPECT_EQ(cells_of(lines[s.groups.size() + 1])[0], "slope_ln_T");
    EXPECT_EQ(cells_of(lines.back())[0], "ratio_constant_lognormal");
}

TEST(Reducer, JsonLayout) {
    const Summary s = mixed_summary();
    const std::string json = summary_json(s);
    EXPECT_EQ(json.front(), '{');
    EXPECT_EQ(json.back(), '}');
    EXPECT_EQ(json.rfind("{\"tasks\": 10, \"groups\": [{", 0), 0u) << json;
    for (const char* key :
         {"\"temperature_slopes\": [{", "\"ratios\": [{", "\"method\": \"sticking\"",
          "\"distribution\": \"lognormal\"", "\"n_monomers\": 64", "\"temperature_K\": null",
          "\"temperature_K\": 100", "\"n_undefined\": 0", "\"mean\": ", "\"sd\": ", "\"se\": ",
          "\"temperatures\": 2", "\"slope\": ", "\"uncertainty\": ", "\"ratio\": "}) {
        EXPECT_NE(json.find(key), std::string::npos) << key << " in " << json;
    }
    // Both fits have two points: no null slope.
    EXPECT_EQ(json.find("\"slope\": null"), std::string::npos) << json;

    Summary empty;
    EXPECT_EQ(summary_json(empty),
              "{\"tasks\": 0, \"groups\": [], \"temperature_slopes\": [], \"ratios\": []}");
}

TEST(Reducer, TableLayout) {
    const Summary s = mixed_summary();
    const std::string table = summary_table(s, {Metric::p_abc});
    const std::vector<std::string> lines = lines_of(table);
    ASSERT_FALSE(lines.empty());
    EXPECT_NE(lines[0].find("p_abc"), std::string::npos) << table;
    // Means to 4 significant digits, se to 2.
    EXPECT_NE(table.find("0.5\u00b10.004"), std::string::npos) << table;
    EXPECT_NE(table.find("0.7\u00b10.002"), std::string::npos) << table;
    EXPECT_NE(table.find("0.623\u00b10.003"), std::string::npos) << table; // 0.6 + 0.01 ln 10
    EXPECT_NE(table.find("Temperature sensitivity d(mean)/d ln T"), std::string::npos) << table;
    EXPECT_NE(table.find("Constant / lognormal"), std::string::npos) << table;
    // The sticking row shows "-" for its temperature.
    bool sticking = false;
    for (const std::string& line : lines) {
        if (line.rfind("sticking", 0) == 0) {
            sticking = true;
            EXPECT_NE(line.find(" - "), std::string::npos) << line;
        }
    }
    EXPECT_TRUE(sticking) << table;
    // Metrics not asked for are not shown.
    EXPECT_EQ(summary_table(s, {Metric::anc}).find("\u00b1"), std::string::npos);
}

} // namespace
} // namespace dustgrow::campaign
