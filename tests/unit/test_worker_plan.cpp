// SPDX-License-Identifier: GPL-3.0-or-later
// The plan of the worker ranks (campaign/worker_plan.hpp): who holds how many
// tasks on which back end; GPUs shared out by UUID; the default number in
// flight on a GPU; the encodings that carry offers, plans and slots.
#include "dustgrow/campaign/runner.hpp"
#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/campaign/worker_plan.hpp"
#include "dustgrow/core/error.hpp"

#include <gtest/gtest.h>

namespace dustgrow::campaign {
namespace {

BatchDevice device(int index, const std::string& id) {
    BatchDevice d;
    d.index = index;
    d.id = id;
    d.name = "NVIDIA H100 80GB HBM3";
    d.memory_bytes = 85'000'000'000ULL;
    d.multiprocessors = 132;
    d.threads_per_multiprocessor = 2048;
    return d;
}

RankOffer offer(const std::string& host, std::vector<BatchDevice> devices = {}) {
    RankOffer o;
    o.host = host;
    o.devices = std::move(devices);
    if (o.devices.empty()) {
        o.why = "no CUDA device";
    }
    return o;
}

TEST(WorkerPlan, WithoutGpuEveryWorkerHoldsItsInFlightOnTheHost) {
    const std::vector<RankOffer> offers(4, offer("a", {device(0, "GPU-0a")}));
    for (const std::uint32_t in_flight : {0u, 1u, 3u}) {
        const std::vector<WorkerPlan> plans = plan_workers(offers, 2, {false, in_flight, 300});
        ASSERT_EQ(plans.size(), 4u);
        for (const WorkerPlan& p : plans) {
            EXPECT_EQ(p.slots, in_flight == 0 ? 1u : in_flight);
            EXPECT_EQ(p.backend, BatchBackend::host); // a GPU seen is not a GPU asked for
            EXPECT_EQ(p.device, -1);
        }
    }
}

// Host a: three worker ranks that all see both of its GPUs; host b: two
// ranks that each see one GPU as their device 0 (CUDA_VISIBLE_DEVICES per
// rank); rank 0 (the master) sees a GPU it must not take.
TEST(WorkerPlan, GpusAreSharedOutByUuidOneRankEachTheOthersOnTheCpu) {
    const std::vector<BatchDevice> a = {device(0, "GPU-a0"), device(1, "GPU-a1")};
    const std::vector<RankOffer> offers = {offer("a", a),
                                           offer("a", a),
                                           offer("a", a),
                                           offer("a", a),
                                           offer("a", a),
                                           offer("b", {device(0, "GPU-b0")}),
                                           offer("b", {device(0, "GPU-b1")}),
                                           offer("c")};
    const std::vector<WorkerPlan> plans = plan_workers(offers, 2, {true, 0, 300});
    ASSERT_EQ(plans.size(), offers.size());
    const std::uint32_t wave = default_in_flight(a[0], 300);
    const auto expect = [&](std::size_t rank, BatchBackend backend, int index,
                            const std::string& id, std::uint32_t slots) {
        EXPECT_EQ(plans[rank].backend, backend) << "rank " << rank;
        EXPECT_EQ(plans[rank].device, index) << "rank " << rank;
        EXPECT_EQ(plans[rank].device_id, id) << "rank " << rank;
        EXPECT_EQ(plans[rank].slots, slots) << "rank " << rank;
    };
    expect(2, BatchBackend::cuda, 0, "GPU-a0", wave);
    expect(3, BatchBackend::cuda, 1, "GPU-a1", wave);
    expect(4, BatchBackend::host, -1, "", 1); // host a's GPUs are taken: beside them on the CPU
    expect(5, BatchBackend::cuda, 0, "GPU-b0", wave);
    expect(6, BatchBackend::cuda, 0, "GPU-b1", wave);
    expect(7, BatchBackend::host, -1, "", 1);
    // --in-flight K applies to the ranks with a GPU; the others hold one task.
    const std::vector<WorkerPlan> seven = plan_workers(offers, 2, {true, 7, 300});
    EXPECT_EQ(seven[2].slots, 7u);
    EXPECT_EQ(seven[4].slots, 1u);
    // One process is its own worker (first worker 0).
    const std::vector<WorkerPlan> alone = plan_workers({offer("a", a)}, 0, {true, 0, 30});
    EXPECT_EQ(alone[0].backend, BatchBackend::cuda);
    EXPECT_EQ(alone[0].slots, default_in_flight(a[0], 30));
}

TEST(WorkerPlan, GpuWithoutAnyWorkerDeviceIsRefusedNamingEachHost) {
    // The master's GPU does not count: it runs no tasks beside workers.
    const std::vector<RankOffer> offers = {offer("head", {device(0, "GPU-h")}), offer("head"),
                                           offer("n1"), offer("n2")};
    try {
        plan_workers(offers, 2, {true, 0, 30});
        FAIL() << "no worker rank has a GPU, and the plan was made";
    } catch (const Error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("no worker rank has a usable GPU"), std::string::npos) << what;
        EXPECT_NE(what.find("n1: no CUDA device"), std::string::npos) << what;
        EXPECT_NE(what.find("n2: no CUDA device"), std::string::npos) << what;
        EXPECT_EQ(what.find("head"), std::string::npos) << what;
    }
    EXPECT_NO_THROW(plan_workers(offers, 2, {false, 3, 30}));
}

TEST(WorkerPlan, DefaultInFlightIsOneWaveOfBlocksWithinHalfTheMemory) {
    BatchDevice d = device(0, "GPU-x");
    // 132 multiprocessors × 2048 threads / 128 threads per block.
    EXPECT_EQ(default_in_flight(d, 300), 132u * 2048u / batch_threads_per_block);
    // Small systems take blocks of one warp, 32 of them per multiprocessor.
    EXPECT_EQ(batch_block_threads(30), 32u);
    EXPECT_EQ(batch_block_threads(1), 32u);
    EXPECT_EQ(batch_block_threads(33), 64u);
    EXPECT_EQ(batch_block_threads(96), 96u);
    EXPECT_EQ(batch_block_threads(97), 128u);
    EXPECT_EQ(batch_block_threads(100000), 128u);
    EXPECT_EQ(default_in_flight(d, 30), 132u * 32u);
    EXPECT_EQ(default_in_flight(d, 64), 132u * 2048u / 64u);
    EXPECT_GT(batch_device_bytes(300), 300u * 20u * sizeof(double));
    EXPECT_GT(batch_device_bytes(301), batch_device_bytes(300));
    // A small memory bounds it: half the memory over one system's bytes.
    d.memory_bytes = 100 * batch_device_bytes(1000);
    EXPECT_EQ(default_in_flight(d, 1000), 50u);
    d.memory_bytes = 1000; // never below one
    EXPECT_EQ(default_in_flight(d, 1000), 1u);
    d.memory_bytes = 1ULL << 50;
    d.multiprocessors = 1u << 20; // never above 100000
    EXPECT_EQ(default_in_flight(d, 10), 100000u);
}

// With the device's shared memory stated (an H100's 228 KiB per
// multiprocessor, 1 KiB reserved per block), the systems' kinematics in shared
// memory bound the wave where they are large: 11 doubles per monomer.
TEST(WorkerPlan, SharedMemoryBoundsTheWaveOfLargeSystems) {
    BatchDevice d = device(0, "GPU-x");
    d.shared_bytes_per_multiprocessor = 233472;
    d.shared_bytes_reserved_per_block = 1024;
    EXPECT_EQ(batch_shared_bytes(300), 300u * 11u * 8u);
    EXPECT_EQ(batch_shared_bytes(558), 558u * 11u * 8u); // the largest within 48 KiB
    EXPECT_EQ(batch_shared_bytes(559), 0u);              // global memory only
    // N = 300: 233472 / (26400 + 1024) = 8 blocks, under the threads' 16.
    EXPECT_EQ(batch_resident_blocks(d, 300), 8u);
    EXPECT_EQ(default_in_flight(d, 300), 132u * 8u);
    EXPECT_EQ(batch_resident_blocks(d, 558), 4u);
    // Without shared memory the threads bound it again.
    EXPECT_EQ(batch_resident_blocks(d, 559), 2048u / batch_threads_per_block);
    // Small systems: neither bound is below the 32 blocks of a multiprocessor.
    EXPECT_EQ(batch_resident_blocks(d, 30), batch_blocks_per_multiprocessor);
    EXPECT_EQ(batch_resident_blocks(d, 100), 2048u / batch_threads_per_block);
    // Never below one block.
    d.shared_bytes_per_multiprocessor = 1000;
    EXPECT_EQ(batch_resident_blocks(d, 300), 1u);
}

// With the register file stated (an H100's 65536 per multiprocessor), the
// kernels' launch bound (168 registers a thread, whole warps: 12 warps) bounds
// the wave at every N: blocks of 1, 2, 3, 4 warps.
TEST(WorkerPlan, RegistersBoundTheWaveByTheKernelsLaunchBound) {
    BatchDevice d = device(0, "GPU-x");
    d.registers_per_multiprocessor = 65536;
    EXPECT_EQ(batch_kernel_registers, 168u);
    EXPECT_EQ(batch_resident_blocks(d, 30), 12u);
    EXPECT_EQ(batch_resident_blocks(d, 64), 6u);
    EXPECT_EQ(batch_resident_blocks(d, 96), 4u);
    EXPECT_EQ(batch_resident_blocks(d, 100), 3u);
    EXPECT_EQ(batch_resident_blocks(d, 300), 3u);
    // The bound the launch bound was chosen for: that many blocks of the
    // largest size.
    EXPECT_EQ(batch_resident_blocks(d, 1000), batch_kernel_min_blocks);
    EXPECT_EQ(default_in_flight(d, 300), 132u * 3u);
    EXPECT_EQ(default_in_flight(d, 30), 132u * 12u);
    // With the shared memory too, the lesser bound holds (registers: 3 < 8).
    d.shared_bytes_per_multiprocessor = 233472;
    d.shared_bytes_reserved_per_block = 1024;
    EXPECT_EQ(batch_resident_blocks(d, 300), 3u);
    // A register file too small for one block of the kernel: still one.
    d.registers_per_multiprocessor = 4096;
    EXPECT_EQ(batch_resident_blocks(d, 300), 1u);
}

TEST(WorkerPlan, OffersAndPlansTravelExactly) {
    RankOffer o = offer("node-7", {device(3, "GPU-0123456789abcdef0123456789abcdef")});
    o.devices[0].shared_bytes_per_multiprocessor = 233472;
    o.devices[0].shared_bytes_reserved_per_block = 1024;
    o.devices[0].registers_per_multiprocessor = 65536;
    const RankOffer back = decode_rank_offer(encode(o));
    EXPECT_EQ(back.host, "node-7");
    ASSERT_EQ(back.devices.size(), 1u);
    EXPECT_EQ(back.devices[0].index, 3);
    EXPECT_EQ(back.devices[0].id, o.devices[0].id);
    EXPECT_EQ(back.devices[0].name, o.devices[0].name);
    EXPECT_EQ(back.devices[0].memory_bytes, o.devices[0].memory_bytes);
    EXPECT_EQ(back.devices[0].multiprocessors, 132u);
    EXPECT_EQ(back.devices[0].threads_per_multiprocessor, 2048u);
    EXPECT_EQ(back.devices[0].shared_bytes_per_multiprocessor, 233472u);
    EXPECT_EQ(back.devices[0].shared_bytes_reserved_per_block, 1024u);
    EXPECT_EQ(back.devices[0].registers_per_multiprocessor, 65536u);
    EXPECT_EQ(decode_rank_offer(encode(offer("n"))).why, "no CUDA device");

    const std::vector<WorkerPlan> plans =
        plan_workers({offer("a"), offer("a"), o, offer("b")}, 2, {true, 5, 30});
    const std::vector<WorkerPlan> again = decode_worker_plans(encode(plans));
    ASSERT_EQ(again.size(), 4u);
    for (std::size_t r = 0; r < 4; ++r) {
        EXPECT_EQ(again[r].slots, plans[r].slots);
        EXPECT_EQ(again[r].backend, plans[r].backend);
        EXPECT_EQ(again[r].device, plans[r].device);
        EXPECT_EQ(again[r].device_id, plans[r].device_id);
    }
    EXPECT_EQ(again[2].device, 3);
    EXPECT_THROW(decode_worker_plans(encode(plans).substr(0, 9)), Error);
}

TEST(LiveStatus, SlotsRoundTripAndTheFormerFormatIsStillRead) {
    LiveStatus s;
    s.campaign = "c";
    s.state = "running";
    LiveStatus::Worker w;
    w.rank = 2;
    w.slot = 41;
    w.busy = true;
    w.task = "00ff";
    s.workers.push_back(w);
    const LiveStatus back = decode_live_status(encode(s));
    ASSERT_EQ(back.workers.size(), 1u);
    EXPECT_EQ(back.workers[0].rank, 2);
    EXPECT_EQ(back.workers[0].slot, 41u);
    EXPECT_EQ(back.workers[0].task, "00ff");
    EXPECT_NE(to_json(s).find("\"slot\": 41"), std::string::npos) << to_json(s);

    // Version 1, written by a dustgrow before slots: one worker, rank 3.
    ByteWriter v1;
    v1.str("dustgrow live status 1");
    for (const char* text : {"c", "running", "host"}) {
        v1.str(text);
    }
    v1.u64(99);
    v1.u32(4);
    v1.f64(1.0);
    v1.f64(2.0);
    for (int k = 0; k < 6; ++k) {
        v1.u64(static_cast<std::uint64_t>(k));
    }
    v1.f64(0.5);
    v1.optional_f64(std::nullopt);
    v1.u64(0); // groups
    v1.u64(1); // workers
    v1.u32(3);
    v1.boolean(false);
    for (int k = 0; k < 2; ++k) {
        v1.str("");
    }
    v1.u32(0);
    v1.u32(0);
    v1.u32(0);
    v1.str("");
    v1.f64(0.0);
    v1.f64(7.0);
    v1.u64(0); // failures
    const LiveStatus old = decode_live_status(v1.take());
    ASSERT_EQ(old.workers.size(), 1u);
    EXPECT_EQ(old.workers[0].rank, 3);
    EXPECT_EQ(old.workers[0].slot, 0u);
    EXPECT_EQ(old.workers[0].heartbeat_unix, 7.0);
    EXPECT_EQ(old.ranks, 4);
}

} // namespace
} // namespace dustgrow::campaign
