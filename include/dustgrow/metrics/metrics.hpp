// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The eight structure metrics of metrics.md, as pure functions of monomer
/// centres and radii (one material density). Each porosity is
/// P = 1 − (r_eff/R)³ for its own R, with r_eff = (Σ rᵢ³)^{1/3}. A metric that
/// cannot be computed for an input is "undefined" with the reason. Every loop
/// is bounded (a metric that would exceed its bound is undefined, with the
/// bound named), and the long ones poll a StopToken: a requested stop throws
/// Stopped, which is never a result.

#include "dustgrow/core/stop.hpp"
#include "dustgrow/core/vec3.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dustgrow {

/// The monomers of one aggregate.
struct MonomerSet {
    std::vector<Vec3> centres_cm;
    std::vector<double> radii_cm;
};

/// Throws InputError for an empty set, a non-finite value or a radius ≤ 0.
void validate(const MonomerSet& set);

/// What no growth can produce (physics.md §6.3 fails a run beyond it): two
/// monomers whose overlap exceeds 0.5 r_min (coincident centres included).
/// Throws InputError naming the first such pair and its overlap. A cell grid,
/// so linear in N.
void require_physical_overlaps(const MonomerSet& set);

/// r_eff = (Σ rᵢ³)^{1/3}.
double effective_radius_cm(const MonomerSet& set);

enum class Metric { anc, fractal_dim, p_abc, p_kbm, p_fes, p_fee, p_ch, p_gcs };
inline constexpr Metric all_metrics[] = {Metric::anc,   Metric::fractal_dim, Metric::p_abc,
                                         Metric::p_kbm, Metric::p_fes,       Metric::p_fee,
                                         Metric::p_ch,  Metric::p_gcs};
std::string_view to_string(Metric metric);
/// Throws InputError naming the text and the valid names.
Metric parse_metric(std::string_view name);

/// The result of one metric. `value` is the porosity (or the ANC, or D_f);
/// empty when undefined, with `reason`.
struct MetricResult {
    std::optional<double> value;
    std::string reason;
    std::optional<double> radius_cm;  ///< the R of a porosity
    std::vector<double> alpha;        ///< p_abc, p_kbm: α₁ ≥ α₂ ≥ α₃
    std::vector<double> semi_axes_cm; ///< p_abc (a, b, c), p_fee (p ≥ q ≥ s)
    std::optional<Vec3> centre_cm;    ///< p_fes, p_fee: centre of the enclosing body
    // fractal_dim
    std::vector<std::uint64_t> box_counts;
    std::vector<double> box_sizes_cm;
    std::vector<int> fit_levels;
    std::optional<double> r_squared;
    bool estimate = false; ///< fewer than 4 levels: a fit over all of them
    // anc
    std::optional<std::uint64_t> contacts;
    // p_fee, p_ch
    std::optional<std::uint64_t> points;
    std::optional<std::uint64_t> hull_vertices;
    std::optional<double> volume_cm3; ///< p_ch hull volume
    // p_gcs
    std::optional<double> area_cm2;    ///< S averaged over directions
    std::optional<double> area_sd_cm2; ///< its spread (sample sd) over directions
    std::optional<std::uint64_t> directions;

    static MetricResult undefined(std::string why);
};

/// Porosity 1 − (r_eff/R)³.
double porosity(double effective_radius_cm, double radius_cm);

enum class InertiaMode {
    shen,    ///< each sphere's own 0.4 m r² included (metrics.md §3, default)
    centres, ///< point masses at the centres (the paper's own analysis)
};
enum class CrossSectionMethod { exact, grid };

/// The knobs of the sampled metrics (metrics.md §11), with the defaults of
/// `dustgrow measure`.
struct MetricOptions {
    std::uint32_t points_fee = 8192;   ///< Fibonacci points per sphere for P_fee
    std::uint32_t points_ch = 64;      ///< Fibonacci points per sphere for P_ch
    std::uint32_t gcs_directions = 30; ///< random isotropic directions for P_gcs
    CrossSectionMethod gcs_method = CrossSectionMethod::exact;
    double gcs_grid_fraction = 0.0055; ///< grid spacing / r_min (grid method)
    InertiaMode inertia = InertiaMode::shen;
    double mvee_tolerance = 1e-6;    ///< Todd–Yıldırım stopping tolerance ε
    double contact_tolerance = 1e-5; ///< ANC: contact if d ≤ (rᵢ + rⱼ)(1 + tol)
    std::uint64_t seed = 1;          ///< directions of P_gcs
};
void validate(const MetricOptions& options);

// One function per metric (each in its own file).
MetricResult average_number_of_contacts(const MonomerSet& set, double contact_tolerance,
                                        const StopToken& stop = {});
MetricResult fractal_dimension(const MonomerSet& set, const StopToken& stop = {});
MetricResult equivalent_ellipsoid_porosity(const MonomerSet& set, InertiaMode mode);
MetricResult gyration_porosity(const MonomerSet& set, InertiaMode mode);
MetricResult enclosing_sphere_porosity(const MonomerSet& set);
MetricResult enclosing_ellipsoid_porosity(const MonomerSet& set, std::uint32_t points_per_sphere,
                                          double tolerance, const StopToken& stop = {});
MetricResult convex_hull_porosity(const MonomerSet& set, std::uint32_t points_per_sphere,
                                  const StopToken& stop = {});
MetricResult cross_section_porosity(const MonomerSet& set, const MetricOptions& options,
                                    const StopToken& stop = {});

/// Dispatches to the functions above.
MetricResult compute_metric(Metric metric, const MonomerSet& set, const MetricOptions& options,
                            const StopToken& stop = {});

/// The most sphere–box tests the fractal dimension makes at one box level:
/// where the radii span so wide a range that the boxes needed to resolve the
/// smallest monomer would be too many within the largest, the metric is
/// undefined with this bound named.
inline constexpr std::uint64_t max_box_tests_per_level = 20000000;
/// The most grid rows the grid method of P_gcs counts across one shadow
/// (where r_min is tiny against the aggregate, the metric is undefined).
inline constexpr std::uint64_t max_grid_rows = 200000;

// Building blocks, public for tests and tools.

/// metrics.md §9: n Fibonacci points on a sphere, appended to `out`.
void append_fibonacci_points(const Vec3& centre, double radius, std::uint32_t n,
                             std::vector<Vec3>& out);

/// Number of boxes of side `root_side`/2^level of the cube anchored at
/// `root_corner` that intersect some sphere (exact sphere–box test).
std::uint64_t count_boxes(const MonomerSet& set, const Vec3& root_corner, double root_side,
                          int level, const StopToken& stop = {});
/// The sphere–box tests count_boxes() would make at that level (each sphere
/// against the boxes its bounding box overlaps), saturating at 2^64 − 1.
std::uint64_t box_tests(const MonomerSet& set, const Vec3& root_corner, double root_side,
                        int level);

/// Eigenvalues I₁ ≥ I₂ ≥ I₃ of the inertia tensor about the centre of mass
/// divided by 0.4 M r_eff² (the α of metrics.md §3), masses ∝ r³.
std::vector<double> inertia_alphas(const MonomerSet& set, InertiaMode mode);

/// Area of the union of disks (centres, radii) in the plane, exact (boundary
/// arcs and Green's theorem).
struct Disk {
    double x, y, r;
};
double union_of_disks_area(const std::vector<Disk>& disks);
/// The same area counted on a square grid of the given spacing (cells whose
/// centre lies in some disk), as the paper did.
double union_of_disks_area_on_grid(const std::vector<Disk>& disks, double spacing);
/// Shadow area of the spheres on the plane normal to `direction`.
double shadow_area(const MonomerSet& set, const Vec3& direction, CrossSectionMethod method,
                   double grid_spacing);

/// Minimum-volume enclosing ellipsoid of points (Todd–Yıldırım, Khachiyan
/// with away steps): (p − c)ᵀ H (p − c) ≤ 1 for all points, volume within a
/// factor (1 + tolerance)^{3/2} of the minimum.
struct Ellipsoid {
    Vec3 centre;
    double shape[3][3];  ///< H
    double semi_axes[3]; ///< descending
    int iterations;
};
Ellipsoid minimum_volume_enclosing_ellipsoid(const std::vector<Vec3>& points, double tolerance,
                                             const StopToken& stop = {});

/// Vertices of the convex hull of points (Qhull) and its volume.
struct Hull {
    std::vector<std::size_t> vertices;
    double volume = 0.0;
};
Hull convex_hull(const std::vector<Vec3>& points);

/// Fibonacci points of every sphere, reduced to those that can be vertices of
/// their convex hull (exact: a point strictly inside the hull of a subset of
/// the same points is dropped).
std::vector<Vec3> hull_candidate_points(const MonomerSet& set, std::uint32_t points_per_sphere);

} // namespace dustgrow
