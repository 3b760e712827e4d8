// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/growth/batch_collisions.hpp"

#include "dustgrow/config.hpp"
#include "dustgrow/core/error.hpp"
#include "dustgrow/dem/system.hpp"
#include "dustgrow/growth/settling.hpp"

#ifndef DUSTGROW_BATCH_CUDA
#define DUSTGROW_BATCH_CUDA 0
#endif
#if DUSTGROW_BATCH_CUDA
#include "dustgrow/dem/batch_cuda.hpp"
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <string>

namespace dustgrow {

std::string_view to_string(BatchBackend backend) {
    return backend == BatchBackend::cuda ? "cuda" : "host";
}

BatchBackend parse_batch_backend(std::string_view text) {
    if (text == "host") {
        return BatchBackend::host;
    }
    if (text == "cuda") {
        return BatchBackend::cuda;
    }
    throw InputError("batch back end", std::string(text), "host, cuda");
}

bool batch_backend_available(BatchBackend backend, std::string& why) {
    if (backend == BatchBackend::host) {
        return true;
    }
#if DUSTGROW_BATCH_CUDA
    return cuda_device_available(why);
#else
    why = "this dustgrow was built without CUDA (CMake found no nvcc or no CUDA runtime)";
    return false;
#endif
}

std::vector<BatchDevice> batch_devices(std::string& why) {
#if DUSTGROW_BATCH_CUDA
    return cuda_devices(why);
#else
    why = "this dustgrow was built without CUDA (CMake found no nvcc or no CUDA runtime)";
    return {};
#endif
}

void use_batch_device(int index) {
#if DUSTGROW_BATCH_CUDA
    if (std::string why; !cuda_use_device(index, why)) {
        throw Error(why);
    }
#else
    throw Error("CUDA device " + std::to_string(index) +
                ": this dustgrow was built without CUDA (CMake found no nvcc or no CUDA runtime)");
#endif
}

std::uint64_t batch_device_bytes(std::uint32_t monomers) {
    constexpr std::uint64_t slots = 16; // BatchEngine's history entries per monomer
    // 20 arrays of the engine's view, the history table's two halves, the
    // collision records' 6 per-monomer arrays and E_low's 5 parts.
    const std::uint64_t per_monomer = 20 * sizeof(double) +
                                      2 * slots * (sizeof(std::uint32_t) + sizeof(double)) +
                                      (6 + batch_energy_parts) * sizeof(double);
    const std::uint64_t per_system = sizeof(PairCoefficients) + sizeof(BatchCollisionState) +
                                     2 * sizeof(std::uint64_t) + 2 * sizeof(std::uint32_t);
    return per_monomer * monomers + per_system;
}

std::uint32_t batch_resident_blocks(const BatchDevice& device, std::uint32_t monomers) {
    const std::uint32_t threads = batch_block_threads(monomers);
    std::uint32_t blocks = batch_blocks_per_multiprocessor;
    if (device.threads_per_multiprocessor != 0) {
        blocks = std::min(blocks, device.threads_per_multiprocessor / threads);
    }
    if (device.registers_per_multiprocessor != 0) {
        // Registers go to whole warps: the warps they allow, in whole blocks.
        constexpr std::uint32_t warp = 32;
        const std::uint32_t warps =
            device.registers_per_multiprocessor / (batch_kernel_registers * warp);
        blocks = std::min(blocks, warps / (threads / warp));
    }
    if (const std::uint32_t shared = batch_shared_bytes(monomers);
        shared != 0 && device.shared_bytes_per_multiprocessor != 0) {
        blocks = std::min(blocks, device.shared_bytes_per_multiprocessor /
                                      (shared + device.shared_bytes_reserved_per_block));
    }
    return std::max(blocks, 1u);
}

std::uint32_t default_in_flight(const BatchDevice& device, std::uint32_t monomers) {
    const std::uint32_t per_multiprocessor = batch_resident_blocks(device, monomers);
    const std::uint64_t wave =
        static_cast<std::uint64_t>(device.multiprocessors) * per_multiprocessor;
    const std::uint64_t fit = device.memory_bytes / 2 / batch_device_bytes(std::max(monomers, 1u));
    return static_cast<std::uint32_t>(std::clamp<std::uint64_t>(std::min(wave, fit), 1, 100000));
}

BatchCollisions::BatchCollisions(BatchBackend backend, std::uint32_t slots)
    : backend_(backend)
    , engine_(slots) {
    if (std::string why; !batch_backend_available(backend, why)) {
        throw InputError("engine back end", std::string(to_string(backend)),
                         "a back end this machine has (" + why + ")");
    }
    if (backend == BatchBackend::cuda) {
        residence_ = cuda_residence(batch_threads_per_block);
    }
}

std::uint32_t
BatchCollisions::add(const BatchCollisionSetup& setup, std::function<bool()> stop,
                     std::function<void(const BatchCollisions&, std::uint32_t)> at_check) {
    if (resident_) {
        throw Error("BatchCollisions::add() inside advance() (the batch is on the device)");
    }
    const ParticleState& p = setup.particles;
    if (p.size() < (setup.relaxation ? 1u : 2u)) {
        throw InputError("monomers of a batched collision", std::to_string(p.size()),
                         setup.relaxation ? "[1, 2^32)"
                                          : "[2, 2^32) (a target and the projectile)");
    }
    if (setup.restore && !setup.relaxation) {
        throw InputError("restore of a batched collision", "(a saved state)",
                         "none: only a relaxation resumes from a saved step");
    }
    const std::uint32_t k =
        setup.restore ? engine_.add_restored(p, setup.coefficients, setup.dt_s, *setup.restore)
                      : engine_.add(p, setup.coefficients, setup.dt_s, setup.history);
    const std::uint32_t begin = engine_.first_monomer(k);
    const auto [r_min, r_max] = p.radius_range();
    BatchCollisionState st;
    st.projectile = begin + static_cast<std::uint32_t>(p.size() - 1);
    st.relaxation = setup.relaxation ? 1u : 0u;
    st.step = setup.start_step;
    st.half_r_min_cm = 0.5 * r_min;
    st.settle_steps = setup.settle_steps;
    st.approach_steps = setup.approach_steps;
    st.miss_distance_cm = setup.miss_distance_cm;
    const SettleRule early_end(setup.physics, r_min, setup.dt_s);
    st.early_end = early_end.enabled() && !setup.relaxation ? 1u : 0u;
    st.energy_limit_erg = setup.physics.settle_energy_fraction * early_end.binding_energy_erg();
    st.min_contact_steps =
        static_cast<std::uint64_t>(std::ceil(setup.physics.min_contact_time_s / setup.dt_s));
    st.stable_steps =
        static_cast<std::uint64_t>(std::ceil(setup.physics.stable_time_s / setup.dt_s));
    state_.push_back(st);
    const std::size_t n = engine_.monomers();
    for (AlignedVector* v : {&drift_error_x_, &drift_error_y_, &drift_error_z_, &work_old_,
                             &kinetic_, &rounding_work_}) {
        v->resize(n, 0.0);
    }
    for (AlignedVector& v : monomer_energy_) {
        v.resize(n, 0.0);
    }
    runs_.emplace_back();
    stop_.push_back(std::move(stop));
    at_check_.push_back(std::move(at_check));
    if (setup.energy) {
        watch_.emplace_back(r_min, setup.physics, *setup.energy);
    } else {
        measure_energy(k);
        watch_.emplace_back(r_min, setup.physics, energy(k).lower_bound());
    }
    rounding_folded_.push_back(watch_.back().energy().rounding_work_erg);
    relax_rule_.push_back(setup.relax_rule);
    RelaxLimits limits;
    if (setup.relaxation && setup.physics.settle_energy_fraction > 0.0) {
        limits.enabled = true;
        limits.energy_limit_erg =
            setup.physics.settle_energy_fraction * contact_binding_energy_erg(setup.physics, r_min);
        limits.stable_steps =
            static_cast<std::uint64_t>(std::ceil(setup.physics.stable_time_s / setup.dt_s));
    }
    relax_limits_.push_back(limits);
    return k;
}

std::uint32_t BatchCollisions::running() const {
    std::uint32_t count = 0;
    for (std::uint32_t k = 0; k < size(); ++k) {
        count += ended(k) ? 0u : 1u;
    }
    return count;
}

std::vector<std::optional<std::uint32_t>>
BatchCollisions::keep_only(const std::vector<bool>& keep) {
    if (resident_) {
        throw Error("BatchCollisions::keep_only() inside advance() (the batch is on the device)");
    }
    if (keep.size() != size()) {
        throw InputError("collisions to keep", std::to_string(keep.size()),
                         std::to_string(size()) + " (one entry per collision)");
    }
    std::vector<std::uint32_t> old_begin;
    for (std::uint32_t k = 0; k < size(); ++k) {
        old_begin.push_back(engine_.first_monomer(k));
    }
    engine_.keep_only(keep, {&drift_error_x_, &drift_error_y_, &drift_error_z_, &work_old_,
                             &kinetic_, &rounding_work_, &monomer_energy_[0], &monomer_energy_[1],
                             &monomer_energy_[2], &monomer_energy_[3], &monomer_energy_[4]});
    std::vector<std::optional<std::uint32_t>> map(keep.size());
    std::uint32_t to = 0;
    for (std::uint32_t k = 0; k < keep.size(); ++k) {
        if (!keep[k]) {
            continue;
        }
        map[k] = to;
        BatchCollisionState st = state_[k];
        st.projectile = st.projectile - old_begin[k] + engine_.first_monomer(to);
        state_[to] = st;
        watch_[to] = watch_[k];
        runs_[to] = std::move(runs_[k]);
        stop_[to] = std::move(stop_[k]);
        at_check_[to] = std::move(at_check_[k]);
        rounding_folded_[to] = rounding_folded_[k];
        relax_rule_[to] = relax_rule_[k];
        relax_limits_[to] = relax_limits_[k];
        ++to;
    }
    state_.resize(to);
    watch_.erase(watch_.begin() + to, watch_.end());
    runs_.resize(to);
    stop_.resize(to);
    at_check_.resize(to);
    rounding_folded_.resize(to);
    relax_rule_.resize(to);
    relax_limits_.resize(to);
    return map;
}

BatchCollisionView BatchCollisions::collision_view() {
    BatchCollisionView c;
    c.state = state_.data();
    c.drift_error_x = drift_error_x_.data();
    c.drift_error_y = drift_error_y_.data();
    c.drift_error_z = drift_error_z_.data();
    c.work_old = work_old_.data();
    c.kinetic = kinetic_.data();
    c.rounding_work = rounding_work_.data();
    for (std::uint32_t part = 0; part < batch_energy_parts; ++part) {
        c.monomer_energy[part] = monomer_energy_[part].data();
    }
    return c;
}

namespace {

/// E_low's parts of system s (the monomers' shares, then their sums).
void measure_system_energy(const BatchView& v, const BatchCollisionView& c, std::uint32_t s) {
    for (std::uint32_t i = v.offset[s]; i < v.offset[s + 1]; ++i) {
        batch_monomer_energy(v, c, s, i);
    }
    for (std::uint32_t part = 0; part < batch_energy_parts; ++part) {
        batch_system_energy_part(v, c, s, part);
    }
}

/// How the host loop evaluates a system's forces: each pair once
/// (batch_system_forces(), the host back end), or a monomer at a time
/// (batch_monomer_forces(), as the CUDA kernel does: the emulated device).
/// The same bits.
enum class ForceLoopShape { pairs_once, per_monomer };

/// The host loop's kernels for system s (the CUDA kernel's): its steps until
/// it needs the host, then E_low's parts and W where wanted
/// (batch_energy_wanted()).
void run_system(const BatchView& v, const BatchCollisionView& c, std::uint32_t s,
                ForceLoopShape shape) {
    const std::uint32_t begin = v.offset[s];
    const std::uint32_t end = v.offset[s + 1];
    BatchCollisionState& st = c.state[s];
    thread_local std::vector<std::uint32_t> contacts; // batch_system_forces()'s scratch
    if (shape == ForceLoopShape::pairs_once && contacts.size() < end - begin) {
        contacts.resize(end - begin);
    }
    bool stepped = false;
    while (batch_collision_runs(st)) {
        stepped = true;
        for (std::uint32_t i = begin; i < end; ++i) {
            batch_collision_drift(v, c, s, i);
        }
        if (shape == ForceLoopShape::pairs_once) {
            batch_system_forces(v, s, BatchHistory::table, contacts.data());
        } else {
            for (std::uint32_t i = begin; i < end; ++i) {
                batch_monomer_forces(v, s, i, BatchHistory::table);
            }
        }
        ++v.evaluations[s];
        for (std::uint32_t i = begin; i < end; ++i) {
            batch_collision_kick_and_check(v, c, s, i, st.step + 1);
        }
        batch_collision_events(v, c, s);
    }
    if (stepped && batch_energy_wanted(st)) { // a system that did not step has nothing new
        measure_system_energy(v, c, s);
        batch_relaxation_rule_inputs(v, c, s);
        batch_system_rounding_work(v, c, s);
        for (std::uint32_t i = begin; i < end; ++i) {
            batch_restart_rounding_work(c, s, i);
        }
    }
}

/// Every system of the views, each alone on a thread: the kernels touch only
/// its own monomers and records, so any thread count gives the same bits.
void run_systems(const BatchView& v, const BatchCollisionView& c, int threads,
                 ForceLoopShape shape) {
    const auto systems = static_cast<std::ptrdiff_t>(v.systems);
#if DUSTGROW_HAVE_OPENMP
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1 && systems > 1)
#endif
    for (std::ptrdiff_t s = 0; s < systems; ++s) {
        run_system(v, c, static_cast<std::uint32_t>(s), shape);
    }
}

/// Host memory standing in for a device's (emulate_device()): the CUDA
/// kernel's loop shape (a monomer at a time) on the resident copy, the
/// host's stale arrays poisoned (all bits set: NaN doubles, empty history
/// slots).
struct EmulatedMemory {
    int threads = 1;
    void* allocate(std::size_t bytes) { return std::malloc(bytes); }
    void release(void* p) { std::free(p); }
    void to_device(void* device, const void* host, std::size_t bytes) {
        std::memcpy(device, host, bytes);
    }
    void to_host(void* host, const void* device, std::size_t bytes) {
        std::memcpy(host, device, bytes);
    }
    std::string error() const { return {}; }
    void launch(const BatchView& v, const BatchCollisionView& c, std::uint32_t) {
        run_systems(v, c, threads, ForceLoopShape::per_monomer);
    }
    void host_is_stale(void* host, std::size_t bytes) { std::memset(host, 0xff, bytes); }
};

} // namespace

void BatchCollisions::emulate_device() {
    if (resident_) {
        throw Error("emulate_device() inside advance()");
    }
    residence_ = std::make_unique<ResidentBatch<EmulatedMemory>>(EmulatedMemory{threads_});
    emulated_ = true;
}

void BatchCollisions::run_kernels() {
    if (residence_) {
        if (const std::string error = residence_->run(); !error.empty()) {
            throw back_end_error("failed", error);
        }
        std::fill(host_stale_.begin(), host_stale_.end(), std::uint8_t{1});
        return;
    }
    run_systems(engine_.view(), collision_view(), threads_, ForceLoopShape::pairs_once);
}

Error BatchCollisions::back_end_error(const std::string& what, const std::string& error) const {
    return Error("the " + std::string(to_string(backend_)) + " back end " + what + ": " + error);
}

void BatchCollisions::host_current(std::uint32_t k) const {
    if (!resident_ || host_stale_[k] == 0) {
        return;
    }
    if (const std::string error = residence_->download_system(k); !error.empty()) {
        throw back_end_error("failed to copy system " + std::to_string(k) + " back", error);
    }
    host_stale_[k] = 0;
}

void BatchCollisions::measure_energy(std::uint32_t k) {
    measure_system_energy(engine_.view(), collision_view(), k);
}

double BatchCollisions::rounding_work(std::uint32_t k) const {
    host_current(k);
    double monomers = 0.0;
    for (std::uint32_t i = engine_.first_monomer(k); i < engine_.first_monomer(k + 1); ++i) {
        monomers += rounding_work_[i];
    }
    return rounding_folded_[k] + monomers;
}

void BatchCollisions::fold_rounding_work(std::uint32_t k) {
    // The kernels summed the monomers' W at this check and restarted them.
    BatchCollisionState& st = state_[k];
    rounding_folded_[k] = rounding_folded_[k] + st.monomer_rounding_work_erg;
    st.monomer_rounding_work_erg = 0.0;
}

double BatchCollisions::paused_rounding_work(std::uint32_t k) const {
    return rounding_folded_[k] + state_[k].monomer_rounding_work_erg;
}

bool BatchCollisions::relaxation_settled(std::uint32_t k) {
    const RelaxLimits& limits = relax_limits_[k];
    if (!limits.enabled) {
        return false;
    }
    // relax()'s rule on the CPU path, at the same steps (every 1024), from
    // the inputs the kernels computed (batch_relaxation_rule_inputs()).
    BatchRelaxRule& rule = relax_rule_[k];
    const BatchCollisionState& st = state_[k];
    const std::uint64_t step = st.step;
    const std::uint64_t signature = st.graph_signature;
    if (rule.stable_since_step == 0 || signature != rule.graph_signature) {
        rule.graph_signature = signature;
        rule.stable_since_step = step;
        return false;
    }
    return step - rule.stable_since_step >= limits.stable_steps &&
           st.internal_kinetic_erg < limits.energy_limit_erg;
}

BatchCollisionRun BatchCollisions::snapshot(std::uint32_t k) const {
    host_current(k);
    BatchCollisionRun run = runs_[k];
    run.steps = state_[k].step;
    run.particles = engine_.particles(k);
    run.contacts = engine_.contacts(k);
    run.energy = watch_[k].energy();
    run.energy.rounding_work_erg = rounding_work(k);
    run.relax_rule = relax_rule_[k];
    return run;
}

EnergyBreakdown BatchCollisions::energy(std::uint32_t k) const {
    const double* parts = state_[k].energy_parts;
    EnergyBreakdown e;
    e.translational_erg = parts[batch_translational];
    e.rotational_erg = parts[batch_rotational];
    e.vdw_erg = parts[batch_vdw];
    e.vdw_magnitude_erg = parts[batch_vdw_magnitude];
    e.spring_unloading_erg = parts[batch_spring_unloading];
    // spring_erg (|F_el| δ/2) is not E_low's: the engine keeps no |F_el|.
    return e;
}

void BatchCollisions::advance(std::uint64_t max_steps) {
    for (std::uint32_t k = 0; k < size(); ++k) {
        BatchCollisionState& st = state_[k];
        // A run the host ended (a failed energy check, a stop) keeps its
        // system as it ended: never stepped again.
        st.limit = ended(k) ? st.step
                   : max_steps > std::numeric_limits<std::uint64_t>::max() - st.step
                       ? std::numeric_limits<std::uint64_t>::max()
                       : st.step + max_steps;
    }
    const auto any_runs = [&] {
        for (std::uint32_t k = 0; k < size(); ++k) {
            if (!ended(k) && batch_collision_runs(state_[k])) {
                return true;
            }
        }
        return false;
    };
    if (!any_runs()) {
        return;
    }
    // The batch lives in the residence for the whole call (cuda); every way
    // out brings it back, on an exception too, so that the host's arrays are
    // never left poisoned or behind (unless the device itself failed: then
    // the error says so and the batch must not be used again).
    struct Return {
        BatchCollisions& batch;
        int exceptions = std::uncaught_exceptions();
        ~Return() noexcept(false) {
            if (!batch.resident_) {
                return;
            }
            batch.resident_ = false;
            const std::string error = batch.residence_->download();
            if (!error.empty() && std::uncaught_exceptions() == exceptions) {
                throw batch.back_end_error("failed to give the batch back", error);
            }
        }
    } bring_back{*this};
    if (residence_) {
        host_stale_.assign(size(), std::uint8_t{1});
        if (const std::string error =
                residence_->upload(engine_.view(), collision_view(), engine_.monomers());
            !error.empty()) {
            throw back_end_error("failed to take the batch", error);
        }
        resident_ = true;
    }
    while (any_runs()) {
        run_kernels();
        for (std::uint32_t k = 0; k < size(); ++k) {
            if (!ended(k)) {
                judge(k);
                if (ended(k)) {
                    // Ended by the host (a failed check, a stop, a miss, an
                    // end): never stepped again, in this call or a later one.
                    state_[k].limit = state_[k].step;
                }
            }
        }
    }
}

void BatchCollisions::set_threads(int threads) {
    if (threads < 1) {
        throw InputError("threads of a collision batch", std::to_string(threads), "[1, inf)");
    }
    threads_ = threads;
    if (emulated_ && !resident_) {
        emulate_device(); // with the new count
    }
}

void BatchCollisions::judge(std::uint32_t k) {
    BatchCollisionState& st = state_[k];
    BatchCollisionRun& run = runs_[k];
    const std::string at = "step " + std::to_string(st.step) + ": ";
    if (engine_.overflowed(k)) {
        // Not a numerical failure (a smaller dt would not help): the engine's
        // capacity. Never a silent loss of loading history.
        throw Error("batched collision: " + at + "a monomer had more than " +
                    std::to_string(engine_.slots()) +
                    " contacts at once, more than the engine's history table holds");
    }
    if (st.outcome == batch_failed_overlap) {
        host_current(k);
        const ParticleState p = engine_.particles(k);
        for (const Contact& c : engine_.contacts(k)) {
            const double overlap = p.radius_cm[c.a] + p.radius_cm[c.b] - c.distance_cm;
            if (!(overlap <= st.half_r_min_cm)) {
                run.failure = at + "overlap " + format_exact(overlap) + " cm of monomers " +
                              std::to_string(c.a) + " and " + std::to_string(c.b) +
                              " exceeds 0.5 r_min = " + format_exact(st.half_r_min_cm) + " cm";
                break;
            }
        }
        run.end = BatchRunEnd::failed;
        run.steps = st.step;
        return;
    }
    if (st.outcome == batch_failed_not_finite) {
        run.end = BatchRunEnd::failed;
        run.failure = at + "a position, velocity or spin is not finite";
        run.steps = st.step;
        return;
    }
    if (st.energy_due != 0u) {
        st.energy_due = 0u;
        fold_rounding_work(k);
        watch_[k].set_rounding_work(paused_rounding_work(k));
        if (std::string failure = watch_[k].check_energy(energy(k)); !failure.empty()) {
            run.end = BatchRunEnd::failed;
            run.failure = at + failure;
            run.steps = st.step;
            return;
        }
        if (st.relaxation != 0u && st.outcome == batch_running) {
            if (relaxation_settled(k)) {
                run.settled_early = true;
                st.outcome = batch_settled;
            } else if (at_check_[k]) {
                at_check_[k](*this, k);
            }
        }
        if (st.outcome == batch_running && stop_[k] && stop_[k]()) {
            if (st.relaxation != 0u) {
                run = snapshot(k); // where it resumes
            }
            run.end = BatchRunEnd::stopped;
            run.steps = st.step;
            return;
        }
    }
    if (st.outcome == batch_missed) {
        run.end = BatchRunEnd::missed;
        run.steps = st.step;
    } else if (st.outcome == batch_settled) {
        finish(k);
    }
}

void BatchCollisions::finish(std::uint32_t k) {
    const BatchCollisionState& st = state_[k];
    BatchCollisionRun& run = runs_[k];
    run.steps = st.step;
    FailureWatch& watch = watch_[k];
    host_current(k);
    watch.set_rounding_work(paused_rounding_work(k));
    if (std::string failure = watch.check_energy(energy(k)); !failure.empty()) {
        run.end = BatchRunEnd::failed;
        run.failure = "end: " + failure;
        return;
    }
    ParticleState p = engine_.particles(k);
    for (const AlignedVector* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz}) {
        for (const double value : *v) {
            if (!std::isfinite(value)) {
                run.end = BatchRunEnd::failed;
                run.failure = "end: a position, velocity or spin is not finite";
                return;
            }
        }
    }
    run.end = BatchRunEnd::settled;
    run.first_contact_step = st.first_contact_step;
    run.contact_travel_cm = st.contact_travel_cm;
    run.energy = watch.energy();
    run.relax_rule = relax_rule_[k];
    run.energy_change_erg = watch.energy_change();
    run.energy_rise_erg = watch.energy().largest_rise_erg;
    run.energy_window_rise_erg = watch.energy().largest_window_rise_erg;
    run.particles = std::move(p);
    run.contacts = engine_.contacts(k);
}

#if !DUSTGROW_BATCH_CUDA
std::unique_ptr<BatchResidence> cuda_residence(unsigned) {
    return nullptr;
}
#endif

} // namespace dustgrow
