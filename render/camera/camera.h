// Pipeline role: used by render stages 2 and 3: the camera at any time from the scene's
// keys, for camera rays and motion vectors.
// Keyframed pinhole / thin-lens camera. Image y runs down, x right; right-handed
// world (right = forward x up).
#pragma once

#include <string>
#include <vector>

#include "util/vec.h"

namespace render {

/// One camera key; keys are interpolated linearly in time (frames).
struct CameraKey {
    double time = 0;            ///< frame number of the key
    Vec3 position{0, 0, -10};
    Vec3 look_at{0, 0, 0};
    Vec3 up{0, 1, 0};
    float fov_deg = 40;          ///< vertical field of view
    float aperture_radius = 0;   ///< lens radius in scene units (0 = pinhole)
    float focus_distance = 0;    ///< 0 = distance from position to look_at
};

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

/// The key at `time`: keys interpolated linearly, clamped at the ends.
CameraKey camera_key_at(const CameraDesc& desc, double time);
CameraState evaluate_camera(const CameraDesc& desc, double time);

/// "" when the camera at `time` can make valid rays, else what is wrong
/// ("look_at equals position", ...): keys that are each fine can meet between.
std::string camera_problem_at(const CameraDesc& desc, double time);

/// "" when every key and the shutter are usable numbers, else what is wrong
/// (a key's non-finite or huge position, a field of view outside (0, 180), ...).
std::string camera_desc_problem(const CameraDesc& desc);

/// Primary ray through film point (fx, fy) in pixels of a width by height image,
/// lens sample (lu, lv) in [0,1)^2. Direction is normalized.
void camera_ray(const CameraState& cam, int width, int height, float fx, float fy, float lu,
                float lv, Vec3& origin, Vec3& dir);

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
