// Motion synthesis on synthetic templates: a looping two-group sheet whose
// halves wave with different periods, graphs built by brute force here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "base/error.h"
#include "base/parallel.h"
#include "sample/samples.h"
#include "synthesis/plan.h"
#include "synthesis/synthesis.h"
#include "test_util.h"

namespace {

using namespace synth;
using Method = SynthesisOptions::Method;

constexpr float PI = 3.14159265f;

// X[f] with X[F] = X[0] for loops (the frame after the last).
const float* frame_after(const MeshAnimation& a, int p, bool loops) {
    int q = p + 1;
    if (q >= a.num_frames) q = loops ? 0 : a.num_frames - 1;
    return a.frame(q);
}

float rms(const MeshAnimation& a, const float* x, const float* y, const std::vector<int32_t>& verts) {
    double s = 0;
    for (int32_t v : verts)
        for (int c = 0; c < 3; ++c) {
            double d = x[v * 3 + c] - y[v * 3 + c];
            s += d * d;
        }
    (void)a;
    return float(std::sqrt(s / double(std::max<size_t>(1, verts.size()))));
}

// Brute-force motion graph: natural successors plus the `per_node` cheapest
// jumps p → q (D = RMS of X[p+1] − X[q] over the group), q at least 3 frames
// from p+1.
Layer build_layer(const MeshAnimation& a, std::vector<int32_t> verts, bool loops, int per_node = 4, int blend = 4) {
    Layer L;
    int F = a.num_frames;
    L.num_frames = F;
    L.out.resize(size_t(F));
    L.vertices = verts;
    L.loops = loops;
    double step = 0;
    for (int p = 0; p + 1 < F; ++p) step += rms(a, a.frame(p), a.frame(p + 1), verts);
    L.frame_step_cost = float(step / std::max(1, F - 1));
    for (int p = 0; p < F; ++p) {
        if (p + 1 < F) L.out[size_t(p)].push_back({p + 1, 0.0f, 0});
        std::vector<std::pair<float, int>> cand;
        const float* next = frame_after(a, p, loops);
        for (int q = 0; q < F; ++q) {
            int gap = std::abs(q - (p + 1));
            if (loops) gap = std::min(gap, F - gap);
            if (gap < 3 && !(p == F - 1 && q == 0 && loops)) continue;
            cand.push_back({rms(a, next, a.frame(q), verts), q});
        }
        std::sort(cand.begin(), cand.end());
        for (int k = 0; k < per_node && k < int(cand.size()); ++k)
            L.out[size_t(p)].push_back({cand[size_t(k)].second, cand[size_t(k)].first, blend});
    }
    return L;
}

struct Synthetic {
    MeshAnimation anim;
    TemplateMotion tm;
};

// W x H sheet; columns x < W/2 are group 0 (period p0), the rest group 1 (p1).
// Metadata: arrow (1,0,0) in the first half of the clip, (0,0,0.4) in the second.
std::unique_ptr<Synthetic> make_sheet(int F = 120, int p0 = 20, int p1 = 30, int W = 8, int H = 4) {
    auto s = std::make_unique<Synthetic>();
    MeshAnimation& a = s->anim;
    a.num_vertices = W * H;
    a.num_frames = F;
    a.source_name = "sheet";
    for (int y = 0; y + 1 < H; ++y)
        for (int x = 0; x + 1 < W; ++x) {
            int v = y * W + x;
            a.triangles.push_back({v, v + 1, v + W});
            a.triangles.push_back({v + 1, v + W + 1, v + W});
        }
    a.positions.resize(size_t(F) * a.num_vertices * 3);
    std::vector<int32_t> g(size_t(a.num_vertices));
    for (int v = 0; v < a.num_vertices; ++v) g[size_t(v)] = (v % W) < W / 2 ? 0 : 1;
    for (int f = 0; f < F; ++f)
        for (int v = 0; v < a.num_vertices; ++v) {
            int x = v % W, y = v / W;
            float period = g[size_t(v)] == 0 ? float(p0) : float(p1);
            float* p = a.frame(f) + size_t(v) * 3;
            p[0] = float(x);
            p[1] = float(y) + 1.0f;
            p[2] = 0.4f * std::sin(2 * PI * f / period + 0.3f * x);
        }
    for (int f = 0; f < F; ++f) a.metadata.push_back(f < F / 2 ? Vec3f{1, 0, 0} : Vec3f{0, 0, 0.4f});
    TemplateMotion& tm = s->tm;
    tm.anim = &a;
    tm.group_of_vertex = g;
    std::vector<int32_t> v0, v1, all;
    for (int v = 0; v < a.num_vertices; ++v) {
        (g[size_t(v)] == 0 ? v0 : v1).push_back(v);
        all.push_back(v);
    }
    tm.layers.push_back(build_layer(a, v0, true));
    tm.layers.push_back(build_layer(a, v1, true));
    tm.whole = build_layer(a, all, true);
    tm.metadata = a.metadata;
    return s;
}

std::vector<Vec3f> turning_wind(int frames) {
    std::vector<Vec3f> t;
    for (int f = 0; f < frames; ++f) t.push_back(f < frames / 2 ? Vec3f{1, 0, 0} : Vec3f{0, 0, 0.4f});
    return t;
}

std::vector<InstanceRequest> grid_requests(int n, int frames, float spacing = 3.0f) {
    std::vector<InstanceRequest> r(static_cast<size_t>(n));
    int side = int(std::ceil(std::sqrt(double(n))));
    for (int i = 0; i < n; ++i) {
        r[size_t(i)].ground_xz = {spacing * float(i % side), spacing * float(i / side)};
        r[size_t(i)].target = turning_wind(frames);
        r[size_t(i)].seed = 1000 + uint64_t(i);
    }
    return r;
}

bool has_edge(const Layer& L, int p, int q) {
    for (const LayerEdge& e : L.out[size_t(p)])
        if (e.to == q) return true;
    return false;
}

SynthesisOptions options(Method m, int frames = 240) {
    SynthesisOptions o;
    o.frames = frames;
    o.method = m;
    return o;
}

TEST(Synthesis, CoversEveryFrameAndFollowsGraphEdges) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    for (Method m : {Method::layered, Method::traditional}) {
        auto req = grid_requests(12, 240);
        Plan plan = synthesize(tms, req, options(m));
        ASSERT_EQ(plan.instances.size(), req.size());
        int S = m == Method::layered ? 2 : 1;
        for (size_t i = 0; i < plan.instances.size(); ++i) {
            ASSERT_EQ(int(plan.instances[i].groups.size()), S);
            for (int g = 0; g < S; ++g) {
                const auto& pieces = plan.instances[i].groups[size_t(g)].pieces;
                int t = 0;
                for (const Piece& p : pieces) {
                    EXPECT_EQ(p.out_start, t);
                    EXPECT_GE(p.length, 1);
                    // The last piece may end with the output before its blend does.
                    if (&p != &pieces.back()) {
                        EXPECT_LE(p.blend, p.length);
                    }
                    t += p.length;
                }
                EXPECT_EQ(t, 240) << "output frames covered";
                const Layer& L = m == Method::layered ? s->tm.layers[size_t(g)] : s->tm.whole;
                std::vector<int32_t> w = plan_walk(plan, int(i), g);
                for (size_t k = 1; k < w.size(); ++k)
                    EXPECT_TRUE(has_edge(L, w[k - 1], w[k])) << "step " << w[k - 1] << "->" << w[k] << " at " << k;
            }
            EXPECT_LE(plan.instances[i].energy, plan.instances[i].energy_initial + 1e-3f);
        }
    }
}

TEST(Synthesis, NoPieceShorterThanMinPiece) {
    // Between two transitions every piece plays at least min_piece frames (the
    // first and the last may be cut by the ends of the output).
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    auto req = grid_requests(8, 240);
    for (int m : {1, 12}) {
        for (Method method : {Method::layered, Method::traditional}) {
            SynthesisOptions o = options(method);
            o.min_piece = m;
            Plan plan = synthesize(tms, req, o);
            int shortest = 1 << 30, transitions = 0;
            for (const InstancePlan& ip : plan.instances)
                for (const GroupTrack& g : ip.groups) {
                    transitions += int(g.pieces.size()) - 1;
                    for (size_t k = 1; k + 1 < g.pieces.size(); ++k) shortest = std::min(shortest, g.pieces[k].length);
                }
            EXPECT_GT(transitions, 8) << "the walks do jump";
            if (m == 1)
                EXPECT_LT(shortest, 12) << "without the rule, shorter pieces occur";
            else
                EXPECT_GE(shortest, 12) << "method " << int(method);
        }
    }
}

TEST(Synthesis, BlendWeightIsC1) {
    for (int k : {1, 2, 4, 10}) {
        EXPECT_FLOAT_EQ(blend_weight(-1, k), 1.0f);
        EXPECT_FLOAT_EQ(blend_weight(k, k), 0.0f);
        // The off-by-one of issue 12: the last blend frame still shows the outgoing motion.
        EXPECT_GT(blend_weight(k - 1, k), 0.0f) << k;
        EXPECT_LT(blend_weight(0, k), 1.0f) << k;
        for (int p = 0; p <= k; ++p) EXPECT_LE(blend_weight(p, k), blend_weight(p - 1, k));
    }
    EXPECT_FLOAT_EQ(blend_weight(0, 1), 0.5f) << "a 1-frame blend is the half-way pose, not a cut";
    // Slope at both ends vanishes: α(s) = 2s³ − 3s² + 1 sampled on a fine grid.
    int k = 1000;
    float d0 = (blend_weight(0, k) - blend_weight(-1, k)) * k;
    float d1 = (blend_weight(k, k) - blend_weight(k - 1, k)) * k;
    float mid = (blend_weight(k / 2, k) - blend_weight(k / 2 - 1, k)) * k;
    EXPECT_LT(std::abs(d0), 0.01f);
    EXPECT_LT(std::abs(d1), 0.01f);
    EXPECT_NEAR(mid, -1.5f, 0.01f);
}

TEST(Synthesis, EvaluateBlendsWithKovarWeights) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    auto req = grid_requests(8, 240);
    Plan plan = synthesize(tms, req, options(Method::traditional));
    PlanEvaluator ev(tms, plan);
    int N = s->anim.num_vertices, checked = 0;
    std::vector<float> x(size_t(N) * 3);
    for (size_t i = 0; i < plan.instances.size(); ++i) {
        const auto& pieces = plan.instances[i].groups[0].pieces;
        for (size_t k = 1; k < pieces.size(); ++k) {
            const Piece& p = pieces[k];
            const Piece& q = pieces[k - 1];
            for (int b = 0; b < std::min(p.blend, p.length); ++b) {
                ev.evaluate(int(i), float(p.out_start + b), x.data());
                const int F = s->anim.num_frames;
                int cont = q.src_start + q.length + b;
                float a = blend_weight(b, p.blend);
                for (int v = 0; v < N * 3; ++v) {
                    // Past the clip's end the outgoing motion carries on with its
                    // last step, plays the clip backwards or loops on (Piece::past_end).
                    float past = float(cont - (F - 1));
                    float out = cont < F                           ? s->anim.frame(cont)[v]
                                : p.past_end == PAST_END_BACKWARDS ? s->anim.frame(std::max(0, 2 * (F - 1) - cont))[v]
                                : p.past_end == PAST_END_LOOP_ON
                                    ? s->anim.frame(cont % F)[v]
                                    : (1 + past) * s->anim.frame(F - 1)[v] - past * s->anim.frame(F - 2)[v];
                    float want = a * out + (1 - a) * s->anim.frame(p.src_start + b)[v];
                    ASSERT_NEAR(x[size_t(v)], want, 1e-5f);
                }
                ++checked;
            }
        }
    }
    EXPECT_GT(checked, 0) << "the scene must contain blended transitions";
}

TEST(Synthesis, TurningWindLayeredAndTraditionalBeatNaive) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    auto req = grid_requests(16, 240);
    float err[3];
    for (Method m : {Method::layered, Method::traditional, Method::naive}) {
        Plan plan = synthesize(tms, req, options(m));
        err[int(m)] = compute_metrics(tms, req, plan, 4).constraint_error;
    }
    EXPECT_GT(err[2], 0.2f) << "naive looping ignores the wind";
    EXPECT_LT(err[0], 0.5f * err[2]);
    EXPECT_LT(err[1], 0.5f * err[2]);
}

TEST(Synthesis, NeighbourCheckBreaksLongRepeats) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    // Planted duplicates: pairs at the same spot with the same seed and wind.
    auto req = grid_requests(20, 240, 5.0f);
    for (size_t i = 1; i < req.size(); i += 2) {
        req[i].ground_xz = {req[i - 1].ground_xz[0] + 0.1f, req[i - 1].ground_xz[1]};
        req[i].seed = req[i - 1].seed;
    }
    SynthesisOptions o = options(Method::layered);
    o.overlap_run = 0;  // off: the duplicates repeat each other
    Plan raw = synthesize(tms, req, o);
    std::vector<int32_t> nn = nearest_neighbours(raw);
    int worst = 0;
    for (size_t i = 0; i < nn.size(); ++i) worst = std::max(worst, shared_run(raw, int(i), nn[i]));
    ASSERT_GE(worst, 60);

    o.overlap_run = 60;
    Plan fixed = synthesize(tms, req, o);
    PlanMetrics m = compute_metrics(tms, req, fixed, 2);
    EXPECT_LT(m.repetition_max, 60);
    EXPECT_EQ(m.repetition_pairs_over, 0);
    int redone = 0;
    for (const auto& ip : fixed.instances) redone += ip.resyntheses;
    EXPECT_GT(redone, 0);
}

TEST(Synthesis, SharedRunMatchesWalks) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    auto req = grid_requests(10, 240);
    for (auto& r : req) r.seed = 5;  // many shared stretches
    SynthesisOptions o = options(Method::layered);
    o.overlap_run = 0;
    Plan plan = synthesize(tms, req, o);
    for (int a = 0; a < 10; ++a)
        for (int b = 0; b < 10; ++b) {
            auto a0 = plan_walk(plan, a, 0), a1 = plan_walk(plan, a, 1);
            auto b0 = plan_walk(plan, b, 0), b1 = plan_walk(plan, b, 1);
            int best = 0, run = 0;
            for (int t = 0; t < 240; ++t) {
                run = a0[size_t(t)] == b0[size_t(t)] && a1[size_t(t)] == b1[size_t(t)] ? run + 1 : 0;
                best = std::max(best, run);
            }
            EXPECT_EQ(shared_run(plan, a, b), best);
        }
}

TEST(Synthesis, CheckedSharedRunCountsOnlyLongPieces) {
    // One group (traditional): a looping 200-frame clip; hand-made tracks.
    auto s = make_sheet(200);
    std::vector<TemplateMotion> tms = {s->tm};
    Plan plan;
    plan.options = options(Method::traditional, 240);
    auto inst = [&](std::vector<Piece> pieces) {
        InstancePlan ip;
        ip.groups.push_back({std::move(pieces)});
        plan.instances.push_back(ip);
    };
    // 0 and 1 identical: pieces of 30, 120 and 90 frames entered by transitions.
    std::vector<Piece> three = {{0, 0, 30, 0}, {30, 100, 120, 4}, {150, 10, 90, 4}};
    inst(three);
    inst(three);
    // 2 and 3 identical: a piece running through the loop's wrap (199 -> 0, no
    // transition) and a transition at frame 150.
    std::vector<Piece> wrap = {{0, 150, 50, 0}, {50, 0, 100, 0}, {150, 30, 90, 4}};
    inst(wrap);
    inst(wrap);
    EXPECT_EQ(shared_run(plan, 0, 1), 240);
    EXPECT_EQ(shared_run(tms, plan, 0, 1, 1), 240);
    EXPECT_EQ(shared_run(tms, plan, 0, 1, 90), 210) << "pieces of 120 and 90, consecutive";
    EXPECT_EQ(shared_run(tms, plan, 0, 1, 100), 120) << "only the 120-frame piece";
    EXPECT_EQ(shared_run(tms, plan, 0, 1, 121), 0) << "no piece that long";
    EXPECT_EQ(shared_run(tms, plan, 2, 3, 150), 150) << "the wrap continues the piece";
    EXPECT_EQ(shared_run(tms, plan, 2, 3, 151), 0);
    tms[0].whole.loops = false;
    EXPECT_EQ(shared_run(tms, plan, 2, 3, 150), 0) << "without a loop, 199 -> 0 is a transition";
    EXPECT_EQ(shared_run(tms, plan, 2, 3, 90), 190) << "pieces of 100 and 90, consecutive";
    EXPECT_EQ(shared_run(tms, plan, 2, 3, 95), 100);
}

TEST(Synthesis, NeighbourCheckComparesOnlyPiecesOfOverlapPieceFrames) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    // Planted duplicates (same spot, seed and wind); a high β favours long pieces.
    auto req = grid_requests(20, 240, 5.0f);
    for (size_t i = 1; i < req.size(); i += 2) {
        req[i].ground_xz = {req[i - 1].ground_xz[0] + 0.1f, req[i - 1].ground_xz[1]};
        req[i].seed = req[i - 1].seed;
    }
    SynthesisOptions o = options(Method::layered);
    o.beta = 4.0f;
    o.overlap_run = 0;
    Plan raw = synthesize(tms, req, o);
    std::vector<int32_t> nn = nearest_neighbours(raw);
    const int run = 40, piece = 40;
    int longest_piece = 0, planted = 0, exact = 0;
    for (const auto& ip : raw.instances)
        for (const auto& g : ip.groups)
            for (const auto& p : g.pieces) longest_piece = std::max(longest_piece, int(p.length));
    for (size_t i = 0; i < nn.size(); ++i) {
        planted += shared_run(tms, raw, int(i), nn[i], piece) >= run;
        exact = std::max(exact, shared_run(raw, int(i), nn[i]));
    }
    ASSERT_GT(planted, 0) << "some duplicates share a run inside pieces of >= " << piece << " frames";

    // Found and fixed.
    o.overlap_run = run;
    o.overlap_piece = piece;
    Plan fixed = synthesize(tms, req, o);
    std::vector<int32_t> nf = nearest_neighbours(fixed);
    int redone = 0;
    for (size_t i = 0; i < nf.size(); ++i) {
        EXPECT_LT(shared_run(tms, fixed, int(i), nf[i], piece), run) << "instance " << i;
        redone += fixed.instances[i].resyntheses;
    }
    EXPECT_GT(redone, 0);
    PlanMetrics m = compute_metrics(tms, req, fixed, 2);
    EXPECT_EQ(m.repetition_pairs_over, 0);
    EXPECT_LT(m.repetition_checked_max, run);
    EXPECT_LE(m.repetition_checked_max, m.repetition_max);

    // With overlap_piece above every piece (wraps merged, a run is at most the
    // output), nothing is compared: the plan is the unchecked one.
    ASSERT_GE(exact, run) << "the duplicates do repeat each other";
    o.overlap_piece = o.frames + 1;
    Plan unchecked = synthesize(tms, req, o);
    for (const auto& ip : unchecked.instances) EXPECT_EQ(ip.resyntheses, 0);
    for (size_t i = 0; i < raw.instances.size(); ++i) EXPECT_EQ(unchecked.instances[i].groups, raw.instances[i].groups);
    PlanMetrics mu = compute_metrics(tms, req, unchecked, 2);
    EXPECT_EQ(mu.repetition_checked_max, 0);
    EXPECT_EQ(mu.repetition_pairs_over, 0);
    EXPECT_GE(mu.repetition_max, run);
    std::printf("longest piece %d, planted pairs %d, re-syntheses %d\n", longest_piece, planted, redone);
}

TEST(Synthesis, NearestNeighboursMatchBruteForce) {
    Plan plan;
    uint64_t x = 12345;
    auto rnd = [&] {
        x = x * 6364136223846793005ull + 1442695040888963407ull;
        return float(x >> 40) / float(1 << 24);
    };
    for (int i = 0; i < 500; ++i) {
        InstancePlan ip;
        ip.template_index = i % 3;
        ip.ground_xz = {rnd() * 100 - 50, rnd() * 30};
        plan.instances.push_back(ip);
    }
    std::vector<int32_t> nn = nearest_neighbours(plan);
    for (int i = 0; i < 500; ++i) {
        float best = 1e30f;
        int bj = -1;
        for (int j = 0; j < 500; ++j) {
            if (j == i || plan.instances[size_t(j)].template_index != plan.instances[size_t(i)].template_index)
                continue;
            float dx = plan.instances[size_t(i)].ground_xz[0] - plan.instances[size_t(j)].ground_xz[0];
            float dz = plan.instances[size_t(i)].ground_xz[1] - plan.instances[size_t(j)].ground_xz[1];
            float d = dx * dx + dz * dz;
            if (d < best) {
                best = d;
                bj = j;
            }
        }
        EXPECT_EQ(nn[size_t(i)], bj) << i;
    }
}

TEST(Synthesis, PlanRoundTripIsByteIdentical) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    auto req = grid_requests(9, 240);
    Plan plan = synthesize(tms, req, options(Method::layered));
    plan.scene_hash = "0123456789abcdef";
    bltest::TempDir dir;
    auto path = dir.path() / "plan.bin";
    write_plan(path, plan);
    Plan back = read_plan(path);
    EXPECT_TRUE(back == plan);
    EXPECT_EQ(encode_plan(back), encode_plan(plan));
    EXPECT_EQ(back.scene_hash, "0123456789abcdef");
    EXPECT_EQ(back.options.method, Method::layered);
    EXPECT_EQ(back.num_pieces(), plan.num_pieces());

    std::string bytes = encode_plan(plan);
    std::string flipped = bytes;
    flipped[bytes.size() / 2] ^= 0x40;
    try {
        decode_plan(flipped);
        ADD_FAILURE() << "corrupt plan accepted";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), Exit::data);
    }
    EXPECT_THROW(decode_plan(bytes.substr(0, bytes.size() - 9)), Error);
    try {
        read_plan(dir.path() / "missing.bin");
        ADD_FAILURE();
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), Exit::no_input);
    }
}

// A plan whose one instance has `pieces` in its one group (options.frames = their span).
Plan plan_of_pieces(const std::vector<Piece>& pieces) {
    Plan plan;
    plan.scene_hash = "h";
    int64_t frames = 0;
    for (const Piece& p : pieces) frames += p.length;
    plan.options.frames = int(std::clamp<int64_t>(frames, 1, std::numeric_limits<int32_t>::max()));
    InstancePlan ip;
    ip.groups.push_back({pieces});
    plan.instances.push_back(ip);
    return plan;
}

TEST(Synthesis, PlanPiecesTakeAFewBytesEach) {
    // Every piece of a 10,000-frame walk of 5-frame pieces, with a blend on each.
    std::vector<Piece> pieces;
    for (int t = 0; t < 10000; t += 5)
        pieces.push_back({t, (t * 7) % 300, 5, t == 0 ? 0 : 4, t % 3 == 0 ? PAST_END_LOOP_ON : PAST_END_CARRY_ON});
    const Plan plan = plan_of_pieces(pieces);
    const Plan empty = plan_of_pieces({});
    const double per_piece = double(encode_plan(plan).size() - encode_plan(empty).size()) / double(pieces.size());
    EXPECT_LE(per_piece, 4.0);  // source frame < 2^14: 2 bytes; length, blend · 3 + past_end: 1 each
    EXPECT_TRUE(decode_plan(encode_plan(plan)) == plan);
}

TEST(Synthesis, CorruptPlanPiecesFailNamingTheByte) {
    // Lengths summing past 2^31 (fuzz_plan found an overflow there), a blend
    // longer than its piece and a zero length: each fails as corrupt data.
    const std::vector<std::vector<Piece>> bad = {
        {{0, 0, std::numeric_limits<int32_t>::max(), 0, 0}, {std::numeric_limits<int32_t>::max(), 0, 1, 0, 0}},
        {{0, 0, 4, 0, 0}, {4, 0, 4, 0, 0}, {8, 0, 2, 3, 0}, {10, 0, 1, 0, 0}},
        {{0, 0, 4, 0, 0}, {4, 0, 0, 0, 0}, {4, 0, 3, 0, 0}},
    };
    for (size_t i = 0; i < bad.size(); ++i) {
        Plan plan = plan_of_pieces(bad[i]);
        plan.options.frames = 1;
        try {
            decode_plan(encode_plan(plan), "bad.plan");
            ADD_FAILURE() << "case " << i << " accepted";
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), Exit::data) << i;
            EXPECT_EQ(e.describe().rfind("bad.plan: corrupt plan: pieces do not tile the output at byte ", 0), 0u)
                << e.describe();
        }
    }
}
TEST(Synthesis, SameSeedSameBytesAtOneAndTwoThreads) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    auto req = grid_requests(80, 240, 0.5f);
    for (size_t i = 0; i < req.size(); i += 3) req[i].seed = 7;  // some duplicates for the neighbour pass
    SynthesisOptions o = options(Method::layered);
    o.overlap_run = 40;
    set_thread_count(1);
    std::string one = encode_plan(synthesize(tms, req, o));
    set_thread_count(2);
    std::string two = encode_plan(synthesize(tms, req, o));
    set_thread_count(0);
    EXPECT_EQ(one, two);
}

TEST(Synthesis, EvaluateAtIntegerFramesShowsSourceOutsideBlends) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    auto req = grid_requests(6, 240);
    for (Method m : {Method::layered, Method::traditional, Method::naive}) {
        SynthesisOptions o = options(m);
        o.seam_band = 0.0f;  // seams blend groups; off here so every vertex shows its group's frame
        Plan plan = synthesize(tms, req, o);
        PlanEvaluator ev(tms, plan);
        int N = s->anim.num_vertices;
        std::vector<float> x(size_t(N) * 3);
        for (int i = 0; i < 6; ++i) {
            int S = int(plan.instances[size_t(i)].groups.size());
            std::vector<std::vector<int32_t>> walks;
            std::vector<std::vector<uint8_t>> in_blend;
            for (int g = 0; g < S; ++g) {
                walks.push_back(plan_walk(plan, i, g));
                std::vector<uint8_t> b(240, 0);
                for (const Piece& p : plan.instances[size_t(i)].groups[size_t(g)].pieces)
                    for (int k = 0; k < std::min(p.blend, p.length); ++k) b[size_t(p.out_start + k)] = 1;
                in_blend.push_back(b);
            }
            for (int t = 0; t < 240; t += 7) {
                ev.evaluate(i, float(t), x.data());
                for (int v = 0; v < N; ++v) {
                    int g = S == 1 ? 0 : s->tm.group_of_vertex[size_t(v)];
                    if (in_blend[size_t(g)][size_t(t)]) continue;
                    const float* src = s->anim.frame(walks[size_t(g)][size_t(t)]) + v * 3;
                    for (int c = 0; c < 3; ++c) ASSERT_FLOAT_EQ(x[size_t(v) * 3 + c], src[c]);
                }
            }
            // Fractional t interpolates the neighbouring frames (motion blur).
            std::vector<float> a(x.size()), b(x.size()), h(x.size());
            ev.evaluate(i, 100.0f, a.data());
            ev.evaluate(i, 101.0f, b.data());
            ev.evaluate(i, 100.25f, h.data());
            for (size_t k = 0; k < h.size(); ++k) ASSERT_NEAR(h[k], 0.75f * a[k] + 0.25f * b[k], 1e-5f);
        }
    }
}

TEST(Synthesis, PopRatioOfCleanLoopAndInjectedJump) {
    // One vertex on a circle: a clean loop of F frames.
    MeshAnimation a;
    int F = 40;
    a.num_vertices = 3;
    a.num_frames = F;
    a.triangles.push_back({0, 1, 2});
    for (int f = 0; f < F; ++f)
        for (int v = 0; v < 3; ++v) {
            float ang = 2 * PI * f / F;
            a.positions.insert(a.positions.end(), {std::cos(ang) + v, std::sin(ang), float(v == 2)});
        }
    TemplateMotion tm;
    tm.anim = &a;
    tm.whole = build_layer(a, {0, 1, 2}, true, 2, 0);
    std::vector<TemplateMotion> tms = {tm};
    std::vector<InstanceRequest> req(1);
    Plan plan;
    plan.options.frames = 120;
    plan.options.method = Method::naive;
    InstancePlan ip;
    // Clean loop: pieces of the whole clip back to back.
    ip.groups.resize(1);
    for (int t = 0; t < 120; t += F) ip.groups[0].pieces.push_back({t, 0, F, 0});
    plan.instances.push_back(ip);
    PlanMetrics clean = compute_metrics(tms, req, plan);
    EXPECT_NEAR(clean.pop_ratio, 1.0f, 1e-3f);
    EXPECT_EQ(clean.pop_fraction, 0.0f);
    float a_src = source_acceleration(a);
    EXPECT_NEAR(clean.a_src, a_src, 1e-6f);

    // Inject a cut from source frame 9 to 30 at output frame 50.
    plan.instances[0].groups[0].pieces = {
        {0, 0, 40, 0}, {40, 0, 10, 0}, {50, 30, 10, 0}, {60, 0, 40, 0}, {100, 0, 20, 0}};
    PlanMetrics jump = compute_metrics(tms, req, plan);
    // Expected: the largest second difference around the cut, from the source frames directly.
    auto accel = [&](int f0, int f1, int f2) {
        double s = 0;
        for (int k = 0; k < 9; ++k) {
            double d = double(a.frame(f2)[k]) - 2.0 * a.frame(f1)[k] + a.frame(f0)[k];
            s += d * d;
        }
        return float(std::sqrt(s / 3));
    };
    float expect = std::max(accel(8, 9, 30), accel(9, 30, 31)) / a_src;
    EXPECT_GT(expect, 10.0f);
    EXPECT_NEAR(jump.pop_ratio, expect, 1e-3f * expect);
    // Two frames of 117 pop (t = 49 and 50).
    EXPECT_NEAR(jump.pop_fraction, 2.0f / 118.0f, 1e-6f);
}

TEST(Synthesis, SeamBlendingReducesStretch) {
    auto s = make_sheet(120, 20, 30, 12, 6);
    std::vector<TemplateMotion> tms = {s->tm};
    auto req = grid_requests(8, 240);
    SynthesisOptions o = options(Method::layered);
    o.seam_band = 0.0f;
    Plan torn = synthesize(tms, req, o);
    o.seam_band = 0.3f;
    Plan sewn = synthesize(tms, req, o);
    // Groups start in step and keep to their seams: put group 1 40 frames
    // ahead (the loop played through) so that the halves part.
    for (Plan* plan : {&torn, &sewn})
        for (InstancePlan& ip : plan->instances)
            ip.groups[1].pieces = {{0, 40, 80, 0}, {80, 0, 120, 0}, {200, 0, 40, 0}};
    PlanMetrics mt = compute_metrics(tms, req, torn);
    PlanMetrics ms = compute_metrics(tms, req, sewn);
    EXPECT_GT(mt.seam_stretch_max, 0.0f) << "groups playing different frames stretch the seam";
    EXPECT_LT(ms.seam_stretch_mean, 0.5f * mt.seam_stretch_mean);

    PlanEvaluator ev(tms, sewn);
    const auto& sw = ev.seam_weights(0);
    for (int v = 0; v < s->anim.num_vertices; ++v) {
        float sum = 0;
        for (int k = sw.offsets[size_t(v)]; k < sw.offsets[size_t(v) + 1]; ++k) sum += sw.weights[size_t(k)];
        EXPECT_NEAR(sum, 1.0f, 1e-5f);
    }
}

TEST(Synthesis, IncrementalEditKeepsUntouchedInstancesAndImproves) {
    auto s = make_sheet();
    std::vector<TemplateMotion> tms = {s->tm};
    auto req = grid_requests(24, 480);
    SynthesisOptions o = options(Method::layered, 480);
    Plan before = synthesize(tms, req, o);
    // Edit: the wind of half the instances turns back over frames 300..400.
    for (size_t i = 0; i < req.size(); i += 2)
        for (int t = 300; t < 400; ++t) req[i].target[size_t(t)] = {1, 0, 0};
    Plan scratch = synthesize(tms, req, o);
    Plan incr = synthesize(tms, req, o, &before);
    double e_incr = 0, e_scratch_initial = 0;
    for (size_t i = 0; i < req.size(); ++i) {
        e_incr += incr.instances[i].energy;
        e_scratch_initial += scratch.instances[i].energy_initial;
        if (i % 2 == 1) {
            EXPECT_TRUE(incr.instances[i] == before.instances[i]) << "untouched instance " << i;
        }
    }
    EXPECT_LE(e_incr, e_scratch_initial);
    EXPECT_FALSE(incr.instances[0] == before.instances[0]);
    // Changed options fall back to a full synthesis.
    SynthesisOptions o2 = o;
    o2.beta = 2.0f;
    EXPECT_EQ(encode_plan(synthesize(tms, req, o2, &before)), encode_plan(synthesize(tms, req, o2)));
}

TEST(Synthesis, DynamicInstanceFollowsItsRootPath) {
    // A "walker": the sheet translating along +x at 1 m/s in the source.
    auto s = make_sheet(120, 20, 30);
    MeshAnimation& a = s->anim;
    for (int f = 0; f < a.num_frames; ++f) {
        // Translate at 1 m/s along +x; keep the centroid's z still so that the root speed is exactly 1.
        double cz = 0;
        for (int v = 0; v < a.num_vertices; ++v) cz += a.frame(f)[v * 3 + 2];
        cz /= a.num_vertices;
        for (int v = 0; v < a.num_vertices; ++v) {
            a.frame(f)[v * 3] += float(f) / a.fps;
            a.frame(f)[v * 3 + 2] -= float(cz);
        }
    }
    a.metadata.clear();
    s->tm.metadata.clear();
    s->tm.dynamic = true;
    const RootMotion root = compute_root_motion(a);  // what analysis computes for a dynamic template
    s->tm.root = &root;
    std::vector<TemplateMotion> tms = {s->tm};
    std::vector<InstanceRequest> req(1);
    SynthesisOptions o = options(Method::traditional, 200);
    for (int t = 0; t < 200; ++t) req[0].root_path.push_back({0.0f, float(t) / o.fps, -PI / 2});
    Plan plan;
    for (bool lock : {false, true}) {
        o.foot_lock = lock;
        plan = synthesize(tms, req, o);
        ASSERT_EQ(plan.instances[0].root_path.size(), 200u);
        PlanEvaluator ev(tms, plan);
        std::vector<float> x(size_t(a.num_vertices) * 3);
        for (int t : {0, 13, 26, 39, 52, 65, 78, 91, 104, 117, 130, 143, 156, 169, 182, 195, 199}) {
            ev.evaluate(0, float(t), x.data());
            double cx = 0, cz = 0;
            for (int v = 0; v < a.num_vertices; ++v) {
                cx += x[size_t(v) * 3];
                cz += x[size_t(v) * 3 + 2];
            }
            cx /= a.num_vertices;
            cz /= a.num_vertices;
            // In-place motion has its centroid at the root; heading −90° turns local +x to +z.
            // Foot lock paces the root by the source's own (here nearly uniform)
            // advance within a window, and meets the path at the last frame.
            double tol = lock && t != 199 ? 1e-2 : 1e-3;
            EXPECT_NEAR(cx, 0.0, 1e-3) << "t " << t << " lock " << lock;
            EXPECT_NEAR(cz, float(t) / o.fps, tol) << "t " << t << " lock " << lock;
        }
    }
    PlanMetrics m = compute_metrics(tms, req, plan);
    EXPECT_LT(m.constraint_error, 0.2f) << "path speed 1 m/s matches the source's";
}

TEST(Synthesis, ExtractedHeadingOfARotatedSourceIsItsYaw) {
    MeshAnimation dove = make_sample("dove", SampleOptions{});
    std::vector<RootPose> r0 = extract_root_motion(dove);
    // The dove walks +z (heading −90°, RootPose convention), swaying a little.
    float h = authored_heading(r0);
    EXPECT_NEAR(h, -PI / 2, 0.05f);
    float dx = r0.back().x - r0.front().x, dz = r0.back().z - r0.front().z;
    EXPECT_NEAR(h, std::atan2(-dz, dx), 0.05f) << "the authored heading is the direction of travel";
    for (float yaw : {0.7f, -2.5f, 3.0f}) {
        MeshAnimation a = dove;
        float c = std::cos(yaw), s = std::sin(yaw);
        for (size_t i = 0; i < a.positions.size(); i += 3) {
            float x = a.positions[i], z = a.positions[i + 2];
            a.positions[i] = c * x + s * z;  // R_y(yaw)
            a.positions[i + 2] = -s * x + c * z;
        }
        std::vector<RootPose> r = extract_root_motion(a);
        for (size_t f = 0; f < r.size(); ++f)
            EXPECT_NEAR(std::remainder(r[f].heading - r0[f].heading - yaw, 2 * PI), 0.0f, 1e-3f)
                << "yaw " << yaw << " frame " << f;
    }
    // A turning walk: frame f turned by ω f about the origin (the dove walks an
    // arc and turns with it): the heading changes by ω f on top of its own sway.
    MeshAnimation a = dove;
    const float omega = 0.08f;
    for (int f = 0; f < a.num_frames; ++f) {
        float c = std::cos(omega * f), s = std::sin(omega * f);
        float* p = a.frame(f);
        for (int v = 0; v < a.num_vertices; ++v) {
            float x = p[v * 3], z = p[v * 3 + 2];
            p[v * 3] = c * x + s * z;
            p[v * 3 + 2] = -s * x + c * z;
        }
    }
    std::vector<RootPose> rt = extract_root_motion(a);
    for (size_t f = 0; f < rt.size(); ++f)
        EXPECT_NEAR((rt[f].heading - rt[0].heading) - (r0[f].heading - r0[0].heading), omega * float(f), 1e-3f) << f;
    // In-place motion faces the authored heading in every frame: the turn is gone.
    std::vector<float> X = in_place_positions(a, rt);
    MeshAnimation still = a;
    still.positions = X;
    std::vector<RootPose> rs = extract_root_motion(still);
    for (size_t f = 0; f < rs.size(); ++f) EXPECT_NEAR(rs[f].heading - rs[0].heading, 0.0f, 1e-3f) << f;
}

// A walker: a body block moving at 1 m/s along +x and two feet that stand
// still on the ground (y = 0) during stance and swing forward at 2 m/s,
// lifted, while the other foot stands. Period P frames, F = 4P.
struct Walker {
    MeshAnimation anim, in_place;
    RootMotion root;
    TemplateMotion tm;
};

std::unique_ptr<Walker> make_walker(int P = 24) {
    auto w = std::make_unique<Walker>();
    MeshAnimation& a = w->anim;
    int F = 4 * P, body = 16;
    a.num_vertices = body + 2;
    a.num_frames = F;
    for (int v = 0; v + 2 < body; v += 2) a.triangles.push_back({v, v + 1, v + 2});
    a.triangles.push_back({body, body + 1, 0});
    float fps = a.fps, v_mps = 1.0f;
    float stride = 2.0f * v_mps * float(P) / fps;  // each foot moves this far per period
    for (int f = 0; f < F; ++f) {
        float x = v_mps * float(f) / fps;
        for (int v = 0; v < body; ++v)
            a.positions.insert(a.positions.end(), {x + 0.1f * float(v % 4), 1.0f + 0.1f * float(v / 4), 0.0f});
        for (int foot = 0; foot < 2; ++foot) {
            // Phase in [0, 1): stance in the first half (planted), swing in the second.
            float ph = std::fmod(float(f) / float(P) + 0.5f * float(foot), 1.0f);
            float cycle = std::floor(float(f) / float(P) + 0.5f * float(foot));
            float fx, fy;
            if (ph < 0.5f) {
                fx = cycle * stride;
                fy = 0.0f;
            } else {
                fx = cycle * stride + stride * (ph - 0.5f) * 2.0f;
                fy = 0.3f * std::sin(PI * (ph - 0.5f) * 2.0f) + 0.05f;
            }
            a.positions.insert(a.positions.end(), {fx - 0.5f * stride, fy, 0.2f * float(foot)});
        }
    }
    // The layer is built on the in-place motion (what synthesis plays).
    w->in_place = a;
    std::vector<RootPose> root = extract_root_motion(a);
    for (int f = 0; f < F; ++f)
        for (int v = 0; v < a.num_vertices; ++v) {
            w->in_place.frame(f)[v * 3] -= root[size_t(f)].x;
            w->in_place.frame(f)[v * 3 + 2] -= root[size_t(f)].z;
        }
    std::vector<int32_t> all;
    for (int v = 0; v < a.num_vertices; ++v) all.push_back(v);
    w->tm.anim = &a;
    w->tm.whole = build_layer(w->in_place, all, true, 3, 0);
    w->tm.dynamic = true;
    w->root = compute_root_motion(a);
    w->tm.root = &w->root;
    return w;
}

TEST(Synthesis, FootSlidingLowWhenPathSpeedMatchesTheGait) {
    auto w = make_walker();
    std::vector<TemplateMotion> tms = {w->tm};
    SynthesisOptions o = options(Method::traditional, 192);
    o.overlap_run = 0;
    auto run = [&](float speed) {
        std::vector<InstanceRequest> req(1);
        for (int t = 0; t < o.frames; ++t) req[0].root_path.push_back({speed * float(t) / o.fps, 0.0f, 0.0f});
        Plan plan = synthesize(tms, req, o);
        return compute_metrics(tms, req, plan).foot_sliding_mps;
    };
    float matched = run(1.0f);
    float still = run(0.0f);
    float fast = run(2.0f);
    // Standing still plays the gait on the spot: planted feet slide back at about the body speed.
    EXPECT_GT(still, 0.7f);
    EXPECT_LT(matched, 0.25f * still);
    EXPECT_GT(fast, 0.7f);
}

}  // namespace
