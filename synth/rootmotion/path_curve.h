// The curve a path instance's body follows. A walker is bent along its path
// (each vertex keeps its offset along and across the body's forward axis, the
// along-offset measured on the curve), so a foot planted at curve arclength
// s + a stays where it is while the root advances and the foot's in-place
// offset a shrinks at the same pace — on a bend as on a straight.
#pragma once

#include <array>
#include <vector>

namespace synth {

struct PathCurve {
    /// Polyline in the instance's root space (world / instance scale), y = height;
    /// a loop repeats its first point at the end. Empty = no curve.
    std::vector<std::array<float, 3>> points;
    bool loop = false;
    /// Half the arclength over which the tangent is averaged (corners turn over
    /// 2·smooth instead of at once).
    float smooth = 0.0f;
    bool operator==(const PathCurve&) const = default;
};

/// Lookups on a PathCurve: position and smoothed tangent at any arclength
/// (loops wrap; open ends continue straight).
class CurveSampler {
public:
    explicit CurveSampler(const PathCurve& curve);
    double length() const { return m_length; }
    bool empty() const { return m_pts.size() < 2; }
    /// Position (x, y, z) at arclength s: the polyline averaged over
    /// [s − smooth, s + smooth], so its corners are rounded (a body bent along
    /// it turns its vertices' velocities gradually, not at once at each
    /// point). Straight stretches and open ends are unchanged.
    std::array<double, 3> position(double s) const;
    /// Unit tangent (x, z) averaged over [s − smooth, s + smooth]: the
    /// direction in which position(s) moves.
    std::array<double, 2> tangent(double s) const;
    /// RootPose heading of the tangent at s (tangent = (cos h, −sin h)).
    double heading(double s) const;

private:
    /// The polyline itself at arclength s (loops wrap; open ends continue straight, heights held).
    std::array<double, 3> on_polyline(double s) const;
    std::vector<std::array<double, 3>> m_pts;
    std::vector<double> m_cum;
    double m_length = 0.0, m_smooth = 0.0;
    bool m_loop = false;
};

}  // namespace synth
