// SPDX-License-Identifier: GPL-3.0-or-later
// The campaign manifest (campaign.md §1) and task identity (§2).
#include "dustgrow/campaign/manifest.hpp"
#include "dustgrow/core/hash.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace dustgrow::campaign {
namespace {

std::string campaign_file(const std::string& name) {
    return std::string(DUSTGROW_SOURCE_DIR) + "/campaigns/" + name;
}

std::string read_text(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    std::ostringstream text;
    text << file.rdbuf();
    return text.str();
}

/// A small valid manifest; `grid` replaces the [grid] body, `rest` is appended.
std::string manifest_text(const std::string& grid = "method = [\"collision\"]\n"
                                                    "distribution = [\"constant\"]\n"
                                                    "temperature_K = [3, 30]\n"
                                                    "n_monomers = [6, 8]\n"
                                                    "replicas = 2\n",
                          const std::string& rest = "") {
    return "[campaign]\nname = \"t\"\nseed = 7\n\n[grid]\n" + grid + rest;
}

Manifest parse(const std::string& text) {
    return parse_manifest(text, "test.toml");
}

/// The ManifestError message parsing `text` throws ("" when it parses).
std::string error_of(const std::string& text) {
    try {
        parse(text);
    } catch (const ManifestError& e) {
        return e.what();
    }
    return "";
}

std::vector<std::uint64_t> ids(const std::vector<Task>& tasks) {
    std::vector<std::uint64_t> out;
    for (const Task& t : tasks) {
        out.push_back(t.id);
    }
    return out;
}

const Task* find_task(const std::vector<Task>& tasks, GrowthMethod method,
                      RadiusDistribution distribution, double temperature_K, std::uint32_t n,
                      std::uint32_t replica) {
    for (const Task& t : tasks) {
        const TaskCoordinates& c = t.coordinates;
        if (c.method == method && c.distribution == distribution &&
            c.temperature_K == temperature_K && c.n_monomers == n && c.replica == replica) {
            return &t;
        }
    }
    return nullptr;
}

TEST(Manifest, DemoParses) {
    const Manifest m = load_manifest(campaign_file("demo.toml"));
    EXPECT_EQ(m.name, "demo");
    EXPECT_EQ(m.seed, 20261212U);
    EXPECT_EQ(m.archive, "demo.h5");
    EXPECT_EQ(m.retries, 5U);
    EXPECT_EQ(m.profile, "paper");
    EXPECT_EQ(m.physics.settle_time_s, 5.0e-5);
    EXPECT_EQ(m.physics.relax_time_s, 5.0e-4);
    EXPECT_EQ(m.physics.h_min_cm, paper_profile().h_min_cm);
    ASSERT_EQ(m.sets.size(), 2U);
    EXPECT_EQ(m.sets[0].origin, "grid");
    EXPECT_EQ(m.sets[1].origin, "extra[1]");
    EXPECT_EQ(m.sets[1].temperatures_K, std::vector<double>{0.0});
    EXPECT_EQ(m.metrics.size(), 8U);
    EXPECT_FALSE(m.trajectory);
    const std::vector<Task> tasks = expand_tasks(m);
    EXPECT_EQ(tasks.size(), 2U * 2U * 3U + 2U * 3U);
    // Order: method, distribution, temperature, N, replica (outermost first).
    EXPECT_EQ(tasks[0].coordinates.temperature_K, 3.0);
    EXPECT_EQ(tasks[1].coordinates.replica, 1U);
    EXPECT_EQ(tasks[3].coordinates.temperature_K, 1000.0);
    EXPECT_EQ(tasks[6].coordinates.distribution, RadiusDistribution::lognormal);
    EXPECT_EQ(tasks[12].coordinates.method, GrowthMethod::sticking);
}

TEST(Manifest, PaperParses) {
    const Manifest m = load_manifest(campaign_file("paper.toml"));
    EXPECT_EQ(m.archive, "paper.h5");
    const std::vector<Task> tasks = expand_tasks(m);
    EXPECT_EQ(tasks.size(), 2U * 6U * 3U * 30U + 2U * 30U);
    EXPECT_EQ(tasks.size(), 1140U);
    const auto sticking = std::count_if(tasks.begin(), tasks.end(), [](const Task& t) {
        return t.coordinates.method == GrowthMethod::sticking;
    });
    EXPECT_EQ(sticking, 60);
    for (const Task& t : tasks) {
        EXPECT_EQ(t.growth.physics.settle_time_s, 5.0e-4);
        EXPECT_EQ(t.growth.physics.relax_time_s, 1.0e-2);
        if (t.coordinates.method == GrowthMethod::sticking) {
            EXPECT_EQ(t.coordinates.temperature_K, 0.0);
            EXPECT_EQ(t.coordinates.n_monomers, 300U);
        }
    }
    const std::vector<std::uint64_t> all = ids(tasks);
    const std::set<std::uint64_t> unique(all.begin(), all.end());
    EXPECT_EQ(unique.size(), tasks.size());
}

TEST(Manifest, PaperProfileHasNoOverrides) {
    const Manifest m = load_manifest(campaign_file("paper.toml"));
    Manifest paper = m;
    paper.physics = paper_profile();
    EXPECT_EQ(campaign_physics_text(m), campaign_physics_text(paper));
}

TEST(Manifest, StickingParses) {
    const Manifest m = load_manifest(campaign_file("sticking.toml"));
    const std::vector<Task> tasks = expand_tasks(m);
    EXPECT_EQ(tasks.size(), 2U * 3U * 30U);
    for (const Task& t : tasks) {
        EXPECT_EQ(t.coordinates.method, GrowthMethod::sticking);
        EXPECT_EQ(t.coordinates.temperature_K, 0.0);
    }
}

TEST(Manifest, EmbeddedDefaultIsTheDemoFile) {
    EXPECT_EQ(std::string(default_manifest_text()), read_text(campaign_file("demo.toml")));
    const Manifest m = default_manifest();
    EXPECT_EQ(m.source, "(embedded demo manifest)");
    EXPECT_EQ(m.text, std::string(default_manifest_text()));
    EXPECT_EQ(ids(expand_tasks(m)), ids(expand_tasks(load_manifest(campaign_file("demo.toml")))));
}

TEST(Manifest, UnknownKeyNamesTheNearestKey) {
    const std::string e = error_of("[campaign]\nname = \"t\"\n[grid]\nmethod = \"collision\"\n"
                                   "distribution = \"constant\"\ntemperture_K = 3\n"
                                   "n_monomers = 6\nreplicas = 1\n");
    EXPECT_NE(e.find("test.toml:6: unknown key 'temperture_K' in [grid]; did you mean "
                     "'temperature_K'?"),
              std::string::npos)
        << e;
    const std::string c = error_of(manifest_text() + "[campaign.x]\n");
    EXPECT_NE(c.find("unknown key 'x' in [campaign]"), std::string::npos) << c;
    const std::string p = error_of(manifest_text() + "[physics]\nhmin_cm = 1e-6\n");
    EXPECT_NE(p.find("unknown key 'hmin_cm' in [physics]; did you mean 'h_min_cm'?"),
              std::string::npos)
        << p;
    const std::string x = error_of(manifest_text() + "[[extra]]\nreplica = 3\n");
    EXPECT_NE(x.find("unknown key 'replica' in extra[1]; did you mean 'replicas'?"),
              std::string::npos)
        << x;
    const std::string k = error_of(manifest_text() + "[metrics]\npoints_fe = 100\n");
    EXPECT_NE(k.find("did you mean 'points_fee'?"), std::string::npos) << k;
}

TEST(Manifest, UnknownTable) {
    const std::string e = error_of(manifest_text() + "\n[grdi]\nreplicas = 3\n");
    EXPECT_NE(e.find("test.toml:12: unknown table [grdi]; did you mean [grid]?"), std::string::npos)
        << e;
    const std::string a = error_of(manifest_text() + "[[extras]]\nreplicas = 3\n");
    EXPECT_NE(a.find("unknown table [[extras]]; did you mean [[extra]]?"), std::string::npos) << a;
    const std::string s = error_of("name = \"t\"\n" + manifest_text());
    EXPECT_NE(s.find("unknown key 'name' at the top level"), std::string::npos) << s;
}

TEST(Manifest, EmptyArrayIsAnEmptyGrid) {
    const std::string e = error_of(manifest_text(
        "method = \"collision\"\ndistribution = []\ntemperature_K = 3\nn_monomers = 6\n"
        "replicas = 1\n"));
    EXPECT_NE(e.find("test.toml:7: grid.distribution = [] is an empty grid"), std::string::npos)
        << e;
    EXPECT_NE(e.find("at least one value"), std::string::npos) << e;
    const std::string m = error_of(manifest_text() + "[metrics]\ncompute = []\n");
    EXPECT_NE(m.find("metrics.compute = [] is an empty grid"), std::string::npos) << m;
}

TEST(Manifest, NegativeTemperature) {
    const std::string e = error_of(manifest_text(
        "method = \"collision\"\ndistribution = \"constant\"\ntemperature_K = [10, -3]\n"
        "n_monomers = 6\nreplicas = 1\n"));
    EXPECT_NE(e.find("grid.temperature_K = -3"), std::string::npos) << e;
    EXPECT_NE(e.find("> 0"), std::string::npos) << e;
    const std::string z = error_of(
        manifest_text("method = \"collision\"\ndistribution = \"constant\"\ntemperature_K = 0.0\n"
                      "n_monomers = 6\nreplicas = 1\n"));
    EXPECT_NE(z.find("grid.temperature_K = 0"), std::string::npos) << z;
    const std::string i = error_of(
        manifest_text("method = \"collision\"\ndistribution = \"constant\"\ntemperature_K = inf\n"
                      "n_monomers = 6\nreplicas = 1\n"));
    EXPECT_NE(i.find("grid.temperature_K = inf"), std::string::npos) << i;
}

TEST(Manifest, ZeroReplicas) {
    const std::string e = error_of(
        manifest_text("method = \"collision\"\ndistribution = \"constant\"\ntemperature_K = 3\n"
                      "n_monomers = 6\nreplicas = 0\n"));
    EXPECT_NE(e.find("test.toml:10: grid.replicas = 0"), std::string::npos) << e;
    EXPECT_NE(e.find("[1, 100000]"), std::string::npos) << e;
    const std::string n = error_of(
        manifest_text("method = \"collision\"\ndistribution = \"constant\"\ntemperature_K = 3\n"
                      "n_monomers = [6, 1]\nreplicas = 1\n"));
    EXPECT_NE(n.find("grid.n_monomers = 1"), std::string::npos) << n;
    EXPECT_NE(n.find("[2, 100000]"), std::string::npos) << n;
    const std::string r = error_of(manifest_text() + "[[extra]]\nreplicas = 100001\n");
    EXPECT_NE(r.find("extra[1].replicas = 100001"), std::string::npos) << r;
}

TEST(Manifest, WrongType) {
    const std::string e = error_of(
        manifest_text("method = \"collision\"\ndistribution = \"constant\"\ntemperature_K = 3\n"
                      "n_monomers = 6\nreplicas = \"three\"\n"));
    EXPECT_NE(e.find("grid.replicas = \"three\" has type string; expected integer"),
              std::string::npos)
        << e;
    const std::string f = error_of(
        manifest_text("method = \"collision\"\ndistribution = \"constant\"\ntemperature_K = 3\n"
                      "n_monomers = 6.5\nreplicas = 1\n"));
    EXPECT_NE(f.find("grid.n_monomers = 6.5 has type float; expected integer"), std::string::npos)
        << f;
    const std::string b = error_of(manifest_text() + "[output]\ntrajectory = 1\n");
    EXPECT_NE(b.find("output.trajectory = 1 has type integer; expected boolean"), std::string::npos)
        << b;
    const std::string p = error_of(manifest_text() + "[physics]\nmu_slide = \"high\"\n");
    EXPECT_NE(p.find("physics.mu_slide = \"high\" has type string; expected float"),
              std::string::npos)
        << p;
    const std::string t = error_of(manifest_text() + "[extra]\nreplicas = 1\n");
    EXPECT_NE(t.find("extra = { replicas = 1 } has type table; expected array of tables"),
              std::string::npos)
        << t;
    const std::string g = error_of("[campaign]\nname = \"t\"\ngrid = 3\n");
    EXPECT_NE(g.find("unknown key 'grid' in [campaign]"), std::string::npos) << g;
    const std::string s = error_of("grid = 3\n[campaign]\nname = \"t\"\n");
    EXPECT_NE(s.find("grid = 3 has type integer; expected table [grid]"), std::string::npos) << s;
}

TEST(Manifest, IntegersAreAcceptedForFloats) {
    const Manifest m = parse(manifest_text() + "[physics]\nstiffness_const = 2000\n");
    EXPECT_EQ(m.physics.stiffness_const, 2000.0);
}

TEST(Manifest, BadEnumerationsAndMetrics) {
    const std::string e = error_of(manifest_text() + "[metrics]\ncompute = [\"anc\", \"p_fe\"]\n");
    EXPECT_NE(e.find("metrics.compute = \"p_fe\" is not allowed"), std::string::npos) << e;
    EXPECT_NE(e.find("anc, fractal_dim"), std::string::npos) << e;
    const std::string d = error_of(manifest_text() + "[metrics]\ncompute = [\"anc\", \"anc\"]\n");
    EXPECT_NE(d.find("metrics.compute lists \"anc\" twice"), std::string::npos) << d;
    const std::string m = error_of(
        manifest_text("method = \"colision\"\ndistribution = \"constant\"\ntemperature_K = 3\n"
                      "n_monomers = 6\nreplicas = 1\n"));
    EXPECT_NE(m.find("grid.method = \"colision\" is not allowed; allowed: collision, sticking; "
                     "did you mean \"collision\"?"),
              std::string::npos)
        << m;
    const std::string p = error_of(manifest_text() + "[physics]\nprofile = \"decco\"\n");
    EXPECT_NE(p.find("physics.profile = \"decco\" is not allowed; allowed: paper"),
              std::string::npos)
        << p;
    const std::string g = error_of(manifest_text() + "[metrics]\ngcs_method = \"pixels\"\n");
    EXPECT_NE(g.find("allowed: exact, grid"), std::string::npos) << g;
}

TEST(Manifest, MetricsAndOptionsAreRead) {
    const Manifest m = parse(manifest_text() + "[metrics]\ncompute = [\"p_gcs\", \"anc\"]\n"
                                               "points_fee = 100\npoints_ch = 16\n"
                                               "gcs_directions = 5\ngcs_method = \"grid\"\n"
                                               "gcs_grid_fraction = 0.01\ninertia = \"centres\"\n"
                                               "mvee_tolerance = 1e-4\ncontact_tolerance = 0\n"
                                               "[output]\ntrajectory = true\n");
    EXPECT_EQ(m.metrics, (std::vector<Metric>{Metric::p_gcs, Metric::anc}));
    EXPECT_EQ(m.metric_options.points_fee, 100U);
    EXPECT_EQ(m.metric_options.points_ch, 16U);
    EXPECT_EQ(m.metric_options.gcs_directions, 5U);
    EXPECT_EQ(m.metric_options.gcs_method, CrossSectionMethod::grid);
    EXPECT_EQ(m.metric_options.gcs_grid_fraction, 0.01);
    EXPECT_EQ(m.metric_options.inertia, InertiaMode::centres);
    EXPECT_EQ(m.metric_options.mvee_tolerance, 1e-4);
    EXPECT_EQ(m.metric_options.contact_tolerance, 0.0);
    EXPECT_TRUE(m.trajectory);
    const std::string text = campaign_physics_text(m);
    EXPECT_NE(text.find("metrics = p_gcs,anc\n"), std::string::npos) << text;
    EXPECT_NE(text.find("gcs_method = grid\n"), std::string::npos) << text;
    EXPECT_NE(text.find("inertia = centres\n"), std::string::npos) << text;
    const std::string v = error_of(manifest_text() + "[metrics]\npoints_fee = 2\n");
    EXPECT_NE(v.find("test.toml:12: metrics.points_fee = 2 is not allowed; allowed: [4, inf)"),
              std::string::npos)
        << v;
    const std::string n = error_of(manifest_text() + "[metrics]\npoints_ch = -5\n");
    EXPECT_NE(n.find("metrics.points_ch = -5"), std::string::npos) << n;
}

TEST(Manifest, CampaignDefaultsAndRanges) {
    const Manifest m = parse("[campaign]\nname = \"x\"\n[grid]\nmethod = \"sticking\"\n"
                             "distribution = \"constant\"\nn_monomers = 4\nreplicas = 1\n");
    EXPECT_EQ(m.seed, 1U);
    EXPECT_EQ(m.archive, "x.h5");
    EXPECT_EQ(m.retries, 5U);
    EXPECT_EQ(m.physics.relax_time_s, paper_profile().relax_time_s);
    EXPECT_EQ(m.metrics.size(), 8U);
    EXPECT_EQ(m.sets[0].temperatures_K, std::vector<double>{0.0});
    EXPECT_NE(error_of("[campaign]\nname = \"\"\n").find("campaign.name = \"\" is not allowed"),
              std::string::npos);
    EXPECT_NE(error_of("[campaign]\nname = \"x\"\nseed = -1\n").find("campaign.seed = -1"),
              std::string::npos);
    EXPECT_NE(error_of("[campaign]\nname = \"x\"\nretries = 101\n").find("[0, 100]"),
              std::string::npos);
    EXPECT_NE(error_of("[grid]\nreplicas = 1\n").find("missing table [campaign]"),
              std::string::npos);
    EXPECT_NE(error_of("[campaign]\nname = \"x\"\n").find("missing table [grid]"),
              std::string::npos);
    const std::string r = error_of(manifest_text("method = \"collision\"\n"));
    EXPECT_NE(r.find("missing key grid.distribution"), std::string::npos) << r;
    const std::string t = error_of(manifest_text(
        "method = [\"sticking\", \"collision\"]\ndistribution = \"constant\"\nn_monomers = 6\n"
        "replicas = 1\n"));
    EXPECT_NE(t.find("test.toml:5: missing key grid.temperature_K"), std::string::npos) << t;
}

TEST(Manifest, SyntaxErrorAndMissingFile) {
    const std::string e = error_of("[campaign]\nname = \"t\"\nseed = = 3\n");
    EXPECT_NE(e.find("test.toml:3: TOML syntax error"), std::string::npos) << e;
    try {
        load_manifest("/nonexistent/dir/none.toml");
        ADD_FAILURE() << "no error";
    } catch (const ManifestError& error) {
        EXPECT_NE(std::string(error.what()).find("/nonexistent/dir/none.toml"), std::string::npos);
    }
    EXPECT_THROW(load_manifest(DUSTGROW_SOURCE_DIR), ManifestError);
}

TEST(Manifest, PhysicsOverrideChangesPhysicsTextAndEveryTaskId) {
    const Manifest base = parse(manifest_text());
    const Manifest changed = parse(manifest_text() + "[physics]\nh_min_cm = 4.0e-6\n");
    EXPECT_EQ(changed.physics.h_min_cm, 4.0e-6);
    EXPECT_NE(campaign_physics_text(base), campaign_physics_text(changed));
    EXPECT_NE(campaign_physics_text(changed).find("h_min_cm = 4e-06\n"), std::string::npos);
    EXPECT_EQ(campaign_physics_text(base).rfind("profile = paper\ndensity_g_cm3 = 2.25\n", 0), 0U);
    const std::vector<Task> a = expand_tasks(base);
    const std::vector<Task> b = expand_tasks(changed);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_NE(a[i].id, b[i].id);
        EXPECT_EQ(a[i].growth.seed, b[i].growth.seed);
    }
    // An out-of-range override names the key, its value and the allowed range.
    const std::string e = error_of(manifest_text() + "[physics]\nmu_slide = -1\n");
    EXPECT_NE(e.find("test.toml:12: physics.mu_slide = -1 is not allowed; allowed: [0, inf)"),
              std::string::npos)
        << e;
    const std::string k = error_of(manifest_text() + "[physics]\nk_out_over_k_in = 1.5\n");
    EXPECT_NE(k.find("physics.k_out_over_k_in = 1.5 is not allowed; allowed: (0, 1]"),
              std::string::npos)
        << k;
    // A metric option changes every task id too.
    const std::vector<Task> c =
        expand_tasks(parse(manifest_text() + "[metrics]\npoints_ch = 32\n"));
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_NE(a[i].id, c[i].id);
    }
}

TEST(Manifest, TaskIdsAreStable) {
    const std::vector<Task> a = expand_tasks(parse(manifest_text()));
    const std::vector<Task> b = expand_tasks(parse(manifest_text()));
    EXPECT_EQ(ids(a), ids(b));
    ASSERT_EQ(a.size(), 2U * 2U * 2U);
    const auto C = GrowthMethod::collision;
    const auto K = RadiusDistribution::constant;
    const Task* r0 = find_task(a, C, K, 3.0, 6, 0);
    const Task* r1 = find_task(a, C, K, 3.0, 6, 1);
    const Task* n8 = find_task(a, C, K, 3.0, 8, 0);
    const Task* t30 = find_task(a, C, K, 30.0, 6, 0);
    ASSERT_TRUE(r0 && r1 && n8 && t30);
    // Different replica: different id and seed.
    EXPECT_NE(r0->id, r1->id);
    EXPECT_NE(r0->growth.seed, r1->growth.seed);
    // Same replica, different N or T: the same seed, a different id.
    EXPECT_EQ(r0->growth.seed, n8->growth.seed);
    EXPECT_NE(r0->id, n8->id);
    EXPECT_EQ(r0->growth.seed, t30->growth.seed);
    EXPECT_NE(r0->id, t30->id);
    // The seed is the documented hash of (campaign seed, replica).
    EXPECT_EQ(r1->growth.seed,
              stable_hash64("dustgrow task seed\ncampaign_seed = 7\nreplica = 1\n"));
    EXPECT_EQ(r1->metric_options.seed, r1->growth.seed);
    EXPECT_EQ(r0->id, stable_hash64(canonical_text(*r0)));
    // Another campaign seed: other seeds, other ids.
    std::string text = manifest_text();
    text.replace(text.find("seed = 7"), 8, "seed = 8");
    const std::vector<Task> c = expand_tasks(parse(text));
    EXPECT_NE(c[0].growth.seed, a[0].growth.seed);
    EXPECT_NE(c[0].id, a[0].id);
    // Comments, key order and the source do not matter.
    const std::vector<Task> d = expand_tasks(parse_manifest(
        "# comment\n[grid]\nreplicas = 2\nn_monomers = [6, 8]\ntemperature_K = [3.0, 30]\n"
        "distribution = \"constant\"\nmethod = \"collision\"\n[campaign]\nseed = 7\nname = \"u\"\n",
        "other.toml"));
    EXPECT_EQ(ids(a), ids(d));
}

TEST(Manifest, ExtraInheritsGridKeys) {
    const Manifest m = parse(manifest_text() + "[[extra]]\ndistribution = \"lognormal\"\n"
                                               "[[extra]]\nn_monomers = 10\nreplicas = 1\n");
    ASSERT_EQ(m.sets.size(), 3U);
    const TaskSet& e1 = m.sets[1];
    EXPECT_EQ(e1.origin, "extra[1]");
    EXPECT_EQ(e1.methods, std::vector<GrowthMethod>{GrowthMethod::collision});
    EXPECT_EQ(e1.distributions, std::vector<RadiusDistribution>{RadiusDistribution::lognormal});
    EXPECT_EQ(e1.temperatures_K, (std::vector<double>{3.0, 30.0}));
    EXPECT_EQ(e1.n_monomers, (std::vector<std::uint32_t>{6, 8}));
    EXPECT_EQ(e1.replicas, 2U);
    const TaskSet& e2 = m.sets[2];
    EXPECT_EQ(e2.origin, "extra[2]");
    EXPECT_EQ(e2.distributions, std::vector<RadiusDistribution>{RadiusDistribution::constant});
    EXPECT_EQ(e2.n_monomers, std::vector<std::uint32_t>{10});
    EXPECT_EQ(e2.replicas, 1U);
    EXPECT_EQ(expand_tasks(m).size(), 8U + 8U + 2U);
}

TEST(Manifest, StickingExtraWithoutTemperatureGetsZero) {
    const Manifest m =
        parse(manifest_text() + "[[extra]]\nmethod = \"sticking\"\n"
                                "[[extra]]\nmethod = [\"sticking\", \"collision\"]\nreplicas = 1\n"
                                "n_monomers = 5\n");
    EXPECT_EQ(m.sets[1].temperatures_K, std::vector<double>{0.0});
    EXPECT_EQ(m.sets[2].temperatures_K, (std::vector<double>{3.0, 30.0}));
    const std::vector<Task> tasks = expand_tasks(m);
    const Task* s =
        find_task(tasks, GrowthMethod::sticking, RadiusDistribution::constant, 0.0, 6, 1);
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(s->growth.method, GrowthMethod::sticking);
    EXPECT_EQ(s->growth.temperature_K, 1.0); // placeholder: sticking does not use it
    EXPECT_TRUE(s->growth.relax);
    EXPECT_NE(canonical_text(*s).find("coordinate_temperature_K = 0\n"), std::string::npos);
    EXPECT_NE(find_task(tasks, GrowthMethod::sticking, RadiusDistribution::constant, 30.0, 5, 0),
              nullptr);
    EXPECT_EQ(tasks.size(), 8U + 2U * 2U + 2U * 2U);
    // A collision extra cannot inherit temperatures a sticking [grid] lacks.
    const std::string e = error_of(manifest_text("method = \"sticking\"\ndistribution = "
                                                 "\"constant\"\nn_monomers = 6\nreplicas = 1\n",
                                                 "[[extra]]\nmethod = \"collision\"\n"));
    EXPECT_NE(e.find("test.toml:10: missing key extra[1].temperature_K"), std::string::npos) << e;
}

TEST(Manifest, DuplicatesAreRemoved) {
    const Manifest once = parse(manifest_text());
    const Manifest twice = parse(manifest_text() + "[[extra]]\nn_monomers = [8, 12]\n");
    const std::vector<Task> a = expand_tasks(once);
    const std::vector<Task> b = expand_tasks(twice);
    // The extra repeats N = 8 of the grid: only N = 12 is new.
    EXPECT_EQ(b.size(), a.size() + 2U * 2U);
    const std::vector<std::uint64_t> b_ids = ids(b);
    const std::vector<std::uint64_t> prefix(b_ids.begin(),
                                            b_ids.begin() + static_cast<long>(a.size()));
    EXPECT_EQ(prefix, ids(a));
    const std::set<std::uint64_t> unique(b_ids.begin(), b_ids.end());
    EXPECT_EQ(unique.size(), b.size());
    // Repeated values within one set too.
    EXPECT_EQ(expand_tasks(parse(manifest_text("method = \"collision\"\ndistribution = "
                                               "[\"constant\", \"constant\"]\ntemperature_K = 3\n"
                                               "n_monomers = 6\nreplicas = 2\n")))
                  .size(),
              2U);
}

TEST(Task, CanonicalTextAndCost) {
    const PhysicsParameters physics = paper_profile();
    const std::vector<Metric> metrics = {Metric::anc, Metric::p_fee};
    const Task t = make_task({GrowthMethod::collision, RadiusDistribution::lognormal, 30.0, 10, 4},
                             physics, 5, metrics, MetricOptions{});
    const std::string text = canonical_text(t);
    EXPECT_EQ(text.rfind(canonical_text(t.growth), 0), 0U);
    EXPECT_NE(text.find("\nseed = " + std::to_string(t.growth.seed) +
                        "\nreplica = 4\n"
                        "coordinate_temperature_K = 30\nmetrics = anc,p_fee\npoints_fee = 8192\n"),
              std::string::npos)
        << text;
    EXPECT_EQ(canonical_text(MetricOptions{}),
              "points_fee = 8192\npoints_ch = 64\ngcs_directions = 30\ngcs_method = exact\n"
              "gcs_grid_fraction = 0.0055\ninertia = shen\nmvee_tolerance = 1e-06\n"
              "contact_tolerance = 1e-05\n");
    MetricOptions other_seed;
    other_seed.seed = 99;
    EXPECT_EQ(canonical_text(other_seed), canonical_text(MetricOptions{}));
    EXPECT_EQ(t.id, stable_hash64(text));
    EXPECT_EQ(task_id_text(0x00ab'cdef'0123'4567ULL), "00abcdef01234567");
    EXPECT_EQ(task_id_text(t.id).size(), 16U);
    // Metric order is part of the identity.
    const Task reordered =
        make_task(t.coordinates, physics, 5, {Metric::p_fee, Metric::anc}, MetricOptions{});
    EXPECT_NE(reordered.id, t.id);
    // Costs: N³ (× 1.3 lognormal) by collision, 0.05 N² by sticking.
    EXPECT_DOUBLE_EQ(t.expected_cost, 1300.0);
    const Task c = make_task({GrowthMethod::collision, RadiusDistribution::constant, 30.0, 10, 4},
                             physics, 5, metrics, MetricOptions{});
    EXPECT_DOUBLE_EQ(c.expected_cost, 1000.0);
    const Task s = make_task({GrowthMethod::sticking, RadiusDistribution::constant, 0.0, 10, 4},
                             physics, 5, metrics, MetricOptions{});
    EXPECT_DOUBLE_EQ(s.expected_cost, 5.0);
    // Invalid parameters throw InputError; a collision task needs T > 0.
    EXPECT_THROW(make_task({GrowthMethod::collision, RadiusDistribution::constant, 0.0, 10, 0},
                           physics, 5, metrics, MetricOptions{}),
                 InputError);
    MetricOptions bad;
    bad.points_fee = 1;
    EXPECT_THROW(make_task(c.coordinates, physics, 5, metrics, bad), InputError);
}

} // namespace
} // namespace dustgrow::campaign

namespace dustgrow::campaign {
namespace {

TEST(ManifestProfiles, FastSetsTheKnobsAndExplicitKeysWin) {
    const Manifest fast = parse(manifest_text() + "\n[physics]\nprofile = \"fast\"\n");
    EXPECT_EQ(fast.profile, "fast");
    EXPECT_GT(fast.physics.settle_energy_fraction, 0.0);
    EXPECT_GT(fast.physics.vdw_cutoff_radii, 0.0);
    const Manifest custom =
        parse(manifest_text() + "\n[physics]\nprofile = \"fast\"\nvdw_cutoff_radii = 10\n");
    EXPECT_EQ(custom.profile, "custom");
    EXPECT_EQ(custom.physics.vdw_cutoff_radii, 10.0);
    const Manifest paper = parse(manifest_text());
    EXPECT_EQ(paper.profile, "paper");
    // The profile is part of what the archive records and checks.
    EXPECT_NE(campaign_physics_text(fast), campaign_physics_text(paper));
    EXPECT_NE(error_of(manifest_text() + "\n[physics]\nprofile = \"quick\"\n").find("quick"),
              std::string::npos);
    EXPECT_NE(error_of(manifest_text() + "\n[physics]\nvdw_cutoff_radii = 0.5\n")
                  .find("physics.vdw_cutoff_radii = 0.5 is not allowed"),
              std::string::npos);
    // Tasks of a fast campaign have other identities than a paper one's.
    EXPECT_NE(ids(expand_tasks(fast)), ids(expand_tasks(paper)));
}

// The engine (issue 17) is a campaign-wide [physics] key: it enters the
// physics text and every task id, never the seeds or the draws; absent, the
// text is what it was before the key existed.
TEST(ManifestPhysics, TheEngineIsCampaignWideAndInTheIdentity) {
    const Manifest cpu = parse(manifest_text());
    EXPECT_EQ(cpu.physics.engine, Engine::cpu);
    EXPECT_EQ(campaign_physics_text(cpu).find("engine"), std::string::npos);
    const Manifest batched = parse(manifest_text() + "[physics]\nengine = \"batched\"\n");
    EXPECT_EQ(batched.physics.engine, Engine::batched);
    EXPECT_NE(campaign_physics_text(batched).find("\nengine = batched\n"), std::string::npos);
    const std::vector<Task> a = expand_tasks(cpu);
    const std::vector<Task> b = expand_tasks(batched);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_NE(a[i].id, b[i].id);
        EXPECT_EQ(b[i].growth.physics.engine, Engine::batched);
        EXPECT_EQ(draw_identity(a[i].growth), draw_identity(b[i].growth));
    }
    const std::string e = error_of(manifest_text() + "[physics]\nengine = \"gpu\"\n");
    EXPECT_NE(e.find("physics.engine"), std::string::npos) << e;
    EXPECT_NE(e.find("batched"), std::string::npos) << e;
}

// The hysteresis switch (physics.md §3.2) is a [physics] key; it and the model
// revision enter the physics text (so archives of another switch or revision
// are refused) and every task id, but not the seeds, and not the draws.
TEST(ManifestPhysics, HysteresisAndModelRevision) {
    const Manifest clamped = parse(manifest_text());
    EXPECT_EQ(clamped.physics.hysteresis, Hysteresis::clamped);
    const std::string text = campaign_physics_text(clamped);
    EXPECT_NE(text.find("\nmodel_revision = 2\nhysteresis = clamped\n"), std::string::npos) << text;
    const Manifest literal = parse(manifest_text() + "[physics]\nhysteresis = \"literal\"\n");
    EXPECT_EQ(literal.physics.hysteresis, Hysteresis::literal);
    EXPECT_EQ(literal.profile, "paper"); // a model option, not a knob
    EXPECT_NE(campaign_physics_text(literal).find("hysteresis = literal\n"), std::string::npos);
    const std::vector<Task> a = expand_tasks(clamped);
    const std::vector<Task> b = expand_tasks(literal);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_NE(a[i].id, b[i].id);
        EXPECT_EQ(a[i].growth.seed, b[i].growth.seed);
        EXPECT_EQ(draw_identity(a[i].growth), draw_identity(b[i].growth));
    }
    const std::string e = error_of(manifest_text() + "[physics]\nhysteresis = \"chatter\"\n");
    EXPECT_NE(e.find("physics.hysteresis"), std::string::npos) << e;
    EXPECT_NE(e.find("literal"), std::string::npos) << e;
    // The coordinated friction: another model option, the same draws.
    const Manifest coordinated = parse(manifest_text() + "[physics]\nfriction = \"coordinated\"\n");
    EXPECT_EQ(coordinated.physics.friction, Friction::coordinated);
    EXPECT_EQ(coordinated.profile, "paper");
    EXPECT_NE(campaign_physics_text(coordinated).find("friction = coordinated\n"),
              std::string::npos);
    const std::vector<Task> shared = expand_tasks(coordinated);
    ASSERT_EQ(shared.size(), a.size());
    EXPECT_NE(shared[0].id, a[0].id);
    EXPECT_EQ(draw_identity(shared[0].growth), draw_identity(a[0].growth));
    // Both engines have it: a task of each, the engine in the identity.
    const Manifest batched =
        parse(manifest_text() + "[physics]\nfriction = \"coordinated\"\nengine = \"batched\"\n");
    EXPECT_EQ(batched.physics.friction, Friction::coordinated);
    EXPECT_EQ(batched.physics.engine, Engine::batched);
    EXPECT_NE(expand_tasks(batched)[0].id, shared[0].id);
    // The stored text of a first-wave campaign lacks the model lines: the
    // difference names both revisions.
    std::string first_wave = text;
    first_wave.erase(first_wave.find("model_revision = 2\n"),
                     std::string("model_revision = 2\nhysteresis = clamped\n").size());
    const std::string difference = parameter_difference(first_wave, text);
    EXPECT_NE(difference.find("model revision 1"), std::string::npos) << difference;
    EXPECT_NE(difference.find("model revision 2"), std::string::npos) << difference;
}

} // namespace
// [output] trajectory_replicas limits the trajectory to the first replicas of
// every set (what campaign report measures frame by frame), and is refused
// without trajectory = true or outside its range, naming the key.
TEST(Manifest, TrajectoryForTheFirstReplicasOnly) {
    const Manifest m =
        parse(manifest_text() + "[output]\ntrajectory = true\ntrajectory_replicas = 1\n");
    EXPECT_TRUE(m.records_trajectory(0));
    EXPECT_FALSE(m.records_trajectory(1));
    const Manifest all = parse(manifest_text() + "[output]\ntrajectory = true\n");
    EXPECT_TRUE(all.records_trajectory(0));
    EXPECT_TRUE(all.records_trajectory(1));
    EXPECT_FALSE(parse(manifest_text()).records_trajectory(0));
    const std::string alone = error_of(manifest_text() + "[output]\ntrajectory_replicas = 2\n");
    EXPECT_NE(alone.find("output.trajectory_replicas = 2 needs output.trajectory = true"),
              std::string::npos)
        << alone;
    const std::string zero =
        error_of(manifest_text() + "[output]\ntrajectory = true\ntrajectory_replicas = 0\n");
    EXPECT_NE(zero.find("output.trajectory_replicas"), std::string::npos) << zero;
    EXPECT_NE(zero.find("[1, 100000]"), std::string::npos) << zero;
}

} // namespace dustgrow::campaign
