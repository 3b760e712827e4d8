// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/campaign/comm.hpp"

#include "dustgrow/config.hpp"
#include "dustgrow/core/error.hpp"

#include <cstdlib>

#if DUSTGROW_HAVE_MPI
#include <mpi.h>
#endif

namespace dustgrow::campaign {

namespace {

class SingleProcess final : public Comm {
public:
    int rank() const override { return 0; }
    int size() const override { return 1; }
    void send(int, int, const std::string&) override {
        throw Error("internal error: a message in a single-process campaign");
    }
    std::optional<Message> poll() override { return std::nullopt; }
    std::optional<Message> poll(int, int) override { return std::nullopt; }
    std::string broadcast(const std::string& bytes) override { return bytes; }
    std::vector<std::string> gather(const std::string& bytes) override { return {bytes}; }
};

#if DUSTGROW_HAVE_MPI
class Mpi final : public Comm {
public:
    Mpi() {
        int initialised = 0;
        MPI_Initialized(&initialised);
        if (initialised == 0) {
            int provided = 0;
            MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
            std::atexit([] {
                int finalised = 0;
                MPI_Finalized(&finalised);
                if (finalised == 0) {
                    MPI_Finalize();
                }
            });
        }
        MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
        MPI_Comm_size(MPI_COMM_WORLD, &size_);
    }
    int rank() const override { return rank_; }
    int size() const override { return size_; }
    void send(int destination, int tag, const std::string& bytes) override {
        MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, destination, tag,
                 MPI_COMM_WORLD);
    }
    std::optional<Message> poll() override { return receive(MPI_ANY_SOURCE, MPI_ANY_TAG); }
    std::optional<Message> poll(int source, int tag) override { return receive(source, tag); }
    std::string broadcast(const std::string& bytes) override {
        unsigned long long size = bytes.size();
        MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
        std::string out = rank_ == 0 ? bytes : std::string(size, '\0');
        MPI_Bcast(out.data(), static_cast<int>(size), MPI_BYTE, 0, MPI_COMM_WORLD);
        return out;
    }
    std::vector<std::string> gather(const std::string& bytes) override {
        const int size = static_cast<int>(bytes.size());
        std::vector<int> sizes(rank_ == 0 ? static_cast<std::size_t>(size_) : 0);
        MPI_Gather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
        std::vector<int> at(sizes.size(), 0);
        std::string all;
        if (rank_ == 0) {
            int total = 0;
            for (std::size_t r = 0; r < sizes.size(); ++r) {
                at[r] = total;
                total += sizes[r];
            }
            all.resize(static_cast<std::size_t>(total));
        }
        MPI_Gatherv(bytes.data(), size, MPI_BYTE, all.data(), sizes.data(), at.data(), MPI_BYTE, 0,
                    MPI_COMM_WORLD);
        std::vector<std::string> out;
        for (std::size_t r = 0; r < sizes.size(); ++r) {
            out.push_back(
                all.substr(static_cast<std::size_t>(at[r]), static_cast<std::size_t>(sizes[r])));
        }
        return out;
    }

private:
    std::optional<Message> receive(int source, int tag) {
        int flag = 0;
        MPI_Status status;
        MPI_Iprobe(source, tag, MPI_COMM_WORLD, &flag, &status);
        if (flag == 0) {
            return std::nullopt;
        }
        int count = 0;
        MPI_Get_count(&status, MPI_BYTE, &count);
        Message m;
        m.source = status.MPI_SOURCE;
        m.tag = status.MPI_TAG;
        m.bytes.resize(static_cast<std::size_t>(count));
        MPI_Recv(m.bytes.data(), count, MPI_BYTE, m.source, m.tag, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
        return m;
    }
    int rank_ = 0;
    int size_ = 1;
};
#endif

} // namespace

std::unique_ptr<Comm> single_process_comm() {
    return std::make_unique<SingleProcess>();
}

bool launched_by_mpi() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
        if (std::getenv(name) != nullptr) {
            return true;
        }
    }
    return false;
}

std::unique_ptr<Comm> mpi_comm() {
#if DUSTGROW_HAVE_MPI
    return std::make_unique<Mpi>();
#else
    return nullptr;
#endif
}

void abort_all(int code) {
#if DUSTGROW_HAVE_MPI
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (initialised != 0) {
        MPI_Abort(MPI_COMM_WORLD, code);
    }
#endif
    std::exit(code);
}

} // namespace dustgrow::campaign
