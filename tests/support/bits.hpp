// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// Bit-for-bit comparisons of particle states, the scale of a round-off
// comparison of forces, and force-loop options that make the chunks and
// threads take part even for small N.
#include "dustgrow/dem/force_loop.hpp"
#include "dustgrow/dem/particles.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <cstring>
#include <vector>

namespace dustgrow::testing {

inline bool same_bits(const AlignedVector& a, const AlignedVector& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

inline bool same_forces(const ParticleState& a, const ParticleState& b) {
    return same_bits(a.fx, b.fx) && same_bits(a.fy, b.fy) && same_bits(a.fz, b.fz) &&
           same_bits(a.tx, b.tx) && same_bits(a.ty, b.ty) && same_bits(a.tz, b.tz);
}

/// Each monomer's sums of the magnitudes of its pair terms (force, torque),
/// every pair from its current distance: the scale of the round-off by which
/// two summations of its force and torque in different orders may differ.
struct TermScales {
    std::vector<double> force, torque;
    std::size_t near_pairs = 0;
};

inline TermScales term_scales(const ParticleState& s, const PairCoefficients& c) {
    TermScales out;
    out.force.assign(s.size(), 0.0);
    out.torque.assign(s.size(), 0.0);
    for (std::size_t a = 0; a < s.size(); ++a) {
        for (std::size_t b = a + 1; b < s.size(); ++b) {
            const double d = norm(s.position(b) - s.position(a));
            const PairForces f = pair_forces(s.kinematics(a), s.kinematics(b), d, c);
            out.force[a] += norm(f.force_on_a_dyn);
            out.force[b] += norm(f.force_on_a_dyn);
            out.torque[a] += norm(f.torque_on_a_dyn_cm);
            out.torque[b] += norm(f.torque_on_b_dyn_cm);
            out.near_pairs += d < s.radius_cm[a] + s.radius_cm[b] + c.h_min_cm;
        }
    }
    return out;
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
