// Blend lengths that keep a transition under the acceleration bound (issue 12):
// the evaluator's own crossfade is replayed on a probe of the group's vertices
// for growing blend lengths until the peak acceleration around the jump stays
// within the bound.
#include <algorithm>
#include <cmath>
#include <limits>

#include "synthesis/internal.h"

namespace synth::detail {

BlendFitter::BlendFitter(const float* X, int num_vertices, int num_frames, bool loops,
                         const std::vector<int32_t>& vertices, int max_probe, const std::vector<float>* influence,
                         const std::vector<std::array<int32_t, 2>>* mesh_edge_list, const BlendFitter* probe_from)
    : m_F(num_frames), m_loops(loops) {
    // Evenly spaced probe of the group (all of it when small): the RMS over it
    // estimates the group's RMS. With influence weights: of the whole mesh.
    std::vector<int32_t> all;
    const std::vector<int32_t>* v = &vertices;
    if (influence && int(influence->size()) != num_vertices) influence = nullptr;
    if (vertices.empty() || influence) {
        all.resize(size_t(num_vertices));
        for (int i = 0; i < num_vertices; ++i) all[size_t(i)] = i;
        v = &all;
    }
    const size_t n = v->size(), take = std::min(n, size_t(std::max(1, max_probe)));
    m_P = int(take);
    if (influence) {
        m_W.resize(take);
        for (size_t k = 0; k < take; ++k) m_W[k] = (*influence)[size_t((*v)[k * n / take])];
    }
    const bool whole_probe = v == &all;
    if (probe_from && whole_probe && probe_from->m_F == m_F && probe_from->m_P == m_P && probe_from->m_whole_probe) {
        m_X = probe_from->m_X;
    } else {
        auto gathered = std::make_shared<std::vector<float>>(size_t(m_F) * take * 3);
        for (int f = 0; f < m_F; ++f)
            for (size_t k = 0; k < take; ++k) {
                const float* src = X + (size_t(f) * size_t(num_vertices) + size_t((*v)[k * n / take])) * 3;
                std::copy(src, src + 3, gathered->data() + (size_t(f) * take + k) * 3);
            }
        m_X = std::move(gathered);
    }
    m_whole_probe = whole_probe;
    // a_src of the probe: 99th percentile of a_t over the clip, t = 1..F−2
    // (the metric's definition: a loop's seam is not counted).
    std::vector<float> a;
    for (int f = 1; f + 1 < m_F; ++f) a.push_back(accel(pure(f - 1), pure(f), pure(f + 1)));
    double steps = 0;
    for (int f = 0; f + 1 < m_F; ++f) steps += rms_distance(pure(f), pure(f + 1));
    m_mean_step = m_F > 1 ? float(steps / (m_F - 1)) : 0.0f;
    if (!a.empty()) {
        std::sort(a.begin(), a.end());
        m_a_src = a[std::min(a.size() - 1, size_t(std::ceil(0.99 * double(a.size()))) - 1)];
    }
    if (!mesh_edge_list || m_F < 1) return;
    // Edge probe: the mesh's edges the group's motion reaches (an end in the
    // group, or of influence > 0), evenly spaced.
    std::vector<uint8_t> reach(size_t(num_vertices), vertices.empty() ? 1 : 0);
    for (int32_t u : vertices) reach[size_t(u)] = 1;
    if (influence)
        for (int u = 0; u < num_vertices; ++u) reach[size_t(u)] = (*influence)[size_t(u)] > 0.0f;
    std::vector<std::array<int32_t, 2>> edges;
    for (const auto& [u, w] : *mesh_edge_list)
        if (u >= 0 && w >= 0 && u < num_vertices && w < num_vertices && (reach[size_t(u)] || reach[size_t(w)]))
            edges.push_back({u, w});
    const size_t ne = std::min(edges.size(), size_t(std::max(1, max_probe)));
    m_edges.resize(ne);
    m_EX.resize(size_t(m_F) * ne * 6);
    for (size_t k = 0; k < ne; ++k) {
        const auto& e = edges[k * edges.size() / ne];
        ProbeEdge& pe = m_edges[k];
        if (influence) pe.wu = (*influence)[size_t(e[0])], pe.wv = (*influence)[size_t(e[1])];
        pe.lo = std::numeric_limits<float>::infinity();
        for (int f = 0; f < m_F; ++f) {
            const float* xu = X + (size_t(f) * size_t(num_vertices) + size_t(e[0])) * 3;
            const float* xv = X + (size_t(f) * size_t(num_vertices) + size_t(e[1])) * 3;
            float* dst = m_EX.data() + (size_t(f) * ne + k) * 6;
            std::copy(xu, xu + 3, dst);
            std::copy(xv, xv + 3, dst + 3);
            float len = std::sqrt((xu[0] - xv[0]) * (xu[0] - xv[0]) + (xu[1] - xv[1]) * (xu[1] - xv[1]) +
                                  (xu[2] - xv[2]) * (xu[2] - xv[2]));
            if (f == 0) pe.rest = len;
            pe.lo = std::min(pe.lo, len), pe.hi = std::max(pe.hi, len);
        }
    }
    // Edges of zero rest length measure nothing (the metric skips them too).
    for (size_t k = ne; k-- > 0;)
        if (!(m_edges[k].rest > 0.0f)) m_edges[k].rest = 0.0f;
}

const float* BlendFitter::frame(int f) const { return m_X->data() + size_t(f) * size_t(m_P) * 3; }

int BlendFitter::wrap(int f) const {
    if (m_loops) return ((f % m_F) + m_F) % m_F;
    return std::clamp(f, 0, m_F - 1);
}

BlendFitter::Mix BlendFitter::pure(int f) const {
    Mix m;
    m.add(frame(f), 1.0f);
    return m;
}

// Output frame j of a jump p → to blended over k frames, as track_at
// (evaluate.cpp) shows it: before the jump the outgoing piece, during the blend
// α(j)·continuation(p+1+j) + (1 − α(j))·X[to+j], then the new piece.
BlendFitter::Mix BlendFitter::blended(int p, int to, int j, int k, int32_t past_end) const {
    if (j < 0) return pure(wrap(p + 1 + j));
    if (j >= k) return pure(to + j);
    float a = blend_weight(j, k);
    int32_t frames[MAX_CONTINUATION];
    float weights[MAX_CONTINUATION];
    int n = continuation(p + 1 + j, m_F, past_end, frames, weights);
    Mix m;
    for (int i = 0; i < n; ++i) m.add(frame(frames[i]), a * weights[i]);
    m.add(frame(to + j), 1.0f - a);
    return m;
}

BlendFitter::Mix BlendFitter::played_on(int p, int j, int32_t past_end) const {
    if (p + 1 + j < 0) return pure(wrap(p + 1 + j));
    int32_t frames[MAX_CONTINUATION];
    float weights[MAX_CONTINUATION];
    int n = continuation(p + 1 + j, m_F, past_end, frames, weights);
    Mix m;
    for (int c = 0; c < n; ++c) m.add(frame(frames[c]), weights[c]);
    return m;
}

float BlendFitter::accel(const Mix& a, const Mix& b, const Mix& c) const {
    double s = 0;
    for (int i = 0; i < m_P * 3; ++i) {
        float d = 0.0f;
        for (int k = 0; k < a.n; ++k) d += a.w[k] * a.x[k][i];
        for (int k = 0; k < b.n; ++k) d -= 2.0f * b.w[k] * b.x[k][i];
        for (int k = 0; k < c.n; ++k) d += c.w[k] * c.x[k][i];
        s += double(d) * d;
    }
    return float(std::sqrt(s / std::max(1, m_P)));
}

float BlendFitter::accel_whole(int p, int to, int j, int k, int32_t past_end) const {
    Mix b[3], o[3];
    for (int i = 0; i < 3; ++i) {
        b[i] = blended(p, to, j - 1 + i, k, past_end);
        o[i] = played_on(p, j - 1 + i, past_end);
    }
    static constexpr float STENCIL[3] = {1.0f, -2.0f, 1.0f};
    double s = 0;
    for (int v = 0; v < m_P; ++v)
        for (int c = 0; c < 3; ++c) {
            const int i = v * 3 + c;
            float db = 0.0f, dout = 0.0f;
            for (int r = 0; r < 3; ++r) {
                for (int q = 0; q < b[r].n; ++q) db += STENCIL[r] * b[r].w[q] * b[r].x[q][i];
                for (int q = 0; q < o[r].n; ++q) dout += STENCIL[r] * o[r].w[q] * o[r].x[q][i];
            }
            float d = dout + m_W[size_t(v)] * (db - dout);
            s += double(d) * d;
        }
    return float(std::sqrt(s / std::max(1, m_P)));
}

float BlendFitter::rms_distance(const Mix& a, const Mix& b) const {
    double s = 0;
    for (int i = 0; i < m_P * 3; ++i) {
        float d = 0.0f;
        for (int k = 0; k < a.n; ++k) d += a.w[k] * a.x[k][i];
        for (int k = 0; k < b.n; ++k) d -= b.w[k] * b.x[k][i];
        s += double(d) * d;
    }
    return float(std::sqrt(s / std::max(1, m_P)));
}

float BlendFitter::distance(int p, int to) const { return rms_distance(played_on(p, 0, PAST_END_CARRY_ON), pure(to)); }

float BlendFitter::bend(int p, int to, int k, int32_t past_end) const {
    const size_t ne = m_edges.size();
    float worst = 0.0f;
    for (int j = 0; j < k && ne > 0; ++j) {
        const Mix b = blended(p, to, j, k, past_end), o = played_on(p, j, past_end);
        // Frame mixes index the vertex probe; the edge probe has its own copy of the frames.
        auto at = [&](const Mix& m, size_t e, int end, int c) {
            float x = 0.0f;
            for (int q = 0; q < m.n; ++q) {
                const size_t f = size_t(m.x[q] - m_X->data()) / (size_t(m_P) * 3);
                x += m.w[q] * m_EX[(f * ne + e) * 6 + size_t(end) * 3 + size_t(c)];
            }
            return x;
        };
        for (size_t e = 0; e < ne; ++e) {
            const ProbeEdge& pe = m_edges[e];
            if (pe.rest <= 0.0f) continue;
            float d2 = 0.0f;
            for (int c = 0; c < 3; ++c) {
                float u = at(b, e, 0, c), v = at(b, e, 1, c);
                if (!m_W.empty()) {
                    const float ou = at(o, e, 0, c), ov = at(o, e, 1, c);
                    u = ou + pe.wu * (u - ou), v = ov + pe.wv * (v - ov);
                }
                d2 += (u - v) * (u - v);
            }
            const float len = std::sqrt(d2);
            worst = std::max(worst, std::max({0.0f, len - pe.hi, pe.lo - len}) / pe.rest);
        }
    }
    return worst;
}

float BlendFitter::peak(int p, int to, int k, int32_t past_end) const {
    // Output frames j = −2 .. k+1 around the jump; the new piece must hold them.
    if (to + k + 1 >= m_F) return std::numeric_limits<float>::infinity();
    float top = 0.0f;
    const bool open_start = !m_loops && p == 0;  // no frame before p: no a_t at p
    for (int j = open_start ? 0 : -1; j <= k; ++j)
        top = std::max(top, m_W.empty() ? accel(blended(p, to, j - 1, k, past_end), blended(p, to, j, k, past_end),
                                                blended(p, to, j + 1, k, past_end))
                                        : accel_whole(p, to, j, k, past_end));
    return top;
}

float BlendFitter::natural_peak(int p, int to, int k) const {
    // The same output frames played without the jump, in either stream, inside
    // the clip: what the source itself does there.
    float top = 0.0f;
    for (int j = -1; j <= k; ++j)
        for (int f : {p + 1 + j, to + j})
            if (f >= 1 && f + 1 < m_F) top = std::max(top, accel(pure(f - 1), pure(f), pure(f + 1)));
    return top;
}

int BlendFitter::fit(int p, int to, int k_min, int k_max, float limit, int32_t past_end) const {
    if (m_a_src <= 0.0f) return std::max(0, k_min);  // a static group: nothing can pop
    for (int k = std::max(0, k_min); k <= k_max; ++k) {
        float bound = std::max(limit * m_a_src, 1.02f * natural_peak(p, to, k));
        if (peak(p, to, k, past_end) <= bound) return k;
    }
    return -1;
}

}  // namespace synth::detail
