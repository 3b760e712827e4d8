// SPDX-License-Identifier: GPL-3.0-or-later
// A worker rank (campaign.md §3): asks for a task, runs it with checkpoints
// and progress sent to the master, stops when told.
#include "roles.hpp"

#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/core/error.hpp"

#include <chrono>
#include <map>
#include <thread>

namespace dustgrow::campaign::roles {

bool worker_loop(Comm& comm, const std::vector<Task>& tasks, const Manifest& manifest,
                 const CampaignRunOptions& options, StopWatch& stop) {
    std::map<std::uint64_t, const Task*> by_id;
    for (const Task& t : tasks) {
        by_id[t.id] = &t;
    }
    const auto send_ready = [&] {
        ByteWriter out;
        out.boolean(stop.check());
        comm.send(0, tag_ready, out.bytes());
    };
    send_ready();
    while (true) {
        std::optional<Message> m = comm.poll();
        if (!m) {
            stop.check();
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            continue;
        }
        if (m->tag == tag_exit) {
            ByteReader in(m->bytes);
            return in.boolean();
        }
        if (m->tag == tag_stop) {
            stop.set();
            continue;
        }
        if (m->tag != tag_task) {
            continue;
        }
        ByteReader in(m->bytes);
        const std::uint64_t id = in.u64();
        const std::uint32_t resumes = in.u32();
        const std::string image = in.str();
        const auto found = by_id.find(id);
        if (found == by_id.end()) {
            throw Error("internal error: the master sent unknown task " + task_id_text(id));
        }
        TaskRunControl control = task_control(
            options, manifest.records_trajectory(found->second->coordinates.replica), stop, [&] {
                if (comm.poll(0, tag_stop)) {
                    stop.set();
                }
            });
        control.checkpoint = [&](const std::string& bytes, std::uint32_t done) {
            ByteWriter out;
            out.u64(id);
            out.u32(done);
            out.str(bytes);
            comm.send(0, tag_checkpoint, out.bytes());
        };
        control.progress = [&](std::uint32_t done, std::uint32_t total, const char* phase) {
            ByteWriter out;
            out.u64(id);
            out.u32(done);
            out.u32(total);
            out.str(phase);
            comm.send(0, tag_progress, out.bytes());
        };
        TaskRun run = run_task(*found->second, image, resumes, control);
        if (!run.checkpoint_note.empty()) {
            ByteWriter out;
            out.str("task " + task_id_text(id) + ": " + run.checkpoint_note);
            comm.send(0, tag_note, out.bytes());
        }
        if (run.outcome == TaskOutcome::finished) {
            ByteWriter out;
            encode(out, run.result);
            comm.send(0, tag_result, out.bytes());
        } else {
            ByteWriter out;
            out.u64(id);
            out.str(run.checkpoint_image);
            comm.send(0, tag_stopped, out.bytes());
        }
        send_ready();
    }
}

} // namespace dustgrow::campaign::roles
