// Motion-graph layers: costs against the definition, transition rules, pruning.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

#include "base/error.h"
#include "base/parallel.h"
#include "graph/motion_graph.h"
#include "test_util.h"

using namespace synth;

namespace {

// A w by h grid of vertices (triangulated) moving smoothly: each vertex mixes
// a few sinusoids with per-vertex phases. `cycles` whole periods over F frames
// make a seamless loop (frame F would equal frame 0); a fraction makes an open clip.
MeshAnimation wave_clip(int w, int h, int frames, double cycles, uint32_t seed, float offset = 0) {
    MeshAnimation a;
    a.num_vertices = w * h;
    a.num_frames = frames;
    a.source_name = "wave";
    for (int y = 0; y + 1 < h; ++y)
        for (int x = 0; x + 1 < w; ++x) {
            int v = y * w + x;
            a.triangles.push_back({v, v + 1, v + w});
            a.triangles.push_back({v + 1, v + w + 1, v + w});
        }
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0, 1);
    std::vector<double> phase(a.num_vertices), amp(a.num_vertices);
    for (int v = 0; v < a.num_vertices; ++v) phase[v] = 6.28 * U(rng), amp[v] = 0.2 + U(rng);
    a.positions.resize(size_t(frames) * a.num_vertices * 3);
    for (int f = 0; f < frames; ++f)
        for (int v = 0; v < a.num_vertices; ++v) {
            double t = 2 * M_PI * cycles * f / frames;
            float* p = a.frame(f) + size_t(v) * 3;
            p[0] = offset + float(v % w) + 0.1f * float(std::sin(t + phase[v]));
            p[1] = offset + float(v / w) + float(amp[v] * std::sin(t + 0.5 * phase[v]) * (v % w) / w);
            p[2] = offset + float(0.3 * std::cos(2 * t + phase[v]) * (v / w) / h);
        }
    return a;
}

// Frame index with the graph's wrap/clamp rule.
int frame_at(int i, int nf, bool loops) { return loops ? ((i % nf) + nf) % nf : std::clamp(i, 0, nf - 1); }

void expect_graph_invariants(const MotionGraph& g) {
    const int nf = g.num_frames;
    ASSERT_EQ(g.alive.size(), size_t(nf));
    ASSERT_EQ(g.out_edges.size(), size_t(nf));
    int nodes = 0, edges = 0;
    for (int p = 0; p < nf; ++p) {
        if (!g.alive[p]) {
            EXPECT_TRUE(g.out_edges[p].empty()) << "dead frame " << p << " keeps out-edges";
            continue;
        }
        ++nodes;
        EXPECT_FALSE(g.out_edges[p].empty()) << "frame " << p << " of the kept component has no out-edge";
        for (int s : g.out_edges[p]) EXPECT_TRUE(g.alive[s]) << p << " -> " << s << " leaves the component";
        edges += int(g.out_edges[p].size());
    }
    EXPECT_EQ(g.stats.nodes, nodes);
    EXPECT_EQ(g.stats.edges, edges);
    EXPECT_EQ(g.stats.transitions, int(g.transitions.size()));
    for (const auto& t : g.transitions) {
        int gap = std::abs(t.from - t.to);
        if (g.loops) gap = std::min(gap, nf - gap);
        EXPECT_GT(gap, g.window) << "transition " << t.from << " -> " << t.to << " inside the window";
        ASSERT_TRUE(g.alive[t.from]);
        int next = g.successor(t.to);
        ASSERT_GE(next, 0);
        EXPECT_TRUE(std::binary_search(g.out_edges[t.from].begin(), g.out_edges[t.from].end(), next));
        EXPECT_GE(t.blend_frames, 0);
        EXPECT_LE(t.blend_frames, int(std::lround(0.1 * nf)));
    }
}

}  // namespace

TEST(Graph, CostMatrixEqualsBruteForce) {
    for (bool loops : {true, false}) {
        MeshAnimation a = wave_clip(5, 4, 13, loops ? 2.0 : 1.7, 3, /*offset*/ 50.0f);
        GraphOptions o;
        o.window = 2;
        o.position_weight = 1.0f;
        o.velocity_weight = 0.7f;
        o.loop = loops ? LoopMode::loop : LoopMode::clamp;
        std::vector<int32_t> subset = {0, 3, 4, 7, 11, 12, 19};
        for (const auto& verts : {std::vector<int32_t>{}, subset}) {
            MotionGraph g = build_motion_graph(a, verts, o);
            ASSERT_EQ(g.cost.size(), size_t(13 * 13));
            double scale = 0;
            for (float c : g.cost) scale = std::max(scale, double(c));
            ASSERT_GT(scale, 0);
            for (int p = 0; p < 13; ++p)
                for (int q = 0; q < 13; ++q) {
                    double want = brute_force_cost(a, verts, o, loops, p, q);
                    EXPECT_NEAR(g.at(p, q), want, 2e-4 * scale) << "p " << p << " q " << q << " loops " << loops;
                }
        }
    }
}

TEST(Graph, BruteForceFollowsTheDefinition) {
    // Independent of the library's helpers: two frames of one vertex, window 0.
    MeshAnimation a;
    a.num_vertices = 1;
    a.num_frames = 3;
    a.positions = {0, 0, 0, 1, 0, 0, 3, 0, 0};
    GraphOptions o;
    o.window = 0;
    o.position_weight = 2.0f;
    o.velocity_weight = 0.5f;
    // Open clip: velocities (one-sided at the ends) 1, 1.5, 2 along x.
    EXPECT_NEAR(brute_force_cost(a, {}, o, false, 0, 2), 2.0 * 9 + 0.5 * 1.0, 1e-9);
    MotionGraph g = build_motion_graph(a, {}, [&] {
        auto p = o;
        p.loop = LoopMode::clamp;
        return p;
    }());
    EXPECT_NEAR(g.at(0, 2), 18.5, 1e-4);
    EXPECT_NEAR(g.at(1, 0), 2.0 * 1 + 0.5 * 0.25, 1e-4);
}

TEST(Graph, LayersSumToTheWholeMesh) {
    MeshAnimation a = wave_clip(6, 5, 24, 3.0, 5);
    std::vector<int32_t> group(a.num_vertices);
    for (int v = 0; v < a.num_vertices; ++v) group[v] = (v % 6) < 3 ? 0 : (v / 6 < 2 ? 1 : 2);
    GraphOptions o;
    MotionGraph whole;
    auto layers = build_layers(a, group, 3, o, &whole);
    ASSERT_EQ(layers.size(), 3u);
    MotionGraph direct = build_motion_graph(a, {}, o);
    double scale = *std::max_element(direct.cost.begin(), direct.cost.end());
    for (size_t i = 0; i < direct.cost.size(); ++i) {
        double sum = 0;
        for (const auto& l : layers) sum += l.cost[i];
        EXPECT_NEAR(whole.cost[i], direct.cost[i], 1e-5 * scale);
        EXPECT_NEAR(sum, direct.cost[i], 1e-5 * scale);
    }
    for (int g = 0; g < 3; ++g) {
        std::vector<int32_t> members;
        for (int v = 0; v < a.num_vertices; ++v)
            if (group[v] == g) members.push_back(v);
        MotionGraph one = build_motion_graph(a, members, o);
        EXPECT_EQ(one.transitions.size(), layers[g].transitions.size());
    }
}

TEST(Graph, TransitionRulesHold) {
    int found = 0;
    for (int window : {0, 1, 2, 4})
        for (bool loops : {true, false})
            for (uint32_t seed : {1u, 2u}) {
                MeshAnimation a = wave_clip(6, 4, 40, loops ? 4.0 : 3.6, seed);
                GraphOptions o;
                o.window = window;
                o.loop = loops ? LoopMode::loop : LoopMode::clamp;
                o.threshold = 3.0f;
                MotionGraph g = build_motion_graph(a, {}, o);
                SCOPED_TRACE(testing::Message() << "window " << window << " loops " << loops << " seed " << seed);
                expect_graph_invariants(g);
                const int nf = g.num_frames;
                for (const auto& t : g.transitions) {
                    // A local minimum (among allowed entries) under the threshold.
                    EXPECT_LE(t.cost, o.threshold * g.frame_step_cost * (1 + 1e-6));
                    for (int dp = -1; dp <= 1; ++dp)
                        for (int dq = -1; dq <= 1; ++dq) {
                            int r = t.from + dp, s = t.to + dq;
                            if (loops) r = frame_at(r, nf, true), s = frame_at(s, nf, true);
                            if (r < 0 || s < 0 || r >= nf || s >= nf || (r == t.from && s == t.to)) continue;
                            int gap = std::abs(r - s);
                            if (loops) gap = std::min(gap, nf - gap);
                            if (gap <= window) continue;  // the excluded band does not compete
                            EXPECT_LE(t.cost, g.at(r, s));
                        }
                    // D_pre, D_post: the half windows of D, by the definition.
                    double pre = 0, post = 0;
                    GraphOptions single = o;
                    single.window = 0;
                    for (int k = -window; k <= 0; ++k)
                        pre += brute_force_cost(a, {}, single, loops, frame_at(t.from + k, nf, loops),
                                                frame_at(t.to + k, nf, loops));
                    for (int k = 0; k <= window; ++k)
                        post += brute_force_cost(a, {}, single, loops, frame_at(t.from + k, nf, loops),
                                                 frame_at(t.to + k, nf, loops));
                    double scale = g.frame_step_cost;
                    EXPECT_NEAR(t.cost_pre, pre, 1e-3 * scale);
                    EXPECT_NEAR(t.cost_post, post, 1e-3 * scale);
                    // Eq. 1 on per-term means.
                    double mf = t.cost / (2 * window + 1), mp = t.cost_pre / (window + 1);
                    double want = std::max(mf, mp) > 0 ? 0.1 * nf * std::abs(mp - mf) / std::max(mf, mp) : 0;
                    EXPECT_NEAR(t.blend_frames, want, 0.5 + 1e-3);
                    ++found;
                }
            }
    EXPECT_GT(found, 0) << "the periodic clips should give transitions";
}

TEST(Graph, LoopDetection) {
    EXPECT_TRUE(detect_loop(wave_clip(5, 4, 30, 2.0, 1)));
    EXPECT_TRUE(detect_loop(wave_clip(5, 4, 31, 1.0, 2)));
    EXPECT_FALSE(detect_loop(wave_clip(5, 4, 30, 1.5, 1)));
    EXPECT_FALSE(detect_loop(wave_clip(5, 4, 30, 0.6, 3)));
    MotionGraph g = build_motion_graph(wave_clip(5, 4, 30, 2.0, 1), {});
    EXPECT_TRUE(g.loops);
    EXPECT_EQ(g.successor(29), 0);
}

TEST(Graph, RootMotionRemoved) {
    // A looping cycle carried along a straight path, like a walking bird.
    MeshAnimation a = wave_clip(5, 4, 24, 2.0, 6);
    for (int f = 0; f < a.num_frames; ++f)
        for (int v = 0; v < a.num_vertices; ++v) a.frame(f)[v * 3] += 0.4f * f, a.frame(f)[v * 3 + 2] -= 0.1f * f;
    EXPECT_FALSE(detect_loop(a));
    EXPECT_TRUE(detect_loop(a, 4.0f, true));
    GraphOptions o;
    o.remove_root_motion = true;
    MotionGraph g = build_motion_graph(a, {}, o);
    EXPECT_TRUE(g.loops);
    EXPECT_EQ(g.stats.nodes, 24);
    expect_graph_invariants(g);
    // Nearly the cycle without the path: the cost sees the body (the in-place
    // cycle's own small centroid sway comes out too, hence the tolerance).
    MotionGraph in_place = build_motion_graph(wave_clip(5, 4, 24, 2.0, 6), {}, GraphOptions{});
    double scale = *std::max_element(in_place.cost.begin(), in_place.cost.end());
    for (int p = 0; p < 24; ++p)
        for (int q = 0; q < 24; ++q) {
            EXPECT_NEAR(g.at(p, q), brute_force_cost(a, {}, o, true, p, q), 2e-4 * scale);
            EXPECT_NEAR(g.at(p, q), in_place.at(p, q), 2e-2 * scale);
        }
    EXPECT_FALSE(g.transitions.empty());
}

TEST(Graph, OpenClipLosesItsDeadEnd) {
    // 2.5 periods, open: the last frame has no natural successor, but the
    // repeating motion gives transitions back.
    MeshAnimation a = wave_clip(6, 4, 50, 2.5, 4);
    GraphOptions o;
    o.loop = LoopMode::clamp;
    MotionGraph g = build_motion_graph(a, {}, o);
    EXPECT_FALSE(g.loops);
    EXPECT_EQ(g.successor(49), -1);
    expect_graph_invariants(g);
    ASSERT_FALSE(g.empty());
    EXPECT_GT(g.stats.transitions, 0);
    EXPECT_LT(g.stats.nodes, 50) << "frames after the last usable transition are dead ends";
    EXPECT_FALSE(g.alive[49] && g.out_edges[49].empty());
}

TEST(Graph, MotionThatNeverRepeatsGivesAnEmptyGraph) {
    // A steady drift: frames k apart differ by k steps (cost k² steps), so no
    // jump beyond the window (k ≥ 3: 9 steps) passes the default threshold of 4.
    MeshAnimation a = wave_clip(4, 3, 20, 0.0, 1);
    for (int f = 0; f < a.num_frames; ++f)
        for (int v = 0; v < a.num_vertices; ++v) a.frame(f)[v * 3] += 0.5f * f;
    GraphOptions o;
    o.loop = LoopMode::detect;
    o.min_coverage = 0;  // the threshold as given
    MotionGraph g = build_motion_graph(a, {}, o);
    EXPECT_FALSE(g.loops);
    EXPECT_TRUE(g.empty());
    EXPECT_TRUE(g.transitions.empty());
    EXPECT_EQ(g.threshold_used, 4.0f);
    expect_graph_invariants(g);

    // Asked to cover half the clip, the threshold doubles until jumps of
    // k = 4 steps (16 squared steps) pass, and never beyond max_threshold.
    o.min_coverage = 0.5f;
    MotionGraph adaptive = build_motion_graph(a, {}, o);
    EXPECT_EQ(adaptive.threshold_used, 16.0f);
    EXPECT_FALSE(adaptive.empty());
    for (const auto& t : adaptive.transitions) EXPECT_LE(t.cost, 16.0f * adaptive.frame_step_cost * 1.0001f);
    expect_graph_invariants(adaptive);
}

TEST(Graph, DeterministicAtAnyThreadCount) {
    MeshAnimation a = wave_clip(40, 30, 60, 3.0, 9);  // 1200 vertices: several Gram chunks
    std::vector<int32_t> group(a.num_vertices);
    for (int v = 0; v < a.num_vertices; ++v) group[v] = v % 3 == 0;
    auto run = [&](int threads) {
        set_thread_count(threads);
        MotionGraph whole;
        auto layers = build_layers(a, group, 2, GraphOptions{}, &whole);
        layers.push_back(whole);
        return layers;
    };
    auto one = run(1), two = run(2);
    set_thread_count(0);
    ASSERT_EQ(one.size(), two.size());
    for (size_t i = 0; i < one.size(); ++i) {
        EXPECT_EQ(one[i].cost, two[i].cost);
        ASSERT_EQ(one[i].transitions.size(), two[i].transitions.size());
        for (size_t k = 0; k < one[i].transitions.size(); ++k) {
            EXPECT_EQ(one[i].transitions[k].from, two[i].transitions[k].from);
            EXPECT_EQ(one[i].transitions[k].to, two[i].transitions[k].to);
            EXPECT_EQ(one[i].transitions[k].cost, two[i].transitions[k].cost);
        }
        EXPECT_EQ(one[i].out_edges, two[i].out_edges);
    }
}

TEST(Graph, RejectsBadInput) {
    MeshAnimation a = wave_clip(3, 3, 1, 0.0, 1);
    EXPECT_THROW(build_motion_graph(a, {}), Error);
    MeshAnimation b = wave_clip(3, 3, 10, 1.0, 1);
    std::vector<int32_t> group(b.num_vertices, 0);
    group[4] = 2;
    EXPECT_THROW(build_layers(b, group, 2, {}, nullptr), Error);
}
