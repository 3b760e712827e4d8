// SPDX-License-Identifier: GPL-3.0-or-later
// metrics.md §7: P_ch, the convex hull of Fibonacci points, with Qhull's
// reentrant C API (the only translation unit that includes Qhull). Also the
// hull reduction used by P_fee.
#include "dustgrow/metrics/metrics.hpp"

#include "dustgrow/core/error.hpp"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace dustgrow {

namespace {

struct Plane {
    Vec3 normal;   ///< outward unit normal
    double offset; ///< inside: normal·x + offset ≤ 0
};

struct HullWithPlanes {
    Hull hull;
    std::vector<Plane> planes;
};

/// One Qhull computation: its state and an in-memory sink for its messages,
/// released whatever happens.
class QhullSession {
public:
    QhullSession() {
        errors_ = open_memstream(&text_, &size_);
        if (errors_ == nullptr) {
            throw Error("cannot open a message buffer for Qhull");
        }
        qh_zero(&qh_, errors_);
    }
    QhullSession(const QhullSession&) = delete;
    QhullSession& operator=(const QhullSession&) = delete;
    ~QhullSession() {
        if (started_) {
            qh_freeqhull(&qh_, !qh_ALL);
            int still_long = 0;
            int total_long = 0;
            qh_memfreeshort(&qh_, &still_long, &total_long);
        }
        std::fclose(errors_);
        std::free(text_);
    }
    qhT* get() noexcept { return &qh_; }
    FILE* errors() noexcept { return errors_; }
    void started() noexcept { started_ = true; }
    /// The first line Qhull wrote.
    std::string first_message() {
        std::fflush(errors_);
        const std::string all = text_ != nullptr ? std::string(text_, size_) : std::string();
        return all.empty() ? std::string("no message") : all.substr(0, all.find('\n'));
    }

private:
    qhT qh_{};
    FILE* errors_ = nullptr;
    char* text_ = nullptr;
    std::size_t size_ = 0;
    bool started_ = false;
};

/// Runs Qhull; throws Error with Qhull's message on failure (precision
/// problems of degenerate input included).
HullWithPlanes run_qhull(const std::vector<Vec3>& points, bool want_planes) {
    if (points.size() < 4) {
        throw Error("a convex hull needs at least 4 points, got " + std::to_string(points.size()));
    }
    std::vector<coordT> coordinates;
    coordinates.reserve(3 * points.size());
    for (const Vec3& p : points) {
        coordinates.insert(coordinates.end(), {p.x, p.y, p.z});
    }
    QhullSession session;
    qhT* qh = session.get();
    char options[] = "qhull Qt";
    session.started();
    const int status = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coordinates.data(),
                                    False, options, nullptr, session.errors());
    if (status != 0) {
        throw Error("Qhull failed (" + std::to_string(status) + "): " + session.first_message());
    }
    HullWithPlanes out;
    qh_getarea(qh, qh->facet_list);
    out.hull.volume = qh->totvol;
    vertexT* vertex;
    FORALLvertices {
        out.hull.vertices.push_back(static_cast<std::size_t>(qh_pointid(qh, vertex->point)));
    }
    if (want_planes) {
        facetT* facet;
        FORALLfacets {
            out.planes.push_back(
                {{facet->normal[0], facet->normal[1], facet->normal[2]}, facet->offset});
        }
    }
    std::sort(out.hull.vertices.begin(), out.hull.vertices.end());
    return out;
}

std::vector<Vec3> unit_fibonacci(std::uint32_t n) {
    std::vector<Vec3> unit;
    unit.reserve(n);
    append_fibonacci_points({}, 1.0, n, unit);
    return unit;
}

} // namespace

Hull convex_hull(const std::vector<Vec3>& points) {
    return run_qhull(points, false).hull;
}

std::vector<Vec3> hull_candidate_points(const MonomerSet& set, std::uint32_t n) {
    const std::vector<Vec3> unit = unit_fibonacci(n);
    const std::size_t spheres = set.centres_cm.size();
    std::vector<Vec3> all;
    const auto point = [&](std::size_t i, std::size_t k) {
        return set.centres_cm[i] + unit[k] * set.radii_cm[i];
    };
    // Small problems go to Qhull whole.
    constexpr std::uint32_t coarse_per_sphere = 64;
    if (spheres * n <= 100000 || n <= 2 * coarse_per_sphere) {
        all.reserve(spheres * n);
        for (std::size_t i = 0; i < spheres; ++i) {
            for (std::size_t k = 0; k < n; ++k) {
                all.push_back(point(i, k));
            }
        }
        return all;
    }
    // A subset of the same points (every stride-th of each sphere) spans a
    // hull inside the full one: any point strictly inside it is no vertex of
    // the full hull, so dropping it changes nothing.
    const std::size_t stride = n / coarse_per_sphere;
    std::vector<Vec3> coarse;
    for (std::size_t i = 0; i < spheres; ++i) {
        for (std::size_t k = 0; k < n; k += stride) {
            coarse.push_back(point(i, k));
        }
    }
    const HullWithPlanes inner = run_qhull(coarse, true);
    double scale = 0.0;
    for (std::size_t i = 0; i < spheres; ++i) {
        scale = std::max(scale, norm(set.centres_cm[i]) + set.radii_cm[i]);
    }
    const double margin = 1e-12 * scale; // strictly inside, beyond round-off
    std::vector<const Plane*> poking;
    for (std::size_t i = 0; i < spheres; ++i) {
        // Only planes the ball reaches can have its points outside them.
        poking.clear();
        for (const Plane& plane : inner.planes) {
            if (dot(plane.normal, set.centres_cm[i]) + set.radii_cm[i] + plane.offset > -margin) {
                poking.push_back(&plane);
            }
        }
        if (poking.empty()) {
            continue; // the whole ball lies strictly inside
        }
        for (std::size_t k = 0; k < n; ++k) {
            const Vec3 p = point(i, k);
            for (const Plane* plane : poking) {
                if (dot(plane->normal, p) + plane->offset > -margin) {
                    all.push_back(p);
                    break;
                }
            }
        }
    }
    return all;
}

MetricResult convex_hull_porosity(const MonomerSet& set, std::uint32_t points_per_sphere,
                                  const StopToken& stop) {
    MetricResult result;
    try {
        const std::vector<Vec3> points = hull_candidate_points(set, points_per_sphere);
        stop.check();
        const Hull hull = convex_hull(points);
        stop.check();
        result.points = static_cast<std::uint64_t>(set.centres_cm.size()) * points_per_sphere;
        result.hull_vertices = hull.vertices.size();
        result.volume_cm3 = hull.volume;
        const double radius =
            std::cbrt(3.0 * hull.volume / (4.0 * 3.141592653589793238462643383279502884));
        result.radius_cm = radius;
        result.value = porosity(effective_radius_cm(set), radius);
    } catch (const Stopped&) {
        throw; // a stop is never a result
    } catch (const Error& e) {
        result.reason = e.what();
    }
    return result;
}

} // namespace dustgrow
