// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The contact graph's signature, which the early end rules compare between
/// checks: a hash of the sorted pair list (a < b), seeded with its length,
/// written once for contact_graph_signature() (settling.hpp, a ContactList)
/// and the batched engine's history table (batch_events.hpp).

#include "dustgrow/core/host_device.hpp"

#include <cstdint>

namespace dustgrow {

DUSTGROW_HD inline std::uint64_t graph_signature_start(std::uint64_t pairs) {
    return 0xcbf29ce484222325ULL ^ pairs;
}

/// The signature after pair (a, b), the next in the sorted list.
DUSTGROW_HD inline std::uint64_t graph_signature_add(std::uint64_t signature, std::uint32_t a,
                                                     std::uint32_t b) {
    return (signature ^ ((static_cast<std::uint64_t>(a) << 32) | b)) * 0x100000001b3ULL;
}

} // namespace dustgrow
