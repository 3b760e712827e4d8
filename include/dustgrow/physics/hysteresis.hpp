// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstdint>

namespace dustgrow {

/// The loading/unloading switch of the contact spring (physics.md §3.2).
enum class Hysteresis : std::uint8_t {
    /// The default: the loading surplus k_in − k_out is limited to what stops
    /// the approach within one step, so resting contacts do not chatter.
    clamped,
    /// The paper's switch stepped literally (k_in whenever d < d_prev); kept
    /// so that the accuracy report can measure what the clamp changes.
    literal,
};

} // namespace dustgrow
