// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "dustgrow/physics/hysteresis.hpp"

#include <cstdint>
#include <string_view>

namespace dustgrow {

/// Revision of the model this code integrates. Results of different
/// revisions differ, so files and archives of another revision never resume
/// or merge with this one (the revision is part of canonical_text()).
///   1: the first wave (the paper's switch stepped literally, the reference
///      code's rolling torques, E_low judged window by window);
///   2: physics.md §3.2 clamped hysteresis (or `hysteresis = literal`),
///      §3.4–3.5 the rolling couple, §6.3 the accumulated energy rule with
///      its rounding floor, and clamped friction (or `friction = literal`:
///      the discrete form of §3.3–3.4 that never reverses a slip).
inline constexpr std::uint32_t current_model_revision = 2;

/// Which engine's association integrates a collision (PhysicsParameters::engine).
enum class Engine { cpu, batched };

/// Parameters of the model (physics.md §1), cgs, units in every name. The
/// defaults are the paper profile. The field names double as the keys of a
/// campaign manifest's [physics] table.
struct PhysicsParameters {
    double density_g_cm3 = 2.25;     ///< ρ, monomer material density (amorphous carbon)
    double radius_cm = 1.0e-5;       ///< r₀, constant radius; scale of the lognormal
    double lognormal_sigma = 0.2;    ///< σ, width of ln r
    double hamaker_erg = 4.7e-12;    ///< A, Hamaker constant
    double h_min_cm = 5.0e-6;        ///< smallest surface gap used in the van der Waals force
    double mu_slide = 0.1;           ///< μ_s, kinetic sliding-friction coefficient
    double mu_roll = 1.0e-5;         ///< μ_r, rolling-friction coefficient
    double k_out_over_k_in = 0.4;    ///< c = k_out/k_in; restitution √c
    double stiffness_const = 3000.0; ///< k_C, dimensionless factor of the stiffness law (§4)
    double max_overlap = 0.1;        ///< ω_max, target overlap as a fraction of radius (§4)
    double dt_factor = 0.01;         ///< f_dt, dt = f_dt √(m_min/k_eff) (§4)
    double settle_time_s = 5.0e-4;   ///< simulated time per collision after first contact (§6)
    double relax_time_s = 1.0e-2;    ///< final relaxation time (§7)
    // Fast-path knob (accuracy.md), off in the paper profile: the early end
    // of the settle window (growth/settling.hpp). 0 = off.
    double settle_energy_fraction = 0.0; ///< internal KE limit / one contact's |U(h_min)|
    double min_contact_time_s = 2.0e-5;  ///< least time the projectile has touched
    double stable_time_s = 2.0e-5;       ///< least time the contact graph is unchanged
    // Fast-path knob: the van der Waals cut-off. Pairs other than the free
    // projectile's feel no van der Waals force beyond a surface gap of
    // vdw_cutoff_radii × the larger radius (dem/force_loop.hpp). 0 = off.
    double vdw_cutoff_radii = 0.0;
    // Fast-path knob: the short approach (growth/approach.hpp). The projectile
    // starts on its line where the target's pull gives the relative motion an
    // acceleration of approach_tolerance × v²/r₀, with the speed that pull
    // would have given it. 0 = off (the full approach is stepped).
    double approach_tolerance = 0.0;
    // Fast-path knob: the rigid approach (growth/rigid_approach.hpp). Until
    // the projectile comes within rigid_approach_radii × the larger radius
    // (surface gap) of some target monomer, the target moves as a rigid body
    // and the projectile in its van der Waals far field, on a step set by
    // that far field. 0 = off (the whole system is stepped throughout).
    double rigid_approach_radii = 0.0;
    /// The loading switch of the contact spring (§3.2): clamped in every
    /// profile; `literal` to measure what the clamp changes.
    Hysteresis hysteresis = Hysteresis::clamped;
    /// The discrete form of sliding and rolling friction: clamped in every
    /// profile; `literal` to measure what the clamp changes.
    Friction friction = Friction::clamped;
    /// Whose association of the force sums integrates the collisions: the CPU
    /// force loop's (`cpu`, the default) or the batched engine's (`batched`,
    /// dem/batch_kernel.hpp; on the host or on a GPU, the same bits). Their
    /// forces agree to round-off, not bit for bit, so the engine is part of a
    /// run's identity (not of its draws). The final relaxation runs on the
    /// same engine as the collisions.
    Engine engine = Engine::cpu;
    /// The model revision the parameters belong to (current_model_revision
    /// for everything this code runs; files of older code read back with theirs).
    std::uint32_t model_revision = current_model_revision;
};

/// The model switches' names, in their enums' order (to_string, the parsers,
/// the manifest and the command line all take them from here).
inline constexpr std::string_view hysteresis_names[] = {"clamped", "literal"};
inline constexpr std::string_view friction_names[] = {"clamped", "literal", "coordinated"};
std::string_view to_string(Hysteresis hysteresis);
/// Throws InputError naming the text and the allowed values (hysteresis_names).
Hysteresis parse_hysteresis(std::string_view text);
std::string_view to_string(Engine engine);
/// Throws InputError naming the text and the allowed values ("cpu", "batched").
Engine parse_engine(std::string_view text);
std::string_view to_string(Friction friction);
/// Throws InputError naming the text and the allowed values (friction_names).
Friction parse_friction(std::string_view text);
/// What a model revision changed, for messages that refuse to mix revisions.
std::string_view describe_model_revision(std::uint32_t revision);

/// The accuracy profiles (accuracy.md): `paper` is physics.md with every
/// fast-path knob off; `fast` sets the knobs to the values docs/accuracy.md
/// measures (it does not yet show every ensemble mean within half a standard
/// error). A profile sets only the knobs (dt_factor, the early end rule,
/// the van der Waals cut-off, the short approach); the model's parameters
/// are untouched.
enum class Profile { paper, fast };

/// One accuracy knob: its parameter name (also its manifest key; the command
/// line option is "--" + the name with '_' → '-') and its field.
struct AccuracyKnob {
    std::string_view name;
    double PhysicsParameters::*member;
};
/// Every knob a profile sets.
inline constexpr AccuracyKnob accuracy_knobs[] = {
    {"dt_factor", &PhysicsParameters::dt_factor},
    {"settle_energy_fraction", &PhysicsParameters::settle_energy_fraction},
    {"min_contact_time_s", &PhysicsParameters::min_contact_time_s},
    {"stable_time_s", &PhysicsParameters::stable_time_s},
    {"vdw_cutoff_radii", &PhysicsParameters::vdw_cutoff_radii},
    {"approach_tolerance", &PhysicsParameters::approach_tolerance},
    {"rigid_approach_radii", &PhysicsParameters::rigid_approach_radii},
};

/// Throws InputError naming the text and the allowed values ("paper", "fast").
Profile parse_profile(std::string_view text);
std::string_view to_string(Profile profile);
/// Sets the knobs of `parameters` to those of `profile`.
void apply_profile(PhysicsParameters& parameters, Profile profile);
/// "paper" or "fast" when every knob has that profile's value, else "custom":
/// what outputs record beside the knob values themselves.
std::string_view profile_name(const PhysicsParameters& parameters);
/// The parameters with every knob reset to the paper profile: what the random
/// draws are keyed by, so that runs differing only in knobs see the same
/// projectiles (common random numbers, a paired comparison).
PhysicsParameters without_knobs(const PhysicsParameters& parameters);

/// Mass of a solid sphere, m = (4/3)πρr³ (physics.md §2).
double sphere_mass_g(double radius_cm, double density_g_cm3);

/// The paper profile (physics.md §1): the defaults above.
inline PhysicsParameters paper_profile() {
    return {};
}

/// Throws InputError naming the first parameter outside its allowed range.
/// Any known model revision passes (parameters of older files are described
/// and identified); running needs require_current_model().
void validate(const PhysicsParameters& parameters);
/// Throws InputError unless the parameters are of current_model_revision:
/// what every integration checks before it runs.
void require_current_model(const PhysicsParameters& parameters);

/// Throws InputError(name, value, "> 0") unless value > 0 and finite.
void require_positive(std::string_view name, double value);
/// Throws InputError(name, value, ">= 0") unless value >= 0 and finite.
void require_non_negative(std::string_view name, double value);

} // namespace dustgrow
