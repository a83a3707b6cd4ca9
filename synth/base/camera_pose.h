// The camera's keyed values and their one evaluation in time, shared by the
// scene side (compare's framing) and the renderer (camera rays, motion vectors).
// Here in base, not in scene/, so the render core evaluates render_scene.bin's
// camera without depending on the scene-file parser.
#pragma once

#include <array>
#include <vector>

namespace synth {

/// Every keyed value of the camera at `time` (frames): a key, or the camera
/// between keys. Right-handed world, y up.
struct CameraPose {
    double time = 0;
    std::array<double, 3> position{0, 0, -10};
    std::array<double, 3> look_at{0, 0, 0};
    std::array<double, 3> up{0, 1, 0};
    double fov_deg = 40;         ///< vertical field of view
    double aperture_radius = 0;  ///< lens radius in scene units (0 = pinhole)
    double focus_distance = 0;   ///< 0 = distance from position to look_at
};

/// The camera at `time` from keys sorted by time: linear between neighbours,
/// clamped at the ends; no keys = the default pose.
CameraPose camera_pose_at(const std::vector<CameraPose>& keys, double time);

}  // namespace synth
