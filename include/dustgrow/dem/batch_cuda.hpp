// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The batched engine's CUDA back end (src/cuda/batch_engine.cu), built only
/// where CMake finds nvcc (DUSTGROW_HAVE_CUDA).

#include "dustgrow/dem/batch_device.hpp"
#include "dustgrow/dem/batch_engine.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace dustgrow {

/// Whether a usable CUDA device is present; otherwise `why` says what is missing.
bool cuda_device_available(std::string& why);

/// The CUDA devices this process sees (empty, with `why`, when none).
std::vector<BatchDevice> cuda_devices(std::string& why);

/// Makes device `index` (of cuda_devices()) this thread's device for every
/// later launch; false, with CUDA's text in `why`, when it cannot.
bool cuda_use_device(int index, std::string& why);

/// Advances every system of `engine` by `steps` steps on the GPU: the batch is
/// copied to the device, stepped there (one block of `threads_per_block`
/// threads per system, at most batch_threads_per_block, all steps in one
/// launch) and copied back into `engine`. Returns empty, or CUDA's error
/// text: then the engine's state may be partly copied back and must not be
/// used.
std::string cuda_step(BatchEngine& engine, std::uint64_t steps, unsigned threads_per_block = 128);

/// CUDA's occupancy calculator for the collision kernel as a launch of
/// systems of `monomers` takes it (batch_block_threads() threads,
/// batch_shared_bytes() of shared memory) on this thread's device: the blocks
/// one multiprocessor holds at once, with the kernel's real register count
/// (opens a CUDA context). 0, with CUDA's text in `why`, when it cannot say.
std::uint32_t cuda_resident_blocks(std::uint32_t monomers, std::string& why);

} // namespace dustgrow
