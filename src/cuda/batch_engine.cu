// SPDX-License-Identifier: GPL-3.0-or-later
// The batched engine's CUDA back end (issue 17): the per-monomer kernels of
// dem/batch_kernel.hpp, the same source the host back end (BatchEngine) runs,
// one block per system, its monomers strided over the block's threads, many
// steps per launch. Built with -fmad=false (no contraction, as the C++ side's
// -ffp-contract=off), so that it can give the host back end's bits.
//
// Compiled in CI; it has not yet run on a GPU (none was lent), and no device
// memory mirror of BatchEngine exists yet.
#include "dustgrow/dem/batch_cuda.hpp"
#include "dustgrow/dem/batch_kernel.hpp"

#include <cuda_runtime.h>

#include <string>
#include <vector>

namespace dustgrow {

namespace {

/// `steps` velocity-Verlet steps of system blockIdx.x (BatchEngine::step_system()).
__global__ void batch_steps_kernel(BatchView v, unsigned long long steps) {
    const std::uint32_t s = blockIdx.x;
    if (s >= v.systems) {
        return;
    }
    const std::uint32_t begin = v.offset[s];
    const std::uint32_t end = v.offset[s + 1];
    for (unsigned long long k = 0; k < steps; ++k) {
        for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
            batch_half_kick(v, i);
            batch_drift(v, s, i);
        }
        __syncthreads(); // every position of the system moved
        for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
            batch_monomer_forces(v, s, i, BatchHistory::table);
        }
        __syncthreads(); // every force evaluated, every history entry written
        if (threadIdx.x == 0) {
            ++v.evaluations[s];
        }
        for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
            batch_half_kick(v, i);
        }
        __syncthreads(); // the parity and the velocities, before the next step
    }
}

} // namespace

/// Launches `steps` steps of every system of a view into device memory and
/// waits for them; returns CUDA's error text, or empty.
std::string cuda_batch_steps(const BatchView& device_view, unsigned long long steps,
                             unsigned threads_per_block) {
    if (device_view.systems == 0 || steps == 0) {
        return {};
    }
    batch_steps_kernel<<<device_view.systems, threads_per_block>>>(device_view, steps);
    cudaError_t status = cudaGetLastError();
    if (status == cudaSuccess) {
        status = cudaDeviceSynchronize();
    }
    return status == cudaSuccess ? std::string() : std::string(cudaGetErrorString(status));
}

} // namespace dustgrow

namespace dustgrow {

bool cuda_device_available(std::string& why) {
    int devices = 0;
    const cudaError_t status = cudaGetDeviceCount(&devices);
    if (status != cudaSuccess) {
        why = std::string("no CUDA device: ") + cudaGetErrorString(status);
        return false;
    }
    if (devices == 0) {
        why = "no CUDA device";
        return false;
    }
    return true;
}

namespace {

/// Device copies of a batch's arrays, freed on every path.
class DeviceBuffers {
public:
    ~DeviceBuffers() {
        for (void* p : owned_) {
            cudaFree(p);
        }
    }
    /// A device copy of `count` elements at `host` (none if count is 0).
    template <class T>
    T* copy_in(const T* host, std::size_t count) {
        if (!error_.empty() || count == 0) {
            return nullptr;
        }
        void* device = nullptr;
        cudaError_t status = cudaMalloc(&device, count * sizeof(T));
        if (status == cudaSuccess) {
            owned_.push_back(device);
            status = cudaMemcpy(device, host, count * sizeof(T), cudaMemcpyHostToDevice);
        }
        note(status);
        return static_cast<T*>(device);
    }
    template <class T>
    void copy_out(T* host, const T* device, std::size_t count) {
        if (error_.empty() && count != 0) {
            note(cudaMemcpy(host, device, count * sizeof(T), cudaMemcpyDeviceToHost));
        }
    }
    void note(cudaError_t status) {
        if (status != cudaSuccess && error_.empty()) {
            error_ = cudaGetErrorString(status);
        }
    }
    const std::string& error() const { return error_; }

private:
    std::vector<void*> owned_;
    std::string error_;
};

} // namespace

std::string cuda_step(BatchEngine& engine, std::uint64_t steps, unsigned threads_per_block) {
    const BatchView host = engine.view();
    const std::size_t n = engine.monomers();
    const std::size_t b = host.systems;
    const std::size_t table = n * engine.slots();
    DeviceBuffers buffers;
    BatchView device = host;
    device.offset = buffers.copy_in(host.offset, b + 1);
    double* const* host_mutable[] = {&host.x,  &host.y,  &host.z,  &host.vx, &host.vy,
                                     &host.vz, &host.wx, &host.wy, &host.wz, &host.fx,
                                     &host.fy, &host.fz, &host.tx, &host.ty, &host.tz};
    double** device_mutable[] = {&device.x,  &device.y,  &device.z,  &device.vx, &device.vy,
                                 &device.vz, &device.wx, &device.wy, &device.wz, &device.fx,
                                 &device.fy, &device.fz, &device.tx, &device.ty, &device.tz};
    for (std::size_t k = 0; k < 15; ++k) {
        *device_mutable[k] = buffers.copy_in(*host_mutable[k], n);
    }
    device.radius_cm = buffers.copy_in(host.radius_cm, n);
    device.mass_g = buffers.copy_in(host.mass_g, n);
    device.kick_linear = buffers.copy_in(host.kick_linear, n);
    device.kick_angular = buffers.copy_in(host.kick_angular, n);
    device.coefficients = buffers.copy_in(host.coefficients, b);
    device.evaluations = buffers.copy_in(host.evaluations, b);
    for (int k = 0; k < 2; ++k) {
        device.partner[k] = buffers.copy_in(host.partner[k], table);
        device.distance[k] = buffers.copy_in(host.distance[k], table);
    }
    device.overflow = buffers.copy_in(host.overflow, b);
    if (!buffers.error().empty()) {
        return buffers.error();
    }
    if (std::string error = cuda_batch_steps(device, steps, threads_per_block); !error.empty()) {
        return error;
    }
    for (std::size_t k = 0; k < 15; ++k) {
        buffers.copy_out(*host_mutable[k], *device_mutable[k], n);
    }
    buffers.copy_out(host.evaluations, device.evaluations, b);
    for (int k = 0; k < 2; ++k) {
        buffers.copy_out(host.partner[k], device.partner[k], table);
        buffers.copy_out(host.distance[k], device.distance[k], table);
    }
    buffers.copy_out(host.overflow, device.overflow, b);
    if (!buffers.error().empty()) {
        return buffers.error(); // a partial copy back: the caller must not use the engine
    }
    engine.count_external_steps(steps);
    return {};
}

} // namespace dustgrow
