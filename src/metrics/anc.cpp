// SPDX-License-Identifier: GPL-3.0-or-later
// metrics.md §1: average number of contacts.
#include "close_pairs.hpp"

#include <algorithm>

namespace dustgrow {

MetricResult average_number_of_contacts(const MonomerSet& set, double tolerance,
                                        const StopToken& stop) {
    const std::size_t n = set.centres_cm.size();
    const double r_max = *std::max_element(set.radii_cm.begin(), set.radii_cm.end());
    std::uint64_t contacts = 0;
    // Every contact is within the largest reach, 2 r_max (1 + tol): one cell.
    metrics_detail::for_each_close_pair(
        set, 2.0 * r_max * (1.0 + tolerance),
        [&](std::size_t i, std::size_t j, double distance_squared) {
            // |xᵢ − xⱼ| ≤ rᵢ + rⱼ, with a relative tolerance for touching
            // spheres stored with rounding (tangent sticking, DDSCAT files).
            const double reach = (set.radii_cm[i] + set.radii_cm[j]) * (1.0 + tolerance);
            contacts += distance_squared <= reach * reach;
        },
        stop);
    MetricResult r;
    r.value = 2.0 * static_cast<double>(contacts) / static_cast<double>(n);
    r.contacts = contacts;
    return r;
}

} // namespace dustgrow
