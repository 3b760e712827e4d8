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
/// written exactly: the input of task_identity() and of resume checks. It
/// ends with the model revision and the hysteresis switch (absent for
/// revision 1, the files of the first wave, whose text is unchanged).
std::string canonical_text(const GrowthParameters& parameters);

/// The model revision a canonical text (or a campaign's physics text) records:
/// its `model_revision` line, 1 where it has none (the first wave's).
std::uint32_t model_revision_of(const std::string& text);

/// first_difference() of two canonical texts (or texts that contain them),
/// and, when their model revisions differ, what each revision is: the
/// message of a refused resume or merge.
std::string parameter_difference(const std::string& stored, const std::string& requested);

/// Task identity (physics.md §10): a stable hash of every parameter except
/// the seed. Random numbers are keyed by (seed, task identity).
std::uint64_t task_identity(const GrowthParameters& parameters);

/// What the random draws are keyed by: the hash of the canonical text of the
/// parameters with every accuracy knob at its paper value (without_knobs) and
/// without the model lines (revision, hysteresis). Runs that differ only in
/// knobs, in the hysteresis switch or in the model revision draw the same
/// projectiles (paired comparisons, also with the first wave's code).
std::uint64_t draw_identity(const GrowthParameters& parameters);

} // namespace dustgrow
