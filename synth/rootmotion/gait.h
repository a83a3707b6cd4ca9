// Gait of a dynamic source, read from the motion itself: which way the body
// faces, how fast it walks, how far each source frame carries it and how big
// the body is on the ground. An in-place cycle says this through its stance
// feet: vertices on the ground, momentarily still relative to each other,
// slide backward at the walking speed. A clip that travels says it through its
// root motion, which wins where present.
#pragma once

#include <vector>

#include "io/mesh_anim.h"
#include "rootmotion/root_motion.h"

namespace synth {

struct Gait {
    /// Ground contact found (stance feet, or a travelling root): foot lock and
    /// the sliding metric apply. False for a flyer or a clip that never steps.
    bool contact = false;
    bool from_root_motion = false;  ///< facing and speed came from the clip's own travel
    /// Facing of the in-place motion (in_place_positions), RootPose convention:
    /// forward = (cos h, 0, −sin h).
    float heading = 0.0f;
    /// Ground speed the clip walks at as authored, source units per second (0 without contact).
    float natural_speed = 0.0f;
    /// Per source frame f: ground distance the body advances from f − 1 to f
    /// (source units, >= 0); entry 0 is the wrap step. Sums to one clip's stride.
    std::vector<float> advance;
    /// A flyer: its gait was estimated and found no ground contact, so it has
    /// no feet to lock or slide (a clip whose gait was never estimated is not one).
    bool flies() const { return !contact && !advance.empty(); }
    /// Frames with stance feet seen (fraction of F): how well the estimate is supported.
    float support = 0.0f;
    /// Lowest point of the in-place motion (y, source units).
    float ground = 0.0f;
    /// Extent of the in-place body over all frames along forward (back, front)
    /// and across it (right, left), source units, about the root.
    float back = 0.0f, front = 0.0f, right = 0.0f, left = 0.0f;

    float length() const { return front - back; }
    float width() const { return left - right; }
};

/// Whether a clip walks: `detect` reads it from the motion (stance feet that
/// move with the ground), `walk` and `fly` are the scene's word for it
/// (template key `locomotion`).
enum class GaitMode { detect, walk, fly };

/// Facing, natural speed, per-frame advance and ground extents of a dynamic
/// source, from its root motion as analysis computed it (Analysis::root).
/// `walk` keeps the stance feet found even where the detection says no ground
/// contact (none found: still none); `fly` ignores them.
Gait estimate_gait(const MeshAnimation& anim, const RootMotion& root, GaitMode mode = GaitMode::detect);
/// For a clip without an analysis: estimate_gait(anim, compute_root_motion(anim)).
Gait estimate_gait(const MeshAnimation& anim);

/// The same with the scene's overrides applied: `forward` (x, z of a template-
/// local direction, zero = keep the estimate) and `natural_speed` (source units
/// per second, <= 0 = keep). A new speed rescales `advance`; a new forward
/// recomputes the extents.
Gait estimate_gait(const MeshAnimation& anim, const RootMotion& root, const float forward_xz[2], float natural_speed,
                   GaitMode mode = GaitMode::detect);

/// Plants the stance feet of a walker's in-place motion X (F by N by 3, as
/// in_place_positions gives it): while a vertex touches the ground in two
/// frames running, its ground-plane step becomes exactly the body's advance
/// backward (no sideways drift), so with the root moving by `advance` it stands
/// still in the world. The correction is centred over each contact (the foot
/// stays where the clip puts it on average), fades out over two frames either
/// side, and carries over to the leg above with a weight falling off with
/// distance, so the mesh bends rather than tears. Returns the largest
/// correction (source units). No-op without ground contact.
float plant_stance_feet(const Gait& gait, std::vector<float>& X, int F, int N);

}  // namespace synth
