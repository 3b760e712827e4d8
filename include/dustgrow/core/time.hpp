// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

namespace dustgrow {

/// Seconds since the Unix epoch (wall clock, for records and heartbeats).
double unix_now();

/// "HH:MM:SS" for a duration in seconds; "--:--:--" when it is negative or
/// not finite (unknown).
std::string clock_text(double seconds);

} // namespace dustgrow
