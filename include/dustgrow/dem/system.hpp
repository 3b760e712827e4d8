// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "dustgrow/dem/force_loop.hpp"
#include "dustgrow/dem/particles.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <cstdint>

namespace dustgrow {

/// Energy of the system split by kind (erg).
struct EnergyBreakdown {
    double translational_erg = 0.0; ///< Σ ½ m v²
    double rotational_erg = 0.0;    ///< Σ ½ I ω²
    double vdw_erg = 0.0;           ///< Σ over pairs of U(h) (§3.1)
    /// Σ over pairs of the magnitudes of the parts each U(h) adds up
    /// (VdwPotential::magnitude_erg): the scale of the rounding of vdw_erg.
    double vdw_magnitude_erg = 0.0;
    double spring_erg = 0.0; ///< Σ over contacts of |F_el| δ/2 (k δ²/4, k = 2|F_el|/δ)
    /// Σ over contacts of k_out δ²/4: the least the springs can hold along any
    /// loading path (physics.md §6.3).
    double spring_unloading_erg = 0.0;
    double total() const { return translational_erg + rotational_erg + vdw_erg + spring_erg; }
    /// E_low = KE + U_vdW + Σ k_out δ²/4, a lower bound of the mechanical energy
    /// that this dissipative model can never raise (physics.md §6.3).
    double lower_bound() const {
        return translational_erg + rotational_erg + vdw_erg + spring_unloading_erg;
    }
    /// Σ of the magnitudes of the terms lower_bound() adds up: the scale of
    /// its rounding (the floor of the energy rule's tolerance, §6.3).
    double lower_bound_magnitude() const {
        return translational_erg + rotational_erg + vdw_magnitude_erg + spring_unloading_erg;
    }
};

/// The energies of particles with the contact list of their last force
/// evaluation (System::energy(); the batched engine's failure watch).
EnergyBreakdown energy_breakdown(const ParticleState& particles,
                                 const PairCoefficients& coefficients, const ContactList& contacts);

/// A set of monomers integrated with velocity Verlet (physics.md §5):
///   v += ½ a dt; ω += ½ α dt; x += v dt; forces; v += ½ a dt; ω += ½ α dt.
/// Friction is velocity dependent; it is evaluated with the half-step
/// velocities and spins present when forces are computed (no iteration), the
/// usual explicit choice that keeps one force evaluation per step.
class System {
public:
    /// `history`: contacts of an earlier run of these particles (sorted), whose
    /// distances seed the loading/unloading switch; pairs not in it start from
    /// their current distance.
    System(ParticleState particles, const PairCoefficients& coefficients, double dt_s,
           ForceLoopOptions options = {}, ContactList history = {});

    /// Continues from a state saved after a step: particles with their forces
    /// and torques, and the contact list of that step's force evaluation. The
    /// next step() uses them as they are, so the trajectory continues bit for bit.
    void restore(ParticleState particles, ContactList contacts, std::uint64_t steps);

    const ParticleState& particles() const noexcept { return particles_; }
    /// Mutable access; the next step() first re-evaluates forces, and pairs
    /// newly found in contact start their history at their current distance.
    ParticleState& modify_particles() noexcept {
        prepared_ = false;
        return particles_;
    }
    const ContactList& contacts() const noexcept { return contacts_; }
    const PairCoefficients& coefficients() const noexcept { return coefficients_; }
    double dt_s() const noexcept { return dt_s_; }
    std::uint64_t steps() const noexcept { return steps_; }

    /// New spring constants or friction coefficients (a new collision); forces
    /// are re-evaluated before the next step.
    void set_coefficients(const PairCoefficients& coefficients);
    void set_time_step(double dt_s);
    void set_threads(int threads) { force_loop_.set_threads(threads); }

    /// Evaluates forces at the current state (done by step() when needed).
    void prepare();
    /// One velocity-Verlet step.
    void step();

    /// The energy the last step's rounding created. The positions' share
    /// exactly: the kicks give the velocities the work F·v Δt, but x += v Δt
    /// rounds the displacement to the last place of x (for a monomer of
    /// 1e-12 cm on one of 1e-9 cm v Δt can stay below it for thousands of
    /// steps while its contact spring pushes it): ½(F_old + F_new)·e summed
    /// over monomers, e the displacement rounding left out, signed. Plus a
    /// bound on the kicks' share, 2⁻⁵² Σ (m v² + I ω²). The energy rule
    /// counts it (physics.md §6.3, FailureWatch).
    double rounding_work_erg() const noexcept { return rounding_work_erg_; }

    EnergyBreakdown energy() const;
    Vec3 linear_momentum() const;
    /// About the origin: Σ m x × v + I ω.
    Vec3 angular_momentum() const;
    /// False if any position, velocity or spin is NaN or infinite.
    bool all_finite() const;

private:
    void half_kick();
    /// (dt/2)/m and (dt/2)/I per particle, for the kicks.
    void update_kick_factors();

    ParticleState particles_;
    PairCoefficients coefficients_;
    double dt_s_;
    ForceLoop force_loop_;
    ContactList contacts_;
    ContactList scratch_contacts_;
    /// contacts_ is what force_loop_ last gave (so the next step continues
    /// its history in place: HistoryStart::continued); false after restore().
    bool contacts_from_loop_ = false;
    AlignedVector kick_linear_;
    AlignedVector kick_angular_;
    AlignedVector drift_error_x_, drift_error_y_, drift_error_z_;
    double rounding_work_erg_ = 0.0;
    std::uint64_t steps_ = 0;
    bool prepared_ = false;
};

/// Steps `system` until `stop(system)` returns true (checked after each step)
/// or `max_steps` steps were taken; returns the number of steps taken.
template <class StopCondition>
std::uint64_t run_until(System& system, std::uint64_t max_steps, StopCondition&& stop) {
    for (std::uint64_t n = 0; n < max_steps; ++n) {
        system.step();
        if (stop(static_cast<const System&>(system))) {
            return n + 1;
        }
    }
    return max_steps;
}

} // namespace dustgrow
