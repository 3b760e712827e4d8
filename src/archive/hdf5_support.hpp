// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// Thin RAII layer over the HDF5 C API (private to the archive layer): handles
// that close themselves, and typed reads and writes that throw ArchiveError
// with the file and object named.

#include "dustgrow/archive/aggregate_file.hpp"

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace dustgrow::hdf5 {

/// Silences HDF5's own error printing (we report errors ourselves).
void quiet();

class Handle {
public:
    using Closer = herr_t (*)(hid_t);
    Handle() = default;
    Handle(hid_t id, Closer closer)
        : id_(id)
        , closer_(closer) {}
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    Handle(Handle&& other) noexcept
        : id_(std::exchange(other.id_, H5I_INVALID_HID))
        , closer_(other.closer_) {}
    Handle& operator=(Handle&& other) noexcept {
        if (this != &other) {
            reset();
            id_ = std::exchange(other.id_, H5I_INVALID_HID);
            closer_ = other.closer_;
        }
        return *this;
    }
    ~Handle() { reset(); }
    hid_t get() const noexcept { return id_; }
    bool valid() const noexcept { return id_ >= 0; }
    void reset() noexcept {
        if (id_ >= 0 && closer_ != nullptr) {
            closer_(id_);
        }
        id_ = H5I_INVALID_HID;
    }
    /// Closes now, reporting failure (a file's data is written at close).
    void close(const std::string& what);

private:
    hid_t id_ = H5I_INVALID_HID;
    Closer closer_ = nullptr;
};

/// A file and the path it was opened with (for messages).
struct File {
    Handle handle;
    std::string path;
};

File create_file(const std::string& path);
File open_file_read_only(const std::string& path);

/// A file that lives in memory only (HDF5's core driver, no backing store).
File create_memory_file(const std::string& name);
/// The bytes of a memory file as a file on disk would hold them.
std::string file_image(const File& file);
/// Opens an image made by file_image (read only).
File open_memory_file(const std::string& image, const std::string& name);
/// Opens for adding objects.
File open_file_read_write(const std::string& path);

// Strings as a 1-D dataset of fixed-length strings.
void write_strings(const File& file, const std::string& name, const std::vector<std::string>& data,
                   const std::string& description);
std::vector<std::string> read_strings(const File& file, const std::string& name);

Handle create_group(const File& file, const std::string& name);
bool exists(const File& file, const std::string& name);

// Datasets: `dims` gives the shape; data is row major.
void write_doubles(const File& file, const std::string& name, const std::vector<double>& data,
                   std::vector<hsize_t> dims, const std::string& units,
                   const std::string& description);
void write_u32(const File& file, const std::string& name, const std::vector<std::uint32_t>& data,
               std::vector<hsize_t> dims, const std::string& description);
void write_u64(const File& file, const std::string& name, const std::vector<std::uint64_t>& data,
               const std::string& description);
void write_u8(const File& file, const std::string& name, const std::vector<std::uint8_t>& data,
              const std::string& description);

/// Reads a whole dataset; `dims` receives its shape.
std::vector<double> read_doubles(const File& file, const std::string& name,
                                 std::vector<hsize_t>* dims = nullptr);
std::vector<std::uint32_t> read_u32(const File& file, const std::string& name,
                                    std::vector<hsize_t>* dims = nullptr);
std::vector<std::uint64_t> read_u64(const File& file, const std::string& name);
std::vector<std::uint8_t> read_u8(const File& file, const std::string& name);

// Attributes on the object `object` ("/" for the file).
void set_attribute(const File& file, const std::string& object, const std::string& name,
                   double value);
void set_attribute(const File& file, const std::string& object, const std::string& name,
                   std::uint64_t value);
void set_attribute(const File& file, const std::string& object, const std::string& name,
                   std::int64_t value);
void set_attribute(const File& file, const std::string& object, const std::string& name,
                   const std::string& value);
bool has_attribute(const File& file, const std::string& object, const std::string& name);
double get_double(const File& file, const std::string& object, const std::string& name);
std::uint64_t get_u64(const File& file, const std::string& object, const std::string& name);
std::int64_t get_i64(const File& file, const std::string& object, const std::string& name);
std::string get_string(const File& file, const std::string& object, const std::string& name);

} // namespace dustgrow::hdf5
