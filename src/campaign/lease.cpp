// SPDX-License-Identifier: GPL-3.0-or-later
// The campaign's single-writer lease (lease.hpp).
#include "lease.hpp"

#include "roles.hpp"

#include "dustgrow/archive/aggregate_file.hpp"
#include "dustgrow/core/text.hpp"
#include "dustgrow/core/time.hpp"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <sstream>
#include <unistd.h>

namespace dustgrow::campaign::roles {

namespace {

/// A lock from another host not renewed for this long is stale.
constexpr double stale_lock_s = 600.0;

/// Whether a process of this host is running (a zombie, killed but not yet
/// reaped, is not).
bool process_alive(long pid) {
    if (pid <= 0 || (::kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM)) {
        return false;
    }
    const std::string stat = read_file("/proc/" + std::to_string(pid) + "/stat");
    const std::size_t close = stat.rfind(')');
    if (close != std::string::npos && close + 2 < stat.size()) {
        const char state = stat[close + 2];
        return state != 'Z' && state != 'X';
    }
    return true;
}

} // namespace

std::string Lease::acquire() {
    const std::string me = host_name() + " " + std::to_string(::getpid());
    for (int attempt = 0; attempt < 2; ++attempt) {
        const int fd = ::open(lock_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
        if (fd >= 0) {
            const std::string text = me + " " + format_exact(unix_now()) + "\n";
            const bool written =
                ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
            ::fsync(fd);
            ::close(fd);
            if (!written) {
                std::remove(lock_.c_str());
                return lock_ + ": cannot write the lock file";
            }
            held_ = true;
            return {};
        }
        if (errno != EEXIST) {
            return lock_ + ": cannot create the lock file: " + std::strerror(errno);
        }
        std::istringstream in(read_file(lock_));
        std::string host;
        long pid = 0;
        double renewed = 0.0;
        in >> host >> pid >> renewed;
        const bool same_host = host == host_name();
        const bool alive = same_host ? process_alive(pid) : unix_now() - renewed < stale_lock_s;
        if (alive) {
            return archive_ + " is in use by another campaign run (" + lock_ + ": host " + host +
                   ", pid " + std::to_string(pid) +
                   "); wait for it to finish, or remove the lock file if that run is gone";
        }
        log_line("taking over the stale lock %s (host %s, pid %ld is gone)", lock_.c_str(),
                 host.c_str(), pid);
        std::remove(lock_.c_str());
    }
    return lock_ + ": another run took the lock at the same moment";
}

bool Lease::renew() {
    if (!held_) {
        return false;
    }
    std::istringstream in(read_file(lock_));
    std::string host;
    long pid = 0;
    in >> host >> pid;
    if (host != host_name() || pid != ::getpid()) {
        log_line("LOST THE LOCK %s to host %s pid %ld: stopping so that only one run writes",
                 lock_.c_str(), host.c_str(), pid);
        held_ = false;
        return false;
    }
    write_file_atomically(lock_, host_name() + " " + std::to_string(::getpid()) + " " +
                                     format_exact(unix_now()) + "\n");
    return true;
}

void Lease::release() {
    if (held_) {
        std::remove(lock_.c_str());
        held_ = false;
    }
}

} // namespace dustgrow::campaign::roles
