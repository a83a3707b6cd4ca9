#include "base/camera_pose.h"

#include <algorithm>

namespace synth {

CameraPose camera_pose_at(const std::vector<CameraPose>& keys, double time) {
    if (keys.empty()) return CameraPose{time};
    CameraPose p;
    if (time <= keys.front().time) {
        p = keys.front();
    } else if (time >= keys.back().time) {
        p = keys.back();
    } else {
        auto it =
            std::upper_bound(keys.begin(), keys.end(), time, [](double t, const CameraPose& k) { return t < k.time; });
        const CameraPose& b = *it;
        const CameraPose& a = *(it - 1);
        // Equal times cannot reach here (time < b.time and time >= a.time), the guard keeps s finite.
        const double s = (time - a.time) / std::max(1e-12, b.time - a.time);
        auto mix = [s](double x, double y) { return x + (y - x) * s; };
        for (int i = 0; i < 3; ++i) {
            p.position[i] = mix(a.position[i], b.position[i]);
            p.look_at[i] = mix(a.look_at[i], b.look_at[i]);
            p.up[i] = mix(a.up[i], b.up[i]);
        }
        p.fov_deg = mix(a.fov_deg, b.fov_deg);
        p.aperture_radius = mix(a.aperture_radius, b.aperture_radius);
        p.focus_distance = mix(a.focus_distance, b.focus_distance);
    }
    p.time = time;
    return p;
}

}  // namespace synth
