// SPDX-License-Identifier: GPL-3.0-or-later
#include "slurm_support.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/core/error.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace dustgrow::app {

std::string shell_quote(const std::string& text) {
    std::string out = "'";
    for (const char c : text) {
        if (c == '\'') {
            out += "'\\''";
        } else {
            out += c;
        }
    }
    return out + "'";
}

int capture(const std::string& command, std::string& out, std::string* err) {
    const std::string err_file = "/tmp/dustgrow-capture-" + std::to_string(::getpid()) + ".err";
    FILE* pipe = ::popen((command + " 2>" + err_file).c_str(), "r");
    if (pipe == nullptr) {
        return -1;
    }
    char buffer[4096];
    std::size_t n;
    out.clear();
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) {
        out.append(buffer, n);
    }
    const int raw = ::pclose(pipe);
    if (err != nullptr) {
        std::ifstream in(err_file);
        std::ostringstream text;
        text << in.rdbuf();
        *err = text.str();
    }
    std::remove(err_file.c_str());
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

double parse_walltime(const std::string& text) {
    const auto bad = [&] {
        return InputError("--time", text, "MINUTES, MM:SS, HH:MM:SS or D-HH:MM:SS, > 0");
    };
    std::string rest = text;
    double days = 0.0;
    if (const std::size_t dash = rest.find('-'); dash != std::string::npos) {
        try {
            days = std::stod(rest.substr(0, dash));
        } catch (const std::exception&) {
            throw bad();
        }
        rest = rest.substr(dash + 1);
    }
    std::vector<double> parts;
    std::stringstream stream(rest);
    for (std::string part; std::getline(stream, part, ':');) {
        std::size_t used = 0;
        try {
            parts.push_back(std::stod(part, &used));
        } catch (const std::exception&) {
            throw bad();
        }
        if (used != part.size() || parts.back() < 0) {
            throw bad();
        }
    }
    double seconds = 0.0;
    if (parts.size() == 1) {
        seconds = parts[0] * (days > 0 ? 3600.0 : 60.0); // D-HH or MINUTES
    } else if (parts.size() == 2) {
        seconds = days > 0 ? parts[0] * 3600 + parts[1] * 60 : parts[0] * 60 + parts[1];
    } else if (parts.size() == 3) {
        seconds = parts[0] * 3600 + parts[1] * 60 + parts[2];
    } else {
        throw bad();
    }
    seconds += days * 86400.0;
    if (!(seconds > 0) || !std::isfinite(seconds)) {
        throw bad();
    }
    return seconds;
}

double stop_after_for(double walltime_s) {
    return walltime_s >= 1200.0 ? walltime_s - 240.0 : 0.8 * walltime_s;
}

namespace {

bool only(const std::string& text, const std::string& allowed) {
    for (const char c : text) {
        const bool alphanumeric =
            (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
        if (!alphanumeric && allowed.find(c) == std::string::npos) {
            return false;
        }
    }
    return true;
}

} // namespace

bool safe_in_sbatch_line(const std::string& path) {
    return !path.empty() && only(path, "/._-+@%,=:~");
}

void validate(const SubmitOptions& o) {
    const auto name = [](const char* option, const std::string& value, bool list) {
        const bool ok = only(value, list ? "_.-," : "_.-") &&
                        (!list || (value.front() != ',' && value.back() != ',' &&
                                   value.find(",,") == std::string::npos));
        if (!value.empty() && !ok) {
            throw InputError(option, "'" + value + "'",
                             std::string("a SLURM name: letters, digits, '_', '.' and '-'") +
                                 (list ? ", several separated by ','" : ""));
        }
    };
    name("--partition", o.partition, true);
    name("--account", o.account, false);
    name("--qos", o.qos, false);
    if (o.mpi.empty() || !only(o.mpi, "_")) {
        throw InputError("--mpi", "'" + o.mpi + "'",
                         "an srun --mpi plugin name (letters, digits and '_', e.g. pmix, pmi2)");
    }
    if (o.time.empty() || !only(o.time, ":-") ||
        o.time.find_first_not_of("0123456789:-") != std::string::npos) {
        throw InputError("--time", "'" + o.time + "'",
                         "MINUTES, MM:SS, HH:MM:SS or D-HH:MM:SS, > 0");
    }
    parse_walltime(o.time);
}

std::string render_sbatch(const SubmitOptions& o) {
    validate(o);
    std::string job_name = "dustgrow-" + o.campaign_name;
    for (char& c : job_name) {
        if (!only(std::string(1, c), "_.-")) {
            c = '_';
        }
    }
    // The log beside the archive when its path can stand in an #SBATCH line;
    // else in the directory sbatch runs in (sbatch reads those lines itself,
    // without a shell, so they cannot be quoted).
    const std::string log =
        safe_in_sbatch_line(o.archive) ? o.archive + ".slurm-%j.log" : job_name + ".slurm-%j.log";
    std::string extra;
    if (!o.partition.empty()) {
        extra += "#SBATCH --partition=" + o.partition + "\n";
    }
    if (!o.account.empty()) {
        extra += "#SBATCH --account=" + o.account + "\n";
    }
    if (!o.qos.empty()) {
        extra += "#SBATCH --qos=" + o.qos + "\n";
    }
    std::string run_options;
    if (o.gpus_per_node > 0) {
        extra += "#SBATCH --gpus-per-node=" + std::to_string(o.gpus_per_node) + "\n";
        run_options += " --gpu";
    }
    if (o.in_flight > 0) {
        run_options += " --in-flight " + std::to_string(o.in_flight);
    }
    const std::map<std::string, std::string> values = {
        {"JOB_NAME", job_name},
        {"NODES", std::to_string(o.nodes)},
        {"NTASKS_PER_NODE", std::to_string(o.ntasks_per_node)},
        {"CPUS_PER_TASK", std::to_string(o.cpus_per_task)},
        {"TIME", o.time},
        {"LOG", log},
        {"EXTRA_SBATCH", extra},
        {"WORKDIR", shell_quote(o.workdir)},
        {"MPI", o.mpi},
        {"DUSTGROW", shell_quote(o.dustgrow)},
        {"MANIFEST", o.manifest.empty() ? std::string() : shell_quote(o.manifest)},
        {"ARCHIVE", shell_quote(o.archive)},
        {"STOP_AFTER", format_exact(std::floor(stop_after_for(parse_walltime(o.time)))) + "s"},
        {"RUN_OPTIONS", run_options},
    };
    std::string out(sbatch_template());
    for (const auto& [key, value] : values) {
        const std::string mark = "{{" + key + "}}";
        for (std::size_t at = out.find(mark); at != std::string::npos;
             at = out.find(mark, at + value.size())) {
            out.replace(at, mark.size(), value);
        }
    }
    // An empty EXTRA_SBATCH leaves a blank line; harmless for sbatch.
    return out;
}

std::vector<std::string> submit_jobs(const SubmitOptions& o, const std::string& script_path) {
    std::string out;
    if (capture("command -v sbatch", out) != 0) {
        throw Error("sbatch not found: SLURM is not installed here or not on PATH (use --dry-run "
                    "to see the script)");
    }
    write_file_atomically(script_path, render_sbatch(o));
    std::vector<std::string> ids;
    for (std::uint32_t i = 0; i < o.chain; ++i) {
        std::string command = "sbatch --parsable";
        if (!ids.empty()) {
            command.append(" --dependency=afterany:").append(ids.back());
        }
        command.append(" ").append(shell_quote(script_path));
        std::string err;
        if (capture(command, out, &err) != 0) {
            std::string message = "sbatch failed";
            if (!ids.empty()) {
                message.append(" after submitting ").append(std::to_string(ids.size()));
                message.append(" job(s)");
            }
            message.append(": ").append(err.empty() ? out : err);
            throw Error(message);
        }
        std::string id = out.substr(0, out.find_first_of(";\n"));
        if (id.empty()) {
            throw Error("sbatch printed no job id: " + out);
        }
        ids.push_back(id);
    }
    return ids;
}

std::vector<SlurmJob> slurm_job_states(const std::vector<std::string>& ids, std::string& why) {
    std::vector<SlurmJob> jobs;
    std::string out;
    if (capture("command -v squeue", out) != 0) {
        why = "squeue not found: SLURM is not reachable from here";
        return jobs;
    }
    for (const std::string& id : ids) {
        std::string err;
        SlurmJob job;
        job.id = id;
        job.state = "unknown";
        if (capture("squeue -h -j " + shell_quote(id) + " -o '%T|%M|%l|%r'", out, &err) != 0) {
            if (err.find("Invalid job id") == std::string::npos) {
                why = "squeue failed: " + err.substr(0, err.find('\n'));
                return {};
            }
            out.clear();
        }
        if (!out.empty()) {
            std::stringstream row(out.substr(0, out.find('\n')));
            std::string state, elapsed, limit, reason;
            std::getline(row, state, '|');
            std::getline(row, elapsed, '|');
            std::getline(row, limit, '|');
            std::getline(row, reason, '|');
            job.state = state;
            job.detail = "elapsed " + elapsed + " of " + limit +
                         (reason.empty() || reason == "None" ? "" : ", reason " + reason);
        } else if (capture("scontrol show job " + shell_quote(id), out, &err) == 0) {
            const std::size_t at = out.find("JobState=");
            if (at != std::string::npos) {
                job.state = out.substr(at + 9, out.find_first_of(" \n", at) - at - 9);
            }
            const std::size_t restarts = out.find("Restarts=");
            if (restarts != std::string::npos) {
                job.detail =
                    "restarts " +
                    out.substr(restarts + 9, out.find_first_of(" \n", restarts) - restarts - 9);
            }
        } else {
            job.detail = "no longer known to SLURM (finished; no accounting to ask)";
        }
        jobs.push_back(job);
    }
    return jobs;
}

} // namespace dustgrow::app
