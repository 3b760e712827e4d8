// SPDX-License-Identifier: GPL-3.0-or-later
// What the campaign's ranks share (roles.hpp).
#include "roles.hpp"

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

TaskRunControl task_control(const CampaignRunOptions& options, bool trajectory, StopWatch& stop,
                            std::function<void()> also) {
    TaskRunControl control;
    control.threads = options.threads;
    control.record_trajectory = trajectory;
    control.checkpoint_interval_s = options.checkpoint_interval_s;
    control.stop_requested = stop.flag();
    control.batch_backend = options.batch_backend;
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

} // namespace dustgrow::campaign::roles
