// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/dem/force_loop.hpp"

#include "dustgrow/config.hpp"
#include "dustgrow/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#if DUSTGROW_HAVE_OPENMP
#include <omp.h>
#endif
#if defined(__AVX__)
#include <immintrin.h>
#endif

namespace dustgrow {

namespace {

using Column = ForceLoop::NearOutput;

/// Lanes of the row sums: pair k of a row adds to partial sum k mod lanes,
/// and the partial sums are combined in a fixed tree. The association is
/// fixed by the source, so the vectorised code rounds exactly as written.
constexpr std::size_t lanes = 8;
static_assert(lanes == ForceLoop::row_block, "the far-field rows' blocks are their lanes");

double combine(const double (&lane)[lanes]) {
    return ((lane[0] + lane[1]) + (lane[2] + lane[3])) +
           ((lane[4] + lane[5]) + (lane[6] + lane[7]));
}

/// One pair of the far field: the force on i (0 for near pairs), whether the
/// pair is near (near < 0), with the one-pair kernel's expressions.
struct FarPair {
    double fx, fy, fz, near, distance_squared;
};

/// Masked: a pair with d² > mask_squared is masked out, its force dx·0 = ±0,
/// which adds nothing to any sum (they start at +0 and never become −0):
/// mask_squared is the cut-off distance², ∞ for a pair never culled, −∞ for a
/// column outside the row.
template <bool Masked = false>
inline FarPair far_pair(double dx, double dy, double dz, double ri, double rj, double r3i,
                        double r3j, double hamaker, double h_min, double mask_squared = 0.0) {
    const double distance_squared = dx * dx + dy * dy + dz * dz;
    const double radius_sum = ri + rj;
    const double limit = vdw_near_limit_squared(radius_sum, h_min);
    const double far =
        vdw_far_force_over_distance(distance_squared, radius_sum, ri - rj, r3i * r3j, hamaker);
    const bool masked = Masked && distance_squared > mask_squared;
    const double scale = distance_squared < limit || masked ? 0.0 : far;
    return {dx * scale, dy * scale, dz * scale, distance_squared - limit, distance_squared};
}

/// How a far-field row applies the van der Waals cut-off.
enum class Mask {
    none,    ///< no cut-off (or the exact particle's row: nothing is culled)
    uniform, ///< every radius the same: one cut-off distance for the row
    general, ///< the cut-off distance of each pair from its radii
};

/// Row i of the pair triangle, far field: for each j > i the van der Waals
/// force on i of pairs beyond the near limit, summed into row_sum and
/// subtracted from reaction_*[j − base] (the force on j); near[j] < 0 marks
/// the near pairs, which the caller sorts into touching ones (for
/// near_pair_forces()) and held ones (F(h_min) only).
/// The row is walked in blocks of `lanes` columns aligned to j (j mod lanes
/// = 0), every block vectorised, the first and the last with the columns
/// outside i < j < n masked: a masked column adds ±0 to its lane and
/// subtracts ±0 from its reaction, which leaves every sum as it is (the sums
/// start at +0 and never become −0). Pair j adds to the lane sum (j − i − 1)
/// mod lanes, as far_field_list_row() adds it: the block's lane j mod lanes
/// holds it, and the lanes are rotated back before they are combined. So the
/// association of every sum is the row's own, while every row loads and
/// stores the reactions at the same aligned places (a row's loads find the
/// last row's stores whole) and no column is left to a scalar tail. The
/// arrays x … r3 hold every column of the last block (padded to a multiple
/// of lanes with finite values), as do near, squared and the reactions.
/// Masked (M ≠ none): the van der Waals cut-off as a mask too (a pair beyond
/// it, neither of its monomers the exact one, adds ±0), so the row gives the
/// bits of far_field_list_row() over any list that holds every pair within
/// the cut-off.
/// Uniform: every radius of the system is the same (r_j = r_i and r_j³ =
/// r_i³, the same values), so the pair's radius terms are the row's constants
/// and are neither loaded nor recomputed per pair; the same expressions, the
/// same bits.
template <Mask M, bool ExactColumn, bool Uniform>
void far_field_row(std::size_t i, std::size_t n, const double* __restrict x,
                   const double* __restrict y, const double* __restrict z,
                   const double* __restrict r, const double* __restrict r3, double hamaker,
                   double h_min, double cutoff, double uniform_cutoff_squared, std::uint32_t exact,
                   double* __restrict near, double* __restrict squared, std::size_t base,
                   double* __restrict reaction_x, double* __restrict reaction_y,
                   double* __restrict reaction_z, Vec3& row_sum) {
    const std::size_t first = i + 1;
    if (first >= n) {
        row_sum = {};
        return;
    }
    static_assert(M != Mask::uniform || Uniform, "one cut-off distance needs one radius");
    const double xi = x[i];
    const double yi = y[i];
    const double zi = z[i];
    const double ri = r[i];
    const double r3i = r3[i];
    double sx[lanes] = {};
    double sy[lanes] = {};
    double sz[lanes] = {};
    const auto block = [&](std::size_t start, auto checked) {
        for (std::size_t l = 0; l < lanes; ++l) {
            const std::size_t j = start + l;
            const double rj = Uniform ? ri : r[j];
            const double r3j = Uniform ? r3i : r3[j];
            constexpr bool outside = decltype(checked)::value;
            constexpr bool masked = M != Mask::none || outside;
            double mask_squared = 0.0;
            if constexpr (masked) {
                constexpr double infinity = std::numeric_limits<double>::infinity();
                // With one radius vdw_cutoff_distance_squared() has the same
                // arguments, and so the same value, for every pair.
                mask_squared = M == Mask::none      ? infinity
                               : M == Mask::uniform ? uniform_cutoff_squared
                                                    : vdw_cutoff_distance_squared(ri, rj, cutoff);
                if constexpr (ExactColumn) {
                    mask_squared = j == exact ? infinity : mask_squared;
                }
                if constexpr (outside) {
                    mask_squared = j < first || j >= n ? -infinity : mask_squared;
                }
            }
            const FarPair p = far_pair<masked>(x[j] - xi, y[j] - yi, z[j] - zi, ri, rj, r3i, r3j,
                                               hamaker, h_min, mask_squared);
            sx[l] += p.fx;
            sy[l] += p.fy;
            sz[l] += p.fz;
            near[j] = p.near;
            squared[j] = p.distance_squared;
            reaction_x[j - base] -= p.fx;
            reaction_y[j - base] -= p.fy;
            reaction_z[j - base] -= p.fz;
        }
    };
    std::size_t start = first / lanes * lanes;
    block(start, std::true_type{});
    for (start += lanes; start + lanes <= n; start += lanes) {
        block(start, std::false_type{});
    }
    if (start < n) {
        block(start, std::true_type{});
    }
    // Lane L of the row, (j − first) mod lanes = L, is block lane (L + first) mod lanes.
    double rx[lanes];
    double ry[lanes];
    double rz[lanes];
    for (std::size_t l = 0; l < lanes; ++l) {
        const std::size_t from = (l + first) % lanes;
        rx[l] = sx[from];
        ry[l] = sy[from];
        rz[l] = sz[from];
    }
    row_sum = {combine(rx), combine(ry), combine(rz)};
}

/// Row i of the far field over its neighbour list (ascending j > i, k = j − i − 1):
/// the same expressions as far_field_row(), with pair k added to lane k mod
/// lanes as there, so a list holding the whole row gives the same bits, and a
/// pair absent from the list or beyond the cut-off adds nothing (x + ±0 = x:
/// the sums start at +0 and never become −0). The result is the same for any
/// list that holds every pair within the cut-off. near[t] < 0 marks list entry
/// t as a near pair.
void far_field_list_row(const std::uint32_t* __restrict list, std::size_t count, std::size_t first,
                        double xi, double yi, double zi, double ri, double r3i,
                        const double* __restrict x, const double* __restrict y,
                        const double* __restrict z, const double* __restrict r,
                        const double* __restrict r3, double hamaker, double h_min, double cutoff,
                        bool row_exact, std::uint32_t exact, double* __restrict near,
                        double* __restrict squared, double* __restrict reaction_x,
                        double* __restrict reaction_y, double* __restrict reaction_z,
                        Vec3& row_sum) {
    double sx[lanes] = {};
    double sy[lanes] = {};
    double sz[lanes] = {};
    for (std::size_t t = 0; t < count; ++t) {
        const std::uint32_t j = list[t];
        const double mask_squared = row_exact || j == exact
                                        ? std::numeric_limits<double>::infinity()
                                        : vdw_cutoff_distance_squared(ri, r[j], cutoff);
        const FarPair p = far_pair<true>(x[j] - xi, y[j] - yi, z[j] - zi, ri, r[j], r3i, r3[j],
                                         hamaker, h_min, mask_squared);
        const std::size_t k = j - first;
        const std::size_t l = k % lanes;
        sx[l] += p.fx;
        sy[l] += p.fy;
        sz[l] += p.fz;
        near[t] = p.near;
        squared[t] = p.distance_squared;
        reaction_x[k] -= p.fx;
        reaction_y[k] -= p.fy;
        reaction_z[k] -= p.fz;
    }
    row_sum = {combine(sx), combine(sy), combine(sz)};
}

/// Row i without van der Waals: only the contact candidates (d < r_i + r_j).
void contact_row(std::size_t count, double xi, double yi, double zi, double ri,
                 const double* __restrict xj, const double* __restrict yj,
                 const double* __restrict zj, const double* __restrict rj,
                 double* __restrict near) {
    for (std::size_t k = 0; k < count; ++k) {
        const double dx = xj[k] - xi;
        const double dy = yj[k] - yi;
        const double dz = zj[k] - zi;
        const double radius_sum = ri + rj[k];
        near[k] = (dx * dx + dy * dy + dz * dz) - radius_sum * radius_sum;
    }
}

/// near_pair_forces() over a batch of near pairs (a[k], b[k]) of the state,
/// with their previous distances and constants; results as structure of
/// arrays. Indexed loads and elementwise work only, so it vectorises (with
/// gathers), and every lane rounds as the scalar kernel does. Shared:
/// Friction::coordinated, `contacts` each monomer's contact count at the
/// previous evaluation (friction_share()).
template <class Terms, bool Shared>
[[gnu::flatten, gnu::noinline]] void
evaluate_near_pairs(std::size_t count, const std::uint32_t* ia, const std::uint32_t* ib,
                    const double* previous, const ForceLoop::ConstantColumns& constants,
                    const ParticleState& state, ForceLoop::NearColumns& out,
                    const PairCoefficients& c, const double* contacts) {
    using Constant = ForceLoop::ConstantColumn;
    const double* x = state.x.data();
    const double* y = state.y.data();
    const double* z = state.z.data();
    const double* vx = state.vx.data();
    const double* vy = state.vy.data();
    const double* vz = state.vz.data();
    const double* wx = state.wx.data();
    const double* wy = state.wy.data();
    const double* wz = state.wz.data();
    const double* k_radius_sum = constants[Constant::pair_radius_sum].data();
    const double* k_reduced_mass = constants[Constant::pair_reduced_mass].data();
    const double* k_inverse_sum = constants[Constant::pair_inverse_sum].data();
    const double* k_lever_a = constants[Constant::pair_lever_a].data();
    const double* k_lever_b = constants[Constant::pair_lever_b].data();
    const double* k_couple_lever = constants[Constant::pair_couple_lever].data();
    const double* k_inverse_inertias = constants[Constant::pair_inverse_inertias].data();
    const double* k_held = constants[Constant::pair_held].data();
    double* ofx = out[Column::force_x].data();
    double* ofy = out[Column::force_y].data();
    double* ofz = out[Column::force_z].data();
    double* oax = out[Column::torque_ax].data();
    double* oay = out[Column::torque_ay].data();
    double* oaz = out[Column::torque_az].data();
    double* obx = out[Column::torque_bx].data();
    double* oby = out[Column::torque_by].data();
    double* obz = out[Column::torque_bz].data();
    double* odist = out[Column::distance].data();
    double* oloading = out[Column::loading].data();
    double* oelastic = out[Column::elastic].data();
    // The output columns are distinct arrays, none of them state.
#pragma GCC ivdep
    for (std::size_t k = 0; k < count; ++k) {
        const std::uint32_t i = ia[k];
        const std::uint32_t j = ib[k];
        const NearPairConstants pair{k_radius_sum[k],       k_reduced_mass[k], k_inverse_sum[k],
                                     k_lever_a[k],          k_lever_b[k],      k_couple_lever[k],
                                     k_inverse_inertias[k], k_held[k]};
        const MonomerMotion a{{vx[i], vy[i], vz[i]}, {wx[i], wy[i], wz[i]}};
        const MonomerMotion b{{vx[j], vy[j], vz[j]}, {wx[j], wy[j], wz[j]}};
        const Vec3 separation{x[j] - x[i], y[j] - y[i], z[j] - z[i]};
        const double share = Shared ? friction_share(contacts[i], contacts[j]) : 1.0;
        const PairForces f = near_pair_forces<Terms>(
            pair, a, b, separation, norm_squared(separation), previous[k], c, share);
        ofx[k] = f.force_on_a_dyn.x;
        ofy[k] = f.force_on_a_dyn.y;
        ofz[k] = f.force_on_a_dyn.z;
        oax[k] = f.torque_on_a_dyn_cm.x;
        oay[k] = f.torque_on_a_dyn_cm.y;
        oaz[k] = f.torque_on_a_dyn_cm.z;
        obx[k] = f.torque_on_b_dyn_cm.x;
        oby[k] = f.torque_on_b_dyn_cm.y;
        obz[k] = f.torque_on_b_dyn_cm.z;
        odist[k] = f.distance_cm;
        oloading[k] = f.loading ? 1.0 : 0.0;
        oelastic[k] = f.elastic_dyn;
    }
}

/// evaluate_near_pairs specialised to the terms this run has (a zero
/// coefficient's term is compiled out, so the loop has no branches);
/// `contacts` non-null: Friction::coordinated with friction on.
void evaluate_near_pairs(std::size_t count, const std::uint32_t* ia, const std::uint32_t* ib,
                         const double* previous, const ForceLoop::ConstantColumns& constants,
                         const ParticleState& state, ForceLoop::NearColumns& out,
                         const PairCoefficients& c, const double* contacts) {
    const bool vdw = RuntimeTerms::vdw(c);
    const bool slide = RuntimeTerms::slide(c);
    const bool roll = RuntimeTerms::roll(c);
    const auto run = [&](auto terms) {
        using Terms = decltype(terms);
        if (contacts != nullptr && (Terms::slide(c) || Terms::roll(c))) {
            evaluate_near_pairs<Terms, true>(count, ia, ib, previous, constants, state, out, c,
                                             contacts);
        } else {
            evaluate_near_pairs<Terms, false>(count, ia, ib, previous, constants, state, out, c,
                                              nullptr);
        }
    };
    if (vdw) {
        if (slide) {
            roll ? run(FixedTerms<true, true, true>{}) : run(FixedTerms<true, true, false>{});
        } else {
            roll ? run(FixedTerms<true, false, true>{}) : run(FixedTerms<true, false, false>{});
        }
    } else {
        if (slide) {
            roll ? run(FixedTerms<false, true, true>{}) : run(FixedTerms<false, true, false>{});
        } else {
            roll ? run(FixedTerms<false, false, true>{}) : run(FixedTerms<false, false, false>{});
        }
    }
}

/// Whether the kept pairs (kept_a[t], kept_b[t]) are exactly the `count`
/// pairs (a[t], b[t]) an evaluation found.
bool same_pairs_as(const std::vector<std::uint32_t>& kept_a,
                   const std::vector<std::uint32_t>& kept_b, const std::uint32_t* a,
                   const std::uint32_t* b, std::size_t count) {
    return kept_a.size() == count && std::equal(kept_a.begin(), kept_a.end(), a) &&
           std::equal(kept_b.begin(), kept_b.end(), b);
}

bool before(const Contact& c, std::uint32_t a, std::uint32_t b) {
    return c.a < a || (c.a == a && c.b < b);
}

} // namespace

ForceLoop::ForceLoop(ForceLoopOptions options)
    : options_(options) {
    if (options_.list_walk_fill < 0.0) {
#if defined(__AVX512F__)
        options_.list_walk_fill = 0.18; // rows eight pairs wide
#else
        options_.list_walk_fill = 0.3;
#endif
    }
    set_threads(options.threads);
    if (options_.pairs_per_chunk == 0) {
        throw InputError("pairs_per_chunk", "0", "[1, inf)");
    }
    if (options_.max_chunks == 0) {
        throw InputError("max_chunks", "0", "[1, inf)");
    }
}

void ForceLoop::set_threads(int threads) {
    if (threads < 1) {
        throw InputError("threads", std::to_string(threads), "[1, inf)");
    }
    options_.threads = threads;
    scratch_.resize(static_cast<std::size_t>(threads));
    planned_n_ = 0; // the scratch of new threads must be sized
}

void ForceLoop::plan(std::size_t n) {
    if (n == planned_n_ && !bounds_.empty()) {
        return;
    }
    if (n > std::numeric_limits<std::uint32_t>::max()) {
        throw InputError("particle count", std::to_string(n), "[0, 2^32)");
    }
    planned_n_ = n;
    const std::size_t pairs = n < 2 ? 0 : n * (n - 1) / 2;
    const std::size_t target =
        std::max(options_.pairs_per_chunk, (pairs + options_.max_chunks - 1) / options_.max_chunks);
    bounds_.assign(1, 0);
    std::size_t in_chunk = 0;
    for (std::size_t i = 0; i < n; ++i) {
        in_chunk += n - 1 - i;
        if (in_chunk >= target && i + 1 < n) {
            bounds_.push_back(i + 1);
            in_chunk = 0;
        }
    }
    bounds_.push_back(n);
    const std::size_t chunks = bounds_.size() - 1;
    chunks_.resize(chunks);
    // Every array a far-field row reads or writes holds its last block whole.
    const std::size_t padded = padded_size(n);
    for (std::size_t c = 0; c < chunks; ++c) {
        const std::size_t span = padded - reaction_base(bounds_[c]);
        chunks_[c].reaction_x.resize(span);
        chunks_[c].reaction_y.resize(span);
        chunks_[c].reaction_z.resize(span);
        std::size_t chunk_pairs = 0;
        for (std::size_t i = bounds_[c]; i < bounds_[c + 1]; ++i) {
            chunk_pairs += n - 1 - i;
        }
        chunks_[c].touching_a.resize(chunk_pairs);
        chunks_[c].touching_b.resize(chunk_pairs);
        chunks_[c].held_a.resize(chunk_pairs);
        chunks_[c].held_b.resize(chunk_pairs);
        chunks_[c].held_x.resize(chunk_pairs);
        chunks_[c].held_y.resize(chunk_pairs);
        chunks_[c].held_z.resize(chunk_pairs);
    }
    for (Scratch& s : scratch_) {
        s.near.resize(padded);
        s.squared.resize(padded);
    }
    // The padding is finite (0), which a masked column's arithmetic needs.
    radius_cubed_.assign(padded, 0.0);
    padded_x_.assign(padded, 0.0);
    padded_y_.assign(padded, 0.0);
    padded_z_.assign(padded, 0.0);
    padded_radius_.assign(padded, 0.0);
    kept_radius_.clear(); // compute() fills r and r³ again
}

void ForceLoop::update_neighbour_list(const ParticleState& state, const PairCoefficients& c,
                                      HistoryStart start) {
    const std::size_t n = state.size();
    NeighbourList& list = list_;
    bool rebuild = !list.valid || list.n != n || list.cutoff_radii != c.vdw_cutoff_radii ||
                   list.exact_index != c.exact_index || list.h_min_cm != c.h_min_cm ||
                   start == HistoryStart::current_distance;
    if (!rebuild) {
        // Every pair within the cut-off now was within cut-off + skin at the
        // build while no particle (the exact one aside) moved more than skin/2.
        // One pass without an early exit, so that it vectorises.
        const double limit = 0.25 * list.skin_cm * list.skin_cm;
        const double* __restrict x = state.x.data();
        const double* __restrict y = state.y.data();
        const double* __restrict z = state.z.data();
        const double* __restrict x0 = list.x0.data();
        const double* __restrict y0 = list.y0.data();
        const double* __restrict z0 = list.z0.data();
        const std::size_t exact = c.exact_index;
        unsigned moved = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const double dx = x[i] - x0[i];
            const double dy = y[i] - y0[i];
            const double dz = z[i] - z0[i];
            moved |= (i != exact && dx * dx + dy * dy + dz * dz > limit) ? 1u : 0u;
        }
        rebuild = moved != 0;
    }
    if (!rebuild) {
        return;
    }
    double r_max = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        r_max = std::max(r_max, state.radius_cm[i]);
    }
    list.valid = true;
    list.n = n;
    list.cutoff_radii = c.vdw_cutoff_radii;
    list.exact_index = c.exact_index;
    list.h_min_cm = c.h_min_cm;
    list.skin_cm = 0.5 * r_max;
    list.x0.assign(state.x.begin(), state.x.end());
    list.y0.assign(state.y.begin(), state.y.end());
    list.z0.assign(state.z.begin(), state.z.end());
    list.start.assign(n + 1, 0);
    list.j.clear();
    for (std::size_t i = 0; i < n; ++i) {
        list.start[i] = list.j.size();
        const double ri = state.radius_cm[i];
        for (std::size_t j = i + 1; j < n; ++j) {
            const double rj = state.radius_cm[j];
            const double dx = state.x[j] - state.x[i];
            const double dy = state.y[j] - state.y[i];
            const double dz = state.z[j] - state.z[i];
            // Near pairs (gap < h_min) are always listed, whatever the cut-off.
            const double gap = std::max(c.vdw_cutoff_radii * std::max(ri, rj), c.h_min_cm);
            const double reach = ri + rj + gap + list.skin_cm;
            if (i == c.exact_index || j == c.exact_index ||
                dx * dx + dy * dy + dz * dz < reach * reach) {
                list.j.push_back(static_cast<std::uint32_t>(j));
            }
        }
    }
    list.start[n] = list.j.size();
    ++list.builds;
}

void ForceLoop::sort_near_pair(const ParticleState& state, std::uint32_t i, std::uint32_t j,
                               double distance_squared, ChunkWork& work) const {
    // Touching as near_pair_forces() decides it: d² < (r_i + r_j)², d² as the
    // row computed it (the same expression). Written to both lists, kept by
    // one (no branch on the pair's values).
    const double radius_sum = state.radius_cm[i] + state.radius_cm[j];
    const std::size_t touching = distance_squared < radius_sum * radius_sum ? 1 : 0;
    work.touching_a[work.touching_count] = i;
    work.touching_b[work.touching_count] = j;
    work.held_a[work.held_count] = i;
    work.held_b[work.held_count] = j;
    work.touching_count += touching;
    work.held_count += 1 - touching;
}

namespace {

/// Calls visit(k) for every k < count with near[k] < 0, in ascending order:
/// eight entries are tested at once and only the set bits are visited, so the
/// many far pairs cost no branch each.
template <class Visit>
inline void for_each_near(const double* __restrict near, std::size_t count, Visit&& visit) {
    std::size_t k = 0;
    for (; k + 8 <= count; k += 8) {
#if defined(__AVX__)
        // Four compares and one movemask per half: the sign tests of eight entries.
        const __m256d zero = _mm256_setzero_pd();
        unsigned mask =
            static_cast<unsigned>(
                _mm256_movemask_pd(_mm256_cmp_pd(_mm256_loadu_pd(near + k), zero, _CMP_LT_OQ))) |
            static_cast<unsigned>(
                _mm256_movemask_pd(_mm256_cmp_pd(_mm256_loadu_pd(near + k + 4), zero, _CMP_LT_OQ)))
                << 4;
#else
        unsigned mask = 0;
        for (unsigned l = 0; l < 8; ++l) {
            mask |= (near[k + l] < 0.0 ? 1u : 0u) << l;
        }
#endif
        while (mask != 0) {
            visit(k + static_cast<std::size_t>(__builtin_ctz(mask)));
            mask &= mask - 1;
        }
    }
    for (; k < count; ++k) {
        if (near[k] < 0.0) {
            visit(k);
        }
    }
}

} // namespace

void ForceLoop::evaluate_chunk(std::size_t chunk, const ParticleState& state,
                               const PairCoefficients& c, const ContactList& previous,
                               HistoryStart start, Scratch& scratch) {
    const std::size_t n = state.size();
    const std::size_t begin = bounds_[chunk];
    const std::size_t end = bounds_[chunk + 1];
    ChunkWork& work = chunks_[chunk];
    const bool with_vdw = c.hamaker_erg != 0.0;
    if (with_vdw) { // without van der Waals the reaction buffers are not used
        std::fill(work.reaction_x.begin(), work.reaction_x.end(), 0.0);
        std::fill(work.reaction_y.begin(), work.reaction_y.end(), 0.0);
        std::fill(work.reaction_z.begin(), work.reaction_z.end(), 0.0);
    }
    // Near pairs are appended without a capacity check: the arrays are sized
    // in plan() for the chunk's every pair.
    work.touching_count = 0;
    work.held_count = 0;

    // Far field, row by row; near pairs are collected.
    const bool culled = with_vdw && c.vdw_cutoff_radii > 0.0;
    // The reactions of this chunk's rows are indexed j − base.
    const std::size_t base = reaction_base(begin);
    for (std::size_t i = begin; i < end; ++i) {
        const std::size_t first = i + 1;
        const std::size_t offset = first - base;
        const std::size_t row = n - first;
        const auto row_i = static_cast<std::uint32_t>(i);
        const std::uint32_t* list = culled ? list_.j.data() + list_.start[i] : nullptr;
        const std::size_t listed = culled ? list_.start[i + 1] - list_.start[i] : 0;
        if (culled && walk_list(listed, row)) {
            ++work.rows_walked;
            Vec3 row_sum;
            far_field_list_row(list, listed, first, state.x[i], state.y[i], state.z[i],
                               state.radius_cm[i], radius_cubed_[i], state.x.data(), state.y.data(),
                               state.z.data(), state.radius_cm.data(), radius_cubed_.data(),
                               c.hamaker_erg, c.h_min_cm, c.vdw_cutoff_radii, i == c.exact_index,
                               c.exact_index, scratch.near.data(), scratch.squared.data(),
                               work.reaction_x.data() + offset, work.reaction_y.data() + offset,
                               work.reaction_z.data() + offset, row_sum);
            work.reaction_x[i - base] += row_sum.x;
            work.reaction_y[i - base] += row_sum.y;
            work.reaction_z[i - base] += row_sum.z;
            for_each_near(scratch.near.data(), listed, [&](std::size_t t) {
                sort_near_pair(state, row_i, list[t], scratch.squared[t], work);
            });
            continue;
        }
        if (with_vdw) {
            work.rows_whole += culled ? 1 : 0;
            Vec3 row_sum;
            // The exact particle's row culls nothing: the plain row. Another
            // row tests the exact column only where it lies in the row.
            const bool plain = !culled || i == c.exact_index;
            const bool exact_column = c.exact_index != no_exact_index && c.exact_index > i;
            const auto row_function =
                plain ? (uniform_radius_ ? far_field_row<Mask::none, false, true>
                                         : far_field_row<Mask::none, false, false>)
                : uniform_cutoff_squared_ > 0.0
                    ? (exact_column ? far_field_row<Mask::uniform, true, true>
                                    : far_field_row<Mask::uniform, false, true>)
                    : (exact_column ? far_field_row<Mask::general, true, false>
                                    : far_field_row<Mask::general, false, false>);
            row_function(i, n, padded_x_.data(), padded_y_.data(), padded_z_.data(),
                         padded_radius_.data(), radius_cubed_.data(), c.hamaker_erg, c.h_min_cm,
                         c.vdw_cutoff_radii, uniform_cutoff_squared_, c.exact_index,
                         scratch.near.data(), scratch.squared.data(), base, work.reaction_x.data(),
                         work.reaction_y.data(), work.reaction_z.data(), row_sum);
            work.reaction_x[i - base] += row_sum.x;
            work.reaction_y[i - base] += row_sum.y;
            work.reaction_z[i - base] += row_sum.z;
        } else {
            contact_row(row, state.x[i], state.y[i], state.z[i], state.radius_cm[i],
                        state.x.data() + first, state.y.data() + first, state.z.data() + first,
                        state.radius_cm.data() + first, scratch.near.data());
        }
        const double* near = scratch.near.data();
        if (!with_vdw) { // contact candidates only: d² < (r_i + r_j)², all touching
            for (std::size_t k = 0; k < row; ++k) {
                if (near[k] < 0.0) {
                    work.touching_a[work.touching_count] = row_i;
                    work.touching_b[work.touching_count] = static_cast<std::uint32_t>(first + k);
                    ++work.touching_count;
                }
            }
            continue;
        }
        // The far-field row wrote column j's entries at j.
        const double* squared = scratch.squared.data() + first;
        for_each_near(near + first, row, [&](std::size_t k) {
            sort_near_pair(state, row_i, static_cast<std::uint32_t>(first + k), squared[k], work);
        });
    }

    // Near pairs that do not touch feel only the held force F(h_min) along
    // the centre line (near_pair_forces() with its contact terms, all zero
    // there, left out): one constant where every radius is the same.
    {
        const std::size_t held = work.held_count;
        const double* x = state.x.data();
        const double* y = state.y.data();
        const double* z = state.z.data();
        const double* r = state.radius_cm.data();
        const double* r3 = radius_cubed_.data();
        const std::uint32_t* ia = work.held_a.data();
        const std::uint32_t* ib = work.held_b.data();
        double* hx = work.held_x.data();
        double* hy = work.held_y.data();
        double* hz = work.held_z.data();
        const auto held_forces = [&](auto held_force) {
            for (std::size_t t = 0; t < held; ++t) {
                const std::uint32_t i = ia[t];
                const std::uint32_t j = ib[t];
                const double sx = x[j] - x[i];
                const double sy = y[j] - y[i];
                const double sz = z[j] - z[i];
                const double inverse_distance = 1.0 / std::sqrt(sx * sx + sy * sy + sz * sz);
                const double scale = held_force(t) * inverse_distance;
                hx[t] = sx * scale;
                hy[t] = sy * scale;
                hz[t] = sz * scale;
            }
        };
        // Two loops, so that the one-radius loop has no division for F(h_min).
        if (uniform_held_dyn_ > 0.0) {
            const double uniform_held = uniform_held_dyn_;
            held_forces([uniform_held](std::size_t) { return uniform_held; });
        } else {
            // Each pair's F(h_min), kept while the chunk holds the same pairs.
            const bool same_held = work.kept_held_valid &&
                                   same_pairs_as(work.kept_held_a, work.kept_held_b, ia, ib, held);
            if (!same_held) {
                work.kept_held_a.assign(ia, ia + held);
                work.kept_held_b.assign(ib, ib + held);
                work.kept_held_force.resize(held);
                for (std::size_t t = 0; t < held; ++t) {
                    const std::uint32_t i = ia[t];
                    const std::uint32_t j = ib[t];
                    work.kept_held_force[t] = vdw_force_dyn(r[i] + r[j], r[i] - r[j], r3[i] * r3[j],
                                                            c.h_min_cm, c.hamaker_erg, c.h_min_cm);
                }
                work.kept_held_valid = true;
            }
            const double* kept = work.kept_held_force.data();
            held_forces([kept](std::size_t t) { return kept[t]; });
        }
    }

    // The touching pairs: their loading history, their constants, then all
    // of them with the one-pair kernel in one vectorised loop. The chunk
    // keeps both from its last evaluation while it touches the same pairs.
    const std::size_t count = work.touching_count;
    const bool same_pairs =
        work.kept_valid && same_pairs_as(work.kept_a, work.kept_b, work.touching_a.data(),
                                         work.touching_b.data(), count);
    if (start == HistoryStart::continued && same_pairs) {
        // `previous` holds, for these pairs, the distances the last
        // evaluation wrote into its output column: take that column as it is.
        std::swap(work.touching_previous, work.touching_out[Column::distance]);
    } else {
        // From the previous contact list, sorted, so one forward merge.
        work.touching_previous.resize(count);
        auto cursor = std::lower_bound(previous.begin(), previous.end(), begin,
                                       [](const Contact& x, std::size_t a) { return x.a < a; });
        for (std::size_t t = 0; t < count; ++t) {
            const std::uint32_t a = work.touching_a[t];
            const std::uint32_t b = work.touching_b[t];
            while (cursor != previous.end() && before(*cursor, a, b)) {
                ++cursor;
            }
            double previous_distance = std::numeric_limits<double>::infinity();
            if (start == HistoryStart::current_distance) {
                // Setting up: every pair starts at rest in the switch (u = 0).
                previous_distance = std::sqrt(norm_squared(state.position(b) - state.position(a)));
            } else if (cursor != previous.end() && cursor->a == a && cursor->b == b) {
                previous_distance = cursor->distance_cm;
            }
            work.touching_previous[t] = previous_distance;
        }
    }
    for (AlignedVector& column : work.touching_out) {
        column.resize(count);
    }
    if (!same_pairs) {
        // A pair entered or left contact (or radii, masses, A or h_min changed):
        // the constants afresh.
        ++work.kept_rebuilds;
        work.kept_a.assign(work.touching_a.begin(),
                           work.touching_a.begin() + static_cast<std::ptrdiff_t>(count));
        work.kept_b.assign(work.touching_b.begin(),
                           work.touching_b.begin() + static_cast<std::ptrdiff_t>(count));
        for (AlignedVector& column : work.kept_constants) {
            column.resize(count);
        }
        ConstantColumns& k = work.kept_constants;
        for (std::size_t t = 0; t < count; ++t) {
            const std::uint32_t a = work.kept_a[t];
            const std::uint32_t b = work.kept_b[t];
            const NearPairConstants pair = near_pair_constants(
                state.radius_cm[a], state.radius_cm[b], state.mass_g[a], state.mass_g[b], c);
            k[ConstantColumn::pair_radius_sum][t] = pair.radius_sum_cm;
            k[ConstantColumn::pair_reduced_mass][t] = pair.reduced_mass_g;
            k[ConstantColumn::pair_inverse_sum][t] = pair.inverse_sum;
            k[ConstantColumn::pair_lever_a][t] = pair.lever_a;
            k[ConstantColumn::pair_lever_b][t] = pair.lever_b;
            k[ConstantColumn::pair_couple_lever][t] = pair.couple_lever;
            k[ConstantColumn::pair_inverse_inertias][t] = pair.inverse_inertias;
            k[ConstantColumn::pair_held][t] = pair.held_dyn;
        }
        work.kept_valid = true;
    }
    evaluate_near_pairs(count, work.touching_a.data(), work.touching_b.data(),
                        work.touching_previous.data(), work.kept_constants, state,
                        work.touching_out, c,
                        share_contacts_.empty() ? nullptr : share_contacts_.data());
}

void ForceLoop::reduce_far_field(ParticleState& state, const PairCoefficients& c, std::size_t first,
                                 std::size_t last) const {
    std::fill(state.tx.begin() + first, state.tx.begin() + last, 0.0);
    std::fill(state.ty.begin() + first, state.ty.begin() + last, 0.0);
    std::fill(state.tz.begin() + first, state.tz.begin() + last, 0.0);
    add_chunk_sums(state.fx.data(), &ChunkWork::reaction_x, c, first, last);
    add_chunk_sums(state.fy.data(), &ChunkWork::reaction_y, c, first, last);
    add_chunk_sums(state.fz.data(), &ChunkWork::reaction_z, c, first, last);
}

void ForceLoop::add_chunk_sums(double* __restrict out, AlignedVector ChunkWork::*component,
                               const PairCoefficients& c, std::size_t first,
                               std::size_t last) const {
    std::fill(out + first, out + last, 0.0);
    if (c.hamaker_erg == 0.0) {
        return;
    }
    for (std::size_t chunk = 0; chunk < chunks_.size(); ++chunk) {
        const std::size_t begin = bounds_[chunk];
        if (begin >= last) {
            break;
        }
        const std::size_t from = std::max(first, begin);
        const std::size_t base = reaction_base(begin);
        const double* __restrict in = (chunks_[chunk].*component).data();
        for (std::size_t k = from; k < last; ++k) {
            out[k] += in[k - base];
        }
    }
}

void ForceLoop::compute(ParticleState& state, const PairCoefficients& c,
                        const ContactList& previous, ContactList& next, HistoryStart start) {
    const std::size_t n = state.size();
    if (c.hysteresis == Hysteresis::clamped &&
        !(c.time_step_s > 0.0 && std::isfinite(c.time_step_s))) {
        throw InputError("time_step_s of the clamped hysteresis", format_exact(c.time_step_s),
                         "(0, inf)");
    }
    plan(n);
    // The kept contact constants (and the neighbour list) hold for these
    // radii, masses, A and h_min only.
    if (kept_hamaker_ != c.hamaker_erg || kept_h_min_ != c.h_min_cm || kept_radius_.size() != n ||
        !std::equal(kept_radius_.begin(), kept_radius_.end(), state.radius_cm.begin()) ||
        !std::equal(kept_mass_.begin(), kept_mass_.end(), state.mass_g.begin())) {
        for (ChunkWork& work : chunks_) {
            work.kept_valid = false;
            work.kept_held_valid = false;
        }
        // The neighbour list's reach depends on the radii too.
        list_.valid = false;
        kept_radius_.assign(state.radius_cm.begin(), state.radius_cm.end());
        kept_mass_.assign(state.mass_g.begin(), state.mass_g.end());
        kept_hamaker_ = c.hamaker_erg;
        kept_h_min_ = c.h_min_cm;
        // The far-field rows read r and r³ from padded copies (their padding
        // stays 0), made again only when the radii change (or plan() reset them).
        bool uniform = n > 0;
        for (std::size_t i = 0; i < n; ++i) {
            const double ri = state.radius_cm[i];
            padded_radius_[i] = ri;
            radius_cubed_[i] = ri * ri * ri;
            uniform = uniform && ri == state.radius_cm[0];
        }
        uniform_radius_ = uniform;
        // One radius: the held van der Waals force F(h_min) of every pair (0: not uniform).
        uniform_held_dyn_ =
            uniform && c.hamaker_erg != 0.0
                ? vdw_force_dyn(2.0 * state.radius_cm[0], state.radius_cm[0] - state.radius_cm[0],
                                radius_cubed_[0] * radius_cubed_[0], c.h_min_cm, c.hamaker_erg,
                                c.h_min_cm)
                : 0.0;
    }
    const bool uniform = uniform_radius_;
    // The positions likewise, every evaluation.
    std::copy(state.x.begin(), state.x.end(), padded_x_.begin());
    std::copy(state.y.begin(), state.y.end(), padded_y_.begin());
    std::copy(state.z.begin(), state.z.end(), padded_z_.begin());
    uniform_cutoff_squared_ = uniform && c.vdw_cutoff_radii > 0.0
                                  ? vdw_cutoff_distance_squared(
                                        state.radius_cm[0], state.radius_cm[0], c.vdw_cutoff_radii)
                                  : 0.0;
    if (c.hamaker_erg != 0.0 && c.vdw_cutoff_radii > 0.0) {
        update_neighbour_list(state, c, start);
    }
    // Friction::coordinated: each monomer's contacts at the previous
    // evaluation (the history's), which divide its pairs' friction clamps.
    share_contacts_.clear();
    if (c.friction == Friction::coordinated && (c.mu_slide != 0.0 || c.mu_roll != 0.0)) {
        share_contacts_.assign(n, 0.0);
        for (const Contact& contact : previous) {
            if (contact.a < n && contact.b < n) {
                share_contacts_[contact.a] += 1.0;
                share_contacts_[contact.b] += 1.0;
            }
        }
    }
    const std::size_t chunks = chunk_count();
    const std::size_t pairs = n < 2 ? 0 : n * (n - 1) / 2;
    const bool threaded = DUSTGROW_HAVE_OPENMP && options_.threads > 1 && chunks > 1 &&
                          pairs >= options_.min_pairs_for_threads;

    // Phase 1: every chunk, each by one thread. Phase 2: every monomer's
    // far-field force, summed over the chunks in chunk order (so any split of
    // the monomers over threads gives the same bits).
    if (threaded) {
#if DUSTGROW_HAVE_OPENMP
#pragma omp parallel num_threads(options_.threads)
        {
            Scratch& scratch = scratch_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(dynamic, 1)
            for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
                evaluate_chunk(chunk, state, c, previous, start, scratch);
            }
#pragma omp for schedule(static)
            for (std::size_t block = 0; block < n; block += reduction_block) {
                reduce_far_field(state, c, block, std::min(n, block + reduction_block));
            }
        }
#endif
    } else {
        // Not even an inactive parallel region: small systems step millions
        // of times and its overhead would dominate.
        for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
            evaluate_chunk(chunk, state, c, previous, start, scratch_.front());
        }
        reduce_far_field(state, c, 0, n);
    }

    // Phase 3, in chunk order: the touching pairs of each chunk, then its
    // held ones (so every monomer's sum has one fixed order).
    std::size_t contacts = 0;
    for (const ChunkWork& work : chunks_) {
        contacts += work.touching_count;
    }
    next.resize(contacts);
    Contact* contact = next.data();
    double* __restrict fx = state.fx.data();
    double* __restrict fy = state.fy.data();
    double* __restrict fz = state.fz.data();
    double* __restrict tx = state.tx.data();
    double* __restrict ty = state.ty.data();
    double* __restrict tz = state.tz.data();
    for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
        const ChunkWork& work = chunks_[chunk];
        const std::uint32_t* __restrict ia = work.touching_a.data();
        const std::uint32_t* __restrict ib = work.touching_b.data();
        const NearColumns& out = work.touching_out;
        const double* __restrict ofx = out[Column::force_x].data();
        const double* __restrict ofy = out[Column::force_y].data();
        const double* __restrict ofz = out[Column::force_z].data();
        const double* __restrict oax = out[Column::torque_ax].data();
        const double* __restrict oay = out[Column::torque_ay].data();
        const double* __restrict oaz = out[Column::torque_az].data();
        const double* __restrict obx = out[Column::torque_bx].data();
        const double* __restrict oby = out[Column::torque_by].data();
        const double* __restrict obz = out[Column::torque_bz].data();
        const double* __restrict odist = out[Column::distance].data();
        const double* __restrict oloading = out[Column::loading].data();
        const double* __restrict oelastic = out[Column::elastic].data();
        // Pairs come sorted by a, and b > a: monomer a's sums of one row stay
        // in registers (the same additions in the same order; no other pair of
        // the row touches a), only the b side goes through memory.
        const std::size_t count = work.touching_count;
        for (std::size_t t = 0; t < count;) {
            const std::uint32_t a = ia[t];
            double sfx = fx[a], sfy = fy[a], sfz = fz[a];
            double stx = tx[a], sty = ty[a], stz = tz[a];
            for (; t < count && ia[t] == a; ++t) {
                const std::uint32_t b = ib[t];
                sfx += ofx[t];
                sfy += ofy[t];
                sfz += ofz[t];
                fx[b] -= ofx[t];
                fy[b] -= ofy[t];
                fz[b] -= ofz[t];
                stx += oax[t];
                sty += oay[t];
                stz += oaz[t];
                tx[b] += obx[t];
                ty[b] += oby[t];
                tz[b] += obz[t];
                contact[t] = {a, b, odist[t], oloading[t] != 0.0, oelastic[t]};
            }
            fx[a] = sfx;
            fy[a] = sfy;
            fz[a] = sfz;
            tx[a] = stx;
            ty[a] = sty;
            tz[a] = stz;
        }
        contact += count;
        const std::uint32_t* __restrict ha = work.held_a.data();
        const std::uint32_t* __restrict hb = work.held_b.data();
        const double* __restrict hx = work.held_x.data();
        const double* __restrict hy = work.held_y.data();
        const double* __restrict hz = work.held_z.data();
        const std::size_t held = work.held_count;
        for (std::size_t t = 0; t < held;) {
            const std::uint32_t a = ha[t];
            double sfx = fx[a], sfy = fy[a], sfz = fz[a];
            for (; t < held && ha[t] == a; ++t) {
                const std::uint32_t b = hb[t];
                sfx += hx[t];
                sfy += hy[t];
                sfz += hz[t];
                fx[b] -= hx[t];
                fy[b] -= hy[t];
                fz[b] -= hz[t];
            }
            fx[a] = sfx;
            fy[a] = sfy;
            fz[a] = sfz;
        }
    }
}

} // namespace dustgrow
