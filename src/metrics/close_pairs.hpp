// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// Pairs of monomers closer than a given reach, found on a cell grid: linear in
// N for aggregates (a monomer has a bounded number of neighbours), where
// testing all pairs would be quadratic.

#include "dustgrow/core/stop.hpp"
#include "dustgrow/metrics/metrics.hpp"

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace dustgrow::metrics_detail {

struct Cell {
    std::int64_t x, y, z;
    bool operator==(const Cell& o) const { return x == o.x && y == o.y && z == o.z; }
};

struct CellHash {
    std::size_t operator()(const Cell& c) const {
        std::uint64_t h = static_cast<std::uint64_t>(c.x) * 0x9E3779B97F4A7C15ULL;
        h ^= static_cast<std::uint64_t>(c.y) + 0xBF58476D1CE4E5B9ULL + (h << 6) + (h >> 2);
        h ^= static_cast<std::uint64_t>(c.z) + 0x94D049BB133111EBULL + (h << 6) + (h >> 2);
        return static_cast<std::size_t>(h);
    }
};

/// Calls visit(i, j, d²) for every pair i < j whose centres are closer than
/// `cell_cm` (and for some farther ones: the caller applies its own test),
/// each pair once, in an order that depends on the input only.
template <class Visit>
void for_each_close_pair(const MonomerSet& set, double cell_cm, Visit&& visit,
                         const StopToken& stop) {
    const std::size_t n = set.centres_cm.size();
    const auto cell_of = [&](const Vec3& p) {
        return Cell{static_cast<std::int64_t>(std::floor(p.x / cell_cm)),
                    static_cast<std::int64_t>(std::floor(p.y / cell_cm)),
                    static_cast<std::int64_t>(std::floor(p.z / cell_cm))};
    };
    std::unordered_map<Cell, std::vector<std::uint32_t>, CellHash> cells;
    cells.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        cells[cell_of(set.centres_cm[i])].push_back(static_cast<std::uint32_t>(i));
    }
    std::uint64_t polls = 0;
    for (std::size_t i = 0; i < n; ++i) {
        stop.check_every(polls, 256);
        const Cell home = cell_of(set.centres_cm[i]);
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
            for (std::int64_t dy = -1; dy <= 1; ++dy) {
                for (std::int64_t dz = -1; dz <= 1; ++dz) {
                    const auto found = cells.find({home.x + dx, home.y + dy, home.z + dz});
                    if (found == cells.end()) {
                        continue;
                    }
                    for (const std::uint32_t j : found->second) {
                        if (j > i) {
                            visit(i, static_cast<std::size_t>(j),
                                  norm_squared(set.centres_cm[j] - set.centres_cm[i]));
                        }
                    }
                }
            }
        }
    }
}

} // namespace dustgrow::metrics_detail
