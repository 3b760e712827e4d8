// SPDX-License-Identifier: GPL-3.0-or-later
// portable_log() (core/portable_log.hpp): the batched engine's logarithm,
// built from basic operations so that the host and the GPU give the same
// bits. Measured here against glibc's log, which is correctly rounded to
// within a fraction of a unit in the last place.
#include "dustgrow/core/portable_log.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace dustgrow {
namespace {

/// Units in the last place between two finite doubles of one sign.
std::uint64_t ulps_between(double a, double b) {
    if (a == b) {
        return 0;
    }
    const auto ordered = [](double v) {
        const auto bits = std::bit_cast<std::int64_t>(v);
        return bits < 0 ? std::numeric_limits<std::int64_t>::min() - bits : bits;
    };
    const std::int64_t x = ordered(a);
    const std::int64_t y = ordered(b);
    return x > y ? static_cast<std::uint64_t>(x - y) : static_cast<std::uint64_t>(y - x);
}

TEST(PortableLog, SpecialValuesAreThoseOfTheLogarithm) {
    EXPECT_EQ(portable_log(1.0), 0.0);
    EXPECT_FALSE(std::signbit(portable_log(1.0)));
    EXPECT_EQ(portable_log(0.0), -std::numeric_limits<double>::infinity());
    EXPECT_EQ(portable_log(-0.0), -std::numeric_limits<double>::infinity());
    EXPECT_TRUE(std::isnan(portable_log(-1.0)));
    EXPECT_TRUE(std::isnan(portable_log(std::numeric_limits<double>::quiet_NaN())));
    EXPECT_EQ(portable_log(std::numeric_limits<double>::infinity()),
              std::numeric_limits<double>::infinity());
    // The smallest subnormal: ln(2^-1074) = -1074 ln 2.
    EXPECT_LE(ulps_between(portable_log(std::numeric_limits<double>::denorm_min()),
                           -1074.0 * std::log(2.0)),
              1u);
    EXPECT_LE(ulps_between(portable_log(std::numeric_limits<double>::max()),
                           std::log(std::numeric_limits<double>::max())),
              1u);
}

TEST(PortableLog, IsWithinOneUnitInTheLastPlaceOfGlibc) {
    std::mt19937_64 generator(20261217);
    std::uniform_real_distribution<double> exponent(-300.0, 300.0);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::uint64_t worst = 0;
    std::uint64_t differ = 0;
    constexpr int samples = 400000;
    for (int k = 0; k < samples; ++k) {
        // A third over the whole range, a third over (0, 1] (vdw_bracket's
        // arguments lie in (0, 0.875]), a third within 1e-3 of 1 (where the
        // result is small and relative accuracy is hardest).
        double x = 0.0;
        switch (k % 3) {
        case 0:
            x = std::pow(10.0, exponent(generator));
            break;
        case 1:
            x = unit(generator);
            break;
        default:
            x = 1.0 + 2e-3 * (unit(generator) - 0.5);
            break;
        }
        if (!(x > 0.0)) {
            continue;
        }
        const std::uint64_t ulps = ulps_between(portable_log(x), std::log(x));
        worst = std::max(worst, ulps);
        differ += ulps != 0 ? 1u : 0u;
    }
    EXPECT_LE(worst, 1u) << "largest difference from glibc";
    // Not a bound of the method, a measurement: glibc and this agree on
    // nearly every value (what differs are ties within one ulp).
    EXPECT_LT(differ, samples / 20) << differ << " of " << samples << " differ by one ulp";
}

TEST(PortableLog, MatchesAtPowersOfTwoAndAcrossTheReductionBoundary) {
    for (int e = -1070; e <= 1020; e += 7) {
        const double x = std::ldexp(1.0, e);
        EXPECT_LE(ulps_between(portable_log(x), std::log(x)), 1u) << "2^" << e;
    }
    // m = √½ is where the reduction switches from m to 2m: both sides of it.
    const double root_half = 0x1.6a09e667f3bcdp-1;
    for (double x : {std::nextafter(root_half, 0.0), root_half, std::nextafter(root_half, 1.0),
                     std::nextafter(1.0, 0.0), std::nextafter(1.0, 2.0)}) {
        EXPECT_LE(ulps_between(portable_log(x), std::log(x)), 1u) << x;
    }
}

} // namespace
} // namespace dustgrow
