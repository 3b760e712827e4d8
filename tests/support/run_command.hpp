// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// Runs the dustgrow executable as a user would, capturing its exit status,
// standard output and standard error.

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace dustgrow::testing {

struct Invocation {
    int status = -1; ///< exit status, or -1 if killed by a signal
    std::string out;
    std::string err;
};

inline std::string read_file(const std::string& path) {
    std::string text;
    if (FILE* f = std::fopen(path.c_str(), "rb")) {
        std::array<char, 4096> buffer{};
        std::size_t n;
        while ((n = std::fread(buffer.data(), 1, buffer.size(), f)) > 0) {
            text.append(buffer.data(), n);
        }
        std::fclose(f);
    }
    return text;
}

/// Runs a shell command line, capturing its standard output and exit status
/// (-1 if a signal ended it).
inline Invocation capture_output(const std::string& command) {
    Invocation r;
    FILE* pipe = popen(command.c_str(), "r");
    EXPECT_NE(pipe, nullptr);
    std::array<char, 4096> buffer{};
    std::size_t n;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) {
        r.out.append(buffer.data(), n);
    }
    const int raw = pclose(pipe);
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    return r;
}

/// `dustgrow ARGUMENTS` through the shell (arguments are not quoted).
inline Invocation run_dustgrow(const std::string& arguments) {
    // One file per process and call: CTest runs tests in parallel.
    static int calls = 0;
    const std::string err_file = ::testing::TempDir() + "dustgrow_stderr_" +
                                 std::to_string(getpid()) + "_" + std::to_string(calls++) + ".txt";
    const std::string command =
        std::string(DUSTGROW_EXECUTABLE) + " " + arguments + " 2>" + err_file;
    Invocation r = capture_output(command);
    r.err = read_file(err_file);
    std::remove(err_file.c_str());
    return r;
}

/// A shell command line with a watchdog: coreutils `timeout` ends it (exit
/// 124, the test then fails on the status) after `timeout_s`; stdout and
/// stderr are captured together.
inline Invocation run_bounded(const std::string& command, double timeout_s = 600.0) {
    const std::string line =
        "timeout -k 10 " + std::to_string(static_cast<int>(timeout_s)) + " " + command + " 2>&1";
    Invocation r = capture_output(line);
    r.err = r.out;
    return r;
}

/// `dustgrow ARGUMENTS` with a watchdog (run_bounded).
inline Invocation run_dustgrow_bounded(const std::string& arguments, double timeout_s = 600.0) {
    return run_bounded(std::string(DUSTGROW_EXECUTABLE) + " " + arguments, timeout_s);
}

/// The external reference data (../shared/reference beside the repository,
/// or $DUSTGROW_SHARED_DIR); empty when it is not there.
inline std::string shared_directory() {
    const char* override_dir = std::getenv("DUSTGROW_SHARED_DIR");
    const std::string dir = override_dir != nullptr ? override_dir : DUSTGROW_SHARED_DIR;
    return std::ifstream(dir + "/reference/ddscat/README.md").good() ? dir : std::string();
}

/// Waits for a child with a watchdog: one still running after `timeout_s` is
/// killed (its process group too) and the test fails. Returns the raw wait
/// status (or -1 when the watchdog fired).
inline int wait_for_exit(pid_t pid, double timeout_s = 300.0) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    int status = 0;
    while (true) {
        const pid_t done = waitpid(pid, &status, WNOHANG);
        if (done == pid) {
            return status;
        }
        if (done < 0 || std::chrono::steady_clock::now() > deadline) {
            ::kill(-pid, SIGKILL);
            ::kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            ADD_FAILURE() << "watchdog: process " << pid << " did not exit within " << timeout_s
                          << " s; killed";
            return -1;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

/// Polls until `path` exists (true) or `timeout_s` passes (false, and the
/// test fails).
inline bool wait_for_file(const std::string& path, double timeout_s = 120.0) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!std::ifstream(path).good()) {
        if (std::chrono::steady_clock::now() > deadline) {
            ADD_FAILURE() << "timed out after " << timeout_s << " s waiting for " << path;
            return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
}

/// A fresh, empty directory under the test temporary directory.
inline std::string fresh_directory(const std::string& name) {
    const std::string path =
        ::testing::TempDir() + "dustgrow_" + name + "_" + std::to_string(getpid());
    const std::string command = "rm -rf '" + path + "' && mkdir -p '" + path + "'";
    EXPECT_EQ(std::system(command.c_str()), 0);
    return path;
}

} // namespace dustgrow::testing
