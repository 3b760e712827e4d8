// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/dem/two_body.hpp"

#include "dustgrow/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace dustgrow {

const char* to_string(TwoBodyOutcome outcome) {
    return outcome == TwoBodyOutcome::stuck ? "stuck" : "separated";
}

void validate(const TwoBodySetup& s) {
    validate(s.physics);
    require_positive("radius_1_cm", s.radius_1_cm);
    require_positive("radius_2_cm", s.radius_2_cm);
    require_non_negative("speed_cm_s", s.speed_cm_s);
    require_non_negative("gap_cm", s.gap_cm);
    const double contact_distance = s.radius_1_cm + s.radius_2_cm + s.gap_cm;
    if (!(s.impact_parameter_cm >= 0.0 && s.impact_parameter_cm < contact_distance)) {
        throw InputError("impact_parameter_cm", format_exact(s.impact_parameter_cm),
                         "[0, r1 + r2 + gap) = [0, " + format_exact(contact_distance) + ")");
    }
    if (s.time_s) {
        require_positive("time_s", *s.time_s);
    }
    if (s.threads < 1) {
        throw InputError("threads", std::to_string(s.threads), "[1, inf)");
    }
    if (s.speed_cm_s == 0.0 && s.physics.hamaker_erg == 0.0) {
        throw InputError("speed_cm_s", "0",
                         "(0, inf) when hamaker_erg = 0 (nothing brings the "
                         "monomers together)");
    }
}

namespace {

/// Two-body quantities of the current state.
struct PairView {
    double distance_cm;
    double overlap_cm;
    double normal_speed_cm_s; ///< d(distance)/dt: > 0 receding
    double relative_speed_squared;
};

PairView view(const ParticleState& p) {
    const Vec3 separation = p.position(1) - p.position(0);
    const Vec3 relative = p.velocity(1) - p.velocity(0);
    const double distance = norm(separation);
    return {distance, p.radius_cm[0] + p.radius_cm[1] - distance,
            dot(relative, separation) / distance, norm_squared(relative)};
}

} // namespace

TwoBodyScene make_two_body_scene(const TwoBodySetup& s) {
    validate(s);
    const PhysicsParameters& physics = s.physics;

    // Centre separation (Δx, b) with |(Δx, b)| = r1 + r2 + gap, centre of mass
    // at the origin, relative velocity −speed x̂ (approaching), momentum zero.
    ParticleState particles;
    const double contact_distance = s.radius_1_cm + s.radius_2_cm + s.gap_cm;
    const double along = std::sqrt(contact_distance * contact_distance -
                                   s.impact_parameter_cm * s.impact_parameter_cm);
    particles.add({}, {}, {}, s.radius_1_cm, physics.density_g_cm3);
    particles.add({}, {}, {}, s.radius_2_cm, physics.density_g_cm3);
    const double m1 = particles.mass_g[0];
    const double m2 = particles.mass_g[1];
    const double share_1 = m2 / (m1 + m2);
    const double share_2 = m1 / (m1 + m2);
    particles.set_position(0, {-along * share_1, -s.impact_parameter_cm * share_1, 0.0});
    particles.set_position(1, {along * share_2, s.impact_parameter_cm * share_2, 0.0});
    particles.set_velocity(0, {s.speed_cm_s * share_1, 0.0, 0.0});
    particles.set_velocity(1, {-s.speed_cm_s * share_2, 0.0, 0.0});

    const auto [r_min, r_max] = particles.radius_range();
    const StiffnessAndStep springs =
        stiffness_and_step(physics, r_min, r_max, reference_speed_cm_s(s.speed_cm_s));
    ForceLoopOptions options;
    options.threads = s.threads;
    return {
        System(std::move(particles), pair_coefficients(physics, springs), springs.dt_s, options),
        springs};
}

TwoBodyResult run_two_body(const TwoBodySetup& s) {
    TwoBodyScene scene = make_two_body_scene(s);
    System& system = scene.system;
    const StiffnessAndStep& springs = scene.springs;
    const PhysicsParameters& physics = s.physics;
    const double r_min = system.particles().radius_range().first;
    const double m1 = system.particles().mass_g[0];
    const double m2 = system.particles().mass_g[1];
    const double reduced_mass = m1 * m2 / (m1 + m2);
    system.prepare();

    TwoBodyResult result;
    result.dt_s = springs.dt_s;
    result.k_in_dyn_cm = springs.k_in_dyn_cm;
    result.k_out_dyn_cm = springs.k_out_dyn_cm;
    const EnergyBreakdown initial = system.energy();
    result.energy_initial_erg = initial.total();
    const double initial_kinetic = initial.translational_erg + initial.rotational_erg;

    auto pair_energy = [&](const PairView& v) {
        const double gap = -v.overlap_cm;
        return 0.5 * reduced_mass * v.relative_speed_squared +
               vdw_potential_erg(s.radius_1_cm, s.radius_2_cm, gap, physics.hamaker_erg,
                                 physics.h_min_cm);
    };

    // What cannot finish is refused before it starts.
    const std::uint64_t fixed_steps =
        s.time_s ? steps_within_bound("the collision", *s.time_s, springs.dt_s, s.max_steps) : 0;
    if (!s.time_s) {
        // The approach as a straight flight four times over (at least 1e-4 s,
        // at most the approach limit), then the time after contact.
        const double flight =
            s.speed_cm_s > 0.0 ? 4.0 * s.gap_cm / s.speed_cm_s : approach_time_limit_s;
        const double approach = std::min(approach_time_limit_s, std::max(1e-4, flight));
        steps_within_bound("the collision", approach + default_time_after_contact_s, springs.dt_s,
                           s.max_steps);
    }
    const std::uint64_t steps_after_contact =
        static_cast<std::uint64_t>(std::ceil(default_time_after_contact_s / springs.dt_s));
    const std::uint64_t approach_steps =
        static_cast<std::uint64_t>(std::ceil(approach_time_limit_s / springs.dt_s));

    PairView current = view(system.particles());
    double incoming_speed = 0.0;
    double outgoing_speed = 0.0;
    bool in_contact = current.overlap_cm > 0.0;
    std::uint64_t first_contact_step = 0;
    // Observes the state after every step; returns true to stop.
    const auto observe = [&](const System& stepped) {
        const PairView before = current;
        current = view(stepped.particles());
        const std::uint64_t step = stepped.steps();
        if (!stepped.all_finite() || !std::isfinite(current.distance_cm)) {
            throw NumericalError("numerical failure at step " + std::to_string(step) +
                                 ": a position or velocity is not finite");
        }
        if (current.overlap_cm > 0.5 * r_min) {
            throw NumericalError(
                "numerical failure at step " + std::to_string(step) + ": overlap " +
                format_exact(current.overlap_cm) +
                " cm exceeds 0.5 r_min = " + format_exact(0.5 * r_min) +
                " cm (the contact is under-resolved: lower dt_factor or raise stiffness_const)");
        }
        result.max_overlap_cm = std::max(result.max_overlap_cm, current.overlap_cm);
        const bool now_in_contact = current.overlap_cm > 0.0;
        if (now_in_contact && !result.touched) {
            result.touched = true;
            first_contact_step = step;
            incoming_speed = -before.normal_speed_cm_s; // just before the first touch
        }
        if (in_contact && !now_in_contact) {
            outgoing_speed = current.normal_speed_cm_s; // just after leaving contact
        }
        in_contact = now_in_contact;
        if (s.time_s) {
            return false; // run_until stops at the fixed step count
        }
        if (!in_contact && current.normal_speed_cm_s > 0.0 && pair_energy(current) >= 0.0) {
            return true; // separated for good
        }
        if (result.touched) {
            return step - first_contact_step >= steps_after_contact;
        }
        if (step >= approach_steps) {
            throw Error("the monomers did not touch within " + format_exact(approach_time_limit_s) +
                        " s of simulated time; give time_s to integrate a near miss");
        }
        return false;
    };
    run_until(system, s.time_s ? fixed_steps : std::numeric_limits<std::uint64_t>::max(), observe);

    result.steps = system.steps();
    const EnergyBreakdown final_energy = system.energy();
    result.energy_final_erg = final_energy.total();
    // Relative to the initial kinetic energy; a collision from rest (speed 0,
    // pulled together by van der Waals alone) has none, so |E_initial| is used.
    const double energy_scale =
        initial_kinetic > 0.0 ? initial_kinetic : std::abs(result.energy_initial_erg);
    result.energy_drift_rel =
        energy_scale > 0.0
            ? std::abs(result.energy_final_erg - result.energy_initial_erg) / energy_scale
            : 0.0;
    result.final_overlap_cm = current.overlap_cm;
    result.final_relative_speed_cm_s = std::sqrt(current.relative_speed_squared);
    const bool bound = in_contact || pair_energy(current) < 0.0;
    result.outcome = bound ? TwoBodyOutcome::stuck : TwoBodyOutcome::separated;
    if (result.outcome == TwoBodyOutcome::separated && result.touched && incoming_speed > 0.0) {
        result.restitution = outgoing_speed / incoming_speed;
    }
    return result;
}

} // namespace dustgrow
