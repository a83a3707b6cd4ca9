// Motion-driven over-segmentation where geometry gives no boundaries: an
// over-segment of at least twice motion_split_fraction × N vertices is cut
// into pieces of about that size by region growing on the mesh graph. Seeds are spread in trajectory space
// (farthest-point order); every vertex then joins the seed nearest along mesh
// edges inside its segment, an edge costing the distance between the
// displacement trajectories of its two ends (plus a small constant, so that
// where the motion is uniform the cells stay compact). Cells are connected by
// construction (each vertex is reached through its own cell).
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "segment/segment_internal.h"

namespace synth::seg {
namespace {

constexpr int FEATURE_FRAMES = 32;
// Below this fraction of the liveliest vertex's motion, features shrink with the motion.
constexpr double SOFT_FLOOR = 0.05;
// Softly normalised trajectories this far apart (0..2) are different motions.
constexpr double HETEROGENEOUS = 0.5;

/// Softly normalised displacement trajectories of the vertices to split (rows
/// in vertex order), and their distance.
struct Trajectories {
    int W = 0;
    std::vector<int32_t> row;          ///< per vertex: its row, or -1
    std::vector<int32_t> members_all;  ///< the vertices with a row
    std::vector<float> feat;

    double dist(int a, int b) const {
        const float* p = &feat[size_t(row[a]) * W];
        const float* q = &feat[size_t(row[b]) * W];
        double acc = 0;
        for (int i = 0; i < W; ++i) acc += double(p[i] - q[i]) * (p[i] - q[i]);
        return std::sqrt(acc);
    }
};

// Displacement trajectories of the vertices to split.
Trajectories trajectories(const MotionFrames& x, const std::vector<int32_t>& seg, const std::vector<int>& pieces) {
    const int N = x.num_vertices;
    Trajectories t;
    std::vector<int> frames = select_frames(x.num_frames, FEATURE_FRAMES);
    const int M = int(frames.size()), W = 3 * M;
    t.W = W;
    std::vector<int32_t>& row = t.row;
    std::vector<int32_t>& members_all = t.members_all;
    row.assign(N, -1);
    for (int v = 0; v < N; ++v)
        if (pieces[seg[v]] > 1) row[v] = int32_t(members_all.size()), members_all.push_back(v);
    std::vector<float>& feat = t.feat;
    feat.resize(members_all.size() * size_t(W));
    std::vector<double> norm(members_all.size());
    double top = 0;
    for (size_t r = 0; r < members_all.size(); ++r) {
        const int v = members_all[r];
        float* f = &feat[r * W];
        double mean[3] = {0, 0, 0};
        for (int m = 0; m < M; ++m)
            for (int a = 0; a < 3; ++a) mean[a] += f[3 * m + a] = x.frame(frames[m])[3 * v + a];
        double n2 = 0;
        for (int m = 0; m < M; ++m)
            for (int a = 0; a < 3; ++a) {
                f[3 * m + a] -= float(mean[a] / M);
                n2 += double(f[3 * m + a]) * f[3 * m + a];
            }
        norm[r] = std::sqrt(n2);
        top = std::max(top, norm[r]);
    }
    // Softly normalised: the pattern of the motion, not its size (the hinge
    // end of a flap moves little but in step with its tip), except where the
    // vertex barely moves, which keeps near-still vertices near zero.
    const double soft = std::max(SOFT_FLOOR * top, 1e-30);
    for (size_t r = 0; r < members_all.size(); ++r) {
        const double scale = 1.0 / std::max(norm[r], soft);
        for (int i = 0; i < W; ++i) feat[r * W + i] = float(feat[r * W + i] * scale);
    }
    return t;
}

// Farthest-point seeds in trajectory space, from the liveliest vertex; at most
// `want`, each further than must_differ from the seeds before it.
std::vector<int32_t> farthest_seeds(const Trajectories& t, const std::vector<int32_t>& mem, int want,
                                    double must_differ) {
    std::vector<int32_t> seeds;
    std::vector<double> nearest(mem.size(), 0.0);
    size_t first = 0;
    double best = -1;
    for (size_t i = 0; i < mem.size(); ++i) {
        const float* p = &t.feat[size_t(t.row[mem[i]]) * t.W];
        double n2 = 0;
        for (int k = 0; k < t.W; ++k) n2 += double(p[k]) * p[k];
        if (n2 > best) best = n2, first = i;
    }
    seeds.push_back(mem[first]);
    for (size_t i = 0; i < mem.size(); ++i) nearest[i] = t.dist(mem[i], mem[first]);
    while (int(seeds.size()) < want) {
        size_t far = 0;
        for (size_t i = 1; i < mem.size(); ++i)
            if (nearest[i] > nearest[far]) far = i;
        if (!(nearest[far] > must_differ)) break;  // the rest moves like a seed
        seeds.push_back(mem[far]);
        for (size_t i = 0; i < mem.size(); ++i) nearest[i] = std::min(nearest[i], t.dist(mem[i], mem[far]));
    }
    return seeds;
}

// Multi-source Dijkstra over the segment's edges (CSR begin/nbr); ties broken
// by vertex id so the cells are deterministic. Fills cell (and dist) of mem.
void grow_cells(const Trajectories& t, const std::vector<int32_t>& begin, const std::vector<int32_t>& nbr,
                const std::vector<int32_t>& mem, const std::vector<int32_t>& seeds, double floor_cost,
                std::vector<double>& dist, std::vector<int32_t>& cell) {
    using Item = std::pair<double, int32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    for (int v : mem) dist[v] = std::numeric_limits<double>::infinity(), cell[v] = -1;
    for (size_t c = 0; c < seeds.size(); ++c) {
        dist[seeds[c]] = 0;
        cell[seeds[c]] = int32_t(c);
        heap.push({0.0, seeds[c]});
    }
    while (!heap.empty()) {
        auto [d, v] = heap.top();
        heap.pop();
        if (d > dist[v]) continue;
        for (int32_t i = begin[v]; i < begin[v + 1]; ++i) {
            int32_t w = nbr[i];
            double nd = d + t.dist(v, w) + floor_cost;
            if (nd < dist[w] || (nd == dist[w] && cell[v] < cell[w])) {
                dist[w] = nd;
                cell[w] = cell[v];
                heap.push({nd, w});
            }
        }
    }
}

}  // namespace

std::vector<int32_t> split_by_motion(const Topology& topo, const MotionFrames& x, const std::vector<int32_t>& seg,
                                     int& num_segments, const SegmentOptions& options) {
    const int N = x.num_vertices;
    if (N == 0 || x.num_frames < 2 || !(options.motion_split_fraction > 0)) return seg;
    // Pieces of about `target` vertices; a segment under twice that stays
    // whole unless its vertices move in different ways (then it is cut in two
    // or more all the same: a cut that geometry placed across a motion boundary).
    const int target = std::max({int(std::ceil(options.motion_split_fraction * N)), 2 * options.min_group_vertices, 8});
    std::vector<int> size(num_segments, 0);
    for (int32_t s : seg) ++size[s];
    std::vector<int> pieces(num_segments, 1);
    for (int s = 0; s < num_segments; ++s)
        if (size[s] >= 2 * std::max(8, options.min_group_vertices)) pieces[s] = std::max(2, size[s] / target);
    // Vertex adjacency (CSR) inside segments.
    std::vector<int32_t> begin(N + 1, 0), nbr;
    for (const auto& e : topo.edges)
        if (seg[e[0]] == seg[e[1]] && pieces[seg[e[0]]] > 1) ++begin[e[0] + 1], ++begin[e[1] + 1];
    for (int v = 0; v < N; ++v) begin[v + 1] += begin[v];
    nbr.resize(begin[N]);
    std::vector<int32_t> fill(begin.begin(), begin.end() - 1);
    for (const auto& e : topo.edges)
        if (seg[e[0]] == seg[e[1]] && pieces[seg[e[0]]] > 1) nbr[fill[e[0]]++] = e[1], nbr[fill[e[1]]++] = e[0];
    const Trajectories traj = trajectories(x, seg, pieces);

    std::vector<int32_t> out = seg;
    int next_label = num_segments;
    std::vector<std::vector<int32_t>> members(num_segments);
    for (int v : traj.members_all) members[seg[v]].push_back(v);
    std::vector<double> dist(N, 0.0);
    std::vector<int32_t> cell(N, -1);
    // Largest segments first while the segment budget lasts.
    int budget = std::max(0, options.max_segments - num_segments);
    std::vector<int> order(num_segments);
    for (int s = 0; s < num_segments; ++s) order[s] = s;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return size[a] > size[b]; });
    for (int s : order) {
        if (pieces[s] <= 1 || budget <= 0) continue;
        const int want = std::min(pieces[s], 1 + budget);
        // A segment under two pieces' size splits only across a clear motion boundary.
        const double must_differ = size[s] >= 2 * target ? 0.0 : HETEROGENEOUS;
        const auto& mem = members[s];
        // Edge cost floor: a twentieth of the mean trajectory difference along edges.
        double mean_edge = 0;
        int64_t edges = 0;
        for (int v : mem)
            for (int32_t i = begin[v]; i < begin[v + 1]; ++i)
                if (nbr[i] > v) mean_edge += traj.dist(v, nbr[i]), ++edges;
        mean_edge = edges > 0 ? mean_edge / edges : 0;
        const double floor_cost = std::max(0.05 * mean_edge, 1e-12);
        const std::vector<int32_t> seeds = farthest_seeds(traj, mem, want, must_differ);
        if (seeds.size() < 2) continue;
        budget -= int(seeds.size()) - 1;
        grow_cells(traj, begin, nbr, mem, seeds, floor_cost, dist, cell);
        // Cell 0 keeps the segment's label; a vertex no seed reached (cannot
        // happen in a connected segment) stays there too.
        std::vector<int32_t> label(seeds.size(), -1);
        label[0] = s;
        for (int v : mem) {
            int c = std::max(0, cell[v]);
            if (label[c] < 0) label[c] = next_label++;
            out[v] = label[c];
        }
    }
    // Renumber by first vertex, as over-segments are.
    std::vector<int32_t> remap(next_label, -1);
    int n = 0;
    for (int v = 0; v < N; ++v) {
        if (remap[out[v]] < 0) remap[out[v]] = n++;
        out[v] = remap[out[v]];
    }
    num_segments = n;
    return out;
}

}  // namespace synth::seg
