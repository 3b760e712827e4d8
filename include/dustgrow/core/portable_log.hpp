// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The natural logarithm from IEEE-754 basic operations only, for the
/// batched engine's E_low (issue 17): glibc's log and CUDA's give different
/// last bits, so a value that must be the same on the host and on the GPU
/// cannot come from either library. portable_log() uses + − × ÷ (correctly
/// rounded on both sides; the project compiles without contraction:
/// -ffp-contract=off for C++, -fmad=false for nvcc) and frexp (exact), so
/// it gives the same bits wherever it runs. Its error is under one unit in
/// the last place (tests/unit/test_portable_log.cpp measures it against
/// glibc).
///
/// The method (standard, written here from the mathematics): x = 2^e m with
/// m in [√½, √2), f = m − 1 (exact, Sterbenz), s = f/(2 + f), so that
///   ln m = 2 atanh s = f − f²/2 + s (f²/2 + R),  R = Σ_{k≥1} 2 s^{2k}/(2k+1)
/// (|s| ≤ 0.1716, s² ≤ 0.0295: ten terms leave a truncation below 2^-57 of
/// the result), and ln x = e ln 2 + ln m with ln 2 split in two so that
/// e · ln2_hi is exact.

#include "dustgrow/core/host_device.hpp"

#include <cmath>

namespace dustgrow {

DUSTGROW_HD inline double portable_log(double x) {
    if (!(x > 0.0)) {
        return x == 0.0 ? -static_cast<double>(INFINITY) : static_cast<double>(NAN);
    }
    if (x == static_cast<double>(INFINITY)) {
        return x;
    }
    int e = 0;
#if defined(__CUDA_ARCH__)
    double m = ::frexp(x, &e); // m in [0.5, 1)
#else
    double m = std::frexp(x, &e); // m in [0.5, 1)
#endif
    if (m < 0x1.6a09e667f3bcdp-1) { // √½, rounded to nearest
        m = m + m;
        e -= 1;
    }
    const double f = m - 1.0;
    const double s = f / (2.0 + f);
    const double z = s * s;
    // 2/(2k+1) for k = 1 … 10, rounded as the expressions round at run time.
    constexpr double coefficient[10] = {2.0 / 3,  2.0 / 5,  2.0 / 7,  2.0 / 9,  2.0 / 11,
                                        2.0 / 13, 2.0 / 15, 2.0 / 17, 2.0 / 19, 2.0 / 21};
    double r = coefficient[9];
    for (int k = 8; k >= 0; --k) {
        r = coefficient[k] + z * r;
    }
    r = z * r; // R
    const double half_f_squared = 0.5 * f * f;
    constexpr double ln2_hi = 0x1.62e42p-1;          // 21 significant bits: e · ln2_hi is exact
    constexpr double ln2_lo = 0x1.fdf473de6af28p-22; // ln 2 − ln2_hi, rounded
    const double exponent = static_cast<double>(e);
    return exponent * ln2_hi +
           (f - (half_f_squared - (s * (half_f_squared + r) + exponent * ln2_lo)));
}

} // namespace dustgrow
