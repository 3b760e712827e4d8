// SPDX-License-Identifier: GPL-3.0-or-later
// metrics.md §2: fractal dimension by box counting with exact sphere–box tests.
#include "dustgrow/metrics/metrics.hpp"

#include "dustgrow/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace dustgrow {

namespace {

/// Box indices along one axis of a sphere's bounding box at one level.
struct AxisRange {
    std::uint64_t first, last;
};

struct LevelGrid {
    std::uint64_t per_axis;
    double side; ///< of one box
    AxisRange range(double centre, double radius) const {
        const auto index = [&](double coordinate) {
            const double k = std::floor(coordinate / side);
            return static_cast<std::uint64_t>(
                std::clamp(k, 0.0, static_cast<double>(per_axis - 1)));
        };
        return {index(centre - radius), index(centre + radius)};
    }
};

LevelGrid level_grid(double root_side, int level) {
    const std::uint64_t per_axis = std::uint64_t{1} << level;
    return {per_axis, root_side / static_cast<double>(per_axis)};
}

} // namespace

std::uint64_t box_tests(const MonomerSet& set, const Vec3& corner, double side, int level) {
    const LevelGrid grid = level_grid(side, level);
    constexpr std::uint64_t saturated = ~std::uint64_t{0};
    std::uint64_t total = 0;
    for (std::size_t i = 0; i < set.centres_cm.size(); ++i) {
        const Vec3 c = set.centres_cm[i] - corner;
        const double r = set.radii_cm[i];
        double tests = 1.0;
        for (const double x : {c.x, c.y, c.z}) {
            const AxisRange a = grid.range(x, r);
            tests *= static_cast<double>(a.last - a.first + 1);
        }
        if (tests >= static_cast<double>(saturated - total)) {
            return saturated;
        }
        total += static_cast<std::uint64_t>(tests);
    }
    return total;
}

std::uint64_t count_boxes(const MonomerSet& set, const Vec3& corner, double side, int level,
                          const StopToken& stop) {
    const LevelGrid grid = level_grid(side, level);
    const std::uint64_t per_axis = grid.per_axis;
    const double s = grid.side;
    std::vector<std::uint64_t> boxes;
    std::uint64_t polls = 0;
    for (std::size_t i = 0; i < set.centres_cm.size(); ++i) {
        stop.check_every(polls, 256);
        const Vec3 c = set.centres_cm[i] - corner;
        const double r = set.radii_cm[i];
        const auto [x0, x1] = grid.range(c.x, r);
        const auto [y0, y1] = grid.range(c.y, r);
        const auto [z0, z1] = grid.range(c.z, r);
        for (std::uint64_t ix = x0; ix <= x1; ++ix) {
            stop.check_every(polls, 1024);
            const double dx = std::max({0.0, ix * s - c.x, c.x - (ix + 1) * s});
            for (std::uint64_t iy = y0; iy <= y1; ++iy) {
                const double dy = std::max({0.0, iy * s - c.y, c.y - (iy + 1) * s});
                for (std::uint64_t iz = z0; iz <= z1; ++iz) {
                    const double dz = std::max({0.0, iz * s - c.z, c.z - (iz + 1) * s});
                    // Exact test: the box's nearest point to the centre is within r.
                    if (dx * dx + dy * dy + dz * dz <= r * r) {
                        boxes.push_back((ix * per_axis + iy) * per_axis + iz);
                    }
                }
            }
        }
    }
    std::sort(boxes.begin(), boxes.end());
    return static_cast<std::uint64_t>(std::unique(boxes.begin(), boxes.end()) - boxes.begin());
}

namespace {

struct Fit {
    double slope;
    double r_squared;
};

Fit least_squares(const std::vector<double>& x, const std::vector<double>& y) {
    const double n = static_cast<double>(x.size());
    double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
        sx += x[k];
        sy += y[k];
        sxx += x[k] * x[k];
        sxy += x[k] * y[k];
        syy += y[k] * y[k];
    }
    const double vxx = sxx - sx * sx / n;
    const double vxy = sxy - sx * sy / n;
    const double vyy = syy - sy * sy / n;
    const double slope = vxy / vxx;
    const double r2 = vyy > 0.0 ? vxy * vxy / (vxx * vyy) : 1.0;
    return {slope, r2};
}

} // namespace

MetricResult fractal_dimension(const MonomerSet& set, const StopToken& stop) {
    // Root cube: the bounding box of the union of spheres, side its largest extent.
    Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
            std::numeric_limits<double>::max()};
    Vec3 hi{-lo.x, -lo.y, -lo.z};
    double r_min = std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < set.centres_cm.size(); ++i) {
        const Vec3& c = set.centres_cm[i];
        const double r = set.radii_cm[i];
        lo = {std::min(lo.x, c.x - r), std::min(lo.y, c.y - r), std::min(lo.z, c.z - r)};
        hi = {std::max(hi.x, c.x + r), std::max(hi.y, c.y + r), std::max(hi.z, c.z + r)};
        r_min = std::min(r_min, r);
    }
    const double side = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    MetricResult result;
    std::vector<double> x;
    std::vector<double> y;
    // From d = 0 down to the first level whose boxes are no larger than r_min
    // (at most 20 levels), each within the bound on sphere–box tests.
    double r_max = 0.0;
    for (const double r : set.radii_cm) {
        r_max = std::max(r_max, r);
    }
    for (int level = 0;; ++level) {
        stop.check();
        const double s = side / std::ldexp(1.0, level);
        if (box_tests(set, lo, side, level) > max_box_tests_per_level) {
            return MetricResult::undefined(
                "box counting would need more than " + std::to_string(max_box_tests_per_level) +
                " sphere-box tests at level " + std::to_string(level) + " (boxes of " +
                format_exact(s) + " cm, monomers of " + format_exact(r_min) + " to " +
                format_exact(r_max) +
                " cm): the radii span too wide a range to resolve the smallest monomer (bound "
                "max_box_tests_per_level)");
        }
        const std::uint64_t count = count_boxes(set, lo, side, level, stop);
        result.box_counts.push_back(count);
        result.box_sizes_cm.push_back(s);
        x.push_back(std::log(1.0 / s));
        y.push_back(std::log(static_cast<double>(count)));
        if (s <= r_min || level == 20) {
            break;
        }
    }
    const std::size_t levels = x.size();
    if (levels < 2) {
        return MetricResult::undefined("only one box level (the aggregate fits in a box of side "
                                       "r_min)");
    }
    if (levels < 4) {
        const Fit fit = least_squares(x, y);
        result.value = fit.slope;
        result.r_squared = fit.r_squared;
        result.estimate = true;
        for (std::size_t k = 0; k < levels; ++k) {
            result.fit_levels.push_back(static_cast<int>(k));
        }
        result.reason = "estimate: fewer than 4 box levels, fitted over all of them";
        return result;
    }
    // The 4-point subset with the largest R² (the paper's "four most linear points").
    Fit best{0.0, -1.0};
    std::vector<int> chosen;
    for (std::size_t a = 0; a < levels; ++a) {
        for (std::size_t b = a + 1; b < levels; ++b) {
            for (std::size_t c = b + 1; c < levels; ++c) {
                for (std::size_t d = c + 1; d < levels; ++d) {
                    const Fit fit =
                        least_squares({x[a], x[b], x[c], x[d]}, {y[a], y[b], y[c], y[d]});
                    if (fit.r_squared > best.r_squared) {
                        best = fit;
                        chosen = {static_cast<int>(a), static_cast<int>(b), static_cast<int>(c),
                                  static_cast<int>(d)};
                    }
                }
            }
        }
    }
    result.value = best.slope;
    result.r_squared = best.r_squared;
    result.fit_levels = chosen;
    return result;
}

} // namespace dustgrow
