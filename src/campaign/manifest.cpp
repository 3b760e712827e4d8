// SPDX-License-Identifier: GPL-3.0-or-later
// The campaign manifest (campaign.md §1): TOML read with toml++, the only
// translation unit that includes it.
#include "dustgrow/campaign/manifest.hpp"

#include "dustgrow/core/error.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <span>
#include <sstream>
#include <unordered_set>
#include <utility>

namespace dustgrow::campaign {
namespace {

constexpr std::string_view embedded_source = "(embedded demo manifest)";

/// A [physics] key and the field it sets. A knob added after campaign
/// archives existed enters the physics text only when on (`only_when_on`),
/// so that those archives, whose text has no such line, still resume.
struct PhysicsField {
    std::string_view name;
    double PhysicsParameters::*member;
    bool only_when_on = false;
};
/// Every field of PhysicsParameters, in struct order.
constexpr PhysicsField physics_fields[] = {
    {"density_g_cm3", &PhysicsParameters::density_g_cm3},
    {"radius_cm", &PhysicsParameters::radius_cm},
    {"lognormal_sigma", &PhysicsParameters::lognormal_sigma},
    {"hamaker_erg", &PhysicsParameters::hamaker_erg},
    {"h_min_cm", &PhysicsParameters::h_min_cm},
    {"mu_slide", &PhysicsParameters::mu_slide},
    {"mu_roll", &PhysicsParameters::mu_roll},
    {"k_out_over_k_in", &PhysicsParameters::k_out_over_k_in},
    {"stiffness_const", &PhysicsParameters::stiffness_const},
    {"max_overlap", &PhysicsParameters::max_overlap},
    {"dt_factor", &PhysicsParameters::dt_factor},
    {"settle_time_s", &PhysicsParameters::settle_time_s},
    {"relax_time_s", &PhysicsParameters::relax_time_s},
    {"settle_energy_fraction", &PhysicsParameters::settle_energy_fraction},
    {"min_contact_time_s", &PhysicsParameters::min_contact_time_s},
    {"stable_time_s", &PhysicsParameters::stable_time_s},
    {"vdw_cutoff_radii", &PhysicsParameters::vdw_cutoff_radii},
    {"approach_tolerance", &PhysicsParameters::approach_tolerance},
    {"rigid_approach_radii", &PhysicsParameters::rigid_approach_radii, true},
};

constexpr std::string_view top_level_tables[] = {"campaign", "physics", "grid",
                                                 "extra",    "metrics", "output"};
constexpr std::string_view campaign_keys[] = {"name", "seed", "archive", "retries"};
constexpr std::string_view set_keys[] = {"method", "distribution", "temperature_K", "n_monomers",
                                         "replicas"};
constexpr std::string_view metrics_keys[] = {
    "compute",           "points_fee", "points_ch",      "gcs_directions",   "gcs_method",
    "gcs_grid_fraction", "inertia",    "mvee_tolerance", "contact_tolerance"};
constexpr std::string_view output_keys[] = {"trajectory", "trajectory_replicas"};

/// Levenshtein distance.
std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) {
        row[j] = j;
    }
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t above = row[j];
            row[j] =
                std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0U : 1U)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

/// The candidate nearest to `text` by edit distance (the first on a tie).
std::string_view nearest(std::string_view text, std::span<const std::string_view> candidates) {
    std::string_view best = candidates.front();
    std::size_t best_distance = edit_distance(text, best);
    for (const std::string_view c : candidates.subspan(1)) {
        const std::size_t d = edit_distance(text, c);
        if (d < best_distance) {
            best = c;
            best_distance = d;
        }
    }
    return best;
}

std::string join(std::span<const std::string_view> items, std::string_view separator) {
    std::string out;
    for (std::size_t i = 0; i < items.size(); ++i) {
        if (i > 0) {
            out.append(separator);
        }
        out.append(items[i]);
    }
    return out;
}

std::string_view type_name(const toml::node& node) {
    switch (node.type()) {
    case toml::node_type::table:
        return "table";
    case toml::node_type::array:
        return "array";
    case toml::node_type::string:
        return "string";
    case toml::node_type::integer:
        return "integer";
    case toml::node_type::floating_point:
        return "float";
    case toml::node_type::boolean:
        return "boolean";
    case toml::node_type::date:
        return "date";
    case toml::node_type::time:
        return "time";
    case toml::node_type::date_time:
        return "date-time";
    case toml::node_type::none:
        break;
    }
    return "none";
}

std::string quote_text(std::string_view text) {
    std::string out = "\"";
    for (const char c : text) {
        if (c == '"' || c == '\\') {
            out += '\\';
        }
        out += c;
    }
    out += '"';
    return out;
}

/// The value as TOML-like text, for messages.
std::string value_text(const toml::node& node) {
    if (const auto* s = node.as_string()) {
        return quote_text(s->get());
    }
    if (const auto* i = node.as_integer()) {
        return std::to_string(i->get());
    }
    if (const auto* f = node.as_floating_point()) {
        return format_exact(f->get());
    }
    if (const auto* b = node.as_boolean()) {
        return b->get() ? "true" : "false";
    }
    if (const auto* a = node.as_array()) {
        std::string out = "[";
        for (std::size_t i = 0; i < a->size(); ++i) {
            out += (i > 0 ? ", " : "") + value_text(*a->get(i));
        }
        return out + "]";
    }
    if (const auto* t = node.as_table()) {
        std::string out = "{";
        bool first = true;
        for (auto&& [key, value] : *t) {
            out += (first ? " " : ", ") + std::string(key.str()) + " = " + value_text(value);
            first = false;
        }
        return out + (first ? "}" : " }");
    }
    std::ostringstream text;
    node.visit([&text](auto&& v) { text << v; });
    return text.str();
}

/// Where errors are reported: the manifest's source.
class Reader {
public:
    explicit Reader(std::string source)
        : source_(std::move(source)) {}

    const std::string& source() const { return source_; }

    /// Throws ManifestError "SOURCE:LINE: message" (no line where unknown).
    [[noreturn]] void fail(const toml::source_region* region, const std::string& message) const {
        std::string text = source_;
        if (region != nullptr && region->begin.line > 0) {
            text += ":" + std::to_string(region->begin.line);
        }
        throw ManifestError(text + ": " + message);
    }
    [[noreturn]] void fail(const toml::node& node, const std::string& message) const {
        fail(&node.source(), message);
    }

    [[noreturn]] void wrong_type(const toml::node& node, const std::string& what,
                                 std::string_view expected) const {
        fail(node, what + " has type " + std::string(type_name(node)) + "; expected " +
                       std::string(expected));
    }
    [[noreturn]] void not_allowed(const toml::node& node, const std::string& path,
                                  const std::string& value, std::string_view allowed,
                                  const std::string& hint = {}) const {
        fail(node,
             path + " = " + value + " is not allowed; allowed: " + std::string(allowed) + hint);
    }

    /// Rejects every key of `table` not in `allowed`, at the earliest line.
    void check_keys(const toml::table& table, std::string_view label,
                    std::span<const std::string_view> allowed) const {
        const toml::key* worst = nullptr;
        for (auto&& [key, value] : table) {
            if (std::find(allowed.begin(), allowed.end(), key.str()) != allowed.end()) {
                continue;
            }
            if (worst == nullptr || key.source().begin.line < worst->source().begin.line) {
                worst = &key;
            }
        }
        if (worst != nullptr) {
            fail(&worst->source(), "unknown key '" + std::string(worst->str()) + "' in " +
                                       std::string(label) + "; did you mean '" +
                                       std::string(nearest(worst->str(), allowed)) + "'?");
        }
    }

    std::string string_value(const toml::node& node, const std::string& path) const {
        if (const auto* s = node.as_string()) {
            return s->get();
        }
        wrong_type(node, path + " = " + value_text(node), "string");
    }

    std::int64_t integer_value(const toml::node& node, const std::string& path) const {
        if (const auto* i = node.as_integer()) {
            return i->get();
        }
        wrong_type(node, path + " = " + value_text(node), "integer");
    }

    /// An integer in [lo, hi]; `allowed` describes the range.
    std::int64_t integer_in(const toml::node& node, const std::string& path, std::int64_t lo,
                            std::int64_t hi, std::string_view allowed) const {
        const std::int64_t v = integer_value(node, path);
        if (v < lo || v > hi) {
            not_allowed(node, path, std::to_string(v), allowed);
        }
        return v;
    }

    /// A float; an integer is accepted.
    double number_value(const toml::node& node, const std::string& path) const {
        if (const auto* f = node.as_floating_point()) {
            return f->get();
        }
        if (const auto* i = node.as_integer()) {
            return static_cast<double>(i->get());
        }
        wrong_type(node, path + " = " + value_text(node), "float (or integer)");
    }

    bool boolean_value(const toml::node& node, const std::string& path) const {
        if (const auto* b = node.as_boolean()) {
            return b->get();
        }
        wrong_type(node, path + " = " + value_text(node), "boolean");
    }

    /// One of `names` (returns its index); the error names the nearest.
    std::size_t choice(const toml::node& node, const std::string& path,
                       std::span<const std::string_view> names) const {
        const std::string text = string_value(node, path);
        const auto it = std::find(names.begin(), names.end(), text);
        if (it == names.end()) {
            not_allowed(node, path, quote_text(text), join(names, ", "),
                        "; did you mean \"" + std::string(nearest(text, names)) + "\"?");
        }
        return static_cast<std::size_t>(it - names.begin());
    }

    /// The elements of an array (non-empty), or the node itself where it is
    /// a single value and `single` allows that.
    std::vector<const toml::node*> elements(const toml::node& node, const std::string& path,
                                            std::string_view element_type, bool single) const {
        std::vector<const toml::node*> out;
        if (const auto* a = node.as_array()) {
            if (a->empty()) {
                fail(node, path + " = [] is an empty grid; allowed: at least one value");
            }
            for (const toml::node& element : *a) {
                out.push_back(&element);
            }
            return out;
        }
        if (!single || node.is_table()) {
            wrong_type(node, path + " = " + value_text(node),
                       "array of " + std::string(element_type) + "s" +
                           (single ? " or " + std::string(element_type) : ""));
        }
        out.push_back(&node);
        return out;
    }

    /// The table `name` of the document, or null; anything else is an error.
    const toml::table* section(const toml::table& root, std::string_view name) const {
        const toml::node* node = root.get(name);
        if (node == nullptr) {
            return nullptr;
        }
        if (const auto* t = node->as_table()) {
            return t;
        }
        wrong_type(*node, std::string(name) + " = " + value_text(*node),
                   "table [" + std::string(name) + "]");
    }

private:
    std::string source_;
};

const toml::source_region* region_of(const toml::table& table) {
    return &table.source();
}

/// A set's keys as read, before [grid] defaults are filled in.
struct RawSet {
    std::optional<std::vector<GrowthMethod>> methods;
    std::optional<std::vector<RadiusDistribution>> distributions;
    std::optional<std::vector<double>> temperatures_K;
    std::optional<std::vector<std::uint32_t>> n_monomers;
    std::optional<std::uint32_t> replicas;
};

RawSet read_set(const Reader& in, const toml::table& table, const std::string& origin,
                std::string_view label) {
    in.check_keys(table, label, set_keys);
    RawSet raw;
    const std::string prefix = origin + ".";
    if (const toml::node* node = table.get("method")) {
        constexpr std::string_view names[] = {"collision", "sticking"};
        std::vector<GrowthMethod> v;
        for (const toml::node* e : in.elements(*node, prefix + "method", "string", true)) {
            v.push_back(in.choice(*e, prefix + "method", names) == 0 ? GrowthMethod::collision
                                                                     : GrowthMethod::sticking);
        }
        raw.methods = std::move(v);
    }
    if (const toml::node* node = table.get("distribution")) {
        constexpr std::string_view names[] = {"constant", "lognormal"};
        std::vector<RadiusDistribution> v;
        for (const toml::node* e : in.elements(*node, prefix + "distribution", "string", true)) {
            v.push_back(in.choice(*e, prefix + "distribution", names) == 0
                            ? RadiusDistribution::constant
                            : RadiusDistribution::lognormal);
        }
        raw.distributions = std::move(v);
    }
    if (const toml::node* node = table.get("temperature_K")) {
        const std::string path = prefix + "temperature_K";
        std::vector<double> v;
        for (const toml::node* e : in.elements(*node, path, "number", true)) {
            const double t = in.number_value(*e, path);
            if (!(t > 0.0) || !std::isfinite(t)) {
                in.not_allowed(*e, path, value_text(*e), "> 0 (finite)");
            }
            v.push_back(t);
        }
        raw.temperatures_K = std::move(v);
    }
    if (const toml::node* node = table.get("n_monomers")) {
        const std::string path = prefix + "n_monomers";
        std::vector<std::uint32_t> v;
        for (const toml::node* e : in.elements(*node, path, "integer", true)) {
            v.push_back(
                static_cast<std::uint32_t>(in.integer_in(*e, path, 2, 100000, "[2, 100000]")));
        }
        raw.n_monomers = std::move(v);
    }
    if (const toml::node* node = table.get("replicas")) {
        raw.replicas = static_cast<std::uint32_t>(
            in.integer_in(*node, prefix + "replicas", 1, 100000, "[1, 100000]"));
    }
    return raw;
}

bool any_collision(const std::vector<GrowthMethod>& methods) {
    return std::find(methods.begin(), methods.end(), GrowthMethod::collision) != methods.end();
}

/// [grid]: every key but temperature_K required (temperature_K too where a
/// method is collision).
TaskSet grid_set(const Reader& in, const toml::table& table, const RawSet& raw) {
    const auto require = [&](bool present, std::string_view key, std::string_view why) {
        if (!present) {
            in.fail(region_of(table), "missing key grid." + std::string(key) +
                                          " (required in [grid]" + std::string(why) + ")");
        }
    };
    require(raw.methods.has_value(), "method", "");
    require(raw.distributions.has_value(), "distribution", "");
    require(raw.n_monomers.has_value(), "n_monomers", "");
    require(raw.replicas.has_value(), "replicas", "");
    require(raw.temperatures_K.has_value() || !any_collision(*raw.methods), "temperature_K",
            " when method includes \"collision\"");
    TaskSet set;
    set.origin = "grid";
    set.methods = *raw.methods;
    set.distributions = *raw.distributions;
    set.temperatures_K = raw.temperatures_K.value_or(std::vector<double>{0.0});
    set.n_monomers = *raw.n_monomers;
    set.replicas = *raw.replicas;
    return set;
}

/// One [[extra]]: omitted keys come from [grid], except that a set of
/// sticking only without temperature_K gets {0} (not applicable).
TaskSet extra_set(const Reader& in, const toml::table& table, const RawSet& raw, const RawSet& grid,
                  const std::string& origin) {
    TaskSet set;
    set.origin = origin;
    set.methods = raw.methods.value_or(*grid.methods);
    set.distributions = raw.distributions.value_or(*grid.distributions);
    set.n_monomers = raw.n_monomers.value_or(*grid.n_monomers);
    set.replicas = raw.replicas.value_or(*grid.replicas);
    if (raw.temperatures_K) {
        set.temperatures_K = *raw.temperatures_K;
    } else if (!any_collision(set.methods)) {
        set.temperatures_K = {0.0};
    } else if (grid.temperatures_K) {
        set.temperatures_K = *grid.temperatures_K;
    } else {
        in.fail(region_of(table), "missing key " + origin +
                                      ".temperature_K (required when method includes "
                                      "\"collision\"; [grid] has none to inherit)");
    }
    return set;
}

void read_campaign(const Reader& in, const toml::table* table, Manifest& m) {
    if (table == nullptr) {
        in.fail(nullptr, "missing table [campaign] (campaign.name is required)");
    }
    in.check_keys(*table, "[campaign]", campaign_keys);
    const toml::node* name = table->get("name");
    if (name == nullptr) {
        in.fail(region_of(*table), "missing key campaign.name (required in [campaign])");
    }
    m.name = in.string_value(*name, "campaign.name");
    if (m.name.empty()) {
        in.not_allowed(*name, "campaign.name", "\"\"", "a non-empty string");
    }
    m.seed = 1;
    if (const toml::node* node = table->get("seed")) {
        m.seed = static_cast<std::uint64_t>(in.integer_in(
            *node, "campaign.seed", 0, std::numeric_limits<std::int64_t>::max(), ">= 0"));
    }
    m.archive = m.name + ".h5";
    if (const toml::node* node = table->get("archive")) {
        m.archive = in.string_value(*node, "campaign.archive");
        if (m.archive.empty()) {
            in.not_allowed(*node, "campaign.archive", "\"\"", "a non-empty path");
        }
    }
    m.retries = 5;
    if (const toml::node* node = table->get("retries")) {
        m.retries = static_cast<std::uint32_t>(
            in.integer_in(*node, "campaign.retries", 0, 100, "[0, 100]"));
    }
}

void read_physics(const Reader& in, const toml::table* table, Manifest& m) {
    m.profile = "paper";
    m.physics = paper_profile();
    if (table == nullptr) {
        return;
    }
    std::vector<std::string_view> keys = {"profile", "hysteresis", "friction", "engine"};
    for (const PhysicsField& f : physics_fields) {
        keys.push_back(f.name);
    }
    in.check_keys(*table, "[physics]", keys);
    if (const toml::node* node = table->get("profile")) {
        // The profile sets the knobs; keys given beside it override them.
        constexpr std::string_view profiles[] = {"paper", "fast"};
        apply_profile(m.physics,
                      parse_profile(profiles[in.choice(*node, "physics.profile", profiles)]));
    }
    for (const PhysicsField& f : physics_fields) {
        if (const toml::node* node = table->get(f.name)) {
            m.physics.*f.member = in.number_value(*node, "physics." + std::string(f.name));
        }
    }
    if (const toml::node* node = table->get("hysteresis")) {
        m.physics.hysteresis = parse_hysteresis(
            hysteresis_names[in.choice(*node, "physics.hysteresis", hysteresis_names)]);
    }
    if (const toml::node* node = table->get("friction")) {
        m.physics.friction =
            parse_friction(friction_names[in.choice(*node, "physics.friction", friction_names)]);
    }
    if (const toml::node* node = table->get("engine")) {
        // Campaign-wide, part of every task's identity: never a rank's choice.
        constexpr std::string_view engines[] = {"cpu", "batched"};
        m.physics.engine = parse_engine(engines[in.choice(*node, "physics.engine", engines)]);
    }
    // What is recorded: "paper" or "fast" when the knobs are exactly that
    // profile's, "custom" otherwise.
    m.profile = std::string(profile_name(m.physics));
    try {
        validate(m.physics);
    } catch (const InputError& e) {
        const toml::node* node = table->get(e.parameter());
        in.fail(node != nullptr ? &node->source() : region_of(*table),
                "physics." + e.parameter() + " = " + e.value() +
                    " is not allowed; allowed: " + e.allowed());
    }
}

std::uint32_t uint32_value(const Reader& in, const toml::node& node, const std::string& path) {
    return static_cast<std::uint32_t>(
        in.integer_in(node, path, 0, std::numeric_limits<std::uint32_t>::max(),
                      "[0, " + std::to_string(std::numeric_limits<std::uint32_t>::max()) + "]"));
}

void read_metrics(const Reader& in, const toml::table* table, Manifest& m) {
    m.metrics.assign(std::begin(all_metrics), std::end(all_metrics));
    m.metric_options = MetricOptions{};
    if (table == nullptr) {
        return;
    }
    in.check_keys(*table, "[metrics]", metrics_keys);
    if (const toml::node* node = table->get("compute")) {
        std::vector<std::string_view> names;
        for (const Metric metric : all_metrics) {
            names.push_back(to_string(metric));
        }
        m.metrics.clear();
        for (const toml::node* e : in.elements(*node, "metrics.compute", "string", false)) {
            const std::string name = in.string_value(*e, "metrics.compute");
            Metric metric{};
            try {
                metric = parse_metric(name);
            } catch (const InputError&) {
                in.not_allowed(*e, "metrics.compute", quote_text(name), join(names, ", "),
                               "; did you mean \"" + std::string(nearest(name, names)) + "\"?");
            }
            if (std::find(m.metrics.begin(), m.metrics.end(), metric) != m.metrics.end()) {
                in.fail(*e, "metrics.compute lists " + quote_text(name) + " twice");
            }
            m.metrics.push_back(metric);
        }
    }
    MetricOptions& o = m.metric_options;
    if (const toml::node* node = table->get("points_fee")) {
        o.points_fee = uint32_value(in, *node, "metrics.points_fee");
    }
    if (const toml::node* node = table->get("points_ch")) {
        o.points_ch = uint32_value(in, *node, "metrics.points_ch");
    }
    if (const toml::node* node = table->get("gcs_directions")) {
        o.gcs_directions = uint32_value(in, *node, "metrics.gcs_directions");
    }
    if (const toml::node* node = table->get("gcs_method")) {
        constexpr std::string_view names[] = {"exact", "grid"};
        o.gcs_method = in.choice(*node, "metrics.gcs_method", names) == 0
                           ? CrossSectionMethod::exact
                           : CrossSectionMethod::grid;
    }
    if (const toml::node* node = table->get("gcs_grid_fraction")) {
        o.gcs_grid_fraction = in.number_value(*node, "metrics.gcs_grid_fraction");
    }
    if (const toml::node* node = table->get("inertia")) {
        constexpr std::string_view names[] = {"shen", "centres"};
        o.inertia = in.choice(*node, "metrics.inertia", names) == 0 ? InertiaMode::shen
                                                                    : InertiaMode::centres;
    }
    if (const toml::node* node = table->get("mvee_tolerance")) {
        o.mvee_tolerance = in.number_value(*node, "metrics.mvee_tolerance");
    }
    if (const toml::node* node = table->get("contact_tolerance")) {
        o.contact_tolerance = in.number_value(*node, "metrics.contact_tolerance");
    }
    try {
        validate(o);
    } catch (const InputError& e) {
        const toml::node* node = table->get(e.parameter());
        in.fail(node != nullptr ? &node->source() : region_of(*table),
                "metrics." + e.parameter() + " = " + e.value() +
                    " is not allowed; allowed: " + e.allowed());
    }
}

void read_output(const Reader& in, const toml::table* table, Manifest& m) {
    m.trajectory = false;
    if (table == nullptr) {
        return;
    }
    in.check_keys(*table, "[output]", output_keys);
    if (const toml::node* node = table->get("trajectory")) {
        m.trajectory = in.boolean_value(*node, "output.trajectory");
    }
    if (const toml::node* node = table->get("trajectory_replicas")) {
        m.trajectory_replicas =
            static_cast<std::uint32_t>(in.integer_in(*node, "output.trajectory_replicas", 1, 100000,
                                                     "[1, 100000] (with trajectory = true)"));
        if (!m.trajectory) {
            in.fail(*node, "output.trajectory_replicas = " + std::to_string(m.trajectory_replicas) +
                               " needs output.trajectory = true (it limits the trajectory to "
                               "the first replicas of every set)");
        }
    }
}

/// Top-level keys: only the known tables.
void check_top_level(const Reader& in, const toml::table& root) {
    const toml::key* worst = nullptr;
    for (auto&& [key, value] : root) {
        if (std::find(std::begin(top_level_tables), std::end(top_level_tables), key.str()) !=
            std::end(top_level_tables)) {
            continue;
        }
        if (worst == nullptr || key.source().begin.line < worst->source().begin.line) {
            worst = &key;
        }
    }
    if (worst == nullptr) {
        return;
    }
    const std::string_view best = nearest(worst->str(), top_level_tables);
    const std::string suggestion = best == "extra" ? "[[extra]]" : "[" + std::string(best) + "]";
    const toml::node& node = *root.get(worst->str());
    std::string what;
    if (node.is_table()) {
        what = "unknown table [" + std::string(worst->str()) + "]";
    } else if (node.is_array_of_tables()) {
        what = "unknown table [[" + std::string(worst->str()) + "]]";
    } else {
        what = "unknown key '" + std::string(worst->str()) +
               "' at the top level (keys belong in a table)";
    }
    in.fail(&worst->source(), what + "; did you mean " + suggestion + "?");
}

} // namespace

Manifest parse_manifest(std::string_view text, std::string_view source) {
    const Reader in{std::string(source)};
    toml::table root;
    try {
        root = toml::parse(text, source);
    } catch (const toml::parse_error& e) {
        in.fail(&e.source(), "TOML syntax error: " + std::string(e.description()));
    }

    Manifest m;
    m.source = std::string(source);
    m.text = std::string(text);
    check_top_level(in, root);
    read_campaign(in, in.section(root, "campaign"), m);
    read_physics(in, in.section(root, "physics"), m);

    const toml::table* grid = in.section(root, "grid");
    if (grid == nullptr) {
        in.fail(nullptr, "missing table [grid] (the task grid is required)");
    }
    const RawSet grid_raw = read_set(in, *grid, "grid", "[grid]");
    m.sets.push_back(grid_set(in, *grid, grid_raw));
    if (const toml::node* extra = root.get("extra")) {
        const toml::array* list = extra->as_array();
        if (list == nullptr || !list->is_array_of_tables()) {
            in.wrong_type(*extra, "extra = " + value_text(*extra),
                          "array of tables (write [[extra]])");
        }
        for (std::size_t i = 0; i < list->size(); ++i) {
            const toml::table& table = *list->get(i)->as_table();
            const std::string origin = "extra[" + std::to_string(i + 1) + "]";
            const RawSet raw = read_set(in, table, origin, origin);
            m.sets.push_back(extra_set(in, table, raw, grid_raw, origin));
        }
    }

    read_metrics(in, in.section(root, "metrics"), m);
    read_output(in, in.section(root, "output"), m);
    return m;
}

Manifest load_manifest(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
        throw ManifestError(path + ": cannot read the manifest: it is a directory");
    }
    std::ifstream file(path, std::ios::binary);
    if (!file) {
        throw ManifestError(path + ": cannot read the manifest: " + std::strerror(errno));
    }
    std::ostringstream text;
    text << file.rdbuf();
    if (file.bad()) {
        throw ManifestError(path + ": cannot read the manifest: read error");
    }
    return parse_manifest(text.str(), path);
}

Manifest default_manifest() {
    return parse_manifest(default_manifest_text(), embedded_source);
}

std::vector<Task> expand_tasks(const Manifest& manifest) {
    std::vector<Task> tasks;
    std::unordered_set<std::uint64_t> seen;
    for (const TaskSet& set : manifest.sets) {
        for (const GrowthMethod method : set.methods) {
            for (const RadiusDistribution distribution : set.distributions) {
                for (const double temperature : set.temperatures_K) {
                    for (const std::uint32_t n : set.n_monomers) {
                        for (std::uint32_t replica = 0; replica < set.replicas; ++replica) {
                            Task task;
                            try {
                                task = make_task({method, distribution, temperature, n, replica},
                                                 manifest.physics, manifest.seed, manifest.metrics,
                                                 manifest.metric_options);
                            } catch (const InputError& e) {
                                throw ManifestError(manifest.source + ": " + set.origin + ": " +
                                                    e.what());
                            }
                            if (seen.insert(task.id).second) {
                                tasks.push_back(std::move(task));
                            }
                        }
                    }
                }
            }
        }
    }
    return tasks;
}

Manifest parse_archived_manifest(std::string_view text, std::string_view source,
                                 const std::string& physics_text) {
    Manifest m = parse_manifest(text, source);
    m.physics.model_revision = model_revision_of(physics_text);
    if (m.physics.model_revision == 1) {
        m.physics.hysteresis = Hysteresis::literal;
        m.physics.friction = Friction::literal;
    }
    return m;
}

std::string campaign_physics_text(const Manifest& manifest) {
    std::string out = "profile = " + manifest.profile + "\n";
    for (const PhysicsField& f : physics_fields) {
        if (f.only_when_on && manifest.physics.*f.member == 0.0) {
            continue;
        }
        out.append(f.name).append(" = ").append(format_exact(manifest.physics.*f.member));
        out += '\n';
    }
    // The model lines (absent in the first wave's archives and ledgers, which
    // are then refused with the revision named).
    out += "model_revision = " + std::to_string(manifest.physics.model_revision) + "\n";
    out += "hysteresis = " + std::string(to_string(manifest.physics.hysteresis)) + "\n";
    out += "friction = " + std::string(to_string(manifest.physics.friction)) + "\n";
    if (manifest.physics.engine != Engine::cpu) { // absent from archives before it
        out += "engine = " + std::string(to_string(manifest.physics.engine)) + "\n";
    }
    out += canonical_text(manifest.metric_options);
    out += "metrics = ";
    for (std::size_t i = 0; i < manifest.metrics.size(); ++i) {
        if (i > 0) {
            out += ',';
        }
        out += to_string(manifest.metrics[i]);
    }
    out += '\n';
    return out;
}

} // namespace dustgrow::campaign
