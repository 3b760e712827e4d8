// SPDX-License-Identifier: GPL-3.0-or-later
// What the campaign's ranks share (roles.hpp).
#include "roles.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iterator>
#include <unistd.h>

namespace dustgrow::campaign::roles {

void log_line(const char* format, ...) {
    char when[32];
    const std::time_t now = std::time(nullptr);
    std::tm local{};
    localtime_r(&now, &local);
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", &local);
    char text[2048];
    va_list args;
    va_start(args, format);
    std::vsnprintf(text, sizeof text, format, args);
    va_end(args);
    std::fprintf(stderr, "[%s] %s\n", when, text);
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return {};
    }
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string host_name() {
    char name[256] = {};
    ::gethostname(name, sizeof name - 1);
    return name;
}

std::string campaign_identity_text(const Manifest& m) {
    return campaign_physics_text(m) + "campaign_seed = " + std::to_string(m.seed) + "\n";
}

TaskRunControl task_control(const CampaignRunOptions& options, BatchBackend backend,
                            bool trajectory, StopWatch& stop, std::function<void()> also) {
    TaskRunControl control;
    control.threads = options.threads;
    control.record_trajectory = trajectory;
    control.checkpoint_interval_s = options.checkpoint_interval_s;
    control.stop_requested = stop.flag();
    control.batch_backend = backend;
    control.poll = [&stop, also = std::move(also), last = Clock::now()]() mutable {
        if (seconds_since(last) < 0.05) {
            return;
        }
        last = Clock::now();
        stop.check();
        if (also) {
            also();
        }
    };
    return control;
}

std::uint32_t largest_task(const std::vector<Task>& tasks) {
    std::uint32_t most = 0;
    for (const Task& t : tasks) {
        most = std::max(most, t.coordinates.n_monomers);
    }
    return most;
}

void take_device(const WorkerPlan& plan, int rank) {
    if (plan.backend != BatchBackend::cuda) {
        return;
    }
    use_batch_device(plan.device);
    log_line("rank %d: %u tasks in flight on GPU %d, %s (%s)", rank, plan.slots, plan.device,
             plan.device_name.c_str(), plan.device_id.c_str());
}

} // namespace dustgrow::campaign::roles
