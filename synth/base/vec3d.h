// Double-precision 3-vectors as plain arrays: the arithmetic the scene side
// (force arrows, constraints) and the camera keys share. Here in base so the
// render core uses the same helpers without depending on the scene parser.
#pragma once

#include <array>
#include <cmath>

namespace synth {

using Vec3d = std::array<double, 3>;  ///< a point or arrow in space: (x, y, z), y up

inline Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3d scaled(const Vec3d& v, double s) { return {v[0] * s, v[1] * s, v[2] * s}; }
inline double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3d cross(const Vec3d& a, const Vec3d& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3d& v) { return std::sqrt(dot(v, v)); }
/// v / |v| (v must not be zero).
inline Vec3d unit(const Vec3d& v) {
    const double l = norm(v);
    return {v[0] / l, v[1] / l, v[2] / l};
}

}  // namespace synth
