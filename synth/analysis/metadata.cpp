#include "analysis/metadata.h"

#include <algorithm>
#include <cmath>

#include "base/error.h"

namespace synth {
namespace {

float length(const Vec3f& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

Vec3f scaled(const Vec3f& a, float s) { return {a[0] * s, a[1] * s, a[2] * s}; }

// Spherical interpolation of unit vectors u -> w at s in [0, 1].
Vec3f slerp(const Vec3f& u, const Vec3f& w, float s) {
    double dot = std::clamp(double(u[0]) * w[0] + double(u[1]) * w[1] + double(u[2]) * w[2], -1.0, 1.0);
    double omega = std::acos(dot);
    if (omega < 1e-6) return u;
    Vec3f axis_end = w;
    if (M_PI - omega < 1e-6) {
        // Opposite directions: the path is ambiguous; turn through the ground
        // plane (about y) when possible, else about x.
        Vec3f perp = std::abs(u[1]) < 0.99f ? Vec3f{-u[2], 0.0f, u[0]} : Vec3f{0.0f, -u[2], u[1]};
        perp = scaled(perp, 1.0f / length(perp));
        // Rotate u by s·π towards perp.
        double a = s * M_PI;
        return {float(std::cos(a) * u[0] + std::sin(a) * perp[0]), float(std::cos(a) * u[1] + std::sin(a) * perp[1]),
                float(std::cos(a) * u[2] + std::sin(a) * perp[2])};
    }
    double sw = std::sin(omega);
    double ka = std::sin((1 - s) * omega) / sw, kb = std::sin(s * omega) / sw;
    return {float(ka * u[0] + kb * axis_end[0]), float(ka * u[1] + kb * axis_end[1]),
            float(ka * u[2] + kb * axis_end[2])};
}

}  // namespace

SphericalArrow to_spherical(const Vec3f& a) {
    SphericalArrow c;
    c.tau = length(a);
    if (c.tau <= 0) return c;
    c.phi = std::atan2(a[2], a[0]);
    c.theta = std::acos(std::clamp(a[1] / c.tau, -1.0f, 1.0f));
    return c;
}

Vec3f from_spherical(const SphericalArrow& c) {
    float st = std::sin(c.theta);
    return {c.tau * st * std::cos(c.phi), c.tau * std::cos(c.theta), c.tau * st * std::sin(c.phi)};
}

std::vector<Vec3f> interpolate_metadata_keys(std::vector<MetadataKey> keys, int num_frames) {
    if (keys.empty()) return {};
    std::sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) { return a.frame < b.frame; });
    for (size_t i = 0; i < keys.size(); ++i) {
        const auto& k = keys[i];
        if (k.frame < 0 || k.frame >= num_frames)
            fail(Exit::data, FileLoc{}, "metadata key at frame ", k.frame, " outside 0..", num_frames - 1);
        if (i && keys[i - 1].frame == k.frame) fail(Exit::data, FileLoc{}, "two metadata keys at frame ", k.frame);
        float len = length(k.arrow);
        if (!std::isfinite(len) || len > 1.0f + 1e-4f)
            fail(Exit::data, FileLoc{}, "metadata key at frame ", k.frame, " has length ", len, ", expected <= 1");
    }
    std::vector<Vec3f> out(num_frames);
    size_t next = 0;
    for (int f = 0; f < num_frames; ++f) {
        while (next < keys.size() && keys[next].frame <= f) ++next;
        if (next == 0) {
            out[f] = keys.front().arrow;
        } else if (next == keys.size()) {
            out[f] = keys.back().arrow;
        } else {
            const auto &a = keys[next - 1], &b = keys[next];
            float s = float(f - a.frame) / float(b.frame - a.frame);
            float la = length(a.arrow), lb = length(b.arrow);
            float tau = (1 - s) * la + s * lb;
            // A zero arrow has no direction: take the other key's.
            Vec3f ua = la > 0 ? scaled(a.arrow, 1 / la) : (lb > 0 ? scaled(b.arrow, 1 / lb) : Vec3f{0, 0, 0});
            Vec3f ub = lb > 0 ? scaled(b.arrow, 1 / lb) : ua;
            out[f] = scaled(slerp(ua, ub, s), tau);
        }
    }
    return out;
}

std::vector<Vec3f> estimate_root_metadata(const MeshAnimation& anim, bool loops) {
    const int nf = anim.num_frames, nv = anim.num_vertices;
    if (nf < 2 || nv == 0) return {};
    std::vector<std::array<double, 2>> c(nf);
    for (int f = 0; f < nf; ++f) {
        double x = 0, z = 0;
        const float* p = anim.frame(f);
        for (int v = 0; v < nv; ++v) {
            x += p[size_t(v) * 3 + 0];
            z += p[size_t(v) * 3 + 2];
        }
        c[f] = {x / nv, z / nv};
    }
    std::vector<std::array<double, 2>> vel(nf);
    double max_speed = 0;
    for (int f = 0; f < nf; ++f) {
        int a = f - 1, b = f + 1;
        if (loops) {
            a = (a + nf) % nf;
            b = b % nf;
        } else {
            a = std::max(a, 0);
            b = std::min(b, nf - 1);
        }
        double span = loops ? 2.0 : double(b - a);
        vel[f] = {(c[b][0] - c[a][0]) / span, (c[b][1] - c[a][1]) / span};
        max_speed = std::max(max_speed, std::hypot(vel[f][0], vel[f][1]));
    }
    if (!(max_speed > 0)) return {};
    std::vector<Vec3f> out(nf);
    for (int f = 0; f < nf; ++f) out[f] = {float(vel[f][0] / max_speed), 0.0f, float(vel[f][1] / max_speed)};
    return out;
}

}  // namespace synth
