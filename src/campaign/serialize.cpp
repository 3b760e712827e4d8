// SPDX-License-Identifier: GPL-3.0-or-later
#include "dustgrow/campaign/serialize.hpp"

namespace dustgrow::campaign {

namespace {

void encode_group(ByteWriter& out, const GroupKey& g) {
    out.u8(static_cast<std::uint8_t>(g.method));
    out.u8(static_cast<std::uint8_t>(g.distribution));
    out.u32(g.n_monomers);
    out.f64(g.temperature_K);
}

GroupKey decode_group(ByteReader& in) {
    GroupKey g;
    g.method = static_cast<GrowthMethod>(in.u8());
    g.distribution = static_cast<RadiusDistribution>(in.u8());
    g.n_monomers = in.u32();
    g.temperature_K = in.f64();
    return g;
}

Metric decode_metric(ByteReader& in) {
    const std::uint8_t code = in.u8();
    if (code >= std::size(all_metrics)) {
        throw Error("corrupt record (metric code " + std::to_string(code) + ")");
    }
    return static_cast<Metric>(code);
}

} // namespace

void encode(ByteWriter& out, const TaskResult& r) {
    out.u64(r.task_id);
    out.boolean(r.failed);
    out.str(r.failure_reason);
    out.doubles(r.positions_cm);
    out.doubles(r.radii_cm);
    out.u32(static_cast<std::uint32_t>(r.metrics.size()));
    for (const MetricValue& m : r.metrics) {
        out.u8(static_cast<std::uint8_t>(m.metric));
        out.optional_f64(m.value);
        out.str(m.reason);
        out.optional_f64(m.radius_cm);
    }
    out.u32(r.collisions);
    out.u64(r.misses);
    out.u64(r.ejections);
    out.u64(r.dt_retries);
    out.u64(r.steps);
    out.f64(r.growth_wall_s);
    out.f64(r.metrics_wall_s);
    out.u32(r.stalls);
    out.u32(r.resumes);
    out.u64(r.trajectory.size());
    for (const Snapshot& s : r.trajectory) {
        out.u32(s.collision);
        out.doubles(s.positions_cm);
        out.doubles(s.radii_cm);
    }
    out.u64(r.retried_steps);
    out.u64(r.discarded_steps);
    // Appended after the second format's first records: absent (the record
    // ends before it) means 0, and older code reading a newer record ignores it.
    out.u64(r.rigid_approach_steps);
}

TaskResult decode_task_result(ByteReader& in, RecordFormat format) {
    TaskResult r;
    r.task_id = in.u64();
    r.failed = in.boolean();
    r.failure_reason = in.str();
    r.positions_cm = in.doubles();
    r.radii_cm = in.doubles();
    const std::uint32_t metrics = in.u32();
    for (std::uint32_t i = 0; i < metrics; ++i) {
        MetricValue m;
        m.metric = decode_metric(in);
        m.value = in.optional_f64();
        m.reason = in.str();
        m.radius_cm = in.optional_f64();
        r.metrics.push_back(std::move(m));
    }
    r.collisions = in.u32();
    r.misses = in.u64();
    r.ejections = in.u64();
    r.dt_retries = in.u64();
    r.steps = in.u64();
    r.growth_wall_s = in.f64();
    r.metrics_wall_s = in.f64();
    r.stalls = in.u32();
    r.resumes = in.u32();
    const std::uint64_t frames = in.u64();
    for (std::uint64_t i = 0; i < frames; ++i) {
        Snapshot s;
        s.collision = in.u32();
        s.positions_cm = in.doubles();
        s.radii_cm = in.doubles();
        r.trajectory.push_back(std::move(s));
    }
    if (format == RecordFormat::current) {
        r.retried_steps = in.u64();
        r.discarded_steps = in.u64();
        if (!in.at_end()) {
            r.rigid_approach_steps = in.u64();
        }
    }
    return r;
}

void encode(ByteWriter& out, const TaskRecord& t) {
    const TaskCoordinates& c = t.coordinates;
    out.u8(static_cast<std::uint8_t>(c.method));
    out.u8(static_cast<std::uint8_t>(c.distribution));
    out.f64(c.temperature_K);
    out.u32(c.n_monomers);
    out.u32(c.replica);
    out.u64(t.seed);
    out.str(t.parameters_text);
    encode(out, t.result);
}

TaskRecord decode_task_record(ByteReader& in, RecordFormat format) {
    TaskRecord t;
    TaskCoordinates& c = t.coordinates;
    c.method = static_cast<GrowthMethod>(in.u8());
    c.distribution = static_cast<RadiusDistribution>(in.u8());
    c.temperature_K = in.f64();
    c.n_monomers = in.u32();
    c.replica = in.u32();
    t.seed = in.u64();
    t.parameters_text = in.str();
    t.result = decode_task_result(in, format);
    return t;
}

void encode(ByteWriter& out, const TaskMetrics& t) {
    out.u64(t.task_id);
    encode_group(out, t.group);
    out.u32(static_cast<std::uint32_t>(t.values.size()));
    for (const auto& [metric, value] : t.values) {
        out.u8(static_cast<std::uint8_t>(metric));
        out.f64(value);
    }
    out.u32(static_cast<std::uint32_t>(t.undefined.size()));
    for (const Metric metric : t.undefined) {
        out.u8(static_cast<std::uint8_t>(metric));
    }
}

TaskMetrics decode_task_metrics(ByteReader& in) {
    TaskMetrics t;
    t.task_id = in.u64();
    t.group = decode_group(in);
    const std::uint32_t values = in.u32();
    for (std::uint32_t i = 0; i < values; ++i) {
        const Metric metric = decode_metric(in);
        t.values.emplace_back(metric, in.f64());
    }
    const std::uint32_t undefined = in.u32();
    for (std::uint32_t i = 0; i < undefined; ++i) {
        t.undefined.push_back(decode_metric(in));
    }
    return t;
}

void encode(ByteWriter& out, const Summary& s) {
    out.u64(s.tasks);
    out.u64(s.groups.size());
    for (const GroupStatistic& g : s.groups) {
        encode_group(out, g.group);
        out.u8(static_cast<std::uint8_t>(g.metric));
        out.u64(g.n);
        out.u64(g.n_undefined);
        out.f64(g.mean);
        out.optional_f64(g.sd);
        out.optional_f64(g.se);
    }
    out.u64(s.slopes.size());
    for (const TemperatureSlope& t : s.slopes) {
        encode_group(out, {t.method, t.distribution, t.n_monomers, 0.0});
        out.u8(static_cast<std::uint8_t>(t.metric));
        out.u64(t.temperatures);
        out.optional_f64(t.slope);
        out.optional_f64(t.uncertainty);
    }
    out.u64(s.ratios.size());
    for (const DistributionRatio& r : s.ratios) {
        encode_group(out, {r.method, RadiusDistribution::constant, r.n_monomers, r.temperature_K});
        out.u8(static_cast<std::uint8_t>(r.metric));
        out.optional_f64(r.ratio);
        out.optional_f64(r.uncertainty);
    }
}

Summary decode_summary(ByteReader& in) {
    Summary s;
    s.tasks = in.u64();
    const std::uint64_t groups = in.u64();
    for (std::uint64_t i = 0; i < groups; ++i) {
        GroupStatistic g;
        g.group = decode_group(in);
        g.metric = decode_metric(in);
        g.n = in.u64();
        g.n_undefined = in.u64();
        g.mean = in.f64();
        g.sd = in.optional_f64();
        g.se = in.optional_f64();
        s.groups.push_back(g);
    }
    const std::uint64_t slopes = in.u64();
    for (std::uint64_t i = 0; i < slopes; ++i) {
        TemperatureSlope t;
        const GroupKey k = decode_group(in);
        t.method = k.method;
        t.distribution = k.distribution;
        t.n_monomers = k.n_monomers;
        t.metric = decode_metric(in);
        t.temperatures = in.u64();
        t.slope = in.optional_f64();
        t.uncertainty = in.optional_f64();
        s.slopes.push_back(t);
    }
    const std::uint64_t ratios = in.u64();
    for (std::uint64_t i = 0; i < ratios; ++i) {
        DistributionRatio r;
        const GroupKey k = decode_group(in);
        r.method = k.method;
        r.n_monomers = k.n_monomers;
        r.temperature_K = k.temperature_K;
        r.metric = decode_metric(in);
        r.ratio = in.optional_f64();
        r.uncertainty = in.optional_f64();
        s.ratios.push_back(r);
    }
    return s;
}

TaskMetrics task_metrics(const TaskResult& result, const GroupKey& group) {
    TaskMetrics t;
    t.task_id = result.task_id;
    t.group = group;
    for (const MetricValue& m : result.metrics) {
        if (m.value) {
            t.values.emplace_back(m.metric, *m.value);
        } else {
            t.undefined.push_back(m.metric);
        }
    }
    return t;
}

} // namespace dustgrow::campaign
