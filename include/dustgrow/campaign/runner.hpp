// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The campaign runner (campaign.md §3–§5): master, reducer and worker roles
/// over a Comm, folded together when there are few ranks (1 rank: all in
/// one; 2: master + reducer, one worker; ≥ 3: master, reducer, workers).

#include "dustgrow/campaign/comm.hpp"
#include "dustgrow/campaign/manifest.hpp"
#include "dustgrow/campaign/reducer.hpp"
#include "dustgrow/growth/batch_backend.hpp"

#include <atomic>
#include <optional>
#include <string>

namespace dustgrow::campaign {

/// The files of a campaign beside its archive.
struct CampaignPaths {
    std::string archive;     ///< the HDF5 archive (derived, always complete)
    std::string ledger;      ///< ARCHIVE.ledger: the commit record
    std::string lock;        ///< ARCHIVE.lock: the single-writer lease
    std::string live;        ///< ARCHIVE.live: workers, heartbeats, throughput (binary)
    std::string checkpoints; ///< ARCHIVE.checkpoints/: in-flight tasks' checkpoints
    static CampaignPaths of(const std::string& archive);
};

/// What the master knows of a running campaign, rewritten (atomically)
/// every two seconds beside the archive; `dustgrow campaign status` reads it.
struct LiveStatus {
    struct Group {
        std::string label;
        std::uint64_t total = 0, done = 0, failed = 0, running = 0, pending = 0;
    };
    /// One slot of a worker rank: it holds one task at a time (a rank of
    /// campaign run --in-flight K or --gpu has K, numbered from 0).
    struct Worker {
        int rank = 0;
        std::uint32_t slot = 0;
        bool busy = false;
        std::string task; ///< id, when busy
        std::string group;
        std::uint32_t replica = 0;
        std::uint32_t collision = 0;
        std::uint32_t collisions_total = 0;
        std::string phase;
        double task_started_unix = 0.0;
        double heartbeat_unix = 0.0;
    };
    std::string campaign;
    std::string state; ///< running | stopped | complete
    std::string host;
    long pid = 0;
    int ranks = 1;
    double started_unix = 0.0;
    double updated_unix = 0.0;
    std::uint64_t total = 0, done = 0, failed = 0, running = 0, pending = 0, run_now = 0;
    double throughput_per_hour = 0.0;
    std::optional<double> eta_s;
    std::vector<Group> groups;
    std::vector<Worker> workers;
    std::vector<std::string> failures;
};
std::string encode(const LiveStatus& status);
/// Throws Error for a truncated or foreign file content.
LiveStatus decode_live_status(const std::string& bytes);
std::string to_json(const LiveStatus& status);

struct CampaignRunOptions {
    std::string archive; ///< empty: the manifest's [campaign] archive
    int threads = 1;     ///< OpenMP threads per worker
    /// A worker's checkpoint goes to the master after a collision once this
    /// much time has passed since its last one (0: after every collision).
    double checkpoint_interval_s = 10.0;
    std::optional<double> stop_after_s; ///< internal deadline (wall seconds from start)
    double archive_interval_s = 5.0;    ///< least time between archive rewrites
    double grace_s = 25.0;              ///< time the master waits for workers on a stop
    const std::atomic<bool>* stop_signal = nullptr;
    bool terminal = false; ///< a progress line instead of log lines
    /// Tasks a worker holds in flight at once (campaign run --in-flight; 1:
    /// one after another; 0: the default, 1 on the host and
    /// default_in_flight() on a GPU). Above 1, or on the cuda back end, their
    /// growths share one batched engine (GrowthBatch; the manifest's engine
    /// must be batched). With the cuda back end (--gpu) the worker ranks that
    /// get a GPU hold them there and the others run one at a time beside them
    /// (campaign/worker_plan.hpp).
    std::uint32_t in_flight = 1;
    BatchBackend batch_backend = BatchBackend::host;
};

enum class CampaignOutcome {
    complete, ///< every task has a result (some may have failed)
    stopped,  ///< stopped by a signal or the deadline; resumable
    refused,  ///< nothing was run (bad archive, other physics, lock held)
};

struct CampaignRunResult {
    CampaignOutcome outcome = CampaignOutcome::complete;
    std::string message; ///< why, when refused
    std::string archive;
    std::uint64_t tasks_total = 0;
    std::uint64_t tasks_done = 0;
    std::uint64_t tasks_failed = 0;
    std::uint64_t tasks_run_now = 0;
    Summary summary; ///< on rank 0
};

/// Runs (or resumes) the campaign on every rank of `comm`. Rank 0's result
/// has the summary; every rank returns the same outcome.
CampaignRunResult run_campaign(const Manifest& manifest, const CampaignRunOptions& options,
                               Comm& comm);

} // namespace dustgrow::campaign
