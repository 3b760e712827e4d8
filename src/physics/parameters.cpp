// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/physics/parameters.hpp"

#include "dustgrow/core/constants.hpp"
#include "dustgrow/core/error.hpp"

#include <cmath>
#include <string>

namespace dustgrow {

double sphere_mass_g(double radius_cm, double density_g_cm3) {
    return 4.0 / 3.0 * constants::pi * density_g_cm3 * radius_cm * radius_cm * radius_cm;
}

void require_positive(std::string_view name, double value) {
    if (!(value > 0.0) || !std::isfinite(value)) {
        throw InputError(std::string(name), format_exact(value), "(0, inf)");
    }
}

void require_non_negative(std::string_view name, double value) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
        throw InputError(std::string(name), format_exact(value), "[0, inf)");
    }
}

namespace {

/// A model switch's value as its name in hysteresis_names / friction_names
/// (the enum's order).
template <class Switch, std::size_t N>
std::string_view switch_name(const std::string_view (&names)[N], Switch value) {
    const auto k = static_cast<std::size_t>(value);
    return k < N ? names[k] : std::string_view("(invalid)");
}

template <std::size_t N>
std::string allowed_names(const std::string_view (&names)[N]) {
    std::string out;
    for (const std::string_view name : names) {
        out += (out.empty() ? "" : ", ") + std::string(name);
    }
    return out;
}

template <class Switch, std::size_t N>
Switch parse_switch(const std::string_view (&names)[N], std::string_view name,
                    std::string_view text) {
    for (std::size_t k = 0; k < N; ++k) {
        if (text == names[k]) {
            return static_cast<Switch>(k);
        }
    }
    throw InputError(std::string(name), std::string(text), allowed_names(names));
}

template <class Switch, std::size_t N>
void require_switch(const std::string_view (&names)[N], std::string_view name, Switch value) {
    if (static_cast<std::size_t>(value) >= N) {
        throw InputError(std::string(name), std::to_string(static_cast<int>(value)),
                         allowed_names(names));
    }
}

} // namespace

void validate(const PhysicsParameters& p) {
    require_positive("density_g_cm3", p.density_g_cm3);
    require_positive("radius_cm", p.radius_cm);
    require_non_negative("lognormal_sigma", p.lognormal_sigma);
    require_non_negative("hamaker_erg", p.hamaker_erg);
    require_positive("h_min_cm", p.h_min_cm);
    require_non_negative("mu_slide", p.mu_slide);
    require_non_negative("mu_roll", p.mu_roll);
    if (!(p.k_out_over_k_in > 0.0 && p.k_out_over_k_in <= 1.0)) {
        throw InputError("k_out_over_k_in", format_exact(p.k_out_over_k_in), "(0, 1]");
    }
    require_positive("stiffness_const", p.stiffness_const);
    if (!(p.max_overlap > 0.0 && p.max_overlap < 0.5)) {
        throw InputError("max_overlap", format_exact(p.max_overlap), "(0, 0.5)");
    }
    require_positive("dt_factor", p.dt_factor);
    require_positive("settle_time_s", p.settle_time_s);
    require_positive("relax_time_s", p.relax_time_s);
    require_non_negative("settle_energy_fraction", p.settle_energy_fraction);
    require_positive("min_contact_time_s", p.min_contact_time_s);
    require_positive("stable_time_s", p.stable_time_s);
    if (!(p.vdw_cutoff_radii == 0.0 ||
          (p.vdw_cutoff_radii >= 1.0 && std::isfinite(p.vdw_cutoff_radii)))) {
        throw InputError("vdw_cutoff_radii", format_exact(p.vdw_cutoff_radii),
                         "0 (off) or [1, inf)");
    }
    if (!(p.approach_tolerance >= 0.0 && p.approach_tolerance < 1.0)) {
        throw InputError("approach_tolerance", format_exact(p.approach_tolerance),
                         "[0, 1) (0 = off)");
    }
    if (!(p.rigid_approach_radii == 0.0 ||
          (p.rigid_approach_radii >= 0.5 && p.rigid_approach_radii <= 1000.0))) {
        throw InputError("rigid_approach_radii", format_exact(p.rigid_approach_radii),
                         "0 (off) or [0.5, 1000]");
    }
    require_switch(hysteresis_names, "hysteresis", p.hysteresis);
    require_switch(friction_names, "friction", p.friction);
    if (p.engine != Engine::cpu && p.engine != Engine::batched) {
        throw InputError("engine", std::to_string(static_cast<int>(p.engine)), "cpu, batched");
    }
    if (p.model_revision < 1 || p.model_revision > current_model_revision) {
        throw InputError("model_revision", std::to_string(p.model_revision),
                         "[1, " + std::to_string(current_model_revision) + "]");
    }
}

void require_current_model(const PhysicsParameters& p) {
    if (p.model_revision != current_model_revision) {
        throw InputError("model_revision", std::to_string(p.model_revision),
                         std::to_string(current_model_revision) + " (this dustgrow integrates " +
                             std::string(describe_model_revision(current_model_revision)) +
                             " only)");
    }
}

std::string_view to_string(Hysteresis hysteresis) {
    return switch_name(hysteresis_names, hysteresis);
}

Hysteresis parse_hysteresis(std::string_view text) {
    return parse_switch<Hysteresis>(hysteresis_names, "hysteresis", text);
}

std::string_view to_string(Engine engine) {
    return engine == Engine::batched ? "batched" : "cpu";
}

Engine parse_engine(std::string_view text) {
    if (text == "cpu") {
        return Engine::cpu;
    }
    if (text == "batched") {
        return Engine::batched;
    }
    throw InputError("engine", std::string(text), "cpu, batched");
}

std::string_view to_string(Friction friction) {
    return switch_name(friction_names, friction);
}

Friction parse_friction(std::string_view text) {
    return parse_switch<Friction>(friction_names, "friction", text);
}

std::string_view describe_model_revision(std::uint32_t revision) {
    switch (revision) {
    case 1:
        return "model revision 1 (before the numerics fix: the literal loading switch and "
               "friction, the reference code's rolling torques, the window-by-window energy "
               "rule)";
    case 2:
        return "model revision 2 (physics.md §3.2 clamped hysteresis, §3.4-3.5 the rolling "
               "couple, §6.3 the accumulated energy rule, clamped friction)";
    default:
        return "an unknown model revision (written by a newer dustgrow?)";
    }
}

namespace {

/// The parameters with the knobs of `profile`: the paper defaults, or the
/// fast values (docs/accuracy.md measures each).
PhysicsParameters profile_knobs(Profile profile) {
    PhysicsParameters p;
    if (profile == Profile::fast) {
        p.settle_energy_fraction = 0.01;
        p.min_contact_time_s = 2.0e-5;
        p.stable_time_s = 2.0e-5;
        p.vdw_cutoff_radii = 3.0;
        p.approach_tolerance = 1.0e-3;
    }
    return p;
}

} // namespace

Profile parse_profile(std::string_view text) {
    if (text == "paper") {
        return Profile::paper;
    }
    if (text == "fast") {
        return Profile::fast;
    }
    throw InputError("profile", std::string(text), "paper, fast");
}

std::string_view to_string(Profile profile) {
    return profile == Profile::paper ? "paper" : "fast";
}

void apply_profile(PhysicsParameters& p, Profile profile) {
    const PhysicsParameters preset = profile_knobs(profile);
    for (const AccuracyKnob& knob : accuracy_knobs) {
        p.*knob.member = preset.*knob.member;
    }
}

std::string_view profile_name(const PhysicsParameters& p) {
    for (const Profile profile : {Profile::paper, Profile::fast}) {
        const PhysicsParameters preset = profile_knobs(profile);
        bool same = true;
        for (const AccuracyKnob& knob : accuracy_knobs) {
            same = same && p.*knob.member == preset.*knob.member;
        }
        if (same) {
            return to_string(profile);
        }
    }
    return "custom";
}

PhysicsParameters without_knobs(const PhysicsParameters& p) {
    PhysicsParameters out = p;
    apply_profile(out, Profile::paper);
    out.engine = Engine::cpu; // both engines draw the same projectiles
    return out;
}

} // namespace dustgrow
