// SPDX-License-Identifier: GPL-3.0-or-later
// Builds the pair kernel as device code: the GPU force loop will call exactly
// these functions (architecture.md: one kernel for CPU and GPU).
#include "dustgrow/physics/pair_kernel.hpp"

namespace dustgrow {

__global__ void pair_kernel_check(const MonomerKinematics* a, const MonomerKinematics* b,
                                  const double* previous_distance, PairCoefficients c,
                                  PairForces* out, double* potential, int n) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) {
        out[i] = pair_forces(a[i], b[i], previous_distance[i], c);
        const double gap = out[i].distance_cm - (a[i].radius_cm + b[i].radius_cm);
        potential[i] =
            vdw_potential_erg(a[i].radius_cm, b[i].radius_cm, gap, c.hamaker_erg, c.h_min_cm) +
            stored_spring_energy_erg(out[i].elastic_dyn, gap < 0.0 ? -gap : 0.0);
    }
}

} // namespace dustgrow
