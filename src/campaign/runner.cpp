// SPDX-License-Identifier: GPL-3.0-or-later
// The campaign runner (campaign.md §3–§5): hands each rank its role —
// master (master.cpp), reducer (reducer_rank.cpp) or worker (worker_rank.cpp);
// what they share is roles.hpp, the lease lease.hpp, the live status
// live_status.cpp.
#include "dustgrow/campaign/runner.hpp"

#include "roles.hpp"

#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/campaign/worker_plan.hpp"

namespace dustgrow::campaign {

CampaignPaths CampaignPaths::of(const std::string& archive) {
    return {archive, archive + ".ledger", archive + ".lock", archive + ".live",
            archive + ".checkpoints"};
}

CampaignRunResult run_campaign(const Manifest& manifest, const CampaignRunOptions& options,
                               Comm& comm) {
    roles::StopWatch stop(options);
    const std::vector<Task> tasks = expand_tasks(manifest);
    // What GPUs each rank sees, for rank 0's plan of the workers.
    const std::vector<std::string> offers =
        comm.gather(encode(own_offer(options.batch_backend == BatchBackend::cuda)));
    if (comm.rank() == 0) {
        return roles::master_rank(manifest, options, comm, tasks, stop, offers);
    }
    const std::string verdict = comm.broadcast({});
    ByteReader in(verdict);
    CampaignRunResult result;
    result.message = in.str();
    if (!result.message.empty()) {
        result.outcome = CampaignOutcome::refused;
        return result;
    }
    const std::vector<WorkerPlan> plans = decode_worker_plans(in.str());
    const bool stopped = comm.rank() == 1 && comm.size() >= 3
                             ? roles::reducer_loop(comm)
                             : roles::worker_loop(comm, tasks, manifest, options, stop,
                                                  plans.at(static_cast<std::size_t>(comm.rank())));
    result.outcome = stopped ? CampaignOutcome::stopped : CampaignOutcome::complete;
    return result;
}

} // namespace dustgrow::campaign
