// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

namespace dustgrow {

/// The first line in which two texts (canonical parameter texts, say) differ,
/// as "stored 'A', requested 'B'" ("(nothing)" past the end of one); empty
/// when they are equal.
std::string first_difference(const std::string& stored, const std::string& requested);

} // namespace dustgrow
