// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// How each worker rank runs its tasks (campaign run --in-flight, --gpu):
/// how many it holds at once and on which back end of the batched engine.
/// Every rank tells rank 0 what GPUs it sees (a RankOffer, gathered before
/// the run); rank 0 makes the plan of every rank and sends it with its
/// verdict. A result never depends on the plan: both back ends give the
/// same bits, and a growth in flight is the growth alone.

#include "dustgrow/growth/batch_backend.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace dustgrow::campaign {

/// What one rank sees: its machine and the GPUs it can use.
struct RankOffer {
    std::string host;
    std::vector<BatchDevice> devices;
    std::string why; ///< why there are none, when there are none
};
std::string encode(const RankOffer& offer);
/// Throws Error for truncated bytes.
RankOffer decode_rank_offer(const std::string& bytes);

/// What this process offers: its host name, and its GPUs when `look` (only
/// --gpu looks, so that a CPU run never touches the CUDA runtime).
RankOffer own_offer(bool look);

struct WorkerPlan {
    std::uint32_t slots = 1; ///< tasks held at once
    BatchBackend backend = BatchBackend::host;
    int device = -1;       ///< BatchDevice::index on its rank (cuda back end)
    std::string device_id; ///< its UUID text, for the log
    std::string device_name;
};

struct WorkerPlanRequest {
    bool gpu = false;               ///< campaign run --gpu
    std::uint32_t in_flight = 0;    ///< --in-flight; 0: the default
    std::uint32_t max_monomers = 0; ///< the campaign's largest N (for the default on a GPU)
};

/// The plan of every rank, by rank (ranks below `first_worker`, the master
/// and the reducer, get one too, used only when rank 0 is also the worker).
///  - Without gpu, every worker rank holds `in_flight` tasks (default 1) on
///    the host back end.
///  - With gpu, the worker ranks, in rank order, each take the first GPU they
///    see that no lower rank has taken (by UUID: the ranks of one machine
///    share its GPUs out, one rank per GPU, and a CUDA_VISIBLE_DEVICES per
///    rank is honoured). Those hold `in_flight` tasks (default:
///    default_in_flight() for the device and `max_monomers`) on the cuda back
///    end; the other worker ranks go on beside them, one task at a time on
///    the host back end (the same engine, the same bits).
/// Throws Error when gpu is asked and no worker rank has a GPU, with every
/// host's reason.
std::vector<WorkerPlan> plan_workers(const std::vector<RankOffer>& offers, int first_worker,
                                     const WorkerPlanRequest& request);

std::string encode(const std::vector<WorkerPlan>& plans);
/// Throws Error for truncated bytes.
std::vector<WorkerPlan> decode_worker_plans(const std::string& bytes);

} // namespace dustgrow::campaign
