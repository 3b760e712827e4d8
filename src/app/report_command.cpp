// SPDX-License-Identifier: GPL-3.0-or-later
// `dustgrow campaign report`: the paper's figures from a campaign archive, by
// the Python/matplotlib program share/dustgrow/campaign_report.py, written
// into a fresh folder that replaces --out only when everything is there.
#include "commands.hpp"
#include "slurm_support.hpp"

#include "dustgrow/archive/aggregate_source.hpp"
#include "dustgrow/archive/campaign_archive.hpp"

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace dustgrow::app {

namespace {

namespace fs = std::filesystem;

constexpr const char* marker_name = ".dustgrow-report";

struct ReportOptions {
    std::string archive;
    std::string out;
    std::string group;
    std::string render_metric = "p_fes";
    int frames_tasks = 100;
    std::string python;
};

int bad(const std::string& message) {
    std::fprintf(stderr, "dustgrow campaign report: %s\n", message.c_str());
    return exit_bad_input;
}

/// The report program: $DUSTGROW_REPORT_SCRIPT, else beside an installed
/// executable (PREFIX/bin/dustgrow → PREFIX/share/dustgrow/), else in the
/// source tree this executable was built from.
std::string find_script(std::vector<std::string>& tried) {
    if (const char* env = std::getenv("DUSTGROW_REPORT_SCRIPT"); env != nullptr && *env != 0) {
        tried.push_back(std::string(env) + " ($DUSTGROW_REPORT_SCRIPT)");
        return fs::is_regular_file(env) ? std::string(env) : std::string();
    }
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const fs::path installed =
            exe.parent_path().parent_path() / "share" / "dustgrow" / "campaign_report.py";
        tried.push_back(installed.string());
        if (fs::is_regular_file(installed)) {
            return installed.string();
        }
    }
    tried.push_back(DUSTGROW_REPORT_SOURCE_SCRIPT);
    return fs::is_regular_file(DUSTGROW_REPORT_SOURCE_SCRIPT) ? DUSTGROW_REPORT_SOURCE_SCRIPT
                                                              : std::string();
}

/// The first Python that has NumPy, h5py and matplotlib ($DUSTGROW_PYTHON or
/// --python alone when given, else python3 on PATH, then /usr/bin/python3);
/// empty with `why` naming what each lacks.
std::string find_python(const std::string& given, std::string& why) {
    std::vector<std::string> candidates;
    if (!given.empty()) {
        candidates.push_back(given);
    } else if (const char* env = std::getenv("DUSTGROW_PYTHON"); env != nullptr && *env != 0) {
        candidates.push_back(env);
    } else {
        candidates = {"python3", "/usr/bin/python3"};
    }
    const std::string probe =
        "import importlib.util as u; print(' '.join(m for m in ('numpy', 'h5py', 'matplotlib') "
        "if u.find_spec(m) is None))";
    std::vector<std::string> packages;
    for (const std::string& python : candidates) {
        std::string out;
        const int status = capture(shell_quote(python) + " -c " + shell_quote(probe), out);
        while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) {
            out.pop_back();
        }
        if (status != 0) {
            why += (why.empty() ? "" : "; ") + python + " does not run";
            continue;
        }
        if (out.empty()) {
            return python;
        }
        why += (why.empty() ? "" : "; ") + python + " lacks " + out;
        for (const char* m : {"numpy", "h5py", "matplotlib"}) {
            if (out.find(m) != std::string::npos) {
                packages.push_back(std::string("python3-") + m);
            }
        }
    }
    std::string list;
    for (const std::string& p : packages) {
        if (list.find(p) == std::string::npos) {
            list += (list.empty() ? "" : " ") + p;
        }
    }
    why += list.empty() ? std::string() : " (install " + list + ": tools/install-deps does)";
    return {};
}

/// Runs argv, with this process ignoring SIGINT and SIGTERM meanwhile (the
/// child gets them and ends; we clean up after it). Returns the exit status,
/// or 128 + the signal that ended it.
int run_program(const std::vector<std::string>& argv) {
    std::vector<char*> args;
    for (const std::string& a : argv) {
        args.push_back(const_cast<char*>(a.c_str()));
    }
    args.push_back(nullptr);
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = ::fork();
    if (pid < 0) {
        return -1;
    }
    if (pid == 0) {
        ::execvp(args[0], args.data());
        std::fprintf(stderr, "dustgrow campaign report: cannot run %s\n", args[0]);
        ::_exit(127);
    }
    auto* old_int = std::signal(SIGINT, SIG_IGN);
    auto* old_term = std::signal(SIGTERM, SIG_IGN);
    int raw = 0;
    while (::waitpid(pid, &raw, 0) < 0 && errno == EINTR) {
    }
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
}

int run_report(const ReportOptions& o) {
    // The archive: a campaign archive with at least one finished task.
    std::string detail;
    switch (inspect_campaign_archive(o.archive, &detail)) {
    case ArchiveKind::missing:
        return bad(o.archive + ": no such file");
    case ArchiveKind::foreign:
        return bad(o.archive + ": not a dustgrow campaign archive (" + detail + ")");
    case ArchiveKind::unreadable:
        return bad(o.archive + ": not a readable campaign archive (" + detail + ")");
    case ArchiveKind::campaign:
        break;
    }
    try {
        if (archive_task_ids(o.archive).empty()) {
            return bad(o.archive + ": holds no finished task yet (dustgrow campaign status " +
                       o.archive + " says how far it is): nothing to plot");
        }
    } catch (const Error& e) {
        return bad(e.what());
    }
    // The output folder: its parent exists and is writable; the folder itself
    // is absent, empty, or an earlier report (which is replaced).
    const fs::path out = fs::absolute(fs::path(o.out)).lexically_normal();
    const fs::path target = out.filename().empty() ? out.parent_path() : out;
    const fs::path parent = target.parent_path();
    std::error_code ec;
    if (!fs::is_directory(parent, ec)) {
        return bad("--out = " + o.out + ": its parent folder " + parent.string() +
                   " does not exist (create it first)");
    }
    if (::access(parent.c_str(), W_OK | X_OK) != 0) {
        return bad("--out = " + o.out + ": the folder " + parent.string() + " is not writable");
    }
    const bool exists = fs::exists(target, ec);
    if (exists) {
        if (!fs::is_directory(target, ec)) {
            return bad("--out = " + o.out + " exists and is not a folder");
        }
        if (!fs::is_empty(target, ec) && !fs::exists(target / marker_name, ec)) {
            return bad("--out = " + o.out +
                       " exists and holds files that are no dustgrow report: choose another "
                       "folder (an earlier report there would be replaced)");
        }
    }
    std::vector<std::string> tried;
    const std::string script = find_script(tried);
    if (script.empty()) {
        std::string list;
        for (const std::string& t : tried) {
            list += (list.empty() ? "" : ", ") + t;
        }
        return bad("the report program campaign_report.py is not at " + list);
    }
    std::string why;
    const std::string python = find_python(o.python, why);
    if (python.empty()) {
        return bad("no Python with NumPy, h5py and matplotlib: " + why);
    }
    // Written into a fresh folder beside the target, moved into place at the end.
    std::string pattern = (parent / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
    if (::mkdtemp(pattern.data()) == nullptr) {
        return bad("cannot create a folder in " + parent.string());
    }
    const fs::path temporary = pattern;
    const mode_t mask = ::umask(0); // mkdtemp makes it private; a report is not
    ::umask(mask);
    ::chmod(temporary.c_str(), 0777 & ~mask);
    std::error_code exe_ec;
    const std::string self = fs::read_symlink("/proc/self/exe", exe_ec).string();
    std::vector<std::string> argv = {python,
                                     script,
                                     o.archive,
                                     "--out",
                                     temporary.string(),
                                     "--dustgrow",
                                     exe_ec ? std::string("dustgrow") : self,
                                     "--render-metric",
                                     o.render_metric,
                                     "--frames-tasks",
                                     std::to_string(o.frames_tasks)};
    if (!o.group.empty()) {
        argv.insert(argv.end(), {"--group", o.group});
    }
    const int status = run_program(argv);
    if (status != 0) {
        fs::remove_all(temporary, ec);
        if (status >= 128) {
            std::fprintf(stderr,
                         "dustgrow campaign report: stopped by signal %d; nothing written\n",
                         status - 128);
            return exit_stopped;
        }
        return status == exit_bad_input ? exit_bad_input : exit_failure;
    }
    if (FILE* marker = std::fopen((temporary / marker_name).c_str(), "w")) {
        std::fprintf(marker, "made by dustgrow campaign report from %s\n", o.archive.c_str());
        std::fclose(marker);
    }
    const fs::path old =
        parent / ("." + target.filename().string() + ".old-" + std::to_string(::getpid()));
    if (exists) {
        fs::rename(target, old, ec);
        if (ec) {
            fs::remove_all(temporary, ec);
            return bad("cannot move the earlier report " + target.string() + " aside");
        }
    }
    fs::rename(temporary, target, ec);
    if (ec) {
        if (exists) {
            fs::rename(old, target, ec);
        }
        fs::remove_all(temporary, ec);
        return bad("cannot move the report into " + target.string());
    }
    if (exists) {
        fs::remove_all(old, ec);
    }
    std::fprintf(stderr, "dustgrow campaign report: open %s\n",
                 (target / "index.html").string().c_str());
    return exit_ok;
}

} // namespace

CommandAction add_campaign_report(CLI::App& campaign) {
    auto options = std::make_shared<ReportOptions>();
    ReportOptions& o = *options;
    CLI::App* cmd = campaign.add_subcommand(
        "report",
        "Figures of an archive as the paper shows them (PNG, PDF, the data of each as JSON, "
        "index.html with the tables), for whatever it holds. Runs the Python/matplotlib "
        "program campaign_report.py: $DUSTGROW_REPORT_SCRIPT, else PREFIX/share/dustgrow/ "
        "beside an installed PREFIX/bin/dustgrow, else share/dustgrow/ of the source tree it "
        "was built from; with $DUSTGROW_PYTHON or --python, else the first of python3 (PATH) "
        "and /usr/bin/python3 that has NumPy, h5py and matplotlib (exit 2 naming what is "
        "missing)");
    cmd->add_option("archive", o.archive, "campaign archive")->required();
    cmd->add_option("--out", o.out,
                    "folder to write (created; an earlier report there is replaced, only "
                    "once the new one is complete)")
        ->required();
    cmd->add_option("--group", o.group,
                    "the group of the replica figure: METHOD/N/T (collision/30/3) or "
                    "sticking/N; default: the collision group with the most finished tasks");
    cmd->add_option("--render-metric", o.render_metric,
                    "the metric whose lowest, median and highest replicas per group are drawn")
        ->capture_default_str();
    cmd->add_option("--frames-tasks", o.frames_tasks,
                    "measure the trajectories of at most this many tasks for the figure along "
                    "the growth (0: none)")
        ->capture_default_str()
        ->check(CLI::Range(0, 100000));
    cmd->add_option("--python", o.python, "the Python interpreter to use");
    return [options, cmd]() -> int {
        if (!cmd->parsed()) {
            return -1;
        }
        return run_report(*options);
    };
}

} // namespace dustgrow::app
