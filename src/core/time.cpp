// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/core/time.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

namespace dustgrow {

double unix_now() {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
        .count();
}

std::string clock_text(double seconds) {
    if (!std::isfinite(seconds) || seconds < 0) {
        return "--:--:--";
    }
    const auto total = static_cast<long long>(seconds + 0.5);
    char text[32];
    std::snprintf(text, sizeof text, "%02lld:%02lld:%02lld", total / 3600, (total / 60) % 60,
                  total % 60);
    return text;
}

} // namespace dustgrow
