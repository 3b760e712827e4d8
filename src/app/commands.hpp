// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace dustgrow::app {

/// Exit statuses of the dustgrow command.
enum ExitStatus : int {
    exit_ok = 0,
    exit_failure = 1,   ///< the run failed (numerical failure, I/O)
    exit_bad_input = 2, ///< bad option or value; nothing was run
    exit_stopped = 3,   ///< stopped by a signal or a limit; resumable
};

/// A registered subcommand's action, run after parsing; returns the exit status.
using CommandAction = std::function<int()>;

/// `dustgrow collide`: a two-monomer collision.
CommandAction add_collide_command(CLI::App& app);

/// `dustgrow grow`: one aggregate by collisions or sticking.
CommandAction add_grow_command(CLI::App& app);

/// `dustgrow measure`: the structure metrics of aggregate files.
CommandAction add_measure_command(CLI::App& app);

/// `dustgrow export`: aggregates as extended XYZ, legacy VTK or XDMF.
CommandAction add_export_command(CLI::App& app);

/// `dustgrow campaign`: validate, run, summary and status of campaigns.
CommandAction add_campaign_command(CLI::App& app);

/// `dustgrow campaign report` (a subcommand of `campaign`).
CommandAction add_campaign_report(CLI::App& campaign);

} // namespace dustgrow::app
