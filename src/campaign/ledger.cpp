// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/campaign/ledger.hpp"

#include "dustgrow/campaign/serialize.hpp"
#include "dustgrow/core/hash.hpp"
#include "dustgrow/core/time.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <iterator>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utility>

namespace dustgrow::campaign {

namespace {

/// Format 2 (model revision 2) records every step of a task; format 1 is the
/// first wave's, which is read (for status and the refusal that names its
/// physics) but never extended.
constexpr char magic[] = "DGLEDG02";
constexpr char first_wave_magic[] = "DGLEDG01";
constexpr std::size_t magic_size = 8;
constexpr std::size_t record_overhead = 4 + 1 + 8;

std::uint64_t checksum(std::uint8_t type, std::string_view payload) {
    std::string text(1, static_cast<char>(type));
    text.append(payload);
    return stable_hash64(text);
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
    throw Error(path + ": " + what);
}

/// Per task while replaying: an attempt in flight, and whether it made
/// checkpoint progress.
struct Flight {
    bool flying = false;
    bool progressed = false;
};

void end_unclean(LedgerState& state, std::uint64_t id, Flight& f) {
    if (f.flying) {
        ++(f.progressed ? state.interruptions[id] : state.stalls[id]);
    }
    f = {};
}

void apply(LedgerState& state, LedgerRecord type, const std::string& payload,
           std::map<std::uint64_t, Flight>& in_flight, RecordFormat format) {
    ByteReader in(payload);
    switch (type) {
    case LedgerRecord::open:
        state.physics_text = in.str();
        state.campaign_name = in.str();
        break;
    case LedgerRecord::run:
        state.last_manifest_text = in.str();
        state.last_manifest_source = in.str();
        ++state.runs;
        // A new run: whatever was in flight in the previous one ended uncleanly.
        for (auto& [id, flight] : in_flight) {
            end_unclean(state, id, flight);
        }
        break;
    case LedgerRecord::started: {
        const std::uint64_t id = in.u64();
        end_unclean(state, id, in_flight[id]);
        in_flight[id].flying = true;
        ++state.starts[id];
        break;
    }
    case LedgerRecord::stopped:
        in_flight[in.u64()] = {};
        break;
    case LedgerRecord::progress:
        in_flight[in.u64()].progressed = true;
        break;
    case LedgerRecord::finished: {
        TaskRecord record = decode_task_record(in, format);
        const std::uint64_t id = record.result.task_id;
        in_flight[id] = {};
        state.results[id] = std::move(record);
        ++state.finished_records;
        break;
    }
    default:
        throw Error("unknown record type " + std::to_string(static_cast<int>(type)));
    }
}

/// Parses `bytes`; returns the length of the good prefix. Throws for
/// corruption that is not a torn tail.
std::size_t replay(const std::string& path, const std::string& bytes, LedgerState& state) {
    const bool first_wave =
        bytes.size() >= magic_size && bytes.compare(0, magic_size, first_wave_magic) == 0;
    if (!first_wave && (bytes.size() < magic_size || bytes.compare(0, magic_size, magic) != 0)) {
        if (bytes.size() < magic_size && std::string(magic).compare(0, bytes.size(), bytes) == 0) {
            return 0; // torn while being created
        }
        fail(path, "not a dustgrow campaign ledger (no DGLEDG02 or DGLEDG01 header)");
    }
    state.format = first_wave ? 1 : 2;
    const RecordFormat format = first_wave ? RecordFormat::first_wave : RecordFormat::current;
    std::map<std::uint64_t, Flight> in_flight;
    std::size_t offset = magic_size;
    while (offset < bytes.size()) {
        if (bytes.size() - offset < record_overhead) {
            return offset; // torn tail
        }
        std::uint32_t size;
        std::memcpy(&size, bytes.data() + offset, 4);
        const auto type = static_cast<std::uint8_t>(bytes[offset + 4]);
        const std::size_t end = offset + record_overhead + size;
        if (end > bytes.size()) {
            return offset; // torn tail
        }
        const std::string payload = bytes.substr(offset + 5, size);
        std::uint64_t stored;
        std::memcpy(&stored, bytes.data() + offset + 5 + size, 8);
        if (stored != checksum(type, payload)) {
            if (end == bytes.size()) {
                return offset; // the last record, torn
            }
            fail(path, "corrupt record at byte " + std::to_string(offset) +
                           " (checksum mismatch with more records after it); not repaired, "
                           "the file is left as it is");
        }
        try {
            apply(state, static_cast<LedgerRecord>(type), payload, in_flight, format);
        } catch (const Error& e) {
            fail(path, "record at byte " + std::to_string(offset) + ": " + e.what());
        }
        ++state.records;
        offset = end;
    }
    for (auto& [id, flight] : in_flight) {
        end_unclean(state, id, flight);
    }
    return offset;
}

std::string record_bytes(LedgerRecord type, const std::string& payload) {
    const auto code = static_cast<std::uint8_t>(type);
    const auto size = static_cast<std::uint32_t>(payload.size());
    std::string record(reinterpret_cast<const char*>(&size), 4);
    record.push_back(static_cast<char>(code));
    record.append(payload);
    const std::uint64_t sum = checksum(code, payload);
    record.append(reinterpret_cast<const char*>(&sum), 8);
    return record;
}

std::string read_all(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        fail(path, std::string("cannot read the ledger: ") + std::strerror(errno));
    }
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_all(int fd, const std::string& path, const std::string& data) {
    std::size_t done = 0;
    while (done < data.size()) {
        const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            fail(path, std::string("cannot append to the ledger: ") + std::strerror(errno));
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fdatasync(fd) != 0) {
        fail(path, std::string("fdatasync failed: ") + std::strerror(errno));
    }
}

} // namespace

LedgerState Ledger::read(const std::string& path) {
    LedgerState state;
    const std::string bytes = read_all(path);
    replay(path, bytes, state);
    return state;
}

Ledger Ledger::open(const std::string& path, const std::string& physics_text,
                    const std::string& campaign_name) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) {
        fail(path, std::string("cannot open the ledger for writing: ") + std::strerror(errno));
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        ::close(fd);
        fail(path, "the ledger is in use by another dustgrow process on this machine");
    }
    LedgerState state;
    const std::string bytes = read_all(path);
    std::size_t good = replay(path, bytes, state);
    if (state.format == 1) {
        ::close(fd);
        fail(path, "written by the first wave's dustgrow (ledger format 1, " +
                       std::string(describe_model_revision(1)) +
                       "); it is read but never extended: give another --archive");
    }
    if (good > 0 && state.physics_text.empty() && state.campaign_name.empty() &&
        state.records <= 1) {
        good = 0; // torn while being created: no complete open record yet
        state = {};
    }
    if (good != bytes.size()) {
        if (::ftruncate(fd, static_cast<off_t>(good)) != 0 || ::fsync(fd) != 0) {
            ::close(fd);
            fail(path, std::string("cannot cut the torn tail: ") + std::strerror(errno));
        }
        state.repaired_bytes = bytes.size() - good;
    }
    Ledger ledger(path, fd, std::move(state));
    if (good == 0) {
        // Header and open record in one write, then the directory entry.
        ByteWriter out;
        out.str(physics_text);
        out.str(campaign_name);
        out.f64(unix_now());
        write_all(fd, path,
                  std::string(magic, magic_size) + record_bytes(LedgerRecord::open, out.bytes()));
        ++ledger.state_.records;
        ledger.state_.physics_text = physics_text;
        ledger.state_.campaign_name = campaign_name;
        const std::string::size_type slash = path.rfind('/');
        const std::string directory = slash == std::string::npos ? "." : path.substr(0, slash);
        const int dir = ::open(directory.empty() ? "/" : directory.c_str(), O_RDONLY | O_DIRECTORY);
        if (dir >= 0) {
            ::fsync(dir);
            ::close(dir);
        }
    }
    return ledger;
}

Ledger::Ledger(std::string path, int fd, LedgerState state)
    : path_(std::move(path))
    , fd_(fd)
    , state_(std::move(state)) {}

Ledger::Ledger(Ledger&& other) noexcept
    : path_(std::move(other.path_))
    , fd_(std::exchange(other.fd_, -1))
    , state_(std::move(other.state_)) {}

Ledger::~Ledger() {
    if (fd_ >= 0) {
        ::close(fd_);
    }
}

void Ledger::append(LedgerRecord type, const std::string& payload) {
    write_all(fd_, path_, record_bytes(type, payload));
    ++state_.records;
}

void Ledger::record_run(const std::string& manifest_text, const std::string& manifest_source,
                        int ranks) {
    ByteWriter out;
    out.str(manifest_text);
    out.str(manifest_source);
    out.u32(static_cast<std::uint32_t>(ranks));
    out.f64(unix_now());
    append(LedgerRecord::run, out.bytes());
    state_.last_manifest_text = manifest_text;
    state_.last_manifest_source = manifest_source;
    ++state_.runs;
}

void Ledger::record_started(std::uint64_t task_id, int rank) {
    ByteWriter out;
    out.u64(task_id);
    out.u32(static_cast<std::uint32_t>(rank));
    out.f64(unix_now());
    append(LedgerRecord::started, out.bytes());
    ++state_.starts[task_id];
}

void Ledger::record_stopped(std::uint64_t task_id) {
    ByteWriter out;
    out.u64(task_id);
    out.f64(unix_now());
    append(LedgerRecord::stopped, out.bytes());
}

void Ledger::record_progress(std::uint64_t task_id, std::uint32_t collisions_done) {
    ByteWriter out;
    out.u64(task_id);
    out.u32(collisions_done);
    out.f64(unix_now());
    append(LedgerRecord::progress, out.bytes());
}

void Ledger::record_finished(const TaskRecord& record) {
    ByteWriter out;
    encode(out, record);
    append(LedgerRecord::finished, out.bytes());
    state_.results[record.result.task_id] = record;
    ++state_.finished_records;
}

} // namespace dustgrow::campaign
