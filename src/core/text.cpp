// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/core/text.hpp"

#include <sstream>

namespace dustgrow {

std::string first_difference(const std::string& stored, const std::string& requested) {
    std::istringstream a(stored);
    std::istringstream b(requested);
    std::string la;
    std::string lb;
    while (true) {
        const bool more_a = static_cast<bool>(std::getline(a, la));
        const bool more_b = static_cast<bool>(std::getline(b, lb));
        if (!more_a && !more_b) {
            return {};
        }
        if (!more_a) {
            la = "(nothing)";
        }
        if (!more_b) {
            lb = "(nothing)";
        }
        if (la != lb) {
            return "stored '" + la + "', requested '" + lb + "'";
        }
    }
}

} // namespace dustgrow
