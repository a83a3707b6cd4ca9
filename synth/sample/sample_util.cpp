#include "sample/sample_util.h"

#include <algorithm>

namespace synth::sample {

M3 rotation(const V3& w) {
    double a = length(w);
    M3 r;
    if (a < 1e-12) return r;
    V3 k = w * (1.0 / a);
    double c = std::cos(a), s = std::sin(a), t = 1 - c;
    r.m[0][0] = c + k.x * k.x * t;
    r.m[0][1] = k.x * k.y * t - k.z * s;
    r.m[0][2] = k.x * k.z * t + k.y * s;
    r.m[1][0] = k.y * k.x * t + k.z * s;
    r.m[1][1] = c + k.y * k.y * t;
    r.m[1][2] = k.y * k.z * t - k.x * s;
    r.m[2][0] = k.z * k.x * t - k.y * s;
    r.m[2][1] = k.z * k.y * t + k.x * s;
    r.m[2][2] = c + k.z * k.z * t;
    return r;
}
M3 rot_x(double a) { return rotation({a, 0, 0}); }
M3 rot_y(double a) { return rotation({0, a, 0}); }
M3 rot_z(double a) { return rotation({0, 0, a}); }

uint64_t sample_seed(uint64_t seed, uint64_t purpose) {
    // The second output of SplitMix64(x), as the samples were first drawn.
    return mix64(seed * 0x2545F4914F6CDD1Dull + purpose * 0x9E3779B97F4A7C15ull + 0x1234567ull + 0x9E3779B97F4A7C15ull);
}

SmoothNoise::SmoothNoise(uint64_t seed, double period_s, double duration_s) : m_period(period_s) {
    Rng rng(seed);
    // Knots from one before the start to two past the end, for Catmull-Rom.
    int n = int(std::ceil(std::max(duration_s, 0.0) / period_s)) + 4;
    m_knots.resize(n);
    for (auto& k : m_knots) k = rng.uniform(-1.0, 1.0);
}

double SmoothNoise::operator()(double t) const {
    double u = t / m_period + 1.0;
    int n = int(m_knots.size());
    u = std::clamp(u, 1.0, double(n - 3) - 1e-9);
    int i = int(std::floor(u));
    double s = u - i;
    double p0 = m_knots[i - 1], p1 = m_knots[i], p2 = m_knots[i + 1], p3 = m_knots[i + 2];
    double v = 0.5 * (2 * p1 + (-p0 + p2) * s + (2 * p0 - 5 * p1 + 4 * p2 - p3) * s * s +
                      (-p0 + 3 * p1 - 3 * p2 + p3) * s * s * s);
    return std::clamp(v, -1.0, 1.0);
}

Wind::Wind(uint64_t seed, const Params& p, double t_begin, double t_end)
    : m_p(p),
      m_speed_noise(sample_seed(seed, 1), 2.5, std::max(t_end, 0.0) + 10),
      m_heading_noise(sample_seed(seed, 2), 4.0, std::max(t_end, 0.0) + 10) {
    Rng rng(sample_seed(seed, 3));
    // Gusts as a renewal process: exponential gaps, raised-cosine bumps of 1-3 s.
    double t = t_begin - 3.0;
    while (t < t_end) {
        // Gusts do not overlap: the next one starts after this one has passed.
        t += -std::log(1.0 - rng.uniform()) * p.gust_every_s;
        Gust g;
        g.t0 = t;
        g.duration = rng.uniform(1.0, 3.0);
        t += g.duration;
        g.amp = p.gust_mps * rng.uniform(0.5, 1.3);
        g.veer = rng.uniform(-0.25, 0.25);
        m_gusts.push_back(g);
    }
}

static double gust_bump(double t, double t0, double d) {
    if (t <= t0 || t >= t0 + d) return 0.0;
    double s = std::sin(M_PI * (t - t0) / d);
    return s * s;
}

double Wind::speed(double t) const {
    double v = m_p.speed_mps + m_p.speed_swing * m_speed_noise(std::max(t, 0.0));
    for (const auto& g : m_gusts) v += g.amp * gust_bump(t, g.t0, g.duration);
    return std::max(v, m_p.min_mps);
}

double Wind::heading(double t) const {
    double h = m_p.heading_rad + m_p.heading_swing * m_heading_noise(std::max(t, 0.0));
    for (const auto& g : m_gusts) h += g.veer * gust_bump(t, g.t0, g.duration);
    return h;
}

V3 Wind::at(double t) const {
    double s = speed(t), h = heading(t);
    return {s * std::cos(h), 0.0, s * std::sin(h)};
}

double set_normalized_metadata(MeshAnimation& anim, const std::vector<V3>& arrows) {
    double top = 0;
    for (const auto& a : arrows) top = std::max(top, length(a));
    anim.metadata.resize(arrows.size());
    for (size_t f = 0; f < arrows.size(); ++f) {
        V3 a = top > 0 ? arrows[f] * (1.0 / top) : V3{};
        // Guard the float rounding of |arrow| <= 1.
        double l = length(a);
        if (l > 1.0) a = a * (1.0 / l);
        anim.metadata[f] = {float(a.x), float(a.y), float(a.z)};
        float lf = std::sqrt(anim.metadata[f][0] * anim.metadata[f][0] + anim.metadata[f][1] * anim.metadata[f][1] +
                             anim.metadata[f][2] * anim.metadata[f][2]);
        if (lf > 1.0f)
            for (auto& c : anim.metadata[f]) c /= lf;
    }
    return top;
}

}  // namespace synth::sample
