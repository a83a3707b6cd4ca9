// Internals of segment/: mesh topology, the agglomerative-clustering engine
// shared by the randomized cuts and the final over-segmentation, grouping.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "base/random.h"
#include "segment/segmentation.h"

namespace synth::seg {

/// The project generator (base/random.h).
using Rng = SplitMix64;

/// Seed of an independent stream for a tuple of integers.
uint64_t cut_seed(uint64_t seed, uint64_t a, uint64_t b = 0, uint64_t c = 0);

/// Frame-independent connectivity.
struct Topology {
    int num_vertices = 0, num_faces = 0;
    /// Undirected mesh edges (a < b), sorted.
    std::vector<std::array<int32_t, 2>> edges;
    /// Dual links: two triangles sharing mesh edge `dual_edge[d]`; `dual_opp[d]`
    /// = the vertex of faces[1] opposite the shared edge (for the concavity sign).
    std::vector<std::array<int32_t, 2>> dual_faces;
    std::vector<int32_t> dual_edge;
    std::vector<int32_t> dual_opp;
    /// Face adjacency in CSR form: links of face f are adj_dual[adj_begin[f] .. adj_begin[f+1]).
    std::vector<int32_t> adj_begin, adj_dual;
    /// Components of the dual graph (triangles linked through shared edges).
    std::vector<int32_t> face_component;
    int num_face_components = 0;
};
Topology build_topology(const MeshAnimation& anim);

/// A link between two clusters carrying two summed values (w0, w1).
struct Link {
    int32_t other;
    float w0, w1;
};

/// Weighted graph in CSR form; every undirected link appears in both lists.
struct Graph {
    int n = 0;
    std::vector<double> weight;
    std::vector<int32_t> begin;  ///< n + 1 offsets into links
    std::vector<Link> links;
};

/// The dual graph of `topo` with per-dual-link values w0 (and w1, or 0) and
/// per-face weights.
void dual_graph(const Topology& topo, const float* weight, const float* w0, const float* w1, Graph& g);

/// Greedy agglomerative clustering with a lazy max-heap of candidate pairs.
/// Each cluster holds a weight (area) and a list of links to neighbours. A
/// candidate's key is computed once when pushed; it goes stale when either side
/// merges (version stamps).
class Agglomerator {
public:
    using Link = seg::Link;

    /// One cluster per node of `g`.
    template <typename Key>
    void init(const Graph& g, Key&& key);

    /// Merge the best valid pair; false when none is left.
    template <typename Key>
    bool merge_next(Key&& key);
    /// Key of the best valid pair (false when none).
    bool peek(float& key);

    int count() const { return m_count; }
    int32_t find(int32_t x) {
        while (m_parent[x] != x) {
            m_parent[x] = m_parent[m_parent[x]];
            x = m_parent[x];
        }
        return x;
    }
    double weight(int32_t c) const { return m_weight[c]; }

private:
    struct Cand {
        float key;
        int32_t a, b;
        uint32_t va, vb;
        bool operator<(const Cand& o) const { return key < o.key; }
    };
    bool valid(const Cand& c) const {
        return m_parent[c.a] == c.a && m_parent[c.b] == c.b && m_version[c.a] == c.va && m_version[c.b] == c.vb;
    }
    template <typename Key>
    void push(int32_t a, const Link& l, Key&& key) {
        m_heap.push_back({key(a, l), a, l.other, m_version[a], m_version[l.other]});
        std::push_heap(m_heap.begin(), m_heap.end());
    }

    int m_count = 0;
    std::vector<int32_t> m_parent, m_size, m_off, m_len, m_mark;
    std::vector<uint32_t> m_version, m_stamp;
    std::vector<double> m_weight;
    std::vector<Link> m_pool;
    std::vector<Cand> m_heap;
    uint32_t m_clock = 0;
};

template <typename Key>
void Agglomerator::init(const Graph& g, Key&& key) {
    const int n = g.n;
    m_count = n;
    m_parent.resize(n);
    m_size.assign(n, 1);
    m_off.resize(n);
    m_len.resize(n);
    m_mark.resize(n);
    m_version.assign(n, 0);
    m_stamp.assign(n, 0);
    m_clock = 0;
    m_weight = g.weight;
    m_pool.clear();
    m_pool.reserve(g.links.size() * 4 + 16);
    m_pool.insert(m_pool.end(), g.links.begin(), g.links.end());
    m_heap.clear();
    m_heap.reserve(g.links.size() * 2 + 16);
    for (int f = 0; f < n; ++f) {
        m_parent[f] = f;
        m_off[f] = g.begin[f];
        m_len[f] = g.begin[f + 1] - g.begin[f];
    }
    // One candidate per link (pushed from its lower end).
    for (int f = 0; f < n; ++f)
        for (int32_t i = 0; i < m_len[f]; ++i) {
            Link l = m_pool[m_off[f] + i];
            if (l.other > f) push(f, l, key);
        }
}

template <typename Key>
bool Agglomerator::merge_next(Key&& key) {
    while (!m_heap.empty()) {
        std::pop_heap(m_heap.begin(), m_heap.end());
        Cand c = m_heap.back();
        m_heap.pop_back();
        if (!valid(c)) continue;
        // Union by size keeps find() short; the survivor gets a fresh link list.
        int32_t a = c.a, b = c.b;
        if (m_size[a] < m_size[b]) std::swap(a, b);
        uint32_t stamp = ++m_clock;
        int32_t start = static_cast<int32_t>(m_pool.size());
        for (int32_t side : {a, b}) {
            int32_t off = m_off[side], len = m_len[side];
            for (int32_t i = 0; i < len; ++i) {
                Link l = m_pool[off + i];
                int32_t r = find(l.other);
                if (r == a || r == b) continue;
                if (m_stamp[r] == stamp) {
                    Link& acc = m_pool[m_mark[r]];
                    acc.w0 += l.w0;
                    acc.w1 += l.w1;
                } else {
                    m_stamp[r] = stamp;
                    m_mark[r] = static_cast<int32_t>(m_pool.size());
                    m_pool.push_back({r, l.w0, l.w1});
                }
            }
        }
        m_parent[b] = a;
        m_size[a] += m_size[b];
        m_weight[a] += m_weight[b];
        ++m_version[a];
        m_off[a] = start;
        m_len[a] = static_cast<int32_t>(m_pool.size()) - start;
        --m_count;
        for (int32_t i = 0; i < m_len[a]; ++i) push(a, m_pool[start + i], key);
        return true;
    }
    return false;
}

inline bool Agglomerator::peek(float& key) {
    while (!m_heap.empty()) {
        if (valid(m_heap.front())) {
            key = m_heap.front().key;
            return true;
        }
        std::pop_heap(m_heap.begin(), m_heap.end());
        m_heap.pop_back();
    }
    return false;
}

/// Which frames feed the partition function: all, or `max_frames` evenly spread.
std::vector<int> select_frames(int num_frames, int max_frames);

/// Partition function per mesh edge (topo.edges order), and the sample count.
std::vector<float> partition_function(const MeshAnimation& anim, const Topology& topo, const SegmentOptions& options,
                                      const std::vector<int>& frames, int& num_samples);

/// Over-segments per face from the partition function; returns the face labels (0..).
std::vector<int32_t> segment_faces(const MeshAnimation& anim, const Topology& topo,
                                   const std::vector<float>& edge_partition, const SegmentOptions& options);

/// The positions motion features read: the animation's own, or in place
/// (root motion out) for a travelling body. F by N by 3.
struct MotionFrames {
    const float* data = nullptr;
    int num_vertices = 0, num_frames = 0;
    const float* frame(int f) const { return data + size_t(f) * num_vertices * 3; }
};

/// Split over-segments larger than options.motion_split_fraction × N by motion
/// (motion_split.cpp); returns the new vertex labels, renumbered by first vertex.
std::vector<int32_t> split_by_motion(const Topology& topo, const MotionFrames& x, const std::vector<int32_t>& seg,
                                     int& num_segments, const SegmentOptions& options);

/// Pass 2 (grouping.cpp): fills out.group_of_segment, num_groups, the S of
/// each rule, the evidence and D from out.segment_of_vertex.
void group_by_motion(const MeshAnimation& anim, const MotionFrames& x, const SegmentOptions& options,
                     Segmentation& out);

}  // namespace synth::seg
