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
/// The kernels' launch bound (`__launch_bounds__(batch_threads_per_block,
/// batch_kernel_min_blocks)` in cuda/batch_engine.cu): ptxas keeps a thread's
/// registers within what lets this many blocks of batch_threads_per_block
/// threads share a multiprocessor's 65536 registers (sm_90; spilling rather
/// than exceeding it). At 3 the bound does not bind today (the collision
/// kernels take 142 and 144 registers, no spills; at 4 ptxas spills).
inline constexpr std::uint32_t batch_kernel_min_blocks = 3;
/// The most registers a thread of those kernels takes, by that bound:
/// 65536 / (128 × 3) = 170, allocated by eights. Known without a CUDA
/// context, so the ranks that only list their GPUs can plan with it.
inline constexpr std::uint32_t batch_kernel_registers =
    65536 / (batch_threads_per_block * batch_kernel_min_blocks) / 8 * 8;
static_assert(batch_kernel_registers == 168);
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
/// Doubles per monomer of a system's kinematics in its block's shared memory
/// (position, velocity, spin, radius, mass; the CUDA kernel's SharedKinematics).
inline constexpr std::uint32_t batch_shared_doubles_per_monomer = 11;
/// The most shared memory a block takes without opting in to more.
inline constexpr std::uint32_t batch_shared_bytes_limit = 48 * 1024;
/// Shared memory per block of a launch whose largest system has `largest`
/// monomers: its kinematics where they fit in batch_shared_bytes_limit (N ≤
/// 558), else 0 (the kernel then reads global memory only).
constexpr std::uint32_t batch_shared_bytes(std::uint32_t largest) {
    const std::uint64_t bytes =
        std::uint64_t{batch_shared_doubles_per_monomer} * sizeof(double) * largest;
    return bytes <= batch_shared_bytes_limit ? static_cast<std::uint32_t>(bytes) : 0u;
}
/// Blocks of the collision kernel one multiprocessor of `device` holds at
/// once for systems of `monomers`: the least of batch_blocks_per_multiprocessor
/// and what its threads, its registers (batch_kernel_registers per thread,
/// whole warps) and its shared memory (batch_shared_bytes() and CUDA's
/// reservation per block) allow; a bound the device does not state is not
/// applied. At least 1. (Where the kernels take fewer registers than their
/// bound this can be below what CUDA's occupancy calculator says, never
/// above it: tools/gpu-check prints both.)
std::uint32_t batch_resident_blocks(const BatchDevice& device, std::uint32_t monomers);
/// Device memory one system of `monomers` takes on the cuda back end (what
/// its copy of the batch allocates: the per-monomer arrays, the 16-slot
/// history tables, the per-system records), in bytes.
std::uint64_t batch_device_bytes(std::uint32_t monomers);
/// The tasks a GPU worker holds in flight unless told (campaign run --gpu):
/// one wave of resident blocks (multiprocessors × batch_resident_blocks(),
/// one block per system) — more only wait in line on the device —
/// and never more systems of `monomers` (the campaign's largest N) than fill
/// half the device's memory; at least 1, at most 100000.
std::uint32_t default_in_flight(const BatchDevice& device, std::uint32_t monomers);

} // namespace dustgrow
