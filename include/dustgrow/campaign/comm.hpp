// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// The message layer between campaign ranks (campaign.md §3). One
/// implementation uses MPI; with one process there are no messages at all.

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace dustgrow::campaign {

struct Message {
    int source = 0;
    int tag = 0;
    std::string bytes;
};

class Comm {
public:
    virtual ~Comm() = default;
    virtual int rank() const = 0;
    virtual int size() const = 0;
    virtual void send(int destination, int tag, const std::string& bytes) = 0;
    /// The next message that has arrived, if any (does not wait).
    virtual std::optional<Message> poll() = 0;
    /// The next message with this tag from `source`, if it has arrived.
    virtual std::optional<Message> poll(int source, int tag) = 0;
    /// Rank 0's bytes, on every rank.
    virtual std::string broadcast(const std::string& bytes) = 0;
    /// Every rank's bytes, by rank, on rank 0 (empty elsewhere). Collective.
    virtual std::vector<std::string> gather(const std::string& bytes) = 0;
};

/// A single process: rank 0 of 1.
std::unique_ptr<Comm> single_process_comm();

/// Whether this process was started by an MPI launcher (mpirun, srun with
/// PMI): then mpi_comm() must be used.
bool launched_by_mpi();
/// MPI_Init_thread on first use, MPI_Finalize at exit; nullptr when dustgrow
/// was built without MPI.
std::unique_ptr<Comm> mpi_comm();
/// Ends MPI with an error code on every rank (after an exception on one).
void abort_all(int code);

} // namespace dustgrow::campaign
