#include "synthesis/synthesis.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "base/error.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/parallel.h"
#include "synthesis/internal.h"
#include "synthesis/plan.h"

namespace synth {

using Method = SynthesisOptions::Method;
using namespace detail;

const RootMotion& TemplateMotion::root_motion() const {
    if (!root || root->track.size() != size_t(anim ? anim->num_frames : -1))
        fail(Exit::internal, FileLoc{anim ? anim->source_name : std::string()},
             "synthesis: a dynamic template without its root motion (Analysis::root)");
    return *root;
}

float blend_weight(int p, int k) {
    if (k <= 0) return 0.0f;
    // k + 1 intervals: the weight is 1 just before the blend and 0 just after
    // it, never 0 inside it (a 1-frame blend is a half-way frame, not a cut).
    float s = float(p + 1) / float(k + 1);
    s = std::clamp(s, 0.0f, 1.0f);
    return 2.0f * s * s * s - 3.0f * s * s + 1.0f;
}

namespace detail {

std::vector<int32_t> track_walk(const GroupTrack& track, int frames) {
    std::vector<int32_t> w(size_t(std::max(0, frames)), 0);
    for (const Piece& p : track.pieces)
        for (int i = 0; i < p.length && p.out_start + i < frames; ++i) w[size_t(p.out_start + i)] = p.src_start + i;
    return w;
}

float reference_speed(const TemplateMotion& tm, float speed_ref_mps) {
    if (speed_ref_mps > 0.0f) return speed_ref_mps;
    float top = tm.root_motion().top_speed;
    return top > 1e-6f ? top : 1.0f;
}

std::vector<Vec3f> group_metadata(const TemplateMotion& tm, const Layer& layer, float speed_ref_mps) {
    int F = tm.anim->num_frames;
    auto fits = [&](const std::vector<Vec3f>& m) { return int(m.size()) == F; };
    std::vector<Vec3f> c;
    if (fits(layer.metadata))
        c = layer.metadata;
    else if (fits(tm.metadata))
        c = tm.metadata;
    else if (fits(tm.anim->metadata))
        c = tm.anim->metadata;
    if (!tm.dynamic) {
        if (c.empty()) c.assign(size_t(F), Vec3f{0, 0, 0});
        return c;
    }
    const std::vector<RootPose>& root = tm.root_motion().track;
    if (c.empty()) {
        // Without authored arrows, a creature's arrow is its own root velocity.
        c.assign(size_t(F), Vec3f{0, 0, 0});
        float ref = reference_speed(tm, speed_ref_mps);
        for (int f = 0; F > 1 && f < F; ++f) {
            int a = std::min(f, F - 2), b = a + 1;
            float vx = (root[size_t(b)].x - root[size_t(a)].x) * tm.anim->fps / ref;
            float vz = (root[size_t(b)].z - root[size_t(a)].z) * tm.anim->fps / ref;
            c[size_t(f)] = {vx, 0.0f, vz};
        }
    }
    // Arrows of a dynamic source are seen from its in-place motion, which faces
    // the authored heading in every frame (in_place_positions).
    float h_ref = tm.root_motion().heading;
    for (int f = 0; f < F; ++f) {
        float d = root[size_t(f)].heading - h_ref;
        float cs = std::cos(d), sn = std::sin(d);
        Vec3f& v = c[size_t(f)];
        v = {cs * v[0] - sn * v[2], v[1], sn * v[0] + cs * v[2]};
    }
    return c;
}

std::vector<Vec3f> request_target(const TemplateMotion& tm, const InstanceRequest& req,
                                  const SynthesisOptions& options) {
    int n = options.frames;
    std::vector<Vec3f> t(size_t(n), Vec3f{0, 0, 0});
    if (!req.target.empty()) {
        for (int i = 0; i < n; ++i) t[size_t(i)] = req.target[size_t(std::min<int>(i, int(req.target.size()) - 1))];
    } else if (tm.dynamic && req.root_path.size() >= 2) {
        // Desired speed in the instance's own heading frame, |.| relative to the reference speed.
        float ref = reference_speed(tm, options.speed_ref_mps);
        int m = int(req.root_path.size());
        for (int i = 0; i < n; ++i) {
            int a = std::min(i, m - 2), b = a + 1;
            const RootPose& p = req.root_path[size_t(a)];
            float dx = (req.root_path[size_t(b)].x - p.x) * options.fps / ref;
            float dz = (req.root_path[size_t(b)].z - p.z) * options.fps / ref;
            float c = std::cos(p.heading), s = std::sin(p.heading);
            Vec3f v = {c * dx - s * dz, 0.0f, s * dx + c * dz};
            float len = std::hypot(v[0], v[2]);
            if (len > 1.0f) v = {v[0] / len, 0.0f, v[2] / len};
            t[size_t(i)] = v;
        }
    }
    return t;
}

}  // namespace detail

namespace {

constexpr float INF = std::numeric_limits<float>::infinity();

// Read-only facts about one group's layer, shared by every instance.
struct GroupPrep {
    const Layer* layer = nullptr;
    int F = 0;
    std::vector<Vec3f> meta;
    std::vector<uint8_t> alive;
    std::vector<int32_t> natural_run;  // frames reachable from p by natural steps, p included
    float inv_step = 1.0f;
    float weight = 1.0f;  // share of the template's vertices
    // Edges flattened (CSR) with their E cost: 0 for p → p+1, D/d_step + β otherwise.
    std::vector<int32_t> e_start, e_to;
    std::vector<float> e_cost;
    std::vector<uint8_t> e_jump;      // 1 unless p → p+1
    std::vector<int32_t> e_blend;     // frames the jump is blended over (0 for the natural step)
    std::vector<int32_t> e_past_end;  // how its outgoing motion goes on past the clip's end (Piece::past_end)
    // 1: a jump of the whole mesh's graph this group's own lacks, taken only
    // by all moving groups at once (add_joint_jumps): no search of the group
    // alone takes it (land_ok 0), a joint walk may (walk_valid `together`).
    std::vector<uint8_t> e_joint;
    bool pops = false;    // no walk keeps every transition under the pop bound
    bool turned = false;  // a blended turn was added (add_turn): the graph was too sparse
    // Shortest piece m: SynthesisOptions::min_piece, or less where the layer
    // cannot be walked forever with pieces that long.
    int min_piece = 1;
    // Walk states (frame p, age a = frames its piece has played, capped at m)
    // from which a walk can go on forever with no piece shorter than m: the
    // walks never enter any other, so none is ever cornered at a dead end.
    std::vector<uint8_t> viable;  // F·m, index p·m + a − 1

    std::vector<uint8_t> land_ok;  // per edge: a jump may land at its target (viable at age 1)

    // The exact pass's tables (exact_pass; finish_group builds them). States
    // are age-major, (a − 1)·F + p, so that one age's natural steps are one
    // contiguous shifted add.
    std::vector<float> into;        // F·m: the natural step's cost into (q, a), +inf where it may not go
    std::vector<int32_t> j_start;   // F + 1: the landable jumps into q, [j_start[q], j_start[q + 1]), cheapest first
    std::vector<int32_t> j_edge;    // their edge indices in the CSR above
    std::vector<int32_t> j_from;    // the frames they leave
    std::vector<float> j_cost;      // their E costs without the seam
    std::vector<float> j_least;     // F: the cheapest landable jump's cost into q (+inf: none)
    std::vector<float> mx, my, mz;  // F: the metadata arrows, by component
    // blend_weight(j, k) for j < k of every blend length k an edge has, from
    // blend_w_at[k] (−1 where none has it): the seam term of each jump a
    // search weighs reads them, and they cost a division each.
    std::vector<float> blend_w;
    std::vector<int32_t> blend_w_at;
    float cheapest_jump = INF;  // the least j_cost: what any jump of a walk costs at least

    bool has_next(int p) const { return natural_run[size_t(p)] > 1; }
    // The edge p → q (its index in the CSR), or −1 where the graph has none.
    int32_t find_edge(int p, int32_t q) const {
        for (int32_t k = e_start[size_t(p)]; k < e_start[size_t(p) + 1]; ++k)
            if (e_to[size_t(k)] == q) return k;
        return -1;
    }
    bool is_viable(int p, int age) const { return viable[size_t(p) * size_t(min_piece) + size_t(age - 1)] != 0; }
    // Edges of p a state of this age may take: [e_start[p], end) (the natural
    // step comes first, so a young piece's range stops after it).
    int32_t edges_end(int p, int age) const {
        if (age >= min_piece) return e_start[size_t(p) + 1];
        return e_start[size_t(p)] + (has_next(p) && e_start[size_t(p)] < e_start[size_t(p) + 1] ? 1 : 0);
    }
    // Edge k out of state (p, age) within edges_end: the age it leads to (0 = not viable).
    int next_age(int age, int32_t k) const {
        if (e_jump[size_t(k)]) return land_ok[size_t(k)] ? 1 : 0;
        int a = std::min(min_piece, age + 1);
        return is_viable(e_to[size_t(k)], a) ? a : 0;
    }
};

// The viable states of GroupPrep for pieces of at least m frames (a backward
// fixpoint: a state dies when every allowed move leads to dead states).
// Returns whether any fully aged state survives.
bool compute_viable(GroupPrep& g, int m) {
    const size_t S = size_t(g.F) * size_t(m);
    auto id = [m](int p, int a) { return size_t(p) * size_t(m) + size_t(a - 1); };
    // The moves (state -> state) as reversed CSR: predecessors of each state.
    auto for_each_move = [&](auto&& f) {
        for (int p = 0; p < g.F; ++p)
            for (int a = 1; a <= m; ++a)
                for (int32_t k = g.e_start[size_t(p)]; k < g.e_start[size_t(p) + 1]; ++k) {
                    int na = g.e_jump[size_t(k)] ? (a >= m ? 1 : 0) : std::min(m, a + 1);
                    if (na > 0) f(id(p, a), id(g.e_to[size_t(k)], na));
                }
    };
    std::vector<int32_t> live_out(S, 0), pred_start(S + 1, 0);
    for_each_move([&](size_t from, size_t to) {
        live_out[from]++;
        pred_start[to + 1]++;
    });
    for (size_t st = 0; st < S; ++st) pred_start[st + 1] += pred_start[st];
    std::vector<int32_t> preds(static_cast<size_t>(pred_start[S])), fill(pred_start.begin(), pred_start.end() - 1);
    for_each_move([&](size_t from, size_t to) { preds[size_t(fill[to]++)] = int32_t(from); });
    g.viable.assign(S, 1);
    std::vector<int32_t> dead;
    for (size_t st = 0; st < S; ++st)
        if (live_out[st] == 0 || !g.alive[st / size_t(m)]) {
            g.viable[st] = 0;
            dead.push_back(int32_t(st));
        }
    while (!dead.empty()) {
        int32_t st = dead.back();
        dead.pop_back();
        for (int32_t k = pred_start[size_t(st)]; k < pred_start[size_t(st) + 1]; ++k) {
            int32_t pr = preds[size_t(k)];
            if (g.viable[size_t(pr)] && --live_out[size_t(pr)] == 0) {
                g.viable[size_t(pr)] = 0;
                dead.push_back(pr);
            }
        }
    }
    for (int p = 0; p < g.F; ++p)
        if (g.viable[id(p, m)]) return true;
    return false;
}

// A fitted blend: its frames (−1 − k_max: no blend up to the longest keeps
// the jump under the bound) and how its outgoing motion goes on past the
// clip's end (Piece::past_end).
struct FittedBlend {
    int32_t frames = 0;
    int32_t past_end = PAST_END_CARRY_ON;
};

// Cost per unit of seam stretch (how far a seam edge leaves its source range,
// relative to rest length) per output frame, in E's units: a 3.3 % stretch
// weighs like a full mismatch of the arrow, so the groups keep to frames
// whose seams the source could show (20, a 5 % stretch, left the six-strip
// composite's narrow strips at 10.4 % while two neighbours blended at once).
constexpr float SEAM_WEIGHT = 30.0f;

// Layered: the most passes that search each group again against all its
// neighbours' walks. Each is a round of coordinate descent on the groups' joint
// E; they stop early once no walk changes (most instances settle in two).
constexpr int MAX_SECOND_PASSES = 4;

// The beam of the DP over the whole output, in multiples of SynthesisOptions::beam.
constexpr int WHOLE_BEAM_FACTOR = 4;

struct TemplatePrep {
    std::vector<GroupPrep> groups;
    std::vector<detail::SeamCoupling> couplings;  // layered, S > 1
    // Layered, S > 1: per frame p, the jumps p → to every group's graph has,
    // fitted on the whole mesh (harmonize_blends: when all groups take one
    // together, the mesh jumps as a whole).
    std::vector<std::vector<std::pair<int32_t, FittedBlend>>> together;
    // Layered, S > 1: the walks every responding group's graph can take
    // (joint_group; F = 0 when none goes on forever) and those groups.
    GroupPrep joint;
    std::vector<size_t> moving;
    // Dynamic: the source root's advance into each frame, the group whose walk
    // drives the root (it holds the ground contacts) and the re-timing window.
    std::vector<float> advance;
    int contact_group = 0;
    int lock_window = 0;
};

// The group holding most ground contacts (vertex-frames within 2 % of the
// height above the lowest point) of the in-place motion.
int find_contact_group(const TemplateMotion& tm, Method method, const std::vector<float>& X) {
    int S = group_count(tm, method);
    if (S <= 1) return 0;
    const MeshAnimation& a = *tm.anim;
    const int N = a.num_vertices, F = a.num_frames;
    std::vector<int32_t> gov(size_t(N), 0);
    if (int(tm.group_of_vertex.size()) == N) {
        gov = tm.group_of_vertex;
    } else {
        for (int g = 0; g < S; ++g)
            for (int32_t v : tm.layers[size_t(g)].vertices) gov[size_t(v)] = g;
    }
    float lo = INF, hi = -INF;
    for (size_t i = 1; i < X.size(); i += 3) {
        lo = std::min(lo, X[i]);
        hi = std::max(hi, X[i]);
    }
    float cut = lo + 0.02f * (hi - lo);
    std::vector<int64_t> hits(size_t(S), 0);
    for (int f = 0; f < F; ++f)
        for (int v = 0; v < N; ++v)
            if (X[(size_t(f) * N + v) * 3 + 1] <= cut) hits[size_t(std::clamp(gov[size_t(v)], 0, S - 1))]++;
    return int(std::max_element(hits.begin(), hits.end()) - hits.begin());
}

// Foot lock: move along the path's samples (by arc length) so that output frame
// t advances in proportion to what the source's root advanced into the frame
// the contact group shows, scaled in each window of `window` frames so that the
// path's own position is met at every window's end (and so at the last frame).
void lock_feet(std::vector<RootPose>& path, const std::vector<int32_t>& walk, const std::vector<float>& advance,
               int window) {
    const int T = int(path.size());
    if (T < 2 || int(walk.size()) < T || window < 1) return;
    std::vector<double> L(size_t(T), 0.0);
    for (int t = 1; t < T; ++t)
        L[size_t(t)] = L[size_t(t - 1)] + std::hypot(double(path[size_t(t)].x) - path[size_t(t - 1)].x,
                                                     double(path[size_t(t)].z) - path[size_t(t - 1)].z);
    if (!(L.back() > 0.0)) return;
    std::vector<double> cum(size_t(T), 0.0);
    for (int t0 = 0; t0 + 1 < T; t0 += window) {
        int t1 = std::min(t0 + window, T - 1);
        double A = 0;
        for (int t = t0 + 1; t <= t1; ++t) A += advance[size_t(walk[size_t(t)])];
        double D = L[size_t(t1)] - L[size_t(t0)], part = 0;
        for (int t = t0 + 1; t <= t1; ++t) {
            part += advance[size_t(walk[size_t(t)])];
            cum[size_t(t)] =
                A > 1e-12 ? L[size_t(t0)] + D * part / A : L[size_t(t0)] + D * double(t - t0) / double(t1 - t0);
        }
        cum[size_t(t1)] = L[size_t(t1)];
    }
    std::vector<RootPose> out(static_cast<size_t>(T));
    size_t k = 0;
    for (int t = 0; t < T; ++t) {
        double s = cum[size_t(t)];
        while (k + 2 < size_t(T) && (L[k + 1] < s || L[k + 1] == L[k])) ++k;
        const RootPose& a = path[k];
        const RootPose& b = path[k + 1];
        double span = L[k + 1] - L[k];
        float u = span > 0 ? float(std::clamp((s - L[k]) / span, 0.0, 1.0)) : 1.0f;
        float dh = std::remainder(b.heading - a.heading, 2.0f * float(M_PI));
        out[size_t(t)] = {a.x + u * (b.x - a.x), a.z + u * (b.z - a.z), a.heading + u * dh};
        if (t > 0) {
            // Continuous headings: the evaluator interpolates between frames.
            float prev = out[size_t(t) - 1].heading;
            out[size_t(t)].heading = prev + std::remainder(out[size_t(t)].heading - prev, 2.0f * float(M_PI));
        }
    }
    path.swap(out);
}

bool has_positions(const MeshAnimation& a) {
    return a.num_vertices > 0 && a.positions.size() >= size_t(a.num_frames) * size_t(a.num_vertices) * 3;
}

// Blends are fitted on the positions the evaluator plays; naive looping cuts
// and needs none. Without positions (a caller that only walks graphs) blends
// stay Eq. 1's; so do a walker's, whose planted feet a crossfade would slide.
// A flyer (gait estimated, no ground contact) has no feet to slide: its loop
// wrap is blended like a stationary clip's.
bool fits_blends(const TemplateMotion& tm, Method method) {
    if (method == Method::naive || !has_positions(*tm.anim)) return false;
    return !tm.dynamic || tm.gait.flies();
}

// Frames of the largest blend fitted and the pop bound (issue 12): a
// transition is blended long enough that a_t stays within POP_LIMIT × a_src
// of the group (a margin under the 2 × a_src the metrics count as a pop).
constexpr int MAX_BLEND = 24;
constexpr float POP_LIMIT = 1.8f;

// Blend per edge of `out`, from Eq. 1's length upwards.
// With `whole` (layered, the seam band carrying the group onto its
// neighbours), a blend must also keep the whole mesh's a_t under the bound.
// A blend whose outgoing motion may run past the clip's end is fitted with
// each way of going on (detail::continuation); of those that fit, the one
// that bends the mesh least (BlendFitter::bend) is kept, carrying on first
// on a tie.
std::vector<std::vector<FittedBlend>> fit_blends(const std::vector<std::vector<LayerEdge>>& out,
                                                 const detail::BlendFitter& fitter, int F,
                                                 const detail::BlendFitter* whole = nullptr) {
    const int k_max = std::clamp(F / 2, 1, MAX_BLEND);
    auto fit_one = [&](int p, const LayerEdge& e, int32_t past_end) {
        // A loop's own wrap is fitted too: its seam may be a small jump.
        int k = fitter.fit(p, e.to, e.blend_frames, k_max, POP_LIMIT, past_end);
        // Both bounds: each fit is the shortest from its floor, so step the
        // floor up to the longer until both agree.
        for (int guard = 0; whole && k >= 0 && guard < 2 * MAX_BLEND; ++guard) {
            int kw = whole->fit(p, e.to, k, k_max, POP_LIMIT, past_end);
            if (kw == k || kw < 0) {
                k = kw;
                break;
            }
            k = fitter.fit(p, e.to, kw, k_max, POP_LIMIT, past_end);
        }
        return k;
    };
    const detail::BlendFitter& shape = whole ? *whole : fitter;
    std::vector<std::vector<FittedBlend>> blend(static_cast<size_t>(F));
    for (int p = 0; p < F; ++p)
        for (const LayerEdge& e : out[size_t(p)]) {
            if (e.to == p + 1) {
                blend[size_t(p)].push_back({0, PAST_END_CARRY_ON});
                continue;
            }
            FittedBlend best{fit_one(p, e, PAST_END_CARRY_ON), PAST_END_CARRY_ON};
            // The outgoing motion reaches past the end (the whole-mesh a_t
            // reads two frames beyond the blend): the other ways may do better.
            if (p + k_max + 2 >= F) {
                float best_bend = best.frames >= 0 ? shape.bend(p, e.to, best.frames, best.past_end) : INF;
                for (int32_t way : {PAST_END_BACKWARDS, PAST_END_LOOP_ON}) {
                    if (way == PAST_END_LOOP_ON && !fitter.loops()) continue;
                    int k = fit_one(p, e, way);
                    if (k < 0) continue;
                    float b = shape.bend(p, e.to, k, way);
                    if (b < best_bend) best = {k, way}, best_bend = b;
                }
            }
            // Unfit: if the graph must admit it, the longest blend pops least.
            if (best.frames < 0) best = {-1 - k_max, PAST_END_CARRY_ON};
            blend[size_t(p)].push_back(best);
        }
    return blend;
}

// Short or non-looping clips whose graph keeps under half the frames (a
// creature's single gesture, a 30-frame arm): rather than replay the few
// frames of a small cycle, add a turn from late in the clip back to early in
// it that spans at least half the clip, blended (the outgoing motion carried
// on past its end, detail::continuation) as long as the pop bound needs.
// The pairs closest in pose are tried; the best one that fits is added, or
// the least popping one when none fits. Returns whether a turn was added.
bool add_turn(std::vector<std::vector<LayerEdge>>& out, std::vector<uint8_t>& alive, const detail::BlendFitter& fitter,
              int F, float frame_step_cost) {
    const int span_min = (F + 1) / 2;
    struct Pair {
        float d;
        int p, to;
    };
    std::vector<Pair> pairs;
    for (int p = span_min - 1; p < F; ++p)
        for (int to = 0; to + span_min <= p + 1; ++to) pairs.push_back({fitter.distance(p, to), p, to});
    if (pairs.empty()) return false;
    const size_t tries = std::min<size_t>(8, pairs.size());
    std::partial_sort(pairs.begin(), pairs.begin() + std::ptrdiff_t(tries), pairs.end(),
                      [](const Pair& a, const Pair& b) {
                          return a.d < b.d || (a.d == b.d && a.p * 4096 + a.to < b.p * 4096 + b.to);
                      });
    int best = -1, best_k = 0;
    float best_peak = std::numeric_limits<float>::infinity();
    bool best_fits = false;
    for (size_t i = 0; i < tries; ++i) {
        const Pair& c = pairs[i];
        const int k_max = std::clamp((c.p - c.to) / 2, 1, MAX_BLEND);
        int k = fitter.fit(c.p, c.to, 0, k_max, POP_LIMIT);
        bool fits = k >= 0;
        if (!fits) k = k_max;
        float peak = fitter.peak(c.p, c.to, k) / std::max(1e-12f, fitter.a_src());
        if ((fits && !best_fits) || (fits == best_fits && peak < best_peak)) {
            best = int(i), best_k = k, best_peak = peak, best_fits = fits;
        }
    }
    const Pair& c = pairs[size_t(best)];
    // Every frame of the new cycle plays on to its successor.
    for (int f = c.to; f <= c.p; ++f) {
        alive[size_t(f)] = 1;
        auto& e = out[size_t(f)];
        if (f + 1 < F && std::none_of(e.begin(), e.end(), [&](const LayerEdge& x) { return x.to == f + 1; }))
            e.insert(e.begin(), LayerEdge{f + 1, 0.0f, 0});
    }
    float step = fitter.mean_step();
    float ratio = step > 0 ? c.d / step : 1.0f;
    out[size_t(c.p)].push_back({c.to, frame_step_cost * ratio * ratio, best_k});
    return true;
}

// Per group: the weight its motion has at each vertex as the evaluator blends
// the seam band (1 inside the group away from its seams, 0 far outside).
std::vector<std::vector<float>> group_influence(const PlanEvaluator::SeamWeights& sw, int N, int S) {
    std::vector<std::vector<float>> w(size_t(S), std::vector<float>(size_t(N), 0.0f));
    if (sw.offsets.size() != size_t(N) + 1) return {};
    for (int v = 0; v < N; ++v)
        for (int32_t k = sw.offsets[size_t(v)]; k < sw.offsets[size_t(v) + 1]; ++k)
            if (sw.groups[size_t(k)] >= 0 && sw.groups[size_t(k)] < S)
                w[size_t(sw.groups[size_t(k)])][size_t(v)] += sw.weights[size_t(k)];
    return w;
}

// The CSR edges of g: the natural step and every transition whose blend fits
// in a piece of m frames (all of them when `any_blend`).
void build_edges(GroupPrep& g, const std::vector<std::vector<LayerEdge>>& out,
                 const std::vector<std::vector<FittedBlend>>& blend, int m, bool any_blend, float beta) {
    g.e_start.assign(1, 0);
    g.e_to.clear();
    g.e_cost.clear();
    g.e_jump.clear();
    g.e_blend.clear();
    g.e_past_end.clear();
    g.e_joint.clear();
    for (int p = 0; p < g.F; ++p) {
        // The natural step first: a young piece may only take it (see first_jump).
        for (int pass = 0; pass < 2; ++pass)
            for (size_t k = 0; k < out[size_t(p)].size(); ++k) {
                const LayerEdge& e = out[size_t(p)][k];
                if ((e.to == p + 1) != (pass == 0)) continue;
                int b = blend.empty() ? e.blend_frames : blend[size_t(p)][k].frames;
                if (e.to != p + 1 && !any_blend && (b < 0 || b > m)) continue;
                if (b < 0) b = -1 - b;
                g.e_to.push_back(e.to);
                g.e_cost.push_back(e.to == p + 1 ? 0.0f : std::max(0.0f, e.cost) * g.inv_step + beta);
                g.e_jump.push_back(e.to == p + 1 ? 0 : 1);
                g.e_blend.push_back(b);
                g.e_past_end.push_back(blend.empty() ? PAST_END_CARRY_ON : blend[size_t(p)][k].past_end);
                g.e_joint.push_back(0);
            }
        g.e_start.push_back(int32_t(g.e_to.size()));
    }
}

// The facts every search of g reads that follow from its edges and viable
// states: which jumps may land, and the exact pass's tables.
void finish_group(GroupPrep& g) {
    const int F = g.F, m = g.min_piece;
    g.land_ok.resize(g.e_to.size());
    for (size_t k = 0; k < g.e_to.size(); ++k) g.land_ok[k] = g.e_jump[k] && !g.e_joint[k] && g.is_viable(g.e_to[k], 1);
    auto id = [F](int p, int a) { return size_t(a - 1) * size_t(F) + size_t(p); };
    g.into.assign(size_t(F) * size_t(m), INF);
    for (int q = 1; q < F; ++q)
        if (g.has_next(q - 1))
            for (int a = std::min(2, m); a <= m; ++a)
                if (g.is_viable(q, a)) g.into[id(q, a)] = 0.0f;
    // Landable jumps by landing frame (counting sort), each frame's cheapest first.
    g.j_start.assign(size_t(F) + 1, 0);
    for (size_t k = 0; k < g.e_to.size(); ++k)
        if (g.land_ok[k]) ++g.j_start[size_t(g.e_to[k]) + 1];
    for (int q = 0; q < F; ++q) g.j_start[size_t(q) + 1] += g.j_start[size_t(q)];
    const size_t J = size_t(g.j_start[size_t(F)]);
    g.j_edge.resize(J), g.j_from.resize(J), g.j_cost.resize(J);
    std::vector<int32_t> fill(g.j_start.begin(), g.j_start.end() - 1), row(g.e_to.size());
    for (int p = 0; p < F; ++p)
        for (int32_t k = g.e_start[size_t(p)]; k < g.e_start[size_t(p) + 1]; ++k) {
            row[size_t(k)] = p;
            if (g.land_ok[size_t(k)]) g.j_edge[size_t(fill[size_t(g.e_to[size_t(k)])]++)] = k;
        }
    for (int q = 0; q < F; ++q)
        std::sort(g.j_edge.begin() + g.j_start[size_t(q)], g.j_edge.begin() + g.j_start[size_t(q) + 1],
                  [&](int32_t a, int32_t b) {
                      return g.e_cost[size_t(a)] != g.e_cost[size_t(b)] ? g.e_cost[size_t(a)] < g.e_cost[size_t(b)]
                                                                        : a < b;
                  });
    g.j_least.resize(size_t(F));
    for (int q = 0; q < F; ++q)
        g.j_least[size_t(q)] = g.j_start[size_t(q)] < g.j_start[size_t(q) + 1]
                                   ? g.e_cost[size_t(g.j_edge[size_t(g.j_start[size_t(q)])])]
                                   : INF;
    g.cheapest_jump = INF;
    for (size_t j = 0; j < J; ++j) {
        g.j_from[j] = row[size_t(g.j_edge[j])];
        g.j_cost[j] = g.e_cost[size_t(g.j_edge[j])];
        g.cheapest_jump = std::min(g.cheapest_jump, g.j_cost[j]);
    }
    const int longest = g.e_blend.empty() ? 0 : *std::max_element(g.e_blend.begin(), g.e_blend.end());
    g.blend_w_at.assign(size_t(std::max(0, longest)) + 1, -1);
    g.blend_w.clear();
    for (int32_t k : g.e_blend)
        if (k > 0 && g.blend_w_at[size_t(k)] < 0) {
            g.blend_w_at[size_t(k)] = int32_t(g.blend_w.size());
            for (int j = 0; j < k; ++j) g.blend_w.push_back(blend_weight(j, k));
        }
    BL_CHECK(g.meta.size() == size_t(F));
    g.mx.resize(size_t(F)), g.my.resize(size_t(F)), g.mz.resize(size_t(F));
    for (int p = 0; p < F; ++p)
        g.mx[size_t(p)] = g.meta[size_t(p)][0], g.my[size_t(p)] = g.meta[size_t(p)][1],
        g.mz[size_t(p)] = g.meta[size_t(p)][2];
}

// The whole mesh's graph where it spans the clip (the traditional method's;
// layered groups take its jumps together, add_joint_jumps), else nullptr.
const Layer* whole_graph(const TemplateMotion& tm) {
    const int F = tm.anim->num_frames;
    return tm.whole.num_frames == F && int(tm.whole.out.size()) == F ? &tm.whole : nullptr;
}

// Every edge of the template's mesh, once per template (the blend fitters
// each take theirs from it); none where no blend is fitted.
std::vector<std::array<int32_t, 2>> all_mesh_edges(const TemplateMotion& tm, const float* X) {
    if (!X) return {};
    return detail::mesh_edges(tm.anim->triangles, [](int32_t, int32_t) { return true; });
}

// What prepare_group fits blends on (all null: a graph without blend fits).
struct BlendInputs {
    const float* X = nullptr;                                    // positions as played (fits_blends), or null
    const std::vector<std::array<int32_t, 2>>* edges = nullptr;  // the mesh's edges (mesh_edges)
    const std::vector<float>* influence = nullptr;               // layered: the group's seam-band weights
    const detail::BlendFitter* whole_probe = nullptr;            // layered: a fitter of the whole mesh's probe, shared
};

GroupPrep prepare_group(const TemplateMotion& tm, const Layer& layer, float weight, float speed_ref, float beta,
                        int min_piece, const BlendInputs& in) {
    const float* X = in.X;
    const std::vector<float>* influence = in.influence;
    GroupPrep g;
    g.layer = &layer;
    g.F = layer.num_frames;
    if (g.F <= 0 || int(layer.out.size()) != g.F || g.F != tm.anim->num_frames)
        fail(Exit::internal, FileLoc{}, "synthesis: layer has ", layer.num_frames, " frames and ", layer.out.size(),
             " edge lists, clip has ", tm.anim->num_frames);
    g.meta = group_metadata(tm, layer, speed_ref);
    g.alive = layer.alive.empty() ? std::vector<uint8_t>(size_t(g.F), 1) : layer.alive;
    for (int p = 0; p < g.F; ++p)
        for (const LayerEdge& e : layer.out[size_t(p)])
            if (e.to < 0 || e.to >= g.F)
                fail(Exit::internal, FileLoc{}, "synthesis: edge ", p, " -> ", e.to, " out of range");
    std::vector<std::vector<LayerEdge>> out = layer.out;
    std::vector<std::vector<FittedBlend>> blend;
    int longest = 0, usual = 0;
    if (X) {
        detail::BlendFitter fitter(X, tm.anim->num_vertices, g.F, layer.loops, layer.vertices, 128, nullptr, in.edges);
        int kept = int(std::count(g.alive.begin(), g.alive.end(), uint8_t(1)));
        if (layer.responds && g.F >= 4 && 2 * kept < g.F &&
            add_turn(out, g.alive, fitter, g.F, layer.frame_step_cost)) {
            g.turned = true;
            warn(tm.anim->source_name, ": a graph keeps ", kept, " of ", g.F,
                 " frames (the clip is short or does not loop); playing it from late frames back to early ones "
                 "with a blended turn instead");
        }
        std::unique_ptr<detail::BlendFitter> whole;
        if (influence && layer.responds)
            whole = std::make_unique<detail::BlendFitter>(X, tm.anim->num_vertices, g.F, layer.loops, layer.vertices,
                                                          128, influence, in.edges, in.whole_probe);
        blend = fit_blends(out, fitter, g.F, whole.get());
        std::vector<int32_t> fitted;  // blends of the jumps that fit (unfit ones are < 0)
        for (int p = 0; p < g.F; ++p)
            for (size_t k = 0; k < out[size_t(p)].size(); ++k)
                if (out[size_t(p)][k].to != p + 1 && blend[size_t(p)][k].frames >= 0)
                    fitted.push_back(blend[size_t(p)][k].frames);
        if (!fitted.empty()) {
            std::sort(fitted.begin(), fitted.end());
            longest = fitted.back();
            usual = fitted[(fitted.size() * 9) / 10];
        }
    }
    g.natural_run.assign(size_t(g.F), 1);
    for (int p = g.F - 2; p >= 0; --p)
        for (const LayerEdge& e : out[size_t(p)])
            if (e.to == p + 1) g.natural_run[size_t(p)] = 1 + g.natural_run[size_t(p + 1)];
    g.inv_step = layer.frame_step_cost > 0 ? 1.0f / layer.frame_step_cost : 1.0f;
    g.weight = weight;
    // The minimum piece m: at each m only the transitions whose blends fit in
    // pieces of m frames count. First the one asked for, raised to hold 90 %
    // of the fitted blends (a rare long blend does not slow every walk), then
    // longer up to the longest blend, then shorter: the first m under which
    // the layer can be walked forever. Where none can under the pop bound,
    // every transition is admitted (blends cut short where pieces are
    // shorter) and `pops` says so.
    std::vector<int> order;
    const int m0 = std::max({1, min_piece, usual});
    for (int m = m0; m <= std::max(m0, longest); ++m) order.push_back(m);
    for (int m = m0 - 1; m >= 1; --m) order.push_back(m);
    bool ok = false;
    for (int pass = 0; pass < 2 && !ok; ++pass) {
        bool any_blend = pass == 1 || !X;
        if (any_blend) {
            order.clear();
            for (int m = std::max(1, min_piece); m >= 1; --m) order.push_back(m);
        }
        for (size_t i = 0; i < order.size() && !ok; ++i) {
            build_edges(g, out, blend, order[i], any_blend, beta);
            g.min_piece = order[i];
            ok = compute_viable(g, order[i]);
        }
        g.pops = !ok || pass == 1;
        if (!X) break;
    }
    finish_group(g);
    return g;
}

// Layered: the graph of the walks all `moving` groups can play together: the
// steps every one of their graphs has, costed as their sum, with pieces as
// long as the longest minimum any of them needs. A walk of it is a walk of
// each of theirs: each state it keeps goes on forever under the longest
// minimum, so under each group's own. Its nodes carry no cost of their own
// (the caller's seam array holds them) and its jumps no blend.
GroupPrep joint_group(const std::vector<GroupPrep>& groups, const std::vector<size_t>& moving) {
    GroupPrep j;
    if (moving.size() < 2) return j;
    const GroupPrep& g0 = groups[moving[0]];
    j.layer = g0.layer;
    j.F = g0.F;
    j.meta = g0.meta;
    j.alive.assign(size_t(j.F), 1);
    int m = 1;
    for (size_t gi : moving) {
        if (groups[gi].F != j.F) return GroupPrep{};
        m = std::max(m, groups[gi].min_piece);
        for (int p = 0; p < j.F; ++p) j.alive[size_t(p)] &= groups[gi].alive[size_t(p)];
    }
    j.e_start.assign(1, 0);
    for (int p = 0; p < j.F; ++p) {
        for (int pass = 0; pass < 2; ++pass)
            for (int32_t k = g0.e_start[size_t(p)]; k < g0.e_start[size_t(p) + 1]; ++k) {
                const int32_t q = g0.e_to[size_t(k)];
                if ((q == p + 1) != (pass == 0)) continue;
                float cost = 0.0f;
                bool all = true;
                for (size_t gi : moving) {
                    const GroupPrep& g = groups[gi];
                    const int32_t found = g.find_edge(p, q);
                    if (found < 0 || (g.e_jump[size_t(found)] && !g.land_ok[size_t(found)] &&
                                      !(g.e_joint[size_t(found)] && g.is_viable(q, 1))))
                        all = false;
                    if (!all) break;
                    cost += g.e_cost[size_t(found)];
                }
                if (!all) continue;
                j.e_to.push_back(q);
                j.e_cost.push_back(cost);
                j.e_jump.push_back(q == p + 1 ? 0 : 1);
                j.e_blend.push_back(0);
                j.e_past_end.push_back(PAST_END_CARRY_ON);
                j.e_joint.push_back(0);
            }
        j.e_start.push_back(int32_t(j.e_to.size()));
    }
    j.natural_run.assign(size_t(j.F), 1);
    for (int p = j.F - 2; p >= 0; --p)
        for (int32_t k = j.e_start[size_t(p)]; k < j.e_start[size_t(p) + 1]; ++k)
            if (j.e_to[size_t(k)] == p + 1) j.natural_run[size_t(p)] = 1 + j.natural_run[size_t(p + 1)];
    j.min_piece = m;
    if (!compute_viable(j, m)) return GroupPrep{};
    finish_group(j);
    return j;
}

// Layered: the jumps every responding group's graph has (a loop's wrap, where
// the groups play in step) and the whole mesh's own jumps (add_joint_jumps),
// fitted on the whole mesh as the traditional method fits them
// (TemplatePrep::together).
std::vector<std::vector<std::pair<int32_t, FittedBlend>>> together_blends(
    const TemplateMotion& tm, const float* X, const std::vector<std::array<int32_t, 2>>& edges,
    const detail::BlendFitter* whole_probe, const std::vector<GroupPrep>& groups,
    const std::vector<size_t>& moving_groups) {
    const int F = tm.anim->num_frames;
    std::vector<std::vector<std::pair<int32_t, FittedBlend>>> out;
    if (!X || groups.size() < 2 || moving_groups.empty()) return out;
    std::vector<const GroupPrep*> moving;
    for (size_t gi : moving_groups) moving.push_back(&groups[gi]);
    std::vector<std::vector<LayerEdge>> shared(static_cast<size_t>(F));
    size_t n = 0;
    for (int p = 0; p < F; ++p)
        for (int32_t k = moving[0]->e_start[size_t(p)]; k < moving[0]->e_start[size_t(p) + 1]; ++k) {
            const int32_t to = moving[0]->e_to[size_t(k)];
            if (!moving[0]->e_jump[size_t(k)]) continue;
            bool all = true;
            int32_t floor = 0;
            for (const GroupPrep* g : moving) {
                // Eq. 1's length, the fit's floor, as the groups' graphs give it.
                for (const LayerEdge& le : g->layer->out[size_t(p)])
                    if (le.to == to) floor = std::max(floor, le.blend_frames);
                all = all && g->find_edge(p, to) >= 0;
            }
            if (all) shared[size_t(p)].push_back({to, 0.0f, floor}), ++n;
        }
    // And the whole mesh's own jumps (from Eq. 1's length): when every moving
    // group takes one at once, the mesh jumps as the traditional graph does.
    if (const Layer* whole = whole_graph(tm))
        for (int p = 0; p < F; ++p)
            for (const LayerEdge& e : whole->out[size_t(p)]) {
                auto& sp = shared[size_t(p)];
                if (e.to == p + 1 || e.to < 0 || e.to >= F) continue;
                if (std::none_of(sp.begin(), sp.end(), [&](const LayerEdge& x) { return x.to == e.to; }))
                    sp.push_back({e.to, 0.0f, e.blend_frames}), ++n;
            }
    if (n == 0) return out;
    const bool loops = moving[0]->layer->loops;
    detail::BlendFitter whole(X, tm.anim->num_vertices, F, loops, {}, 128, nullptr, &edges, whole_probe);
    std::vector<std::vector<FittedBlend>> fitted = fit_blends(shared, whole, F);
    out.resize(size_t(F));
    for (int p = 0; p < F; ++p)
        for (size_t k = 0; k < shared[size_t(p)].size(); ++k)
            if (fitted[size_t(p)][k].frames >= 0)
                out[size_t(p)].push_back({shared[size_t(p)][k].to, fitted[size_t(p)][k]});
    return out;
}

// The blend of the walk's step p → q (0 for the natural step or an edge the group lacks).
FittedBlend edge_blend(const GroupPrep& g, int p, int q) {
    const int32_t k = g.find_edge(p, q);
    if (k < 0) return {};
    return {g.e_blend[size_t(k)], g.e_past_end[size_t(k)]};
}

// The outgoing frame a blend shows j frames after a jump from p (past the
// clip's end: the nearest the continuation has).
int outgoing_frame(const GroupPrep& g, int p, int j, int32_t past_end) {
    const int F = g.F, f = p + 1 + j;
    if (f < F) return f;
    return past_end == PAST_END_BACKWARDS                   ? std::max(0, 2 * (F - 1) - f)
           : past_end == PAST_END_LOOP_ON || g.layer->loops ? f % F
                                                            : F - 1;
}

// Everything one group's optimisation reads: the E terms at (frame, output t).
struct Objective {
    const GroupPrep* g;
    const std::vector<Vec3f>* target;
    const std::vector<int32_t>* avoid;  // duplicate's walk (or nullptr)
    float alpha, beta, repel;
    const float* seam = nullptr;  // layered: seam cost per (t, q), t·F + q (detail::seam_costs), or nullptr

    float node(int q, int t) const {
        float c = alpha * arrow_distance(g->meta[size_t(q)], (*target)[size_t(t)]);
        if (avoid && (*avoid)[size_t(t)] == q) c += repel;
        if (seam) c += seam[size_t(t) * size_t(g->F) + size_t(q)];
        return c;
    }
    // Layered: the seam cost of a jump's blend, entered at output frame t from
    // source frame p. While it blends, the group shows its outgoing motion
    // fading out beside the new piece; a seam edge then lies between where
    // each would put it, so the outgoing frames must suit the neighbours too
    // (weighted by how much of them is shown).
    float blend_seam(int p, int k, int32_t past_end, int t) const {
        if (!seam || k <= 0) return 0.0f;
        const int F = g->F, last = std::max(0, std::min(k, int(target->size()) - t));  // clamp needs 0 ≤ last
        const float* weight = g->blend_w.data() + g->blend_w_at[size_t(k)];
        // Inside the clip the outgoing frames are p + 1 + j: one diagonal of the seam rows.
        const int inside = std::clamp(F - 1 - p, 0, last);
        const float* diagonal = seam + size_t(t) * size_t(F) + size_t(p + 1);
        float c = 0.0f;
        int j = 0;
        for (; j < inside; ++j) c += weight[j] * diagonal[size_t(j) * size_t(F + 1)];
        for (; j < last; ++j)
            c += weight[j] * seam[size_t(t + j) * size_t(F) + size_t(outgoing_frame(*g, p, j, past_end))];
        return c;
    }
    float edge_cost(int p, int32_t k, int t) const {
        return g->e_jump[size_t(k)]
                   ? g->e_cost[size_t(k)] + blend_seam(p, g->e_blend[size_t(k)], g->e_past_end[size_t(k)], t)
                   : g->e_cost[size_t(k)];
    }
    float step(int p, int q, int t) const {
        const int32_t k = g->find_edge(p, q);
        const float ec = k >= 0 ? edge_cost(p, k, t) : beta;  // naive loops may jump without an edge
        return ec + node(q, t);
    }
    float energy(const std::vector<int32_t>& w) const {
        if (w.empty()) return 0.0f;
        double e = node(w[0], 0);
        for (size_t t = 1; t < w.size(); ++t) e += step(w[t - 1], w[t], int(t));
        return float(e);
    }
};

// Scratch of one worker's exact whole-output pass (exact_pass), states
// indexed as GroupPrep::into.
struct ExactScratch {
    std::vector<float> cur, next;    // F·m state costs at t − 1 and t
    std::vector<float> node;         // n·F: the node costs at every output frame t (node_rows), t·F + q
    std::vector<double> prefix;      // n: no_walk_beats' prefix sums
    std::vector<int32_t> land_from;  // n·F: the frame the best jump into (q, age 1) at t leaves (set where one lands)
    std::vector<uint8_t> aged_from;  // n·F: the age (q, m)'s natural step at t comes from; 0: a jump (m = 1)
    std::vector<uint8_t> may_land;   // F rounded up to 8: 1 where a jump may still land in q at this output frame
    // Young states kept sparse (exact_pass, while they are few): per landing
    // time t mod (m − 1), the pieces that landed then and are still young,
    // as (frame now, cost), and that landing time.
    std::vector<std::vector<std::pair<int32_t, float>>> young;
    std::vector<int> landed_at;
};

// Scratch of one worker: the window DP's levels (and the exact pass's arrays).
struct DpScratch {
    ExactScratch exact;
    // A DP state: a source frame and how long its piece has played (capped at
    // the minimum piece length m), so that pieces shorter than m never appear.
    struct Entry {
        int32_t node;
        int32_t age;
        float cost;
        int32_t parent;  // index into the previous level
    };
    std::vector<Entry> entries;     // all levels, flat
    std::vector<int32_t> level_at;  // level i occupies [level_at[i], level_at[i+1])
    std::vector<Entry> next, kept;
    std::vector<uint64_t> keys;
    std::vector<uint32_t> stamp;       // F·m: epoch of the last level that saw the state
    std::vector<int32_t> slot;         // F·m: its index in `next`
    std::vector<uint32_t> node_stamp;  // F: epoch of the level that costed the node
    std::vector<float> node_cost;      // F: its constraint cost at this level
    std::vector<uint64_t> node_best;   // F: the cheapest key of the node's states at this level
    std::vector<int32_t> old_age;      // the current walk's ages over the window
    uint32_t epoch = 0;
};

// Frames the piece through output frame t has played (capped at m).
// (The first piece counts as fully aged: the walk may leave it at any time.)
int piece_age(const std::vector<int32_t>& w, int t, int m) {
    int age = 1;
    int k = t;
    for (; k > 0 && age < m && w[size_t(k)] == w[size_t(k - 1)] + 1; --k) ++age;
    return k == 0 ? m : age;
}

// Sizes the DP's per-state stamps for F frames by m ages, and records the
// current walk's piece ages over the window.
void prepare_scratch(DpScratch& s, const std::vector<int32_t>& w, int t0, int steps, int F, int m) {
    const size_t states = size_t(F) * size_t(m);
    if (s.stamp.size() < states || s.node_stamp.size() < size_t(F)) {
        s.stamp.assign(std::max(states, s.stamp.size()), 0);
        s.slot.assign(s.stamp.size(), 0);
        s.node_stamp.assign(std::max(size_t(F), s.node_stamp.size()), 0);
        s.node_cost.assign(s.node_stamp.size(), 0.0f);
        s.node_best.assign(s.node_stamp.size(), 0);
        s.epoch = 0;
    }
    s.old_age.resize(size_t(steps) + 1);
    s.old_age[0] = piece_age(w, t0, m);
    for (int i = 1; i <= steps; ++i)
        s.old_age[size_t(i)] =
            w[size_t(t0 + i)] == w[size_t(t0 + i - 1)] + 1 ? std::min(m, s.old_age[size_t(i - 1)] + 1) : 1;
}

// Cuts a level to the `beam` cheapest states, one per source frame, plus the
// current walk's state at step i (t = t0 + i + 1).
void keep_beam(DpScratch& s, const std::vector<int32_t>& w, int t, int i, int m, int beam) {
    using Entry = DpScratch::Entry;
    auto state_of = [m](int32_t node, int32_t age) { return int64_t(node) * m + (age - 1); };
    int64_t keep = state_of(w[size_t(t)], s.old_age[size_t(i + 1)]);
    Entry forced{-1, 0, 0.0f, -1};
    if (s.stamp[size_t(keep)] == s.epoch) forced = s.next[size_t(s.slot[size_t(keep)])];
    // Select on integer keys (non-negative float bits, then state): a total
    // order without floating-point branches. The cheapest states, one per
    // source frame (a younger, cheaper copy of a frame would otherwise crowd
    // out other frames): each node's cheapest key, then the `beam` cheapest of
    // those in order. The same states as sorting every key and skipping
    // repeated nodes, without sorting them all (that sort was a third of the
    // synthesis time).
    auto key_of = [&](const Entry& e) {
        uint32_t bits;
        std::memcpy(&bits, &e.cost, 4);
        return (uint64_t(bits) << 32) | uint32_t(state_of(e.node, e.age));
    };
    uint64_t* node_best = s.node_best.data();
    for (const Entry& e : s.next) node_best[e.node] = std::numeric_limits<uint64_t>::max();
    for (const Entry& e : s.next) node_best[e.node] = std::min(node_best[e.node], key_of(e));
    s.keys.clear();
    for (const Entry& e : s.next)
        if (node_best[e.node] == key_of(e)) s.keys.push_back(node_best[e.node]);
    const size_t n_kept = std::min(s.keys.size(), size_t(beam));
    std::partial_sort(s.keys.begin(), s.keys.begin() + std::ptrdiff_t(n_kept), s.keys.end());
    s.kept.clear();
    bool has_forced = false;
    for (size_t k = 0; k < n_kept; ++k) {
        int64_t st = int64_t(uint32_t(s.keys[k]));
        has_forced |= st == keep;
        s.kept.push_back(s.next[size_t(s.slot[size_t(st)])]);
    }
    if (forced.node >= 0 && !has_forced) s.kept.push_back(forced);
    s.next.swap(s.kept);
}

// Best path of exactly `steps` steps from w[t0], ending at w[t0+steps] (or
// anywhere when free_end), scored by the objective; replaces the window when
// it beats the current one. Each level keeps the `beam` cheapest nodes (0 =
// all: exact) plus the current walk's node, so the current window always
// survives and a replacement never raises E. Returns the drop in E (>= 0).
float improve_window(const Objective& obj, std::vector<int32_t>& w, int t0, int steps, bool free_end, int beam,
                     float good_enough, DpScratch& s) {
    using Entry = DpScratch::Entry;
    const int F = obj.g->F, m = obj.g->min_piece, n = int(w.size());
    const int t_end = t0 + steps;
    int end_node = w[size_t(t_end)];
    float old_cost = 0.0f;
    for (int i = 1; i <= steps; ++i) old_cost += obj.step(w[size_t(t0 + i - 1)], w[size_t(t0 + i)], t0 + i);
    if (old_cost <= std::max(1e-7f, good_enough * float(steps))) return 0.0f;
    // Accept a path only below this, so that rounding never flips a walk back and forth.
    float bound = old_cost * (1.0f + 1e-6f) + 1e-6f;
    // Held end: the piece that runs on past the window must still reach m
    // frames before the walk's next jump (unless that jump leaves a dead end).
    int end_age_needed = 1;
    if (!free_end && m > 1) {
        int k = t_end;
        while (k + 1 < n && w[size_t(k + 1)] == w[size_t(k)] + 1) ++k;
        if (k + 1 < n) end_age_needed = std::max(1, m - (k - t_end));
    }

    prepare_scratch(s, w, t0, steps, F, m);
    s.entries.clear();
    if (beam > 0) s.entries.reserve(size_t(steps + 1) * size_t(beam + 1));
    s.level_at.clear();
    s.level_at.push_back(0);
    s.entries.push_back({w[size_t(t0)], s.old_age[0], 0.0f, -1});
    s.level_at.push_back(1);
    auto state_of = [m](int32_t node, int32_t age) { return int64_t(node) * m + (age - 1); };
    auto order = [](const Entry& a, const Entry& b) {
        return a.cost < b.cost || (a.cost == b.cost && (a.node < b.node || (a.node == b.node && a.age > b.age)));
    };
    for (int i = 0; i < steps; ++i) {
        if (++s.epoch == 0) {
            std::fill(s.stamp.begin(), s.stamp.end(), 0u);
            std::fill(s.node_stamp.begin(), s.node_stamp.end(), 0u);
            s.epoch = 1;
        }
        s.next.clear();
        int t = t0 + i + 1;
        const int32_t* e_start = obj.g->e_start.data();
        const int32_t* e_to = obj.g->e_to.data();
        const float* e_cost = obj.g->e_cost.data();
        const bool has_seam = obj.seam != nullptr;
        uint32_t* stamp = s.stamp.data();
        int32_t* slot_of = s.slot.data();
        int32_t lo = s.level_at[size_t(i)], hi = s.level_at[size_t(i) + 1];
        for (int32_t k = lo; k < hi; ++k) {
            Entry cur = s.entries[size_t(k)];
            const int32_t e_end = obj.g->edges_end(cur.node, cur.age);
            for (int32_t ei = e_start[cur.node]; ei < e_end; ++ei) {
                int32_t to = e_to[ei];
                int32_t age = obj.g->next_age(cur.age, ei);
                if (age == 0) continue;
                float c = cur.cost + (has_seam ? obj.edge_cost(cur.node, ei, t) : e_cost[ei]);
                // Costs are non-negative: a prefix already as bad as the current window cannot win.
                if (c >= bound) continue;
                if (s.node_stamp[size_t(to)] != s.epoch) {
                    // First sight of this node in this level: its constraint cost, once.
                    s.node_stamp[size_t(to)] = s.epoch;
                    s.node_cost[size_t(to)] = obj.node(to, t);
                }
                c += s.node_cost[size_t(to)];
                if (c >= bound) continue;
                int64_t st = state_of(to, age);
                if (stamp[st] != s.epoch) {
                    stamp[st] = s.epoch;
                    slot_of[st] = int32_t(s.next.size());
                    s.next.push_back({to, age, c, k});
                } else {
                    Entry& slot = s.next[size_t(slot_of[st])];
                    if (c < slot.cost) slot = {to, age, c, k};
                }
            }
        }
        if (s.next.empty()) return 0.0f;
        if (beam > 0 && int(s.next.size()) > beam) keep_beam(s, w, t, i, m, beam);
        s.entries.insert(s.entries.end(), s.next.begin(), s.next.end());
        s.level_at.push_back(int32_t(s.entries.size()));
    }
    int32_t lo = s.level_at[size_t(steps)], hi = s.level_at[size_t(steps) + 1];
    int32_t best = -1;
    for (int32_t k = lo; k < hi; ++k) {
        const Entry& e = s.entries[size_t(k)];
        if (!free_end && (e.node != end_node || e.age < end_age_needed)) continue;
        if (best < 0 || order(e, s.entries[size_t(best)])) best = k;
    }
    if (best < 0) return 0.0f;
    float new_cost = s.entries[size_t(best)].cost;
    if (!(new_cost < old_cost - 1e-5f * (1.0f + old_cost))) return 0.0f;
    int32_t k = best;
    for (int i = steps; i >= 1; --i) {
        w[size_t(t0 + i)] = s.entries[size_t(k)].node;
        k = s.entries[size_t(k)].parent;
    }
    return old_cost - new_cost;
}

// Walks start fully aged: the frames a walk of g may start at, those from
// which it can go on (every alive frame where none can).
std::vector<uint8_t> usable_starts(const GroupPrep& g) {
    bool any_viable = false;
    for (int p = 0; p < g.F; ++p) any_viable |= g.alive[size_t(p)] && g.is_viable(p, g.min_piece);
    std::vector<uint8_t> usable;
    for (int p = 0; p < g.F; ++p)
        usable.push_back(g.alive[size_t(p)] && (!any_viable || g.is_viable(p, g.min_piece)) ? 1 : 0);
    return usable;
}

// The starts a stationary group's walk may take, scored by the mean E of
// playing on from each over the initial section (seams included where the
// objective has them): (score, frame).
std::vector<std::pair<float, int>> scored_starts(const Objective& obj, float window_fraction, int frames) {
    const GroupPrep& g = *obj.g;
    const std::vector<uint8_t> starts = usable_starts(g);
    auto usable = [&](int p) { return starts[size_t(p)] != 0; };
    int W = std::clamp(int(std::lround(window_fraction * float(g.F))), 1, std::max(1, frames));
    bool any_full = false;
    for (int p = 0; p < g.F; ++p) any_full |= usable(p) && g.natural_run[size_t(p)] >= W;
    std::vector<std::pair<float, int>> scored;
    for (int p = 0; p < g.F; ++p) {
        if (!usable(p) || (any_full && g.natural_run[size_t(p)] < W)) continue;
        int n = std::min(W, g.natural_run[size_t(p)]);
        float score = 0.0f;
        for (int i = 0; i < n; ++i) score += obj.node(p + i, i);
        scored.push_back({score / float(n), p});
    }
    return scored;
}

// Near-ties of start scores: within 2 % of the arrow range per frame.
float start_tie(const Objective& obj) { return 0.02f * std::max(obj.alpha, 1e-3f); }

// Stationary: the start whose first 0.1F frames best match ĉ (near-ties broken
// by the seed, so neighbours differ); dynamic: frame 0.
int choose_start(const Objective& obj, bool dynamic, float window_fraction, int frames, Rng& rng) {
    const GroupPrep& g = *obj.g;
    if (dynamic) {
        const std::vector<uint8_t> starts = usable_starts(g);
        for (int p = 0; p < g.F; ++p)
            if (starts[size_t(p)]) return p;
        return 0;
    }
    std::vector<std::pair<float, int>> scored = scored_starts(obj, window_fraction, frames);
    if (scored.empty()) return 0;
    float best = INF;
    for (auto& sp : scored) best = std::min(best, sp.first);
    std::vector<int> cands;
    for (auto& sp : scored)
        if (sp.first <= best + start_tie(obj)) cands.push_back(sp.second);
    // A re-synthesis starts where its duplicate does not (where another start ties).
    if (obj.avoid && !obj.avoid->empty() && cands.size() > 1)
        cands.erase(std::remove(cands.begin(), cands.end(), (*obj.avoid)[0]), cands.end());
    // Scores that are all non-finite (a target no frame can match) leave no
    // candidate: fall back to the first usable start instead of indexing nothing.
    if (cands.empty()) return scored.front().second;
    return cands[rng.below(uint32_t(cands.size()))];
}

// Greedy walk from `start`: at each frame the cheapest step under E.
void initial_walk(const Objective& obj, int start, std::vector<int32_t>& w) {
    const GroupPrep& g = *obj.g;
    w[0] = start;
    int age = g.min_piece;
    for (size_t t = 1; t < w.size(); ++t) {
        int p = w[t - 1];
        int best = -1;
        float best_c = INF;
        for (int32_t k = g.e_start[size_t(p)]; k < g.edges_end(p, age); ++k) {
            if (g.next_age(age, k) == 0) continue;
            float c = obj.edge_cost(p, k, int(t)) + obj.node(g.e_to[size_t(k)], int(t));
            if (c < best_c) {
                best_c = c;
                best = g.e_to[size_t(k)];
            }
        }
        w[t] = best >= 0 ? best : std::min(p + 1, obj.g->F - 1);
        age = w[t] == p + 1 ? std::min(g.min_piece, age + 1) : 1;
    }
}

// One sweep of overlapping windows (stride L/2) over the frames (or only the
// changed blocks, with a margin of L), then random windows: each improved by
// the exact window DP.
void hill_climb(const Objective& obj, std::vector<int32_t>& w, int attempts, int window, int beam, float good_enough,
                const std::vector<uint8_t>* blocks, Rng& rng, DpScratch& scratch) {
    int n = int(w.size());
    if (n < 3) return;
    int L = std::clamp(window, 2, n - 1);
    std::vector<uint8_t> hot(size_t(n), blocks ? 0 : 1);
    if (blocks) {
        for (size_t b = 0; b < blocks->size(); ++b)
            if ((*blocks)[b])
                for (int t = std::max(0, int(b) * TARGET_BLOCK - L); t < std::min(n, (int(b) + 1) * TARGET_BLOCK); ++t)
                    hot[size_t(t)] = 1;
    }
    std::vector<int> starts;
    for (int t = 0; t + 1 < n; ++t)
        if (hot[size_t(t)]) starts.push_back(t);
    if (starts.empty()) return;
    auto attempt = [&](int t0) {
        int steps = std::min(L, n - 1 - t0);
        bool free_end = t0 + steps == n - 1;
        if (steps < 1 || (steps < 2 && !free_end)) return;
        improve_window(obj, w, t0, steps, free_end, beam, good_enough, scratch);
    };
    int swept = 0;
    if (blocks) {
        // An edit: one exact DP over each changed stretch (ends held by the
        // unchanged walk around it), then random windows inside.
        for (int a = 0; a + 1 < n;) {
            if (!hot[size_t(a)]) {
                ++a;
                continue;
            }
            int b = a;
            while (b + 1 < n && hot[size_t(b + 1)]) ++b;
            int end = std::min(n - 1, b + 1);
            if (end - a >= 2 || end == n - 1)
                improve_window(obj, w, a, end - a, end == n - 1, beam, good_enough, scratch);
            ++swept;
            a = b + 1;
        }
    } else {
        // Half the budget sweeps the output in order (stride at least L/2), half is random.
        int stride = std::max(std::max(1, L / 2), (n - 1 + attempts / 2 - 1) / std::max(1, attempts / 2));
        for (int t0 = 0; t0 + 1 < n; t0 += stride) {
            attempt(t0);
            ++swept;
        }
    }
    for (int it = swept; it < attempts; ++it) attempt(starts[rng.below(uint32_t(starts.size()))]);
}

GroupTrack encode_walk(const GroupPrep& g, const std::vector<int32_t>& w, bool cut) {
    GroupTrack track;
    for (size_t t = 0; t < w.size(); ++t) {
        if (t > 0 && w[t] == w[t - 1] + 1) {
            track.pieces.back().length++;
            continue;
        }
        Piece p;
        p.out_start = int32_t(t);
        p.src_start = w[t];
        p.length = 1;
        if (t > 0 && !cut) {
            FittedBlend b = edge_blend(g, w[t - 1], w[t]);
            p.blend = b.frames, p.past_end = b.past_end;
        }
        track.pieces.push_back(p);
    }
    // A blend longer than its piece would be cut short by the next jump; only
    // the output's end may cut one (its weights keep their full length).
    for (size_t k = 0; k + 1 < track.pieces.size(); ++k)
        track.pieces[k].blend = std::clamp(track.pieces[k].blend, 0, track.pieces[k].length);
    if (!track.pieces.empty())
        track.pieces.back().blend = std::clamp(track.pieces.back().blend, 0, detail::MAX_PIECE_BLEND);
    return track;
}

// Layered: groups that take the same jump at the same output frame blend it
// over the same frames (the longest any of them fitted, as far as each piece
// holds it), so that their seams do not part while one group is still blending.
void harmonize_blends(InstancePlan& ip, const TemplatePrep& prep) {
    if (ip.groups.size() < 2) return;
    struct Jump {
        int32_t out, from, to;
        bool operator<(const Jump& o) const {
            return out != o.out ? out < o.out : from != o.from ? from < o.from : to < o.to;
        }
        bool operator==(const Jump& o) const { return out == o.out && from == o.from && to == o.to; }
    };
    auto responds = [&](size_t g) { return g >= prep.groups.size() || prep.groups[g].layer->responds; };
    size_t moving = 0;
    for (size_t g = 0; g < ip.groups.size(); ++g) moving += responds(g);
    // Per jump its blends (frames, past_end, responding group): the longest
    // first, then by way of going on past the end.
    std::vector<std::pair<Jump, std::array<int32_t, 3>>> all;
    for (size_t gi = 0; gi < ip.groups.size(); ++gi) {
        const GroupTrack& g = ip.groups[gi];
        for (size_t k = 1; k < g.pieces.size(); ++k) {
            const Piece& a = g.pieces[k - 1];
            const Piece& b = g.pieces[k];
            all.push_back(
                {{b.out_start, a.src_start + a.length - 1, b.src_start}, {b.blend, b.past_end, int32_t(responds(gi))}});
        }
    }
    std::sort(all.begin(), all.end(), [](const auto& x, const auto& y) {
        if (!(x.first == y.first)) return x.first < y.first;
        return x.second[0] != y.second[0] ? x.second[0] > y.second[0] : x.second[1] < y.second[1];
    });
    // The blend every group of one jump takes: the longest any of them fitted,
    // or, where all the moving groups take it together, the whole mesh's fit.
    std::vector<std::pair<Jump, std::array<int32_t, 2>>> chosen;
    for (size_t i = 0; i < all.size();) {
        size_t e = i;
        size_t takers = 0;
        while (e < all.size() && all[e].first == all[i].first) takers += size_t(all[e++].second[2]);
        std::array<int32_t, 2> c = {all[i].second[0], all[i].second[1]};
        const Jump& j = all[i].first;
        if (takers == moving && moving > 1 && size_t(j.from) < prep.together.size())
            for (const auto& [to, fb] : prep.together[size_t(j.from)])
                if (to == j.to) c = {fb.frames, fb.past_end};
        chosen.push_back({j, c});
        i = e;
    }
    for (GroupTrack& g : ip.groups)
        for (size_t k = 1; k < g.pieces.size(); ++k) {
            const Piece& a = g.pieces[k - 1];
            Piece& b = g.pieces[k];
            Jump j{b.out_start, a.src_start + a.length - 1, b.src_start};
            auto it = std::lower_bound(chosen.begin(), chosen.end(), j,
                                       [](const auto& x, const Jump& y) { return x.first < y; });
            const int32_t most = k + 1 == g.pieces.size() ? detail::MAX_PIECE_BLEND : b.length;
            if (it != chosen.end() && it->first == j) {
                b.blend = std::clamp(it->second[0], 0, most);
                b.past_end = it->second[1];
            }
        }
}

std::vector<uint64_t> hash_target(const std::vector<Vec3f>& target, const InstanceRequest& req) {
    size_t n = target.size();
    std::vector<uint64_t> h((n + TARGET_BLOCK - 1) / TARGET_BLOCK);
    for (size_t b = 0; b < h.size(); ++b) {
        size_t a = b * TARGET_BLOCK, e = std::min(n, a + TARGET_BLOCK);
        Hasher hs;
        hs.add(target.data() + a, (e - a) * sizeof(Vec3f));
        if (req.root_path.size() >= e) hs.add(req.root_path.data() + a, (e - a) * sizeof(RootPose));
        const Locomotion& lc = req.locomotion;
        if (lc.clock.size() >= e && lc.arclength.size() >= e) {
            hs.add(lc.clock.data() + a, (e - a) * sizeof(float)).add(lc.arclength.data() + a, (e - a) * sizeof(float));
            hs.add_pod(lc.phase).add_pod(lc.facing).add_pod(lc.lock).add_pod(lc.natural_target).add_pod(lc.curve.loop);
            hs.add(lc.curve.points.data(), lc.curve.points.size() * sizeof(lc.curve.points[0]))
                .add_pod(lc.curve.smooth);
        }
        h[b] = hs.digest();
    }
    return h;
}

// The exact minimum of E over every walk of all output frames from w[0]
// (free end): a DP over (source frame, piece age) per output frame, with one
// parent per state and frame. Memory F·m·F̂ words: for checks (compare's
// optimality gap, tests), not for the per-instance search. Kept apart from
// exact_pass, which the synthesis runs, so that the checks measure that one
// against an independent DP. Writes the walk
// into w and returns its E (INF when no walk exists or it would need more
// than 128 MB).
float exact_walk(const Objective& obj, std::vector<int32_t>& w) {
    const GroupPrep& g = *obj.g;
    const int F = g.F, m = g.min_piece, n = int(w.size());
    if (n == 0) return 0.0f;
    const size_t S = size_t(F) * size_t(m);
    // One parent per state and frame: past 2^25 of them (128 MB) the optimum is left unknown.
    if (S * size_t(n) > (size_t(1) << 25)) return INF;
    auto id = [m](int p, int a) { return size_t(p) * size_t(m) + size_t(a - 1); };
    std::vector<float> cur(S, INF), next(S, INF);
    std::vector<int32_t> parent(S * size_t(n), -1);
    cur[id(w[0], m)] = obj.node(w[0], 0);
    for (int t = 1; t < n; ++t) {
        std::fill(next.begin(), next.end(), INF);
        int32_t* par = parent.data() + S * size_t(t);
        for (int p = 0; p < F; ++p)
            for (int a = 1; a <= m; ++a) {
                float c0 = cur[id(p, a)];
                if (c0 == INF) continue;
                for (int32_t k = g.e_start[size_t(p)]; k < g.edges_end(p, a); ++k) {
                    int na = g.next_age(a, k);
                    if (na == 0) continue;
                    int to = g.e_to[size_t(k)];
                    float c = c0 + obj.edge_cost(p, k, t) + obj.node(to, t);
                    size_t st = id(to, na);
                    if (c < next[st]) {
                        next[st] = c;
                        par[st] = int32_t(id(p, a));
                    }
                }
            }
        cur.swap(next);
    }
    size_t best = S;
    for (size_t st = 0; st < S; ++st)
        if (cur[st] < INF && (best == S || cur[st] < cur[best])) best = st;
    if (best == S) return INF;
    float e = cur[best];
    for (int t = n - 1; t >= 1; --t) {
        w[size_t(t)] = int32_t(best / size_t(m));
        best = size_t(parent[S * size_t(t) + best]);
    }
    return e;
}

// Past this many (output frame × source frame) parents (80 MB) the exact pass
// leaves the walk to the beam search.
constexpr size_t EXACT_PASS_MAX_CELLS = size_t(1) << 24;

// exact_pass keeps its young states as lists while they number less than
// the dense rows' cells over this: a listed state costs about as much as
// this many cells of a row, which vectorises (measured: sparse won on the
// bamboo samples at 1/31 of the cells, lost on a composite at 1/12).
constexpr int SPARSE_YOUNG_RATIO = 16;

// The least of x[0..n): eight independent lanes, so that it vectorises
// (one running minimum is a chain of dependent instructions).
float min_of(const float* x, int n) {
    float lane[8];
    std::fill(lane, lane + 8, INF);
    int i = 0;
    for (; i + 8 <= n; i += 8)
        for (int k = 0; k < 8; ++k) lane[k] = std::min(lane[k], x[i + k]);
    float least = INF;
    for (; i < n; ++i) least = std::min(least, x[i]);
    for (float v : lane) least = std::min(least, v);
    return least;
}

// The node costs of every source frame at output frame t (Objective::node, vectorised), into node[0..F).
void node_costs(const Objective& obj, int t, float* node) {
    const int F = obj.g->F;
    const Vec3f c = (*obj.target)[size_t(t)];
    const float alpha = obj.alpha;
    const float *mx = obj.g->mx.data(), *my = obj.g->my.data(), *mz = obj.g->mz.data();
    for (int q = 0; q < F; ++q) {
        const float dx = mx[q] - c[0], dy = my[q] - c[1], dz = mz[q] - c[2];
        node[q] = alpha * std::sqrt(dx * dx + dy * dy + dz * dz);
    }
    if (obj.avoid && (*obj.avoid)[size_t(t)] >= 0 && (*obj.avoid)[size_t(t)] < F)
        node[(*obj.avoid)[size_t(t)]] += obj.repel;
    if (obj.seam) {
        const float* row = obj.seam + size_t(t) * size_t(F);
        for (int q = 0; q < F; ++q) node[q] += row[q];
    }
}

// The node costs of all n output frames (rows 1..n − 1; row 0 is the fixed start's), into s.node.
void node_rows(const Objective& obj, int n, ExactScratch& s) {
    const size_t F = size_t(obj.g->F);
    s.node.resize(size_t(n) * F);
    for (int t = 1; t < n; ++t) node_costs(obj, t, s.node.data() + size_t(t) * F);
}

// Whether no walk from w[0] has a lower E than w, by a bound on the node
// costs alone (s.node, node_rows), at a small part of an exact pass's cost.
// A walk v ≠ w differs from w over intervals [a, b]. Over each it pays at
// least Σ δ_t, δ_t the cheapest other frame's node cost at t less w's; it
// enters by a jump of its own (≥ the cheapest jump) unless w jumps at a, and
// leaves by one unless w jumps at b + 1 or the output ends; it saves at most
// w's jump costs over [a, b + 1]; and where it both enters and leaves by
// its own jumps, it lasts m frames at least (a piece ages before it jumps).
// Where no interval can pay less than 0, w is optimal. The graph's other
// limits are left out, so the bound only ever errs towards searching.
bool no_walk_beats(const Objective& obj, const std::vector<int32_t>& w, ExactScratch& s) {
    const GroupPrep& g = *obj.g;
    const int F = g.F, n = int(w.size()), m = g.min_piece;
    // The pass must have a walk to return (a viable start), and w's E must be
    // its edges' (a walk playing a joint-only jump is fine: the pass just
    // cannot play it).
    if (F < 2 || n < 2 || w[0] < 0 || w[0] >= F || !g.alive[size_t(w[0])] || !g.is_viable(w[0], m)) return false;
    for (int t = 1; t < n; ++t)
        if (g.find_edge(w[size_t(t) - 1], w[size_t(t)]) < 0) return false;
    const double jump = g.cheapest_jump;                                       // +inf: no jump to enter or leave by
    auto steps = [&](int t) { return w[size_t(t)] == w[size_t(t) - 1] + 1; };  // w plays on into t
    auto w_jump_cost = [&](int t) -> double {
        return obj.edge_cost(w[size_t(t) - 1], g.find_edge(w[size_t(t) - 1], w[size_t(t)]), t);
    };
    // P[b] = Σ_{t ≤ b} (δ_t − w's jump cost at t). An interval [a, b] pays
    // entry(a) + P[b] − P[a − 1] + leave(b + 1); the running minima of
    // entry(a) − P[a − 1] over the starts a ≤ b where w jumps (v may enter by
    // playing on), where w steps (v enters by a jump), and of the latter those
    // at least m frames before b.
    std::vector<double>& before = s.prefix;  // P[a − 1] at each start a
    before.resize(size_t(n));
    double prefix = 0.0, by_w_jump = INF, by_own_jump = INF, by_own_jump_aged = INF;
    double jc = steps(1) ? 0.0 : w_jump_cost(1);
    for (int b = 1; b < n; ++b) {
        float* row = s.node.data() + size_t(b) * size_t(F);
        const int32_t q = w[size_t(b)];
        const float own = row[q];
        row[q] = INF;  // the cheapest of the other frames (vectorised), then put back
        const float other = min_of(row, F);
        row[q] = own;
        before[size_t(b)] = prefix;
        if (steps(b))
            by_own_jump = std::min(by_own_jump, jump - prefix);
        else
            by_w_jump = std::min(by_w_jump, -prefix);
        const int aged = b - m + 1;  // the latest start of an interval of m frames ending at b
        if (aged >= 1 && steps(aged)) by_own_jump_aged = std::min(by_own_jump_aged, jump - before[size_t(aged)]);
        prefix += std::min(1e30, double(other) - double(own)) - jc;
        if (b == n - 1) return by_w_jump + prefix >= 0.0 && by_own_jump + prefix >= 0.0;  // free end
        const bool leaves_by_own_jump = steps(b + 1);
        jc = leaves_by_own_jump ? 0.0 : w_jump_cost(b + 1);
        const double least = leaves_by_own_jump ? jump + prefix + std::min(by_w_jump, by_own_jump_aged)
                                                : prefix - jc + std::min(by_w_jump, by_own_jump);
        if (!(least >= 0.0)) return false;
    }
    return true;
}

// Sizes the exact pass's per-call arrays for group g over n output frames.
void prepare_exact(const GroupPrep& g, int n, ExactScratch& s) {
    const size_t S = size_t(g.F) * size_t(g.min_piece);
    s.cur.assign(S, INF);
    s.next.assign(S, INF);
    s.land_from.resize(size_t(n) * size_t(g.F));
    s.aged_from.resize(size_t(n) * size_t(g.F));
    s.may_land.assign((size_t(g.F) + 7) / 8 * 8, 0);
}

// exact_pass's natural steps into output frame t, (q − 1, a − 1) → (q, a)
// and (q − 1, m) → (q, m) (frame 0 has none), from the states at t − 1 in
// `cur` into `next`; with `sparse`, the young states are s.young's lists.
void natural_steps(const GroupPrep& g, int t, const float* node, const float* cur, float* next, uint8_t* aged_from,
                   bool sparse, ExactScratch& s) {
    const int F = g.F, m = g.min_piece, ring = m - 1;
    const float* into = g.into.data();
    auto id = [F](int p, int a) { return size_t(a - 1) * size_t(F) + size_t(p); };
    for (int a = 1; a <= m; ++a) next[id(0, a)] = INF;
    aged_from[0] = uint8_t(m);
    if (m == 1) {
        for (int q = 1; q < F; ++q) next[q] = cur[q - 1] + into[q] + node[q];
        std::fill(aged_from + 1, aged_from + F, uint8_t(1));
    } else if (sparse) {
        std::fill(next + 1, next + F, INF);
        const float* aged = cur + id(0, m);
        float* to = next + id(0, m);
        const float* in = into + id(0, m);
        for (int q = 1; q < F; ++q) {
            to[q] = aged[q - 1] + in[q] + node[q];
            aged_from[q] = uint8_t(m);
        }
        // The pieces that landed m − 1 frames ago come of age (as the dense rows: min(young, aged)).
        std::vector<std::pair<int32_t, float>>& of_age = s.young[size_t(t % ring)];
        for (const auto& [p, c] : of_age) {
            const int q = p + 1;
            if (q >= F) continue;
            const float young = c + in[q] + node[q];
            if (!(to[q] < young)) to[q] = young, aged_from[q] = uint8_t(m - 1);
        }
        of_age.clear();
        s.landed_at[size_t(t % ring)] = t;  // this frame's landings go here
        // The younger ones step on, a frame and an age.
        for (int k = 0; k < ring; ++k) {
            if (k == t % ring || s.landed_at[size_t(k)] < 0) continue;
            const float* in_age = into + id(0, t - s.landed_at[size_t(k)] + 1);
            std::vector<std::pair<int32_t, float>>& y = s.young[size_t(k)];
            size_t kept = 0;
            for (const auto& [p, c] : y) {
                const int q = p + 1;
                if (q >= F) continue;
                const float stepped = c + in_age[q] + node[q];
                if (stepped < INF) y[kept++] = {q, stepped};
            }
            y.resize(kept);
        }
    } else {
        std::fill(next + 1, next + F, INF);
        for (int a = 2; a < m; ++a) {
            const float* from = cur + id(0, a - 1);
            float* to = next + id(0, a);
            const float* in = into + id(0, a);
            for (int q = 1; q < F; ++q) to[q] = from[q - 1] + in[q] + node[q];
        }
        const float* young = cur + id(0, m - 1);
        const float* aged = cur + id(0, m);
        float* to = next + id(0, m);
        const float* in = into + id(0, m);
        for (int q = 1; q < F; ++q) {
            const float a = young[q - 1] + in[q] + node[q];
            const float b = aged[q - 1] + in[q] + node[q];
            aged_from[q] = uint8_t(b < a ? m : m - 1);
            to[q] = std::min(a, b);
        }
    }
}

// exact_pass's jumps into output frame t, out of the fully aged states at
// t − 1 (`aged`) into age 1 of `next`, whose natural steps natural_steps has
// written. Per landing frame q cheapest first: none from the cheapest aged
// state can win once its cost bound does not (then none of the dearer ones
// can either). A landing no cheaper than q's fully aged state is dropped:
// that can do all it can. Instantiated with and without seam costs, so that
// the loop without them carries no trace of their code.
template <bool with_seam>
void jumps_into_age_one(const Objective& obj, int t, const float* node, const float* aged, float* next,
                        int32_t* land_from, uint8_t* aged_from, bool sparse, ExactScratch& s) {
    const GroupPrep& g = *obj.g;
    const int F = g.F, m = g.min_piece;
    const int32_t *j_start = g.j_start.data(), *j_from = g.j_from.data(), *j_edge = g.j_edge.data();
    const float *j_cost = g.j_cost.data(), *j_least = g.j_least.data();
    const float cheapest = min_of(aged, F);
    if (cheapest == INF) return;
    const float* aged_now = next + size_t(m - 1) * size_t(F);
    // The frames where the cheapest jump from the cheapest state could still
    // land are marked first, without a branch: they are one in five to one in
    // twelve on the samples, at random, where a branch per frame mispredicts.
    uint8_t* may_land = s.may_land.data();
    for (int q = 0; q < F; ++q) may_land[q] = cheapest + j_least[q] + node[q] < std::min(next[q], aged_now[q]);
    static_assert(std::endian::native == std::endian::little, "byte q of a word is its q-th lowest");
    for (int word = 0; word < F; word += 8) {
        uint64_t bits;
        std::memcpy(&bits, may_land + word, 8);
        while (bits) {
            const int q = word + std::countr_zero(bits) / 8;
            bits &= bits - 1;
            float best = std::min(next[q], aged_now[q]);
            const float nq = node[q];
            bool landed = false;
            for (int32_t j = j_start[q]; j < j_start[q + 1]; ++j) {
                if (cheapest + j_cost[j] + nq >= best) break;
                const int32_t p = j_from[j];
                const float c0 = aged[p];
                // Seam costs are non-negative: a jump no cheaper without its seam cost cannot win.
                const float lower = c0 + j_cost[j] + nq;
                if (lower >= best) continue;
                const float c = with_seam ? c0 + obj.edge_cost(p, j_edge[j], t) + nq : lower;
                if (c < best) {
                    best = c;
                    next[q] = c;
                    land_from[q] = p;
                    landed = true;
                    if (m == 1) aged_from[q] = 0;
                }
            }
            if (sparse && landed) s.young[size_t(t % (m - 1))].push_back({q, next[q]});
        }
    }
}

// The exact minimum of E over every walk of all output frames from w[0] (free
// end), as exact_walk, at a cost that lets the synthesis run it on every
// instance. A young piece can only step naturally, so one age's natural steps
// are one shifted array add (vectorised); only the fully aged states' jumps
// are relaxed one by one, and a jump's seam cost (a loop over its blend) only
// when it could still win. A landing no cheaper than an older state of the
// same frame is dropped: the older state can do all it can. Parents are kept
// per output frame for the landings and the fully aged states only (the other
// states have one predecessor). Reads the node costs from s.node (node_rows).
// Writes the walk into w and returns its E; INF (w unchanged) when no walk
// exists or n·F exceeds EXACT_PASS_MAX_CELLS.
float exact_pass(const Objective& obj, std::vector<int32_t>& w, ExactScratch& s) {
    const GroupPrep& g = *obj.g;
    const int F = g.F, m = g.min_piece, n = int(w.size());
    if (n == 0) return 0.0f;
    if (size_t(n) * size_t(F) > EXACT_PASS_MAX_CELLS) return INF;
    const size_t S = size_t(F) * size_t(m);
    BL_CHECK(g.into.size() == S && g.j_start.size() == size_t(F) + 1);  // finish_group built the tables
    auto id = [F](int p, int a) { return size_t(a - 1) * size_t(F) + size_t(p); };
    prepare_exact(g, n, s);
    s.cur[id(w[0], m)] = obj.node(w[0], 0);
    float* cur = s.cur.data();
    float* next = s.next.data();
    // A few pieces land per output frame (3 % of a long clip's frames on the
    // samples), so the young states are mostly +inf: they are kept as lists
    // of the live ones, which reproduce the rows exactly, until they are too
    // many (dense graphs), when they go into the rows for the rest of the pass.
    bool sparse = m >= 3;
    const int ring = m - 1;
    const size_t young_cells = size_t(std::max(0, m - 2)) * size_t(F);
    if (sparse) {
        s.young.resize(size_t(ring));
        for (auto& y : s.young) y.clear();
        s.landed_at.assign(size_t(ring), -1);
    }
    // The listed young states into the rows of `cur`, the states at output
    // frame t − 1 (ages 2 .. m − 1 are +inf there while sparse).
    auto young_into_rows = [&](int t) {
        for (int k = 0; k < ring; ++k)
            for (const auto& [p, c] : s.young[size_t(k)]) cur[id(p, t - s.landed_at[size_t(k)])] = c;
    };
    for (int t = 1; t < n; ++t) {
        if (sparse) {
            size_t live = 0;
            for (const auto& y : s.young) live += y.size();
            if (live * SPARSE_YOUNG_RATIO >= young_cells) {
                young_into_rows(t);
                sparse = false;
            }
        }
        const float* node = s.node.data() + size_t(t) * size_t(F);
        int32_t* land_from = s.land_from.data() + size_t(t) * size_t(F);
        uint8_t* aged_from = s.aged_from.data() + size_t(t) * size_t(F);
        natural_steps(g, t, node, cur, next, aged_from, sparse, s);
        // Jumps out of the fully aged states into age 1.
        if (obj.seam)
            jumps_into_age_one<true>(obj, t, node, cur + id(0, m), next, land_from, aged_from, sparse, s);
        else
            jumps_into_age_one<false>(obj, t, node, cur + id(0, m), next, land_from, aged_from, sparse, s);
        std::swap(cur, next);
    }
    if (sparse) young_into_rows(n);  // the last frame's, where the final state is picked
    size_t best = S;
    for (int p = 0; p < F; ++p)
        for (int a = 1; a <= m; ++a) {
            const size_t st = id(p, a);
            if (cur[st] < INF && (best == S || cur[st] < cur[best])) best = st;
        }
    if (best == S) return INF;
    const float e = cur[best];
    // Back from the cheapest final state.
    int q = int(best % size_t(F)), a = int(best / size_t(F)) + 1;
    for (int t = n - 1; t >= 1; --t) {
        w[size_t(t)] = q;
        const size_t cell = size_t(t) * size_t(F) + size_t(q);
        const bool jumped = m == 1 ? s.aged_from[cell] == 0 : a == 1;
        if (jumped) {
            q = s.land_from[cell];
            a = m;
        } else {
            a = a == m ? int(s.aged_from[cell]) : a - 1;
            --q;
        }
    }
    return e;
}

}  // namespace

double search_scratch_bytes(int source_frames, int output_frames) {
    const size_t cells = size_t(std::max(0, source_frames)) * size_t(std::max(0, output_frames));
    if (cells > EXACT_PASS_MAX_CELLS) return 0.0;  // the beam's levels instead: small
    return double(cells) * double(sizeof(float) + sizeof(int32_t) + sizeof(uint8_t));  // node rows, parents
}

namespace {

// The whole-output search from w[0] (free end): the exact pass, or the beam
// DP at WHOLE_BEAM_FACTOR × the beam where the exact pass's parents would not
// fit. Replaces w only by a walk of lower E. Returns whether the result is the
// exact optimum (windowed replacements could not improve it).
bool search_whole(const Objective& obj, std::vector<int32_t>& w, const SynthesisOptions& o, DpScratch& s) {
    const int n = int(w.size());
    if (n < 2) return true;
    const float have = obj.energy(w);
    // As improve_window: a walk already this good is kept as it is.
    if (have - obj.node(w[0], 0) <= std::max(1e-7f, o.good_enough * float(n - 1))) return false;
    // A walk no other can beat (most of those that only confirm their walk)
    // is kept without the pass, whose node costs the bound computes anyway.
    if (size_t(n) * size_t(obj.g->F) <= EXACT_PASS_MAX_CELLS) {
        node_rows(obj, n, s.exact);
        if (no_walk_beats(obj, w, s.exact)) return true;
    }
    std::vector<int32_t> best = w;
    if (exact_pass(obj, best, s.exact) == INF) {
        if (n > 2 && o.beam > 0) improve_window(obj, w, 0, n - 1, true, WHOLE_BEAM_FACTOR * o.beam, o.good_enough, s);
        return false;
    }
    if (obj.energy(best) < have - 1e-5f * (1.0f + have)) w.swap(best);
    return true;
}

// This thread's search scratch, kept from call to call: its arrays (n·F per
// exact pass) are allocated once per worker, not per chunk of instances
// (on one instance, a fresh 3 MB a call cost more in page faults than the
// search). Every array is written before it is read, so what an earlier
// search left changes nothing. The searches start no parallel work, so a
// thread never holds two leases (checked).
struct ScratchLease {
    DpScratch& scratch;
    ScratchLease() : scratch(slot().first) {
        BL_CHECK(!slot().second);
        slot().second = true;
    }
    ~ScratchLease() { slot().second = false; }
    ScratchLease(const ScratchLease&) = delete;
    ScratchLease& operator=(const ScratchLease&) = delete;

private:
    static std::pair<DpScratch, bool>& slot() {
        thread_local std::pair<DpScratch, bool> s;
        return s;
    }
};

// A re-synthesis's duplicate: its walks per group, and the cost per frame shown in step with it.
struct Avoid {
    const std::vector<std::vector<int32_t>>* walks = nullptr;
    float repel = 0.0f;
};

struct Context {
    const std::vector<TemplateMotion>* templates;
    const std::vector<InstanceRequest>* requests;
    const SynthesisOptions* options;
    std::vector<TemplatePrep> preps;
};

int attempts_for(const SynthesisOptions& o) {
    return std::max(1, int(std::lround(double(o.iterations) * o.frames / 1000.0)));
}

std::vector<int32_t> avoid_walk_of(const std::vector<std::vector<int32_t>>* avoid, size_t gi, int n) {
    std::vector<int32_t> avoid_walk;
    if (avoid) {
        avoid_walk = (*avoid)[gi];
        avoid_walk.resize(size_t(n), -1);
    }
    return avoid_walk;
}

// An instance's plan before its walks: its identity, its given root path
// (dynamic) and the hashes of its target's blocks.
InstancePlan new_instance_plan(const InstanceRequest& req, const TemplateMotion& tm, const SynthesisOptions& o,
                               const std::vector<Vec3f>& target) {
    InstancePlan ip;
    ip.template_index = req.template_index;
    ip.ground_xz = req.ground_xz;
    ip.seed = req.seed;
    if (tm.dynamic) {
        ip.root_path.resize(size_t(o.frames));
        for (int t = 0; t < o.frames; ++t)
            ip.root_path[size_t(t)] = req.root_path.empty()
                                          ? RootPose{}
                                          : req.root_path[size_t(std::min<int>(t, int(req.root_path.size()) - 1))];
    }
    ip.target_hash = hash_target(target, req);
    return ip;
}

// A responding group's first frame: the shared start where it can start there too.
int group_start(const Objective& obj, const GroupPrep& g, bool dynamic, const SynthesisOptions& o,
                const Locomotion* loco, int shared_start, int n, Rng& grng) {
    int start = shared_start;
    if (start < 0 || !g.alive[size_t(start)] || !g.is_viable(start, g.min_piece)) start = -1;
    if (start >= 0 && obj.seam && !dynamic) {
        // A group walked before may have started elsewhere (the shared start
        // was no start of its graph): the shared start must suit its seams as
        // well as a near-tie would, or the two tear apart from the first
        // frames (the search keeps each walk's start).
        std::vector<std::pair<float, int>> scored = scored_starts(obj, o.initial_window, n);
        float best = INF, shared = INF;
        for (auto& sp : scored) {
            best = std::min(best, sp.first);
            if (sp.second == start) shared = sp.first;
        }
        if (shared > best + start_tie(obj)) start = -1;
    }
    if (start < 0) start = choose_start(obj, dynamic, o.initial_window, n, grng);
    if (loco) {
        // Neighbours start at different phases (the first usable frame from it).
        for (int k = 0; k < g.F; ++k) {
            int p = (loco->phase + k) % g.F;
            if (g.alive[size_t(p)] && g.is_viable(p, g.min_piece)) {
                start = p;
                break;
            }
        }
    }
    return start;
}

// The root path of a dynamic instance: along its curve (path-following), or
// its given path with the feet locked.
void finish_root(InstancePlan& ip, const TemplateMotion& tm, const InstanceRequest& req, const SynthesisOptions& o,
                 const TemplatePrep& prep, const Locomotion* loco, const std::vector<int32_t>& contact_walk) {
    if (loco) {
        ip.clock = loco->clock;
        ip.curve = loco->curve;
        ip.facing = loco->facing;
        ip.arclength = loco->arclength;
        if (loco->lock && tm.gait.contact && o.foot_lock && !contact_walk.empty())
            ip.arclength = walked_arclength(*loco, contact_walk, tm.gait.advance);
        ip.root_path = curve_root_path(ip.curve, ip.arclength, ip.facing);
    } else if (tm.dynamic && o.foot_lock && o.method != Method::naive && req.root_path.size() >= 2 &&
               !prep.advance.empty()) {
        lock_feet(ip.root_path, contact_walk, prep.advance, prep.lock_window);
    }
}

// Layered: the whole mesh's jumps each moving group's graph lacks, added to
// it as joint-only edges (GroupPrep::e_joint): all moving groups taking one
// at once jump as the traditional graph does, blended as the whole mesh's fit
// says (`together`), so the joint graph (joint_group) holds the traditional
// method's walks wherever every group can land them (below). The three.js
// flag's 8 bands shared only the loop's wrap
// before: layered could follow the wind only by tearing its seams. A jump is
// added only where every moving group can land on it (its target viable in
// the group's own graph, its blend within the group's shortest piece), at
// the whole mesh's cost in its natural frame steps. The groups' own searches
// never take these edges alone, so their graphs stay as dense as they were.
void add_joint_jumps(TemplatePrep& tp, const TemplateMotion& tm, float beta) {
    const Layer* whole = whole_graph(tm);
    if (!whole || tp.moving.size() < 2 || tp.together.empty()) return;
    const int F = tm.anim->num_frames;
    for (size_t gi : tp.moving)
        if (tp.groups[gi].F != F) return;
    const float inv_step = whole->frame_step_cost > 0 ? 1.0f / whole->frame_step_cost : 1.0f;
    struct Added {
        int32_t to;
        float cost;
        FittedBlend blend;
    };
    std::vector<std::vector<Added>> added(static_cast<size_t>(F));
    for (int p = 0; p < F; ++p)
        for (const LayerEdge& e : whole->out[size_t(p)]) {
            if (e.to == p + 1 || e.to < 0 || e.to >= F) continue;
            const FittedBlend* fit = nullptr;
            for (const auto& [to, fb] : tp.together[size_t(p)])
                if (to == e.to) fit = &fb;
            if (!fit || fit->frames < 0) continue;
            bool every = true, any_lacks = false;
            for (size_t gi : tp.moving) {
                const GroupPrep& g = tp.groups[gi];
                if (g.find_edge(p, e.to) >= 0) continue;
                any_lacks = true;
                every = every && g.alive[size_t(p)] && g.is_viable(e.to, 1) && fit->frames <= g.min_piece;
            }
            if (every && any_lacks) added[size_t(p)].push_back({e.to, std::max(0.0f, e.cost) * inv_step + beta, *fit});
        }
    for (size_t gi : tp.moving) {
        GroupPrep& g = tp.groups[gi];
        GroupPrep old = g;
        g.e_start.assign(1, 0);
        g.e_to.clear(), g.e_cost.clear(), g.e_jump.clear(), g.e_blend.clear(), g.e_past_end.clear(), g.e_joint.clear();
        auto push = [&](int32_t to, float cost, uint8_t jump, int32_t blend, int32_t past_end, uint8_t joint) {
            g.e_to.push_back(to), g.e_cost.push_back(cost), g.e_jump.push_back(jump), g.e_blend.push_back(blend);
            g.e_past_end.push_back(past_end), g.e_joint.push_back(joint);
        };
        for (int p = 0; p < F; ++p) {
            for (int32_t k = old.e_start[size_t(p)]; k < old.e_start[size_t(p) + 1]; ++k)
                push(old.e_to[size_t(k)], old.e_cost[size_t(k)], old.e_jump[size_t(k)], old.e_blend[size_t(k)],
                     old.e_past_end[size_t(k)], old.e_joint[size_t(k)]);
            for (const Added& a : added[size_t(p)])
                if (old.find_edge(p, a.to) < 0) push(a.to, a.cost, 1, a.blend.frames, a.blend.past_end, 1);
            g.e_start.push_back(int32_t(g.e_to.size()));
        }
        finish_group(g);
    }
}

// Whether group g's search could have made walk `w`: its first frame a
// fully aged start, every step an edge its state may take into a viable state
// (with `together`, the walk is one all moving groups play at once: the
// joint-only jumps count too).
bool walk_valid(const GroupPrep& g, const std::vector<int32_t>& w, bool together = false) {
    if (w.empty()) return true;
    const int m = g.min_piece;
    auto in_range = [&](int32_t f) { return f >= 0 && f < g.F; };
    if (!in_range(w[0]) || !g.alive[size_t(w[0])] || !g.is_viable(w[0], m)) return false;
    int age = m;
    for (size_t t = 1; t < w.size(); ++t) {
        const int32_t p = w[t - 1], q = w[t];
        if (!in_range(q)) return false;
        int next = 0;
        for (int32_t k = g.e_start[size_t(p)]; k < g.edges_end(p, age) && next == 0; ++k)
            if (g.e_to[size_t(k)] == q)
                next = together && g.e_joint[size_t(k)] ? (g.is_viable(q, 1) ? 1 : 0) : g.next_age(age, k);
        if (next == 0) return false;
        age = next;
    }
    return true;
}

// Layered: E of all groups over output frames [t0, t1] as the searches weigh
// it (each group's steps and nodes, the seam of every pair once).
double joint_energy(const TemplatePrep& prep, const std::vector<Objective>& objs,
                    const std::vector<std::vector<int32_t>>& walks, int t0, int t1) {
    double e = 0;
    for (size_t gi = 0; gi < objs.size(); ++gi) {
        const std::vector<int32_t>& w = walks[gi];
        for (int t = t0; t <= t1; ++t)
            e += t == 0 ? objs[gi].node(w[0], 0) : objs[gi].step(w[size_t(t - 1)], w[size_t(t)], t);
    }
    for (const detail::SeamCoupling& c : prep.couplings) {
        const std::vector<int32_t>&wg = walks[size_t(c.g)], &wh = walks[size_t(c.h)];
        for (int t = t0; t <= t1; ++t)
            e += SEAM_WEIGHT * c.stretch[size_t(wg[size_t(t)]) * size_t(c.F) + size_t(wh[size_t(t)])];
    }
    return e;
}

// Layered: the node costs of the joint graph over output frames [from, to):
// at (t, q) the nodes of all responding groups at frame q plus their seams
// against the still groups' walks, added into `node` (n·F).
void add_joint_nodes(const TemplatePrep& prep, const std::vector<Objective>& objs,
                     const std::vector<std::vector<int32_t>>& done, int n, int from, int to, std::vector<float>& node) {
    const int F = prep.joint.F;
    std::vector<std::vector<int32_t>> still(done.size());
    for (size_t gi = 0; gi < done.size(); ++gi)
        if (!prep.groups[gi].layer->responds) still[gi] = done[gi];
    if (node.empty()) node.assign(size_t(n) * size_t(F), 0.0f);
    std::vector<float> seam, own(static_cast<size_t>(F));
    for (size_t gi : prep.moving) {
        detail::seam_costs(prep.couplings, int(gi), still, SEAM_WEIGHT, F, n, seam);
        for (int t = from; t < to; ++t) {
            node_costs(objs[gi], t, own.data());
            float* row = node.data() + size_t(t) * size_t(F);
            if (seam.empty())
                for (int q = 0; q < F; ++q) row[q] += own[size_t(q)];
            else
                for (int q = 0; q < F; ++q) row[q] += own[size_t(q)] + seam[size_t(t) * size_t(F) + size_t(q)];
        }
    }
}

// The joint graph's objective: its nodes are the groups' (add_joint_nodes, in
// `node`); a step that is none of its edges may not be taken.
Objective joint_objective(const TemplatePrep& prep, const std::vector<Vec3f>* target, const std::vector<float>& node) {
    Objective j{&prep.joint, target, nullptr, 0.0f, 1e6f, 0.0f};
    j.seam = node.data();
    return j;
}

// Layered: the walk all responding groups play in step, searched exactly on
// the joint graph (whose jumps include the whole mesh's wherever every group
// can land them: add_joint_jumps) from where their walks start. Where it has
// a lower E of all groups (seams included) than the walks each group found
// against the groups before it, it replaces them: the coordinate descent
// after it then starts from the best the groups can do together, so that
// layered does not lose to the mesh played as a whole for want of joint jumps.
bool start_in_step(const TemplatePrep& prep, const std::vector<Objective>& objs, const SynthesisOptions& o, int n,
                   std::vector<std::vector<int32_t>>& done, DpScratch& scratch) {
    const std::vector<size_t>& moving = prep.moving;
    const GroupPrep& J = prep.joint;
    if (moving.size() < 2 || J.F <= 0 || n < 2) return false;
    for (size_t gi : moving)
        if (done[gi].size() != size_t(n) || prep.groups[gi].F != J.F) return false;
    const int32_t start = done[moving[0]][0];
    if (!J.alive[size_t(start)] || !J.is_viable(start, J.min_piece)) return false;
    std::vector<float> node;
    add_joint_nodes(prep, objs, done, n, 0, n, node);
    const Objective jobj = joint_objective(prep, objs[moving[0]].target, node);
    std::vector<int32_t> wj(static_cast<size_t>(n));
    for (int t = 0; t < n; ++t) wj[size_t(t)] = (start + t) % J.F;
    search_whole(jobj, wj, o, scratch);
    std::vector<std::vector<int32_t>> trial = done;
    for (size_t gi : moving) {
        trial[gi] = wj;
        if (!walk_valid(prep.groups[gi], wj, true)) return false;
    }
    if (joint_energy(prep, objs, trial, 0, n - 1) >= joint_energy(prep, objs, done, 0, n - 1) - 1e-6) return false;
    done.swap(trial);
    return true;
}

// Layered: the searches move one group at a time, so groups that parted
// where each has its own jump stay parted: a group alone that plays back in
// step with one neighbour tears its seam with the others. (A first group
// jumps where only its own graph can, the rest follow as their graphs allow,
// each a frame or two apart: 23 % on a flag's seams.) Here all the responding
// groups move at once. From where they part, every one plays one walk: one
// of theirs over the span, or the best walk of the joint graph (the steps all
// their graphs have) back into step where they are in step again, at the end
// of this span or of one of the next, or on to the output's end. Whichever
// lowers E of all groups (seams included) most replaces their walks there.
bool walk_in_step(const TemplatePrep& prep, const std::vector<Objective>& objs, const SynthesisOptions& o, int n,
                  std::vector<std::vector<int32_t>>& done, DpScratch& scratch) {
    const std::vector<size_t>& moving = prep.moving;
    const GroupPrep& J = prep.joint;
    if (moving.size() < 2 || prep.couplings.empty() || n < 3) return false;
    for (size_t gi : moving)
        if (done[gi].size() != size_t(n)) return false;
    const int F = prep.groups[moving[0]].F;
    auto in_step = [&](int t) {
        for (size_t gi : moving)
            if (done[gi][size_t(t)] != done[moving[0]][size_t(t)]) return false;
        return true;
    };
    // The groups that play alone (still ones) weigh in through their seams.
    std::vector<float> node;
    int node_from = n;  // rows of `node` filled: [node_from, n)
    auto fill_node = [&](int from) {
        if (from >= node_from) return;
        add_joint_nodes(prep, objs, done, n, from, node_from, node);
        node_from = from;
    };
    constexpr int MAX_SPANS = 4;  // spans ahead a joint walk may reach across
    bool changed = false;
    std::vector<std::vector<int32_t>> trial;
    for (int a = 1; a < n;) {
        if (in_step(a) || !in_step(a - 1)) {
            ++a;
            continue;
        }
        // Ends of this span and of the next ones: frames where they are in step again.
        std::vector<int> ends;
        for (int t = a; t < n && int(ends.size()) < MAX_SPANS; ++t)
            if (!in_step(t) && t + 1 < n && in_step(t + 1)) ends.push_back(t + 1);
        const int b = ends.empty() ? n - 1 : ends[0] - 1;  // this span: [a, b]
        // Candidates: the frames all groups play over [a, last] (last + 1 held or the output's end).
        std::vector<std::vector<int32_t>> cands;
        for (size_t gi : moving) cands.emplace_back(done[gi].begin() + a, done[gi].begin() + b + 1);
        std::vector<int32_t> wj = done[moving[0]];
        int32_t f = wj[size_t(a - 1)];
        for (int t = a; t < n; ++t) wj[size_t(t)] = f = f + 1 < F ? f + 1 : 0;  // playing on
        cands.emplace_back(wj.begin() + a, wj.end());
        if (J.F == F && o.beam > 0) {
            fill_node(a);
            // Playing on is where the DP starts from; where a step of it is no
            // step of the joint graph it must not bound the search.
            const Objective jobj = joint_objective(prep, objs[0].target, node);
            std::vector<int> targets = ends;
            targets.push_back(n - 1);
            for (int te : targets) {
                std::vector<int32_t> w = wj;
                const bool free_end = te == n - 1;
                if (!free_end) std::copy(done[moving[0]].begin() + te, done[moving[0]].end(), w.begin() + te);
                improve_window(jobj, w, a - 1, te - (a - 1), free_end, WHOLE_BEAM_FACTOR * o.beam, 0.0f, scratch);
                cands.emplace_back(w.begin() + a, w.begin() + (free_end ? n : te));
            }
        }
        double best = 0;  // the drop in E
        int pick = -1;
        for (size_t c = 0; c < cands.size(); ++c) {
            const int last = a + int(cands[c].size()) - 1, t1 = std::min(last + 1, n - 1);
            trial = done;
            bool ok = true;
            for (size_t gi : moving) {
                std::copy(cands[c].begin(), cands[c].end(), trial[gi].begin() + a);
                ok = ok && walk_valid(prep.groups[gi], trial[gi], true);
            }
            if (!ok) continue;
            double drop = joint_energy(prep, objs, done, a, t1) - joint_energy(prep, objs, trial, a, t1);
            if (drop > best + 1e-6) best = drop, pick = int(c);
        }
        if (pick >= 0) {
            for (size_t gi : moving)
                std::copy(cands[size_t(pick)].begin(), cands[size_t(pick)].end(), done[gi].begin() + a);
            changed = true;
            a += int(cands[size_t(pick)].size());
        } else {
            a = b + 1;
        }
    }
    return changed;
}

// Whether two groups show the same source frames with the same weights.
bool same_mix(const PlanEvaluator::Mix& a, const PlanEvaluator::Mix& b) {
    if (a.n != b.n) return false;
    for (int k = 0; k < a.n; ++k)
        if (a.frame[k] != b.frame[k] || a.weight[k] != b.weight[k]) return false;
    return true;
}

// Layered: the search weighs a blend's seams by the frames it mixes, each
// alone against the neighbours; the mix itself may tear a seam that neither
// does (the seam band carries a group's frames onto its neighbour's vertices,
// and two frames alike for the group may be far apart there: 18 % on a
// composite's strips, crossing mid-blend). Where a group's blend does, by
// more than a 1 % stretch over what its frames alone show, the stretch is
// added to the cost of landing there and the group is searched again, by the
// beam near its current walk (a walk is replaced only by one of lower E as
// now weighed). A walk searched again may blend elsewhere, tearing anew: the
// rounds measure every state they reach, and the one whose worst mixed tear
// is least is kept (the state before the first round among them), so the
// rounds never leave a tear worse than they found (a composite's fifth part
// tore 19 % at 1,000 frames when the last round's walk was kept unchecked).
void repair_blend_seams(const TemplatePrep& prep, const SynthesisOptions& o, const std::vector<Objective>& objs, int n,
                        std::vector<std::vector<int32_t>>& done, std::vector<float>& seam, DpScratch& scratch,
                        InstancePlan& ip) {
    constexpr float TOLERATED = 0.01f;
    const size_t S = prep.groups.size();
    std::vector<std::vector<std::pair<size_t, float>>> extra(S);  // per group: (t·F + q, cost)
    PlanEvaluator::Mix mg, mh;
    // The blends' tears of the current walks: each flagged group's landing
    // costs added to `extra`; returns the worst tear over what the frames
    // alone show.
    std::vector<uint8_t> flagged(S, 0);
    // Each group's couplings, and per coupling and output frame the tear once
    // measured (both groups of a seam often blend at the same frames).
    std::vector<std::vector<size_t>> couplings_of(S);
    for (size_t ci = 0; ci < prep.couplings.size(); ++ci) {
        couplings_of[size_t(prep.couplings[ci].g)].push_back(ci);
        couplings_of[size_t(prep.couplings[ci].h)].push_back(ci);
    }
    std::vector<float> tear;
    auto measure = [&]() {
        float worst_all = 0.0f;
        std::fill(flagged.begin(), flagged.end(), uint8_t(0));
        tear.assign(prep.couplings.size() * size_t(n), -INF);
        for (size_t gi : prep.moving) {
            const GroupTrack& tr = ip.groups[gi];
            const int F = prep.groups[gi].F;
            for (size_t k = 1; k < tr.pieces.size(); ++k) {
                const Piece& p = tr.pieces[k];
                float over = 0.0f, worst = 0.0f;
                for (int j = 0; j < p.blend && p.out_start + j < n; ++j) {
                    const int t = p.out_start + j;
                    for (size_t ci : couplings_of[gi]) {
                        const detail::SeamCoupling& c = prep.couplings[ci];
                        const size_t g = size_t(c.g), h = size_t(c.h);
                        if (ip.groups[g == gi ? h : g].pieces.empty()) continue;
                        float& d = tear[ci * size_t(n) + size_t(t)];
                        if (d == -INF) {
                            detail::track_mix(ip.groups[g], t, F, mg);
                            detail::track_mix(ip.groups[h], t, F, mh);
                            const size_t a = size_t(done[g][size_t(t)]), b = size_t(done[h][size_t(t)]);
                            // Both sides in one blend: the seam shows what the whole mesh's blend
                            // shows, no tear of a seam, and none a search of one group could mend.
                            d = same_mix(mg, mh) ? 0.0f
                                                 : detail::mixed_stretch(c, mg, mh) - c.stretch[a * size_t(F) + b];
                        }
                        over += std::max(0.0f, d);
                        worst = std::max(worst, d);
                    }
                }
                worst_all = std::max(worst_all, worst);
                if (worst > TOLERATED) {
                    extra[gi].push_back({size_t(p.out_start) * size_t(F) + size_t(p.src_start), SEAM_WEIGHT * over});
                    flagged[gi] = 1;
                }
            }
        }
        return worst_all;
    };
    float best_worst = INF, worst = 0.0f;
    std::vector<std::vector<int32_t>> best_walks;
    std::vector<GroupTrack> best_groups;
    constexpr int ROUNDS = 6;  // searches again; the state after the last is measured too
    bool exact_first = true;
    for (int round = 0; round <= ROUNDS; ++round) {
        worst = measure();
        if (worst <= TOLERATED || round == ROUNDS) break;
        if (worst < best_worst) best_worst = worst, best_walks = done, best_groups = ip.groups;
        bool any = false;
        for (size_t gi : prep.moving) {
            if (!flagged[gi]) continue;
            const GroupPrep& g = prep.groups[gi];
            std::vector<std::vector<int32_t>> others = done;
            others[gi].clear();
            detail::seam_costs(prep.couplings, int(gi), others, SEAM_WEIGHT, g.F, n, seam);
            if (seam.empty()) seam.assign(size_t(n) * size_t(g.F), 0.0f);
            for (const auto& [at, cost] : extra[gi]) seam[at] += cost;
            Objective obj = objs[gi];
            obj.seam = seam.data();
            // Where the exact pass finds no walk better than the group's, the
            // beam cannot either (it only takes a better one): the pass is
            // cheaper than the beam on the clips whose repairs find nothing
            // (the three.js flag: none of 3,827), and the bound (no_walk_beats)
            // cheaper than the pass. Once one group here could do better, the
            // rest of this instance goes straight to the beam.
            if (exact_first && size_t(n) * size_t(g.F) <= EXACT_PASS_MAX_CELLS) {
                node_rows(obj, n, scratch.exact);
                if (no_walk_beats(obj, done[gi], scratch.exact)) continue;  // nor can the pass
                std::vector<int32_t> trial = done[gi];
                const float have = obj.energy(done[gi]);
                if (exact_pass(obj, trial, scratch.exact) >= have - 1e-6f * (1.0f + have)) continue;
                exact_first = false;
            }
            // The beam keeps the walk near the current one (which stays in it,
            // so E as now weighed never rises).
            if (improve_window(obj, done[gi], 0, n - 1, true, WHOLE_BEAM_FACTOR * o.beam, o.good_enough, scratch) >
                0.0f) {
                ip.groups[gi] = encode_walk(g, done[gi], false);
                any = true;
            }
        }
        if (!any) break;
    }
    if (worst > best_worst) {
        done.swap(best_walks);
        ip.groups.swap(best_groups);
    }
}

// Whether group gi's walk stretches no seam with the groups after it (by
// index) at all: not at the frames it shows, nor at the outgoing frames its
// blends show (the seam terms Objective::node and blend_seam read).
bool untorn_by_later(const TemplatePrep& prep, size_t gi, const std::vector<std::vector<int32_t>>& done) {
    const GroupPrep& g = prep.groups[gi];
    const std::vector<int32_t>& w = done[gi];
    const int n = int(w.size());
    for (const detail::SeamCoupling& c : prep.couplings) {
        const size_t h = size_t(c.g) == gi ? size_t(c.h) : size_t(c.h) == gi ? size_t(c.g) : gi;
        if (h <= gi) continue;
        const std::vector<int32_t>& v = done[h];
        if (v.size() != w.size()) return false;
        const bool first = size_t(c.g) == gi;
        auto stretches = [&](int f, int t) {
            const size_t a = size_t(first ? f : v[size_t(t)]), b = size_t(first ? v[size_t(t)] : f);
            return c.stretch[a * size_t(c.F) + b] != 0.0f;
        };
        for (int t = 0; t < n; ++t) {
            if (stretches(w[size_t(t)], t)) return false;
            if (t == 0) continue;
            const int32_t k = g.find_edge(w[size_t(t) - 1], w[size_t(t)]);
            if (k < 0) return false;
            if (!g.e_jump[size_t(k)]) continue;
            for (int j = 0; j < g.e_blend[size_t(k)] && t + j < n; ++j)
                if (stretches(outgoing_frame(g, w[size_t(t) - 1], j, g.e_past_end[size_t(k)]), t + j)) return false;
        }
    }
    return true;
}

// The layered method's later passes (see synthesize_instance): rounds of
// coordinate descent on the groups' joint E, each responding group searched
// again (exactly) against the walks all the others have now, until no walk
// changes; then all groups moved at once where they parted (walk_in_step),
// and blends whose mix tears a seam re-costed (repair_blend_seams). Returns
// E over all groups.
double second_pass(const TemplatePrep& prep, const SynthesisOptions& o, const Avoid& avoid_of,
                   const std::vector<Vec3f>& walk_target, int n, const std::vector<uint8_t>& searched_exactly,
                   std::vector<std::vector<int32_t>>& done, std::vector<float>& seam, DpScratch& scratch,
                   InstancePlan& ip) {
    const std::vector<std::vector<int32_t>>* avoid = avoid_of.walks;
    std::vector<std::vector<int32_t>> avoid_walks(prep.groups.size());
    std::vector<Objective> objs;
    for (size_t gi = 0; gi < prep.groups.size(); ++gi) {
        avoid_walks[gi] = avoid_walk_of(avoid, gi, n);
        objs.push_back(
            {&prep.groups[gi], &walk_target, avoid ? &avoid_walks[gi] : nullptr, o.alpha, o.beta, avoid_of.repel});
    }
    const bool restarted = o.method != Method::naive && start_in_step(prep, objs, o, n, done, scratch);
    if (restarted)
        for (size_t gi : prep.moving) ip.groups[gi] = encode_walk(prep.groups[gi], done[gi], false);
    // A group searched exactly since its neighbours last changed would find
    // its own walk again: its search is skipped (clock: searches so far; the
    // beam, where the exact pass did not run, may improve on its own result).
    const size_t S = prep.groups.size();
    std::vector<std::vector<size_t>> neighbours(S);
    for (const detail::SeamCoupling& c : prep.couplings) {
        neighbours[size_t(c.g)].push_back(size_t(c.h));
        neighbours[size_t(c.h)].push_back(size_t(c.g));
    }
    std::vector<int64_t> searched_at(S, -1), changed_at(S, 0);
    std::vector<uint8_t> exact_at(S, 0);  // its last search was exact (searched_at is then set)
    int64_t clock = 0;
    // The first pass searched each group exactly against the groups before
    // it. Where its walk stretches no seam with the groups after it, those add
    // nothing to its walk's E and never lower another walk's: it is the
    // optimum against all of them already (until one of them changes).
    for (size_t gi = 0; gi < S && !restarted; ++gi)
        if (searched_exactly[gi] && untorn_by_later(prep, gi, done)) searched_at[gi] = 0, exact_at[gi] = 1;
    for (int round = 0; round < MAX_SECOND_PASSES; ++round) {
        bool changed = false;
        for (size_t gi = 0; gi < S; ++gi) {
            const GroupPrep& g = prep.groups[gi];
            if (!g.layer->responds || o.method == Method::naive || n <= 2) continue;
            if (exact_at[gi] && std::none_of(neighbours[gi].begin(), neighbours[gi].end(),
                                             [&](size_t h) { return changed_at[h] > searched_at[gi]; }))
                continue;
            searched_at[gi] = ++clock;
            std::vector<std::vector<int32_t>> others = done;
            others[gi].clear();
            detail::seam_costs(prep.couplings, int(gi), others, SEAM_WEIGHT, g.F, n, seam);
            if (seam.empty()) continue;
            Objective obj = objs[gi];
            obj.seam = seam.data();
            std::vector<int32_t>& wg = done[gi];
            const std::vector<int32_t> before = wg;
            exact_at[gi] = search_whole(obj, wg, o, scratch);
            if (wg != before) {
                ip.groups[gi] = encode_walk(g, wg, false);
                changed_at[gi] = clock;
                changed = true;
            }
        }
        if (!changed) break;
    }
    if (walk_in_step(prep, objs, o, n, done, scratch))
        for (size_t gi = 0; gi < prep.groups.size(); ++gi)
            if (prep.groups[gi].layer->responds) ip.groups[gi] = encode_walk(prep.groups[gi], done[gi], false);
    if (o.beam > 0 && n > 2) repair_blend_seams(prep, o, objs, n, done, seam, scratch, ip);
    double e_all = 0;
    for (size_t gi = 0; gi < prep.groups.size(); ++gi) {
        Objective plain = objs[gi];
        plain.avoid = nullptr;
        e_all += plain.energy(done[gi]) * prep.groups[gi].weight;
    }
    return e_all;
}

// One instance from scratch (or from `prev`'s walks, optimising only the changed blocks).
InstancePlan synthesize_instance(const Context& ctx, int index, uint64_t seed, const Avoid& avoid_of,
                                 const InstancePlan* prev, DpScratch& scratch) {
    const std::vector<std::vector<int32_t>>* avoid = avoid_of.walks;
    const SynthesisOptions& o = *ctx.options;
    const InstanceRequest& req = (*ctx.requests)[size_t(index)];
    const TemplateMotion& tm = (*ctx.templates)[size_t(req.template_index)];
    const TemplatePrep& prep = ctx.preps[size_t(req.template_index)];
    std::vector<Vec3f> target = request_target(tm, req, o);
    // Stride-matched path instance: the walk runs on its own clock, so it
    // spans the walk frames the clock reaches, and its target is read there.
    const Locomotion* loco = tm.dynamic && !req.locomotion.clock.empty() ? &req.locomotion : nullptr;
    const int n = loco ? clocked_walk_length(*loco, o.frames) : o.frames;
    std::vector<Vec3f> walk_target = loco ? clocked_target(*loco, target, n) : target;

    InstancePlan ip = new_instance_plan(req, tm, o, target);

    std::vector<uint8_t> changed;
    if (prev) {
        changed.resize(ip.target_hash.size());
        for (size_t b = 0; b < changed.size(); ++b)
            changed[b] = b >= prev->target_hash.size() || prev->target_hash[b] != ip.target_hash[b];
    }

    Rng rng(seed);
    std::vector<int32_t> w(static_cast<size_t>(n)), contact_walk;
    double e0 = 0, e1 = 0;
    int shared_start = -1;
    std::vector<std::vector<int32_t>> done(prep.groups.size());    // walks of the groups so far
    std::vector<uint8_t> searched_exactly(prep.groups.size(), 0);  // by the exact pass, against the groups before
    std::vector<float> seam;
    for (size_t gi = 0; gi < prep.groups.size(); ++gi) {
        const GroupPrep& g = prep.groups[gi];
        std::vector<int32_t> avoid_walk = avoid_walk_of(avoid, gi, n);
        std::vector<Vec3f> group_target;
        if (loco && loco->natural_target) {
            // An in-place cycle aims at its own cycle from its phase: playing on is free.
            group_target.resize(size_t(n));
            for (int j = 0; j < n; ++j) group_target[size_t(j)] = g.meta[size_t((loco->phase + j) % g.F)];
        }
        const std::vector<Vec3f>& tgt = group_target.empty() ? walk_target : group_target;
        Objective obj{&g, &tgt, avoid ? &avoid_walk : nullptr, o.alpha, o.beta, avoid_of.repel};
        // Layered: the stretch against the seams of the groups walked before.
        detail::seam_costs(prep.couplings, int(gi), done, SEAM_WEIGHT, g.F, n, seam);
        if (!seam.empty()) obj.seam = seam.data();
        // E as reported leaves out the re-synthesis repulsion.
        Objective plain = obj;
        plain.avoid = nullptr;
        Rng grng(mix_seed(rng.next(), gi));
        if (o.method == Method::naive || !g.layer->responds) {
            // The source looped from a random start, cut at the wrap (a group
            // that does not move shows the same pose whatever it plays).
            int start = int(grng.below(uint32_t(g.F)));
            if (loco) start = ((loco->phase % g.F) + g.F) % g.F;
            for (int t = 0; t < n; ++t) w[size_t(t)] = (start + t) % g.F;
            float e = plain.energy(w);
            e0 += e * g.weight;
            e1 += e * g.weight;
            ip.groups.push_back(encode_walk(g, w, true));
            done[gi] = w;
            if (int(gi) == prep.contact_group) contact_walk = w;
            continue;
        }
        // Groups start in step (the first responding group's start, where the
        // others can start there too): a group's own near-tie pick would put
        // its seams out of phase from the first frame.
        const int start = group_start(obj, g, tm.dynamic, o, loco, shared_start, n, grng);
        if (shared_start < 0) shared_start = start;
        initial_walk(obj, start, w);
        float e_greedy = plain.energy(w);
        e0 += e_greedy * g.weight;
        bool from_prev = false;
        if (prev) {
            // Edit: keep the previous walk (re-optimised where the constraints
            // changed) unless the fresh greedy walk is already better.
            std::vector<int32_t> pw = track_walk(prev->groups[gi], n);
            if (plain.energy(pw) <= e_greedy) {
                w.swap(pw);
                from_prev = true;
            }
        }
        int attempts = attempts_for(o);
        if (from_prev) {
            size_t nc = size_t(std::count(changed.begin(), changed.end(), uint8_t(1)));
            attempts = int(std::ceil(double(attempts) * double(nc) / double(std::max<size_t>(1, changed.size()))));
            hill_climb(obj, w, attempts, o.replace_span, o.beam, o.good_enough, &changed, grng, scratch);
        } else {
            // The exact optimum over the whole output from the chosen start;
            // windowed replacements only where that did not run (too large).
            if (search_whole(obj, w, o, scratch))
                searched_exactly[gi] = 1;
            else
                hill_climb(obj, w, attempts, o.replace_span, o.beam, o.good_enough, nullptr, grng, scratch);
        }
        e1 += plain.energy(w) * g.weight;
        ip.groups.push_back(encode_walk(g, w, false));
        done[gi] = w;
        if (int(gi) == prep.contact_group) contact_walk = w;
    }
    finish_root(ip, tm, req, o, prep, loco, contact_walk);
    // Layered: each group was searched against the groups before it only.
    // Later passes search each responding group again against the current
    // walks of all its neighbours (a walk is replaced only by one of lower E),
    // until none changes: a group early in the order now makes room for the
    // seams of the ones after it.
    if (o.method == Method::layered && !prep.couplings.empty() && !loco && !prev)
        e1 = second_pass(prep, o, avoid_of, walk_target, n, searched_exactly, done, seam, scratch, ip);
    if (o.method == Method::layered) harmonize_blends(ip, prep);
    ip.energy_initial = float(e0);
    ip.energy = float(e1);
    return ip;
}

// Neighbour check (§6), in rounds. An instance in step with its nearest
// same-template neighbour for overlap_run frames (inside pieces of at
// least overlap_piece frames) is redone with a derived seed, a start other
// than the neighbour's, and a cost for every frame it shares with it, 4×
// higher at each attempt. A round redoes its instances in parallel, each
// against the plan as the round found it (of a pair in step both ways,
// only the first), so the result does not depend on the threads. A redo
// may fall in step with an instance whose nearest it is: the next round
// finds that pair.
void part_neighbours_in_step(const Context& ctx, Plan& plan) {
    const std::vector<TemplateMotion>& templates = *ctx.templates;
    const std::vector<InstanceRequest>& requests = *ctx.requests;
    const SynthesisOptions& options = *ctx.options;
    const std::vector<int32_t> nn = nearest_neighbours(plan);
    const size_t count = plan.instances.size();
    std::vector<uint8_t> flagged(count, 0);
    for (int round = 0; round < options.overlap_attempts; ++round) {
        parallel_for(0, int64_t(count), 256, [&](int64_t b, int64_t e) {
            for (int64_t i = b; i < e; ++i) {
                const int32_t j = nn[size_t(i)];
                flagged[size_t(i)] =
                    j >= 0 && plan.instances[size_t(i)].resyntheses < options.overlap_attempts &&
                    shared_run(templates, plan, int(i), j, options.overlap_piece) >= options.overlap_run;
            }
        });
        std::vector<size_t> redo;
        for (size_t i = 0; i < count; ++i) {
            const size_t j = size_t(nn[i]);
            if (flagged[i] && !(j < i && flagged[j] && size_t(nn[j]) == i)) redo.push_back(i);
        }
        if (redo.empty()) break;
        std::vector<std::vector<std::vector<int32_t>>> avoid(redo.size());
        for (size_t k = 0; k < redo.size(); ++k)
            for (const GroupTrack& g : plan.instances[size_t(nn[redo[k]])].groups)
                avoid[k].push_back(track_walk(g, options.frames));
        parallel_for(0, int64_t(redo.size()), 1, [&](int64_t b, int64_t e) {
            ScratchLease lease;
            DpScratch& scratch = lease.scratch;
            for (int64_t k = b; k < e; ++k) {
                const size_t i = redo[size_t(k)];
                const int tries = plan.instances[i].resyntheses + 1;
                const float repel = options.repel * std::pow(4.0f, float(tries - 1));
                const uint64_t seed = mix_seed(requests[i].seed, uint64_t(tries));
                plan.instances[i] =
                    synthesize_instance(ctx, int(i), seed, {&avoid[size_t(k)], repel}, nullptr, scratch);
                plan.instances[i].resyntheses = tries;
            }
        });
    }
}

bool compatible(const Plan& prev, const std::vector<InstanceRequest>& requests, const SynthesisOptions& o,
                const std::vector<TemplateMotion>& templates) {
    if (!(prev.options == o) || prev.instances.size() != requests.size()) return false;
    for (size_t i = 0; i < requests.size(); ++i) {
        const InstancePlan& ip = prev.instances[i];
        if (ip.template_index != requests[i].template_index || ip.seed != requests[i].seed) return false;
        const TemplateMotion& tm = templates[size_t(ip.template_index)];
        if (int(ip.groups.size()) != group_count(tm, o.method)) return false;
        for (const GroupTrack& g : ip.groups)
            for (const Piece& p : g.pieces)
                if (p.src_start < 0 || p.src_start + p.length > tm.anim->num_frames) return false;
    }
    return true;
}

}  // namespace

Plan synthesize(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                const SynthesisOptions& options, const Plan* previous) {
    if (options.frames < 1) fail(Exit::usage, FileLoc{}, "synthesis: frames must be >= 1");
    Context ctx{&templates, &requests, &options, {}};
    for (const TemplateMotion& tm : templates) {
        if (!tm.anim) fail(Exit::internal, FileLoc{}, "synthesis: template without a source clip");
        TemplatePrep tp;
        int S = group_count(tm, options.method);
        if (S < 1) fail(Exit::internal, FileLoc{}, "synthesis: template '", tm.anim->source_name, "' has no layers");
        const float* X = fits_blends(tm, options.method) ? tm.played_frames() : nullptr;
        PlanEvaluator::SeamWeights seams;
        std::vector<std::vector<float>> influence;
        if (options.method == Method::layered && S > 1) {
            seams = detail::template_seam_weights(tm, options.method, options.seam_band);
            if (X) influence = group_influence(seams, tm.anim->num_vertices, S);
        }
        const std::vector<std::array<int32_t, 2>> edges = all_mesh_edges(tm, X);
        // The whole mesh's probe, gathered once for every group's seam-band fit and the joint jumps' fit.
        std::unique_ptr<detail::BlendFitter> whole_probe;
        if (!influence.empty())
            whole_probe = std::make_unique<detail::BlendFitter>(X, tm.anim->num_vertices, tm.anim->num_frames, false,
                                                                std::vector<int32_t>{}, 128);
        for (int g = 0; g < S; ++g) {
            const Layer& layer = layer_for(tm, options.method, g);
            float share = group_share(tm, options.method, g);
            const BlendInputs in{X, &edges, influence.empty() ? nullptr : &influence[size_t(g)], whole_probe.get()};
            tp.groups.push_back(
                prepare_group(tm, layer, share, options.speed_ref_mps, options.beta, options.min_piece, in));
            if (tp.groups.back().pops && layer.responds)
                warn(tm.anim->source_name, ": group ", g, " of ", S, " has no walk whose transitions all stay under ",
                     POP_LIMIT,
                     "x the clip's natural acceleration; transitions may pop (a longer or looping source helps)");
        }
        if (tm.dynamic && tm.anim->num_frames >= 2) {
            tp.advance = tm.root_motion().advance;
            tp.contact_group = find_contact_group(tm, options.method, tm.root_motion().in_place);
            // About a gait cycle: short clips are one or two cycles.
            tp.lock_window = std::clamp(tm.anim->num_frames, 8, 48);
        }
        if (options.method == Method::layered && S > 1) {
            tp.couplings = detail::seam_couplings(tm, X, S, seams);
            for (size_t g = 0; g < tp.groups.size(); ++g)
                if (tp.groups[g].layer->responds) tp.moving.push_back(g);
            tp.together = together_blends(tm, X, edges, whole_probe.get(), tp.groups, tp.moving);
            add_joint_jumps(tp, tm, options.beta);
            tp.joint = joint_group(tp.groups, tp.moving);
        }
        ctx.preps.push_back(std::move(tp));
    }
    for (const InstanceRequest& r : requests)
        if (r.template_index < 0 || r.template_index >= int(templates.size()))
            fail(Exit::internal, FileLoc{}, "synthesis: template index ", r.template_index, " out of range");

    bool incremental = previous && compatible(*previous, requests, options, templates);
    Plan plan;
    plan.options = options;
    plan.instances.resize(requests.size());

    // Per instance, in parallel: seeds come from the request, never the thread.
    parallel_for(0, int64_t(requests.size()), 16, [&](int64_t b, int64_t e) {
        ScratchLease lease;
        DpScratch& scratch = lease.scratch;
        for (int64_t i = b; i < e; ++i) {
            const InstanceRequest& req = requests[size_t(i)];
            if (incremental) {
                const InstancePlan& prev = previous->instances[size_t(i)];
                const TemplateMotion& tm = templates[size_t(req.template_index)];
                std::vector<uint64_t> h = hash_target(request_target(tm, req, options), req);
                if (h == prev.target_hash && prev.ground_xz == req.ground_xz) {
                    plan.instances[size_t(i)] = prev;
                    continue;
                }
                uint64_t seed = prev.resyntheses > 0 ? mix_seed(req.seed, uint64_t(prev.resyntheses)) : req.seed;
                plan.instances[size_t(i)] = synthesize_instance(ctx, int(i), seed, {}, &prev, scratch);
                plan.instances[size_t(i)].resyntheses = prev.resyntheses;
            } else {
                plan.instances[size_t(i)] = synthesize_instance(ctx, int(i), req.seed, {}, nullptr, scratch);
            }
        }
    });

    if (options.overlap_run > 0 && options.method != Method::naive) part_neighbours_in_step(ctx, plan);
    return plan;
}

namespace {

// One group prepared as synthesize() prepares it (blends fitted).
GroupPrep prepare_for_check(const TemplateMotion& tm, const SynthesisOptions& o, int group) {
    const float* X = fits_blends(tm, o.method) ? tm.played_frames() : nullptr;
    std::vector<std::vector<float>> influence;
    const int S = group_count(tm, o.method);
    if (o.method == Method::layered && S > 1 && X)
        influence = group_influence(detail::template_seam_weights(tm, o.method, o.seam_band), tm.anim->num_vertices, S);
    const std::vector<std::array<int32_t, 2>> edges = all_mesh_edges(tm, X);
    const BlendInputs in{X, &edges, influence.empty() ? nullptr : &influence[size_t(group)]};
    return prepare_group(tm, layer_for(tm, o.method, group), group_share(tm, o.method, group), o.speed_ref_mps, o.beta,
                         o.min_piece, in);
}

}  // namespace

WalkOptimum optimal_walk(const TemplateMotion& tm, int group, const std::vector<Vec3f>& target, int start,
                         const SynthesisOptions& options) {
    GroupPrep g = prepare_for_check(tm, options, group);
    Objective obj{&g, &target, nullptr, options.alpha, options.beta, options.repel};
    WalkOptimum r;
    r.walk.assign(size_t(options.frames), start);
    r.energy = exact_walk(obj, r.walk);
    return r;
}

float walk_energy(const TemplateMotion& tm, int group, const std::vector<Vec3f>& target,
                  const std::vector<int32_t>& walk, const SynthesisOptions& options) {
    GroupPrep g = prepare_for_check(tm, options, group);
    Objective obj{&g, &target, nullptr, options.alpha, options.beta, options.repel};
    return obj.energy(walk);
}

bool walk_proven_optimal(const TemplateMotion& tm, int group, const std::vector<Vec3f>& target,
                         const std::vector<int32_t>& walk, const SynthesisOptions& options) {
    GroupPrep g = prepare_for_check(tm, options, group);
    Objective obj{&g, &target, nullptr, options.alpha, options.beta, options.repel};
    ExactScratch s;
    node_rows(obj, int(walk.size()), s);
    return no_walk_beats(obj, walk, s);
}

OptimalityGap optimality_gap(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                             const Plan& plan, const std::vector<size_t>& instances) {
    OptimalityGap r;
    const SynthesisOptions& o = plan.options;
    if (o.method == Method::naive) return r;
    // Groups prepared once per template, on first use.
    std::vector<std::vector<GroupPrep>> preps(templates.size());
    std::vector<std::vector<detail::SeamCoupling>> couplings(templates.size());
    std::vector<float> seam;
    double e_plan = 0, e_opt = 0;
    for (size_t i : instances) {
        const InstancePlan& ip = plan.instances[i];
        const TemplateMotion& tm = templates[size_t(ip.template_index)];
        auto& gp = preps[size_t(ip.template_index)];
        if (gp.empty()) {
            const int S = group_count(tm, o.method);
            for (int g = 0; g < S; ++g) gp.push_back(prepare_for_check(tm, o, g));
            // The positions synthesize() couples seams on (none for a dynamic template).
            if (o.method == Method::layered && S > 1 && has_positions(*tm.anim))
                couplings[size_t(ip.template_index)] =
                    detail::seam_couplings(tm, tm.dynamic ? nullptr : tm.anim->positions.data(), S,
                                           detail::template_seam_weights(tm, o.method, o.seam_band));
        }
        std::vector<Vec3f> target = request_target(tm, requests[i], o);
        // Every other group holds its final walk (synthesis' second pass
        // searched each group against all its neighbours).
        std::vector<std::vector<int32_t>> walks(ip.groups.size());
        for (size_t g = 0; g < ip.groups.size(); ++g) walks[g] = track_walk(ip.groups[g], o.frames);
        bool checked = false;
        for (size_t g = 0; g < ip.groups.size() && g < gp.size(); ++g) {
            std::vector<int32_t> w = walks[g];
            std::vector<std::vector<int32_t>> others = walks;
            others[g].clear();
            detail::seam_costs(couplings[size_t(ip.template_index)], int(g), others, SEAM_WEIGHT, gp[g].F, o.frames,
                               seam);
            if (!gp[g].layer->responds) continue;
            Objective obj{&gp[g], &target, nullptr, o.alpha, o.beta, o.repel};
            if (!seam.empty()) obj.seam = seam.data();
            float have = obj.energy(w);
            float best = exact_walk(obj, w);
            if (best == INF) continue;
            e_plan += double(gp[g].weight) * have;
            e_opt += double(gp[g].weight) * std::min(have, best);
            checked = true;
        }
        r.instances += checked ? 1 : 0;
    }
    r.plan_energy = float(e_plan);
    r.optimal_energy = float(e_opt);
    r.gap = e_opt > 0 ? float((e_plan - e_opt) / e_opt) : 0.0f;
    return r;
}

}  // namespace synth
