// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// Where the batched engine's kernels run (growth/batch_collisions.hpp): how
/// to run, not what to compute; both back ends give the same bits.

#include "dustgrow/dem/batch_device.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace dustgrow {

enum class BatchBackend { host, cuda };
std::string_view to_string(BatchBackend backend);
/// Throws InputError naming the text and the allowed values ("host", "cuda").
BatchBackend parse_batch_backend(std::string_view text);
/// Whether this dustgrow was built with the CUDA back end and a device is
/// usable; otherwise `why` says what is missing.
bool batch_backend_available(BatchBackend backend, std::string& why);

/// The GPUs the cuda back end can use in this process; empty, with `why`,
/// when there are none or this dustgrow was built without CUDA.
std::vector<BatchDevice> batch_devices(std::string& why);
/// Makes device `index` (BatchDevice::index) the one this thread's later
/// cuda back end calls run on; throws Error naming the device and CUDA's text.
void use_batch_device(int index);

/// The most threads per block of the cuda back end's collision kernel (one
/// block per system).
inline constexpr std::uint32_t batch_threads_per_block = 128;
/// The most blocks one multiprocessor holds at once (32 on every GPU CUDA 13
/// supports).
inline constexpr std::uint32_t batch_blocks_per_multiprocessor = 32;
/// Threads per block for a launch whose largest system has `largest`
/// monomers: that rounded up to a warp (32), at most batch_threads_per_block,
/// so that a small system does not leave most of its block idle (a monomer
/// per thread; the bits do not depend on it).
constexpr std::uint32_t batch_block_threads(std::uint32_t largest) {
    const std::uint32_t warps = largest / 32 + (largest % 32 != 0 ? 1u : 0u);
    return warps <= 1                              ? 32u
           : warps * 32 >= batch_threads_per_block ? batch_threads_per_block
                                                   : warps * 32;
}
/// Device memory one system of `monomers` takes on the cuda back end (what
/// its copy of the batch allocates: the per-monomer arrays, the 16-slot
/// history tables, the per-system records), in bytes.
std::uint64_t batch_device_bytes(std::uint32_t monomers);
/// The tasks a GPU worker holds in flight unless told (campaign run --gpu):
/// one wave of resident blocks (multiprocessors × the blocks of
/// batch_block_threads(monomers) threads each holds, one block per system,
/// at most batch_blocks_per_multiprocessor) — more only wait in line on the device —
/// and never more systems of `monomers` (the campaign's largest N) than fill
/// half the device's memory; at least 1, at most 100000.
std::uint32_t default_in_flight(const BatchDevice& device, std::uint32_t monomers);

} // namespace dustgrow
