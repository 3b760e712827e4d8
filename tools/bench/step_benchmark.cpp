// SPDX-License-Identifier: GPL-3.0-or-later
// The integration step on real growth states: every dustgrow aggregate file
// (a growth checkpoint, or a finished aggregate) in the states directory is
// stepped with the paper profile's physics (all pairs) and with the fast
// profile's van der Waals cut-off (the Verlet list), one thread, from its
// stored velocities, spins and contact history. One iteration is one
// velocity-Verlet step (kicks, drift and the force loop), as a growth takes
// it. tools/bench-step turns the output into a table of µs per step, pairs per
// second and the share of near pairs, against a baseline build in the same run.
//
//   dustgrow_bench_step [--states DIR] [Google Benchmark flags...]
// DIR defaults to tools/bench/states of the source tree (committed files).
#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/dem/system.hpp"
#include "dustgrow/physics/stiffness.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#ifndef DUSTGROW_BENCH_STATES_DIR
#define DUSTGROW_BENCH_STATES_DIR "tools/bench/states"
#endif

namespace {

using namespace dustgrow;

struct PairCensus {
    std::size_t pairs = 0;
    std::size_t near = 0;     ///< gap < h_min (contacts included)
    std::size_t touching = 0; ///< gap < 0
};

PairCensus census(const ParticleState& p, double h_min_cm) {
    PairCensus c;
    const std::size_t n = p.size();
    c.pairs = n < 2 ? 0 : n * (n - 1) / 2;
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = i + 1; j < n; ++j) {
            const double d = std::sqrt(norm_squared(p.position(j) - p.position(i)));
            const double gap = d - (p.radius_cm[i] + p.radius_cm[j]);
            c.near += gap < h_min_cm ? 1 : 0;
            c.touching += gap < 0.0 ? 1 : 0;
        }
    }
    return c;
}

/// The cut-off's row paths to time: the automatic choice, and each forced
/// (the calibration of ForceLoopOptions::list_walk_fill). A build without the
/// choice (a baseline) has the automatic one only.
template <class Options>
constexpr bool has_cutoff_paths = requires(Options o) {
    o.cutoff_path;
};

enum class Path { automatic, list, all_pairs };

/// --list-walk-fill X: the automatic rule's threshold for this run (to
/// calibrate it; negative: the build's default).
double list_walk_fill_override = -1.0;

template <class Options>
Options loop_options(Path path) {
    Options options;
    if constexpr (has_cutoff_paths<Options>) {
        using P = decltype(options.cutoff_path);
        options.cutoff_path = path == Path::list        ? P::list
                              : path == Path::all_pairs ? P::all_pairs
                                                        : P::automatic;
        if (list_walk_fill_override >= 0.0) {
            options.list_walk_fill = list_walk_fill_override;
        }
    }
    return options;
}

/// Steps one state with `physics` (its stiffness and Δt from the state's
/// extreme radii at v_ref = 1 cm/s, as for a relaxation).
void step_state(benchmark::State& bench, const GrowthState& growth,
                const PhysicsParameters& physics, Path path) {
    const ParticleState& particles = growth.particles;
    const auto [r_min, r_max] =
        std::minmax_element(particles.radius_cm.begin(), particles.radius_cm.end());
    const StiffnessAndStep springs = stiffness_and_step(physics, *r_min, *r_max, 1.0);
    const PairCoefficients coefficients = pair_coefficients(physics, springs);
    System system(particles, coefficients, springs.dt_s, loop_options<ForceLoopOptions>(path),
                  growth.contacts);
    system.prepare();
    for (auto _ : bench) {
        system.step();
        benchmark::DoNotOptimize(system.particles().x.data());
        benchmark::ClobberMemory();
    }
    const PairCensus c = census(system.particles(), physics.h_min_cm);
    if (physics.vdw_cutoff_radii > 0.0) {
        // The Verlet list's share of all pairs, from a fresh build.
        ForceLoop loop;
        ParticleState p = system.particles();
        ContactList next;
        loop.compute(p, coefficients, system.contacts(), next, HistoryStart::newly_touching);
        bench.counters["list_fill"] =
            c.pairs ? static_cast<double>(loop.neighbour_list_pairs()) / c.pairs : 0.0;
    }
    bench.counters["N"] = static_cast<double>(particles.size());
    bench.counters["pairs_per_s"] = benchmark::Counter(
        static_cast<double>(c.pairs), benchmark::Counter::kIsIterationInvariantRate);
    bench.counters["near_share"] = c.pairs ? static_cast<double>(c.near) / c.pairs : 0.0;
    bench.counters["touching"] = static_cast<double>(c.touching);
    bench.counters["near"] = static_cast<double>(c.near);
}

} // namespace

int main(int argc, char** argv) {
    std::string dir = DUSTGROW_BENCH_STATES_DIR;
    std::vector<char*> args;
    for (int k = 0; k < argc; ++k) {
        if (std::strcmp(argv[k], "--states") == 0 && k + 1 < argc) {
            dir = argv[++k];
        } else if (std::strcmp(argv[k], "--list-walk-fill") == 0 && k + 1 < argc) {
            char* end = nullptr;
            list_walk_fill_override = std::strtod(argv[++k], &end);
            if (end == argv[k] || *end != '\0' || !(list_walk_fill_override >= 0.0)) {
                std::fprintf(stderr,
                             "dustgrow_bench_step: --list-walk-fill %s: not a number in [0, inf)\n",
                             argv[k]);
                return 2;
            }
        } else {
            args.push_back(argv[k]);
        }
    }
    std::vector<std::filesystem::path> files;
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
        if (entry.path().extension() == ".h5") {
            files.push_back(entry.path());
        }
    }
    if (error || files.empty()) {
        std::fprintf(stderr, "dustgrow_bench_step: no .h5 states in %s%s%s\n", dir.c_str(),
                     error ? ": " : "", error ? error.message().c_str() : "");
        return 2;
    }
    std::sort(files.begin(), files.end());
    static std::vector<GrowthState> states; // outlive the registered benchmarks
    states.reserve(files.size());
    for (const auto& file : files) {
        try {
            states.push_back(read_growth_file(file.string()));
        } catch (const std::exception& e) {
            std::fprintf(stderr, "dustgrow_bench_step: %s: %s\n", file.c_str(), e.what());
            return 2;
        }
        const GrowthState& growth = states.back();
        struct Variant {
            Profile profile;
            Path path;
            const char* name;
            Friction friction = Friction::clamped;
        };
        for (const Variant v :
             {Variant{Profile::paper, Path::automatic, "paper"},
              Variant{Profile::paper, Path::automatic, "paper-coordinated", Friction::coordinated},
              Variant{Profile::fast, Path::automatic, "fast"},
              Variant{Profile::fast, Path::list, "fast-list"},
              Variant{Profile::fast, Path::all_pairs, "fast-rows"}}) {
            if (v.path != Path::automatic && !has_cutoff_paths<ForceLoopOptions>) {
                continue;
            }
            PhysicsParameters physics = growth.parameters.physics;
            apply_profile(physics, v.profile);
            physics.friction = v.friction;
            const std::string name = "step/" + file.stem().string() + "/" + v.name;
            benchmark::RegisterBenchmark(name.c_str(), [&growth, physics, v](benchmark::State& s) {
                step_state(s, growth, physics, v.path);
            });
        }
    }
    int count = static_cast<int>(args.size());
    benchmark::Initialize(&count, args.data());
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
