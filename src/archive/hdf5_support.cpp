// SPDX-License-Identifier: GPL-3.0-or-later
#include "hdf5_support.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <mutex>

namespace dustgrow::hdf5 {

namespace {

/// ": <strerror>" when the last system call failed for a reason a user can act
/// on (a full disk or quota, an I/O error, a read-only file system), else "":
/// HDF5's own messages do not say why a write failed.
std::string system_reason() {
    const int code = errno;
    switch (code) {
    case ENOSPC:
    case EDQUOT:
    case EIO:
    case EFBIG:
    case EROFS:
    case EACCES:
        return std::string(": ") + std::strerror(code);
    default:
        return {};
    }
}

[[noreturn]] void fail(const File& file, const std::string& what) {
    throw ArchiveError(file.path + ": " + what + system_reason());
}

Handle check(hid_t id, Handle::Closer closer, const File& file, const std::string& what) {
    if (id < 0) {
        fail(file, what);
    }
    return Handle(id, closer);
}

Handle file_access() {
    Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    // File locking is not relied on (it fails on some NFS and Lustre mounts):
    // dustgrow's own protocol (atomic replacement, one writer) keeps files safe.
    H5Pset_file_locking(access.get(), false, true);
    return access;
}

Handle dataspace(const File& file, const std::vector<hsize_t>& dims) {
    return check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                 file, "cannot make a dataspace");
}

void write_dataset(const File& file, const std::string& name, hid_t file_type, hid_t memory_type,
                   const void* data, const std::vector<hsize_t>& dims) {
    const Handle space = dataspace(file, dims);
    const Handle set = check(H5Dcreate2(file.handle.get(), name.c_str(), file_type, space.get(),
                                        H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             H5Dclose, file, "cannot create dataset " + name);
    hsize_t count = 1;
    for (const hsize_t d : dims) {
        count *= d;
    }
    errno = 0;
    if (count > 0 && H5Dwrite(set.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
        fail(file, "cannot write dataset " + name);
    }
}

template <class T>
std::vector<T> read_dataset(const File& file, const std::string& name, hid_t memory_type,
                            std::vector<hsize_t>* dims_out) {
    const Handle set = check(H5Dopen2(file.handle.get(), name.c_str(), H5P_DEFAULT), H5Dclose, file,
                             "missing dataset " + name);
    const Handle space =
        check(H5Dget_space(set.get()), H5Sclose, file, "unreadable shape of " + name);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0 || rank > 8) {
        fail(file, "unreadable shape of " + name);
    }
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    if (H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) {
        fail(file, "unreadable shape of " + name);
    }
    hsize_t count = 1;
    for (const hsize_t d : dims) {
        count *= d;
    }
    std::vector<T> data(count);
    if (count > 0 &&
        H5Dread(set.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0) {
        fail(file, "cannot read dataset " + name + " (corrupt, or not of the expected type)");
    }
    if (dims_out != nullptr) {
        *dims_out = dims;
    }
    return data;
}

Handle open_object(const File& file, const std::string& object) {
    return check(H5Oopen(file.handle.get(), object.c_str(), H5P_DEFAULT), H5Oclose, file,
                 "missing object " + object);
}

void write_attribute(const File& file, const std::string& object, const std::string& name,
                     hid_t file_type, hid_t memory_type, const void* value) {
    const Handle target = open_object(file, object);
    const htri_t present = H5Aexists(target.get(), name.c_str());
    if (present < 0 || (present > 0 && H5Adelete(target.get(), name.c_str()) < 0)) {
        fail(file, "cannot replace attribute " + object + "@" + name);
    }
    const Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    const Handle attribute = check(
        H5Acreate2(target.get(), name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose, file, "cannot create attribute " + object + "@" + name);
    if (H5Awrite(attribute.get(), memory_type, value) < 0) {
        fail(file, "cannot write attribute " + object + "@" + name);
    }
}

Handle open_attribute(const File& file, const std::string& object, const std::string& name) {
    const Handle target = open_object(file, object);
    return check(H5Aopen(target.get(), name.c_str(), H5P_DEFAULT), H5Aclose, file,
                 "missing attribute " + object + "@" + name);
}

template <class T>
T read_attribute(const File& file, const std::string& object, const std::string& name,
                 hid_t memory_type) {
    const Handle attribute = open_attribute(file, object, name);
    T value{};
    if (H5Aread(attribute.get(), memory_type, &value) < 0) {
        fail(file, "cannot read attribute " + object + "@" + name + " as a number");
    }
    return value;
}

void describe(const File& file, const std::string& name, const std::string& units,
              const std::string& description) {
    if (!units.empty()) {
        set_attribute(file, name, "units", units);
    }
    set_attribute(file, name, "description", description);
}

} // namespace

void quiet() {
    static std::once_flag once;
    std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

void Handle::close(const std::string& what) {
    if (id_ >= 0 && closer_ != nullptr) {
        errno = 0;
        const herr_t status = closer_(id_);
        id_ = H5I_INVALID_HID;
        if (status < 0) {
            throw ArchiveError(what + system_reason());
        }
    }
}

File create_file(const std::string& path) {
    quiet();
    File file;
    file.path = path;
    const Handle access = file_access();
    file.handle = check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()), H5Fclose,
                        file, "cannot create the file (is the directory writable?)");
    return file;
}

File open_file_read_only(const std::string& path) {
    quiet();
    File file;
    file.path = path;
    const Handle access = file_access();
    file.handle = check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, access.get()), H5Fclose, file,
                        "cannot open as HDF5 (missing, unreadable or corrupt)");
    return file;
}

File create_memory_file(const std::string& name) {
    quiet();
    File file;
    file.path = name;
    const Handle access = file_access();
    H5Pset_fapl_core(access.get(), 1 << 16, false);
    file.handle = check(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()), H5Fclose,
                        file, "cannot create a file in memory");
    return file;
}

std::string file_image(const File& file) {
    if (H5Fflush(file.handle.get(), H5F_SCOPE_GLOBAL) < 0) {
        fail(file, "cannot flush the file image");
    }
    const ssize_t size = H5Fget_file_image(file.handle.get(), nullptr, 0);
    if (size < 0) {
        fail(file, "cannot get the file image size");
    }
    std::string image(static_cast<std::size_t>(size), '\0');
    if (H5Fget_file_image(file.handle.get(), image.data(), image.size()) != size) {
        fail(file, "cannot copy the file image");
    }
    return image;
}

File open_memory_file(const std::string& image, const std::string& name) {
    quiet();
    File file;
    file.path = name;
    const Handle access = file_access();
    H5Pset_fapl_core(access.get(), 1 << 16, false);
    // HDF5 copies the buffer (no H5LT_FILE_IMAGE_DONT_COPY semantics here).
    if (H5Pset_file_image(access.get(), const_cast<char*>(image.data()), image.size()) < 0) {
        fail(file, "cannot use the file image");
    }
    file.handle = check(H5Fopen(name.c_str(), H5F_ACC_RDONLY, access.get()), H5Fclose, file,
                        "not a readable HDF5 file image (truncated or corrupt)");
    return file;
}

File open_file_read_write(const std::string& path) {
    quiet();
    File file;
    file.path = path;
    const Handle access = file_access();
    file.handle = check(H5Fopen(path.c_str(), H5F_ACC_RDWR, access.get()), H5Fclose, file,
                        "cannot open as HDF5 for writing");
    return file;
}

void write_strings(const File& file, const std::string& name, const std::vector<std::string>& data,
                   const std::string& description) {
    std::size_t width = 1;
    for (const std::string& text : data) {
        width = std::max(width, text.size() + 1);
    }
    std::string packed(width * data.size(), '\0');
    for (std::size_t i = 0; i < data.size(); ++i) {
        packed.replace(i * width, data[i].size(), data[i]);
    }
    const Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), width);
    H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    write_dataset(file, name, type.get(), type.get(), packed.data(), {data.size()});
    describe(file, name, "", description);
}

std::vector<std::string> read_strings(const File& file, const std::string& name) {
    const Handle set = check(H5Dopen2(file.handle.get(), name.c_str(), H5P_DEFAULT), H5Dclose, file,
                             "missing dataset " + name);
    const Handle type(H5Dget_type(set.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0) {
        fail(file, name + " is not a dataset of fixed-length strings");
    }
    const Handle space(H5Dget_space(set.get()), H5Sclose);
    const hssize_t count = H5Sget_simple_extent_npoints(space.get());
    const std::size_t width = H5Tget_size(type.get());
    std::string packed(width * static_cast<std::size_t>(std::max<hssize_t>(count, 0)), '\0');
    if (count > 0 &&
        H5Dread(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, packed.data()) < 0) {
        fail(file, "cannot read " + name);
    }
    std::vector<std::string> out;
    for (hssize_t i = 0; i < count; ++i) {
        std::string text = packed.substr(static_cast<std::size_t>(i) * width, width);
        text.resize(std::min(text.find('\0'), text.size()));
        out.push_back(std::move(text));
    }
    return out;
}

Handle create_group(const File& file, const std::string& name) {
    return check(H5Gcreate2(file.handle.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Gclose, file, "cannot create group " + name);
}

bool exists(const File& file, const std::string& name) {
    // Check each component so that a missing parent is not an error.
    std::size_t position = 0;
    while ((position = name.find('/', position + 1)) != std::string::npos) {
        if (H5Lexists(file.handle.get(), name.substr(0, position).c_str(), H5P_DEFAULT) <= 0) {
            return false;
        }
    }
    return H5Lexists(file.handle.get(), name.c_str(), H5P_DEFAULT) > 0;
}

void write_doubles(const File& file, const std::string& name, const std::vector<double>& data,
                   std::vector<hsize_t> dims, const std::string& units,
                   const std::string& description) {
    write_dataset(file, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, data.data(), dims);
    describe(file, name, units, description);
}

void write_u32(const File& file, const std::string& name, const std::vector<std::uint32_t>& data,
               std::vector<hsize_t> dims, const std::string& description) {
    write_dataset(file, name, H5T_STD_U32LE, H5T_NATIVE_UINT32, data.data(), dims);
    describe(file, name, "", description);
}

void write_u64(const File& file, const std::string& name, const std::vector<std::uint64_t>& data,
               const std::string& description) {
    write_dataset(file, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, data.data(), {data.size()});
    describe(file, name, "", description);
}

void write_u8(const File& file, const std::string& name, const std::vector<std::uint8_t>& data,
              const std::string& description) {
    write_dataset(file, name, H5T_STD_U8LE, H5T_NATIVE_UINT8, data.data(), {data.size()});
    describe(file, name, "", description);
}

std::vector<double> read_doubles(const File& file, const std::string& name,
                                 std::vector<hsize_t>* dims) {
    return read_dataset<double>(file, name, H5T_NATIVE_DOUBLE, dims);
}

std::vector<std::uint32_t> read_u32(const File& file, const std::string& name,
                                    std::vector<hsize_t>* dims) {
    return read_dataset<std::uint32_t>(file, name, H5T_NATIVE_UINT32, dims);
}

std::vector<std::uint64_t> read_u64(const File& file, const std::string& name) {
    return read_dataset<std::uint64_t>(file, name, H5T_NATIVE_UINT64, nullptr);
}

std::vector<std::uint8_t> read_u8(const File& file, const std::string& name) {
    return read_dataset<std::uint8_t>(file, name, H5T_NATIVE_UINT8, nullptr);
}

void set_attribute(const File& file, const std::string& object, const std::string& name,
                   double value) {
    write_attribute(file, object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void set_attribute(const File& file, const std::string& object, const std::string& name,
                   std::uint64_t value) {
    write_attribute(file, object, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &value);
}

void set_attribute(const File& file, const std::string& object, const std::string& name,
                   std::int64_t value) {
    write_attribute(file, object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

void set_attribute(const File& file, const std::string& object, const std::string& name,
                   const std::string& value) {
    // A fixed-length, null-terminated UTF-8 string: read as str by h5py.
    const Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), value.size() + 1);
    H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    write_attribute(file, object, name, type.get(), type.get(), value.c_str());
}

bool has_attribute(const File& file, const std::string& object, const std::string& name) {
    if (object != "/" && !exists(file, object)) {
        return false;
    }
    const Handle target = open_object(file, object);
    return H5Aexists(target.get(), name.c_str()) > 0;
}

double get_double(const File& file, const std::string& object, const std::string& name) {
    return read_attribute<double>(file, object, name, H5T_NATIVE_DOUBLE);
}

std::uint64_t get_u64(const File& file, const std::string& object, const std::string& name) {
    return read_attribute<std::uint64_t>(file, object, name, H5T_NATIVE_UINT64);
}

std::int64_t get_i64(const File& file, const std::string& object, const std::string& name) {
    return read_attribute<std::int64_t>(file, object, name, H5T_NATIVE_INT64);
}

std::string get_string(const File& file, const std::string& object, const std::string& name) {
    const Handle attribute = open_attribute(file, object, name);
    const Handle type(H5Aget_type(attribute.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_STRING) {
        fail(file, "attribute " + object + "@" + name + " is not a string");
    }
    if (H5Tis_variable_str(type.get()) > 0) {
        // What h5py and other writers use; dustgrow writes fixed-length ones.
        const Handle space(H5Aget_space(attribute.get()), H5Sclose);
        if (H5Sget_simple_extent_npoints(space.get()) != 1) {
            fail(file, "attribute " + object + "@" + name + " is not a single string");
        }
        const Handle memory(H5Tcopy(H5T_C_S1), H5Tclose);
        H5Tset_size(memory.get(), H5T_VARIABLE);
        char* text = nullptr;
        if (H5Aread(attribute.get(), memory.get(), &text) < 0) {
            fail(file, "cannot read attribute " + object + "@" + name);
        }
        std::string value = text != nullptr ? text : "";
        H5free_memory(text);
        return value;
    }
    const std::size_t size = H5Tget_size(type.get());
    std::string value(size, '\0');
    if (H5Aread(attribute.get(), type.get(), value.data()) < 0) {
        fail(file, "cannot read attribute " + object + "@" + name);
    }
    value.resize(value.find('\0') == std::string::npos ? size : value.find('\0'));
    return value;
}

} // namespace dustgrow::hdf5
