// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "dustgrow/core/vec3.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <cstddef>
#include <new>
#include <utility>
#include <vector>

namespace dustgrow {

/// Allocator returning 64-byte aligned storage, so that vectorised loops over
/// the particle arrays see the same alignment on every run.
template <class T>
struct AlignedAllocator {
    using value_type = T;
    static constexpr std::align_val_t alignment{64};

    AlignedAllocator() noexcept = default;
    template <class U>
    AlignedAllocator(const AlignedAllocator<U>&) noexcept {}

    T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), alignment)); }
    void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, alignment); }

    template <class U>
    bool operator==(const AlignedAllocator<U>&) const noexcept {
        return true;
    }
};

using AlignedVector = std::vector<double, AlignedAllocator<double>>;

/// State of every monomer (physics.md §2) as a structure of arrays.
/// Forces and torques hold the result of the last force evaluation.
struct ParticleState {
    AlignedVector x, y, z;       ///< position, cm
    AlignedVector vx, vy, vz;    ///< velocity, cm/s
    AlignedVector wx, wy, wz;    ///< angular velocity ω, rad/s
    AlignedVector radius_cm;     ///< r
    AlignedVector mass_g;        ///< m = (4/3)πρr³
    AlignedVector inertia_g_cm2; ///< I = 0.4 m r²
    AlignedVector fx, fy, fz;    ///< force, dyn
    AlignedVector tx, ty, tz;    ///< torque, dyn cm

    std::size_t size() const noexcept { return x.size(); }

    /// Smallest and largest radius (cm): the r_min and r_max of physics.md §4.
    /// Throws InputError when there are no particles.
    std::pair<double, double> radius_range() const;

    /// Appends a solid sphere of the given radius and material density.
    void add(const Vec3& position_cm, const Vec3& velocity_cm_s, const Vec3& spin_rad_s,
             double radius_cm, double density_g_cm3);

    Vec3 position(std::size_t i) const { return {x[i], y[i], z[i]}; }
    Vec3 velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
    Vec3 spin(std::size_t i) const { return {wx[i], wy[i], wz[i]}; }
    Vec3 force(std::size_t i) const { return {fx[i], fy[i], fz[i]}; }
    Vec3 torque(std::size_t i) const { return {tx[i], ty[i], tz[i]}; }
    void set_position(std::size_t i, const Vec3& p);
    void set_velocity(std::size_t i, const Vec3& v);
    void set_spin(std::size_t i, const Vec3& w);
    MonomerKinematics kinematics(std::size_t i) const {
        return {position(i), velocity(i), spin(i), radius_cm[i], mass_g[i]};
    }
};

} // namespace dustgrow
