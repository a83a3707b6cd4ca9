// Grouping of over-segments by motion (paper §4.1, with phase-sensitive
// features and an automatic S; see segmentation.h for the rules).
#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "base/enum_names.h"
#include "base/error.h"
#include "base/log.h"
#include "base/parallel.h"
#include "segment/segment_internal.h"

namespace synth::seg {
namespace {

// A segment none of whose vertices moves by more than this fraction of the
// liveliest vertex's RMS is static.
constexpr double STATIC_FRACTION = 0.01;
// Segment features are unit length down to this fraction of the liveliest
// segment's motion and shrink with the motion below it (noise has no pattern).
constexpr double SOFT_FLOOR = 0.05;
// Clustering runs on at most this many (weighted) points.
constexpr int MICRO_LIMIT = 128;
// D over all pairs of moving segments up to this many, else over the leaders.
constexpr int EXACT_D_LIMIT = 512;
// Graphs that price a grouping read at most this many vertices of the clip.
constexpr int PROBE_VERTICES = 1536;
// A split pays when its groups find this many transitions their parent lacks,
// and at least this fraction of the parent's count.
constexpr int MIN_NEW_TRANSITIONS = 3;
constexpr double MIN_NEW_FRACTION = 0.25;

double dist2(const double* a, const double* b, int W) {
    double acc = 0;
    for (int i = 0; i < W; ++i) acc += (a[i] - b[i]) * (a[i] - b[i]);
    return acc;
}

/// Centred centroid trajectories (S by W = 3M), softly normalised (unit length
/// down to SOFT_FLOOR of the liveliest, shrinking below), and per segment the
/// largest RMS motion of one of its vertices.
void segment_features(const MotionFrames& x, const std::vector<int32_t>& seg, int S, const std::vector<int>& frames,
                      std::vector<double>& unit, std::vector<double>& vertex_rms) {
    const int N = x.num_vertices, M = int(frames.size()), W = 3 * M;
    std::vector<int> count(S, 0);
    for (int v = 0; v < N; ++v) ++count[seg[v]];
    std::vector<double> c(size_t(M) * S * 3, 0.0);
    parallel_for(0, M, 4, [&](int64_t b, int64_t e) {
        for (int64_t m = b; m < e; ++m) {
            const float* P = x.frame(frames[m]);
            double* cm = c.data() + size_t(m) * S * 3;
            for (int v = 0; v < N; ++v)
                for (int a = 0; a < 3; ++a) cm[3 * seg[v] + a] += P[3 * v + a];
            for (int s = 0; s < S; ++s)
                for (int a = 0; a < 3; ++a) cm[3 * s + a] /= count[s];
        }
    });
    // Per-vertex RMS about the vertex's mean position.
    std::vector<double> vr(N, 0.0);
    parallel_for(0, N, 256, [&](int64_t b, int64_t e) {
        for (int64_t v = b; v < e; ++v) {
            double sum[3] = {0, 0, 0}, sq = 0;
            for (int m = 0; m < M; ++m)
                for (int a = 0; a < 3; ++a) {
                    double p = x.frame(frames[m])[3 * v + a];
                    sum[a] += p;
                    sq += p * p;
                }
            double var = sq / M - (sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]) / (double(M) * M);
            vr[v] = std::sqrt(std::max(0.0, var));
        }
    });
    vertex_rms.assign(S, 0.0);
    for (int v = 0; v < N; ++v) vertex_rms[seg[v]] = std::max(vertex_rms[seg[v]], vr[v]);

    unit.assign(size_t(S) * W, 0.0);
    std::vector<double> norm(S, 0.0);
    for (int s = 0; s < S; ++s) {
        double mean[3] = {0, 0, 0};
        for (int m = 0; m < M; ++m)
            for (int a = 0; a < 3; ++a) mean[a] += c[(size_t(m) * S + s) * 3 + a];
        double* u = &unit[size_t(s) * W];
        double n2 = 0;
        for (int m = 0; m < M; ++m)
            for (int a = 0; a < 3; ++a) {
                u[3 * m + a] = c[(size_t(m) * S + s) * 3 + a] - mean[a] / M;
                n2 += u[3 * m + a] * u[3 * m + a];
            }
        norm[s] = std::sqrt(n2);
    }
    const double soft = std::max(SOFT_FLOOR * *std::max_element(norm.begin(), norm.end()), 1e-300);
    for (int s = 0; s < S; ++s) {
        const double scale = 1.0 / std::max(norm[s], soft);
        for (int i = 0; i < W; ++i) unit[size_t(s) * W + i] *= scale;
    }
}

/// Weighted average-linkage (UPGMA) dendrogram over Q points with distances d.
struct Dendrogram {
    std::vector<std::array<int, 2>> merges;  ///< a absorbs b, in order
    std::vector<double> height;

    void build(std::vector<double> d, std::vector<double> w) {
        const int Q = int(w.size());
        std::vector<char> active(Q, 1);
        merges.clear();
        height.clear();
        for (int step = 0; step + 1 < Q; ++step) {
            int ba = -1, bb = -1;
            double best = std::numeric_limits<double>::infinity();
            for (int a = 0; a < Q; ++a) {
                if (!active[a]) continue;
                for (int b = a + 1; b < Q; ++b)
                    if (active[b] && d[size_t(a) * Q + b] < best) best = d[size_t(a) * Q + b], ba = a, bb = b;
            }
            merges.push_back({ba, bb});
            height.push_back(best);
            for (int c = 0; c < Q; ++c) {
                if (!active[c] || c == ba || c == bb) continue;
                double v = (w[ba] * d[size_t(ba) * Q + c] + w[bb] * d[size_t(bb) * Q + c]) / (w[ba] + w[bb]);
                d[size_t(ba) * Q + c] = d[size_t(c) * Q + ba] = v;
            }
            w[ba] += w[bb];
            active[bb] = 0;
        }
    }
    /// Cluster of each point with m clusters left (0.. numbered by first point).
    std::vector<int> cut(int Q, int m) const {
        std::vector<int> parent(Q);
        std::iota(parent.begin(), parent.end(), 0);
        auto find = [&](int v) {
            while (parent[v] != v) v = parent[v] = parent[parent[v]];
            return v;
        };
        for (int i = 0; i < Q - m && i < int(merges.size()); ++i) parent[find(merges[i][1])] = find(merges[i][0]);
        std::vector<int> id(Q, -1), out(Q);
        int n = 0;
        for (int q = 0; q < Q; ++q) {
            int r = find(q);
            if (id[r] < 0) id[r] = n++;
            out[q] = id[r];
        }
        return out;
    }
};

/// A grouping of the moving points.
struct Candidate {
    std::vector<int> group_of_point;
    int k = 0;
    double split_distance = 0;
};

/// group_by_motion's state, section by section: features, the static group,
/// the pooled points, D, the candidates per S, their evidence and pricing.
struct Grouping {
    const MeshAnimation& anim;
    const MotionFrames& x;
    const SegmentOptions& options;
    Segmentation& out;
    const int N, S;
    const std::vector<int32_t>& seg;
    int floor_size = 0;
    // features
    int M = 0, W = 0;
    std::vector<double> unit, rms;
    std::vector<int> size;
    bool degenerate = false;
    // the static group
    std::vector<int> moving, still;
    int still_size = 0, extra = 0;
    // pooled points
    int SM = 0, Q = 0;
    std::vector<int> leaders, point_of;
    std::vector<double> pw, pc, pd;
    double D2 = 0;
    // candidates 1..K
    std::vector<Candidate> cand;
    int K = 0, reachable = 1;
    std::vector<int> moving_point_of_segment;
    // pricing
    std::vector<int32_t> probe_vertex;
    MeshAnimation probe;
    GraphOptions gopt;
    std::map<std::vector<int>, std::vector<std::pair<int, int>>> priced;

    Grouping(const MeshAnimation& a, const MotionFrames& frames, const SegmentOptions& o, Segmentation& result)
        : anim(a),
          x(frames),
          options(o),
          out(result),
          N(frames.num_vertices),
          S(result.num_segments),
          seg(result.segment_of_vertex) {}

    void one_group() {
        out.group_of_segment.assign(S, 0);
        out.num_groups = 1;
    }

    // ---- features; false when nothing moves (one group)
    bool features() {
        std::vector<int> frames = select_frames(x.num_frames, options.max_motion_frames);
        M = int(frames.size()), W = 3 * M;
        segment_features(x, seg, S, frames, unit, rms);  // rms: of the liveliest vertex
        size.assign(S, 0);
        for (int32_t s : seg) ++size[s];
        double top = *std::max_element(rms.begin(), rms.end());
        auto bounds = anim.bounds();
        double diag = 0;
        for (int a = 0; a < 3; ++a) diag += double(bounds[1][a] - bounds[0][a]) * (bounds[1][a] - bounds[0][a]);
        diag = std::sqrt(diag);
        degenerate = !(top > 1e-5 * diag);
        if (degenerate && options.groups <= 1) return false;
        split_static(top);
        return true;
    }

    // ---- a static group of its own, when it is large enough to stand alone
    void split_static(double top) {
        // A still part stands alone; a pinned edge (a banner's top row, a flag's
        // hoist: every still vertex next to a moving one) belongs to what it holds.
        // Interior: still vertices whose mesh neighbours are all still; a still
        // segment without one is such an edge and moves with the rest.
        std::vector<char> still_seg(S, 0), fringe(N, 0);
        for (int s = 0; s < S; ++s) still_seg[s] = !degenerate && rms[s] <= STATIC_FRACTION * top;
        for (const auto& e : out.edges)
            if (still_seg[seg[e[0]]] != still_seg[seg[e[1]]]) fringe[e[0]] = fringe[e[1]] = 1;
        std::vector<int> seg_interior(S, 0);
        for (int v = 0; v < N; ++v) seg_interior[seg[v]] += still_seg[seg[v]] && !fringe[v];
        for (int s = 0; s < S; ++s) (still_seg[s] && seg_interior[s] > 0 ? still : moving).push_back(s);
        int interior = 0;
        for (int s : still) still_size += size[s], interior += seg_interior[s];
        const bool static_group = !still.empty() && !moving.empty() && still_size >= floor_size &&
                                  2 * interior >= floor_size && options.groups != 1;
        if (!static_group) {
            moving.resize(S);
            std::iota(moving.begin(), moving.end(), 0);
            still.clear();
        }
        out.has_static_group = static_group;
        extra = static_group ? 1 : 0;
    }

    // ---- pool the moving segments into at most MICRO_LIMIT weighted points
    void pool_points() {
        SM = int(moving.size());
        point_of.assign(SM, 0);
        {
            std::vector<double> nearest(SM);
            leaders.push_back(0);
            for (int i = 0; i < SM; ++i)
                nearest[i] = dist2(&unit[size_t(moving[i]) * W], &unit[size_t(moving[0]) * W], W);
            while (int(leaders.size()) < std::min(SM, MICRO_LIMIT)) {
                int far = 0;
                for (int i = 1; i < SM; ++i)
                    if (nearest[i] > nearest[far]) far = i;
                if (!(nearest[far] > 0)) break;
                const int id = int(leaders.size());
                leaders.push_back(far);
                const double* c = &unit[size_t(moving[far]) * W];
                parallel_for(0, SM, 256, [&](int64_t b, int64_t e) {
                    for (int64_t i = b; i < e; ++i) {
                        double d = dist2(&unit[size_t(moving[i]) * W], c, W);
                        if (d < nearest[i]) nearest[i] = d, point_of[i] = id;
                    }
                });
            }
        }
        Q = int(leaders.size());
        pw.assign(Q, 0.0), pc.assign(size_t(Q) * W, 0.0);
        for (int i = 0; i < SM; ++i) {
            const double w = size[moving[i]];
            pw[point_of[i]] += w;
            const double* u = &unit[size_t(moving[i]) * W];
            double* c = &pc[size_t(point_of[i]) * W];
            for (int t = 0; t < W; ++t) c[t] += w * u[t];
        }
        for (int q = 0; q < Q; ++q)
            for (int t = 0; t < W; ++t) pc[size_t(q) * W + t] /= pw[q];
        pd.assign(size_t(Q) * Q, 0.0);
        for (int a = 0; a < Q; ++a)
            for (int b = a + 1; b < Q; ++b)
                pd[size_t(a) * Q + b] = pd[size_t(b) * Q + a] =
                    std::sqrt(dist2(&pc[size_t(a) * W], &pc[size_t(b) * W], W));
    }

    // ---- D: the largest difference between two moving segments
    void max_difference() {
        D2 = 0;
        if (SM <= EXACT_D_LIMIT) {
            for (int i = 0; i < SM; ++i)
                for (int j = i + 1; j < SM; ++j)
                    D2 = std::max(D2, dist2(&unit[size_t(moving[i]) * W], &unit[size_t(moving[j]) * W], W));
        } else {
            for (int a = 0; a < Q; ++a)
                for (int b = a + 1; b < Q; ++b)
                    D2 = std::max(
                        D2, dist2(&unit[size_t(moving[leaders[a]]) * W], &unit[size_t(moving[leaders[b]]) * W], W));
        }
        out.max_motion_difference = std::sqrt(D2);
    }

    // ---- every reachable S from the dendrogram, groups under the floor absorbed
    void candidates() {
        Dendrogram tree;
        tree.build(pd, pw);
        const int wanted_moving = options.groups > 0 ? options.groups - extra : std::max(1, options.max_groups - extra);
        cand.resize(2);  // cand[k], k = 1..; S = 1 needs no floor
        cand[1].k = 1;
        cand[1].group_of_point.assign(Q, 0);
        reachable = 1;
        for (int m = 2; m <= Q && int(cand.size()) <= wanted_moving; ++m) {
            std::vector<int> cl = tree.cut(Q, m);
            std::vector<double> cw(m, 0.0);
            for (int q = 0; q < Q; ++q) cw[cl[q]] += pw[q];
            std::vector<int> big_id(m, -1);
            int big = 0;
            for (int c = 0; c < m; ++c)
                if (cw[c] >= floor_size) big_id[c] = big++;
            reachable = std::max(reachable, big);
            if (big != int(cand.size())) continue;
            // Small clusters join the big one nearest by average linkage.
            std::vector<int> group_of_cluster(big_id);
            if (big == 0) std::fill(group_of_cluster.begin(), group_of_cluster.end(), 0);
            if (big > 0 && big < m) {
                std::vector<double> link(size_t(m) * m, 0.0);
                for (int a = 0; a < Q; ++a)
                    for (int b = 0; b < Q; ++b)
                        link[size_t(cl[a]) * m + cl[b]] += pw[a] * pw[b] * pd[size_t(a) * Q + b];
                for (int c = 0; c < m; ++c) {
                    if (big_id[c] >= 0) continue;
                    int best = -1;
                    double best_v = std::numeric_limits<double>::infinity();
                    for (int b = 0; b < m; ++b)
                        if (big_id[b] >= 0 && link[size_t(c) * m + b] / cw[b] < best_v)
                            best_v = link[size_t(c) * m + b] / cw[b], best = b;
                    group_of_cluster[c] = big_id[best];
                }
            }
            Candidate k;
            k.k = std::max(1, big);
            k.group_of_point.resize(Q);
            for (int q = 0; q < Q; ++q) k.group_of_point[q] = group_of_cluster[cl[q]];
            k.split_distance = m >= 2 ? tree.height[size_t(Q - m)] : 0.0;
            cand.push_back(std::move(k));
        }
        K = int(cand.size()) - 1;  // candidates 1..K
    }

    // Centroid distances of a candidate's groups, ÷ D (rule alpha).
    double closest_ratio(const Candidate& c) const {
        if (c.k < 2 || !(D2 > 0)) return 0.0;
        std::vector<double> cen(size_t(c.k) * W, 0.0), cw(c.k, 0.0);
        for (int q = 0; q < Q; ++q) {
            cw[c.group_of_point[q]] += pw[q];
            for (int t = 0; t < W; ++t) cen[size_t(c.group_of_point[q]) * W + t] += pw[q] * pc[size_t(q) * W + t];
        }
        for (int g = 0; g < c.k; ++g)
            for (int t = 0; t < W; ++t) cen[size_t(g) * W + t] /= cw[g];
        double best = std::numeric_limits<double>::infinity();
        for (int a = 0; a < c.k; ++a)
            for (int b = a + 1; b < c.k; ++b) best = std::min(best, dist2(&cen[size_t(a) * W], &cen[size_t(b) * W], W));
        return std::sqrt(best / D2);
    }

    std::vector<int> sizes_of(const Candidate& c) const {
        std::vector<int> sz(c.k + extra, 0);
        for (int i = 0; i < SM; ++i) sz[c.group_of_point[point_of[i]]] += size[moving[i]];
        if (extra) sz[c.k] = still_size;
        return sz;
    }

    // ---- evidence per S; returns the S of rule alpha (moving groups)
    int evidence() {
        moving_point_of_segment.assign(S, -1);
        for (int i = 0; i < SM; ++i) moving_point_of_segment[moving[i]] = point_of[i];
        out.evidence.clear();
        for (int k = 1; k <= K; ++k) {
            GroupEvidence ev;
            ev.groups = k + extra;
            ev.sizes = sizes_of(cand[k]);
            ev.split_distance = float(cand[k].split_distance);
            ev.closest = float(closest_ratio(cand[k]));
            out.evidence.push_back(ev);
        }
        int alpha_k = 1;
        for (int k = K; k >= 2 && std::sqrt(D2) >= options.min_split_distance; --k)
            if (out.evidence[k - 1].closest > options.alpha) {
                alpha_k = k;
                break;
            }
        return alpha_k;
    }

    // ---- rule transitions: price each new group with a graph on a vertex probe
    void make_probe() {
        const int stride = std::max(1, (N + PROBE_VERTICES - 1) / PROBE_VERTICES);
        for (int v = 0; v < N; v += stride) probe_vertex.push_back(v);
        probe.source_name = anim.source_name;
        probe.num_vertices = int(probe_vertex.size());
        probe.num_frames = x.num_frames;
        probe.fps = anim.fps;
        probe.positions.resize(size_t(probe.num_frames) * probe.num_vertices * 3);
        for (int f = 0; f < probe.num_frames; ++f)
            for (size_t i = 0; i < probe_vertex.size(); ++i)
                for (int a = 0; a < 3; ++a)
                    probe.positions[(size_t(f) * probe.num_vertices + i) * 3 + a] = x.frame(f)[3 * probe_vertex[i] + a];
        gopt = options.graph;
        gopt.min_coverage = 0;            // a fixed cost bound: no adaptive doubling
        gopt.remove_root_motion = false;  // x is in place already
        if (gopt.loop == LoopMode::detect) gopt.loop = detect_loop(probe) ? LoopMode::loop : LoopMode::clamp;
    }

    /// The transitions of group g of candidate c, on the probe (memoised by members).
    const std::vector<std::pair<int, int>>& transitions_of(const Candidate& c, int g) {
        std::vector<int> key;
        for (int q = 0; q < Q; ++q)
            if (c.group_of_point[q] == g) key.push_back(q);
        auto it = priced.find(key);
        if (it != priced.end()) return it->second;
        std::vector<char> in(Q, 0);
        for (int q : key) in[q] = 1;
        std::vector<int32_t> verts;
        for (size_t i = 0; i < probe_vertex.size(); ++i) {
            int p = moving_point_of_segment[seg[probe_vertex[i]]];
            if (p >= 0 && in[p]) verts.push_back(int32_t(i));
        }
        std::vector<std::pair<int, int>> t;
        if (!verts.empty()) {
            MotionGraph mg = build_motion_graph(probe, verts, gopt);
            for (const auto& tr : mg.transitions) t.push_back({tr.from, tr.to});
        }
        return priced.emplace(std::move(key), std::move(t)).first->second;
    }

    bool same_members(const Candidate& a, int ga, const Candidate& b, int gb) const {
        for (int q = 0; q < Q; ++q)
            if ((a.group_of_point[q] == ga) != (b.group_of_point[q] == gb)) return false;
        return true;
    }

    /// Prices the split from S = k - 1 to k into out.evidence[k - 1]; true when it pays.
    bool price_split(int k) {
        const Candidate& c = cand[k];
        const Candidate& p = cand[k - 1];
        GroupEvidence& ev = out.evidence[k - 1];
        // A split of near-identical motions cannot pay: not worth its graphs.
        if (ev.split_distance < options.min_split_distance) return false;
        int total = 0, fresh = 0;
        std::set<int> parents;
        for (int g = 0; g < c.k; ++g) {
            const auto& tg = transitions_of(c, g);
            total += int(tg.size());
            bool old = false;
            for (int h = 0; h < p.k && !old; ++h) old = same_members(c, g, p, h);
            if (old) continue;
            // The parent: the group of S-1 holding most of this one's vertices.
            std::vector<double> overlap(p.k, 0.0);
            for (int q = 0; q < Q; ++q)
                if (c.group_of_point[q] == g) overlap[p.group_of_point[q]] += pw[q];
            int parent = int(std::max_element(overlap.begin(), overlap.end()) - overlap.begin());
            parents.insert(parent);
            const auto& tp = transitions_of(p, parent);
            std::set<std::pair<int, int>> known(tp.begin(), tp.end());
            for (const auto& [a, b] : tg) {
                bool seen = false;
                for (int da = -1; da <= 1 && !seen; ++da)
                    for (int db = -1; db <= 1 && !seen; ++db) seen = known.count({a + da, b + db}) > 0;
                fresh += !seen;
            }
        }
        int parent_total = 0;
        for (int h : parents) parent_total += int(transitions_of(p, h).size());
        ev.transitions = total;
        ev.new_transitions = fresh;
        ev.parent_transitions = parent_total;
        ev.pays = fresh >= std::max(double(MIN_NEW_TRANSITIONS), MIN_NEW_FRACTION * parent_total) &&
                  ev.split_distance >= options.min_split_distance;
        return ev.pays;
    }

    /// The S of rule transitions (moving groups).
    int price_transitions() {
        make_probe();
        int transitions_k = 1;
        out.evidence[0].transitions = int(transitions_of(cand[1], 0).size());
        for (int k = 2; k <= K; ++k)
            if (price_split(k)) transitions_k = k;
        out.evidence[0].pays = true;
        return transitions_k;
    }

    // ---- the chosen candidate's groups, numbered by first vertex so labels are canonical
    void label(int chosen) {
        const Candidate& c = cand[chosen];
        std::vector<int32_t> raw(S, c.k);  // static segments: label k
        for (int i = 0; i < SM; ++i) raw[moving[i]] = c.group_of_point[point_of[i]];
        std::vector<int32_t> remap(c.k + 1, -1);
        int n = 0;
        for (int v = 0; v < N; ++v)
            if (remap[raw[seg[v]]] < 0) remap[raw[seg[v]]] = n++;
        out.group_of_segment.resize(S);
        for (int s = 0; s < S; ++s) out.group_of_segment[s] = remap[raw[s]];
        out.num_groups = n;
    }
};

}  // namespace

void group_by_motion(const MeshAnimation& anim, const MotionFrames& x, const SegmentOptions& options,
                     Segmentation& out) {
    Grouping gr(anim, x, options, out);
    const int N = gr.N, S = gr.S;
    out.rule = options.rule;
    out.groups_given = options.groups > 0;
    const int floor_size = std::min(
        N, std::max(int(std::ceil(double(options.min_group_fraction) * N)), std::max(1, options.min_group_vertices)));
    out.min_group_size = floor_size;
    gr.floor_size = floor_size;
    if (options.groups > 0 && options.groups * int64_t(floor_size) > N)
        fail(Exit::data, FileLoc{anim.source_name}, "cannot make ", options.groups, " groups of at least ", floor_size,
             " vertices each (the floor: ", options.min_group_fraction * 100, " % of the vertices, at least ",
             options.min_group_vertices, ") from ", N, " vertices");
    if (S <= 1 || N == 0) {
        if (options.groups > 1)
            fail(Exit::data, FileLoc{anim.source_name}, "cannot make ", options.groups,
                 " groups: the mesh has one over-segment only, so it forms 1 group");
        gr.one_group();
        out.transitions_groups = out.alpha_groups = 1;
        return;
    }
    if (!gr.features()) {
        gr.one_group();
        out.transitions_groups = out.alpha_groups = 1;
        return;
    }
    gr.pool_points();
    gr.max_difference();
    gr.candidates();
    const int K = gr.K, extra = gr.extra;
    if (options.groups > 0 && options.groups - extra > K) {
        const int most = std::max(gr.reachable, K) + extra;
        fail(Exit::data, FileLoc{anim.source_name}, "cannot make ", options.groups, " groups of at least ", floor_size,
             " vertices (the floor: ", options.min_group_fraction * 100, " % of the vertices, at least ",
             options.min_group_vertices, "): this clip's ", S, " over-segments give at most ", most, " such groups");
    }
    const int alpha_k = gr.evidence();
    out.alpha_groups = alpha_k + extra;
    const bool price = options.groups <= 0 && options.rule == GroupRule::transitions && K >= 2 && x.num_frames >= 4;
    const int transitions_k = price ? gr.price_transitions() : 1;
    out.transitions_groups = price ? transitions_k + extra : 0;

    int chosen = options.groups > 0                       ? options.groups - extra
                 : options.rule == GroupRule::transitions ? (price ? transitions_k : alpha_k)
                                                          : alpha_k;
    chosen = std::clamp(chosen, 1, K);
    gr.label(chosen);
    if (log_level() >= LogLevel::debug)
        for (const auto& ev : out.evidence)
            log_debug(str_cat("segment: S=", ev.groups, " transitions ", ev.transitions, " new ", ev.new_transitions,
                              " of parent ", ev.parent_transitions, " split ", ev.split_distance, " closest ",
                              ev.closest, " D", ev.pays ? " pays" : ""));
}

}  // namespace synth::seg

namespace synth {

double adjusted_rand_index(const std::vector<int32_t>& a, const std::vector<int32_t>& b) {
    if (a.size() != b.size() || a.empty()) return 0.0;
    std::map<std::pair<int32_t, int32_t>, int64_t> table;
    std::map<int32_t, int64_t> ra, rb;
    for (size_t i = 0; i < a.size(); ++i) ++table[{a[i], b[i]}], ++ra[a[i]], ++rb[b[i]];
    auto c2 = [](int64_t n) { return double(n) * double(n - 1) / 2.0; };
    double index = 0, sa = 0, sb = 0;
    for (const auto& [k, n] : table) index += c2(n);
    for (const auto& [k, n] : ra) sa += c2(n);
    for (const auto& [k, n] : rb) sb += c2(n);
    const double total = c2(int64_t(a.size()));
    const double expected = sa * sb / total;
    const double maximum = 0.5 * (sa + sb);
    if (maximum == expected) return 1.0;  // both labelings trivial in the same way
    return (index - expected) / (maximum - expected);
}

constexpr std::array GROUP_RULE_NAMES = {"transitions", "alpha"};
static_assert(GROUP_RULE_NAMES.size() == enum_count(GroupRule::alpha));

const char* to_string(GroupRule r) { return enum_entry(GROUP_RULE_NAMES, r); }

}  // namespace synth
