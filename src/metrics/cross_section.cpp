// SPDX-License-Identifier: GPL-3.0-or-later
// metrics.md §8: P_gcs, the geometric cross section: the shadow area of the
// spheres averaged over isotropic random directions, by the exact area of the
// union of disks (default) or by counting grid cells as the paper did.
#include "dustgrow/metrics/metrics.hpp"

#include "dustgrow/core/hash.hpp"
#include "dustgrow/core/random.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace dustgrow {

namespace {

constexpr double pi = 3.141592653589793238462643383279502884;
constexpr double two_pi = 2.0 * pi;

/// Whether disk i lies inside disk j (ties between identical disks go to
/// the lower index, so exactly one of them is kept).
bool inside(const Disk& i, const Disk& j, std::size_t index_i, std::size_t index_j,
            double distance) {
    if (distance + i.r < j.r) {
        return true;
    }
    return distance + i.r == j.r && (i.r < j.r || index_j < index_i);
}

} // namespace

double union_of_disks_area(const std::vector<Disk>& disks) {
    // Green's theorem over the boundary of the union: the arcs of each circle
    // not covered by any other disk, A = ½ ∮ (x dy − y dx).
    std::vector<std::size_t> order(disks.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        order[i] = i;
    }
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return disks[a].x < disks[b].x; });
    double r_max = 0.0;
    for (const Disk& d : disks) {
        r_max = std::max(r_max, d.r);
    }
    std::vector<std::pair<double, double>> covered;
    double area = 0.0;
    for (std::size_t oi = 0; oi < order.size(); ++oi) {
        const std::size_t i = order[oi];
        const Disk& a = disks[i];
        covered.clear();
        bool hidden = false;
        // Only disks whose x range can reach this one.
        const auto first =
            std::lower_bound(order.begin(), order.end(), a.x - a.r - r_max,
                             [&](std::size_t k, double x) { return disks[k].x < x; });
        for (auto it = first; it != order.end() && disks[*it].x <= a.x + a.r + r_max; ++it) {
            const std::size_t j = *it;
            if (j == i) {
                continue;
            }
            const Disk& b = disks[j];
            const double dx = b.x - a.x;
            const double dy = b.y - a.y;
            const double distance = std::sqrt(dx * dx + dy * dy);
            if (distance >= a.r + b.r) {
                continue; // apart (or touching at a point)
            }
            if (inside(a, b, i, j, distance)) {
                hidden = true;
                break;
            }
            if (distance + b.r <= a.r) {
                continue; // b inside a covers none of a's boundary
            }
            const double centre = std::atan2(dy, dx);
            const double cosine =
                (a.r * a.r + distance * distance - b.r * b.r) / (2.0 * a.r * distance);
            const double half = std::acos(std::clamp(cosine, -1.0, 1.0));
            double start = centre - half;
            double end = centre + half;
            // Normalise into [0, 2π), splitting an interval that wraps.
            start = std::fmod(std::fmod(start, two_pi) + two_pi, two_pi);
            end = start + 2.0 * half;
            if (end > two_pi) {
                covered.emplace_back(start, two_pi);
                covered.emplace_back(0.0, end - two_pi);
            } else {
                covered.emplace_back(start, end);
            }
        }
        if (hidden) {
            continue;
        }
        const auto arc = [&](double from, double to) {
            area += 0.5 * (a.r * a.r * (to - from) + a.x * a.r * (std::sin(to) - std::sin(from)) -
                           a.y * a.r * (std::cos(to) - std::cos(from)));
        };
        if (covered.empty()) {
            area += pi * a.r * a.r;
            continue;
        }
        std::sort(covered.begin(), covered.end());
        double reach = 0.0; // boundary up to here is covered or done
        for (const auto& [from, to] : covered) {
            if (from > reach) {
                arc(reach, from);
            }
            reach = std::max(reach, to);
        }
        if (reach < two_pi) {
            arc(reach, two_pi);
        }
    }
    return area;
}

double union_of_disks_area_on_grid(const std::vector<Disk>& disks, double spacing) {
    double x_min = std::numeric_limits<double>::max();
    double y_min = x_min;
    double y_max = -x_min;
    for (const Disk& d : disks) {
        x_min = std::min(x_min, d.x - d.r);
        y_min = std::min(y_min, d.y - d.r);
        y_max = std::max(y_max, d.y + d.r);
    }
    // Cells of the grid anchored at (x_min, y_min); a cell counts when its
    // centre lies in some disk. Row by row, the disks cut intervals.
    std::vector<std::size_t> order(disks.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        order[i] = i;
    }
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return disks[a].y - disks[a].r < disks[b].y - disks[b].r;
    });
    std::vector<std::pair<double, double>> intervals;
    std::vector<std::size_t> active;
    std::size_t next = 0;
    std::uint64_t cells = 0;
    const auto rows = static_cast<std::uint64_t>(std::ceil((y_max - y_min) / spacing));
    for (std::uint64_t row = 0; row < rows; ++row) {
        const double y = y_min + (static_cast<double>(row) + 0.5) * spacing;
        while (next < order.size() && disks[order[next]].y - disks[order[next]].r <= y) {
            active.push_back(order[next++]);
        }
        intervals.clear();
        std::size_t kept = 0;
        for (const std::size_t k : active) {
            const Disk& d = disks[k];
            if (d.y + d.r < y) {
                continue; // passed: drop from the active list
            }
            active[kept++] = k;
            const double h = y - d.y;
            if (h * h < d.r * d.r) {
                const double w = std::sqrt(d.r * d.r - h * h);
                intervals.emplace_back(d.x - w, d.x + w);
            }
        }
        active.resize(kept);
        std::sort(intervals.begin(), intervals.end());
        double last = -std::numeric_limits<double>::max(); // last counted cell centre
        for (const auto& [from, to] : intervals) {
            // Cell centres x_min + (k + ½) s inside [from, to], not counted yet.
            double first_centre = std::ceil((from - x_min) / spacing - 0.5);
            const double last_centre = std::floor((to - x_min) / spacing - 0.5);
            first_centre = std::max(first_centre, last + 1.0);
            if (last_centre >= first_centre) {
                cells += static_cast<std::uint64_t>(last_centre - first_centre + 1.0);
                last = last_centre;
            }
        }
    }
    return static_cast<double>(cells) * spacing * spacing;
}

double shadow_area(const MonomerSet& set, const Vec3& direction, CrossSectionMethod method,
                   double grid_spacing) {
    // Projection on the plane normal to the direction (any orthonormal basis).
    const Vec3 axis = std::abs(direction.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    Vec3 e1 = cross(direction, axis);
    e1 *= 1.0 / norm(e1);
    const Vec3 e2 = cross(direction, e1) * (1.0 / norm(direction));
    std::vector<Disk> disks;
    disks.reserve(set.centres_cm.size());
    for (std::size_t i = 0; i < set.centres_cm.size(); ++i) {
        disks.push_back({dot(set.centres_cm[i], e1), dot(set.centres_cm[i], e2), set.radii_cm[i]});
    }
    return method == CrossSectionMethod::exact ? union_of_disks_area(disks)
                                               : union_of_disks_area_on_grid(disks, grid_spacing);
}

MetricResult cross_section_porosity(const MonomerSet& set, const MetricOptions& options,
                                    const StopToken& stop) {
    const double r_min = *std::min_element(set.radii_cm.begin(), set.radii_cm.end());
    const double spacing = options.gcs_grid_fraction * r_min;
    if (options.gcs_method == CrossSectionMethod::grid) {
        // The shadow spans at most the aggregate's bounding sphere.
        Vec3 centre;
        for (const Vec3& c : set.centres_cm) {
            centre += c;
        }
        centre = centre * (1.0 / static_cast<double>(set.centres_cm.size()));
        double reach = 0.0;
        for (std::size_t i = 0; i < set.centres_cm.size(); ++i) {
            reach = std::max(reach, norm(set.centres_cm[i] - centre) + set.radii_cm[i]);
        }
        const double rows = 2.0 * reach / spacing;
        if (rows > static_cast<double>(max_grid_rows)) {
            return MetricResult::undefined("the grid of spacing " + format_exact(spacing) +
                                           " cm (gcs_grid_fraction x r_min) "
                                           "would need " +
                                           format_exact(std::ceil(rows)) +
                                           " rows across the aggregate, more "
                                           "than the bound of " +
                                           std::to_string(max_grid_rows) + " (max_grid_rows)");
        }
    }
    RandomStream rng(options.seed, stable_hash64("p_gcs directions"), 0, 0);
    double sum = 0.0;
    double sum_squares = 0.0;
    const std::uint32_t n = options.gcs_directions;
    for (std::uint32_t k = 0; k < n; ++k) {
        stop.check();
        // An isotropic direction: cos θ uniform in (−1, 1), φ uniform.
        const double cos_theta = rng.uniform(-1.0, 1.0);
        const double phi = rng.uniform(0.0, two_pi);
        const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
        const Vec3 direction{sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
        const double s = shadow_area(set, direction, options.gcs_method, spacing);
        sum += s;
        sum_squares += s * s;
    }
    MetricResult result;
    const double mean = sum / n;
    result.area_cm2 = mean;
    result.area_sd_cm2 =
        n > 1 ? std::sqrt(std::max(0.0, (sum_squares - n * mean * mean) / (n - 1))) : 0.0;
    result.directions = n;
    const double radius = std::sqrt(mean / pi);
    result.radius_cm = radius;
    result.value = porosity(effective_radius_cm(set), radius);
    return result;
}

} // namespace dustgrow
