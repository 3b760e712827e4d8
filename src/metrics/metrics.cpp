// SPDX-License-Identifier: GPL-3.0-or-later
// Shared pieces of the metrics: input checks, names, porosity, Fibonacci points.
#include "dustgrow/metrics/metrics.hpp"

#include "close_pairs.hpp"

#include "dustgrow/core/error.hpp"

#include <algorithm>

#include <cmath>
#include <limits>
#include <string>

namespace dustgrow {

void validate(const MonomerSet& set) {
    if (set.centres_cm.empty()) {
        throw InputError("monomers", "0", "[1, inf) monomers");
    }
    if (set.centres_cm.size() != set.radii_cm.size()) {
        throw InputError("monomers",
                         std::to_string(set.radii_cm.size()) + " radii for " +
                             std::to_string(set.centres_cm.size()) + " centres",
                         "one radius per centre");
    }
    for (std::size_t i = 0; i < set.radii_cm.size(); ++i) {
        const Vec3& c = set.centres_cm[i];
        if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z)) {
            throw InputError("centre of monomer " + std::to_string(i),
                             format_exact(c.x) + " " + format_exact(c.y) + " " + format_exact(c.z),
                             "finite values");
        }
        const double r = set.radii_cm[i];
        if (!(r > 0.0) || !std::isfinite(r)) {
            throw InputError("radius of monomer " + std::to_string(i), format_exact(r), "(0, inf)");
        }
    }
}

void require_physical_overlaps(const MonomerSet& set) {
    validate(set);
    const auto [lo, hi] = std::minmax_element(set.radii_cm.begin(), set.radii_cm.end());
    const double limit = 0.5 * *lo;
    // An overlap beyond 0.5 r_min means d < r_i + r_j − 0.5 r_min < 2 r_max.
    metrics_detail::for_each_close_pair(
        set, 2.0 * *hi,
        [&](std::size_t i, std::size_t j, double distance_squared) {
            const double distance = std::sqrt(distance_squared);
            const double overlap = set.radii_cm[i] + set.radii_cm[j] - distance;
            if (overlap > limit) {
                throw InputError("monomers " + std::to_string(i) + " and " + std::to_string(j),
                                 distance == 0.0 ? "coincident centres"
                                                 : "overlap " + format_exact(overlap) + " cm (" +
                                                       format_exact(overlap / *lo) + " r_min)",
                                 "overlaps up to 0.5 r_min = " + format_exact(limit) +
                                     " cm (no growth produces more; physics.md §6.3)");
            }
        },
        StopToken{});
}

double effective_radius_cm(const MonomerSet& set) {
    double cubes = 0.0;
    for (const double r : set.radii_cm) {
        cubes += r * r * r;
    }
    return std::cbrt(cubes);
}

double porosity(double effective_radius, double radius) {
    const double ratio = effective_radius / radius;
    return 1.0 - ratio * ratio * ratio;
}

MetricResult MetricResult::undefined(std::string why) {
    MetricResult r;
    r.reason = std::move(why);
    return r;
}

std::string_view to_string(Metric metric) {
    switch (metric) {
    case Metric::anc:
        return "anc";
    case Metric::fractal_dim:
        return "fractal_dim";
    case Metric::p_abc:
        return "p_abc";
    case Metric::p_kbm:
        return "p_kbm";
    case Metric::p_fes:
        return "p_fes";
    case Metric::p_fee:
        return "p_fee";
    case Metric::p_ch:
        return "p_ch";
    case Metric::p_gcs:
        return "p_gcs";
    }
    return "unknown";
}

Metric parse_metric(std::string_view name) {
    for (const Metric m : all_metrics) {
        if (to_string(m) == name) {
            return m;
        }
    }
    throw InputError("metric", std::string(name),
                     "{anc, fractal_dim, p_abc, p_kbm, p_fes, p_fee, p_ch, p_gcs}");
}

void validate(const MetricOptions& o) {
    if (o.points_fee < 4) {
        throw InputError("points_fee", std::to_string(o.points_fee), "[4, inf)");
    }
    if (o.points_ch < 4) {
        throw InputError("points_ch", std::to_string(o.points_ch), "[4, inf)");
    }
    if (o.gcs_directions < 1) {
        throw InputError("gcs_directions", std::to_string(o.gcs_directions), "[1, inf)");
    }
    if (!(o.gcs_grid_fraction > 0.0) || !std::isfinite(o.gcs_grid_fraction)) {
        throw InputError("gcs_grid_fraction", format_exact(o.gcs_grid_fraction), "(0, inf)");
    }
    if (!(o.mvee_tolerance > 0.0 && o.mvee_tolerance < 1.0)) {
        throw InputError("mvee_tolerance", format_exact(o.mvee_tolerance), "(0, 1)");
    }
    if (!(o.contact_tolerance >= 0.0 && o.contact_tolerance < 1.0)) {
        throw InputError("contact_tolerance", format_exact(o.contact_tolerance), "[0, 1)");
    }
}

void append_fibonacci_points(const Vec3& centre, double radius, std::uint32_t n,
                             std::vector<Vec3>& out) {
    const double golden_angle = 3.141592653589793238462643383279502884 * (3.0 - std::sqrt(5.0));
    for (std::uint32_t i = 0; i < n; ++i) {
        const double z = 1.0 - (2.0 * i + 1.0) / n;
        const double rho = std::sqrt(1.0 - z * z);
        const double phi = i * golden_angle;
        out.push_back({centre.x + radius * rho * std::cos(phi),
                       centre.y + radius * rho * std::sin(phi), centre.z + radius * z});
    }
}

MetricResult compute_metric(Metric metric, const MonomerSet& set, const MetricOptions& o,
                            const StopToken& stop) {
    validate(set);
    validate(o);
    switch (metric) {
    case Metric::anc:
        return average_number_of_contacts(set, o.contact_tolerance, stop);
    case Metric::fractal_dim:
        return fractal_dimension(set, stop);
    case Metric::p_abc:
        return equivalent_ellipsoid_porosity(set, o.inertia);
    case Metric::p_kbm:
        return gyration_porosity(set, o.inertia);
    case Metric::p_fes:
        return enclosing_sphere_porosity(set);
    case Metric::p_fee:
        return enclosing_ellipsoid_porosity(set, o.points_fee, o.mvee_tolerance, stop);
    case Metric::p_ch:
        return convex_hull_porosity(set, o.points_ch, stop);
    case Metric::p_gcs:
        return cross_section_porosity(set, o, stop);
    }
    return MetricResult::undefined("unknown metric");
}

} // namespace dustgrow
