// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// The campaign's single-writer lease (campaign.md §4): ARCHIVE.lock holds
// "host pid renewed-unix-time". Taken with O_EXCL; a lock whose process is gone
// (same host) or that was not renewed for stale_lock_s (another host) is taken
// over; renewed by rewriting it atomically. Internal to src/campaign.

#include <string>

namespace dustgrow::campaign::roles {

class Lease {
public:
    Lease(std::string lock_path, std::string archive_path)
        : lock_(std::move(lock_path))
        , archive_(std::move(archive_path)) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease() { release(); }

    /// Takes the lease; returns why not (nothing taken) or empty.
    std::string acquire();
    /// Rewrites the lock with the time now. False when another run holds it
    /// now (logged; the lease is then no longer held).
    bool renew();
    void release();
    bool held() const noexcept { return held_; }

private:
    std::string lock_;
    std::string archive_;
    bool held_ = false;
};

} // namespace dustgrow::campaign::roles
