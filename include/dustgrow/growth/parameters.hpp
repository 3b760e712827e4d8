// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "dustgrow/physics/parameters.hpp"

#include <cstdint>
#include <string>
#include <string_view>

namespace dustgrow {

/// How an aggregate grows: by simulated collisions (physics.md §6) or by
/// ballistic sequential sticking (§9).
enum class GrowthMethod { collision, sticking };
/// Monomer radii (§8).
enum class RadiusDistribution { constant, lognormal };

std::string_view to_string(GrowthMethod method);
std::string_view to_string(RadiusDistribution distribution);
/// Throw InputError naming the text and the allowed values.
GrowthMethod parse_growth_method(std::string_view text);
RadiusDistribution parse_radius_distribution(std::string_view text);

/// Everything a grown aggregate is a function of (with the seed).
struct GrowthParameters {
    PhysicsParameters physics;
    GrowthMethod method = GrowthMethod::collision;
    RadiusDistribution distribution = RadiusDistribution::constant;
    double temperature_K = 3.0;
    std::uint32_t n_monomers = 30;
    std::uint64_t seed = 1;
    bool relax = true; ///< false: keep the raw aggregate (sticking only)
};

/// Throws InputError naming the first value outside its allowed range.
void validate(const GrowthParameters& parameters);

/// The parameters as canonical text, one `name = value` per line, numbers
/// written exactly: the input of task_identity() and of resume checks.
std::string canonical_text(const GrowthParameters& parameters);

/// Task identity (physics.md §10): a stable hash of every parameter except
/// the seed. Random numbers are keyed by (seed, task identity).
std::uint64_t task_identity(const GrowthParameters& parameters);

/// What the random draws are keyed by: the task identity of the parameters
/// with every accuracy knob at its paper value (without_knobs). Runs that
/// differ only in knobs draw the same projectiles; with the knobs off it is
/// task_identity() itself.
std::uint64_t draw_identity(const GrowthParameters& parameters);

} // namespace dustgrow
