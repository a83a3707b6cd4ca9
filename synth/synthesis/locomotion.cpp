// Stride-matched path following (Locomotion): the clocked walk's length and
// target, the planted-feet arclength and the root poses on the curve.
#include <algorithm>
#include <cmath>

#include "synthesis/internal.h"

namespace synth::detail {

int clocked_walk_length(const Locomotion& loco, int frames) {
    float last = loco.clock.empty() ? 0.0f : loco.clock.back();
    return std::max(frames, int(std::floor(last)) + 2);
}

std::vector<Vec3f> clocked_target(const Locomotion& loco, const std::vector<Vec3f>& target, int walk_frames) {
    std::vector<Vec3f> out(size_t(walk_frames), Vec3f{0, 0, 0});
    if (target.empty()) return out;
    size_t t = 0;
    for (int j = 0; j < walk_frames; ++j) {
        while (t + 1 < loco.clock.size() && loco.clock[t] < float(j)) ++t;
        out[size_t(j)] = target[std::min(t, target.size() - 1)];
    }
    return out;
}

std::vector<float> walked_arclength(const Locomotion& loco, const std::vector<int32_t>& walk,
                                    const std::vector<float>& advance) {
    std::vector<float> s = loco.arclength;
    if (walk.empty() || advance.empty() || loco.clock.empty() || s.size() != loco.clock.size()) return s;
    // Stride done by walk frame j: the advance into each frame shown since the first.
    std::vector<double> D(walk.size(), 0.0);
    for (size_t j = 1; j < walk.size(); ++j)
        D[j] = D[j - 1] + double(advance[size_t(std::clamp<int32_t>(walk[j], 0, int32_t(advance.size()) - 1))]);
    auto at = [&](float u) {
        u = std::clamp(u, 0.0f, float(walk.size() - 1));
        size_t a = size_t(std::floor(u));
        size_t b = std::min(a + 1, walk.size() - 1);
        double f = double(u) - double(a);
        return D[a] + f * (D[b] - D[a]);
    };
    const double s0 = loco.arclength[0], d0 = at(loco.clock[0]);
    for (size_t t = 0; t < s.size(); ++t) s[t] = float(s0 + at(loco.clock[t]) - d0);
    return s;
}

std::vector<RootPose> curve_root_path(const PathCurve& curve, const std::vector<float>& arclength, float facing) {
    CurveSampler c(curve);
    std::vector<RootPose> out(arclength.size());
    for (size_t t = 0; t < arclength.size(); ++t) {
        auto p = c.position(arclength[t]);
        float h = float(c.heading(arclength[t])) - facing;
        // Continuous headings: consumers interpolate between frames.
        if (t > 0) h = out[t - 1].heading + std::remainder(h - out[t - 1].heading, 2.0f * float(M_PI));
        out[t] = {float(p[0]), float(p[2]), h};
    }
    return out;
}

}  // namespace synth::detail
