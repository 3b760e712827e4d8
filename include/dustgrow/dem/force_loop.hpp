// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "dustgrow/dem/particles.hpp"
#include "dustgrow/physics/pair_kernel.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace dustgrow {

/// One pair in contact at the last force evaluation: the per-pair history of
/// physics.md §2 (centre distance, for the loading/unloading switch), the
/// elastic force that acted and whether the pair was loading.
struct Contact {
    std::uint32_t a = 0; ///< smaller index
    std::uint32_t b = 0; ///< larger index
    double distance_cm = 0.0;
    bool loading = false; ///< the pair was approaching (d < d_prev)
    /// |F_el| (§3.2): k_out δ/2 plus the loading surplus that acted; the
    /// spring's stored energy for diagnostics is |F_el| δ/2.
    double elastic_dyn = 0.0;
};

/// Contacts sorted by (a, b).
using ContactList = std::vector<Contact>;

/// Where the loading history (d_prev) of the force evaluation comes from.
enum class HistoryStart {
    /// Stepping: the previous contact list; a pair absent from it has just
    /// touched (d_prev = ∞), so it loads with the whole surplus k_in − k_out.
    newly_touching,
    /// Setting up a run (new particles, a new collision, physics.md §3.2 and
    /// §6.2.5): every pair starts from its current distance, d_prev = d
    /// (u = 0), so the first evaluation is unloading (k_out) throughout.
    current_distance,
    /// Stepping on: `previous` is exactly the list this loop's last compute()
    /// gave (System's own stepping). As newly_touching, with the same bits, but a
    /// chunk whose touching pairs are those of the last evaluation takes their
    /// distances from where that evaluation left them instead of merging
    /// `previous`.
    continued,
};

/// Work decomposition of the force loop. Rows of the pair triangle are cut
/// into chunks of about `pairs_per_chunk` pairs; each chunk is evaluated by
/// one thread in a fixed order and its reactions go to a buffer of its own,
/// which are summed in chunk order. The decomposition depends on N only, never
/// on the thread count, so forces are bit-identical for any number of threads.
struct ForceLoopOptions {
    int threads = 1;
    std::size_t pairs_per_chunk = 1024;
    std::size_t max_chunks = 16;
    /// Below this many pairs one thread does all (fork/join would cost more
    /// than it saves). It changes who computes a chunk, never the result.
    std::size_t min_pairs_for_threads = 8192;
    /// With the van der Waals cut-off, how each row of the pair triangle is
    /// evaluated: walking its Verlet list (scalar, gathered loads) or as the
    /// vectorised all-pairs row with the cut-off as a mask. Both give the same
    /// bits (the masked pairs add +0), so the choice changes the cost only.
    enum class CutoffPath { automatic, list, all_pairs };
    CutoffPath cutoff_path = CutoffPath::automatic;
    /// automatic: a row walks its list when the list holds fewer than this
    /// fraction of the row's pairs, and rows shorter than `min_row_for_list`
    /// are always evaluated whole. Calibrated once with tools/bench-step on
    /// the committed growth states (`dustgrow_bench_step --list-walk-fill`):
    /// a list entry costs about 1/0.3 times a masked pair of a whole row with
    /// AVX2, about 1/0.18 times with AVX-512, whose rows are eight pairs wide
    /// (the walk is scalar either way). A function of the row, its list and
    /// the build only, never of timings, and the bits do not depend on it.
    /// Negative: the build's value (ForceLoop's constructor decides, in the
    /// force loop's own translation unit, so that every unit that includes
    /// this header sees one definition whatever its instruction set).
    double list_walk_fill = -1.0;
    std::size_t min_row_for_list = 16;
};

/// The CPU force loop over all pairs (or, with a van der Waals cut-off, over
/// a Verlet neighbour list: see PairCoefficients::vdw_cutoff_radii). Pairs beyond the near limit (h
/// ≥ h_min) feel only the far-field van der Waals force, evaluated from d² in a vectorised pass
/// (skipped when A = 0); the few near pairs (h < h_min, contacts included) go through
/// near_pair_forces(). Both are the one-pair kernel's expressions, so each pair's force is the bits
/// pair_forces() gives.
class ForceLoop {
public:
    explicit ForceLoop(ForceLoopOptions options = {});

    const ForceLoopOptions& options() const noexcept { return options_; }

    /// Columns of a far-field row's block (force_loop.cpp's lanes).
    static constexpr std::size_t row_block = 8;
    /// The arrays of the far-field rows hold whole blocks: n rounded up.
    static constexpr std::size_t padded_size(std::size_t n) noexcept {
        return (n + row_block - 1) / row_block * row_block;
    }
    /// A chunk's reactions are indexed j − base, base = its first row
    /// rounded down to a block (a row's first block may begin before it).
    static constexpr std::size_t reaction_base(std::size_t begin) noexcept {
        return begin / row_block * row_block;
    }

    void set_threads(int threads);

    /// Computes forces and torques of every particle into state.f* and
    /// state.t*, and the contact list of this evaluation into `next` (its
    /// distances are the history of the next evaluation). Velocities and spins
    /// used by friction are those in `state` at the call.
    void compute(ParticleState& state, const PairCoefficients& coefficients,
                 const ContactList& previous, ContactList& next, HistoryStart start);

    /// Neighbour-list builds so far (cut-off on; for tests and benchmarks).
    std::uint64_t neighbour_list_builds() const noexcept { return list_.builds; }
    /// Pairs in the current neighbour list (0 with the cut-off off).
    std::size_t neighbour_list_pairs() const noexcept { return list_.valid ? list_.j.size() : 0; }

    /// Rows of the cut-off's far field evaluated by each path so far (for
    /// tests and benchmarks).
    struct CutoffRows {
        std::uint64_t walked = 0; ///< by the Verlet-list walk
        std::uint64_t whole = 0;  ///< as the all-pairs row with the cut-off as a mask
    };
    CutoffRows cutoff_rows() const noexcept {
        CutoffRows rows;
        for (const ChunkWork& work : chunks_) {
            rows.walked += work.rows_walked;
            rows.whole += work.rows_whole;
        }
        return rows;
    }

    /// Number of chunks the current N was cut into (for tests and benchmarks).
    std::size_t chunk_count() const noexcept { return bounds_.empty() ? 0 : bounds_.size() - 1; }

    /// Result columns of a near-pair batch (structure of arrays): force on a,
    /// torques on a and b, distance, loading flag, |F_el| (every pair of a
    /// batch touches).
    enum NearOutput : std::size_t {
        force_x,
        force_y,
        force_z,
        torque_ax,
        torque_ay,
        torque_az,
        torque_bx,
        torque_by,
        torque_bz,
        distance,
        loading,
        elastic,
        near_outputs
    };
    using NearColumns = std::array<AlignedVector, near_outputs>;

    /// Columns of the touching pairs' constants (NearPairConstants, structure of arrays).
    enum ConstantColumn : std::size_t {
        pair_radius_sum,
        pair_reduced_mass,
        pair_inverse_sum,
        pair_lever_a,
        pair_lever_b,
        pair_couple_lever,
        pair_inverse_inertias,
        pair_held,
        pair_constant_columns
    };
    using ConstantColumns = std::array<AlignedVector, pair_constant_columns>;

    /// Evaluations that found a chunk's touching pairs changed and so computed
    /// their constants afresh, summed over chunks (for tests and benchmarks).
    std::uint64_t contact_set_rebuilds() const noexcept {
        std::uint64_t sum = 0;
        for (const ChunkWork& work : chunks_) {
            sum += work.kept_rebuilds;
        }
        return sum;
    }

private:
    /// What one chunk produces: far-field forces on rows bounds_[c] .. N−1
    /// (its rows' own sums and the reactions on later rows), and its near
    /// pairs (h < h_min, contacts included) with their inputs and results.
    struct alignas(64) ChunkWork {
        AlignedVector reaction_x, reaction_y, reaction_z;
        /// Touching pairs (a < b) of this evaluation: the first touching_count
        /// entries (the arrays hold one entry per pair of the chunk).
        std::vector<std::uint32_t> touching_a;
        std::vector<std::uint32_t> touching_b;
        std::size_t touching_count = 0;
        /// Near pairs that do not touch (h_min > gap ≥ 0: the held force
        /// F(h_min) only), the first held_count entries, and that force on a.
        std::vector<std::uint32_t> held_a;
        std::vector<std::uint32_t> held_b;
        std::size_t held_count = 0;
        AlignedVector held_x, held_y, held_z;
        std::uint64_t rows_walked = 0;   ///< cut-off rows by the list walk so far
        std::uint64_t rows_whole = 0;    ///< cut-off rows as masked all-pairs rows so far
        AlignedVector touching_previous; ///< previous distance of each touching pair
        NearColumns touching_out;
        /// The touching pairs kept from the last evaluation with their
        /// constants (NearPairConstants of the pair's radii and masses): while
        /// an evaluation finds the same pairs, the constants are not
        /// evaluated again; a pair entering or leaving contact rebuilds them.
        std::vector<std::uint32_t> kept_a;
        std::vector<std::uint32_t> kept_b;
        bool kept_valid = false;
        std::uint64_t kept_rebuilds = 0;
        ConstantColumns kept_constants;
        /// The held pairs kept likewise with their F(h_min) (radii not all
        /// the same; with one radius it is one constant).
        std::vector<std::uint32_t> kept_held_a;
        std::vector<std::uint32_t> kept_held_b;
        AlignedVector kept_held_force;
        bool kept_held_valid = false;
    };
    /// Per-thread row scratch.
    struct Scratch {
        AlignedVector near;
        AlignedVector squared; ///< d² of each pair of the row (or list entry)
    };

    /// Verlet list of the culled far field: row i holds, in ascending order,
    /// every j > i within cut-off + skin at the build (and the exact particle's
    /// pairs always). Rebuilt when a particle other than the exact one has
    /// moved more than skin/2, so it always holds every pair within the
    /// cut-off; the forces do not depend on when it was built.
    struct NeighbourList {
        bool valid = false;
        std::size_t n = 0;
        double cutoff_radii = 0.0;
        double h_min_cm = 0.0;
        std::uint32_t exact_index = no_exact_index;
        double skin_cm = 0.0;
        AlignedVector x0, y0, z0;       ///< positions at the build
        std::vector<std::size_t> start; ///< row i is j[start[i] .. start[i+1])
        std::vector<std::uint32_t> j;
        std::uint64_t builds = 0;
    };

    /// Monomers a block of the reduction handles at a time.
    static constexpr std::size_t reduction_block = 64;

    void plan(std::size_t n);
    /// Whether a culled row with `listed` list entries of its `row` pairs walks the list.
    bool walk_list(std::size_t listed, std::size_t row) const noexcept {
        switch (options_.cutoff_path) {
        case ForceLoopOptions::CutoffPath::list:
            return true;
        case ForceLoopOptions::CutoffPath::all_pairs:
            return false;
        case ForceLoopOptions::CutoffPath::automatic:
            break;
        }
        return row >= options_.min_row_for_list &&
               static_cast<double>(listed) < options_.list_walk_fill * static_cast<double>(row);
    }
    void update_neighbour_list(const ParticleState& state, const PairCoefficients& coefficients,
                               HistoryStart start);
    void reduce_far_field(ParticleState& state, const PairCoefficients& coefficients,
                          std::size_t first, std::size_t last) const;
    void add_chunk_sums(double* out, AlignedVector ChunkWork::*component,
                        const PairCoefficients& coefficients, std::size_t first,
                        std::size_t last) const;
    /// Appends near pair (i, j) to the chunk's touching or held pairs.
    void sort_near_pair(const ParticleState& state, std::uint32_t i, std::uint32_t j,
                        double distance_squared, ChunkWork& work) const;
    void evaluate_chunk(std::size_t chunk, const ParticleState& state,
                        const PairCoefficients& coefficients, const ContactList& previous,
                        HistoryStart start, Scratch& scratch);

    ForceLoopOptions options_;
    std::size_t planned_n_ = 0;
    std::vector<std::size_t> bounds_; ///< chunk c holds rows [bounds_[c], bounds_[c+1])
    std::vector<ChunkWork> chunks_;
    std::vector<Scratch> scratch_; ///< per thread
    AlignedVector radius_cubed_;   ///< r³, padded with 0 to padded_size(n)
    /// Positions and radii copied for the far-field rows, padded with 0.
    AlignedVector padded_x_, padded_y_, padded_z_, padded_radius_;
    /// Friction::coordinated: each monomer's contacts in the previous list
    /// (empty otherwise).
    AlignedVector share_contacts_;
    /// The radii, masses, A and h_min the kept constants were computed with:
    /// any change drops every chunk's kept pairs.
    AlignedVector kept_radius_, kept_mass_;
    double kept_hamaker_ = 0.0;
    double kept_h_min_ = 0.0;
    bool uniform_radius_ = false;   ///< every radius is the same
    double uniform_held_dyn_ = 0.0; ///< F(h_min) when every radius is the same, else 0
    /// The cut-off distance² of every pair when every radius is the same, else 0.
    double uniform_cutoff_squared_ = 0.0;
    NeighbourList list_;
};

} // namespace dustgrow
