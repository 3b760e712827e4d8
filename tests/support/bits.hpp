// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// Bit-for-bit comparisons of particle states, and force-loop options that
// make the chunks and threads take part even for small N.
#include "dustgrow/dem/force_loop.hpp"
#include "dustgrow/dem/particles.hpp"

#include <cstring>

namespace dustgrow::testing {

inline bool same_bits(const AlignedVector& a, const AlignedVector& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

inline bool same_forces(const ParticleState& a, const ParticleState& b) {
    return same_bits(a.fx, b.fx) && same_bits(a.fy, b.fy) && same_bits(a.fz, b.fz) &&
           same_bits(a.tx, b.tx) && same_bits(a.ty, b.ty) && same_bits(a.tz, b.tz);
}

/// Small chunks and threads at any size, so the chunked reduction and the
/// threads really take part even at N = 50.
inline ForceLoopOptions forced_parallel(int threads) {
    ForceLoopOptions o;
    o.threads = threads;
    o.pairs_per_chunk = 32;
    o.max_chunks = 64;
    o.min_pairs_for_threads = 0;
    return o;
}

} // namespace dustgrow::testing
