#include "scene/constraints.h"

#include <algorithm>
#include <cmath>

namespace synth {

namespace {

/// Index i of the key interval [keys[i], keys[i+1]] holding `frame` and the
/// fraction s in it; frames outside give (0, 0) or (last, 0): hold.
template <typename Key>
std::pair<size_t, double> locate(const std::vector<Key>& keys, double frame) {
    if (keys.size() == 1 || frame <= keys.front().frame) return {0, 0.0};
    if (frame >= keys.back().frame) return {keys.size() - 1, 0.0};
    auto it = std::upper_bound(keys.begin(), keys.end(), frame,
                               [](double f, const Key& k) { return f < static_cast<double>(k.frame); });
    size_t i = static_cast<size_t>(it - keys.begin()) - 1;
    double f0 = keys[i].frame, f1 = keys[i + 1].frame;
    return {i, (frame - f0) / (f1 - f0)};
}

}  // namespace

Vec3d slerp_arrow(const Vec3d& a, const Vec3d& b, double s) {
    double la = norm(a), lb = norm(b);
    double len = la + (lb - la) * s;
    if (la == 0 && lb == 0) return {0, 0, 0};
    if (la == 0) return scaled(b, len / lb);
    if (lb == 0) return scaled(a, len / la);
    Vec3d ua = scaled(a, 1 / la), ub = scaled(b, 1 / lb);
    double c = std::clamp(dot(ua, ub), -1.0, 1.0);
    double omega = std::acos(c);
    if (omega < 1e-9) return scaled(ua, len);
    Vec3d dir;
    if (std::abs(M_PI - omega) < 1e-9) {
        // Opposite arrows: no unique great circle. Turn about the vertical (winds
        // turn horizontally), or about x when the arrows themselves are vertical.
        Vec3d axis{0, 1, 0};
        if (std::abs(ua[1]) > 0.999) axis = {1, 0, 0};
        double ad = dot(axis, ua);
        axis = {axis[0] - ad * ua[0], axis[1] - ad * ua[1], axis[2] - ad * ua[2]};
        // The in-plane perpendicular to ua.
        Vec3d q = cross(axis, ua);
        q = scaled(q, 1 / norm(q));
        double ang = M_PI * s;
        dir = {ua[0] * std::cos(ang) + q[0] * std::sin(ang), ua[1] * std::cos(ang) + q[1] * std::sin(ang),
               ua[2] * std::cos(ang) + q[2] * std::sin(ang)};
    } else {
        double so = std::sin(omega);
        double wa = std::sin((1 - s) * omega) / so, wb = std::sin(s * omega) / so;
        dir = {wa * ua[0] + wb * ub[0], wa * ua[1] + wb * ub[1], wa * ua[2] + wb * ub[2]};
    }
    return scaled(dir, len / norm(dir));
}

Vec3d force_arrow_at(const std::vector<ForceKey>& keys, double frame) {
    if (keys.empty()) return {0, 0, 0};
    auto [i, s] = locate(keys, frame);
    if (s == 0.0) return keys[i].arrow;
    return slerp_arrow(keys[i].arrow, keys[i + 1].arrow, s);
}

// ---- force field ----------------------------------------------------------------

ForceField::ForceField(std::vector<ForceDesc> forces) : m_forces(std::move(forces)) {}

void ForceField::weights(const Vec3d& position, std::vector<double>& w) const {
    w.assign(m_forces.size(), 0.0);
    double sum = 0;
    for (size_t k = 0; k < m_forces.size(); ++k) {
        const Vec3d& q = m_forces[k].position;
        double d = norm(sub(position, q));
        // Standing on an arrow: 1/d is infinite, so that arrow alone decides.
        if (d < 1e-9) {
            std::fill(w.begin(), w.end(), 0.0);
            w[k] = 1.0;
            return;
        }
        w[k] = 1.0 / d;
        sum += w[k];
    }
    for (double& x : w) x /= sum;
}

void ForceField::arrows_at(double frame, std::vector<Vec3d>& arrows) const {
    arrows.resize(m_forces.size());
    for (size_t k = 0; k < m_forces.size(); ++k) arrows[k] = force_arrow_at(m_forces[k].keys, frame);
}

Vec3d ForceField::combine(const std::vector<double>& w, const std::vector<Vec3d>& arrows) {
    Vec3d c{0, 0, 0};
    for (size_t k = 0; k < w.size(); ++k)
        for (int a = 0; a < 3; ++a) c[a] += w[k] * arrows[k][a];
    return c;
}

Vec3d ForceField::at(const Vec3d& position, double frame) const {
    std::vector<double> w;
    std::vector<Vec3d> arrows;
    weights(position, w);
    arrows_at(frame, arrows);
    return combine(w, arrows);
}

// ---- paths -------------------------------------------------------------------------

PathTrack::PathTrack(const PathDesc& path, double fps)
    : m_points(path.points), m_keys(path.speed), m_fps(fps), m_count(std::max(1, path.count)), m_loop(path.loop) {
    BL_CHECK(m_points.size() >= 2 && fps > 0);
    if (m_keys.empty()) m_keys.push_back(SpeedKey{});
    if (m_loop) m_points.push_back(m_points.front());
    m_cumul.assign(m_points.size(), 0.0);
    for (size_t i = 1; i < m_points.size(); ++i)
        m_cumul[i] =
            m_cumul[i - 1] + std::hypot(m_points[i][0] - m_points[i - 1][0], m_points[i][1] - m_points[i - 1][1]);
    m_length = m_cumul.back();
    m_spacing = path.spacing > 0 ? path.spacing : (m_loop ? m_length / m_count : m_length / (2.0 * m_count));
    // Distance at each key: speed is linear between keys, so each interval adds
    // a trapezoid; before the first key the first speed holds from frame 0.
    m_key_dist.assign(m_keys.size(), 0.0);
    m_key_dist[0] = std::max(0, m_keys[0].frame) * m_keys[0].speed / m_fps;
    for (size_t i = 1; i < m_keys.size(); ++i)
        m_key_dist[i] = m_key_dist[i - 1] +
                        0.5 * (m_keys[i - 1].speed + m_keys[i].speed) * (m_keys[i].frame - m_keys[i - 1].frame) / m_fps;
}

double PathTrack::speed_at(double frame) const {
    auto [i, s] = locate(m_keys, frame);
    if (s == 0.0) return m_keys[i].speed;
    return m_keys[i].speed + (m_keys[i + 1].speed - m_keys[i].speed) * s;
}

double PathTrack::distance_at(double frame) const {
    if (frame <= 0) return 0.0;
    const SpeedKey& first = m_keys.front();
    if (frame <= first.frame) return frame * first.speed / m_fps;
    const SpeedKey& last = m_keys.back();
    if (frame >= last.frame) return m_key_dist.back() + (frame - last.frame) * last.speed / m_fps;
    size_t i = locate(m_keys, frame).first;
    double df = frame - m_keys[i].frame;
    return m_key_dist[i] + 0.5 * (m_keys[i].speed + speed_at(frame)) * df / m_fps;
}

PathPose PathTrack::point_at(double s) const {
    if (m_loop && m_length > 0) {
        s = std::fmod(s, m_length);
        if (s < 0) s += m_length;
    }
    s = std::clamp(s, 0.0, m_length);
    // Segment i holds [cumul[i], cumul[i+1]); the end point belongs to the last one.
    size_t i = static_cast<size_t>(std::upper_bound(m_cumul.begin(), m_cumul.end(), s) - m_cumul.begin());
    i = std::clamp<size_t>(i, 1, m_points.size() - 1) - 1;
    const Vec2d& a = m_points[i];
    const Vec2d& b = m_points[i + 1];
    double seg = m_cumul[i + 1] - m_cumul[i];
    double f = seg > 0 ? (s - m_cumul[i]) / seg : 0.0;
    PathPose p;
    p.position = {a[0] + (b[0] - a[0]) * f, 0.0, a[1] + (b[1] - a[1]) * f};
    double hx = b[0] - a[0], hz = b[1] - a[1], hl = std::hypot(hx, hz);
    if (hl > 0) p.heading = {hx / hl, 0.0, hz / hl};
    p.yaw = std::atan2(-p.heading[2], p.heading[0]);
    p.arclength = s;
    return p;
}

PathPose PathTrack::pose(int k, double frame) const {
    BL_CHECK(k >= 0 && k < m_count);
    double d = distance_at(frame);
    double start = (m_count - 1 - k) * m_spacing;
    if (m_loop) {
        PathPose p = point_at(start + d);
        p.speed = speed_at(frame);
        return p;
    }
    double stop = std::max(0.0, m_length - k * m_spacing);
    start = std::min(start, stop);
    double s = start + d;
    bool stopped = s >= stop;
    PathPose p = point_at(stopped ? stop : s);
    p.stopped = stopped;
    p.speed = stopped ? 0.0 : speed_at(frame);
    return p;
}

// ---- camera ------------------------------------------------------------------------

std::vector<CameraPose> camera_pose_keys(const CameraDesc& camera) {
    CameraPose base;
    base.position = camera.position;
    base.look_at = camera.look_at;
    base.up = camera.up;
    base.fov_deg = camera.fov_deg;
    base.aperture_radius = 0.5 * camera.aperture;  // the scene file gives the lens diameter
    base.focus_distance = camera.focus_distance;
    if (camera.keys.empty()) return {base};
    std::vector<CameraPose> keys;
    keys.reserve(camera.keys.size());
    for (const CameraKey& k : camera.keys) {
        CameraPose p = base;
        p.time = k.frame;
        p.position = k.position;
        p.look_at = k.look_at;
        p.fov_deg = k.fov_deg;
        keys.push_back(p);
    }
    return keys;
}

CameraPose camera_at(const CameraDesc& camera, double frame) { return camera_pose_at(camera_pose_keys(camera), frame); }

}  // namespace synth
