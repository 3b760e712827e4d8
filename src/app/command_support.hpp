// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "dustgrow/core/error.hpp"
#include "dustgrow/physics/parameters.hpp"

#include <CLI/CLI.hpp>

#include <functional>
#include <map>
#include <string>

namespace dustgrow::app {

/// Adds the physics overrides shared by collide and grow (--hamaker-erg,
/// --h-min-cm, --mu-slide, --mu-roll, --k-ratio, --stiffness-const,
/// --dt-factor); defaults are the paper profile.
/// Also the accuracy knobs (--settle-energy-fraction, --min-contact-time-s,
/// --stable-time-s, --vdw-cutoff-radii, --approach-tolerance).
void add_physics_options(CLI::App& command, PhysicsParameters& physics);

/// Adds a seed option: a decimal integer in [0, 2^64 − 1], nothing else (no
/// sign, no wrap-around, no saturation); the error names the value and range.
CLI::Option* add_seed_option(CLI::App& command, const std::string& flag, std::uint64_t& seed,
                             const std::string& help);

/// Adds --profile paper|fast (default paper).
void add_profile_option(CLI::App& command, std::string& profile);

/// After parsing: sets the knobs to the profile's, except those given on the
/// command line. Throws InputError for an unknown profile.
void resolve_profile(const CLI::App& command, const std::string& profile,
                     PhysicsParameters& physics);

/// Prints "COMMAND: OPTION = VALUE is outside the allowed range RANGE" for an
/// InputError, naming the parameter as the user typed it (an option of
/// `names` or of the physics options); returns the bad-input exit status.
int report_input_error(const std::string& command, const InputError& error,
                       const std::map<std::string, std::string>& names);

/// Runs a command's body and turns dustgrow errors into exit statuses: an
/// InputError is reported by report_input_error (status 2), any other error
/// as "COMMAND: message" (status 1).
int run_reporting_errors(const std::string& command,
                         const std::map<std::string, std::string>& names,
                         const std::function<int()>& body);

} // namespace dustgrow::app
