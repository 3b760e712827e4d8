// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// A small binary encoding for ledger records and MPI messages: fixed-width
/// little-endian integers, IEEE-754 doubles by their bit pattern (so values
/// travel exactly), length-prefixed strings and vectors. Readers throw
/// Error on truncated input.

#include "dustgrow/campaign/reducer.hpp"
#include "dustgrow/campaign/task.hpp"
#include "dustgrow/core/error.hpp"

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace dustgrow::campaign {

static_assert(std::endian::native == std::endian::little,
              "the ledger and message encoding assume a little-endian machine");

class ByteWriter {
public:
    void u8(std::uint8_t v) { raw(&v, 1); }
    void u32(std::uint32_t v) { raw(&v, 4); }
    void u64(std::uint64_t v) { raw(&v, 8); }
    void f64(double v) { raw(&v, 8); }
    void boolean(bool v) { u8(v ? 1 : 0); }
    void str(std::string_view v) {
        u64(v.size());
        raw(v.data(), v.size());
    }
    void doubles(const std::vector<double>& v) {
        u64(v.size());
        raw(v.data(), v.size() * sizeof(double));
    }
    void optional_f64(const std::optional<double>& v) {
        boolean(v.has_value());
        f64(v.value_or(0.0));
    }
    const std::string& bytes() const { return bytes_; }
    std::string take() { return std::move(bytes_); }

private:
    void raw(const void* data, std::size_t size) {
        bytes_.append(static_cast<const char*>(data), size);
    }
    std::string bytes_;
};

class ByteReader {
public:
    explicit ByteReader(std::string_view bytes)
        : bytes_(bytes) {}
    std::uint8_t u8() { return fixed<std::uint8_t>(); }
    std::uint32_t u32() { return fixed<std::uint32_t>(); }
    std::uint64_t u64() { return fixed<std::uint64_t>(); }
    double f64() { return fixed<double>(); }
    bool boolean() { return u8() != 0; }
    std::string str() {
        const std::uint64_t size = u64();
        need(size);
        std::string out(bytes_.substr(position_, size));
        position_ += size;
        return out;
    }
    std::vector<double> doubles() {
        const std::uint64_t size = u64();
        if (size > (bytes_.size() - position_) / sizeof(double)) {
            throw Error("truncated record (a vector of " + std::to_string(size) + " values)");
        }
        std::vector<double> out(size);
        std::memcpy(out.data(), bytes_.data() + position_, size * sizeof(double));
        position_ += size * sizeof(double);
        return out;
    }
    std::optional<double> optional_f64() {
        const bool present = boolean();
        const double v = f64();
        return present ? std::optional<double>(v) : std::nullopt;
    }
    bool at_end() const { return position_ == bytes_.size(); }

private:
    template <typename T>
    T fixed() {
        need(sizeof(T));
        T v;
        std::memcpy(&v, bytes_.data() + position_, sizeof(T));
        position_ += sizeof(T);
        return v;
    }
    void need(std::uint64_t size) const {
        if (size > bytes_.size() - position_) {
            throw Error("truncated record");
        }
    }
    std::string_view bytes_;
    std::size_t position_ = 0;
};

/// Layouts of a task result: the first wave's (ledger format 1, without the
/// retried and discarded steps) and the current one, which encode() writes.
enum class RecordFormat { first_wave, current };

void encode(ByteWriter& out, const TaskResult& result);
TaskResult decode_task_result(ByteReader& in, RecordFormat format = RecordFormat::current);
void encode(ByteWriter& out, const TaskRecord& record);
TaskRecord decode_task_record(ByteReader& in, RecordFormat format = RecordFormat::current);
void encode(ByteWriter& out, const TaskMetrics& metrics);
TaskMetrics decode_task_metrics(ByteReader& in);
void encode(ByteWriter& out, const Summary& summary);
Summary decode_summary(ByteReader& in);

/// The reducer's input from a result (defined metrics as values, the others
/// as undefined).
TaskMetrics task_metrics(const TaskResult& result, const GroupKey& group);

} // namespace dustgrow::campaign
