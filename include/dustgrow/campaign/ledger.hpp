// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The campaign's commit record (campaign.md §4): an append-only file of
/// checksummed records, each fsync'd before the master goes on. Whatever the
/// archive shows is derived from it, so the archive can always be rebuilt.
///
/// File: the 8 bytes "DGLEDG02" ("DGLEDG01": the first wave's, read only), then records
///   u32 payload size | u8 type | payload | u64 stable_hash64(type, payload).
/// Only the last record can be torn (appends are sequential); a torn tail is
/// cut off on open. A bad record with more data after it is corruption, not
/// a torn write: it is reported and the file is left alone.

#include "dustgrow/campaign/task.hpp"
#include "dustgrow/core/error.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace dustgrow::campaign {

enum class LedgerRecord : std::uint8_t {
    open = 1,     ///< once, first: the campaign's physics text and name
    run = 2,      ///< each run: manifest text and source, ranks
    started = 3,  ///< a task handed to a worker
    stopped = 4,  ///< a task stopped on request (its checkpoint kept; no retry used)
    finished = 5, ///< a task's result (complete or failed)
    progress = 6, ///< a checkpoint of a task was written (its collisions done)
};

/// What a ledger says.
struct LedgerState {
    std::string physics_text;
    std::string campaign_name;
    std::string last_manifest_text;
    std::string last_manifest_source;
    std::uint64_t runs = 0;
    std::uint64_t records = 0;
    std::uint64_t finished_records = 0; ///< results recorded (a task twice would be a bug)
    std::uint64_t repaired_bytes = 0;   ///< torn tail cut off on open
    /// 2 (current), or 1: the first wave's, read but never extended.
    int format = 2;
    /// Results by task id (failed ones included).
    std::map<std::uint64_t, TaskRecord> results;
    /// Attempts that ended uncleanly (the job died while they ran: a later run
    /// record, or a second start, with no result or stop between) without
    /// checkpoint progress: stalls. A master cannot see its workers die (under
    /// mpirun a dead rank ends every rank), so a stall says only that the job
    /// died while the task ran; each costs the task one retry, so that a task
    /// that kills the job every time is failed after `retries` of them.
    std::map<std::uint64_t, std::uint32_t> stalls;
    /// Attempts that ended uncleanly after checkpoint progress: lost work
    /// since the checkpoint, but no retry used.
    std::map<std::uint64_t, std::uint32_t> interruptions;
    /// Times a task was started (any outcome).
    std::map<std::uint64_t, std::uint32_t> starts;
};

class Ledger {
public:
    /// Opens an existing ledger (replaying it, cutting a torn tail) or, when
    /// `path` does not exist or holds no complete open record, creates one
    /// with the open record. Appends only (O_APPEND) and holds an exclusive
    /// flock while open (a second writer on the same machine is refused;
    /// the campaign's lock file covers other machines). Throws Error naming
    /// the file for foreign or corrupt content or a second writer.
    static Ledger open(const std::string& path, const std::string& physics_text,
                       const std::string& campaign_name);
    /// Reads a ledger without changing it (a torn tail is ignored).
    static LedgerState read(const std::string& path);

    Ledger(Ledger&& other) noexcept;
    Ledger& operator=(Ledger&&) = delete;
    Ledger(const Ledger&) = delete;
    ~Ledger();

    const LedgerState& state() const { return state_; }
    const std::string& path() const { return path_; }

    void record_run(const std::string& manifest_text, const std::string& manifest_source,
                    int ranks);
    void record_started(std::uint64_t task_id, int rank);
    void record_stopped(std::uint64_t task_id);
    void record_progress(std::uint64_t task_id, std::uint32_t collisions_done);
    /// Durable when this returns.
    void record_finished(const TaskRecord& record);

private:
    Ledger(std::string path, int fd, LedgerState state);
    void append(LedgerRecord type, const std::string& payload);

    std::string path_;
    int fd_ = -1;
    LedgerState state_;
};

} // namespace dustgrow::campaign
