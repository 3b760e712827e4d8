// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// Cooperative stop requests for long computations that are not steps of a
/// growth (the metrics): the computation polls a StopToken at bounded
/// intervals and, when a stop is requested, throws Stopped, which its caller
/// turns into "stopped, resumable" (never into a result).

#include "dustgrow/core/error.hpp"

#include <cstdint>
#include <functional>
#include <utility>

namespace dustgrow {

/// Thrown by StopToken::check() when a stop was requested.
class Stopped : public Error {
public:
    Stopped()
        : Error("stopped on request") {}
};

class StopToken {
public:
    /// Never requests a stop.
    StopToken() = default;
    /// `requested()` is polled; it may also look for stop messages or deadlines.
    explicit StopToken(std::function<bool()> requested)
        : requested_(std::move(requested)) {}

    bool requested() const { return requested_ && requested_(); }
    /// Throws Stopped when a stop was requested.
    void check() const {
        if (requested()) {
            throw Stopped();
        }
    }
    /// check() on every `every`-th call with a counter the caller keeps: a
    /// cheap poll for tight loops.
    void check_every(std::uint64_t& counter, std::uint64_t every) const {
        if (++counter % every == 0) {
            check();
        }
    }

private:
    std::function<bool()> requested_;
};

} // namespace dustgrow
