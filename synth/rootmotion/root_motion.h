// Pipeline role: stage 1 (analysis), per dynamic template: its root track and heading (the gait
// is read from them as the scene is prepared) and the in-place motion the graphs work in.
// Root motion of a self-moving (dynamic) source: the ground-plane track and
// heading of its body, and the in-place motion that remains once both are
// taken out. Synthesis plays the in-place motion and puts a path back in; the
// motion graphs compare frames in the same in-place space, so this module sits
// below both (it knows nothing of graphs or plans).
#pragma once

#include <vector>

#include "io/mesh_anim.h"

namespace synth {

/// Pose of a dynamic instance's root on the ground, in the instance's local
/// frame (the caller's instance transform maps it to the world).
struct RootPose {
    float x = 0.0f, z = 0.0f;  ///< metres
    float heading = 0.0f;      ///< radians about +y (R_y: local +x goes to (cos h, 0, −sin h)); 0 = as authored
    bool operator==(const RootPose&) const = default;
};

/// Root track of a source clip, per frame: the ground-plane centroid and the
/// heading. The heading's changes are the yaw of the body's steadiest half of
/// the vertices (those whose distance to the centroid varies least: the torso,
/// not the swinging limbs), fitted against frame 0 (2-D Kabsch, unwrapped); its
/// offset makes the heading point along the travel as seen from the body (the
/// sum of the centroid's steps turned into the body's frame), so a walk that
/// turns has the heading of its tangent and a creature walking sideways (a
/// crab) heads where it goes. A clip played in place (its centroid sways by at most
/// a tenth of its ground size) keeps one fixed root: its mean centroid, heading 0.
std::vector<RootPose> extract_root_motion(const MeshAnimation& anim);

/// The heading a dynamic source's in-place motion faces: the mean of its
/// (unwrapped) per-frame headings. For a straight walk, its direction of travel.
float authored_heading(const std::vector<RootPose>& root);

/// In-place motion of a dynamic source (F by N by 3): each frame minus its
/// root's ground-plane translation, turned about the root by
/// −(heading − authored_heading), so that every frame faces the authored
/// heading and a root pose of heading 0 shows the clip as authored.
std::vector<float> in_place_positions(const MeshAnimation& anim, const std::vector<RootPose>& root);

/// in_place_positions(anim, extract_root_motion(anim)).
std::vector<float> in_place_positions(const MeshAnimation& anim);

/// Everything later stages read about a source's root, computed once
/// (analysis; its cache keeps `track`) and never again: synthesis, the
/// evaluator, the metrics, the gait and the pipeline all take it from here.
struct RootMotion {
    std::vector<RootPose> track;  ///< per source frame (extract_root_motion)
    std::vector<float> in_place;  ///< F by N by 3: in_place_positions(anim, track)
    float heading = 0.0f;         ///< authored_heading(track): the heading the in-place motion faces
    float top_speed = 0.0f;       ///< fastest ground speed of the root over one frame step, units per second
    std::vector<float> advance;   ///< root_advance(track)
    bool empty() const { return track.empty(); }
};

/// The root motion of `anim` from a track already extracted (a cache hit).
RootMotion root_motion_from_track(const MeshAnimation& anim, std::vector<RootPose> track);
/// root_motion_from_track(anim, extract_root_motion(anim)).
RootMotion compute_root_motion(const MeshAnimation& anim);

/// Ground distance the root of a dynamic source advances into each frame f
/// from f − 1 (metres, the step's component along the heading, >= 0); entry 0
/// is the wrap step F−1 → 0 (a loop) estimated from its neighbours.
std::vector<float> root_advance(const std::vector<RootPose>& root);

}  // namespace synth
