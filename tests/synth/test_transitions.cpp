// Issue 12: transitions that never pop, the exact optimum of E, the oracle of
// the constraint error, short clips. Everything is built in the test (the
// built-in flag sample, tiny hand-made graphs): nothing skips on a fresh clone.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>

#include <nlohmann/json.hpp>

#include "base/file_util.h"
#include "compare/compare.h"
#include "io/mesh_anim.h"
#include "pipeline/pipeline.h"
#include "synthesis/plan.h"
#include "synthesis/synthesis.h"
#include "test_util.h"

namespace {

using namespace synth;
using bltest::TempDir;
using Method = SynthesisOptions::Method;
namespace fs = std::filesystem;

// A 5-frame loop with a few transitions, static positions (so every blend
// fits) and a distinct arrow per frame.
struct Tiny {
    MeshAnimation anim;
    TemplateMotion tm;
};

// jumps_seed 0: the transitions below; else 0 to 2 random ones per frame.
std::unique_ptr<Tiny> make_tiny(uint64_t jumps_seed = 0) {
    auto t = std::make_unique<Tiny>();
    MeshAnimation& a = t->anim;
    a.num_vertices = 3;
    a.num_frames = 5;
    a.source_name = "tiny";
    a.triangles.push_back({0, 1, 2});
    a.positions.assign(size_t(a.num_frames) * 9, 0.0f);
    for (int f = 0; f < a.num_frames; ++f) {
        a.positions[size_t(f) * 9 + 3] = 1.0f;
        a.positions[size_t(f) * 9 + 7] = 1.0f;
        float ang = 1.3f * float(f);
        a.metadata.push_back({0.8f * std::cos(ang), 0.0f, 0.8f * std::sin(ang)});
    }
    Layer L;
    L.num_frames = 5;
    L.loops = true;
    L.frame_step_cost = 1.0f;
    L.out.resize(5);
    for (int p = 0; p + 1 < 5; ++p) L.out[size_t(p)].push_back({p + 1, 0.0f, 0});
    L.out[4].push_back({0, 0.0f, 0});  // the loop's wrap
    if (jumps_seed == 0) {
        L.out[0].push_back({3, 1.0f, 1});  // transitions
        L.out[2].push_back({0, 2.0f, 1});
        L.out[3].push_back({1, 0.5f, 1});
        L.out[4].push_back({2, 0.25f, 1});
    } else {
        uint64_t x = jumps_seed * 0x9E3779B97F4A7C15ull;
        auto next = [&x](uint32_t below) {
            x = x * 6364136223846793005ull + 1442695040888963407ull;
            return uint32_t(x >> 33) % below;
        };
        for (int p = 0; p < 5; ++p)
            for (uint32_t j = next(3); j > 0; --j) {
                const int to = int(next(5));
                bool have = to == (p + 1) % 5;  // the natural step, or the wrap's
                for (const LayerEdge& e : L.out[size_t(p)]) have = have || e.to == to;
                if (have) continue;  // a layer holds one edge per pair
                L.out[size_t(p)].push_back({to, 0.1f * float(next(21)), 1});
            }
    }
    t->tm.anim = &a;
    t->tm.whole = L;
    t->tm.metadata = a.metadata;
    t->tm.layers.push_back(L);
    t->tm.group_of_vertex.assign(3, 0);
    return t;
}

// Every walk from `start` by brute force, under the search's rules: a jump
// (any step but p → p+1) only once the piece has played m frames (the first
// piece counts as played).
float brute_force_optimum(const TemplateMotion& tm, const std::vector<Vec3f>& target, int start,
                          const SynthesisOptions& o, int m) {
    const Layer& L = tm.whole;
    const int T = int(target.size());
    auto node = [&](int q, int t) {
        const Vec3f& c = tm.anim->metadata[size_t(q)];
        const Vec3f& h = target[size_t(t)];
        return o.alpha *
               std::sqrt((c[0] - h[0]) * (c[0] - h[0]) + (c[1] - h[1]) * (c[1] - h[1]) + (c[2] - h[2]) * (c[2] - h[2]));
    };
    float best = std::numeric_limits<float>::infinity();
    std::function<void(int, int, int, float)> go = [&](int t, int p, int age, float e) {
        if (t == T) {
            best = std::min(best, e);
            return;
        }
        for (const LayerEdge& edge : L.out[size_t(p)]) {
            bool jump = edge.to != p + 1;
            if (jump && age < m) continue;
            float c = jump ? edge.cost / L.frame_step_cost + o.beta : 0.0f;
            go(t + 1, edge.to, jump ? 1 : std::min(m, age + 1), e + c + node(edge.to, t));
        }
    };
    go(1, start, m, node(start, 0));
    return best;
}

TEST(Transitions, ExactDpMatchesBruteForceOnATinyGraph) {
    auto tiny = make_tiny();
    for (int m : {1, 2, 3}) {
        for (uint64_t seed : {1u, 2u, 3u}) {
            SynthesisOptions o;
            o.method = Method::traditional;
            o.frames = 9;
            o.min_piece = m;
            o.beta = 0.3f;
            std::vector<Vec3f> target;
            uint64_t x = seed * 0x9E3779B97F4A7C15ull;
            for (int t = 0; t < o.frames; ++t) {
                x = x * 6364136223846793005ull + 1442695040888963407ull;
                float ang = float(x >> 40) / float(1 << 24) * 6.2831853f;
                target.push_back({0.7f * std::cos(ang), 0.0f, 0.7f * std::sin(ang)});
            }
            WalkOptimum opt = optimal_walk(tiny->tm, 0, target, 0, o);
            float brute = brute_force_optimum(tiny->tm, target, 0, o, m);
            ASSERT_TRUE(std::isfinite(brute));
            EXPECT_NEAR(opt.energy, brute, 1e-4f) << "m " << m << " seed " << seed;
            EXPECT_NEAR(walk_energy(tiny->tm, 0, target, opt.walk, o), opt.energy, 1e-4f) << "the walk it returns";
            EXPECT_EQ(opt.walk[0], 0);
        }
    }
}

// The synthesis' own whole-output search (the exact pass: a young piece's
// natural steps as one shifted array, jumps pulled per landing frame) finds
// the brute-force optimum from the start it chose, for every minimum piece.
TEST(Transitions, SynthesisSearchReachesTheBruteForceOptimum) {
    auto tiny = make_tiny();
    std::vector<TemplateMotion> tms = {tiny->tm};
    for (int m : {1, 2, 3}) {
        for (uint64_t seed : {4u, 5u, 6u, 7u}) {
            SynthesisOptions o;
            o.method = Method::traditional;
            o.frames = 10;
            o.min_piece = m;
            o.beta = 0.3f;
            o.good_enough = 0.0f;  // search every walk, however good the greedy one
            std::vector<InstanceRequest> req(1);
            req[0].seed = seed;
            uint64_t x = seed * 0x9E3779B97F4A7C15ull;
            for (int t = 0; t < o.frames; ++t) {
                x = x * 6364136223846793005ull + 1442695040888963407ull;
                float ang = float(x >> 40) / float(1 << 24) * 6.2831853f;
                req[0].target.push_back({0.7f * std::cos(ang), 0.0f, 0.7f * std::sin(ang)});
            }
            Plan plan = synthesize(tms, req, o);
            std::vector<int32_t> walk = plan_walk(plan, 0, 0);
            float brute = brute_force_optimum(tiny->tm, req[0].target, walk[0], o, m);
            ASSERT_TRUE(std::isfinite(brute));
            EXPECT_NEAR(walk_energy(tiny->tm, 0, req[0].target, walk, o), brute, 1e-4f)
                << "m " << m << " seed " << seed;
        }
    }
}

// The search keeps a walk without the exact pass where a bound shows no walk
// beats it (search_whole, no_walk_beats). Targets that the walk playing on
// from the start fits exactly (the bound holds), fits but for a little noise
// (it may or may not), or fits but for one frame that a jump would suit: in
// every case the walk the synthesis keeps is the exact optimum (the checks'
// own DP, optimal_walk; brute force agrees with it on the fixed graph above).
TEST(Transitions, SearchKeepsAWalkUnsearchedOnlyWhereItIsOptimal) {
    int cases = 0;
    for (uint64_t graph = 0; graph < 16; ++graph) {
        auto tiny = make_tiny(graph);
        std::vector<TemplateMotion> tms = {tiny->tm};
        const std::vector<Vec3f>& arrows = tiny->anim.metadata;
        for (int m : {1, 2, 3})
            for (int kind = 0; kind < 3; ++kind)
                for (uint64_t seed = 1; seed <= 8; ++seed) {
                    SynthesisOptions o;
                    o.method = Method::traditional;
                    o.frames = 11;
                    o.min_piece = m;
                    o.beta = kind == 2 ? 0.05f : 0.3f;
                    o.good_enough = 0.0f;
                    std::vector<InstanceRequest> req(1);
                    req[0].seed = seed;
                    uint64_t x = seed * 0x9E3779B97F4A7C15ull + uint64_t(kind);
                    auto noise = [&x]() {
                        x = x * 6364136223846793005ull + 1442695040888963407ull;
                        return float(x >> 40) / float(1 << 24) - 0.5f;
                    };
                    const int from = int(seed % 5), odd = 3 + int(seed % 6);
                    for (int t = 0; t < o.frames; ++t) {
                        Vec3f a = arrows[size_t((from + t) % 5)];
                        if (kind == 1)
                            for (float& c : a) c += 0.2f * noise();
                        if (kind == 2 && t == odd) a = arrows[size_t((from + t + 2) % 5)];
                        req[0].target.push_back(a);
                    }
                    Plan plan = synthesize(tms, req, o);
                    std::vector<int32_t> walk = plan_walk(plan, 0, 0);
                    const WalkOptimum opt = optimal_walk(tiny->tm, 0, req[0].target, walk[0], o);
                    ASSERT_TRUE(std::isfinite(opt.energy));
                    EXPECT_NEAR(walk_energy(tiny->tm, 0, req[0].target, walk, o), opt.energy, 1e-4f)
                        << "graph " << graph << " m " << m << " kind " << kind << " seed " << seed;
                    ++cases;
                }
    }
    EXPECT_EQ(cases, 16 * 72);
}

// The bound itself (walk_proven_optimal), against the exact DP on random tiny
// graphs and targets: it never proves a walk optimal that another beats, and
// it proves a good share of the optima. Targets: the source played on (with
// noise or without), or the arrows of a random walk with jumps, which that
// walk fits exactly but whose jumps may cost more than they fit. The walks
// tried: the exact optimum, that random walk, the optimum with one piece of
// m frames put elsewhere, and the optimum up to a random frame with a random
// walk after it (near misses a loose bound would pass).
TEST(Transitions, BoundProvesOnlyOptimalWalksOptimal) {
    int optima = 0, proven_optima = 0, proven_others = 0;
    for (uint64_t graph = 1; graph <= 24; ++graph) {
        auto tiny = make_tiny(graph);
        const Layer& L = tiny->tm.whole;
        const std::vector<Vec3f>& arrows = tiny->anim.metadata;
        for (int m : {1, 2, 3})
            for (uint64_t seed = 1; seed <= 9; ++seed) {
                SynthesisOptions o;
                o.method = Method::traditional;
                o.frames = 9;
                o.min_piece = m;
                o.beta = std::array<float, 3>{0.05f, 0.3f, 1.0f}[(seed / 3) % 3];
                uint64_t x = graph * 0x9E3779B97F4A7C15ull + seed * 7919u + uint64_t(m);
                auto next = [&x](uint32_t below) {
                    x = x * 6364136223846793005ull + 1442695040888963407ull;
                    return uint32_t(x >> 33) % below;
                };
                const int start = int(seed % 5);
                // w from frame `from` on: a random walk of the graph (a jump once a piece has played m frames).
                auto random_after = [&](std::vector<int32_t> w, int from) {
                    int age = m;
                    for (int t = 1; t < from; ++t)
                        age = w[size_t(t)] == w[size_t(t) - 1] + 1 ? std::min(m, age + 1) : 1;
                    for (int t = from; t < o.frames; ++t) {
                        std::vector<int32_t> to;
                        for (const LayerEdge& e : L.out[size_t(w[size_t(t) - 1])])
                            if (e.to == w[size_t(t) - 1] + 1 || age >= m) to.push_back(e.to);
                        if (to.empty()) break;
                        w[size_t(t)] = to[next(uint32_t(to.size()))];
                        age = w[size_t(t)] == w[size_t(t) - 1] + 1 ? std::min(m, age + 1) : 1;
                    }
                    return w;
                };
                const std::vector<int32_t> jumpy = random_after(std::vector<int32_t>(size_t(o.frames), start), 1);
                std::vector<Vec3f> target;
                for (int t = 0; t < o.frames; ++t) {
                    Vec3f a = arrows[size_t(seed % 3 == 0 ? jumpy[size_t(t)] : (start + t) % 5)];
                    if (seed % 3 == 1)
                        for (float& c : a) c += 0.05f * float(next(9)) - 0.2f;
                    target.push_back(a);
                }
                // The oracle: the checks' own DP over the group's graph as the search builds it
                // (a random graph's dead ends pruned, a turn added where it is too sparse).
                const WalkOptimum opt = optimal_walk(tiny->tm, 0, target, start, o);
                if (!std::isfinite(opt.energy)) continue;
                std::vector<std::vector<int32_t>> walks = {opt.walk, jumpy};
                // The optimum with one piece of exactly m frames elsewhere: where the optimum
                // beats it, it does so over those m frames alone (the shortest detour a bound
                // must weigh).
                for (int a = 1; a + m < o.frames; ++a)
                    for (int q = 0; q + m <= 5; ++q) {
                        std::vector<int32_t> w = opt.walk;
                        for (int i = 0; i < m; ++i) w[size_t(a + i)] = q + i;
                        if (w != opt.walk) walks.push_back(w);
                    }
                for (int k = 0; k < 12; ++k)
                    walks.push_back(random_after(opt.walk, 1 + int(next(uint32_t(o.frames - 1)))));
                ++optima;
                for (size_t k = 0; k < walks.size(); ++k) {
                    if (!walk_proven_optimal(tiny->tm, 0, target, walks[k], o)) continue;
                    const float e = walk_energy(tiny->tm, 0, target, walks[k], o);
                    EXPECT_LE(e, opt.energy + 1e-4f)
                        << "graph " << graph << " m " << m << " seed " << seed << " walk " << k;
                    (k == 0 ? proven_optima : proven_others) += 1;
                }
            }
    }
    EXPECT_GE(optima, 400);
    EXPECT_GE(proven_optima, optima / 5) << "the bound proves almost nothing";
    EXPECT_GE(proven_others, 1);
}

// The built-in flag (simulated cloth with wind metadata) under a wind that
// turns by 135°, compared with all three methods.
fs::path write_flag_scene(const fs::path& dir, int frames, int count) {
    fs::create_directories(dir);
    fs::path scene = dir / "flag.toml";
    std::ofstream(scene) << "version = 1\n[scene]\nname = \"t12\"\nframes = " << frames
                         << "\nfps = 24\nseed = 5\n"
                            "[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\nkind = \"stationary\"\n"
                            "[[region]]\ntemplate = \"flag\"\npolygon = [[-12, -12], [12, -12], [12, 12], [-12, 12]]\n"
                            "count = "
                         << count
                         << "\n"
                            "[[force]]\nposition = [-12, 0, 0]\n"
                            "keys = [ { frame = 0, arrow = [0.9, 0.0, 0.0] }, { frame = "
                         << frames / 2 << ", arrow = [0.0, 0.0, 0.8] }, { frame = " << frames - 1
                         << ", arrow = [-0.5, 0.0, 0.5] } ]\n"
                            "[[force]]\nposition = [12, 0, 6]\n"
                            "keys = [ { frame = 0, arrow = [0.6, 0.0, -0.4] }, { frame = "
                         << frames - 1 << ", arrow = [0.3, 0.0, 0.7] } ]\n"
                         << "[output]\nfolder = \"" << (dir / "out").string() << "\"\n";
    return scene;
}

// On the built-in flag (300 frames, its own graph, turning wind) every walk
// synthesize() returns has the exact DP's E from the same start (instances
// re-synthesised away from a neighbour minimise another E and are skipped).
TEST(Transitions, SynthesisSearchMatchesTheExactDpOnTheSampleFlag) {
    TempDir dir;
    std::unique_ptr<PreparedScene> ps = prepare_scene(write_flag_scene(dir.path(), 480, 4));
    SynthesisOptions o = ps->options;
    o.method = Method::traditional;
    Plan plan = synthesize(ps->motions, ps->requests, o);
    int checked = 0;
    for (size_t i = 0; i < plan.instances.size(); ++i) {
        if (plan.instances[i].resyntheses > 0) continue;
        const TemplateMotion& tm = ps->motions[size_t(plan.instances[i].template_index)];
        std::vector<int32_t> walk = plan_walk(plan, int(i), 0);
        const std::vector<Vec3f>& target = ps->requests[i].target;  // stationary: the flow field, one per frame
        ASSERT_EQ(target.size(), size_t(o.frames));
        WalkOptimum opt = optimal_walk(tm, 0, target, walk[0], o);
        ASSERT_TRUE(std::isfinite(opt.energy));
        EXPECT_LE(walk_energy(tm, 0, target, walk, o), opt.energy * (1.0f + 1e-5f) + 1e-5f) << "instance " << i;
        EXPECT_GT(plan.instances[i].groups[0].pieces.size(), 3u) << "the walk follows the turning wind";
        ++checked;
    }
    EXPECT_GE(checked, 2);
}

class FlagCompare : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        fs::path dir = fs::temp_directory_path() / ("bl_t12_" + std::to_string(::getpid()));
        fs::remove_all(dir);
        CompareOptions co;
        co.max_sampled = 16;
        result = new CompareResult(run_compare(write_flag_scene(dir, 240, 8), co));
        json = nlohmann::json::parse(read_file_text(result->dir / "metrics.json"));
        fs::remove_all(dir);
    }
    static void TearDownTestSuite() { delete result; }
    static const MethodResult& method(SynthMethod m) {
        for (const MethodResult& r : result->methods)
            if (r.method == m) return r;
        throw std::runtime_error("method missing");
    }
    static CompareResult* result;
    static nlohmann::json json;
};
CompareResult* FlagCompare::result = nullptr;
nlohmann::json FlagCompare::json;

TEST_F(FlagCompare, NoTransitionPopsUnderATurningWind) {
    for (SynthMethod m : {SynthMethod::traditional, SynthMethod::layered}) {
        const PlanMetrics& pm = method(m).measures.metrics;
        EXPECT_LE(pm.pop_ratio, 2.0f) << to_string(m) << ": max over sampled instances";
        EXPECT_LE(pm.seam_stretch_max, 0.10f) << to_string(m);
        EXPECT_GT(pm.transitions_per_instance, 1.0f) << to_string(m) << ": the walks do jump";
    }
}

TEST_F(FlagCompare, ConstraintErrorNearTheOracle) {
    float oracle = json["oracle"]["constraint_error"].get<float>();
    ASSERT_GT(oracle, 0.0f);
    float naive = method(SynthMethod::naive).measures.metrics.constraint_error;
    float trad = method(SynthMethod::traditional).measures.metrics.constraint_error;
    float layered = method(SynthMethod::layered).measures.metrics.constraint_error;
    EXPECT_GE(trad, oracle * 0.999f) << "the oracle is a floor";
    EXPECT_LE(trad, 1.3f * oracle);
    EXPECT_LE(layered, 1.3f * method(SynthMethod::layered).oracle_error);
    EXPECT_LE(layered, trad * 1.02f);
    EXPECT_LT(trad, naive);
    EXPECT_TRUE(json["naive"]["optimality_gap"].is_null());
    for (const char* m : {"traditional", "layered"}) {
        ASSERT_TRUE(json[m]["optimality_gap"].is_number()) << m;
        float gap = json[m]["optimality_gap"].get<float>();
        EXPECT_GE(gap, 0.0f) << m;
        EXPECT_LE(gap, 0.02f) << m << ": the search is within 2 % of the exact optimum";
        EXPECT_TRUE(json[m]["oracle_ratio"].is_number()) << m;
    }
}

// The ground-truth composite (sample:composite, strips swinging with their
// own periods, one still, welded into one sheet), with four and with six
// strips: its layers play the strips apart, so its seams and its whole-mesh
// pops are where layered synthesis fails first (a group's jump carried onto
// its neighbours by the seam band, neighbours showing frames whose seams the
// source never shows, and with six strips bands that crossed the still strip
// and covered a narrow one, mixing its poses from three times: 16 % before
// a still group's seam bounded the bands).
TEST(Transitions, CompositeLayersNeitherPopNorTearTheirSeams) {
    for (int parts : {4, 6}) {
        fs::path dir = fs::temp_directory_path() / ("bl_t12c_" + std::to_string(::getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir);
        fs::path scene = dir / "composite.toml";
        std::ofstream(scene) << "version = 1\n[scene]\nname = \"t12c\"\nframes = 240\nfps = 24\nseed = 3\n"
                                "[[template]]\nname = \"sheet\"\nsource = \"sample:composite?parts="
                             << parts
                             << "\"\nkind = \"stationary\"\n"
                                "[[region]]\ntemplate = \"sheet\"\npolygon = [[-8, -8], [8, -8], [8, 8], [-8, 8]]\n"
                                "count = 4\n"
                                "[output]\nfolder = \""
                             << (dir / "out").string() << "\"\n";
        CompareOptions co;
        co.max_sampled = 4;
        CompareResult r = run_compare(scene, co);
        fs::remove_all(dir);
        bool seen = false;
        for (const MethodResult& m : r.methods) {
            if (m.method != SynthMethod::layered) continue;
            seen = true;
            const PlanMetrics& pm = m.measures.metrics;
            EXPECT_GT(pm.transitions_per_instance, 2.0f) << parts << " strips: the strips' walks do part";
            EXPECT_LE(pm.pop_ratio, 2.0f) << parts << " strips: max over sampled instances, whole mesh";
            EXPECT_LE(pm.seam_stretch_max, 0.10f) << parts << " strips";
        }
        EXPECT_TRUE(seen);
    }
}

// A stationary scene as scripts/quality writes it: `count` instances of
// `source` under a wind that turns by 135°, optionally with the clip's own
// per-frame arrows (`metadata`, TOML keys).
fs::path write_turning_wind_scene(const fs::path& dir, const std::string& source, double scale, int frames, int count,
                                  const std::string& metadata = {}, const std::string& template_lines = {}) {
    fs::create_directories(dir);
    const double side = 3.0 * std::ceil(std::sqrt(double(count))) * 1.2;
    const int t = frames - 1;
    std::ofstream f(dir / "scene.toml");
    f << "version = 1\n[scene]\nname = \"seam\"\nframes = " << frames << "\nfps = 24\nseed = 11\n"
      << "[[template]]\nname = \"clip\"\nsource = \"" << source << "\"\nkind = \"stationary\"\nscale = [" << scale
      << ", " << scale << "]\n";
    if (!metadata.empty()) f << "metadata = [ " << metadata << " ]\n";
    f << template_lines;
    f << "[[region]]\ntemplate = \"clip\"\npolygon = [[" << -side << ", " << -side << "], [" << side << ", " << -side
      << "], [" << side << ", " << side << "], [" << -side << ", " << side << "]]\ncount = " << count << "\n"
      << "[[force]]\nposition = [" << -side
      << ", 0, 0]\nkeys = [ { frame = 0, arrow = [0.9, 0.0, 0.0] }, { frame = " << t / 2
      << ", arrow = [0.0, 0.0, 0.8] }, { frame = " << t << ", arrow = [-0.5, 0.0, 0.5] } ]\n"
      << "[[force]]\nposition = [" << side << ", 0, " << side / 2
      << "]\nkeys = [ { frame = 0, arrow = [0.6, 0.0, -0.4] }, { frame = " << t << ", arrow = [0.3, 0.0, 0.7] } ]\n"
      << "[output]\nfolder = \"" << (dir / "out").string() << "\"\n";
    return dir / "scene.toml";
}

// Compare options that measure every one of `instances` and nothing else
// (no optimality check, no flipbook).
CompareOptions measured_only(int instances) {
    CompareOptions co;
    co.max_sampled = instances;
    co.optimality_sampled = 0;
    co.flipbook_frames = 0;
    return co;
}

const MethodResult& result_of(const CompareResult& r, SynthMethod method) {
    for (const MethodResult& m : r.methods)
        if (m.method == method) return m;
    throw std::runtime_error("no " + std::string(to_string(method)) + " result");
}

float layered_seam_max(const CompareResult& r) {
    return result_of(r, SynthMethod::layered).measures.metrics.seam_stretch_max;
}

// Issue 12's wind targets on one compare run: each graph method within 1.3 ×
// its oracle, layered <= traditional (within `layered_slack`) <= naive, no
// pop, no torn seam.
void expect_wind_followed(const CompareResult& r, const std::string& what, float layered_slack) {
    const PlanMetrics& naive = result_of(r, SynthMethod::naive).measures.metrics;
    const MethodResult& trad = result_of(r, SynthMethod::traditional);
    const MethodResult& layered = result_of(r, SynthMethod::layered);
    for (const MethodResult* m : {&trad, &layered}) {
        const PlanMetrics& pm = m->measures.metrics;
        EXPECT_LE(pm.constraint_error, 1.3f * m->oracle_error) << what << ", " << to_string(m->method);
        EXPECT_LE(pm.pop_ratio, 2.0f) << what << ", " << to_string(m->method);
        EXPECT_LE(pm.seam_stretch_max, 0.10f) << what << ", " << to_string(m->method);
    }
    EXPECT_LE(layered.measures.metrics.constraint_error,
              (1.0f + layered_slack) * trad.measures.metrics.constraint_error)
        << what;
    EXPECT_LT(trad.measures.metrics.constraint_error, naive.constraint_error) << what;
}

// Longer outputs and more instances than the composite test above, under a
// turning wind, where two failures showed. Some instance's strip whose graph
// cannot start at the shared start frame starts elsewhere, and its
// neighbour, walked after it, took the shared start regardless of its seam
// with it (21-23 % with 4 to 6 strips at 600 frames x 16 instances). And a
// strip's one-frame blend between two frames alike for it mixed, in the seam
// band, two poses of its neighbour's edge far apart: the edge crossed its
// neighbour mid-blend (18 % with 5 strips at 1,000 frames x 32 instances).
// And the rounds that search such a strip again kept the last round's walk
// unmeasured, whose new blend tore anew (19 % with 5 strips at 1,000 x 32
// once α was 2).
TEST(Transitions, CompositeSeamsHoldOverLongOutputsOfManyInstances) {
    for (auto [frames, instances] : {std::pair{600, 16}, std::pair{1000, 32}})
        for (int parts : {4, 5, 6}) {
            bltest::TempDir dir;
            fs::path scene = write_turning_wind_scene(dir.path(), "sample:composite?parts=" + std::to_string(parts),
                                                      1.0, frames, instances);
            CompareResult r = run_compare(scene, measured_only(instances));
            EXPECT_LE(layered_seam_max(r), 0.10f) << parts << " strips, " << frames << " frames x " << instances;
        }
}

// The three.js flag of ../shared/data (cloth, 48 frames, 8 groups) with the
// wind arrows scripts/quality annotates it with (the cloth streams downwind of
// its hoist): its OBJ, the scale that makes it 1.5 units long, the metadata
// keys; an empty path where the clip is absent or unreadable.
struct AnnotatedFlag {
    fs::path obj;
    double scale = 1.0;
    std::string meta;
};
AnnotatedFlag annotated_threejs_flag() {
    const fs::path obj = bltest::shared_data() / "pc2" / "threejs_flag.obj";
    const fs::path pc2 = bltest::shared_data() / "pc2" / "threejs_flag.pc2";
    if (!fs::exists(obj) || !fs::exists(pc2)) return {};
    // The OBJ's vertices by object: the cloth (the larger one) and its hoist.
    std::vector<int> object;
    std::vector<std::array<float, 3>> rest;
    {
        std::ifstream in(obj);
        std::string line;
        int cur = 0;
        while (std::getline(in, line)) {
            if (line.rfind("o ", 0) == 0) ++cur;
            if (line.rfind("v ", 0) != 0) continue;
            std::array<float, 3> v{};
            std::sscanf(line.c_str() + 2, "%f %f %f", &v[0], &v[1], &v[2]);
            rest.push_back(v);
            object.push_back(cur);
        }
    }
    const int N = int(rest.size());
    const int cloth_obj =
        std::count(object.begin(), object.end(), object.front()) * 2 > N ? object.front() : object.back();
    double ext = 0;
    for (int c = 0; c < 3; ++c) {
        float lo = 1e30f, hi = -1e30f;
        for (const auto& v : rest) lo = std::min(lo, v[size_t(c)]), hi = std::max(hi, v[size_t(c)]);
        ext = std::max(ext, double(hi - lo));
    }
    std::ifstream in(pc2, std::ios::binary);
    char head[32];
    in.read(head, 32);
    int32_t count = 0, samples = 0;
    std::memcpy(&count, head + 16, 4);
    std::memcpy(&samples, head + 28, 4);
    if (count != N) return {};
    std::vector<float> X(size_t(samples) * size_t(N) * 3);
    in.read(reinterpret_cast<char*>(X.data()), std::streamsize(X.size() * sizeof(float)));
    if (!in.good()) return {};
    std::vector<std::array<double, 2>> offs;
    for (int f = 0; f < samples; ++f) {
        double a[2] = {0, 0}, b[2] = {0, 0};
        int na = 0, nb = 0;
        for (int v = 0; v < N; ++v) {
            const float* p = X.data() + (size_t(f) * size_t(N) + size_t(v)) * 3;
            double* acc = object[size_t(v)] == cloth_obj ? b : a;
            acc[0] += p[0], acc[1] += p[2];
            (object[size_t(v)] == cloth_obj ? nb : na)++;
        }
        offs.push_back({b[0] / nb - a[0] / na, b[1] / nb - a[1] / na});
    }
    double lo = 1e30, hi = 0;
    for (const auto& o : offs) lo = std::min(lo, std::hypot(o[0], o[1])), hi = std::max(hi, std::hypot(o[0], o[1]));
    std::string meta;
    for (int f = 0; f < samples; ++f) {
        double l = std::hypot(offs[size_t(f)][0], offs[size_t(f)][1]);
        double tau = 0.3 + 0.6 * (hi > lo ? (l - lo) / (hi - lo) : 0.5);
        char key[128];
        std::snprintf(key, sizeof key, "%s{ frame = %d, arrow = [%.4f, 0.0, %.4f] }", f ? ", " : "", f,
                      tau * offs[size_t(f)][0] / l, tau * offs[size_t(f)][1] / l);
        meta += key;
    }
    return {obj, 1.5 / ext, meta};
}

// The three.js flag annotated. Each group's graph has jumps of its own: the
// first group walked took one near the end that no other could follow, the
// rest followed as their graphs allowed, a frame or two apart, and no group
// alone could move back into step (23 % at 1,000 frames x 32 instances, 15 %
// at 600 x 16).
TEST(Transitions, GroupsWithTheirOwnJumpsPlayBackInStep) {
    BL_REQUIRE_SHARED_DATA();
    const AnnotatedFlag flag = annotated_threejs_flag();
    if (flag.obj.empty()) GTEST_SKIP() << "threejs_flag absent";
    for (auto [frames, instances] : {std::pair{1000, 32}, std::pair{600, 16}}) {
        bltest::TempDir dir;
        fs::path scene =
            write_turning_wind_scene(dir.path(), flag.obj.string(), flag.scale, frames, instances, flag.meta);
        CompareResult r = run_compare(scene, measured_only(instances));
        EXPECT_LE(layered_seam_max(r), 0.10f) << frames << " frames x " << instances;
    }
}

// The wind followed where the groups' own graphs share hardly a jump: the
// three.js flag's 8 bands shared only the loop's wrap, so layered could
// follow the wind only by tearing its seams (0.27 at α = 2), and at α = 1
// neither method followed it (1.32 × the oracle, 0.3 transitions per
// instance). Its moving groups now may take the whole mesh's jumps
// together, and layered starts from the best walk they can all play at once.
TEST(Transitions, LayersFollowTheWindAtLeastAsWellAsTheWholeMesh) {
    BL_REQUIRE_SHARED_DATA();
    const AnnotatedFlag flag = annotated_threejs_flag();
    if (flag.obj.empty()) GTEST_SKIP() << "threejs_flag absent";
    bltest::TempDir dir;
    fs::path scene = write_turning_wind_scene(dir.path(), flag.obj.string(), flag.scale, 360, 9, flag.meta);
    expect_wind_followed(run_compare(scene, measured_only(9)), "three.js flag", 0.0f);
}

// The same on a fresh clone: the sample flag cut into three bands whose own
// graphs differ (layered was 4.6 % worse than traditional there before the
// groups could take the whole mesh's jumps together). Within 1 %: its bands' arrows are
// their own (each band's oracle differs from the whole flag's), and the
// search after the start in step trades a little of the error for seams and
// smoothness where that lowers E (0.5 % now).
TEST(Transitions, BandsOfTheSampleFlagFollowTheWindAsTheWholeFlagDoes) {
    bltest::TempDir dir;
    fs::path scene =
        write_turning_wind_scene(dir.path(), "sample:flag", 1.0, 360, 9, {}, "analysis = { groups = 3 }\n");
    expect_wind_followed(run_compare(scene, measured_only(9)), "sample flag in 3 bands", 0.01f);
}

// A wing beat whose loop ends at a turning point (as the eagle's of
// ../shared/data does): the up-stroke slows into the top at the last frame and
// frame 0 is already on the way down, so the loop's own wrap jumps in
// velocity (2.3 a_src played as it is). A rigid strip of 14 vertices rotating
// about z. Each group's graph has only the clip's own steps and its wrap,
// whose blend Eq. 1 sets at 5 frames at least.
struct Wing {
    MeshAnimation anim;
    TemplateMotion tm;
};

std::unique_ptr<Wing> make_wing() {
    auto w = std::make_unique<Wing>();
    MeshAnimation& a = w->anim;
    // Angle steps per frame (down-stroke slowing into the bottom, up-stroke
    // slowing into the top), in units of 1/90 of 3.5 rad.
    const float steps[] = {9.29f,  9.51f,  9.69f,  9.77f,  9.76f,  9.54f,  7.98f,  6.04f,  4.91f,
                           4.13f,  3.36f,  2.92f,  -3.80f, -5.06f, -6.24f, -7.22f, -7.79f, -7.95f,
                           -7.81f, -7.31f, -8.26f, -7.97f, -5.12f, -3.56f, -2.87f};
    const int F = int(std::size(steps)) + 1, segs = 6;
    a.num_frames = F;
    a.num_vertices = 2 * (segs + 1);
    a.fps = 24;
    a.source_name = "wing";
    for (int i = 0; i < segs; ++i) {
        int v = 2 * i;
        a.triangles.push_back({v, v + 1, v + 2});
        a.triangles.push_back({v + 1, v + 3, v + 2});
    }
    a.positions.resize(size_t(F) * size_t(a.num_vertices) * 3);
    float angle = 0.0f;
    for (int f = 0; f < F; ++f) {
        if (f > 0) angle -= steps[f - 1] * 3.5f / 90.0f;
        for (int i = 0; i <= segs; ++i)
            for (int side = 0; side < 2; ++side) {
                float* p = a.frame(f) + size_t(2 * i + side) * 3;
                float r = 0.2f + 0.15f * float(i);
                p[0] = r * std::cos(angle);
                p[1] = r * std::sin(angle);
                p[2] = side ? 0.1f : -0.1f;
            }
    }
    Layer L;
    L.num_frames = F;
    L.loops = true;
    L.frame_step_cost = 1.0f;
    L.out.resize(size_t(F));
    for (int p = 0; p + 1 < F; ++p) L.out[size_t(p)].push_back({p + 1, 0.0f, 0});
    L.out[size_t(F - 1)].push_back({0, 0.0f, 5});
    w->tm.anim = &a;
    w->tm.whole = L;
    // Two groups, the inner and the outer half of the strip, playing the same motion.
    w->tm.group_of_vertex.resize(size_t(a.num_vertices));
    for (int g = 0; g < 2; ++g) {
        Layer G = L;
        for (int v = 0; v < a.num_vertices; ++v)
            if ((v / 2 > segs / 2) == (g == 1)) G.vertices.push_back(v);
        for (int32_t v : G.vertices) w->tm.group_of_vertex[size_t(v)] = g;
        w->tm.layers.push_back(G);
    }
    return w;
}

// The largest excess of any edge over the range of lengths it takes in the
// source, relative to its rest length (the seam stretch, on every edge).
float worst_bend(const MeshAnimation& a, const std::vector<TemplateMotion>& tms, const Plan& plan) {
    std::vector<std::array<float, 3>> range;  // lo, hi, rest per edge (a, b)
    std::vector<std::array<int32_t, 2>> edges;
    for (const auto& t : a.triangles)
        for (int c = 0; c < 3; ++c)
            edges.push_back(
                {std::min(t[size_t(c)], t[size_t((c + 1) % 3)]), std::max(t[size_t(c)], t[size_t((c + 1) % 3)])});
    auto len = [](const float* x, int u, int v) {
        float d = 0;
        for (int c = 0; c < 3; ++c) d += (x[u * 3 + c] - x[v * 3 + c]) * (x[u * 3 + c] - x[v * 3 + c]);
        return std::sqrt(d);
    };
    for (const auto& e : edges) {
        std::array<float, 3> r = {1e30f, 0.0f, len(a.frame(0), e[0], e[1])};
        for (int f = 0; f < a.num_frames; ++f) {
            r[0] = std::min(r[0], len(a.frame(f), e[0], e[1]));
            r[1] = std::max(r[1], len(a.frame(f), e[0], e[1]));
        }
        range.push_back(r);
    }
    PlanEvaluator ev(tms, plan);
    std::vector<float> x(size_t(a.num_vertices) * 3);
    float worst = 0.0f;
    for (size_t i = 0; i < plan.instances.size(); ++i)
        for (int t = 0; t < plan.frames(); ++t) {
            ev.evaluate(int(i), float(t), x.data());
            for (size_t k = 0; k < edges.size(); ++k) {
                float l = len(x.data(), edges[k][0], edges[k][1]);
                worst = std::max(worst, std::max({0.0f, l - range[k][1], range[k][0] - l}) / range[k][2]);
            }
        }
    return worst;
}

TEST(Transitions, LoopWrapAtATurningPointIsBlendedWithoutBendingTheWing) {
    auto w = make_wing();
    std::vector<TemplateMotion> tms = {w->tm};
    std::vector<InstanceRequest> req(3);
    for (size_t i = 0; i < req.size(); ++i) req[i].ground_xz = {3.0f * float(i), 0.0f}, req[i].seed = 7 + i;
    for (Method m : {Method::traditional, Method::layered}) {
        SynthesisOptions o;
        o.method = m;
        o.frames = 120;
        Plan plan = synthesize(tms, req, o);
        int wraps = 0;
        for (const InstancePlan& ip : plan.instances)
            for (const GroupTrack& g : ip.groups)
                for (size_t k = 1; k < g.pieces.size(); ++k) {
                    const Piece& p = g.pieces[k];
                    if (p.src_start != 0) continue;
                    ++wraps;
                    EXPECT_GE(p.blend, 5) << "Eq. 1's floor";
                    // Carried on with its last step, 5 frames of the wing's
                    // swing bend it by 13 %; played back from the top it keeps its shape.
                    EXPECT_EQ(p.past_end, PAST_END_BACKWARDS) << to_string(m);
                }
        EXPECT_GT(wraps, 0);
        EXPECT_LE(worst_bend(w->anim, tms, plan), 0.02f) << to_string(m);
        PlanMetrics pm = compute_metrics(tms, req, plan);
        EXPECT_LE(pm.pop_ratio, 2.0f) << to_string(m);
        EXPECT_LE(pm.seam_stretch_max, 0.02f) << to_string(m);
    }
}

// A 30-frame arm that swings once and never comes back (no loop, no frame
// like another): as stationary instances it must not collapse to a few frames.
TEST(Transitions, ShortNonLoopingClipKeepsHalfItsFrames) {
    bltest::TempDir dir;
    MeshAnimation a;
    const int F = 30, segs = 6;
    a.num_frames = F;
    a.num_vertices = 2 * (segs + 1);
    a.fps = 24;
    a.source_name = "arm";
    for (int i = 0; i < segs; ++i) {
        int v = 2 * i;
        a.triangles.push_back({v, v + 1, v + 2});
        a.triangles.push_back({v + 1, v + 3, v + 2});
    }
    a.positions.resize(size_t(F) * a.num_vertices * 3);
    for (int f = 0; f < F; ++f) {
        // Eases from hanging to raised: bends more towards the tip.
        float s = float(f) / float(F - 1), swing = 1.2f * (3 * s * s - 2 * s * s * s);
        for (int i = 0; i <= segs; ++i) {
            float ang = swing * float(i) / float(segs), r = 0.3f * float(i);
            for (int side = 0; side < 2; ++side) {
                float* p = a.frame(f) + size_t(2 * i + side) * 3;
                p[0] = r * std::sin(ang);
                p[1] = 2.0f - r * std::cos(ang);
                p[2] = side ? 0.1f : -0.1f;
            }
        }
    }
    write_obj_pc2((dir.path() / "arm").string(), a);
    fs::path scene = dir.path() / "arm.toml";
    std::ofstream(scene) << "version = 1\n[scene]\nname = \"arm\"\nframes = 240\nfps = 24\nseed = 3\n"
                            "[[template]]\nname = \"arm\"\nsource = \"arm.obj\"\nkind = \"stationary\"\n"
                            "[[region]]\ntemplate = \"arm\"\npolygon = [[-10, -10], [10, -10], [10, 10], [-10, 10]]\n"
                            "count = 4\n[output]\nfolder = \""
                         << (dir.path() / "out").string() << "\"\n";
    CompareOptions co;
    co.max_sampled = 4;
    CompareResult r = run_compare(scene, co);
    for (const MethodResult& m : r.methods) {
        if (m.method == SynthMethod::naive) continue;
        EXPECT_GE(m.measures.metrics.coverage, 0.5f) << to_string(m.method);
    }
}

}  // namespace
