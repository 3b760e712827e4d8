// SPDX-License-Identifier: GPL-3.0-or-later
// A worker rank (campaign.md §3): asks for a task per idle slot, runs it with
// checkpoints and progress sent to the master, stops when told. With one
// slot on the host it runs one task after another; with more, or on a GPU,
// its tasks' growths are in flight together on one batched engine
// (GrowthBatch), each refilled as it ends.
#include "roles.hpp"

#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/core/error.hpp"
#include "dustgrow/growth/growth.hpp"

#include <chrono>
#include <map>
#include <memory>
#include <thread>

namespace dustgrow::campaign::roles {

namespace {

/// What a worker of either kind shares: the tasks by id, the messages it sends.
class Worker {
public:
    Worker(Comm& comm, const std::vector<Task>& tasks, const Manifest& manifest,
           const CampaignRunOptions& options, StopWatch& stop, const WorkerPlan& plan)
        : comm_(comm)
        , manifest_(manifest)
        , options_(options)
        , stop_(stop)
        , plan_(plan) {
        for (const Task& t : tasks) {
            by_id_[t.id] = &t;
        }
    }

    void send_ready(std::uint32_t slot) {
        ByteWriter out;
        out.boolean(stop_.check());
        out.u32(slot);
        comm_.send(0, tag_ready, out.bytes());
    }

    struct Assignment {
        const Task* task = nullptr;
        std::uint32_t resumes = 0;
        std::string image;
        std::uint32_t slot = 0;
    };
    Assignment assignment(const Message& m) const {
        ByteReader in(m.bytes);
        Assignment a;
        const std::uint64_t id = in.u64();
        a.resumes = in.u32();
        a.image = in.str();
        a.slot = in.u32();
        const auto found = by_id_.find(id);
        if (found == by_id_.end()) {
            throw Error("internal error: the master sent unknown task " + task_id_text(id));
        }
        a.task = found->second;
        return a;
    }

    /// The control of a task run whose checkpoints and progress go to the master.
    TaskRunControl control(const Task& task) {
        TaskRunControl c =
            task_control(options_, plan_.backend,
                         manifest_.records_trajectory(task.coordinates.replica), stop_, [this] {
                             if (comm_.poll(0, tag_stop)) {
                                 stop_.set();
                             }
                         });
        const std::uint64_t id = task.id;
        c.checkpoint = [this, id](const std::string& bytes, std::uint32_t done) {
            ByteWriter out;
            out.u64(id);
            out.u32(done);
            out.str(bytes);
            comm_.send(0, tag_checkpoint, out.bytes());
        };
        c.progress = [this, id](std::uint32_t done, std::uint32_t total, const char* phase) {
            ByteWriter out;
            out.u64(id);
            out.u32(done);
            out.u32(total);
            out.str(phase);
            comm_.send(0, tag_progress, out.bytes());
        };
        return c;
    }

    void report(std::uint64_t id, TaskRun& run) {
        if (!run.checkpoint_note.empty()) {
            ByteWriter out;
            out.str("task " + task_id_text(id) + ": " + run.checkpoint_note);
            comm_.send(0, tag_note, out.bytes());
        }
        if (run.outcome == TaskOutcome::finished) {
            ByteWriter out;
            encode(out, run.result);
            comm_.send(0, tag_result, out.bytes());
        } else {
            ByteWriter out;
            out.u64(id);
            out.str(run.checkpoint_image);
            comm_.send(0, tag_stopped, out.bytes());
        }
    }

    /// One task after another.
    bool run_one_at_a_time() {
        send_ready(0);
        while (true) {
            std::optional<Message> m = comm_.poll();
            if (!m) {
                stop_.check();
                std::this_thread::sleep_for(std::chrono::milliseconds(2));
                continue;
            }
            if (m->tag == tag_exit) {
                ByteReader in(m->bytes);
                return in.boolean();
            }
            if (m->tag == tag_stop) {
                stop_.set();
                continue;
            }
            if (m->tag != tag_task) {
                continue;
            }
            const Assignment a = assignment(*m);
            TaskRun run = run_task(*a.task, a.image, a.resumes, control(*a.task));
            report(a.task->id, run);
            send_ready(a.slot);
        }
    }

    /// plan_.slots tasks in flight on one batched engine.
    bool run_in_flight() {
        struct Slot {
            std::uint64_t id = 0;
            std::uint32_t slot = 0;
            std::unique_ptr<TaskExecution> execution;
        };
        GrowthBatch batch(plan_.backend);
        batch.set_threads(options_.threads);
        std::vector<std::unique_ptr<Slot>> running; // by the batch's growth index in this run()
        std::optional<bool> exit_stopped;           // set by tag_exit
        const auto handle = [&](const Message& m) {
            if (m.tag == tag_exit) {
                ByteReader in(m.bytes);
                exit_stopped = in.boolean();
            } else if (m.tag == tag_stop) {
                stop_.set();
            } else if (m.tag == tag_task) {
                const Assignment a = assignment(m);
                auto slot = std::make_unique<Slot>();
                slot->id = a.task->id;
                slot->slot = a.slot;
                slot->execution =
                    std::make_unique<TaskExecution>(*a.task, a.image, a.resumes, control(*a.task));
                batch.add(slot->execution->state(), slot->execution->growth_control());
                running.push_back(std::move(slot));
            }
        };
        batch.between_rounds = [&] {
            stop_.check();
            while (std::optional<Message> m = comm_.poll()) {
                handle(*m);
            }
        };
        batch.on_finished = [&](std::size_t k, const GrowthBatch::Outcome& outcome) {
            Slot& slot = *running[k];
            TaskRun run = slot.execution->finish(outcome.status, outcome.error);
            slot.execution.reset(); // the growth's state is no longer needed
            report(slot.id, run);
            send_ready(slot.slot);
        };
        for (std::uint32_t s = 0; s < plan_.slots; ++s) {
            send_ready(s);
        }
        while (!exit_stopped) {
            std::optional<Message> m = comm_.poll();
            if (!m) {
                stop_.check();
                std::this_thread::sleep_for(std::chrono::milliseconds(2));
                continue;
            }
            handle(*m);
            if (!running.empty()) {
                batch.run(); // until every growth in flight has ended
                running.clear();
            }
        }
        return *exit_stopped;
    }

private:
    Comm& comm_;
    const Manifest& manifest_;
    const CampaignRunOptions& options_;
    StopWatch& stop_;
    const WorkerPlan& plan_;
    std::map<std::uint64_t, const Task*> by_id_;
};

} // namespace

bool worker_loop(Comm& comm, const std::vector<Task>& tasks, const Manifest& manifest,
                 const CampaignRunOptions& options, StopWatch& stop, const WorkerPlan& plan) {
    take_device(plan, comm.rank());
    Worker worker(comm, tasks, manifest, options, stop, plan);
    return plan.slots > 1 || plan.backend == BatchBackend::cuda ? worker.run_in_flight()
                                                                : worker.run_one_at_a_time();
}

} // namespace dustgrow::campaign::roles
