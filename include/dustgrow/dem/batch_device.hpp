// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// A GPU the batched engine can run on (dem/batch_cuda.hpp lists them;
/// growth/batch_backend.hpp hands them to the layers above): plain data, so
/// that code built without CUDA can hold and test it.

#include <cstdint>
#include <string>

namespace dustgrow {

struct BatchDevice {
    int index = 0;  ///< CUDA's ordinal in this process (after CUDA_VISIBLE_DEVICES)
    std::string id; ///< "GPU-" and the 32 hex digits of its UUID: the same in every process
    std::string name;
    std::uint64_t memory_bytes = 0;
    std::uint32_t multiprocessors = 0;
    std::uint32_t threads_per_multiprocessor = 0;
    /// What else bounds the blocks a multiprocessor holds at once (0:
    /// unknown, no bound): its shared memory and what CUDA reserves of it per
    /// block, and its registers (the kernels' own count needs a CUDA context
    /// on the device, which the ranks that list their GPUs must not open, so
    /// the plan takes their launch bound's: batch_kernel_registers).
    std::uint32_t shared_bytes_per_multiprocessor = 0;
    std::uint32_t shared_bytes_reserved_per_block = 0;
    std::uint32_t registers_per_multiprocessor = 0;
};

} // namespace dustgrow
