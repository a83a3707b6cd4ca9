#include "rootmotion/path_curve.h"

#include <algorithm>
#include <cmath>

namespace synth {

CurveSampler::CurveSampler(const PathCurve& curve) : m_smooth(curve.smooth), m_loop(curve.loop) {
    for (const auto& p : curve.points) {
        std::array<double, 3> q = {p[0], p[1], p[2]};
        // Consecutive duplicates would make a zero-length segment without a direction.
        if (!m_pts.empty() && std::hypot(q[0] - m_pts.back()[0], q[2] - m_pts.back()[2]) <= 0.0) continue;
        m_pts.push_back(q);
    }
    m_cum.assign(m_pts.size(), 0.0);
    for (size_t i = 1; i < m_pts.size(); ++i)
        m_cum[i] = m_cum[i - 1] + std::hypot(m_pts[i][0] - m_pts[i - 1][0], m_pts[i][2] - m_pts[i - 1][2]);
    m_length = m_cum.empty() ? 0.0 : m_cum.back();
    if (m_length <= 0.0) m_loop = false;
    m_smooth = std::clamp(m_smooth, 0.0, m_loop ? 0.25 * m_length : 1e30);
}

std::array<double, 3> CurveSampler::position(double s) const {
    if (m_pts.size() < 2 || m_smooth <= 0.0) return on_polyline(s);
    // The mean of a piecewise-linear curve over [a, b]: each piece between
    // breakpoints (the points, a loop's seam, an open path's ends) weighs its
    // length times its midpoint (exact on a linear piece).
    const double w = m_smooth, a = s - w, b = s + w;
    double base = 0.0;  // loops: the lap of a
    if (m_loop) base = std::floor(a / m_length) * m_length;
    std::array<double, 3> sum = {0, 0, 0};
    double from = a;
    auto piece = [&](double to) {
        if (to <= from) return;
        auto m = on_polyline(0.5 * (from + to));
        for (int c = 0; c < 3; ++c) sum[size_t(c)] += (to - from) * m[size_t(c)];
        from = to;
    };
    // Breakpoints in (a, b): the cumulative lengths, lap by lap (a window spans
    // at most half a loop: m_smooth <= a quarter of its length), and 0 and the
    // length of an open path (its ends, where the straight continuations begin).
    for (double lap = base; from < b; lap += m_length) {
        size_t i = size_t(std::upper_bound(m_cum.begin(), m_cum.end(), from - lap) - m_cum.begin());
        if (!m_loop && from < 0) i = 0;
        for (; i < m_cum.size() && lap + m_cum[i] < b; ++i) piece(lap + m_cum[i]);
        if (!m_loop) break;
        piece(std::min(b, lap + m_length));
    }
    piece(b);
    for (double& c : sum) c /= (b - a);
    return sum;
}

std::array<double, 3> CurveSampler::on_polyline(double s) const {
    if (m_pts.empty()) return {0, 0, 0};
    if (m_pts.size() == 1) return m_pts[0];
    if (m_loop) {
        s = std::fmod(s, m_length);
        if (s < 0) s += m_length;
    }
    // Open ends continue along their end segments.
    size_t i;
    if (s <= 0)
        i = 0;
    else if (s >= m_length)
        i = m_pts.size() - 2;
    else
        i = size_t(std::upper_bound(m_cum.begin(), m_cum.end(), s) - m_cum.begin()) - 1;
    i = std::min(i, m_pts.size() - 2);
    const auto& a = m_pts[i];
    const auto& b = m_pts[i + 1];
    double seg = m_cum[i + 1] - m_cum[i];
    double f = seg > 0 ? (s - m_cum[i]) / seg : 0.0;
    if (!m_loop && s > 0 && s < m_length) f = std::clamp(f, 0.0, 1.0);
    double hf = std::clamp(f, 0.0, 1.0);  // height holds beyond the ends
    return {a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * hf, a[2] + (b[2] - a[2]) * f};
}

std::array<double, 2> CurveSampler::tangent(double s) const {
    if (m_pts.size() < 2) return {1, 0};
    double w = std::max(m_smooth, 1e-6 * std::max(1.0, m_length));
    // The mean of the unit tangent over the window is the chord over its length.
    auto p = on_polyline(s + w), q = on_polyline(s - w);
    double dx = p[0] - q[0], dz = p[2] - q[2], len = std::hypot(dx, dz);
    if (len <= 1e-12 * std::max(1.0, m_length)) {
        // A hairpin whose window cancels out: the local segment decides.
        auto r = on_polyline(s + 1e-3 * w), t = on_polyline(s - 1e-3 * w);
        dx = r[0] - t[0];
        dz = r[2] - t[2];
        len = std::hypot(dx, dz);
        if (len <= 0) return {1, 0};
    }
    return {dx / len, dz / len};
}

double CurveSampler::heading(double s) const {
    auto t = tangent(s);
    return std::atan2(-t[1], t[0]);
}

}  // namespace synth
