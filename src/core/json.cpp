// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/core/json.hpp"

#include "dustgrow/core/error.hpp"

#include <cmath>
#include <cstdio>

namespace dustgrow {

std::string json_array(const std::vector<std::string>& items) {
    std::string out = "[";
    for (std::size_t i = 0; i < items.size(); ++i) {
        if (i > 0) {
            out += ", ";
        }
        out += items[i];
    }
    return out + "]";
}

std::string json_quote(std::string_view text) {
    std::string out = "\"";
    for (const char ch : text) {
        switch (ch) {
        case '"':
            out += "\\\"";
            break;
        case '\\':
            out += "\\\\";
            break;
        case '\n':
            out += "\\n";
            break;
        case '\t':
            out += "\\t";
            break;
        default:
            if (static_cast<unsigned char>(ch) < 0x20) {
                char escaped[8];
                std::snprintf(escaped, sizeof escaped, "\\u%04x", ch);
                out += escaped;
            } else {
                out += ch;
            }
        }
    }
    return out + "\"";
}

void JsonObject::key(std::string_view key) {
    if (!body_.empty()) {
        body_ += ", ";
    }
    body_ += json_quote(key) + ": ";
}

JsonObject& JsonObject::number(std::string_view name, double value) {
    key(name);
    body_ += std::isfinite(value) ? format_exact(value) : "null";
    return *this;
}

JsonObject& JsonObject::number(std::string_view name, std::optional<double> value) {
    if (value) {
        return number(name, *value);
    }
    key(name);
    body_ += "null";
    return *this;
}

JsonObject& JsonObject::integer(std::string_view name, long long value) {
    key(name);
    body_ += std::to_string(value);
    return *this;
}

JsonObject& JsonObject::string(std::string_view name, std::string_view value) {
    key(name);
    body_ += json_quote(value);
    return *this;
}

JsonObject& JsonObject::optional_string(std::string_view name, const std::string& value) {
    if (value.empty()) {
        key(name);
        body_ += "null";
        return *this;
    }
    return string(name, value);
}

JsonObject& JsonObject::boolean(std::string_view name, bool value) {
    key(name);
    body_ += value ? "true" : "false";
    return *this;
}

JsonObject& JsonObject::numbers(std::string_view name, const std::vector<double>& values) {
    key(name);
    body_ += "[";
    for (std::size_t k = 0; k < values.size(); ++k) {
        body_ += (k > 0 ? ", " : "");
        body_ += std::isfinite(values[k]) ? format_exact(values[k]) : "null";
    }
    body_ += "]";
    return *this;
}

JsonObject& JsonObject::raw(std::string_view name, const std::string& json) {
    key(name);
    body_ += json;
    return *this;
}

} // namespace dustgrow
