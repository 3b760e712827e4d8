// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// Numerical-failure detection during a run (physics.md §6.3): a NaN; an
/// overlap above 0.5 r_min; or energy created from nothing. This model can
/// only lose energy, so E_low = KE + U_vdW + Σ k_out δ²/4 never rises in
/// continuous time. Every energy_window steps E_low is compared with the
/// lowest value it took at any earlier check of the same run (the running
/// minimum, starting at E_low at launch); a rise above it of more than
///   ε = max(1e-3 |U(h_min)| of the smallest pair, 64 · 2⁻⁵² · Σ|terms of E_low|)
/// is a failure (no energy rule without cohesion, A = 0: it has no scale
/// there). The floor keeps ε above the rounding of E_low itself (with
/// very unequal radii 1e-3 |U(h_min)| can fall below it). It also counts the
/// rounding of the integration: a position update x += v Δt moves x by v Δt
/// only to within half a unit in the last place of x, and the force does the
/// work F·v Δt on the kinetic energy whether or not x moved. A monomer of
/// 1e-12 cm on one of 1e-9 cm sits in coordinates whose last place (~1e-25
/// cm) exceeds its whole motion in a step: its contact spring accelerates it
/// for thousands of steps while x stands still, and creates kinetic energy
/// that no smaller Δt removes (a smaller Δt freezes x longer). W, the energy
/// the integration's rounding created, adds up every step the positions'
/// share exactly (System::rounding_work_erg: ½(F_old + F_new)·e with e
/// the displacement rounding left out, signed) and a bound on the kicks'
/// share (2⁻⁵² Σ_i (m_i v_i² + I_i ω_i²): half an ulp of each velocity
/// component per half kick). It is added to the floor:
///   ε = max(1e-3 |U(h_min)|, 64 · 2⁻⁵² · Σ|terms| + max(0, W − W at the minimum)).
/// At the paper's radii rounding errors of either sign cancel and W stays
/// orders of magnitude below 1e-3 |U(h_min)|, so ε is the binding term there
/// and no verdict changes. Judged against the
/// whole run's minimum, a slow creep is caught as surely as a jump; the
/// watch's state (EnergyWatch) is saved with every checkpoint of a run, so a
/// resumed run judges exactly as an uninterrupted one.

#include "dustgrow/dem/system.hpp"
#include "dustgrow/physics/parameters.hpp"

#include <cstdint>
#include <optional>
#include <string>

namespace dustgrow {

/// The energy rule's state over one run, and what it saw.
struct EnergyWatch {
    double start_erg = 0.0;   ///< E_low at launch
    double minimum_erg = 0.0; ///< the lowest E_low of any check so far (launch included)
    double last_erg = 0.0;    ///< E_low at the latest check
    /// The largest rise of E_low above the running minimum at any check.
    double largest_rise_erg = 0.0;
    /// The largest rise between two consecutive checks (the first wave's
    /// window rule judged this; kept as a diagnostic).
    double largest_window_rise_erg = 0.0;
    /// W: the energy the integration's rounding created since launch (the
    /// positions' share exact, the kicks' bounded; see above), and W when the
    /// running minimum was last lowered.
    double rounding_work_erg = 0.0;
    double rounding_work_at_minimum_erg = 0.0;
};

class FailureWatch {
public:
    /// Checks of the energy rule come every this many steps.
    static constexpr std::uint64_t energy_window = 1024;

    /// Starts a run: the running minimum is E_low now. `resume` continues a
    /// saved run's watch instead.
    FailureWatch(const System& system, const PhysicsParameters& physics,
                 std::optional<EnergyWatch> resume = std::nullopt);
    /// The same for a run that is not a System (the batched engine): its
    /// smallest radius and its E_low at launch.
    FailureWatch(double r_min_cm, const PhysicsParameters& physics, double start_erg);
    /// And one that continues a saved run's watch.
    FailureWatch(double r_min_cm, const PhysicsParameters& physics, const EnergyWatch& resume);

    /// Call after every step: empty while all is well, else what went wrong.
    std::string check(const System& system);
    /// The energy rule alone (check() applies it every energy_window steps;
    /// call it also at the end of a run).
    std::string check_energy(const System& system);
    /// The energy rule on a run's energies, for a run that is not a System.
    std::string check_energy(const EnergyBreakdown& breakdown);
    /// W so far, for a run that adds it up itself (the batched engine keeps
    /// it per monomer; check() adds System's per step).
    void set_rounding_work(double rounding_work_erg) {
        energy_.rounding_work_erg = rounding_work_erg;
    }

    const EnergyWatch& energy() const { return energy_; }
    /// E_low at the latest check minus at launch.
    double energy_change() const { return energy_.last_erg - energy_.start_erg; }
    /// 1e-3 |U(h_min)| between two monomers of the smallest radius: ε before its floor.
    double binding_tolerance_erg() const { return binding_tolerance_erg_; }

private:
    static constexpr std::uint64_t finite_every = 64;
    double r_min_;
    double binding_tolerance_erg_;
    EnergyWatch energy_;
};

/// ε of the rule for a check whose E_low terms have these magnitudes, with
/// `rounding_work_erg` (W − W at the minimum) created by the integration's
/// rounding since the running minimum.
double energy_tolerance_erg(double binding_tolerance_erg, double term_magnitude_erg,
                            double rounding_work_erg = 0.0);

} // namespace dustgrow
