// Environment constraints (paper §5.2) evaluated in space and time: the force
// field ĉ(instance, t) for stationary templates and path following (desired
// position, heading, velocity arrow) for dynamic ones. Also the camera keys.
// Frames may be fractional (motion blur); before the first key and after the
// last one every keyed value holds.
#pragma once

#include <vector>

#include "base/camera_pose.h"
#include "scene/scene_desc.h"

namespace synth {

/// Arrow interpolation between a and b at s ∈ [0, 1]: length linear, direction
/// by slerp. A zero-length end takes the other end's direction; exactly opposite
/// directions turn through a fixed perpendicular (deterministic).
Vec3d slerp_arrow(const Vec3d& a, const Vec3d& b, double s);

/// The arrow of keyed force `keys` at `frame` (held outside the key range).
/// @param[in] keys  >= 1 keys, frames strictly increasing
Vec3d force_arrow_at(const std::vector<ForceKey>& keys, double frame);

/// The flow field of all [[force]] arrows: at a point, the inverse-distance
/// weighted mean ĉ = Σ a_k / d_k ÷ Σ 1 / d_k (|ĉ| <= 1); a point on an arrow's
/// position gets that arrow alone; no arrows gives zero.
class ForceField {
public:
    explicit ForceField(std::vector<ForceDesc> forces);

    int size() const { return static_cast<int>(m_forces.size()); }

    /// Normalised weights (sum 1) of the arrows at `position`: fixed per static
    /// instance, so callers compute them once.
    /// @param[out] w  #arrows weights
    void weights(const Vec3d& position, std::vector<double>& w) const;
    /// Every arrow at `frame`. @param[out] arrows  #arrows
    void arrows_at(double frame, std::vector<Vec3d>& arrows) const;
    /// ĉ from precomputed weights and arrows.
    static Vec3d combine(const std::vector<double>& w, const std::vector<Vec3d>& arrows);
    /// ĉ(position, frame) in one call (allocates; for tests and one-offs).
    Vec3d at(const Vec3d& position, double frame) const;

private:
    std::vector<ForceDesc> m_forces;
};

/// Where path instance k is at some time.
struct PathPose {
    Vec3d position = {0, 0, 0};  ///< on the ground (y = 0)
    Vec3d heading = {1, 0, 0};   ///< unit direction of travel (segment direction)
    double yaw = 0.0;            ///< radians: rotate_y(yaw) maps local +x onto heading
    double speed = 0.0;          ///< m/s (0 once stopped)
    double arclength = 0.0;      ///< metres from the first point, in [0, length]
    bool stopped = false;        ///< reached its stop point on an open path
};

/// A [[path]] prepared for evaluation. Instance k of count starts
/// (count−1−k)·spacing along the path (the leader k = 0 in front, the last at the
/// first point); all advance by the same distance d(t) = ∫ speed dt. Open paths:
/// instance k stops at length − k·spacing, so they queue instead of piling up.
/// Loops wrap around (the last point joins the first).
class PathTrack {
public:
    PathTrack(const PathDesc& path, double fps);

    double length() const { return m_length; }
    double spacing() const { return m_spacing; }
    int count() const { return m_count; }
    /// Speed (m/s) at `frame`: keys linear, held outside.
    double speed_at(double frame) const;
    /// Distance (m) every instance has moved from frame 0 to `frame` (0 for frame <= 0).
    double distance_at(double frame) const;
    /// Position and heading at arclength s (clamped to [0, length], wrapped on loops).
    PathPose point_at(double s) const;
    /// The pose of instance k (0 <= k < count) at `frame`.
    PathPose pose(int k, double frame) const;

private:
    std::vector<Vec2d> m_points;  // closed loops repeat the first point at the end
    std::vector<double> m_cumul;  // arclength at each point
    std::vector<SpeedKey> m_keys;
    std::vector<double> m_key_dist;  // distance travelled at each key frame
    double m_fps = 24.0;
    double m_length = 0.0;
    double m_spacing = 0.0;
    int m_count = 1;
    bool m_loop = false;
};

/// The scene file's camera as the keys of the one camera evaluation
/// (base/camera_pose.h): [camera] alone is one key; keyed fields (position,
/// look_at, fov) come from each key, the rest (up, lens) from [camera].
std::vector<CameraPose> camera_pose_keys(const CameraDesc& camera);

/// The camera at `frame`: camera_pose_at(camera_pose_keys(camera), frame).
CameraPose camera_at(const CameraDesc& camera, double frame);

}  // namespace synth
