// Randomized cuts (Golovinskiy & Funkhouser 2008) on every selected frame, by
// randomized hierarchical clustering of the dual graph; then over-segments.
#include <cmath>
#include <mutex>

#include "base/parallel.h"
#include "base/vec3d.h"
#include "segment/segment_internal.h"

namespace synth::seg {
namespace {

constexpr double PI = 3.14159265358979323846;
// Spread of the random factor on each merge cost: 1 ± JITTER. Wide enough that
// runs on the same pose disagree on arbitrary cuts, narrow enough that clear
// concave creases still win.
constexpr double JITTER = 0.4;
// A sample never cuts into segments of fewer than about this many triangles on average.
constexpr int MIN_FACES_PER_SAMPLE_SEGMENT = 8;

inline Vec3d load(const float* p, int32_t v) { return {p[3 * v], p[3 * v + 1], p[3 * v + 2]}; }

/// Face areas and dual-link capacities (length × concave weight) of one frame.
void frame_capacities(const MeshAnimation& anim, const Topology& topo, int frame, float exponent,
                      std::vector<Vec3d>& normal, std::vector<float>& area, std::vector<float>& capacity) {
    const float* P = anim.frame(frame);
    const int T = topo.num_faces;
    normal.resize(T);
    double area_sum = 0.0;
    area.resize(T);
    for (int f = 0; f < T; ++f) {
        const auto& tri = anim.triangles[f];
        Vec3d a = load(P, tri[0]);
        Vec3d n = cross(sub(load(P, tri[1]), a), sub(load(P, tri[2]), a));
        double len = norm(n);
        area[f] = float(0.5 * len);
        area_sum += 0.5 * len;
        normal[f] = len > 0 ? Vec3d{n[0] / len, n[1] / len, n[2] / len} : Vec3d{0, 0, 0};
    }
    // Degenerate triangles still need a positive area for the normalised cost.
    float floor_area = float(std::max(1e-30, 1e-6 * area_sum / std::max(1, T)));
    for (auto& a : area) a = std::max(a, floor_area);

    const int Dn = static_cast<int>(topo.dual_faces.size());
    capacity.resize(Dn);
    for (int d = 0; d < Dn; ++d) {
        const auto& e = topo.edges[topo.dual_edge[d]];
        Vec3d a = load(P, e[0]);
        double len = norm(sub(load(P, e[1]), a));
        Vec3d n0 = normal[topo.dual_faces[d][0]], n1 = normal[topo.dual_faces[d][1]];
        double w = 1.0;
        if (dot(n0, n0) > 0 && dot(n1, n1) > 0) {
            double bend = std::atan2(norm(cross(n0, n1)), dot(n0, n1));  // 0 flat .. π folded
            // Concave when the other face rises above this face's plane.
            bool concave = dot(n0, sub(load(P, topo.dual_opp[d]), a)) > 0;
            if (concave) w = std::pow(std::max(0.0, 1.0 - bend / PI), double(exponent));
        }
        // A tiny floor keeps zero-cost links ordered by length.
        capacity[d] = float(len * std::max(w, 1e-9));
    }
}

/// One pass of randomized heavy-link matching (the bottom levels of the
/// hierarchy, done in bulk as multilevel partitioners do): nodes in random order
/// pair with the unmatched neighbour of largest jittered area-normalised cut
/// cost, at most `max_pairs` pairs. Contracts `g` into `out` and maps `node_of`
/// (face -> node) along.
struct Coarsener {
    std::vector<int32_t> order, match, id, mark, first, second;
    std::vector<uint32_t> stamp;
    uint32_t clock = 0;

    void run(const Graph& g, Graph& out, std::vector<int32_t>& node_of, int max_pairs, Rng& rng) {
        const int n = g.n;
        order.resize(n);
        for (int i = 0; i < n; ++i) order[i] = i;
        for (int i = n - 1; i > 0; --i) std::swap(order[i], order[int(rng.next() % uint64_t(i + 1))]);
        match.assign(n, -1);
        int pairs = 0;
        for (int32_t i : order) {
            if (match[i] >= 0) continue;
            if (pairs >= max_pairs) {
                match[i] = i;
                continue;
            }
            int32_t best = -1;
            double best_key = -1;
            for (int32_t li = g.begin[i]; li < g.begin[i + 1]; ++li) {
                const Link& l = g.links[li];
                if (match[l.other] >= 0 || l.other == i) continue;
                double key =
                    l.w0 * (1.0 / g.weight[i] + 1.0 / g.weight[l.other]) * (1.0 + JITTER * (2.0 * rng.uniform() - 1.0));
                if (key > best_key) best_key = key, best = l.other;
            }
            match[i] = best >= 0 ? best : i;
            if (best >= 0) match[best] = i, ++pairs;
        }
        id.assign(n, -1);
        out.n = 0;
        out.weight.clear();
        out.begin.assign(1, 0);
        out.links.clear();
        mark.resize(n);
        stamp.resize(n, 0);
        for (int i = 0; i < n; ++i)
            if (id[i] < 0) {
                id[i] = out.n;
                id[match[i]] = out.n;
                ++out.n;
            }
        // Gather each new node's links (both members), summing duplicates.
        first.assign(out.n, -1);
        second.assign(out.n, -1);
        for (int i = 0; i < n; ++i) (first[id[i]] < 0 ? first[id[i]] : second[id[i]]) = i;
        out.weight.resize(out.n);
        for (int c = 0; c < out.n; ++c) {
            uint32_t st = ++clock;
            double wsum = 0;
            for (int32_t m : {first[c], second[c]}) {
                if (m < 0) continue;
                wsum += g.weight[m];
                for (int32_t li = g.begin[m]; li < g.begin[m + 1]; ++li) {
                    const Link& l = g.links[li];
                    int32_t o = id[l.other];
                    if (o == c) continue;
                    if (stamp[o] == st) {
                        Link& acc = out.links[mark[o]];
                        acc.w0 += l.w0;
                        acc.w1 += l.w1;
                    } else {
                        stamp[o] = st;
                        mark[o] = static_cast<int32_t>(out.links.size());
                        out.links.push_back({o, l.w0, l.w1});
                    }
                }
            }
            out.weight[c] = wsum;
            out.begin.push_back(static_cast<int32_t>(out.links.size()));
        }
        for (auto& v : node_of) v = id[v];
    }
};

}  // namespace

std::vector<float> partition_function(const MeshAnimation& anim, const Topology& topo, const SegmentOptions& options,
                                      const std::vector<int>& frames, int& num_samples) {
    const int E = static_cast<int>(topo.edges.size());
    const int T = topo.num_faces;
    const int M = static_cast<int>(frames.size());
    std::vector<int64_t> counts(E, 0);
    num_samples = 0;
    const int K = std::min(options.max_sample_segments, T / MIN_FACES_PER_SAMPLE_SEGMENT);
    if (T < 2 || M == 0 || K < 1 || topo.dual_faces.empty()) return std::vector<float>(E, 0.0f);

    const int runs = options.samples_per_frame > 0 ? options.samples_per_frame : std::max(1, (64 + M - 1) / M);
    const int L = std::max(1, options.levels_per_sample);
    const int C = topo.num_face_components;
    std::mutex mutex;

    parallel_for(0, M, 1, [&](int64_t begin, int64_t end) {
        std::vector<int64_t> local(E, 0);
        std::vector<float> area, capacity;
        std::vector<Vec3d> normal;
        std::vector<int32_t> root(T);
        std::vector<uint32_t> seen(E, 0);
        uint32_t token = 0;
        Agglomerator agg;
        Coarsener coarsener;
        Graph faces, coarse[2];
        std::vector<int32_t> node_of(T);
        std::vector<int> levels(L);
        for (int64_t m = begin; m < end; ++m) {
            const int frame = frames[m];
            frame_capacities(anim, topo, frame, options.concave_exponent, normal, area, capacity);
            dual_graph(topo, area.data(), capacity.data(), nullptr, faces);
            for (int run = 0; run < runs; ++run) {
                Rng rng(cut_seed(options.seed, uint64_t(frame), uint64_t(run)));
                for (auto& k : levels) k = C + rng.range(1, K);
                std::sort(levels.begin(), levels.end(), std::greater<int>());
                // Bulk matching passes down to a few times the largest level, then the heap.
                for (int f = 0; f < T; ++f) node_of[f] = f;
                const Graph* g = &faces;
                const int target = levels[0] + std::max(8 * K, (T - C) / 16);
                for (int pass = 0; g->n > target; ++pass) {
                    Graph& next = coarse[pass & 1];
                    coarsener.run(*g, next, node_of, g->n - target, rng);
                    bool stalled = next.n > g->n - g->n / 20;
                    g = &next;
                    if (stalled) break;
                }
                auto key = [&](int32_t a, const Agglomerator::Link& l) {
                    double j = 1.0 + JITTER * (2.0 * rng.uniform() - 1.0);
                    return float(l.w0 * (1.0 / agg.weight(a) + 1.0 / agg.weight(l.other)) * j);
                };
                agg.init(*g, key);
                // Read the run at each level on the way down (counts only fall).
                auto snapshot = [&] {
                    ++token;
                    for (int f = 0; f < T; ++f) root[f] = agg.find(node_of[f]);
                    for (size_t d = 0; d < topo.dual_faces.size(); ++d) {
                        if (root[topo.dual_faces[d][0]] == root[topo.dual_faces[d][1]]) continue;
                        int32_t e = topo.dual_edge[d];
                        if (seen[e] != token) {
                            seen[e] = token;
                            ++local[e];
                        }
                    }
                };
                int li = 0;
                while (li < L) {
                    if (agg.count() <= levels[li]) {
                        snapshot();
                        ++li;
                        continue;
                    }
                    if (!agg.merge_next(key)) {
                        for (; li < L; ++li) snapshot();
                    }
                }
            }
        }
        // Integer sums: the order of chunks cannot change the result.
        std::lock_guard<std::mutex> lock(mutex);
        for (int e = 0; e < E; ++e) counts[e] += local[e];
    });

    num_samples = M * runs * L;
    std::vector<float> partition(E);
    for (int e = 0; e < E; ++e) partition[e] = float(double(counts[e]) / num_samples);
    return partition;
}

std::vector<int32_t> segment_faces(const MeshAnimation& anim, const Topology& topo,
                                   const std::vector<float>& edge_partition, const SegmentOptions& options) {
    const int T = topo.num_faces;
    const int Dn = static_cast<int>(topo.dual_faces.size());
    // Boundary statistics per dual link: length × P and length (rest frame).
    std::vector<float> lp(Dn), len(Dn), ones(T, 1.0f);
    Graph g;
    const float* P = anim.frame(0);
    for (int d = 0; d < Dn; ++d) {
        const auto& e = topo.edges[topo.dual_edge[d]];
        double l = norm(sub(load(P, e[1]), load(P, e[0])));
        len[d] = float(std::max(l, 1e-20));
        lp[d] = len[d] * edge_partition[topo.dual_edge[d]];
    }
    // Merge across the boundary with the lowest mean partition value first.
    auto key = [](int32_t, const Agglomerator::Link& l) { return -(l.w0 / l.w1); };
    Agglomerator agg;
    dual_graph(topo, ones.data(), lp.data(), len.data(), g);
    agg.init(g, key);
    float best;
    while (agg.peek(best)) {
        if (-best >= options.cut_threshold && agg.count() <= options.max_segments) break;
        agg.merge_next(key);
    }
    std::vector<int32_t> label(T, -1), id_of_root(T, -1);
    int next = 0;
    for (int f = 0; f < T; ++f) {
        int32_t r = agg.find(f);
        if (id_of_root[r] < 0) id_of_root[r] = next++;
        label[f] = id_of_root[r];
    }
    return label;
}

}  // namespace synth::seg
