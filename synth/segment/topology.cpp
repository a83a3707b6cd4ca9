#include <algorithm>
#include <numeric>

#include "segment/segment_internal.h"

namespace synth::seg {

uint64_t cut_seed(uint64_t seed, uint64_t a, uint64_t b, uint64_t c) {
    uint64_t h = mix64(seed ^ 0x5EED5EED5EED5EEDull);  // base/random.h
    for (uint64_t v : {a, b, c}) h = mix64(h ^ (v * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull));
    return h;
}

Topology build_topology(const MeshAnimation& anim) {
    Topology t;
    t.num_vertices = anim.num_vertices;
    t.num_faces = anim.num_triangles();
    const int T = t.num_faces;

    // Undirected edges with the faces around them: sort (edge key, face) pairs.
    std::vector<std::pair<uint64_t, int32_t>> keyed;
    keyed.reserve(size_t(T) * 3);
    for (int f = 0; f < T; ++f) {
        const auto& tri = anim.triangles[f];
        for (int c = 0; c < 3; ++c) {
            uint32_t a = static_cast<uint32_t>(tri[c]), b = static_cast<uint32_t>(tri[(c + 1) % 3]);
            if (a > b) std::swap(a, b);
            keyed.push_back({(uint64_t(a) << 32) | b, f});
        }
    }
    std::sort(keyed.begin(), keyed.end());

    auto opposite = [&](int32_t f, int32_t a, int32_t b) {
        for (int32_t v : anim.triangles[f])
            if (v != a && v != b) return v;
        return anim.triangles[f][0];
    };
    for (size_t i = 0; i < keyed.size();) {
        size_t j = i;
        while (j < keyed.size() && keyed[j].first == keyed[i].first) ++j;
        int32_t a = static_cast<int32_t>(keyed[i].first >> 32);
        int32_t b = static_cast<int32_t>(keyed[i].first & 0xFFFFFFFFu);
        int32_t e = static_cast<int32_t>(t.edges.size());
        t.edges.push_back({a, b});
        // Every pair of distinct faces around the edge is a dual link (two for a
        // manifold edge; a few more where the mesh is non-manifold).
        for (size_t p = i; p < j; ++p)
            for (size_t q = p + 1; q < j; ++q) {
                if (keyed[p].second == keyed[q].second) continue;
                t.dual_faces.push_back({keyed[p].second, keyed[q].second});
                t.dual_edge.push_back(e);
                t.dual_opp.push_back(opposite(keyed[q].second, a, b));
            }
        i = j;
    }

    // CSR adjacency.
    const int Dn = static_cast<int>(t.dual_faces.size());
    t.adj_begin.assign(T + 1, 0);
    for (const auto& df : t.dual_faces) {
        ++t.adj_begin[df[0] + 1];
        ++t.adj_begin[df[1] + 1];
    }
    for (int f = 0; f < T; ++f) t.adj_begin[f + 1] += t.adj_begin[f];
    t.adj_dual.resize(t.adj_begin[T]);
    std::vector<int32_t> fill(t.adj_begin.begin(), t.adj_begin.end() - 1);
    for (int d = 0; d < Dn; ++d) {
        t.adj_dual[fill[t.dual_faces[d][0]]++] = d;
        t.adj_dual[fill[t.dual_faces[d][1]]++] = d;
    }

    // Dual components by flood fill, numbered by lowest face.
    t.face_component.assign(T, -1);
    std::vector<int32_t> stack;
    for (int f = 0; f < T; ++f) {
        if (t.face_component[f] >= 0) continue;
        int comp = t.num_face_components++;
        t.face_component[f] = comp;
        stack.push_back(f);
        while (!stack.empty()) {
            int32_t g = stack.back();
            stack.pop_back();
            for (int32_t i = t.adj_begin[g]; i < t.adj_begin[g + 1]; ++i) {
                const auto& df = t.dual_faces[t.adj_dual[i]];
                int32_t h = df[0] == g ? df[1] : df[0];
                if (t.face_component[h] < 0) {
                    t.face_component[h] = comp;
                    stack.push_back(h);
                }
            }
        }
    }
    return t;
}

void dual_graph(const Topology& topo, const float* weight, const float* w0, const float* w1, Graph& g) {
    const int T = topo.num_faces;
    g.n = T;
    g.weight.assign(weight, weight + T);
    g.begin.assign(topo.adj_begin.begin(), topo.adj_begin.end());
    g.links.resize(topo.adj_dual.size());
    for (int f = 0; f < T; ++f)
        for (int32_t i = topo.adj_begin[f]; i < topo.adj_begin[f + 1]; ++i) {
            int32_t d = topo.adj_dual[i];
            const auto& df = topo.dual_faces[d];
            g.links[i] = {df[0] == f ? df[1] : df[0], w0[d], w1 ? w1[d] : 0.0f};
        }
}

std::vector<int> select_frames(int num_frames, int max_frames) {
    std::vector<int> frames;
    if (max_frames <= 0 || num_frames <= max_frames) {
        frames.resize(num_frames);
        std::iota(frames.begin(), frames.end(), 0);
        return frames;
    }
    // Evenly spread, first and last included.
    for (int i = 0; i < max_frames; ++i)
        frames.push_back(
            max_frames == 1 ? 0 : int((int64_t(i) * (num_frames - 1) + (max_frames - 1) / 2) / (max_frames - 1)));
    return frames;
}

}  // namespace synth::seg
