// Internal helpers of the sample generators: small vector maths, a portable
// RNG (std:: distributions differ across standard libraries, so we never use
// them), smooth 1-D noise and the drifting, gusting wind both plants share.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include <utility>
#include <vector>
#include "base/random.h"

#include "sample/samples.h"

namespace synth::sample {

struct V3 {
    double x = 0, y = 0, z = 0;
    V3 operator+(const V3& o) const { return {x + o.x, y + o.y, z + o.z}; }
    V3 operator-(const V3& o) const { return {x - o.x, y - o.y, z - o.z}; }
    V3 operator*(double s) const { return {x * s, y * s, z * s}; }
    V3 operator-() const { return {-x, -y, -z}; }
    V3& operator+=(const V3& o) {
        x += o.x;
        y += o.y;
        z += o.z;
        return *this;
    }
    V3& operator-=(const V3& o) {
        x -= o.x;
        y -= o.y;
        z -= o.z;
        return *this;
    }
};
inline double dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(const V3& a, const V3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(const V3& a) { return std::sqrt(dot(a, a)); }
inline V3 normalized(const V3& a) {
    double l = length(a);
    return l > 1e-12 ? a * (1.0 / l) : V3{0, 0, 0};
}

/// Row-major 3x3 rotation; columns are the frame's axes in world space.
struct M3 {
    double m[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    V3 operator*(const V3& v) const {
        return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
                m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
    }
    M3 operator*(const M3& o) const {
        M3 r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) r.m[i][j] = m[i][0] * o.m[0][j] + m[i][1] * o.m[1][j] + m[i][2] * o.m[2][j];
        return r;
    }
    M3 transposed() const {
        M3 r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) r.m[i][j] = m[j][i];
        return r;
    }
};
/// Rotation by the rotation vector w (axis * angle), Rodrigues' formula.
M3 rotation(const V3& w);
M3 rot_x(double a);
M3 rot_y(double a);
M3 rot_z(double a);

/// The project generator (base/random.h).
using Rng = SplitMix64;

/// Derive an independent stream seed from (seed, purpose), on base/random.h's mix64.
uint64_t sample_seed(uint64_t seed, uint64_t purpose);

/// Smooth value noise in [-1, 1]: random knots every `period_s`, Catmull-Rom between.
class SmoothNoise {
public:
    SmoothNoise(uint64_t seed, double period_s, double duration_s);
    double operator()(double t) const;

private:
    double m_period;
    std::vector<double> m_knots;
};

/// Horizontal wind whose heading and speed drift over the clip, with gusts.
class Wind {
public:
    struct Params {
        double heading_rad = 0;      ///< mean direction, angle from +x towards +z
        double heading_swing = 0.7;  ///< drift amplitude (rad)
        double speed_mps = 4.0;      ///< mean speed
        double speed_swing = 1.5;    ///< drift amplitude of the speed
        double gust_mps = 3.5;       ///< typical extra speed of a gust
        double gust_every_s = 3.0;   ///< mean time between gusts
        double min_mps = 0.4;
    };
    Wind(uint64_t seed, const Params& p, double t_begin, double t_end);
    /// Wind velocity (m/s, y = 0) at time t.
    V3 at(double t) const;
    double speed(double t) const;
    double heading(double t) const;

private:
    Params m_p;
    SmoothNoise m_speed_noise, m_heading_noise;
    struct Gust {
        double t0, duration, amp, veer;
    };
    std::vector<Gust> m_gusts;
};

/// Fill anim.metadata with arrow(f) / max |arrow|; returns the max length.
double set_normalized_metadata(MeshAnimation& anim, const std::vector<V3>& arrows);

inline void put(float* dst, const V3& p) {
    dst[0] = float(p.x);
    dst[1] = float(p.y);
    dst[2] = float(p.z);
}

// Generators (one file each).
SampleDetails make_flag(const SampleOptions& o);
SampleDetails make_bamboo(const SampleOptions& o);
SampleDetails make_dove(const SampleOptions& o);
SampleDetails make_composite(const SampleOptions& o);
SampleDetails make_quadruped(const SampleOptions& o);

}  // namespace synth::sample

namespace synth::sample {

/// Collects rest-pose vertices and triangles; triangles are oriented to face
/// away from a given centre, so primitives need no hand-checked winding.
struct MeshBuilder {
    std::vector<V3> rest;
    std::vector<std::array<int32_t, 3>> tris;
    int add(const V3& p) {
        rest.push_back(p);
        return int(rest.size()) - 1;
    }
    void tri_facing_away(int a, int b, int c, const V3& centre) {
        V3 n = cross(rest[b] - rest[a], rest[c] - rest[a]);
        V3 mid = (rest[a] + rest[b] + rest[c]) * (1.0 / 3.0);
        if (dot(n, mid - centre) < 0) std::swap(b, c);
        tris.push_back({a, b, c});
    }
    /// Orient so the normal points along `dir`.
    void tri_facing(int a, int b, int c, const V3& dir) {
        V3 n = cross(rest[b] - rest[a], rest[c] - rest[a]);
        if (dot(n, dir) < 0) std::swap(b, c);
        tris.push_back({a, b, c});
    }
};

}  // namespace synth::sample
