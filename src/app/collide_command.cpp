// SPDX-License-Identifier: GPL-3.0-or-later
#include "command_support.hpp"
#include "commands.hpp"
#include "dustgrow/core/json.hpp"

#include "dustgrow/config.hpp"
#include "dustgrow/core/error.hpp"
#include "dustgrow/dem/two_body.hpp"

#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <string>

namespace dustgrow::app {

namespace {

struct CollideOptions {
    TwoBodySetup setup;
    double time_s = 0.0;
    bool json = false;
    std::string profile = "paper";
};

/// Library parameter names as the user typed them on this command line.
const std::map<std::string, std::string>& option_names() {
    static const std::map<std::string, std::string> names = {
        {"radius_1_cm", "--r1-cm"},     {"radius_2_cm", "--r2-cm"},
        {"speed_cm_s", "--speed-cm-s"}, {"impact_parameter_cm", "--impact-parameter-cm"},
        {"gap_cm", "--gap-cm"},         {"time_s", "--time-s"},
        {"threads", "--threads"},       {"max_steps", "--max-steps"},
    };
    return names;
}

void print_table(const TwoBodyResult& r) {
    const auto row = [](const char* key, const std::string& value, const char* unit) {
        std::printf("  %-18s %-24s %s\n", key, value.c_str(), unit);
    };
    std::printf("dustgrow collide: two-monomer collision\n");
    row("dt_s", format_exact(r.dt_s), "s");
    row("steps", std::to_string(r.steps), "");
    row("k_in_dyn_cm", format_exact(r.k_in_dyn_cm), "dyn/cm");
    row("k_out_dyn_cm", format_exact(r.k_out_dyn_cm), "dyn/cm");
    row("outcome", to_string(r.outcome), r.touched ? "" : "(the monomers never touched)");
    row("restitution", r.restitution ? format_exact(*r.restitution) : "null",
        "outgoing/incoming normal speed");
    row("final_overlap_cm", format_exact(r.final_overlap_cm), "cm (negative: a gap)");
    row("max_overlap_cm", format_exact(r.max_overlap_cm), "cm");
    row("energy_initial_erg", format_exact(r.energy_initial_erg), "erg");
    row("energy_final_erg", format_exact(r.energy_final_erg), "erg");
    row("energy_drift_rel", format_exact(r.energy_drift_rel), "of the initial kinetic energy");
}

std::string to_json(const TwoBodyResult& r, const PhysicsParameters& knobs) {
    JsonObject o;
    o.string("profile", profile_name(knobs))
        .number("dt_factor", knobs.dt_factor)
        .string("hysteresis", to_string(knobs.hysteresis))
        .string("friction", to_string(knobs.friction))
        .number("dt_s", r.dt_s)
        .integer("steps", static_cast<long long>(r.steps))
        .number("k_in_dyn_cm", r.k_in_dyn_cm)
        .number("k_out_dyn_cm", r.k_out_dyn_cm)
        .string("outcome", to_string(r.outcome))
        .number("restitution", r.restitution)
        .number("final_overlap_cm", r.final_overlap_cm)
        .number("max_overlap_cm", r.max_overlap_cm)
        .number("energy_initial_erg", r.energy_initial_erg)
        .number("energy_final_erg", r.energy_final_erg)
        .number("energy_drift_rel", r.energy_drift_rel);
    return o.str();
}

} // namespace

CommandAction add_collide_command(CLI::App& app) {
    auto options = std::make_shared<CollideOptions>();
    TwoBodySetup& s = options->setup;
    PhysicsParameters& p = s.physics;
    CLI::App* cmd = app.add_subcommand(
        "collide", "Collide two monomers and report the outcome (cgs units; the physics "
                   "defaults are the paper profile)");
    cmd->add_option("--r1-cm", s.radius_1_cm, "radius of monomer 1 (cm)")->capture_default_str();
    cmd->add_option("--r2-cm", s.radius_2_cm, "radius of monomer 2 (cm)")->capture_default_str();
    cmd->add_option("--speed-cm-s", s.speed_cm_s, "relative speed (cm/s)")->capture_default_str();
    cmd->add_option("--impact-parameter-cm", s.impact_parameter_cm,
                    "impact parameter (cm); 0 = head-on")
        ->capture_default_str();
    cmd->add_option("--gap-cm", s.gap_cm, "initial surface gap (cm)")->capture_default_str();
    cmd->add_option("--time-s", options->time_s,
                    "simulated time (s); default: until the monomers separate for good, or "
                    "5e-4 s after first contact");
    add_physics_options(*cmd, p);
    add_profile_option(*cmd, options->profile);
    cmd->add_option("--threads", s.threads, "OpenMP threads of the force loop")
        ->capture_default_str();
    cmd->add_option("--max-steps", s.max_steps,
                    "refuse a collision that could take more integration steps (it cannot finish "
                    "in reasonable time)")
        ->capture_default_str();
    cmd->add_flag("--json", options->json, "print one JSON object instead of a table");

    return [options, cmd]() -> int {
        if (!cmd->parsed()) {
            return -1;
        }
        TwoBodySetup setup = options->setup;
        if (cmd->count("--time-s") > 0) {
            setup.time_s = options->time_s;
        }
        return run_reporting_errors("dustgrow collide", option_names(), [&] {
            resolve_profile(*cmd, options->profile, setup.physics);
            const TwoBodyResult result = run_two_body(setup);
            const PhysicsParameters& k = setup.physics;
            if (options->json) {
                std::printf("%s\n", to_json(result, k).c_str());
            } else {
                std::printf("profile %s (dt_factor %s), %s hysteresis, %s friction\n",
                            std::string(profile_name(k)).c_str(), format_exact(k.dt_factor).c_str(),
                            std::string(to_string(k.hysteresis)).c_str(),
                            std::string(to_string(k.friction)).c_str());
                print_table(result);
            }
            return static_cast<int>(exit_ok);
        });
    };
}

} // namespace dustgrow::app
