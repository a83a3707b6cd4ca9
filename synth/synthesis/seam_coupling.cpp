// Seam coupling of the layered method (issue 12): when neighbouring groups
// show different source frames, the edges across their seam stretch. The
// walks of an instance's groups are searched one after another; each later
// group pays, per output frame, for the stretch its frame would cause against
// the frames the groups before it already show there.
#include <algorithm>
#include <array>
#include <cmath>

#include "synthesis/internal.h"

namespace synth::detail {

std::vector<SeamCoupling> seam_couplings(const TemplateMotion& tm, const float* X, int num_groups, int max_edges) {
    std::vector<SeamCoupling> out;
    const MeshAnimation& a = *tm.anim;
    const int N = a.num_vertices, F = a.num_frames;
    if (num_groups < 2 || int(tm.group_of_vertex.size()) != N || !X) return out;
    // Seam edges per pair of groups (g < h), deduplicated.
    std::vector<std::array<int32_t, 2>> edges;
    for (const auto& t : a.triangles)
        for (int k = 0; k < 3; ++k) {
            int u = t[size_t(k)], v = t[size_t((k + 1) % 3)];
            if (tm.group_of_vertex[size_t(u)] != tm.group_of_vertex[size_t(v)]) edges.push_back({std::min(u, v), std::max(u, v)});
        }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (int g = 0; g < num_groups; ++g)
        for (int h = g + 1; h < num_groups; ++h) {
            std::vector<std::array<int32_t, 2>> pair;  // (vertex of g, vertex of h)
            for (const auto& e : edges) {
                int ge = tm.group_of_vertex[size_t(e[0])], he = tm.group_of_vertex[size_t(e[1])];
                if (ge == g && he == h) pair.push_back({e[0], e[1]});
                else if (ge == h && he == g) pair.push_back({e[1], e[0]});
            }
            if (pair.empty()) continue;
            // Evenly spaced probe of the seam's edges.
            const size_t take = std::min(pair.size(), size_t(std::max(1, max_edges)));
            std::vector<std::array<int32_t, 2>> probe(take);
            std::vector<float> rest(take);
            for (size_t k = 0; k < take; ++k) {
                probe[k] = pair[k * pair.size() / take];
                const float *p = X + size_t(probe[k][0]) * 3, *q = X + size_t(probe[k][1]) * 3;
                float len = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
                rest[k] = std::max(len, 1e-6f);
            }
            SeamCoupling c;
            c.g = g, c.h = h, c.F = F;
            c.stretch.assign(size_t(F) * size_t(F), 0.0f);
            // Where g shows frame q and h frame r, each seam vertex sits where
            // its own group puts it: the edge moves by about how far each end
            // is from where the other group's frame would put it.
            auto moved = [&](int v, int q, int r) {
                const float *p = X + (size_t(q) * size_t(N) + size_t(v)) * 3, *s = X + (size_t(r) * size_t(N) + size_t(v)) * 3;
                return std::sqrt((p[0] - s[0]) * (p[0] - s[0]) + (p[1] - s[1]) * (p[1] - s[1]) + (p[2] - s[2]) * (p[2] - s[2]));
            };
            for (int q = 0; q < F; ++q)
                for (int r = q + 1; r < F; ++r) {
                    double sum = 0;
                    for (size_t k = 0; k < take; ++k) {
                        double d = 0.5 * (moved(probe[k][0], q, r) + moved(probe[k][1], q, r)) / rest[k];
                        sum += d * d;
                    }
                    float v = float(std::sqrt(sum / double(take)));
                    c.stretch[size_t(q) * F + r] = v;
                    c.stretch[size_t(r) * F + q] = v;
                }
            out.push_back(std::move(c));
        }
    return out;
}

void seam_costs(const std::vector<SeamCoupling>& couplings, int group, const std::vector<std::vector<int32_t>>& walks,
                float weight, int F, int frames, std::vector<float>& cost) {
    cost.clear();
    for (const SeamCoupling& c : couplings) {
        int other = c.g == group ? c.h : c.h == group ? c.g : -1;
        if (other < 0 || other >= int(walks.size()) || walks[size_t(other)].empty()) continue;
        if (cost.empty()) cost.assign(size_t(frames) * size_t(F), 0.0f);
        const std::vector<int32_t>& w = walks[size_t(other)];
        for (int t = 0; t < frames; ++t) {
            int r = w[size_t(t)];
            float* row = cost.data() + size_t(t) * F;
            for (int q = 0; q < F; ++q)
                row[q] += weight * (c.g == group ? c.stretch[size_t(q) * F + r] : c.stretch[size_t(r) * F + q]);
        }
    }
}

}  // namespace synth::detail
