// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/dem/batch_engine.hpp"

#include "dustgrow/core/error.hpp"
#include "dustgrow/physics/parameters.hpp"

#include <algorithm>
#include <limits>
#include <string>

namespace dustgrow {

BatchEngine::BatchEngine(std::uint32_t slots)
    : slots_(slots) {
    if (slots == 0) {
        throw InputError("history slots per monomer", "0", "[1, 2^32)");
    }
}

std::uint32_t BatchEngine::add(const ParticleState& p, PairCoefficients coefficients, double dt_s,
                               const ContactList& history) {
    const std::uint32_t s = append(p, coefficients, dt_s);
    seed_history(s, history);
    evaluate(s, BatchHistory::current_distance);
    return s;
}

std::uint32_t BatchEngine::add_restored(const ParticleState& p, PairCoefficients coefficients,
                                        double dt_s, const ContactList& history) {
    const std::uint32_t s = append(p, coefficients, dt_s);
    const std::uint32_t begin = offset_[s];
    const std::size_t n = p.size();
    for (const auto& [to, from] : {std::pair{&fx_, &p.fx},
                                   {&fy_, &p.fy},
                                   {&fz_, &p.fz},
                                   {&tx_, &p.tx},
                                   {&ty_, &p.ty},
                                   {&tz_, &p.tz}}) {
        if (from->size() != n) {
            throw InputError("forces of a restored batch system", std::to_string(from->size()),
                             std::to_string(n) + " (one per monomer)");
        }
        std::copy(from->begin(), from->end(), to->begin() + begin);
    }
    seed_history(s, history);
    return s;
}

void BatchEngine::seed_history(std::uint32_t s, const ContactList& history) {
    const std::uint32_t begin = offset_[s];
    const std::size_t n = offset_[s + 1] - begin;
    // Each monomer's partners in ascending order, as an evaluation writes
    // them (the pair's distance is the same bits from either side).
    std::vector<std::vector<std::pair<std::uint32_t, double>>> rows(n);
    for (const Contact& c : history) {
        if (c.a >= c.b || c.b >= n) {
            throw InputError("contact in a batch system's history",
                             std::to_string(c.a) + "-" + std::to_string(c.b),
                             "pairs a < b of its " + std::to_string(n) + " monomers");
        }
        rows[c.a].emplace_back(begin + c.b, c.distance_cm);
        rows[c.b].emplace_back(begin + c.a, c.distance_cm);
    }
    const std::uint32_t parity = static_cast<std::uint32_t>(evaluations_[s] & 1u);
    for (std::size_t i = 0; i < n; ++i) {
        std::sort(rows[i].begin(), rows[i].end());
        if (rows[i].size() > slots_) {
            overflow_[s] = 1u;
        }
        const std::size_t at = (begin + i) * std::size_t{slots_};
        for (std::size_t k = 0; k < std::min<std::size_t>(rows[i].size(), slots_); ++k) {
            partner_[parity][at + k] = rows[i][k].first;
            distance_[parity][at + k] = rows[i][k].second;
        }
    }
}

std::uint32_t BatchEngine::append(const ParticleState& p, PairCoefficients coefficients,
                                  double dt_s) {
    require_positive("dt_s", dt_s);
    const std::size_t n = p.size();
    if (n == 0) {
        throw InputError("monomers of a batch system", "0", "[1, 2^32)");
    }
    if (x_.size() + n > std::numeric_limits<std::uint32_t>::max() / slots_) {
        throw InputError(
            "monomers in the batch", std::to_string(x_.size() + n),
            "[1, " + std::to_string(std::numeric_limits<std::uint32_t>::max() / slots_) + ")");
    }
    if (contacts_.size() < n) { // evaluate()'s scratch: the largest system's monomers
        contacts_.resize(n);
    }
    const auto append = [](AlignedVector& to, const AlignedVector& from) {
        to.insert(to.end(), from.begin(), from.end());
    };
    append(x_, p.x);
    append(y_, p.y);
    append(z_, p.z);
    append(vx_, p.vx);
    append(vy_, p.vy);
    append(vz_, p.vz);
    append(wx_, p.wx);
    append(wy_, p.wy);
    append(wz_, p.wz);
    append(radius_, p.radius_cm);
    append(mass_, p.mass_g);
    append(inertia_, p.inertia_g_cm2);
    const double half_dt = 0.5 * dt_s;
    for (std::size_t i = 0; i < n; ++i) {
        kick_linear_.push_back(half_dt / p.mass_g[i]);
        kick_angular_.push_back(half_dt / p.inertia_g_cm2[i]);
    }
    for (AlignedVector* v : {&fx_, &fy_, &fz_, &tx_, &ty_, &tz_}) {
        v->resize(x_.size(), 0.0);
    }
    for (int b = 0; b < 2; ++b) {
        partner_[b].resize(x_.size() * slots_, batch_no_partner);
        distance_[b].resize(x_.size() * slots_, 0.0);
    }
    coefficients.time_step_s = dt_s; // the clamped hysteresis uses the step taken
    coefficients_.push_back(coefficients);
    evaluations_.push_back(0);
    steps_.push_back(0);
    overflow_.push_back(0);
    offset_.push_back(static_cast<std::uint32_t>(x_.size()));
    return systems() - 1;
}

void BatchEngine::keep_only(const std::vector<bool>& keep,
                            std::initializer_list<AlignedVector*> also) {
    if (keep.size() != systems()) {
        throw InputError("systems to keep", std::to_string(keep.size()),
                         std::to_string(systems()) + " (one entry per system)");
    }
    std::vector<std::uint32_t> offset{0};
    for (std::uint32_t s = 0; s < systems(); ++s) {
        if (keep[s]) {
            offset.push_back(offset.back() + (offset_[s + 1] - offset_[s]));
        }
    }
    const auto compact = [&](auto& v, std::size_t per_monomer) {
        std::uint32_t kept = 0;
        for (std::uint32_t s = 0; s < systems(); ++s) {
            if (!keep[s]) {
                continue;
            }
            // Forward, to a start at or before the old one: never overwrites
            // what is still to be moved.
            const std::size_t from = std::size_t{offset_[s]} * per_monomer;
            const std::size_t to = std::size_t{offset[kept]} * per_monomer;
            const std::size_t count = std::size_t{offset_[s + 1] - offset_[s]} * per_monomer;
            for (std::size_t e = 0; e < count; ++e) {
                v[to + e] = v[from + e];
            }
            ++kept;
        }
        v.resize(offset.back() * per_monomer);
    };
    // Partners are indices into the batch: re-based to their system's new start.
    for (int b = 0; b < 2; ++b) {
        std::uint32_t kept = 0;
        for (std::uint32_t s = 0; s < systems(); ++s) {
            if (!keep[s]) {
                continue;
            }
            for (std::size_t e = std::size_t{offset_[s]} * slots_;
                 e < std::size_t{offset_[s + 1]} * slots_; ++e) {
                if (partner_[b][e] != batch_no_partner) {
                    partner_[b][e] = partner_[b][e] - offset_[s] + offset[kept];
                }
            }
            ++kept;
        }
        compact(partner_[b], slots_);
        compact(distance_[b], slots_);
    }
    for (AlignedVector* v : {&x_,  &y_,      &z_,    &vx_,      &vy_,          &vz_,          &wx_,
                             &wy_, &wz_,     &fx_,   &fy_,      &fz_,          &tx_,          &ty_,
                             &tz_, &radius_, &mass_, &inertia_, &kick_linear_, &kick_angular_}) {
        compact(*v, 1);
    }
    for (AlignedVector* v : also) {
        compact(*v, 1);
    }
    const auto per_system = [&](auto& v) {
        std::uint32_t kept = 0;
        for (std::uint32_t s = 0; s < v.size(); ++s) {
            if (keep[s]) {
                v[kept++] = v[s];
            }
        }
        v.resize(kept);
    };
    per_system(coefficients_);
    per_system(evaluations_);
    per_system(steps_);
    per_system(overflow_);
    offset_ = std::move(offset);
}

void BatchEngine::require_system(std::uint32_t s) const {
    if (s >= systems()) {
        throw InputError("batch system", std::to_string(s),
                         "[0, " + std::to_string(systems()) + ")");
    }
}

BatchView BatchEngine::view() {
    BatchView v;
    v.systems = systems();
    v.offset = offset_.data();
    v.x = x_.data();
    v.y = y_.data();
    v.z = z_.data();
    v.vx = vx_.data();
    v.vy = vy_.data();
    v.vz = vz_.data();
    v.wx = wx_.data();
    v.wy = wy_.data();
    v.wz = wz_.data();
    v.fx = fx_.data();
    v.fy = fy_.data();
    v.fz = fz_.data();
    v.tx = tx_.data();
    v.ty = ty_.data();
    v.tz = tz_.data();
    v.radius_cm = radius_.data();
    v.mass_g = mass_.data();
    v.inertia_g_cm2 = inertia_.data();
    v.kick_linear = kick_linear_.data();
    v.kick_angular = kick_angular_.data();
    v.coefficients = coefficients_.data();
    v.evaluations = evaluations_.data();
    v.slots = slots_;
    for (int b = 0; b < 2; ++b) {
        v.partner[b] = partner_[b].data();
        v.distance[b] = distance_[b].data();
    }
    v.overflow = overflow_.data();
    return v;
}

void BatchEngine::evaluate(std::uint32_t s, BatchHistory history) {
    // Each pair once (the per-monomer kernels' bits: batch_system_forces()).
    batch_system_forces(view(), s, history, contacts_.data());
    ++evaluations_[s]; // the table just written becomes the one read next
}

void BatchEngine::step_system(std::uint32_t s, std::uint64_t steps) {
    require_system(s);
    const BatchView v = view();
    const std::uint32_t begin = offset_[s];
    const std::uint32_t end = offset_[s + 1];
    for (std::uint64_t k = 0; k < steps; ++k) {
        for (std::uint32_t i = begin; i < end; ++i) {
            batch_half_kick(v, i);
            batch_drift(v, s, i);
        }
        evaluate(s, BatchHistory::table);
        for (std::uint32_t i = begin; i < end; ++i) {
            batch_half_kick(v, i);
        }
        ++steps_[s];
    }
}

void BatchEngine::step(std::uint64_t steps) {
    for (std::uint32_t s = 0; s < systems(); ++s) {
        step_system(s, steps);
    }
}

ParticleState BatchEngine::particles(std::uint32_t s) const {
    require_system(s);
    const auto begin = static_cast<std::ptrdiff_t>(offset_[s]);
    const auto end = static_cast<std::ptrdiff_t>(offset_[s + 1]);
    const auto slice = [&](const AlignedVector& from) {
        return AlignedVector(from.begin() + begin, from.begin() + end);
    };
    ParticleState p;
    p.x = slice(x_);
    p.y = slice(y_);
    p.z = slice(z_);
    p.vx = slice(vx_);
    p.vy = slice(vy_);
    p.vz = slice(vz_);
    p.wx = slice(wx_);
    p.wy = slice(wy_);
    p.wz = slice(wz_);
    p.radius_cm = slice(radius_);
    p.mass_g = slice(mass_);
    p.inertia_g_cm2 = slice(inertia_);
    p.fx = slice(fx_);
    p.fy = slice(fy_);
    p.fz = slice(fz_);
    p.tx = slice(tx_);
    p.ty = slice(ty_);
    p.tz = slice(tz_);
    return p;
}

ContactList BatchEngine::contacts(std::uint32_t s) const {
    require_system(s);
    const std::uint32_t parity = static_cast<std::uint32_t>(evaluations_[s] & 1u);
    ContactList out;
    const std::uint32_t begin = offset_[s];
    for (std::uint32_t i = begin; i < offset_[s + 1]; ++i) {
        for (std::uint32_t k = 0; k < slots_; ++k) {
            const std::uint32_t j = partner_[parity][std::size_t{i} * slots_ + k];
            if (j == batch_no_partner) {
                break;
            }
            if (j > i) { // each pair once, from its a side (ascending j: sorted)
                out.push_back({i - begin, j - begin, distance_[parity][std::size_t{i} * slots_ + k],
                               false, 0.0});
            }
        }
    }
    return out;
}

} // namespace dustgrow
