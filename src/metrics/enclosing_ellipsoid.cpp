// SPDX-License-Identifier: GPL-3.0-or-later
// metrics.md §6: P_fee, the minimum-volume enclosing (Löwner–John) ellipsoid
// of Fibonacci points on every monomer, by the Todd–Yıldırım algorithm
// (Khachiyan's with away steps) on the vertices of their convex hull.
#include "dustgrow/metrics/metrics.hpp"

#include "dustgrow/core/error.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dustgrow {

Ellipsoid minimum_volume_enclosing_ellipsoid(const std::vector<Vec3>& points, double tolerance,
                                             const StopToken& stop) {
    constexpr int d = 3;
    const std::size_t m = points.size();
    if (m < d + 1) {
        throw Error("an enclosing ellipsoid needs at least 4 points, got " + std::to_string(m));
    }
    // Work in coordinates centred on the mean, scaled to unit size, for conditioning.
    Vec3 mean;
    for (const Vec3& p : points) {
        mean += p;
    }
    mean *= 1.0 / static_cast<double>(m);
    double scale = 0.0;
    for (const Vec3& p : points) {
        scale = std::max(scale, norm(p - mean));
    }
    std::vector<Eigen::Vector4d> q(m);
    for (std::size_t i = 0; i < m; ++i) {
        const Vec3 y = (points[i] - mean) * (1.0 / scale);
        q[i] = Eigen::Vector4d(y.x, y.y, y.z, 1.0);
    }
    // Kumar–Yıldırım start: weight on the extreme points along the axes.
    std::vector<double> u(m, 0.0);
    std::vector<std::size_t> start;
    for (int axis = 0; axis < d; ++axis) {
        std::size_t lo = 0;
        std::size_t hi = 0;
        for (std::size_t i = 0; i < m; ++i) {
            lo = q[i](axis) < q[lo](axis) ? i : lo;
            hi = q[i](axis) > q[hi](axis) ? i : hi;
        }
        start.push_back(lo);
        start.push_back(hi);
    }
    std::sort(start.begin(), start.end());
    start.erase(std::unique(start.begin(), start.end()), start.end());
    for (const std::size_t i : start) {
        u[i] = 1.0 / static_cast<double>(start.size());
    }
    const auto lifted_moment = [&] {
        Eigen::Matrix4d x = Eigen::Matrix4d::Zero();
        for (std::size_t i = 0; i < m; ++i) {
            if (u[i] > 0.0) {
                x += u[i] * q[i] * q[i].transpose();
            }
        }
        return x;
    };
    Eigen::Matrix4d x = lifted_moment();
    if (std::abs(x.determinant()) < 1e-30) {
        std::fill(u.begin(), u.end(), 1.0 / static_cast<double>(m));
        x = lifted_moment();
    }
    if (std::abs(x.determinant()) < 1e-30) {
        throw Error("the points lie in a plane: no ellipsoid of positive volume encloses them");
    }
    Eigen::Matrix4d inverse = x.inverse();
    std::vector<double> g(m);
    const auto refresh = [&] {
        x = lifted_moment();
        inverse = x.inverse();
        for (std::size_t i = 0; i < m; ++i) {
            g[i] = q[i].dot(inverse * q[i]);
        }
    };
    refresh();
    const double n = d + 1;
    // Points still in play. Harman & Pronzato (2007): with max gᵢ = n + ε, no
    // point with gᵢ < n [1 + ε/2 − √(ε(4 + ε − 4/n))/2] supports the optimum,
    // so it can be dropped without changing the result (and every point is
    // checked again at the end).
    std::vector<std::size_t> live(m);
    for (std::size_t i = 0; i < m; ++i) {
        live[i] = i;
    }
    int iteration = 0;
    constexpr int max_iterations = 10000000;
    for (; iteration < max_iterations; ++iteration) {
        std::size_t up = live.front();
        std::size_t down = m;
        for (const std::size_t i : live) {
            up = g[i] > g[up] ? i : up;
            if (u[i] > 0.0 && (down == m || g[i] < g[down])) {
                down = i;
            }
        }
        const double plus = g[up] / n - 1.0;
        const double minus = 1.0 - g[down] / n;
        if (std::max(plus, minus) <= tolerance) {
            // Converged on the live points: are the dropped ones still inside?
            bool all_inside = true;
            for (std::size_t i = 0; i < m && all_inside; ++i) {
                all_inside = q[i].dot(inverse * q[i]) <= n * (1.0 + tolerance);
            }
            if (all_inside) {
                break;
            }
            live.resize(m);
            for (std::size_t i = 0; i < m; ++i) {
                live[i] = i;
                g[i] = q[i].dot(inverse * q[i]);
            }
            continue;
        }
        if (iteration % 64 == 0) {
            stop.check();
            const double e = std::max(g[up] - n, 0.0);
            const double bound = n * (1.0 + e / 2.0 - std::sqrt(e * (4.0 + e - 4.0 / n)) / 2.0);
            std::size_t kept = 0;
            for (const std::size_t i : live) {
                if (g[i] >= bound || u[i] > 0.0) {
                    live[kept++] = i;
                }
            }
            live.resize(kept);
        }
        double lambda;
        std::size_t j;
        if (plus > minus) { // toward the most violating point
            j = up;
            lambda = (g[j] - n) / (n * (g[j] - 1.0));
        } else { // away from the least useful support point
            j = down;
            lambda = -std::min((n - g[j]) / (n * (g[j] - 1.0)), u[j] / (1.0 - u[j]));
        }
        // u ← (1 − λ) u + λ e_j, and X⁻¹, g by Sherman–Morrison.
        for (double& w : u) {
            w *= 1.0 - lambda;
        }
        u[j] += lambda;
        if (u[j] < 1e-300) {
            u[j] = 0.0;
        }
        const Eigen::Vector4d w = inverse * q[j];
        const double denominator = 1.0 - lambda + lambda * g[j];
        inverse = (inverse - (lambda / denominator) * w * w.transpose()) / (1.0 - lambda);
        for (const std::size_t i : live) {
            const double c = q[i].dot(w);
            g[i] = (g[i] - lambda * c * c / denominator) / (1.0 - lambda);
        }
        if (iteration % 1000 == 999) {
            // No drift from the rank-one updates.
            x = lifted_moment();
            inverse = x.inverse();
            for (const std::size_t i : live) {
                g[i] = q[i].dot(inverse * q[i]);
            }
        }
    }
    if (iteration == max_iterations) {
        throw Error("the enclosing ellipsoid did not converge in " +
                    std::to_string(max_iterations) + " iterations");
    }
    // Centre c = Σ uᵢ pᵢ, shape H = (Σ uᵢ pᵢpᵢᵀ − ccᵀ)⁻¹ / d, scaled to enclose all points.
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < m; ++i) {
        c += u[i] * q[i].head<3>();
    }
    Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < m; ++i) {
        if (u[i] > 0.0) {
            spread += u[i] * q[i].head<3>() * q[i].head<3>().transpose();
        }
    }
    spread -= c * c.transpose();
    Eigen::Matrix3d h = spread.inverse() / d;
    double worst = 0.0;
    for (std::size_t i = 0; i < m; ++i) {
        const Eigen::Vector3d y = q[i].head<3>() - c;
        worst = std::max(worst, y.dot(h * y));
    }
    h /= worst;
    // Back to the original coordinates.
    Ellipsoid e;
    e.iterations = iteration;
    e.centre = mean + Vec3{c(0), c(1), c(2)} * scale;
    const Eigen::Matrix3d shape = h / (scale * scale);
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
            e.shape[a][b] = shape(a, b);
        }
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(shape, Eigen::EigenvaluesOnly);
    for (int k = 0; k < 3; ++k) {
        e.semi_axes[k] = 1.0 / std::sqrt(solver.eigenvalues()(k)); // ascending λ: descending axes
    }
    return e;
}

MetricResult enclosing_ellipsoid_porosity(const MonomerSet& set, std::uint32_t points_per_sphere,
                                          double tolerance, const StopToken& stop) {
    MetricResult result;
    try {
        const std::vector<Vec3> candidates = hull_candidate_points(set, points_per_sphere);
        stop.check();
        const Hull hull = convex_hull(candidates);
        stop.check();
        std::vector<Vec3> vertices;
        vertices.reserve(hull.vertices.size());
        for (const std::size_t k : hull.vertices) {
            vertices.push_back(candidates[k]);
        }
        const Ellipsoid e = minimum_volume_enclosing_ellipsoid(vertices, tolerance, stop);
        result.points = static_cast<std::uint64_t>(set.centres_cm.size()) * points_per_sphere;
        result.hull_vertices = vertices.size();
        result.semi_axes_cm = {e.semi_axes[0], e.semi_axes[1], e.semi_axes[2]};
        result.centre_cm = e.centre;
        const double radius = std::cbrt(e.semi_axes[0] * e.semi_axes[1] * e.semi_axes[2]);
        result.radius_cm = radius;
        result.value = porosity(effective_radius_cm(set), radius);
    } catch (const Stopped&) {
        throw; // a stop is never a result
    } catch (const Error& error) {
        result.reason = error.what();
    }
    return result;
}

} // namespace dustgrow
