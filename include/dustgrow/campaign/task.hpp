// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The unit of a campaign (campaign.md §2): one aggregate grown and measured.
/// A task is identified by its coordinates plus a hash of every parameter
/// that affects its result; its random numbers are keyed by (task seed,
/// growth identity), so its result is a pure function of the task.

#include "dustgrow/growth/parameters.hpp"
#include "dustgrow/metrics/metrics.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dustgrow::campaign {

/// Where a task sits in the campaign's grid. `temperature_K` is 0 for a
/// sticking task whose set gives no temperature (sticking does not use it,
/// physics.md §9).
struct TaskCoordinates {
    GrowthMethod method = GrowthMethod::collision;
    RadiusDistribution distribution = RadiusDistribution::constant;
    double temperature_K = 0.0;
    std::uint32_t n_monomers = 0;
    std::uint32_t replica = 0; ///< 0, 1, ..., replicas − 1
};

/// The group a task belongs to for the statistics: the coordinates without
/// the replica.
struct GroupKey {
    GrowthMethod method = GrowthMethod::collision;
    RadiusDistribution distribution = RadiusDistribution::constant;
    std::uint32_t n_monomers = 0;
    double temperature_K = 0.0; ///< 0: not applicable (sticking)
    auto operator<=>(const GroupKey&) const = default;
};
inline GroupKey group_of(const TaskCoordinates& c) {
    return {c.method, c.distribution, c.n_monomers, c.temperature_K};
}
/// "collision/lognormal/N=30/T=3K" (no T part when not applicable).
std::string group_label(const GroupKey& group);

struct Task {
    TaskCoordinates coordinates;
    /// What is grown: the campaign's physics, the coordinates, and
    /// seed = task seed (derived from the campaign seed and the replica).
    GrowthParameters growth;
    /// What is measured (seed = the task seed, for the P_gcs directions).
    std::vector<Metric> metrics;
    MetricOptions metric_options;
    /// Stable identity: stable_hash64 of the canonical text of everything
    /// above. The archive's task groups are named by it (16 hex digits).
    std::uint64_t id = 0;
    /// Relative expected cost, for largest-first scheduling (not a promise).
    double expected_cost = 0.0;
};

/// 16 lower-case hex digits.
std::string task_id_text(std::uint64_t id);

/// The canonical text a task id hashes: growth parameters (canonical_text),
/// replica, metric list and metric options, one `name = value` per line.
std::string canonical_text(const Task& task);

/// The canonical text of metric options, one `name = value` per line.
std::string canonical_text(const MetricOptions& options);

/// Builds a task: derives the task seed from (campaign_seed, replica),
/// fills growth and metric parameters, the id and the expected cost.
Task make_task(const TaskCoordinates& coordinates, const PhysicsParameters& physics,
               std::uint64_t campaign_seed, const std::vector<Metric>& metrics,
               const MetricOptions& metric_options);

/// One metric's outcome, as kept in the archive.
struct MetricValue {
    Metric metric = Metric::anc;
    std::optional<double> value; ///< empty: undefined, see reason
    std::string reason;
    std::optional<double> radius_cm; ///< the R of a porosity
};

/// The aggregate after one collision ([output] trajectory = true).
struct Snapshot {
    std::uint32_t collision = 0;
    std::vector<double> positions_cm; ///< N×3, row major
    std::vector<double> radii_cm;
};

/// What a finished task produces (kept in the ledger and the archive).
struct TaskResult {
    std::uint64_t task_id = 0;
    bool failed = false;              ///< numerical failure after its dt retries
    std::string failure_reason;       ///< when failed
    std::vector<double> positions_cm; ///< N×3, row major (empty when failed)
    std::vector<double> radii_cm;
    std::vector<MetricValue> metrics;
    std::vector<Snapshot> trajectory; ///< only when asked for
    // Growth statistics (functions of the task).
    std::uint32_t collisions = 0;
    std::uint64_t misses = 0;
    std::uint64_t ejections = 0;
    std::uint64_t dt_retries = 0; ///< collisions and relaxation together
    std::uint64_t steps = 0;      ///< integration steps, collisions and relaxation
    /// Steps of runs redone with dt halved (collisions and relaxation), and of
    /// missed placements and ejected attempts: steps + retried_steps +
    /// discarded_steps is every step the task cost.
    std::uint64_t retried_steps = 0;
    std::uint64_t discarded_steps = 0;
    /// The rigid approach's far-field steps (0 when off; one pass over the
    /// target's monomers each, not in the counts above).
    std::uint64_t rigid_approach_steps = 0;
    // Run facts (not functions of the task; excluded from comparisons).
    double growth_wall_s = 0.0; ///< summed over every run of the task
    double metrics_wall_s = 0.0;
    /// Attempts lost because the job died while the task ran, before its
    /// first checkpoint (each costs a retry; LedgerState::stalls).
    std::uint32_t stalls = 0;
    std::uint32_t resumes = 0; ///< times continued from a checkpoint
};

/// A finished task as the ledger and the archive keep it: where it sits,
/// what it was, what it gave.
struct TaskRecord {
    TaskCoordinates coordinates;
    std::uint64_t seed = 0;
    std::string parameters_text; ///< canonical_text(task)
    TaskResult result;
};

} // namespace dustgrow::campaign
