// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// Where a collision batch lives while a back end other than the host loop
/// runs it (issue 17): a copy of the whole batch in that back end's memory,
/// uploaded once at the start of BatchCollisions::advance() and downloaded
/// once at its end. Between the launches of one advance() (one per energy
/// check, every 1024 steps) only the systems' records (BatchCollisionState,
/// the overflow flags) travel, and a system's arrays come back only when the
/// host reads them (its end, a failure's words, a relaxation's checkpoint):
/// BatchCollisions::host_current().
///
/// The logic is one template over the memory it lives in, so that what the
/// CUDA back end does with device memory (src/cuda/batch_engine.cu) is tested
/// here with host memory (BatchCollisions::emulate_device()), where the
/// host's arrays are poisoned whenever the copy is ahead of them: a read the
/// residence did not make current shows up as NaN or a lost contact.

#include "dustgrow/dem/batch_kernel.hpp"
#include "dustgrow/growth/batch_events.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace dustgrow {

class BatchResidence {
public:
    virtual ~BatchResidence() = default;
    /// The whole batch into the residence (its arrays allocated or grown as
    /// needed; a smaller batch reuses them). Returns empty, or the error.
    virtual std::string upload(const BatchView& host, const BatchCollisionView& collisions,
                               std::uint32_t monomers) = 0;
    /// The records in, the kernels until every system needs the host, the
    /// records and the overflow flags back. The host's arrays are then stale.
    virtual std::string run() = 0;
    /// System s's arrays (what the kernels change) back into the host's.
    virtual std::string download_system(std::uint32_t s) = 0;
    /// Every system's arrays back.
    virtual std::string download() = 0;
};

/// The residence over a memory (Memory's members: `void* allocate(size_t)`
/// (nullptr on failure, with error() set), `void release(void*)`,
/// `void to_device(void*, const void*, size_t)`, `void to_host(void*, const
/// void*, size_t)`, `std::string error() const` (the first failure, sticky),
/// `void launch(const BatchView&, const BatchCollisionView&, std::uint32_t
/// largest)` (the kernels on the resident batch until every system needs the
/// host; `largest`: the monomers of its largest system), and
/// `void host_is_stale(void* host, size_t bytes)` (nothing for a device; the
/// emulation poisons the bytes)).
template <class Memory>
class ResidentBatch final : public BatchResidence {
public:
    explicit ResidentBatch(Memory memory)
        : memory_(std::move(memory)) {}
    ~ResidentBatch() override {
        for (Buffer& b : buffers_) {
            if (b.device != nullptr) {
                memory_.release(b.device);
            }
        }
    }
    ResidentBatch(const ResidentBatch&) = delete;
    ResidentBatch& operator=(const ResidentBatch&) = delete;

    std::string upload(const BatchView& host, const BatchCollisionView& collisions,
                       std::uint32_t monomers) override {
        host_ = host;
        host_collisions_ = collisions;
        device_ = host;
        device_collisions_ = collisions;
        offset_.assign(host.offset, host.offset + host.systems + 1);
        monomers_ = monomers;
        largest_ = 0;
        for (std::uint32_t s = 0; s < host.systems; ++s) {
            largest_ = std::max(largest_, offset_[s + 1] - offset_[s]);
        }
        fields_.clear();
        each_field(device_, device_collisions_,
                   [this](auto*& pointer, Extent extent, bool changes, bool scratch) {
                       using T = std::remove_cv_t<std::remove_reference_t<decltype(*pointer)>>;
                       fields_.push_back(
                           {const_cast<T*>(pointer), nullptr, sizeof(T), extent, changes, scratch});
                   });
        if (buffers_.size() < fields_.size()) {
            buffers_.resize(fields_.size());
        }
        for (std::size_t k = 0; k < fields_.size(); ++k) {
            Field& f = fields_[k];
            Buffer& b = buffers_[k];
            const std::size_t bytes = f.element * count(f.extent);
            if (bytes > b.capacity) {
                if (b.device != nullptr) {
                    memory_.release(b.device);
                    b.device = nullptr;
                }
                b.capacity = 0;
                const std::size_t grown = bytes + bytes / 2; // room for a batch that grows
                b.device = memory_.allocate(grown);
                if (b.device == nullptr) {
                    return memory_.error();
                }
                b.capacity = grown;
            }
            if (bytes != 0 && !f.scratch) { // scratch is written before it is read
                memory_.to_device(b.device, f.host, bytes);
            }
            f.device = b.device;
        }
        std::size_t next = 0;
        each_field(device_, device_collisions_, [&](auto*& pointer, Extent, bool, bool) {
            using T = std::remove_reference_t<decltype(*pointer)>;
            pointer = static_cast<T*>(fields_[next++].device);
        });
        if (!memory_.error().empty()) {
            return memory_.error();
        }
        stale_host();
        return memory_.error();
    }

    std::string run() override {
        const std::size_t records = sizeof(BatchCollisionState) * host_.systems;
        memory_.to_device(device_collisions_.state, host_collisions_.state, records);
        memory_.launch(device_, device_collisions_, largest_);
        memory_.to_host(host_collisions_.state, device_collisions_.state, records);
        memory_.to_host(host_.overflow, device_.overflow, sizeof(std::uint32_t) * host_.systems);
        stale_host();
        return memory_.error();
    }

    std::string download_system(std::uint32_t s) override {
        for (const Field& f : fields_) {
            if (!comes_back(f)) {
                continue;
            }
            std::size_t first = 0;
            std::size_t last = 0;
            switch (f.extent) {
            case Extent::monomers:
                first = offset_[s];
                last = offset_[s + 1];
                break;
            case Extent::table:
                first = std::size_t{offset_[s]} * host_.slots;
                last = std::size_t{offset_[s + 1]} * host_.slots;
                break;
            default: // per system
                first = s;
                last = s + 1;
                break;
            }
            if (last > first) {
                memory_.to_host(static_cast<char*>(f.host) + first * f.element,
                                static_cast<const char*>(f.device) + first * f.element,
                                (last - first) * f.element);
            }
        }
        return memory_.error();
    }

    std::string download() override {
        for (const Field& f : fields_) {
            if (comes_back(f)) {
                const std::size_t bytes = f.element * count(f.extent);
                if (bytes != 0) {
                    memory_.to_host(f.host, f.device, bytes);
                }
            }
        }
        return memory_.error();
    }

private:
    enum class Extent { monomers, table, systems, offsets, records, overflow };
    struct Field {
        void* host;          ///< the host's array
        void* device;        ///< its copy in the residence
        std::size_t element; ///< bytes per element
        Extent extent;
        bool changes; ///< the kernels write it (else uploaded only)
        /// Meaningful only within a step or a pause (the drift's errors,
        /// E_low's shares), always written before it is read: it never
        /// travels (allocated only; the host's copy is left stale).
        bool scratch;
    };
    struct Buffer {
        void* device = nullptr;
        std::size_t capacity = 0;
    };

    std::size_t count(Extent e) const {
        switch (e) {
        case Extent::monomers:
            return monomers_;
        case Extent::table:
            return std::size_t{monomers_} * host_.slots;
        case Extent::offsets:
            return std::size_t{host_.systems} + 1;
        default:
            return host_.systems;
        }
    }

    /// Calls f(pointer, extent, changes, scratch) for every array of the two views,
    /// always in the same order.
    template <class F>
    static void each_field(BatchView& v, BatchCollisionView& c, F&& f) {
        f(v.offset, Extent::offsets, false, false);
        for (double** p : {&v.x, &v.y, &v.z, &v.vx, &v.vy, &v.vz, &v.wx, &v.wy, &v.wz, &v.fx, &v.fy,
                           &v.fz, &v.tx, &v.ty, &v.tz}) {
            f(*p, Extent::monomers, true, false);
        }
        f(v.radius_cm, Extent::monomers, false, false);
        f(v.mass_g, Extent::monomers, false, false);
        f(v.inertia_g_cm2, Extent::monomers, false, false);
        f(v.kick_linear, Extent::monomers, false, false);
        f(v.kick_angular, Extent::monomers, false, false);
        f(v.coefficients, Extent::systems, false, false);
        f(v.evaluations, Extent::systems, true, false);
        for (int k = 0; k < 2; ++k) {
            f(v.partner[k], Extent::table, true, false);
            f(v.distance[k], Extent::table, true, false);
        }
        f(v.overflow, Extent::overflow, true, false);
        f(c.state, Extent::records, true, false);
        for (double** p :
             {&c.drift_error_x, &c.drift_error_y, &c.drift_error_z, &c.work_old, &c.kinetic}) {
            f(*p, Extent::monomers, true, true);
        }
        f(c.rounding_work, Extent::monomers, true, false);
        for (double*& p : c.monomer_energy) {
            f(p, Extent::monomers, true, true);
        }
    }

    /// Whether the host's copy of a field falls behind at each run(): what
    /// the kernels change, but the records and flags (they travel with every
    /// run(), and the host judges, i.e. changes, the records after it).
    static bool falls_behind(const Field& f) {
        return f.changes && f.extent != Extent::records && f.extent != Extent::overflow;
    }
    /// Whether download() and download_system() bring a field back: what
    /// falls behind, but scratch.
    static bool comes_back(const Field& f) { return falls_behind(f) && !f.scratch; }

    /// The host's copies of what falls behind are now behind the residence's.
    void stale_host() {
        for (const Field& f : fields_) {
            if (falls_behind(f)) {
                memory_.host_is_stale(f.host, f.element * count(f.extent));
            }
        }
    }

    Memory memory_;
    BatchView host_;
    BatchCollisionView host_collisions_;
    BatchView device_;
    BatchCollisionView device_collisions_;
    std::vector<std::uint32_t> offset_;
    std::uint32_t monomers_ = 0;
    std::uint32_t largest_ = 0;
    std::vector<Field> fields_;
    std::vector<Buffer> buffers_;
};

} // namespace dustgrow
