// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstdint>

namespace dustgrow {

/// The discrete forms of the model's switches (physics.md §3.2–3.4).

/// The loading/unloading switch of the contact spring (physics.md §3.2).
enum class Hysteresis : std::uint8_t {
    /// The default: the loading surplus k_in − k_out is limited to what stops
    /// the approach within one step, so resting contacts do not chatter.
    clamped,
    /// The paper's switch stepped literally (k_in whenever d < d_prev); kept
    /// so that the accuracy report can measure what the clamp changes.
    literal,
};

/// The discrete form of kinetic Coulomb friction (sliding §3.3, rolling §3.4).
enum class Friction : std::uint8_t {
    /// The default: the friction force is limited to what stops the slip (or
    /// the rolling) within one step, so it never reverses it. Stepped
    /// literally, a friction of fixed magnitude overshoots every slip slower
    /// than one step's impulse and chatters about v_t = 0, feeding energy in
    /// by ~(μ |F_el| Δt)²/(2 m) per step and contact; as Δt → 0 both are the
    /// continuous model (whose motion at v_t = 0 is the sliding mode).
    clamped,
    /// The reference code's friction stepped as written.
    literal,
    /// The clamp with each contact's bound divided by the larger contact
    /// count of its two monomers (at the previous force evaluation): the
    /// clamps of a monomer's several contacts together stop its slip within
    /// one step instead of reversing it. The clamped form's per-contact bound
    /// overshoots by up to that count, and in compact aggregates (3 to 12
    /// contacts a monomer at N = 59) this feeds energy in at any Δt
    /// (docs/measurements/friction-share.md). Not a default: it changes every
    /// trajectory where a monomer has several contacts.
    coordinated,
};

} // namespace dustgrow
