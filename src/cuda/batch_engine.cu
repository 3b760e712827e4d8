// SPDX-License-Identifier: GPL-3.0-or-later
// The batched engine's CUDA back end (issue 17): the per-monomer kernels of
// dem/batch_kernel.hpp, the same source the host back end (BatchEngine) runs,
// one block per system, its monomers strided over the block's threads, many
// steps per launch. Built with -fmad=false (no contraction, as the C++ side's
// -ffp-contract=off), so that it can give the host back end's bits.
//
// And the placed collisions of growth/batch_collisions.hpp: the same steps
// with the event checks of growth/batch_events.hpp after each, every system
// stepped until it needs the host (an event, an energy check every 1024 steps,
// its step limit).
//
// Compiled in CI; it has not yet run on a GPU (none was lent). The collision
// batch stays on the device for a whole BatchCollisions::advance()
// (ResidentBatch, tested on the host through BatchCollisions::emulate_device());
// cuda_step() (the engine alone, for the benchmark) copies in and out per call.
#include "dustgrow/dem/batch_cuda.hpp"
#include "dustgrow/dem/batch_kernel.hpp"
#include "dustgrow/growth/batch_collisions.hpp"
#include "dustgrow/growth/batch_events.hpp"

#include <cuda_runtime.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace dustgrow {

namespace {

/// `steps` velocity-Verlet steps of system blockIdx.x (BatchEngine::step_system()).
__global__ void __launch_bounds__(batch_threads_per_block, batch_kernel_min_blocks)
    batch_steps_kernel(BatchView v, unsigned long long steps) {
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
    if (threads_per_block == 0 || threads_per_block > batch_threads_per_block) {
        return "threads per block " + std::to_string(threads_per_block) + " outside [1, " +
               std::to_string(batch_threads_per_block) + "] (the kernel's launch bound)";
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

std::vector<BatchDevice> cuda_devices(std::string& why) {
    std::vector<BatchDevice> devices;
    int count = 0;
    const cudaError_t status = cudaGetDeviceCount(&count);
    if (status != cudaSuccess) {
        why = std::string("no CUDA device: ") + cudaGetErrorString(status);
        return devices;
    }
    if (count == 0) {
        why = "no CUDA device";
    }
    static const char* hex = "0123456789abcdef";
    for (int d = 0; d < count; ++d) {
        cudaDeviceProp p{};
        if (const cudaError_t e = cudaGetDeviceProperties(&p, d); e != cudaSuccess) {
            why = "CUDA device " + std::to_string(d) + ": " + cudaGetErrorString(e);
            continue;
        }
        BatchDevice b;
        b.index = d;
        b.id = "GPU-";
        for (int k = 0; k < 16; ++k) {
            const auto byte = static_cast<unsigned char>(p.uuid.bytes[k]);
            b.id += hex[byte >> 4];
            b.id += hex[byte & 15];
        }
        b.name = p.name;
        b.memory_bytes = p.totalGlobalMem;
        b.multiprocessors = static_cast<std::uint32_t>(p.multiProcessorCount);
        b.threads_per_multiprocessor = static_cast<std::uint32_t>(p.maxThreadsPerMultiProcessor);
        b.shared_bytes_per_multiprocessor =
            static_cast<std::uint32_t>(p.sharedMemPerMultiprocessor);
        b.shared_bytes_reserved_per_block = static_cast<std::uint32_t>(p.reservedSharedMemPerBlock);
        b.registers_per_multiprocessor = static_cast<std::uint32_t>(p.regsPerMultiprocessor);
        devices.push_back(b);
    }
    return devices;
}

bool cuda_device_available(std::string& why) {
    return !cuda_devices(why).empty();
}

bool cuda_use_device(int index, std::string& why) {
    const cudaError_t status = cudaSetDevice(index);
    if (status != cudaSuccess) {
        why = "CUDA device " + std::to_string(index) + ": " + cudaGetErrorString(status);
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

/// A batch's arrays copied to the device (DeviceBuffers) and back.
class DeviceBatch {
public:
    DeviceBatch(const BatchView& host, std::size_t monomers)
        : host_(host)
        , n_(monomers)
        , b_(host.systems)
        , table_(monomers * host.slots) {
        device_ = host;
        device_.offset = buffers_.copy_in(host.offset, b_ + 1);
        for (std::size_t k = 0; k < 15; ++k) {
            *mutable_of(device_, k) = buffers_.copy_in(*mutable_of(host_, k), n_);
        }
        device_.radius_cm = buffers_.copy_in(host.radius_cm, n_);
        device_.mass_g = buffers_.copy_in(host.mass_g, n_);
        device_.inertia_g_cm2 = buffers_.copy_in(host.inertia_g_cm2, n_);
        device_.kick_linear = buffers_.copy_in(host.kick_linear, n_);
        device_.kick_angular = buffers_.copy_in(host.kick_angular, n_);
        device_.coefficients = buffers_.copy_in(host.coefficients, b_);
        device_.evaluations = buffers_.copy_in(host.evaluations, b_);
        for (int k = 0; k < 2; ++k) {
            device_.partner[k] = buffers_.copy_in(host.partner[k], table_);
            device_.distance[k] = buffers_.copy_in(host.distance[k], table_);
        }
        device_.overflow = buffers_.copy_in(host.overflow, b_);
    }
    /// Copies what the kernels change back into the host arrays.
    void copy_back() {
        for (std::size_t k = 0; k < 15; ++k) {
            buffers_.copy_out(*mutable_of(host_, k), *mutable_of(device_, k), n_);
        }
        buffers_.copy_out(host_.evaluations, device_.evaluations, b_);
        for (int k = 0; k < 2; ++k) {
            buffers_.copy_out(host_.partner[k], device_.partner[k], table_);
            buffers_.copy_out(host_.distance[k], device_.distance[k], table_);
        }
        buffers_.copy_out(host_.overflow, device_.overflow, b_);
    }
    const BatchView& device() const { return device_; }
    DeviceBuffers& buffers() { return buffers_; }

private:
    /// The 15 per-monomer arrays the steps change.
    static double** mutable_of(BatchView& v, std::size_t k) {
        double** all[] = {&v.x,  &v.y,  &v.z,  &v.vx, &v.vy, &v.vz, &v.wx, &v.wy,
                          &v.wz, &v.fx, &v.fy, &v.fz, &v.tx, &v.ty, &v.tz};
        return all[k];
    }
    DeviceBuffers buffers_;
    BatchView host_;
    BatchView device_;
    std::size_t n_, b_, table_;
};

/// A system's kinematics in its block's shared memory: 11 arrays of n
/// doubles (position, velocity, spin, radius, mass), monomer j at j − begin
/// (batch_shared_doubles_per_monomer; the launch sizes it with batch_shared_bytes()).
struct SharedKinematics {
    double* cache;
    std::uint32_t begin;
    std::uint32_t n;
    /// Radius and mass (constant over the launch).
    __device__ void load_constants(const BatchView& v, std::uint32_t i) const {
        const std::uint32_t k = i - begin;
        cache[9 * n + k] = v.radius_cm[i];
        cache[10 * n + k] = v.mass_g[i];
    }
    /// Position, velocity and spin (after each drift).
    __device__ void load_motion(const BatchView& v, std::uint32_t i) const {
        const std::uint32_t k = i - begin;
        cache[k] = v.x[i];
        cache[n + k] = v.y[i];
        cache[2 * n + k] = v.z[i];
        cache[3 * n + k] = v.vx[i];
        cache[4 * n + k] = v.vy[i];
        cache[5 * n + k] = v.vz[i];
        cache[6 * n + k] = v.wx[i];
        cache[7 * n + k] = v.wy[i];
        cache[8 * n + k] = v.wz[i];
    }
    DUSTGROW_HD Vec3 position(std::uint32_t j) const {
        const double* c = cache + (j - begin);
        return {c[0], c[n], c[2 * n]};
    }
    DUSTGROW_HD double radius(std::uint32_t j) const { return cache[9 * n + (j - begin)]; }
    DUSTGROW_HD MonomerKinematics operator()(std::uint32_t j) const {
        const double* c = cache + (j - begin);
        return {{c[0], c[n], c[2 * n]},
                {c[3 * n], c[4 * n], c[5 * n]},
                {c[6 * n], c[7 * n], c[8 * n]},
                c[9 * n],
                c[10 * n]};
    }
};

/// Systems of a collision batch (growth/batch_events.hpp), one per block,
/// each stepped while batch_collision_runs() holds for it: the host back
/// end's loop (BatchCollisions::run_kernels()) with the monomers over threads.
///
/// With `Shared`, the forces read the system's kinematics from the block's
/// copy in shared memory (SharedKinematics: 11 doubles per monomer, loaded
/// after each drift), the values of the view, so the same bits; the launch
/// gives 11 × 8 × (the largest system's monomers) bytes of it.
template <bool Shared>
__global__ void __launch_bounds__(batch_threads_per_block, batch_kernel_min_blocks)
    batch_collision_kernel(BatchView v, BatchCollisionView c) {
    extern __shared__ double cache[];
    const std::uint32_t s = blockIdx.x;
    if (s >= v.systems) {
        return;
    }
    const std::uint32_t begin = v.offset[s];
    const std::uint32_t end = v.offset[s + 1];
    const SharedKinematics shared{cache, begin, end - begin};
    if constexpr (Shared) {
        for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
            shared.load_constants(v, i);
        }
    }
    BatchCollisionState* st = c.state + s;
    bool stepped = false;
    while (true) {
        __syncthreads(); // thread 0's events of the last step are seen by all
        if (!batch_collision_runs(*st)) {
            break; // every thread reads the same state here
        }
        stepped = true;
        for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
            batch_collision_drift(v, c, s, i);
        }
        __syncthreads();
        if constexpr (Shared) {
            for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
                shared.load_motion(v, i);
            }
            __syncthreads();
            for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
                batch_monomer_forces(v, s, i, BatchHistory::table, shared);
            }
        } else {
            for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
                batch_monomer_forces(v, s, i, BatchHistory::table);
            }
        }
        __syncthreads();
        if (threadIdx.x == 0) {
            ++v.evaluations[s];
        }
        __syncthreads();
        const std::uint64_t step = st->step + 1;
        for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
            batch_collision_kick_and_check(v, c, s, i, step);
        }
        __syncthreads(); // every monomer's flags are set
        if (threadIdx.x == 0) {
            batch_collision_events(v, c, s);
        }
    }
    // E_low's parts where the host needs them (the host back end's
    // run_system(), the same kernels): every monomer's shares, then
    // each part summed by one thread in the monomers' order.
    if (stepped && batch_energy_wanted(*st)) { // the same for every thread (synced above)
        for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
            batch_monomer_energy(v, c, s, i);
        }
        __syncthreads();
        for (std::uint32_t part = threadIdx.x; part < batch_energy_parts; part += blockDim.x) {
            batch_system_energy_part(v, c, s, part);
        }
        if (threadIdx.x == 0) {
            batch_system_rounding_work(v, c, s);
        }
        if (threadIdx.x == blockDim.x - 1) { // beside thread 0's sums
            batch_relaxation_rule_inputs(v, c, s);
        }
        __syncthreads(); // W summed before the monomers' restart
        for (std::uint32_t i = begin + threadIdx.x; i < end; i += blockDim.x) {
            batch_restart_rounding_work(c, s, i);
        }
    }
}

} // namespace

std::string cuda_step(BatchEngine& engine, std::uint64_t steps, unsigned threads_per_block) {
    DeviceBatch batch(engine.view(), engine.monomers());
    if (!batch.buffers().error().empty()) {
        return batch.buffers().error();
    }
    if (std::string error = cuda_batch_steps(batch.device(), steps, threads_per_block);
        !error.empty()) {
        return error;
    }
    batch.copy_back();
    if (!batch.buffers().error().empty()) {
        return batch.buffers().error(); // a partial copy back: the caller must not use the engine
    }
    engine.count_external_steps(steps);
    return {};
}

namespace {

/// Device memory for a ResidentBatch (growth/batch_residence.hpp) on the
/// device that was this thread's current one when it was made (every call
/// makes that device current again, so a batch never meets another device's
/// pointers): the first CUDA error is kept and ends every later call.
class CudaMemory {
public:
    explicit CudaMemory(unsigned threads_per_block)
        : threads_per_block_(threads_per_block) {
        // DUSTGROW_CUDA_GLOBAL_MEMORY=1: never the shared-memory kernel (for
        // tools/gpu-check, which checks both against the host).
        const char* global = std::getenv("DUSTGROW_CUDA_GLOBAL_MEMORY");
        global_only_ = global != nullptr && std::string(global) == "1";
        note(cudaGetDevice(&device_));
    }
    void* allocate(std::size_t bytes) {
        void* device = nullptr;
        if (!on_device()) {
            return nullptr;
        }
        const cudaError_t status = cudaMalloc(&device, bytes);
        if (status != cudaSuccess) {
            note(status);
            return nullptr;
        }
        return device;
    }
    void release(void* device) {
        cudaSetDevice(device_);
        cudaFree(device);
    }
    void to_device(void* device, const void* host, std::size_t bytes) {
        if (on_device()) {
            note(cudaMemcpy(device, host, bytes, cudaMemcpyHostToDevice));
        }
    }
    void to_host(void* host, const void* device, std::size_t bytes) {
        if (on_device()) {
            note(cudaMemcpy(host, device, bytes, cudaMemcpyDeviceToHost));
        }
    }
    std::string error() const { return error_; }
    void launch(const BatchView& v, const BatchCollisionView& c, std::uint32_t largest) {
        if (v.systems == 0 || !on_device()) {
            return;
        }
        // The system in shared memory where the largest fits (0: it does not).
        const std::uint32_t bytes = batch_shared_bytes(largest);
        const unsigned threads = std::min(threads_per_block_, batch_block_threads(largest));
        if (!global_only_ && bytes != 0) {
            batch_collision_kernel<true><<<v.systems, threads, bytes>>>(v, c);
        } else {
            batch_collision_kernel<false><<<v.systems, threads>>>(v, c);
        }
        note(cudaGetLastError());
        note(cudaDeviceSynchronize());
    }
    void host_is_stale(void*, std::size_t) {}

private:
    void note(cudaError_t status) {
        if (status != cudaSuccess && error_.empty()) {
            error_ = cudaGetErrorString(status);
        }
    }
    /// No error so far, and the batch's device current.
    bool on_device() {
        if (error_.empty()) {
            note(cudaSetDevice(device_));
        }
        return error_.empty();
    }
    unsigned threads_per_block_;
    int device_ = 0;
    bool global_only_ = false;
    std::string error_;
};

} // namespace

std::uint32_t cuda_resident_blocks(std::uint32_t monomers, std::string& why) {
    const std::uint32_t bytes = batch_shared_bytes(monomers);
    const int threads = static_cast<int>(batch_block_threads(monomers));
    int blocks = 0;
    const cudaError_t status = bytes != 0
                                   ? cudaOccupancyMaxActiveBlocksPerMultiprocessor(
                                         &blocks, batch_collision_kernel<true>, threads, bytes)
                                   : cudaOccupancyMaxActiveBlocksPerMultiprocessor(
                                         &blocks, batch_collision_kernel<false>, threads, 0);
    if (status != cudaSuccess) {
        why = std::string("CUDA's occupancy calculator: ") + cudaGetErrorString(status);
        return 0;
    }
    return static_cast<std::uint32_t>(blocks);
}

std::unique_ptr<BatchResidence> cuda_residence(unsigned threads_per_block) {
    return std::make_unique<ResidentBatch<CudaMemory>>(CudaMemory(threads_per_block));
}

} // namespace dustgrow
