// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// SLURM for campaigns (campaign.md §5): the sbatch script, submission with
// chaining, and the state of a campaign's jobs.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dustgrow::app {

struct SubmitOptions {
    std::string manifest; ///< absolute path, or empty for the embedded demo
    std::string archive;  ///< absolute path
    std::string campaign_name;
    std::string dustgrow; ///< absolute path of this executable
    std::string workdir;
    std::uint32_t nodes = 1;
    std::uint32_t ntasks_per_node = 4;
    std::uint32_t cpus_per_task = 1;
    std::string time = "24:00:00";
    std::string partition;
    std::string account;
    std::string qos;
    std::string mpi = "pmix"; ///< srun --mpi plugin
    std::uint32_t chain = 1;
    /// GPUs per node (#SBATCH --gpus-per-node, and campaign run --gpu); 0: none.
    std::uint32_t gpus_per_node = 0;
    /// campaign run --in-flight; 0: its default.
    std::uint32_t in_flight = 0;
};

/// "HH:MM:SS", "MM:SS", "D-HH:MM:SS" or minutes → seconds; throws InputError.
double parse_walltime(const std::string& text);
/// The --stop-after backstop for a walltime: 240 s before it (the signal
/// comes 300 s before), or 80 % of walltimes under 20 minutes.
double stop_after_for(double walltime_s);

/// Throws InputError naming the first value that cannot go into a job
/// script as it is: partition, account and QOS names, the walltime and the
/// srun --mpi plugin must be what SLURM accepts (letters, digits, '_', '.',
/// '-'; partitions comma-separated; the walltime of digits, ':' and '-').
/// Paths need no check: the script quotes every path it runs with.
void validate(const SubmitOptions& options);

/// Whether a path can stand unquoted in an #SBATCH line (which sbatch, not
/// the shell, reads): letters, digits and / . _ - + @ % , = : ~ only.
bool safe_in_sbatch_line(const std::string& path);

/// The job script (slurm/campaign.sbatch.in with the options filled in).
/// Calls validate(); the job name is the campaign name with every character
/// outside [A-Za-z0-9_.-] replaced by '_'.
std::string render_sbatch(const SubmitOptions& options);

/// Writes the script beside the archive and submits it J times (the later
/// ones with --dependency=afterany on the previous); returns the job ids.
/// Throws Error naming what failed (no sbatch, sbatch's own message).
std::vector<std::string> submit_jobs(const SubmitOptions& options, const std::string& script_path);

/// One job of the campaign as SLURM sees it.
struct SlurmJob {
    std::string id;
    std::string state;  ///< PENDING, RUNNING, COMPLETED, ... or "unknown"
    std::string detail; ///< reason, elapsed and limit, as SLURM gives them
};
/// The states of these jobs (squeue, else scontrol show job). Empty with
/// `why` set when SLURM cannot be reached.
std::vector<SlurmJob> slurm_job_states(const std::vector<std::string>& ids, std::string& why);

/// Runs a command line, capturing stdout (and stderr into `err`); returns its
/// exit status (-1 when it could not run).
int capture(const std::string& command, std::string& out, std::string* err = nullptr);

/// Single-quoted for sh.
std::string shell_quote(const std::string& text);

} // namespace dustgrow::app

namespace dustgrow::app {
/// slurm/campaign.sbatch.in, compiled in.
std::string_view sbatch_template();
} // namespace dustgrow::app
