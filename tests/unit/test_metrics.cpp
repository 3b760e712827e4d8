// SPDX-License-Identifier: GPL-3.0-or-later
// The eight structure metrics against the closed forms of metrics.md and
// Shen's BAM2 targets.
#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/core/error.hpp"
#include "dustgrow/core/random.hpp"
#include "dustgrow/growth/growth.hpp"
#include "dustgrow/metrics/metrics.hpp"

#include "aggregates.hpp"
#include "run_command.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>

namespace dustgrow {
namespace {

constexpr double pi = 3.141592653589793238462643383279502884;

MonomerSet one_sphere(double a = 1.0) {
    return {{{0.3, -0.2, 0.1}}, {a}};
}
MonomerSet touching_pair(double a = 1.0) {
    return {{{0, 0, 0}, {2 * a, 0, 0}}, {a, a}};
}

MetricResult measure(Metric m, const MonomerSet& set, MetricOptions o = {}) {
    return compute_metric(m, set, o);
}

/// Directions spread evenly over the sphere (Fibonacci), for orientation averages.
std::vector<Vec3> even_directions(std::uint32_t n) {
    std::vector<Vec3> d;
    append_fibonacci_points({}, 1.0, n, d);
    return d;
}

double mean_shadow(const MonomerSet& set, std::uint32_t directions) {
    double sum = 0.0;
    for (const Vec3& u : even_directions(directions)) {
        sum += shadow_area(set, u, CrossSectionMethod::exact, 0.0);
    }
    return sum / directions;
}

TEST(Metrics, OneSphere) {
    const MonomerSet s = one_sphere(2.0);
    EXPECT_NEAR(*measure(Metric::p_abc, s).value, 0.0, 1e-14);
    EXPECT_NEAR(*measure(Metric::p_kbm, s).value, 0.0, 1e-14);
    EXPECT_NEAR(*measure(Metric::p_fes, s).value, 0.0, 1e-14);
    EXPECT_NEAR(*measure(Metric::p_gcs, s).value, 0.0, 1e-13);
    // Points on the sphere: the enclosing ellipsoid is the sphere (to the sampling).
    const MetricResult fee = measure(Metric::p_fee, s);
    ASSERT_TRUE(fee.value) << fee.reason;
    EXPECT_NEAR(*fee.value, 0.0, 1e-3);
    // A sampled hull is inscribed: P_ch = 1 − V/V_hull < 0, about −0.098 at 64 points.
    const MetricResult ch = measure(Metric::p_ch, s);
    ASSERT_TRUE(ch.value) << ch.reason;
    EXPECT_LT(*ch.value, 0.0);
    EXPECT_NEAR(*ch.value, -0.098, 0.004);
    MetricOptions many;
    many.points_ch = 4096;
    EXPECT_NEAR(*measure(Metric::p_ch, s, many).value, -5.8 / 4096, 0.3 * 5.8 / 4096);
    EXPECT_EQ(*measure(Metric::anc, s).value, 0.0);
    // With centres only a single sphere has no extent.
    MetricOptions centres;
    centres.inertia = InertiaMode::centres;
    EXPECT_FALSE(measure(Metric::p_kbm, s, centres).value);
}

// One sphere of radius a in the root cube [−a, a]³: 1, 8, 64, 408, 2728 boxes.
TEST(Metrics, BoxCountsOfOneSphere) {
    const MonomerSet s{{{0, 0, 0}}, {1.0}};
    const std::uint64_t expected[] = {1, 8, 64, 408, 2728};
    for (int level = 0; level < 5; ++level) {
        EXPECT_EQ(count_boxes(s, {-1, -1, -1}, 2.0, level), expected[level]) << level;
    }
    // The metric stops at the first level with boxes no larger than r_min.
    const MetricResult d = measure(Metric::fractal_dim, s);
    EXPECT_EQ(d.box_counts, (std::vector<std::uint64_t>{1, 8}));
    EXPECT_TRUE(d.estimate);
}

TEST(Metrics, TwoTouchingSpheres) {
    const MonomerSet s = touching_pair();
    EXPECT_DOUBLE_EQ(*measure(Metric::anc, s).value, 1.0);
    EXPECT_NEAR(*measure(Metric::p_fes, s).value, 0.75, 1e-12);
    EXPECT_NEAR(*measure(Metric::p_abc, s).value, 1.0 - std::sqrt(2.0 / 3.0), 1e-12);
    EXPECT_NEAR(*measure(Metric::p_kbm, s).value, 0.540721, 5e-7);
    MetricOptions centres;
    centres.inertia = InertiaMode::centres;
    EXPECT_NEAR(*measure(Metric::p_kbm, s, centres).value, 0.070484, 5e-7);
    // Many points: the Löwner–John ellipsoid of the pair, semi-axes 4a/√3, 2a/√3, 2a/√3.
    const MetricResult fee = measure(Metric::p_fee, s);
    ASSERT_TRUE(fee.value) << fee.reason;
    EXPECT_NEAR(*fee.value, 1.0 - 3.0 * std::sqrt(3.0) / 8.0, 2e-4);
    EXPECT_NEAR(fee.semi_axes_cm[0], 4.0 / std::sqrt(3.0), 2e-4);
    EXPECT_NEAR(fee.semi_axes_cm[1], 2.0 / std::sqrt(3.0), 2e-4);
    EXPECT_NEAR(fee.semi_axes_cm[2], 2.0 / std::sqrt(3.0), 2e-4);
    // The capsule hull (4096 points per sphere approach it): P_ch → 1/5.
    MetricOptions many;
    many.points_ch = 4096;
    EXPECT_NEAR(*measure(Metric::p_ch, s, many).value, 0.2, 2e-3);
    // Orientation-averaged shadow 1.848826 πa².
    EXPECT_NEAR(mean_shadow(s, 4000) / pi, 1.848826, 2e-5);
}

TEST(Metrics, EnclosingSphereOfUnequalBalls) {
    const MonomerSet s{{{0, 0, 0}, {3, 0, 0}}, {1.0, 2.0}};
    const MetricResult r = measure(Metric::p_fes, s);
    EXPECT_NEAR(*r.radius_cm, 3.0, 1e-12);
    // A ball inside another changes nothing.
    const MonomerSet nested{{{0, 0, 0}, {0.5, 0.2, 0}, {3, 0, 0}}, {1.0, 0.3, 2.0}};
    EXPECT_NEAR(*measure(Metric::p_fes, nested).radius_cm, 3.0, 1e-12);
}

// Cauchy: the orientation-averaged shadow of a convex body is a quarter of
// its surface area. A dense row of overlapping spheres is a capsule of radius
// a and length ℓ to within its scalloping: S = πa² + πaℓ/2.
TEST(Metrics, CauchyShadowOfACapsule) {
    // Spacing 0.02a: the scallops between spheres are 5e-5 a deep.
    MonomerSet capsule;
    const double length = 4.0;
    for (int k = 0; k <= 200; ++k) {
        capsule.centres_cm.push_back({length * k / 200.0, 0, 0});
        capsule.radii_cm.push_back(1.0);
    }
    const double expected = pi + pi * length / 2.0;
    EXPECT_NEAR(mean_shadow(capsule, 600) / expected, 1.0, 1e-4);
}

TEST(Metrics, UnionOfDisksClosedForms) {
    const auto lens = [](double r1, double r2, double d) {
        return r1 * r1 * std::acos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1)) +
               r2 * r2 * std::acos((d * d + r2 * r2 - r1 * r1) / (2 * d * r2)) -
               0.5 * std::sqrt((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2));
    };
    // Two overlapping disks.
    const double two = union_of_disks_area({{0, 0, 1.0}, {1.3, 0.4, 0.7}});
    EXPECT_NEAR(two, pi + pi * 0.49 - lens(1.0, 0.7, std::hypot(1.3, 0.4)), 1e-12);
    // Three in a row, each overlapping its neighbour only.
    const double three = union_of_disks_area({{0, 0, 1}, {1.5, 0, 1}, {3.0, 0, 1}});
    EXPECT_NEAR(three, 3 * pi - 2 * lens(1, 1, 1.5), 1e-12);
    // A disk inside another, identical disks, apart disks.
    EXPECT_NEAR(union_of_disks_area({{0, 0, 2}, {0.5, 0.5, 1}}), 4 * pi, 1e-12);
    EXPECT_NEAR(union_of_disks_area({{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}), pi, 1e-12);
    EXPECT_NEAR(union_of_disks_area({{0, 0, 1}, {5, 0, 2}}), 5 * pi, 1e-12);
}

// Random sets of disks: the exact area against a fine grid.
TEST(Metrics, UnionOfDisksMatchesAFineGrid) {
    RandomStream rng(4, 4, 0, 0);
    for (int trial = 0; trial < 5; ++trial) {
        std::vector<Disk> disks;
        for (int k = 0; k < 40; ++k) {
            disks.push_back({rng.uniform(0, 8), rng.uniform(0, 8), rng.uniform(0.3, 1.5)});
        }
        const double exact = union_of_disks_area(disks);
        const double grid = union_of_disks_area_on_grid(disks, 0.002);
        // The grid's error is of the order of (perimeter × spacing) / √(cells on it).
        EXPECT_NEAR(grid / exact, 1.0, 2e-4) << trial;
    }
}

// The MVEE of points on a known ellipsoid is that ellipsoid.
TEST(Metrics, EnclosingEllipsoidOfPointsOnAnEllipsoid) {
    RandomStream rng(7, 7, 0, 0);
    const double axes[3] = {3.0, 1.5, 0.8};
    // A random rotation from a random orthonormal frame.
    Vec3 u{rng.normal(), rng.normal(), rng.normal()};
    u *= 1.0 / norm(u);
    Vec3 v = cross(u, Vec3{0.3, 0.9, -0.2});
    v *= 1.0 / norm(v);
    const Vec3 w = cross(u, v);
    std::vector<Vec3> points;
    for (int k = 0; k < 3000; ++k) {
        Vec3 p{rng.normal(), rng.normal(), rng.normal()};
        p *= 1.0 / norm(p);
        points.push_back(Vec3{5, -2, 1} + u * (axes[0] * p.x) + v * (axes[1] * p.y) +
                         w * (axes[2] * p.z));
    }
    const Ellipsoid e = minimum_volume_enclosing_ellipsoid(points, 1e-9);
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(e.semi_axes[k] / axes[k], 1.0, 1e-6) << k;
    }
    EXPECT_NEAR(norm(e.centre - Vec3{5, -2, 1}), 0.0, 1e-6);
}

std::string shared_reference(const std::string& name) {
    return testing::shared_directory() + "/reference/ddscat/" + name;
}

MonomerSet load(const std::string& path) {
    const Aggregate a = load_aggregate(path);
    return {a.positions_cm, a.radii_cm};
}

// Shen's BAM2 targets: the header α of BAM2.16.1, and 3N − 6 contacts.
TEST(Metrics, ShenBam2Targets) {
    if (testing::shared_directory().empty()) {
        GTEST_SKIP() << "reference data ../shared/reference not found (set DUSTGROW_SHARED_DIR)";
    }
    const MonomerSet bam16 = load(shared_reference("BAM2.16.1.targ"));
    ASSERT_EQ(bam16.centres_cm.size(), 16u);
    const std::vector<double> alpha = inertia_alphas(bam16, InertiaMode::shen);
    EXPECT_NEAR(alpha[0], 1.709851, 1e-5);
    EXPECT_NEAR(alpha[1], 1.399138, 1e-5);
    EXPECT_NEAR(alpha[2], 1.266886, 1e-5);
    for (const char* name : {"BAM2.16.1.targ", "BAM2.64.1_50.targ"}) {
        const MonomerSet s = load(shared_reference(name));
        const double n = static_cast<double>(s.centres_cm.size());
        EXPECT_DOUBLE_EQ(*measure(Metric::anc, s).value, 2 * (3 * n - 6) / n) << name;
    }
}

// Ballistic hit-and-stick: ANC = 2(N − 1)/N.
TEST(Metrics, HitAndStickContacts) {
    const MonomerSet s = testing::sticking_aggregate(150, RadiusDistribution::lognormal);
    ASSERT_EQ(s.centres_cm.size(), 150u);
    EXPECT_DOUBLE_EQ(*measure(Metric::anc, s).value, 2.0 * 149.0 / 150.0);
    // And every metric is defined on it.
    for (const Metric m : all_metrics) {
        const MetricResult r = measure(m, s);
        EXPECT_TRUE(r.value) << to_string(m) << ": " << r.reason;
    }
}

TEST(Metrics, DegenerateInputs) {
    // A straight chain with centres only: α₂ + α₃ − α₁ < 0 → undefined, with a reason.
    MonomerSet chain;
    for (int k = 0; k < 10; ++k) {
        chain.centres_cm.push_back({2.0 * k, 0, 0});
        chain.radii_cm.push_back(1.0);
    }
    MetricOptions centres;
    centres.inertia = InertiaMode::centres;
    const MetricResult abc = measure(Metric::p_abc, chain, centres);
    EXPECT_FALSE(abc.value);
    EXPECT_NE(abc.reason.find("radicand"), std::string::npos) << abc.reason;
    EXPECT_TRUE(measure(Metric::p_abc, chain).value); // the self term keeps it defined
    // A coplanar layer and a collinear chain: every metric defined or explained.
    MonomerSet layer;
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) {
            layer.centres_cm.push_back({2.0 * i, 2.0 * j, 0});
            layer.radii_cm.push_back(1.0);
        }
    }
    MetricOptions fewer;
    fewer.points_fee = 512;
    for (const MonomerSet* s : {&chain, &layer}) {
        for (const Metric m : all_metrics) {
            const MetricResult r = measure(m, *s, fewer);
            EXPECT_TRUE(r.value.has_value() != !r.reason.empty() || r.estimate) << to_string(m);
            if (r.value) {
                EXPECT_TRUE(std::isfinite(*r.value)) << to_string(m);
            }
        }
    }
    EXPECT_NEAR(*measure(Metric::anc, layer).value, 2.0 * 60.0 / 36.0, 1e-12);
    // Bad input is an error naming the value.
    MonomerSet bad = touching_pair();
    bad.radii_cm[1] = -1.0;
    EXPECT_THROW(measure(Metric::anc, bad), InputError);
    bad = touching_pair();
    bad.centres_cm[0].y = std::nan("");
    EXPECT_THROW(measure(Metric::p_fes, bad), InputError);
    EXPECT_THROW(measure(Metric::anc, MonomerSet{}), InputError);
    EXPECT_THROW(parse_metric("p_xyz"), InputError);
}

// Every loop is bounded: radii 1e7 apart would need boxes down to 1e-12 cm
// inside a sphere of 1e-5 cm; the fractal dimension stops at the bound of
// sphere–box tests, undefined with the bound named, in bounded time.
TEST(Metrics, BoxCountingIsBounded) {
    const MonomerSet span{{{0, 0, 0}, {1.0000001e-5, 0, 0}}, {1e-5, 1e-12}};
    const auto start = std::chrono::steady_clock::now();
    const MetricResult r = measure(Metric::fractal_dim, span);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_FALSE(r.value.has_value());
    EXPECT_NE(r.reason.find("max_box_tests_per_level"), std::string::npos) << r.reason;
    EXPECT_LT(seconds, 30.0);
    // The estimate of the tests it would make is exact where it is small.
    EXPECT_EQ(box_tests(touching_pair(), {-1, -1, -1}, 4.0, 0), 2u);
    EXPECT_EQ(box_tests(one_sphere(), {-0.7, -1.2, -0.9}, 2.0, 1), 8u);
}

// A stop requested while a metric runs ends it with Stopped (never a result),
// for every metric that can run long.
TEST(Metrics, StopRequestsEndLongMetrics) {
    const MonomerSet set = testing::sticking_aggregate(300, RadiusDistribution::lognormal, 3);
    const StopToken stop_now([] { return true; });
    for (const Metric m :
         {Metric::anc, Metric::fractal_dim, Metric::p_fee, Metric::p_ch, Metric::p_gcs}) {
        EXPECT_THROW(compute_metric(m, set, {}, stop_now), Stopped) << to_string(m);
    }
    // Without a request: the same results as without a token.
    const StopToken never([] { return false; });
    for (const Metric m : all_metrics) {
        const MetricResult a = measure(m, set);
        const MetricResult b = compute_metric(m, set, {}, never);
        EXPECT_EQ(a.value, b.value) << to_string(m);
    }
}

// ANC on a cell grid counts exactly the pairs an all-pairs test counts.
TEST(Metrics, ContactsOnACellGridEqualAllPairs) {
    for (const RadiusDistribution d :
         {RadiusDistribution::constant, RadiusDistribution::lognormal}) {
        const MonomerSet set = testing::sticking_aggregate(200, d, 11);
        std::uint64_t brute = 0;
        for (std::size_t i = 0; i < set.radii_cm.size(); ++i) {
            for (std::size_t j = i + 1; j < set.radii_cm.size(); ++j) {
                const double reach = (set.radii_cm[i] + set.radii_cm[j]) * (1.0 + 1e-5);
                brute += norm_squared(set.centres_cm[j] - set.centres_cm[i]) <= reach * reach;
            }
        }
        const MetricResult r = measure(Metric::anc, set);
        EXPECT_EQ(*r.contacts, brute);
        EXPECT_GE(brute, set.radii_cm.size() - 1);
    }
}

// What no growth can produce: overlaps beyond 0.5 r_min, coincident centres.
TEST(Metrics, PhysicalOverlapsOnly) {
    EXPECT_NO_THROW(require_physical_overlaps(touching_pair()));
    EXPECT_NO_THROW(require_physical_overlaps(
        testing::sticking_aggregate(100, RadiusDistribution::lognormal, 2)));
    const MonomerSet coincident{{{1, 2, 3}, {5, 5, 5}, {1, 2, 3}}, {1, 1, 1}};
    try {
        require_physical_overlaps(coincident);
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.parameter(), "monomers 0 and 2");
        EXPECT_EQ(e.value(), "coincident centres");
    }
    const MonomerSet deep{{{0, 0, 0}, {1.4, 0, 0}}, {1, 1}};
    EXPECT_THROW(require_physical_overlaps(deep), InputError);
    const MonomerSet shallow{{{0, 0, 0}, {1.6, 0, 0}}, {1, 1}};
    EXPECT_NO_THROW(require_physical_overlaps(shallow));
}

} // namespace
} // namespace dustgrow
