// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// Where the batched engine's kernels run (growth/batch_collisions.hpp): how
/// to run, not what to compute; both back ends give the same bits.

#include <string>
#include <string_view>

namespace dustgrow {

enum class BatchBackend { host, cuda };
std::string_view to_string(BatchBackend backend);
/// Throws InputError naming the text and the allowed values ("host", "cuda").
BatchBackend parse_batch_backend(std::string_view text);
/// Whether this dustgrow was built with the CUDA back end and a device is
/// usable; otherwise `why` says what is missing.
bool batch_backend_available(BatchBackend backend, std::string& why);

} // namespace dustgrow
