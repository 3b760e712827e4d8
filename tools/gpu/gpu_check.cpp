// SPDX-License-Identifier: GPL-3.0-or-later
// dustgrow_gpu_check (run by tools/gpu-check): the batched engine's parity
// checks and benchmark.
//
//   dustgrow_gpu_check OUTDIR [--host-only] [--quick]
//
// Parity: batches of 1, 7 and 64 systems of mixed sizes, radii, profiles and
// friction forms stepped by the host back end and by the CUDA back end must
// agree bit for bit (positions, velocities, spins, forces, torques, history),
// after 1 step (the pair forces) and after 200; so must 64 whole placed
// collisions with their events (BatchCollisions: hits, misses, failures, the
// early end, the cut-off), and short growths held in flight together
// (GrowthBatch: settle 2e-5 s, relax 1e-5 s, 3 K, constant and lognormal, to
// N = 20). With --host-only (no GPU) the same batches are compared with each
// system, collision or growth run alone on the host. Any difference: the first one is
// printed and the exit status is 1.
//
// Benchmark: system-steps per second of the batched engine for B = 1, 32,
// 256, 1024 systems of N = 30, 100, 300 monomers (paper profile, compact
// clusters), host back end and CUDA back end, against one core of the CPU
// production path (System) in the same run; cells whose host run would take
// too long are left out.
//
// Writes OUTDIR/parity.log, OUTDIR/benchmark.json and OUTDIR/table.md, and
// prints the table last.
#include "dustgrow/config.hpp"
#include "dustgrow/dem/batch_engine.hpp"
#include "dustgrow/dem/system.hpp"
#include "dustgrow/growth/batch_collisions.hpp"
#include "dustgrow/growth/growth.hpp"
#include "dustgrow/physics/parameters.hpp"
#include "dustgrow/physics/stiffness.hpp"

// Set by tools/gpu/CMakeLists.txt where the CUDA back end is linked in.
#ifndef DUSTGROW_GPU_CHECK_CUDA
#define DUSTGROW_GPU_CHECK_CUDA 0
#endif
#if DUSTGROW_GPU_CHECK_CUDA
#include "dustgrow/dem/batch_cuda.hpp"
#endif

#include "clusters.hpp"
#include "placed_collisions.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace dustgrow;
using Clock = std::chrono::steady_clock;

struct System0 {
    ParticleState state;
    PairCoefficients coefficients;
    double dt_s;
};

System0 cluster(std::size_t n, std::uint64_t seed, bool lognormal, double cutoff) {
    System0 s;
    s.state = testing::random_cluster(n, seed, lognormal, 2e-2, 30.0);
    const auto [r_min, r_max] = s.state.radius_range();
    const PhysicsParameters p = paper_profile();
    const StiffnessAndStep k = stiffness_and_step(p, r_min, r_max, 30.0);
    s.coefficients = pair_coefficients(p, k);
    s.coefficients.vdw_cutoff_radii = cutoff;
    s.dt_s = k.dt_s;
    return s;
}

std::vector<System0> mixed(std::size_t count, std::uint64_t seed) {
    std::vector<System0> out;
    for (std::size_t k = 0; k < count; ++k) {
        out.push_back(
            cluster(2 + (k * 7 + seed) % 29, seed * 1000 + k, k % 2 == 1, k % 3 == 0 ? 3.0 : 0.0));
        if (k % 4 == 2) { // the friction clamp shared by each monomer's contacts
            out.back().coefficients.friction = Friction::coordinated;
        }
    }
    return out;
}

BatchEngine batch_of(const std::vector<System0>& systems) {
    BatchEngine engine;
    for (const System0& s : systems) {
        engine.add(s.state, s.coefficients, s.dt_s);
    }
    return engine;
}

/// The first difference between two engines' systems, or empty.
std::string first_difference(const BatchEngine& a, const BatchEngine& b, std::uint32_t sa,
                             std::uint32_t sb) {
    const ParticleState x = a.particles(sa);
    const ParticleState y = b.particles(sb);
    const AlignedVector ParticleState::*columns[] = {
        &ParticleState::x,  &ParticleState::y,  &ParticleState::z,  &ParticleState::vx,
        &ParticleState::vy, &ParticleState::vz, &ParticleState::wx, &ParticleState::wy,
        &ParticleState::wz, &ParticleState::fx, &ParticleState::fy, &ParticleState::fz,
        &ParticleState::tx, &ParticleState::ty, &ParticleState::tz};
    const char* names[] = {"x",  "y",  "z",  "vx", "vy", "vz", "wx", "wy",
                           "wz", "fx", "fy", "fz", "tx", "ty", "tz"};
    for (std::size_t c = 0; c < 15; ++c) {
        const AlignedVector& u = x.*columns[c];
        const AlignedVector& v = y.*columns[c];
        for (std::size_t i = 0; i < u.size(); ++i) {
            if (std::memcmp(&u[i], &v[i], sizeof(double)) != 0) {
                char text[160];
                std::snprintf(text, sizeof text, "%s of monomer %zu: %.17g against %.17g", names[c],
                              i, u[i], v[i]);
                return text;
            }
        }
    }
    const ContactList p = a.contacts(sa);
    const ContactList q = b.contacts(sb);
    if (p.size() != q.size()) {
        return "contact count " + std::to_string(p.size()) + " against " + std::to_string(q.size());
    }
    for (std::size_t k = 0; k < p.size(); ++k) {
        if (p[k].a != q[k].a || p[k].b != q[k].b ||
            std::memcmp(&p[k].distance_cm, &q[k].distance_cm, sizeof(double)) != 0) {
            return "contact " + std::to_string(k);
        }
    }
    return {};
}

bool same(const AlignedVector& a, const AlignedVector& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

bool same(double a, double b) {
    return std::memcmp(&a, &b, sizeof(double)) == 0;
}

/// The first difference of two particle states' bits ("" if none).
std::string particles_difference(const ParticleState& a, const ParticleState& b) {
    const char* names[] = {"x",  "y",  "z",  "vx", "vy", "vz", "wx", "wy",
                           "wz", "fx", "fy", "fz", "tx", "ty", "tz"};
    const AlignedVector ParticleState::*members[] = {
        &ParticleState::x,  &ParticleState::y,  &ParticleState::z,  &ParticleState::vx,
        &ParticleState::vy, &ParticleState::vz, &ParticleState::wx, &ParticleState::wy,
        &ParticleState::wz, &ParticleState::fx, &ParticleState::fy, &ParticleState::fz,
        &ParticleState::tx, &ParticleState::ty, &ParticleState::tz};
    for (std::size_t k = 0; k < 15; ++k) {
        if (!same(a.*members[k], b.*members[k])) {
            return std::string(names[k]) + " differs";
        }
    }
    return {};
}

std::string run_difference(const BatchCollisionRun& a, const BatchCollisionRun& b) {
    if (a.end != b.end || a.failure != b.failure) {
        return "the end differs (" + a.failure + " | " + b.failure + ")";
    }
    if (a.steps != b.steps || a.first_contact_step != b.first_contact_step) {
        return "steps " + std::to_string(a.steps) + " vs " + std::to_string(b.steps) +
               ", first contact " + std::to_string(a.first_contact_step) + " vs " +
               std::to_string(b.first_contact_step);
    }
    if (!same(a.contact_travel_cm, b.contact_travel_cm) ||
        !same(a.energy_change_erg, b.energy_change_erg) ||
        !same(a.energy_rise_erg, b.energy_rise_erg)) {
        return "the travel or the energy record differs";
    }
    if (std::string d = particles_difference(a.particles, b.particles); !d.empty()) {
        return "end state: " + d;
    }
    if (a.contacts.size() != b.contacts.size()) {
        return "contact count differs";
    }
    for (std::size_t k = 0; k < a.contacts.size(); ++k) {
        if (a.contacts[k].a != b.contacts[k].a || a.contacts[k].b != b.contacts[k].b ||
            !same(a.contacts[k].distance_cm, b.contacts[k].distance_cm)) {
            return "contact " + std::to_string(k) + " differs";
        }
    }
    return {};
}

std::string growth_difference(const GrowthState& a, const GrowthState& b) {
    if (a.phase != b.phase || a.collisions.size() != b.collisions.size()) {
        return "phase or collision count differs";
    }
    for (std::size_t k = 0; k < a.collisions.size(); ++k) {
        const CollisionRecord& x = a.collisions[k];
        const CollisionRecord& y = b.collisions[k];
        if (x.steps != y.steps || x.attempts != y.attempts || x.misses != y.misses ||
            x.dt_retries != y.dt_retries || !same(x.contact_travel_cm, y.contact_travel_cm) ||
            !same(x.energy_change_erg, y.energy_change_erg)) {
            return "collision " + std::to_string(k + 1) + " differs";
        }
    }
    if (a.relax_steps_done != b.relax_steps_done) {
        return "relaxation steps differ";
    }
    return particles_difference(a.particles, b.particles);
}

double seconds(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 2 || std::strcmp(argv[1], "--help") == 0) {
        std::fprintf(stderr, "usage: dustgrow_gpu_check OUTDIR [--host-only] [--quick]\n");
        return 2;
    }
    const Clock::time_point program_start = Clock::now();
    const std::string out = argv[1];
    bool host_only = !DUSTGROW_GPU_CHECK_CUDA;
    bool quick = false;
    for (int k = 2; k < argc; ++k) {
        host_only = host_only || std::strcmp(argv[k], "--host-only") == 0;
        quick = quick || std::strcmp(argv[k], "--quick") == 0;
    }
#if DUSTGROW_GPU_CHECK_CUDA
    if (!host_only) {
        std::string why;
        if (!cuda_device_available(why)) {
            std::fprintf(stderr,
                         "dustgrow_gpu_check: %s (give --host-only to check the host "
                         "half alone)\n",
                         why.c_str());
            return 2;
        }
    }
#endif
    std::ofstream log(out + "/parity.log");
    if (!log) {
        std::fprintf(stderr, "dustgrow_gpu_check: cannot write %s/parity.log\n", out.c_str());
        return 2;
    }
    const char* against = host_only ? "each system stepped alone (host)" : "the CUDA back end";
    if (!host_only) {
        // What campaign run --gpu would plan on this machine (worker_plan.hpp).
        std::string why;
        for (const BatchDevice& d : batch_devices(why)) {
            log << "device " << d.index << ": " << d.name << " (" << d.id << "), " << d.memory_bytes
                << " bytes, " << d.multiprocessors << " multiprocessors × "
                << d.threads_per_multiprocessor << " threads; default in flight "
                << default_in_flight(d, 30) << " at N = 30, " << default_in_flight(d, 300)
                << " at N = 300\n";
            if (d.index != 0) {
                continue; // the occupancy calculator answers for this thread's device
            }
            // The plan's blocks per multiprocessor (registers by the launch
            // bound) beside CUDA's occupancy calculator (the kernel's real
            // registers): the plan should never be above it.
            std::ostringstream line;
            line << "resident blocks per multiprocessor, planned / CUDA's occupancy calculator:";
            for (const std::uint32_t n : {30u, 100u, 300u}) {
                std::string occupancy_why;
                const std::uint32_t cuda = cuda_resident_blocks(n, occupancy_why);
                const std::uint32_t planned = batch_resident_blocks(d, n);
                line << " N = " << n << " " << planned << " / "
                     << (cuda != 0 ? std::to_string(cuda) : occupancy_why)
                     << (cuda != 0 && planned > cuda ? " (plan above: more than a wave)" : "")
                     << (n != 300 ? ";" : "");
            }
            log << line.str() << "\n";
            std::printf("%s\n", line.str().c_str());
        }
    }
    log << "parity: the host back end against " << against << "\n";
    int failures = 0;
    for (const std::size_t count : {std::size_t{1}, std::size_t{7}, std::size_t{64}}) {
        for (const std::uint64_t steps : {std::uint64_t{1}, std::uint64_t{quick ? 50u : 200u}}) {
            const std::vector<System0> systems = mixed(count, count);
            BatchEngine host = batch_of(systems);
            host.step(steps);
            std::string difference;
            std::uint32_t where = 0;
            if (host_only) {
                for (std::uint32_t s = 0; s < systems.size() && difference.empty(); ++s) {
                    BatchEngine alone = batch_of({systems[s]});
                    alone.step(steps);
                    difference = first_difference(host, alone, s, 0);
                    where = s;
                }
            } else {
#if DUSTGROW_GPU_CHECK_CUDA
                BatchEngine device = batch_of(systems);
                if (std::string error = cuda_step(device, steps); !error.empty()) {
                    difference = "CUDA: " + error;
                }
                for (std::uint32_t s = 0; s < systems.size() && difference.empty(); ++s) {
                    difference = first_difference(host, device, s, s);
                    where = s;
                }
#endif
            }
            log << "B = " << count << ", " << steps << " steps: "
                << (difference.empty()
                        ? "same bits"
                        : "system " + std::to_string(where) + " differs: " + difference)
                << "\n";
            if (!difference.empty()) {
                std::fprintf(stderr, "PARITY FAILED: B = %zu, %llu steps, system %u: %s\n", count,
                             static_cast<unsigned long long>(steps), where, difference.c_str());
                ++failures;
            }
        }
    }
    // Whole collisions with their events.
    {
        const std::vector<BatchCollisionSetup> all = testing::scenes(quick ? 16 : 64);
        BatchCollisions host;
        for (const BatchCollisionSetup& setup : all) {
            host.add(setup);
        }
        host.advance(std::numeric_limits<std::uint64_t>::max());
        std::string difference;
        std::uint32_t where = 0;
        try {
            if (host_only) {
                for (std::uint32_t k = 0; k < all.size() && difference.empty(); ++k) {
                    BatchCollisions alone;
                    alone.add(all[k]);
                    alone.advance(std::numeric_limits<std::uint64_t>::max());
                    difference = run_difference(host.run(k), alone.run(0));
                    where = k;
                }
            } else {
                // The kernel with the systems in shared memory (the default
                // at these sizes), then the one reading global memory only.
                for (const bool global : {false, true}) {
                    if (global) {
                        setenv("DUSTGROW_CUDA_GLOBAL_MEMORY", "1", 1);
                    }
                    BatchCollisions device(BatchBackend::cuda);
                    for (const BatchCollisionSetup& setup : all) {
                        device.add(setup);
                    }
                    device.advance(std::numeric_limits<std::uint64_t>::max());
                    unsetenv("DUSTGROW_CUDA_GLOBAL_MEMORY");
                    for (std::uint32_t k = 0; k < all.size() && difference.empty(); ++k) {
                        difference = run_difference(host.run(k), device.run(k));
                        if (!difference.empty() && global) {
                            difference += " (global memory)";
                        }
                        where = k;
                    }
                }
            }
        } catch (const std::exception& e) {
            difference = std::string("error: ") + e.what();
        }
        log << all.size() << " whole collisions: "
            << (difference.empty() ? "same bits"
                                   : "collision " + std::to_string(where) + ": " + difference)
            << "\n";
        if (!difference.empty()) {
            std::fprintf(stderr, "PARITY FAILED: whole collision %u: %s\n", where,
                         difference.c_str());
            ++failures;
        }
    }
    // Short growths in flight together.
    {
        std::vector<GrowthParameters> growths;
        for (const RadiusDistribution d :
             {RadiusDistribution::constant, RadiusDistribution::lognormal}) {
            GrowthParameters p;
            p.distribution = d;
            p.temperature_K = 3.0;
            p.n_monomers = quick ? 6 : 20;
            p.seed = 11;
            p.physics.settle_time_s = 2e-5;
            p.physics.relax_time_s = 1e-5;
            p.physics.engine = Engine::batched;
            growths.push_back(p);
        }
        const auto in_batch = [&](BatchBackend backend) {
            std::vector<GrowthState> states;
            for (const GrowthParameters& p : growths) {
                states.push_back(start_growth(p));
            }
            GrowthBatch batch(backend);
            const GrowthControl control;
            for (GrowthState& state : states) {
                batch.add(state, control);
            }
            for (const GrowthBatch::Outcome& outcome : batch.run()) {
                if (outcome.error) {
                    std::rethrow_exception(outcome.error);
                }
            }
            return states;
        };
        std::string difference;
        std::uint32_t where = 0;
        try {
            const std::vector<GrowthState> host = in_batch(BatchBackend::host);
            std::vector<GrowthState> other;
            if (host_only) {
                for (const GrowthParameters& p : growths) {
                    other.push_back(start_growth(p));
                    continue_growth(other.back(), GrowthControl{});
                }
            } else {
                other = in_batch(BatchBackend::cuda);
            }
            for (std::uint32_t k = 0; k < host.size() && difference.empty(); ++k) {
                difference = growth_difference(host[k], other[k]);
                where = k;
            }
        } catch (const std::exception& e) {
            difference = std::string("error: ") + e.what();
        }
        log << growths.size() << " growths in flight to N = " << growths[0].n_monomers << ": "
            << (difference.empty() ? "same bits"
                                   : "growth " + std::to_string(where) + ": " + difference)
            << "\n";
        if (!difference.empty()) {
            std::fprintf(stderr, "PARITY FAILED: growth %u: %s\n", where, difference.c_str());
            ++failures;
        }
    }
    log.close();

    // Benchmark: system-steps per second.
    std::ostringstream json;
    std::ostringstream table;
    // (E_low of the energy checks is computed on the device since it has its
    // own logarithm, portable_log(): no host column for it.)
    table << "| N | B | CPU System (1 core) | host batch | CUDA batch | CUDA / CPU |\n"
          << "|---|---|---|---|---|---|\n";
    json << "[";
    bool first_row = true;
    const std::vector<std::size_t> sizes =
        quick ? std::vector<std::size_t>{30} : std::vector<std::size_t>{30, 100, 300};
    const std::vector<std::uint32_t> batches =
        quick ? std::vector<std::uint32_t>{1, 4} : std::vector<std::uint32_t>{1, 32, 256, 1024};
    const double budget_s = quick ? 0.2 : 1.0;
    for (const std::size_t n : sizes) {
        const System0 one = cluster(n, 7, false, 0.0);
        double cpu_rate = 0.0;
        {
            System system(one.state, one.coefficients, one.dt_s);
            std::uint64_t steps = 0;
            const Clock::time_point start = Clock::now();
            while (seconds(start) < budget_s) {
                for (int k = 0; k < 10; ++k) {
                    system.step();
                }
                steps += 10;
            }
            cpu_rate = static_cast<double>(steps) / seconds(start);
        }
        for (const std::uint32_t b : batches) {
            std::vector<System0> systems(b, one);
            // The host back end: left out where one step of the batch would take over 2 s.
            double host_rate = 0.0;
            const double pair_evaluations = static_cast<double>(b) * n * (n - 1);
            if (pair_evaluations < 2e7 || quick) {
                BatchEngine engine = batch_of(systems);
                std::uint64_t steps = 0;
                const Clock::time_point start = Clock::now();
                while (seconds(start) < budget_s || steps == 0) {
                    engine.step(1);
                    ++steps;
                }
                host_rate = static_cast<double>(steps) * b / seconds(start);
            }
            double cuda_rate = 0.0;
#if DUSTGROW_GPU_CHECK_CUDA
            if (!host_only) {
                BatchEngine engine = batch_of(systems);
                cuda_step(engine, 1); // warm-up
                std::uint64_t steps = 0;
                std::uint64_t chunk = 10;
                const Clock::time_point start = Clock::now();
                while (seconds(start) < budget_s) {
                    if (std::string error = cuda_step(engine, chunk); !error.empty()) {
                        std::fprintf(stderr, "CUDA: %s\n", error.c_str());
                        return 1;
                    }
                    steps += chunk;
                    chunk *= 2;
                }
                cuda_rate = static_cast<double>(steps) * b / seconds(start);
            }
#endif
            const auto cell = [](double rate) {
                char text[32];
                std::snprintf(text, sizeof text, "%.3g", rate);
                return rate > 0.0 ? std::string(text) : std::string("—");
            };
            char ratio[32] = "—";
            if (cuda_rate > 0.0) {
                std::snprintf(ratio, sizeof ratio, "%.3g×", cuda_rate / cpu_rate);
            }
            table << "| " << n << " | " << b << " | " << cell(cpu_rate) << " | " << cell(host_rate)
                  << " | " << cell(cuda_rate) << " | " << ratio << " |\n";
            json << (first_row ? "" : ",") << "\n {\"n\": " << n << ", \"b\": " << b
                 << ", \"cpu_system_steps_per_s\": " << cpu_rate
                 << ", \"host_system_steps_per_s\": " << host_rate
                 << ", \"cuda_system_steps_per_s\": " << cuda_rate << "}";
            first_row = false;
        }
    }
    // Whole placed collisions (the events, E_low on the engine, the batch
    // resident for each advance): B copies of one N-monomer collision with
    // a long settle window, 4096, 2048 and 1024 steps each at N = 30, 100 and
    // 300, host (B = 1) against CUDA.
    std::ostringstream collisions;
    collisions << "\n\nPlaced collisions (BatchCollisions: events and energy checks on the "
                  "engine), system-steps per second:\n\n"
               << "| N | B | host batch | CUDA batch | CUDA / host |\n|---|---|---|---|---|\n";
    std::ostringstream collisions_json;
    const std::vector<std::size_t> collision_sizes =
        quick ? std::vector<std::size_t>{12} : std::vector<std::size_t>{30, 100, 300};
    const std::vector<std::uint32_t> collision_batches =
        quick ? std::vector<std::uint32_t>{1, 4} : std::vector<std::uint32_t>{1, 256, 2048};
    const auto collision_rate = [](BatchBackend backend, const BatchCollisionSetup& one,
                                   std::uint32_t b, std::uint64_t steps) {
        BatchCollisions batch(backend);
        for (std::uint32_t k = 0; k < b; ++k) {
            batch.add(one);
        }
        const Clock::time_point start = Clock::now();
        batch.advance(steps);
        double taken = 0.0;
        for (std::uint32_t k = 0; k < b; ++k) {
            taken += static_cast<double>(batch.steps(k));
        }
        return taken / seconds(start);
    };
    double host_collision_rate = 0.0;
    for (const std::size_t n : collision_sizes) {
        PhysicsParameters physics = paper_profile();
        BatchCollisionSetup one = testing::placed(5, n, 10.0, testing::Aim::at_target, physics);
        one.settle_steps = std::numeric_limits<std::uint64_t>::max() / 4;
        one.approach_steps = std::numeric_limits<std::uint64_t>::max() / 4;
        // At most ~2e12 pair evaluations for the largest row (the script's
        // 5 minutes include the build).
        const std::uint64_t steps = quick ? 1024 : n <= 30 ? 4096 : n <= 100 ? 2048 : 1024;
        for (const std::uint32_t b : collision_batches) {
            // The script's 5 minutes (the build included) leave room for a
            // rerun: rows still to come after 150 s of this program are skipped.
            if (seconds(program_start) > 150.0) {
                collisions << "| " << n << " | " << b << " | skipped (time) | | |\n";
                continue;
            }
            double host_rate = 0.0;
            if (b == 1) {
                host_rate = collision_rate(BatchBackend::host, one, 1, steps);
                host_collision_rate = host_rate;
            }
            double cuda_rate = 0.0;
            if (!host_only) {
                try {
                    cuda_rate = collision_rate(BatchBackend::cuda, one, b, steps);
                } catch (const std::exception& e) {
                    std::fprintf(stderr, "CUDA collisions: %s\n", e.what());
                    return 1;
                }
            }
            const auto text = [](double value, const char* unit) {
                char cell[40];
                std::snprintf(cell, sizeof cell, "%.3g%s", value, unit);
                return value > 0.0 ? std::string(cell) : std::string("—");
            };
            collisions << "| " << n << " | " << b << " | " << text(host_rate, "") << " | "
                       << text(cuda_rate, "") << " | " << text(cuda_rate / host_collision_rate, "×")
                       << " |\n";
            collisions_json << (collisions_json.tellp() > 0 ? "," : "") << "\n {\"n\": " << n
                            << ", \"b\": " << b << ", \"host_collision_steps_per_s\": " << host_rate
                            << ", \"cuda_collision_steps_per_s\": " << cuda_rate << "}";
        }
    }
    table << collisions.str();
    json << ",\n {\"placed_collisions\": [" << collisions_json.str() << "\n ]}";
    json << "\n]\n";
    std::ofstream(out + "/benchmark.json") << json.str();
    const std::string heading =
        std::string("System-steps per second (paper profile, compact clusters; ") +
        (host_only ? "no CUDA back end in this run" : "CUDA back end on this GPU") +
        "). Parity: " + (failures == 0 ? "every batch the same bits" : "FAILED") + ".\n\n";
    std::ofstream(out + "/table.md") << heading << table.str();
    std::printf("%s%s", heading.c_str(), table.str().c_str());
    return failures == 0 ? 0 : 1;
}
