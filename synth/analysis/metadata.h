// Per-frame metadata c_i = (τ, φ, θ) (paper §4.2): the strength and direction
// of the force (stationary objects: wind, flow) or of the self-motion (dynamic
// objects: speed and heading) that goes with each source frame.
//
// Backlot stores c_i as an arrow a_i = τ·direction, |a_i| ≤ 1, in the source's
// space, y up (MeshAnimation::metadata uses the same form). The spherical form:
//   τ = |a|, φ = atan2(a_z, a_x) (azimuth on the ground plane, from +x towards +z),
//   θ = acos(a_y / τ) (polar angle from +y; π/2 = horizontal).
#pragma once

#include <vector>

#include "io/mesh_anim.h"

namespace synth {

struct SphericalArrow {
    float tau = 0, phi = 0, theta = 0;
};
SphericalArrow to_spherical(const Vec3f& arrow);
Vec3f from_spherical(const SphericalArrow& c);

/// A user annotation: the arrow at one frame (scene file or sidecar keyframes).
struct MetadataKey {
    int frame = 0;
    Vec3f arrow{0, 0, 0};
};

/// Arrows for all `num_frames` frames from keys at some of them: strength
/// interpolated linearly, direction by slerp; held constant before the first
/// and after the last key. Throws Exit::data for a key outside [0, F), two keys
/// on one frame, or an arrow longer than 1. Empty keys give an empty result.
std::vector<Vec3f> interpolate_metadata_keys(std::vector<MetadataKey> keys, int num_frames);

/// Self-motion of a dynamic object from its root: the centroid's ground-plane
/// (x, z) velocity per frame (central differences; wrapping when `loops`),
/// divided by the clip's largest such speed, so |a| ≤ 1 and the fastest frame
/// has |a| = 1. Empty when the centroid never moves.
std::vector<Vec3f> estimate_root_metadata(const MeshAnimation& anim, bool loops);

}  // namespace synth
