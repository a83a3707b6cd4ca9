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
namespace {

// The stretch of the probe's edges given as e = [x..., y..., z...] (P each):
// the largest over the edges of how far its length leaves [lo, hi], over rest.
float worst_over_probe(const SeamCoupling& c, const float* e) {
    const size_t P = size_t(c.probes);
    const float *x = e, *y = e + P, *z = e + 2 * P;
    float worst = 0.0f;
    for (size_t k = 0; k < P; ++k) {
        const float len = std::sqrt(x[k] * x[k] + y[k] * y[k] + z[k] * z[k]);
        worst = std::max(worst, std::max({0.0f, len - c.hi[k], c.lo[k] - len}) / c.rest[k]);
    }
    return worst;
}

}  // namespace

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
            const size_t P = std::min(pair.size(), size_t(std::clamp(max_edges, 1, MAX_PROBE)));
            SeamCoupling c;
            c.g = g, c.h = h, c.F = F, c.probes = int(P);
            c.U.resize(size_t(F) * 3 * P), c.V.resize(size_t(F) * 3 * P);
            c.lo.assign(P, 1e30f), c.hi.assign(P, 0.0f), c.rest.assign(P, 1e-6f);
            for (size_t k = 0; k < P; ++k) {
                const int u = pair[k * pair.size() / P][0], v = pair[k * pair.size() / P][1];
                const float ug = weight_of(u, g, h), vg = weight_of(v, g, h);
                for (int f = 0; f < F; ++f) {
                    const float *xu = at(f, u), *xv = at(f, v);
                    float len = 0.0f;
                    for (int d = 0; d < 3; ++d) {
                        const size_t at_fdk = (size_t(f) * 3 + size_t(d)) * P + k;
                        c.U[at_fdk] = ug * xu[d] - vg * xv[d];
                        c.V[at_fdk] = (1.0f - ug) * xu[d] - (1.0f - vg) * xv[d];
                        len += (xu[d] - xv[d]) * (xu[d] - xv[d]);
                    }
                    len = std::sqrt(len);
                    if (f == 0) c.rest[k] = std::max(len, 1e-6f);
                    c.lo[k] = std::min(c.lo[k], len), c.hi[k] = std::max(c.hi[k], len);
                }
            }
            c.stretch.assign(size_t(F) * size_t(F), 0.0f);
            std::vector<float> e(3 * P);
            for (int q = 0; q < F; ++q)
                for (int r = 0; r < F; ++r) {
                    for (int d = 0; d < 3; ++d) {
                        const float *U = c.u_row(q, d), *V = c.v_row(r, d);
                        float* ed = e.data() + size_t(d) * P;
                        for (size_t k = 0; k < P; ++k) ed[k] = U[k] + V[k];
                    }
                    c.stretch[size_t(q) * F + r] = worst_over_probe(c, e.data());
                }
            c.stretch_by_h.resize(c.stretch.size());
            for (int q = 0; q < F; ++q)
                for (int r = 0; r < F; ++r) c.stretch_by_h[size_t(r) * F + q] = c.stretch[size_t(q) * F + r];
            out.push_back(std::move(c));
        }
    return out;
}

float mixed_stretch(const SeamCoupling& c, const PlanEvaluator::Mix& mg, const PlanEvaluator::Mix& mh) {
    const size_t P = size_t(c.probes);
    float e[3 * MAX_PROBE];
    std::fill(e, e + 3 * P, 0.0f);
    // Per edge, g's frames then h's, in the order of their mixes.
    for (int k = 0; k < mg.n; ++k)
        for (int d = 0; d < 3; ++d) {
            const float w = mg.weight[k], *U = c.u_row(mg.frame[k], d);
            float* ed = e + size_t(d) * P;
            for (size_t i = 0; i < P; ++i) ed[i] += w * U[i];
        }
    for (int k = 0; k < mh.n; ++k)
        for (int d = 0; d < 3; ++d) {
            const float w = mh.weight[k], *V = c.v_row(mh.frame[k], d);
            float* ed = e + size_t(d) * P;
            for (size_t i = 0; i < P; ++i) ed[i] += w * V[i];
        }
    return worst_over_probe(c, e);
}

void seam_costs(const std::vector<SeamCoupling>& couplings, int group, const std::vector<std::vector<int32_t>>& walks,
                float weight, int F, int frames, std::vector<float>& cost) {
    cost.clear();
    for (const SeamCoupling& c : couplings) {
        int other = c.g == group ? c.h : c.h == group ? c.g : -1;
        if (other < 0 || other >= int(walks.size()) || walks[size_t(other)].empty()) continue;
        if (cost.empty()) cost.assign(size_t(frames) * size_t(F), 0.0f);
        const std::vector<int32_t>& w = walks[size_t(other)];
        // The other group's frame r picks a row: of stretch_by_h where this group is g, of stretch where it is h.
        const std::vector<float>& by_other = c.g == group ? c.stretch_by_h : c.stretch;
        for (int t = 0; t < frames; ++t) {
            const float* from = by_other.data() + size_t(w[size_t(t)]) * size_t(F);
            float* row = cost.data() + size_t(t) * F;
            for (int q = 0; q < F; ++q) row[q] += weight * from[q];
        }
    }
}

}  // namespace synth::detail
