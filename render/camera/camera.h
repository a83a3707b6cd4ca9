// Pipeline role: used by render stages 2 and 3: the camera at any time from the scene's
// keys, for camera rays and motion vectors.
// Keyframed pinhole / thin-lens camera. Image y runs down, x right; right-handed
// world (right = forward x up).
#pragma once

#include <string>
#include <vector>

#include "base/camera_pose.h"
#include "util/vec.h"

namespace render {

/// One camera key: the scene's keyed values (base/camera_pose.h), in double;
/// time in frames. Keys are interpolated by synth::camera_pose_at, the camera
/// evaluation the scene side (compare's framing) uses too.
using CameraKey = synth::CameraPose;
/// A key's point or direction from a render vector.
inline std::array<double, 3> key_point(Vec3 v) { return {v.x, v.y, v.z}; }

struct CameraDesc {
    std::vector<CameraKey> keys;  ///< sorted by time; empty = the default key
    /// Shutter interval in frames relative to the frame time, e.g. [-0.25, 0.25].
    float shutter_open = 0, shutter_close = 0;
};

/// The camera at one instant, ready to generate rays.
struct CameraState {
    Vec3 position, forward, right, up;
    float tan_half_fov = 0.36f;
    float aperture_radius = 0;
    float focus_distance = 1;
};

/// Ray-ready basis and lens of one pose (rounded to float, the renderer's precision).
CameraState camera_state(const CameraKey& pose);
/// camera_state(synth::camera_pose_at(desc.keys, time)).
CameraState evaluate_camera(const CameraDesc& desc, double time);

/// "" when the camera at `time` can make valid rays, else what is wrong
/// ("look_at equals position", ...): keys that are each fine can meet between.
std::string camera_problem_at(const CameraDesc& desc, double time);

/// "" when every key and the shutter are usable numbers, else what is wrong
/// (a key's non-finite or huge position, a field of view outside (0, 180), ...).
std::string camera_desc_problem(const CameraDesc& desc);

/// Primary ray through film point (fx, fy) in pixels of a width by height image,
/// lens sample (lu, lv) in [0,1)^2. Direction is normalized.
void camera_ray(const CameraState& cam, int width, int height, float fx, float fy, float lu, float lv, Vec3& origin,
                Vec3& dir);

/// Project a world point to film pixels; returns false if behind the camera.
bool camera_project(const CameraState& cam, int width, int height, Vec3 p, float& fx, float& fy);

/// Depth along the view axis.
inline float camera_depth(const CameraState& cam, Vec3 p) { return dot(p - cam.position, cam.forward); }

/// World to camera as OpenEXR's worldToCamera defines it: left-handed, x right,
/// y up, +z the viewing direction (points in front have z > 0).
Mat4 world_to_camera(const CameraState& cam);
/// World to NDC as OpenEXR's worldToNDC defines it: after the divide by w (= view
/// depth), (0,0) is the image's upper-left corner and (1,1) its lower right
/// (y down); z becomes 1 / depth, so the matrix is invertible.
Mat4 world_to_ndc(const CameraState& cam, int width, int height);

}  // namespace render
