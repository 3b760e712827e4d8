// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow grow`: one aggregate, checkpointed, resumable.
#include "command_support.hpp"
#include "commands.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/core/text.hpp"
#include "dustgrow/core/time.hpp"
#include "dustgrow/growth/batch_backend.hpp"
#include "dustgrow/growth/growth.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace dustgrow::app {

namespace {

std::atomic<bool> stop_signal{false};

extern "C" void request_stop(int) {
    stop_signal.store(true);
}

struct GrowOptions {
    GrowthParameters parameters;
    std::string method = "collision";
    std::string distribution = "constant";
    std::string profile = "paper";
    std::string engine = "cpu";
    std::string out;
    int threads = 1;
    bool no_relax = false;
    bool trajectory = false;
    bool trajectory_state = false;
    bool resume = false;
    std::string from;     ///< restart from this file's frame
    long long frame = -1; ///< the collision of that frame
    std::uint32_t checkpoint_every = 1;
    double checkpoint_interval_s = 60.0;
    std::uint32_t stop_after_collisions = 0;
    std::uint64_t max_steps = default_max_steps;
};

const std::map<std::string, std::string>& option_names() {
    static const std::map<std::string, std::string> names = {
        {"method", "--method"},
        {"distribution", "--distribution"},
        {"temperature_K", "--temperature-K"},
        {"n_monomers", "--n-monomers"},
        {"relax", "--no-relax"},
        {"threads", "--threads"},
        {"checkpoint_every", "--checkpoint-every"},
        {"max_steps", "--max-steps"},
        {"from", "--from"},
        {"frame", "--frame"},
        {"engine", "--engine"},
    };
    return names;
}

bool ends_with(const std::string& text, const std::string& suffix) {
    return text.size() >= suffix.size() &&
           text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool file_exists(const std::string& path) {
    struct stat info {};
    return ::stat(path.c_str(), &info) == 0;
}

void write_text_output(const GrowOptions& o, const GrowthState& state,
                       const std::string& state_path) {
    const GrowthParameters& p = state.parameters;
    std::ostringstream header;
    header << "dustgrow aggregate: " << state.particles.size() << " monomers, method "
           << to_string(p.method) << ", distribution " << to_string(p.distribution)
           << ", T = " << format_exact(p.temperature_K) << " K, seed " << p.seed << "\n"
           << "full record: " << state_path;
    write_aggregate_text(o.out, state.particles, header.str());
}

int run_grow(GrowOptions& o, const CLI::App& cmd) {
    const std::string name = "dustgrow grow";
    GrowthParameters& p = o.parameters;
    p.method = parse_growth_method(o.method);
    p.distribution = parse_radius_distribution(o.distribution);
    p.relax = !o.no_relax;
    if (o.no_relax && p.method == GrowthMethod::collision) {
        std::fprintf(stderr,
                     "%s: --no-relax is for --method sticking only: a growth by collisions "
                     "always ends with its relaxation (physics.md §7)\n",
                     name.c_str());
        return exit_bad_input;
    }
    resolve_profile(cmd, o.profile, p.physics);
    // cpu: the CPU force loop; batched: the batched engine on the host; cuda:
    // the batched engine on the GPU (the same physics as batched, bit for bit).
    p.physics.engine = o.engine == "cpu" ? Engine::cpu : Engine::batched;
    const BatchBackend backend = o.engine == "cuda" ? BatchBackend::cuda : BatchBackend::host;
    if (std::string why; !batch_backend_available(backend, why)) {
        std::fprintf(stderr,
                     "%s: --engine cuda: %s; use --engine batched for the same results "
                     "on the CPU\n",
                     name.c_str(), why.c_str());
        return exit_bad_input;
    }
    validate(p);
    if (o.threads < 1) {
        throw InputError("threads", std::to_string(o.threads), "[1, inf)");
    }
    if (o.checkpoint_every < 1) {
        throw InputError("checkpoint_every", std::to_string(o.checkpoint_every), "[1, inf)");
    }
    const bool text_output = ends_with(o.out, ".txt");
    if (!text_output && !ends_with(o.out, ".h5")) {
        std::fprintf(stderr, "%s: --out = %s must end in .h5 (HDF5) or .txt (x y z r text)\n",
                     name.c_str(), o.out.c_str());
        return exit_bad_input;
    }
    // With text output the full record (and checkpoint) is kept beside it.
    const std::string state_path = text_output ? o.out + ".h5" : o.out;

    GrowthState state;
    if (!o.from.empty() || o.frame >= 0) {
        // A new growth that starts where a stored one was after collision K.
        if (o.from.empty() || o.frame < 0) {
            throw InputError(o.from.empty() ? "from" : "frame", "(missing)",
                             "--from FILE and --frame K together");
        }
        if (o.resume || file_exists(state_path)) {
            std::fprintf(stderr,
                         "%s: --from starts a new growth: %s must not exist yet (and --resume "
                         "continues it later without --from)\n",
                         name.c_str(), state_path.c_str());
            return exit_bad_input;
        }
        GrowthState stored;
        try {
            stored = read_growth_file(o.from);
        } catch (const ArchiveError& e) {
            std::fprintf(stderr, "%s: --from: %s\n", name.c_str(), e.what());
            return exit_bad_input;
        }
        state = restart_at_frame(stored, static_cast<std::uint32_t>(o.frame), p);
        spdlog::info("starting from {} after collision {} ({} monomers)", o.from, o.frame,
                     state.particles.size());
    } else if (file_exists(state_path)) {
        if (!o.resume) {
            std::fprintf(stderr,
                         "%s: %s exists; pass --resume to continue it, or remove it to start "
                         "anew\n",
                         name.c_str(), state_path.c_str());
            return exit_bad_input;
        }
        try {
            state = read_growth_file(state_path);
        } catch (const ArchiveError& e) {
            std::fprintf(stderr, "%s: cannot resume: %s\n", name.c_str(), e.what());
            return exit_bad_input;
        }
        const std::string difference =
            parameter_difference(canonical_text(state.parameters), canonical_text(p));
        if (!difference.empty() || state.parameters.seed != p.seed) {
            std::fprintf(stderr,
                         "%s: cannot resume %s: it was grown with other parameters (%s); give "
                         "the same options, or another --out\n",
                         name.c_str(), state_path.c_str(),
                         difference.empty() ? ("seed " + std::to_string(state.parameters.seed) +
                                               " vs " + std::to_string(p.seed))
                                                  .c_str()
                                            : difference.c_str());
            return exit_bad_input;
        }
        if (state.phase == GrowthPhase::complete) {
            if (text_output && !file_exists(o.out)) {
                write_text_output(o, state, state_path);
            }
            std::printf("%s is already complete; nothing to do\n", state_path.c_str());
            return exit_ok;
        }
        spdlog::info("resuming {}: {} of {} collisions done, {}", state_path,
                     state.collisions.size(), state.collisions_total(), to_string(state.phase));
    } else {
        if (o.resume) {
            spdlog::info("{} does not exist yet: starting a new growth", state_path);
        }
        state = start_growth(p);
    }

    {
        const PhysicsParameters& k = state.parameters.physics;
        spdlog::info("profile {}: dt_factor {}, settle_energy_fraction {}, min_contact_time_s {}, "
                     "stable_time_s {}, vdw_cutoff_radii {}, approach_tolerance {}, "
                     "rigid_approach_radii {}; model revision {}, {} hysteresis, {} friction; "
                     "engine {} ({})",
                     profile_name(k), k.dt_factor, k.settle_energy_fraction, k.min_contact_time_s,
                     k.stable_time_s, k.vdw_cutoff_radii, k.approach_tolerance,
                     k.rigid_approach_radii, k.model_revision, to_string(k.hysteresis),
                     to_string(k.friction), to_string(k.engine), to_string(backend));
    }
    RunProvenance provenance;
    provenance.threads = o.threads;
    const auto started = std::chrono::steady_clock::now();
    const auto save = [&](const GrowthState& s) {
        provenance.total_wall_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        write_growth_file(state_path, s, provenance);
    };
    try {
        save(state); // also proves the path is writable before any work
    } catch (const ArchiveError& e) {
        std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
        return exit_bad_input;
    }

    const bool terminal = ::isatty(STDERR_FILENO) != 0;
    const std::uint32_t done_at_start = static_cast<std::uint32_t>(state.collisions.size());
    GrowthControl control;
    control.force_loop.threads = o.threads;
    control.batch_backend = backend;
    control.checkpoint_every = o.checkpoint_every;
    control.relax_checkpoint_interval_s = o.checkpoint_interval_s;
    if (cmd.count("--stop-after-collisions") > 0) {
        control.stop_after_collisions = o.stop_after_collisions;
    }
    control.stop_requested = &stop_signal;
    control.record_trajectory = o.trajectory || o.trajectory_state;
    control.record_trajectory_state = o.trajectory_state;
    control.checkpoint = save;
    control.on_collision = [&](const GrowthState& s, const CollisionRecord& r) {
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        const auto done = static_cast<std::uint32_t>(s.collisions.size());
        const double per_collision = elapsed / std::max<std::uint32_t>(1, done - done_at_start);
        const double remaining = per_collision * s.collisions_remaining();
        if (terminal) {
            std::fprintf(stderr, "\r[grow] collision %u/%u  elapsed %s  remaining ~%s   ", done,
                         s.collisions_total(), clock_text(elapsed).c_str(),
                         clock_text(remaining).c_str());
            std::fflush(stderr);
        } else if (s.parameters.method == GrowthMethod::sticking) {
            // No dynamics: a line per tenth of the growth, not per monomer.
            const std::uint32_t total = s.collisions_total();
            const std::uint32_t tenth = std::max<std::uint32_t>(1, total / 10);
            if (done % tenth == 0 || done == total) {
                spdlog::info("sticking: {}/{} monomers added, elapsed {}", done, total,
                             clock_text(elapsed));
            }
        } else {
            spdlog::info("collision {}/{}: r_p {:.4g} cm, v {:.4g} cm/s, misses {}, ejections {}, "
                         "dt retries {}, {} steps (+{} retried, +{} discarded), {:.2f} s",
                         done, s.collisions_total(), r.projectile_radius_cm, r.speed_cm_s, r.misses,
                         r.ejections, r.dt_retries, r.steps, r.retried_steps, r.discarded_steps,
                         r.wall_s);
        }
    };
    control.max_steps = o.max_steps;
    control.on_event = [&](std::uint32_t index, const std::string& event) {
        const std::string what =
            index == 0 ? std::string("final relaxation") : "collision " + std::to_string(index);
        if (terminal) {
            std::fprintf(stderr, "\r[grow] %s: %s\033[K", what.c_str(), event.c_str());
            std::fflush(stderr);
        } else {
            spdlog::info("{}: {}", what, event);
        }
    };
    control.on_retry = [](std::uint32_t index, std::uint32_t halvings, std::uint64_t steps,
                          const std::string& failure) {
        const std::string what =
            index == 0 ? std::string("final relaxation") : "collision " + std::to_string(index);
        spdlog::warn("{}: numerical failure ({}); {} steps redone with dt / {}", what, failure,
                     steps, 1u << halvings);
    };
    control.on_relax_progress = [&](const GrowthState& s) {
        if (terminal) {
            std::fprintf(stderr, "\r[grow] relaxing %5.1f %%   ",
                         100.0 * static_cast<double>(s.relax_steps_done) /
                             static_cast<double>(std::max<std::uint64_t>(1, s.relax_steps_total)));
            std::fflush(stderr);
        }
    };

    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
    GrowthStatus status;
    try {
        status = continue_growth(state, control);
    } catch (const NumericalError& e) {
        if (terminal) {
            std::fprintf(stderr, "\n");
        }
        std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
        return exit_failure;
    }
    if (terminal) {
        std::fprintf(stderr, "\n");
    }
    if (status == GrowthStatus::stopped) {
        std::fprintf(stderr,
                     "%s: stopped after %zu of %u collisions (%s); resumable with --resume\n",
                     name.c_str(), state.collisions.size(), state.collisions_total(),
                     std::string(to_string(state.phase)).c_str());
        return exit_stopped;
    }
    save(state);
    if (text_output) {
        write_text_output(o, state, state_path);
    }
    std::uint64_t steps = 0;
    std::uint64_t retried = 0;
    std::uint64_t discarded = 0;
    std::uint64_t far_steps = 0;
    double collision_wall = 0.0;
    for (const CollisionRecord& r : state.collisions) {
        steps += r.steps;
        retried += r.retried_steps;
        discarded += r.discarded_steps;
        far_steps += r.rigid_approach_steps;
        collision_wall += r.wall_s;
    }
    const std::uint64_t every_step = steps + retried + discarded;
    const double collisions = std::max<double>(1.0, static_cast<double>(state.collisions.size()));
    std::printf("grew %zu monomers (%s, %s, T = %s K, seed %llu) into %s\n", state.particles.size(),
                std::string(to_string(p.method)).c_str(),
                std::string(to_string(p.distribution)).c_str(),
                format_exact(p.temperature_K).c_str(), static_cast<unsigned long long>(p.seed),
                o.out.c_str());
    std::printf("  collisions: %zu, %.4g steps and %.3g s each on average (%.3g %% more steps "
                "redone after dt halvings, %.3g %% discarded with misses and ejections), %.3g "
                "steps/s\n",
                state.collisions.size(), static_cast<double>(steps) / collisions,
                collision_wall / collisions,
                100.0 * static_cast<double>(retried) / std::max<double>(1.0, steps),
                100.0 * static_cast<double>(discarded) / std::max<double>(1.0, steps),
                collision_wall > 0 ? static_cast<double>(every_step) / collision_wall : 0.0);
    if (far_steps > 0) {
        std::printf("  rigid approach: %.4g far-field steps per collision on average (one pass "
                    "over the target's monomers each; not in the steps above)\n",
                    static_cast<double>(far_steps) / collisions);
    }
    const std::uint64_t relax_every_step = state.relax_steps_done + state.relax_retried_steps;
    std::printf("  relaxation: %llu steps (%llu more redone after dt halvings), %.3g s, %.3g "
                "steps/s, %.1f %% of the wall time\n",
                static_cast<unsigned long long>(state.relax_steps_done),
                static_cast<unsigned long long>(state.relax_retried_steps), state.relax_wall_s,
                state.relax_wall_s > 0 ? static_cast<double>(relax_every_step) / state.relax_wall_s
                                       : 0.0,
                100.0 * state.relax_wall_s / std::max(1e-300, state.relax_wall_s + collision_wall));
    return exit_ok;
}

} // namespace

CommandAction add_grow_command(CLI::App& app) {
    auto options = std::make_shared<GrowOptions>();
    GrowOptions& o = *options;
    GrowthParameters& p = o.parameters;
    CLI::App* cmd = app.add_subcommand(
        "grow", "Grow one aggregate by sequential collisions (DEM) or sequential sticking, "
                "relax it and write it to a file; checkpointed and resumable");
    cmd->add_option("--method", o.method, "collision | sticking")->capture_default_str();
    cmd->add_option("--distribution", o.distribution, "monomer radii: constant | lognormal")
        ->capture_default_str();
    cmd->add_option("--temperature-K", p.temperature_K, "gas temperature (K), > 0")
        ->capture_default_str();
    cmd->add_option("--n-monomers", p.n_monomers, "final number of monomers, >= 2")
        ->capture_default_str();
    add_seed_option(*cmd, "--seed", p.seed, "random seed");
    cmd->add_option("--out", o.out,
                    "output file: FILE.h5, or FILE.txt (x y z r in cm, with "
                    "the full record in FILE.txt.h5)")
        ->required();
    add_physics_options(*cmd, p.physics);
    add_profile_option(*cmd, o.profile);
    cmd->add_option("--engine", o.engine,
                    "what integrates the collisions: cpu (the CPU force loop), batched (the "
                    "batched engine's own association of the force sums, on the CPU) or cuda "
                    "(the batched engine on the GPU: batched's results bit for bit; exit 2 "
                    "without a usable GPU). batched and cuda are one physics setting, part of "
                    "the growth's identity; the final relaxation runs on the same engine")
        ->check(CLI::IsMember({"cpu", "batched", "cuda"}))
        ->capture_default_str();
    cmd->add_option("--settle-time-s", p.physics.settle_time_s,
                    "simulated time per collision after first contact (s)")
        ->capture_default_str();
    cmd->add_option("--relax-time-s", p.physics.relax_time_s, "final relaxation time (s)")
        ->capture_default_str();
    cmd->add_option("--threads", o.threads, "OpenMP threads (results do not depend on it)")
        ->capture_default_str();
    cmd->add_flag("--no-relax", o.no_relax, "keep the raw aggregate (sticking only)");
    cmd->add_flag("--trajectory", o.trajectory, "store the monomers after every collision");
    cmd->add_flag("--trajectory-state", o.trajectory_state,
                  "--trajectory with the full state of every frame (velocities, spins, forces, "
                  "contact history): a restartable target for --from");
    cmd->add_option("--from", o.from,
                    "start from the frame --frame K of this file (grown with "
                    "--trajectory-state): the same growth, with any accuracy knobs; the next "
                    "collisions draw what the stored growth drew");
    cmd->add_option("--frame", o.frame, "with --from: the collision after which to start");
    cmd->add_option("--checkpoint-every", o.checkpoint_every,
                    "write the checkpoint every K collisions")
        ->capture_default_str();
    cmd->add_option("--checkpoint-interval-s", o.checkpoint_interval_s,
                    "during relaxation, write the checkpoint this often (wall seconds)")
        ->capture_default_str();
    cmd->add_flag("--resume", o.resume, "continue the growth in --out (same options)");
    cmd->add_option("--stop-after-collisions", o.stop_after_collisions,
                    "stop cleanly (resumable, exit status 3) once K collisions are done");
    cmd->add_option("--max-steps", o.max_steps,
                    "refuse a collision or relaxation that would take more integration steps "
                    "(it cannot finish in reasonable time)")
        ->capture_default_str();
    return [options, cmd]() -> int {
        if (!cmd->parsed()) {
            return -1;
        }
        spdlog::set_default_logger(spdlog::stderr_color_mt("grow"));
        spdlog::set_pattern("[%Y-%m-%d %H:%M:%S] %v");
        return run_reporting_errors("dustgrow grow", option_names(),
                                    [&] { return run_grow(*options, *cmd); });
    };
}

} // namespace dustgrow::app
