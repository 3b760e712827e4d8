// SPDX-License-Identifier: GPL-3.0-or-later
#include "command_support.hpp"

#include "commands.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <iterator>
#include <system_error>

namespace dustgrow::app {

namespace {

const std::map<std::string, std::string>& physics_option_names() {
    static const std::map<std::string, std::string> names = {
        {"hamaker_erg", "--hamaker-erg"},
        {"h_min_cm", "--h-min-cm"},
        {"mu_slide", "--mu-slide"},
        {"mu_roll", "--mu-roll"},
        {"k_out_over_k_in", "--k-ratio"},
        {"stiffness_const", "--stiffness-const"},
        {"dt_factor", "--dt-factor"},
        {"settle_time_s", "--settle-time-s"},
        {"relax_time_s", "--relax-time-s"},
        {"settle_energy_fraction", "--settle-energy-fraction"},
        {"min_contact_time_s", "--min-contact-time-s"},
        {"stable_time_s", "--stable-time-s"},
        {"vdw_cutoff_radii", "--vdw-cutoff-radii"},
        {"approach_tolerance", "--approach-tolerance"},
        {"rigid_approach_radii", "--rigid-approach-radii"},
        {"profile", "--profile"},
        {"hysteresis", "--hysteresis"},
        {"friction", "--friction"},
    };
    return names;
}

} // namespace

void add_physics_options(CLI::App& cmd, PhysicsParameters& p) {
    cmd.add_option("--hamaker-erg", p.hamaker_erg, "Hamaker constant A (erg); 0 = no cohesion")
        ->capture_default_str();
    cmd.add_option("--h-min-cm", p.h_min_cm, "smallest gap of the van der Waals force (cm)")
        ->capture_default_str();
    cmd.add_option("--mu-slide", p.mu_slide, "kinetic sliding-friction coefficient")
        ->capture_default_str();
    cmd.add_option("--mu-roll", p.mu_roll, "rolling-friction coefficient")->capture_default_str();
    cmd.add_option("--k-ratio", p.k_out_over_k_in,
                   "k_out/k_in in (0, 1]; restitution sqrt(k_out/k_in)")
        ->capture_default_str();
    cmd.add_option("--stiffness-const", p.stiffness_const, "stiffness factor k_C")
        ->capture_default_str();
    cmd.add_option("--dt-factor", p.dt_factor, "time step factor f_dt (accuracy knob)")
        ->capture_default_str();
    cmd.add_option("--settle-energy-fraction", p.settle_energy_fraction,
                   "accuracy knob: end a collision's settle window (and the relaxation) early "
                   "once the internal kinetic energy is below this fraction of one contact's "
                   "binding energy and the contacts are stable; 0 = off, the paper")
        ->capture_default_str();
    cmd.add_option("--min-contact-time-s", p.min_contact_time_s,
                   "with --settle-energy-fraction: least time the projectile has touched (s)")
        ->capture_default_str();
    cmd.add_option("--stable-time-s", p.stable_time_s,
                   "with --settle-energy-fraction: least time the contacts are unchanged (s)")
        ->capture_default_str();
    cmd.add_option("--vdw-cutoff-radii", p.vdw_cutoff_radii,
                   "accuracy knob: no van der Waals force between monomers (other than the "
                   "free projectile) beyond this surface gap in units of the larger radius; "
                   "0 = off, the paper; else >= 1")
        ->capture_default_str();
    cmd.add_option("--approach-tolerance", p.approach_tolerance,
                   "accuracy knob: start the projectile where the target's pull reaches this "
                   "fraction of v^2/r0 (energy-conserving speed); 0 = off, the paper")
        ->capture_default_str();
    cmd.add_option("--rigid-approach-radii", p.rigid_approach_radii,
                   "accuracy knob: until the projectile comes within this surface gap (in units "
                   "of the larger radius) of a target monomer, move the target rigidly and the "
                   "projectile in its far field, on the far field's own step; 0 = off, the "
                   "paper; else [0.5, 1000]")
        ->capture_default_str();
    cmd.add_option_function<std::string>(
           "--hysteresis", [&p](const std::string& text) { p.hysteresis = parse_hysteresis(text); },
           "loading switch of the contact spring: clamped (the default, physics.md 3.2: the "
           "loading surplus never more than stops the approach within one step) or literal (the "
           "paper's switch stepped as written; to measure what the clamp changes)")
        ->check(CLI::IsMember(
            std::vector<std::string>(std::begin(hysteresis_names), std::end(hysteresis_names))));
    cmd.add_option_function<std::string>(
           "--friction", [&p](const std::string& text) { p.friction = parse_friction(text); },
           "discrete form of sliding and rolling friction: clamped (the default: the friction "
           "never more than stops a slip within one step), literal (a fixed magnitude that "
           "overshoots slow slips and chatters; to measure what the clamp changes) or "
           "coordinated (the clamp divided by the larger contact count of the pair's monomers, "
           "so that a monomer's contacts together never reverse its slip)")
        ->check(CLI::IsMember(
            std::vector<std::string>(std::begin(friction_names), std::end(friction_names))));
}

CLI::Option* add_seed_option(CLI::App& cmd, const std::string& flag, std::uint64_t& seed,
                             const std::string& help) {
    const std::string range = "[0, 18446744073709551615] (a decimal integer)";
    return cmd.add_option_function<std::string>(
        flag,
        [&seed, flag, range](const std::string& text) {
            std::uint64_t value = 0;
            const char* end = text.data() + text.size();
            const auto [at, error] = std::from_chars(text.data(), end, value);
            if (text.empty() || text.front() == '+' || error != std::errc() || at != end) {
                throw CLI::ValidationError(flag, flag + " = " + text +
                                                     " is outside the allowed range " + range);
            }
            seed = value;
        },
        help + "; " + range + " (default " + std::to_string(seed) + ")");
}

void add_profile_option(CLI::App& cmd, std::string& profile) {
    cmd.add_option("--profile", profile,
                   "accuracy profile: paper (physics.md, every knob off) or fast (the knobs "
                   "docs/accuracy.md measures; not yet shown to keep every mean within half a SE); "
                   "knob options "
                   "given beside it override it")
        ->capture_default_str();
}

void resolve_profile(const CLI::App& cmd, const std::string& profile, PhysicsParameters& p) {
    PhysicsParameters preset = p;
    apply_profile(preset, parse_profile(profile));
    const PhysicsParameters given = p;
    p = preset;
    // Knobs typed on the command line win over the profile.
    for (const AccuracyKnob& knob : accuracy_knobs) {
        std::string flag = "--" + std::string(knob.name);
        std::replace(flag.begin(), flag.end(), '_', '-');
        if (cmd.count(flag) > 0) {
            p.*knob.member = given.*knob.member;
        }
    }
}

int report_input_error(const std::string& command, const InputError& e,
                       const std::map<std::string, std::string>& names) {
    std::string name = e.parameter();
    if (const auto it = names.find(name); it != names.end()) {
        name = it->second;
    } else if (const auto jt = physics_option_names().find(name);
               jt != physics_option_names().end()) {
        name = jt->second;
    }
    std::fprintf(stderr, "%s: %s = %s is outside the allowed range %s\n", command.c_str(),
                 name.c_str(), e.value().c_str(), e.allowed().c_str());
    return exit_bad_input;
}

int run_reporting_errors(const std::string& command,
                         const std::map<std::string, std::string>& names,
                         const std::function<int()>& body) {
    try {
        return body();
    } catch (const InputError& e) {
        return report_input_error(command, e, names);
    } catch (const Error& e) {
        std::fprintf(stderr, "%s: %s\n", command.c_str(), e.what());
        return exit_failure;
    }
}

} // namespace dustgrow::app
