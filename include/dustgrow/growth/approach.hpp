// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The short approach (a fast-path knob, accuracy.md; off in the paper
/// profile). Instead of stepping the whole system through the long, nearly
/// empty approach, the projectile starts further along its line, where the
/// target's van der Waals pull first gives the relative motion an
/// acceleration of `tolerance` × v²/r₀ (the pull that changes the relative
/// speed by the fraction `tolerance` over one r₀), with the speed energy
/// conservation through the target's potential gives it there:
///   ½ μ v'² = ½ μ v² − [U(s) − U(0)],  μ = m_p M_t/(m_p + M_t).
/// What the target would have done meanwhile (rotate, vibrate) and the bend
/// of the path are neglected: that is the knob's error, measured by the
/// accuracy report. The start is never closer than one r₀ of travel before
/// the straight-line first touch.

#include "dustgrow/core/vec3.hpp"
#include "dustgrow/dem/particles.hpp"
#include "dustgrow/physics/parameters.hpp"

namespace dustgrow {

struct ShortApproach {
    double advance_cm = 0.0;     ///< how far the start moved along +d̂
    double speed_cm_s = 0.0;     ///< relative speed at the new start
    double skipped_time_s = 0.0; ///< the time the skipped stretch takes at that speed profile
};

/// The target's van der Waals potential energy with a projectile of radius
/// `projectile_radius_cm` centred at `position_cm` (erg, ≤ 0).
double target_potential_erg(const ParticleState& target, const Vec3& position_cm,
                            double projectile_radius_cm, const PhysicsParameters& physics);

/// Magnitude of the target's van der Waals force on that projectile (dyn).
double target_pull_dyn(const ParticleState& target, const Vec3& position_cm,
                       double projectile_radius_cm, const PhysicsParameters& physics);

/// The short approach for a projectile at `start_cm` moving along `direction`
/// (unit) at relative speed `speed_cm_s` towards a target at rest; `tolerance`
/// in (0, 1). Returns advance 0 (nothing skipped) when the pull is already
/// significant at the start or the line never touches the target.
ShortApproach short_approach(const ParticleState& target, const PhysicsParameters& physics,
                             const Vec3& start_cm, const Vec3& direction,
                             double projectile_radius_cm, double projectile_mass_g,
                             double target_mass_g, double speed_cm_s, double tolerance);

} // namespace dustgrow
