// SPDX-License-Identifier: GPL-3.0-or-later
// The plan of the worker ranks (campaign/worker_plan.hpp).
#include "dustgrow/campaign/worker_plan.hpp"

#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/core/error.hpp"

#include <map>
#include <set>
#include <unistd.h>

namespace dustgrow::campaign {

std::string encode(const RankOffer& offer) {
    ByteWriter out;
    out.str(offer.host);
    out.str(offer.why);
    out.u32(static_cast<std::uint32_t>(offer.devices.size()));
    for (const BatchDevice& d : offer.devices) {
        out.u32(static_cast<std::uint32_t>(d.index));
        out.str(d.id);
        out.str(d.name);
        out.u64(d.memory_bytes);
        out.u32(d.multiprocessors);
        out.u32(d.threads_per_multiprocessor);
        out.u32(d.shared_bytes_per_multiprocessor);
        out.u32(d.shared_bytes_reserved_per_block);
        out.u32(d.registers_per_multiprocessor);
    }
    return out.take();
}

RankOffer decode_rank_offer(const std::string& bytes) {
    ByteReader in(bytes);
    RankOffer offer;
    offer.host = in.str();
    offer.why = in.str();
    const std::uint32_t devices = in.u32();
    for (std::uint32_t k = 0; k < devices; ++k) {
        BatchDevice d;
        d.index = static_cast<int>(in.u32());
        d.id = in.str();
        d.name = in.str();
        d.memory_bytes = in.u64();
        d.multiprocessors = in.u32();
        d.threads_per_multiprocessor = in.u32();
        d.shared_bytes_per_multiprocessor = in.u32();
        d.shared_bytes_reserved_per_block = in.u32();
        d.registers_per_multiprocessor = in.u32();
        offer.devices.push_back(std::move(d));
    }
    return offer;
}

RankOffer own_offer(bool look) {
    RankOffer offer;
    char name[256] = {};
    ::gethostname(name, sizeof name - 1);
    offer.host = name;
    if (look) {
        offer.devices = batch_devices(offer.why);
    }
    return offer;
}

std::vector<WorkerPlan> plan_workers(const std::vector<RankOffer>& offers, int first_worker,
                                     const WorkerPlanRequest& request) {
    std::vector<WorkerPlan> plans(offers.size());
    if (!request.gpu) {
        for (WorkerPlan& p : plans) {
            p.slots = request.in_flight != 0 ? request.in_flight : 1;
        }
        return plans;
    }
    std::set<std::string> taken;
    bool any = false;
    for (std::size_t r = 0; r < offers.size(); ++r) {
        if (static_cast<int>(r) < first_worker) {
            continue;
        }
        for (const BatchDevice& d : offers[r].devices) {
            if (!taken.insert(d.id).second) {
                continue;
            }
            WorkerPlan& p = plans[r];
            p.backend = BatchBackend::cuda;
            p.device = d.index;
            p.device_id = d.id;
            p.device_name = d.name;
            p.slots = request.in_flight != 0 ? request.in_flight
                                             : default_in_flight(d, request.max_monomers);
            any = true;
            break;
        }
    }
    if (!any) {
        std::map<std::string, std::string> why; // by host
        for (std::size_t r = static_cast<std::size_t>(first_worker); r < offers.size(); ++r) {
            why.emplace(offers[r].host,
                        offers[r].devices.empty() ? offers[r].why : "its GPUs are taken");
        }
        std::string text = "no worker rank has a usable GPU";
        for (const auto& [host, reason] : why) {
            text += "; " + host + ": " + reason;
        }
        throw Error(text);
    }
    return plans;
}

std::string encode(const std::vector<WorkerPlan>& plans) {
    ByteWriter out;
    out.u32(static_cast<std::uint32_t>(plans.size()));
    for (const WorkerPlan& p : plans) {
        out.u32(p.slots);
        out.str(to_string(p.backend));
        out.u32(static_cast<std::uint32_t>(p.device + 1));
        out.str(p.device_id);
        out.str(p.device_name);
    }
    return out.take();
}

std::vector<WorkerPlan> decode_worker_plans(const std::string& bytes) {
    ByteReader in(bytes);
    std::vector<WorkerPlan> plans(in.u32());
    for (WorkerPlan& p : plans) {
        p.slots = in.u32();
        p.backend = parse_batch_backend(in.str());
        p.device = static_cast<int>(in.u32()) - 1;
        p.device_id = in.str();
        p.device_name = in.str();
    }
    return plans;
}

} // namespace dustgrow::campaign
