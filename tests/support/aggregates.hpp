// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// Aggregates for metric tests and benchmarks.

#include "dustgrow/growth/growth.hpp"
#include "dustgrow/metrics/metrics.hpp"

#include <cstdint>

namespace dustgrow::testing {

/// The monomers of a particle state, as the metrics take them.
inline MonomerSet monomers_of(const ParticleState& particles) {
    MonomerSet s;
    for (std::size_t i = 0; i < particles.size(); ++i) {
        s.centres_cm.push_back(particles.position(i));
        s.radii_cm.push_back(particles.radius_cm[i]);
    }
    return s;
}

/// An unrelaxed ballistic (sequential sticking) aggregate of n monomers.
inline MonomerSet sticking_aggregate(std::uint32_t n, RadiusDistribution distribution,
                                     std::uint64_t seed = 1) {
    GrowthParameters p;
    p.method = GrowthMethod::sticking;
    p.distribution = distribution;
    p.n_monomers = n;
    p.seed = seed;
    p.relax = false;
    GrowthState state = start_growth(p);
    continue_growth(state, {});
    return monomers_of(state.particles);
}

} // namespace dustgrow::testing
