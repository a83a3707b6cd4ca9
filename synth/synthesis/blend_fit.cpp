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
                         const std::vector<int32_t>& vertices, int max_probe, const std::vector<float>* influence)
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
    m_X.resize(size_t(m_F) * take * 3);
    for (int f = 0; f < m_F; ++f)
        for (size_t k = 0; k < take; ++k) {
            const float* src = X + (size_t(f) * size_t(num_vertices) + size_t((*v)[k * n / take])) * 3;
            std::copy(src, src + 3, m_X.data() + (size_t(f) * take + k) * 3);
        }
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
}

const float* BlendFitter::frame(int f) const { return m_X.data() + size_t(f) * size_t(m_P) * 3; }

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
BlendFitter::Mix BlendFitter::blended(int p, int to, int j, int k) const {
    if (j < 0) return pure(wrap(p + 1 + j));
    if (j >= k) return pure(to + j);
    float a = blend_weight(j, k);
    int32_t frames[MAX_CONTINUATION];
    float weights[MAX_CONTINUATION];
    int n = continuation(p + 1 + j, m_F, m_loops, frames, weights);
    Mix m;
    for (int i = 0; i < n; ++i) m.add(frame(frames[i]), a * weights[i]);
    m.add(frame(to + j), 1.0f - a);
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

float BlendFitter::accel_whole(int p, int to, int j, int k) const {
    Mix b[3], o[3];
    for (int i = 0; i < 3; ++i) {
        b[i] = blended(p, to, j - 1 + i, k);
        int32_t frames[MAX_CONTINUATION];
        float weights[MAX_CONTINUATION];
        if (p + j + i < 0) {
            o[i] = pure(wrap(p + j + i));
            continue;
        }
        int n = continuation(p + j + i, m_F, m_loops, frames, weights);
        for (int c = 0; c < n; ++c) o[i].add(frame(frames[c]), weights[c]);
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

float BlendFitter::distance(int p, int to) const {
    int32_t frames[MAX_CONTINUATION];
    float weights[MAX_CONTINUATION];
    int n = continuation(p + 1, m_F, m_loops, frames, weights);
    Mix cont;
    for (int i = 0; i < n; ++i) cont.add(frame(frames[i]), weights[i]);
    return rms_distance(cont, pure(to));
}

float BlendFitter::peak(int p, int to, int k) const {
    // Output frames j = −2 .. k+1 around the jump; the new piece must hold them.
    if (to + k + 1 >= m_F) return std::numeric_limits<float>::infinity();
    float top = 0.0f;
    const bool open_start = !m_loops && p == 0;  // no frame before p: no a_t at p
    for (int j = open_start ? 0 : -1; j <= k; ++j)
        top = std::max(top, m_W.empty() ? accel(blended(p, to, j - 1, k), blended(p, to, j, k), blended(p, to, j + 1, k))
                                        : accel_whole(p, to, j, k));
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

int BlendFitter::fit(int p, int to, int k_min, int k_max, float limit) const {
    if (m_a_src <= 0.0f) return std::max(0, k_min);  // a static group: nothing can pop
    for (int k = std::max(0, k_min); k <= k_max; ++k) {
        float bound = std::max(limit * m_a_src, 1.02f * natural_peak(p, to, k));
        if (peak(p, to, k) <= bound) return k;
    }
    return -1;
}

}  // namespace synth::detail
