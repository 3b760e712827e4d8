// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

// Atomic replacement of files (private to the archive layer).

#include <string>

namespace dustgrow::archive_detail {

/// A temporary name beside `path` (same directory, so rename is atomic).
std::string temporary_path(const std::string& path);
/// Makes the finished temporary file the file at `path` (fsync, rename,
/// directory fsync); removes the temporary file on failure.
void commit_temporary(const std::string& temporary, const std::string& path);

} // namespace dustgrow::archive_detail
