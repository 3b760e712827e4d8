// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/growth/parameters.hpp"

#include "dustgrow/core/error.hpp"
#include "dustgrow/core/hash.hpp"
#include "dustgrow/core/text.hpp"

#include <cmath>

namespace dustgrow {

std::string_view to_string(GrowthMethod method) {
    return method == GrowthMethod::collision ? "collision" : "sticking";
}

std::string_view to_string(RadiusDistribution distribution) {
    return distribution == RadiusDistribution::constant ? "constant" : "lognormal";
}

GrowthMethod parse_growth_method(std::string_view text) {
    if (text == "collision") {
        return GrowthMethod::collision;
    }
    if (text == "sticking") {
        return GrowthMethod::sticking;
    }
    throw InputError("method", std::string(text), "{collision, sticking}");
}

RadiusDistribution parse_radius_distribution(std::string_view text) {
    if (text == "constant") {
        return RadiusDistribution::constant;
    }
    if (text == "lognormal") {
        return RadiusDistribution::lognormal;
    }
    throw InputError("distribution", std::string(text), "{constant, lognormal}");
}

void validate(const GrowthParameters& p) {
    validate(p.physics);
    require_positive("temperature_K", p.temperature_K);
    if (p.n_monomers < 2) {
        throw InputError("n_monomers", std::to_string(p.n_monomers), "[2, 100000]");
    }
    if (p.n_monomers > 100000) {
        throw InputError("n_monomers", std::to_string(p.n_monomers), "[2, 100000]");
    }
    if (!p.relax && p.method == GrowthMethod::collision) {
        throw InputError("relax", "false",
                         "true for method collision (--no-relax is for sticking)");
    }
}

namespace {

/// canonical_text() with or without the model lines (revision, hysteresis).
std::string parameter_text(const GrowthParameters& p, bool with_model) {
    std::string out;
    const auto line = [&out](std::string_view name, const std::string& value) {
        out.append(name).append(" = ").append(value).append("\n");
    };
    line("method", std::string(to_string(p.method)));
    line("distribution", std::string(to_string(p.distribution)));
    line("temperature_K", format_exact(p.temperature_K));
    line("n_monomers", std::to_string(p.n_monomers));
    line("relax", p.relax ? "true" : "false");
    const PhysicsParameters& f = p.physics;
    line("density_g_cm3", format_exact(f.density_g_cm3));
    line("radius_cm", format_exact(f.radius_cm));
    line("lognormal_sigma", format_exact(f.lognormal_sigma));
    line("hamaker_erg", format_exact(f.hamaker_erg));
    line("h_min_cm", format_exact(f.h_min_cm));
    line("mu_slide", format_exact(f.mu_slide));
    line("mu_roll", format_exact(f.mu_roll));
    line("k_out_over_k_in", format_exact(f.k_out_over_k_in));
    line("stiffness_const", format_exact(f.stiffness_const));
    line("max_overlap", format_exact(f.max_overlap));
    line("dt_factor", format_exact(f.dt_factor));
    line("settle_time_s", format_exact(f.settle_time_s));
    line("relax_time_s", format_exact(f.relax_time_s));
    line("settle_energy_fraction", format_exact(f.settle_energy_fraction));
    line("min_contact_time_s", format_exact(f.min_contact_time_s));
    line("stable_time_s", format_exact(f.stable_time_s));
    // Knobs added after the first archives were written appear only when on,
    // so that the identity of every run with them off is what it was.
    if (f.vdw_cutoff_radii != 0.0) {
        line("vdw_cutoff_radii", format_exact(f.vdw_cutoff_radii));
    }
    if (f.approach_tolerance != 0.0) {
        line("approach_tolerance", format_exact(f.approach_tolerance));
    }
    if (f.rigid_approach_radii != 0.0) {
        line("rigid_approach_radii", format_exact(f.rigid_approach_radii));
    }
    if (f.engine != Engine::cpu) {
        line("engine", std::string(to_string(f.engine)));
    }
    // The model lines, last: revision 1 (files of the first wave) has none, so
    // those files keep their identity and the draws of every revision are
    // keyed alike.
    if (with_model && f.model_revision >= 2) {
        line("model_revision", std::to_string(f.model_revision));
        line("hysteresis", std::string(to_string(f.hysteresis)));
        line("friction", std::string(to_string(f.friction)));
    }
    return out;
}

} // namespace

std::string canonical_text(const GrowthParameters& p) {
    return parameter_text(p, true);
}

std::uint64_t task_identity(const GrowthParameters& p) {
    return stable_hash64(canonical_text(p));
}

std::uint64_t draw_identity(const GrowthParameters& p) {
    GrowthParameters model = p;
    model.physics = without_knobs(p.physics);
    return stable_hash64(parameter_text(model, false));
}

std::uint32_t model_revision_of(const std::string& text) {
    const std::string key = "\nmodel_revision = ";
    const std::size_t at = ("\n" + text).find(key);
    if (at == std::string::npos) {
        return 1;
    }
    const std::size_t digits = at + key.size() - 1; // in `text`
    std::uint32_t revision = 0;
    for (std::size_t k = digits; k < text.size() && text[k] >= '0' && text[k] <= '9'; ++k) {
        revision = revision * 10 + static_cast<std::uint32_t>(text[k] - '0');
    }
    return revision;
}

std::string parameter_difference(const std::string& stored, const std::string& requested) {
    std::string difference = first_difference(stored, requested);
    if (difference.empty()) {
        return difference;
    }
    const std::uint32_t old_revision = model_revision_of(stored);
    const std::uint32_t new_revision = model_revision_of(requested);
    if (old_revision != new_revision) {
        difference += "; it was made by " + std::string(describe_model_revision(old_revision)) +
                      ", this run asks for " + std::string(describe_model_revision(new_revision)) +
                      ", whose results differ";
    }
    return difference;
}

} // namespace dustgrow
