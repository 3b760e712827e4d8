// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dustgrow {

/// A flat JSON object written in insertion order. Numbers are written with
/// the shortest text that reads back exactly; NaN and infinities become null.
class JsonObject {
public:
    JsonObject& number(std::string_view key, double value);
    JsonObject& number(std::string_view key, std::optional<double> value);
    JsonObject& integer(std::string_view key, long long value);
    JsonObject& string(std::string_view key, std::string_view value);
    JsonObject& optional_string(std::string_view key, const std::string& value); ///< null if empty
    JsonObject& boolean(std::string_view key, bool value);
    JsonObject& numbers(std::string_view key, const std::vector<double>& values);
    /// `json` is inserted as it is (a nested object or array).
    JsonObject& raw(std::string_view key, const std::string& json);
    std::string str() const { return "{" + body_ + "}"; }

private:
    void key(std::string_view key);
    std::string body_;
};

/// A JSON array of already written values (objects, quoted strings).
std::string json_array(const std::vector<std::string>& items);

/// `text` as a JSON string literal, quotes included.
std::string json_quote(std::string_view text);

} // namespace dustgrow
