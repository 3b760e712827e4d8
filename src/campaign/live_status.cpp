// SPDX-License-Identifier: GPL-3.0-or-later
// The live status file beside a running campaign's archive (campaign.md §7):
// its binary form and its JSON.
#include "dustgrow/campaign/runner.hpp"

#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/core/error.hpp"
#include "dustgrow/core/json.hpp"
#include "dustgrow/core/text.hpp"

#include <cmath>
#include <cstdio>

namespace dustgrow::campaign {

std::string encode(const LiveStatus& s) {
    ByteWriter out;
    out.str("dustgrow live status 2");
    out.str(s.campaign);
    out.str(s.state);
    out.str(s.host);
    out.u64(static_cast<std::uint64_t>(s.pid));
    out.u32(static_cast<std::uint32_t>(s.ranks));
    out.f64(s.started_unix);
    out.f64(s.updated_unix);
    for (const std::uint64_t v : {s.total, s.done, s.failed, s.running, s.pending, s.run_now}) {
        out.u64(v);
    }
    out.f64(s.throughput_per_hour);
    out.optional_f64(s.eta_s);
    out.u64(s.groups.size());
    for (const LiveStatus::Group& g : s.groups) {
        out.str(g.label);
        for (const std::uint64_t v : {g.total, g.done, g.failed, g.running, g.pending}) {
            out.u64(v);
        }
    }
    out.u64(s.workers.size());
    for (const LiveStatus::Worker& w : s.workers) {
        out.u32(static_cast<std::uint32_t>(w.rank));
        out.u32(w.slot);
        out.boolean(w.busy);
        out.str(w.task);
        out.str(w.group);
        out.u32(w.replica);
        out.u32(w.collision);
        out.u32(w.collisions_total);
        out.str(w.phase);
        out.f64(w.task_started_unix);
        out.f64(w.heartbeat_unix);
    }
    out.u64(s.failures.size());
    for (const std::string& f : s.failures) {
        out.str(f);
    }
    return out.take();
}

LiveStatus decode_live_status(const std::string& bytes) {
    ByteReader in(bytes);
    // Version 1 (before slots) is read too: a status taken while an older
    // dustgrow runs the campaign.
    const std::string magic = in.str();
    const bool slots = magic == "dustgrow live status 2";
    if (!slots && magic != "dustgrow live status 1") {
        throw Error("not a dustgrow live status file");
    }
    LiveStatus s;
    s.campaign = in.str();
    s.state = in.str();
    s.host = in.str();
    s.pid = static_cast<long>(in.u64());
    s.ranks = static_cast<int>(in.u32());
    s.started_unix = in.f64();
    s.updated_unix = in.f64();
    for (std::uint64_t* v : {&s.total, &s.done, &s.failed, &s.running, &s.pending, &s.run_now}) {
        *v = in.u64();
    }
    s.throughput_per_hour = in.f64();
    s.eta_s = in.optional_f64();
    const std::uint64_t groups = in.u64();
    for (std::uint64_t i = 0; i < groups; ++i) {
        LiveStatus::Group g;
        g.label = in.str();
        for (std::uint64_t* v : {&g.total, &g.done, &g.failed, &g.running, &g.pending}) {
            *v = in.u64();
        }
        s.groups.push_back(std::move(g));
    }
    const std::uint64_t workers = in.u64();
    for (std::uint64_t i = 0; i < workers; ++i) {
        LiveStatus::Worker w;
        w.rank = static_cast<int>(in.u32());
        w.slot = slots ? in.u32() : 0;
        w.busy = in.boolean();
        w.task = in.str();
        w.group = in.str();
        w.replica = in.u32();
        w.collision = in.u32();
        w.collisions_total = in.u32();
        w.phase = in.str();
        w.task_started_unix = in.f64();
        w.heartbeat_unix = in.f64();
        s.workers.push_back(std::move(w));
    }
    const std::uint64_t failures = in.u64();
    for (std::uint64_t i = 0; i < failures; ++i) {
        s.failures.push_back(in.str());
    }
    return s;
}

std::string to_json(const LiveStatus& s) {
    std::vector<std::string> groups;
    for (const LiveStatus::Group& g : s.groups) {
        JsonObject o;
        o.string("group", g.label);
        o.integer("total", static_cast<long long>(g.total));
        o.integer("done", static_cast<long long>(g.done));
        o.integer("failed", static_cast<long long>(g.failed));
        o.integer("running", static_cast<long long>(g.running));
        o.integer("pending", static_cast<long long>(g.pending));
        groups.push_back(o.str());
    }
    std::vector<std::string> workers;
    for (const LiveStatus::Worker& w : s.workers) {
        JsonObject o;
        o.integer("rank", w.rank);
        o.integer("slot", w.slot);
        o.boolean("busy", w.busy);
        o.optional_string("task", w.task);
        o.optional_string("group", w.group);
        o.integer("replica", w.replica);
        o.integer("collision", w.collision);
        o.integer("collisions_total", w.collisions_total);
        o.optional_string("phase", w.phase);
        o.number("task_started_unix",
                 w.busy ? std::optional<double>(w.task_started_unix) : std::nullopt);
        o.number("last_heartbeat_unix", w.heartbeat_unix);
        workers.push_back(o.str());
    }
    std::vector<std::string> failures;
    for (const std::string& f : s.failures) {
        failures.push_back(json_quote(f));
    }
    JsonObject o;
    o.string("campaign", s.campaign);
    o.string("state", s.state);
    o.string("host", s.host);
    o.integer("pid", s.pid);
    o.integer("ranks", s.ranks);
    o.number("started_unix", s.started_unix);
    o.number("updated_unix", s.updated_unix);
    o.integer("tasks_total", static_cast<long long>(s.total));
    o.integer("tasks_done", static_cast<long long>(s.done));
    o.integer("tasks_failed", static_cast<long long>(s.failed));
    o.integer("tasks_running", static_cast<long long>(s.running));
    o.integer("tasks_pending", static_cast<long long>(s.pending));
    o.integer("tasks_run_this_session", static_cast<long long>(s.run_now));
    o.number("throughput_tasks_per_hour", s.throughput_per_hour);
    o.number("eta_s", s.eta_s);
    o.raw("groups", json_array(groups));
    o.raw("workers", json_array(workers));
    o.raw("failures", json_array(failures));
    return o.str();
}

} // namespace dustgrow::campaign
