// Seam coupling of the layered method (issue 12): when neighbouring groups
// show different source frames, the edges across their seam may take lengths
// the source never shows. The walks of an instance's groups are searched one
// after another; each later group pays, per output frame, for the seam
// stretch its frame would cause against the frames the groups before it
// already show there, measured as the metric measures it (DESIGN.md) on the
// positions the evaluator blends across the seam band.
#include <algorithm>
#include <array>
#include <cmath>

#include "synthesis/internal.h"

namespace synth::detail {

std::vector<SeamCoupling> seam_couplings(const TemplateMotion& tm, const float* X, int num_groups,
                                         const PlanEvaluator::SeamWeights& seams, int max_edges) {
    std::vector<SeamCoupling> out;
    const MeshAnimation& a = *tm.anim;
    const int N = a.num_vertices, F = a.num_frames;
    if (num_groups < 2 || int(tm.group_of_vertex.size()) != N || !X || seams.offsets.size() != size_t(N) + 1)
        return out;
    // Seam edges per pair of groups (g < h), deduplicated.
    const std::vector<std::array<int32_t, 2>> edges = cross_group_edges(tm);
    auto at = [&](int f, int v) { return X + (size_t(f) * size_t(N) + size_t(v)) * 3; };
    // The weight of group `g` at vertex v as the evaluator blends it, where
    // only g and h play apart: the other groups' share goes with v's own group.
    auto weight_of = [&](int v, int g, int h) {
        float wg = 0.0f, wh = 0.0f, rest = 0.0f;
        for (int32_t k = seams.offsets[size_t(v)]; k < seams.offsets[size_t(v) + 1]; ++k) {
            int32_t grp = seams.groups[size_t(k)];
            float w = seams.weights[size_t(k)];
            (grp == g ? wg : grp == h ? wh : rest) += w;
        }
        return tm.group_of_vertex[size_t(v)] == g ? wg + rest : wg;
    };
    for (int g = 0; g < num_groups; ++g)
        for (int h = g + 1; h < num_groups; ++h) {
            std::vector<std::array<int32_t, 2>> pair;  // (vertex of g, vertex of h)
            for (const auto& e : edges) {
                int ge = tm.group_of_vertex[size_t(e[0])], he = tm.group_of_vertex[size_t(e[1])];
                if (ge == g && he == h)
                    pair.push_back({e[0], e[1]});
                else if (ge == h && he == g)
                    pair.push_back({e[1], e[0]});
            }
            if (pair.empty()) continue;
            // Evenly spaced probe of the seam's edges. With g at frame q and h at
            // frame r an edge (u, v) is U_q + V_r: U_q = w_u·X_q(u) − w_v·X_q(v)
            // (w: g's weights), V_r the same with h's weights and frame r.
            const size_t take = std::min(pair.size(), size_t(std::max(1, max_edges)));
            using Probe = SeamCoupling::Probe;
            std::vector<Probe> probe(take);
            for (size_t k = 0; k < take; ++k) {
                const int u = pair[k * pair.size() / take][0], v = pair[k * pair.size() / take][1];
                const float ug = weight_of(u, g, h), vg = weight_of(v, g, h);
                Probe& p = probe[k];
                p.U.resize(size_t(F) * 3), p.V.resize(size_t(F) * 3);
                for (int f = 0; f < F; ++f) {
                    const float *xu = at(f, u), *xv = at(f, v);
                    float len = 0.0f;
                    for (int c = 0; c < 3; ++c) {
                        p.U[size_t(f) * 3 + c] = ug * xu[c] - vg * xv[c];
                        p.V[size_t(f) * 3 + c] = (1.0f - ug) * xu[c] - (1.0f - vg) * xv[c];
                        len += (xu[c] - xv[c]) * (xu[c] - xv[c]);
                    }
                    len = std::sqrt(len);
                    if (f == 0) p.rest = std::max(len, 1e-6f);
                    p.lo = std::min(p.lo, len), p.hi = std::max(p.hi, len);
                }
            }
            SeamCoupling c;
            c.g = g, c.h = h, c.F = F;
            c.stretch.assign(size_t(F) * size_t(F), 0.0f);
            for (int q = 0; q < F; ++q)
                for (int r = 0; r < F; ++r) {
                    float worst = 0.0f;
                    for (const Probe& p : probe) {
                        const float *U = p.U.data() + size_t(q) * 3, *V = p.V.data() + size_t(r) * 3;
                        float x = U[0] + V[0], y = U[1] + V[1], z = U[2] + V[2];
                        float len = std::sqrt(x * x + y * y + z * z);
                        worst = std::max(worst, std::max({0.0f, len - p.hi, p.lo - len}) / p.rest);
                    }
                    c.stretch[size_t(q) * F + r] = worst;
                }
            c.probes = std::move(probe);
            out.push_back(std::move(c));
        }
    return out;
}

float mixed_stretch(const SeamCoupling& c, const PlanEvaluator::Mix& mg, const PlanEvaluator::Mix& mh) {
    float worst = 0.0f;
    for (const SeamCoupling::Probe& p : c.probes) {
        float e[3] = {0.0f, 0.0f, 0.0f};
        for (int k = 0; k < mg.n; ++k)
            for (int d = 0; d < 3; ++d) e[d] += mg.weight[k] * p.U[size_t(mg.frame[k]) * 3 + size_t(d)];
        for (int k = 0; k < mh.n; ++k)
            for (int d = 0; d < 3; ++d) e[d] += mh.weight[k] * p.V[size_t(mh.frame[k]) * 3 + size_t(d)];
        float len = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        worst = std::max(worst, std::max({0.0f, len - p.hi, p.lo - len}) / p.rest);
    }
    return worst;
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
