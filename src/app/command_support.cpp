// SPDX-License-Identifier: GPL-3.0-or-later
#include "command_support.hpp"

#include "commands.hpp"

#include <cstdio>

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
    cmd.add_option("--dt-factor", p.dt_factor, "time step factor f_dt")->capture_default_str();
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
