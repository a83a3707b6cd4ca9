// Pipeline role: stage 3: walks each instance's motion graphs to meet its constraints;
// the result is the plan that export, compare and the renderer play back.
// Motion synthesis (paper §6): per instance and vertex group, a walk on the
// group's motion graph (its "layer") that covers the scene's frames, minimising
//   E = Σ_transitions D/d_step + α·Σ_t |c(s_t) − ĉ_t| + β·T
// (D/d_step: transition cost in natural frame steps; T: transition count;
// layered: plus, per frame, the seam stretch against the groups searched
// before, seam_coupling.cpp). Transitions are blended as long as keeps them
// under the pop bound (blend_fit.cpp); ones no blend smooths are not taken.
// Walk: initial section matched to ĉ, greedy walk, then the exact minimum of E
// over every walk from that start (a DP over source frame × piece age per
// output frame); layered, each group is searched again against all its
// neighbours until no walk changes. Incremental edits (and outputs too large
// for the exact DP) use repeated subsequence replacement (Schödl & Essa 2002)
// instead: a beam DP over windows of L frames with the ends held. Finally
// every instance is checked against its nearest duplicate for long repeats.
// The result is a Plan (plan.h): pieces of source frames, never baked vertices.
//
// This module knows nothing of the scene file or the graph builder: callers fill
// the plain structs below.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "base/synth_method.h"
#include "io/mesh_anim.h"
// RootPose, extract_root_motion, authored_heading, in_place_positions,
// root_advance: the root motion synthesis splits off a dynamic source.
#include "rootmotion/root_motion.h"
// Gait (facing, natural speed, stride per frame) and the curve a walker bends along.
#include "rootmotion/gait.h"
#include "rootmotion/path_curve.h"

namespace synth {

/// One directed edge of a layer. The natural successor p → p+1 has cost 0 and
/// blend 0; every other edge is a transition.
struct LayerEdge {
    int32_t to = 0;
    float cost = 0.0f;         ///< distance D(p → to), same units as Layer::frame_step_cost
    int32_t blend_frames = 0;  ///< B: frames the transition is blended over (0 = cut)
};

/// A motion graph over the source frames for one vertex group.
struct Layer {
    int num_frames = 0;                       ///< F (of the source clip)
    std::vector<std::vector<LayerEdge>> out;  ///< F lists; every alive node has >= 1 edge, to alive nodes
    std::vector<uint8_t> alive;               ///< F flags (empty = all alive)
    std::vector<int32_t> vertices;            ///< the group's vertices (ascending)
    float frame_step_cost = 1.0f;             ///< mean D of a natural step: the unit of D in E
    bool loops = false;                       ///< the clip is a loop (blend continuations wrap)
    std::vector<Vec3f> metadata;              ///< optional per-frame arrow of this group (empty = template's)
    /// False for a group that does not move (a flag's pole): it plays on, but its
    /// frames say nothing about the force, so it weighs nothing in E and metrics.
    bool responds = true;
};

/// Everything synthesis needs about one template: the facts analysis computed
/// once (layers, arrows, root motion, gait); no later stage recomputes them.
struct TemplateMotion {
    const MeshAnimation* anim = nullptr;  ///< source clip (positions F by N by 3, triangles)
    std::vector<Layer> layers;            ///< S per-group layers (method layered)
    Layer whole;                  ///< whole-mesh graph (methods traditional, naive); vertices may be empty = all
    std::vector<Vec3f> metadata;  ///< arrow c per source frame (F; empty = anim->metadata or zero)
    std::vector<int32_t> group_of_vertex;  ///< N entries in 0..S-1 (layered)
    bool dynamic = false;  ///< self-moving: root motion is split off (see RootPose, rootmotion/root_motion.h)
    /// Dynamic: the root track, in-place clip, heading and top speed (Analysis::root);
    /// not owned, must outlive every use, as `anim`.
    const RootMotion* root = nullptr;
    Gait gait;  ///< dynamic: facing, natural speed and stride (rootmotion/gait.h)
    /// Dynamic with ground contact: the in-place clip with its stance feet
    /// planted against gait.advance (plant_stance_feet), set with the gait;
    /// empty = the root motion's in-place clip as it is.
    std::vector<float> planted;

    /// The clip's bounding box over every frame (MeshAnimation::bounds), set
    /// once where the motion is built (the pipeline): it reads every frame
    /// (118 MB for bamboo2), and synthesis, metrics and the evaluator each need
    /// it. Unset: computed on each use.
    std::optional<std::array<Vec3f, 2>> clip_bounds;

    /// *root; a dynamic template without one is a caller's bug (Exit::internal).
    const RootMotion& root_motion() const;
    std::array<Vec3f, 2> bounds() const { return clip_bounds ? *clip_bounds : anim->bounds(); }
    /// The frames synthesis plays (F by N by 3): the in-place clip of a dynamic template, else the source's.
    const float* played_frames() const {
        if (!dynamic) return anim->positions.data();
        return planted.empty() ? root_motion().in_place.data() : planted.data();
    }
};

/// Stride-matched path following of one dynamic instance (scene/crowd plans it):
/// the walk is played on its own clock, and the body is bent along `curve`.
struct Locomotion {
    PathCurve curve;               ///< root space (world / instance scale)
    std::vector<float> clock;      ///< walk frame shown at each output frame (from 0, non-decreasing); empty = off
    std::vector<float> arclength;  ///< planned root arclength on `curve` per output frame (root space)
    float facing = 0.0f;           ///< heading of the in-place motion taken as forward (gait heading − yaw offset)
    int32_t phase = 0;             ///< source frame the walk starts at (neighbours differ)
    /// Stance feet planted: the root advances by the stride of the frames the
    /// walk actually shows (else it keeps `arclength`, as for a flyer).
    bool lock = true;
    /// The walk aims at the clip's own cycle (an in-place clip: speed is the clock's job).
    bool natural_target = true;
    bool operator==(const Locomotion&) const = default;
};

struct InstanceRequest {
    int template_index = 0;
    std::array<float, 2> ground_xz = {0.0f, 0.0f};  ///< world position: neighbour search only
    /// ĉ per output frame (|arrow| <= 1, template-local), or empty = zero. For a
    /// dynamic instance left empty while root_path is given, it is derived from
    /// the path's speed (see SynthesisOptions::speed_ref_mps).
    std::vector<Vec3f> target;
    /// Dynamic instances: desired root pose per output frame (empty = stay at the
    /// origin facing 0), sampled densely along its path: with foot_lock the plan
    /// moves along these samples (by arc length) at its own pace, meeting their
    /// timing at the end of every gait window. Ignored for stationary templates.
    std::vector<RootPose> root_path;
    Locomotion locomotion;  ///< dynamic path instances (clock empty = the root_path rules above)
    float scale = 1.0f;     ///< world / template-local units: metrics report in scene units
    uint64_t seed = 1;
};

struct SynthesisOptions {
    using Method = SynthMethod;  // base/synth_method.h
    int frames = 240;            ///< F̂: output frames
    float fps = 24.0f;           ///< output rate (speeds of root paths)
    Method method = Method::layered;
    /// Weight of Σ_t |c − ĉ| (arrows are unitless, |.| <= 1) against transitions
    /// costed in natural frame steps. 2: at 1 a clip whose transitions cost two
    /// steps each barely follows a turning wind (the three.js flag took 0.3
    /// transitions per 360 frames, 1.32 × the oracle's error); 2 is the least
    /// that keeps every wind row of scripts/quality within 1.3 ×, and 4 brings
    /// the pops to 1.95 (BENCHMARKS.md, "the default α").
    float alpha = 2.0f;
    float beta = 0.5f;  ///< cost of one transition, in natural frame steps
    /// Replacement attempts per group per 1,000 output frames (scaled to F̂): half
    /// sweep the output in order (stride >= L/2), half pick random windows.
    int iterations = 16;
    /// L: output frames one subsequence replacement spans (not the scene file's
    /// `window`, which is the transition cost's k: GraphOptions::window).
    int replace_span = 16;
    /// Nodes kept per step of the window DPs (incremental edits) and, at 4 ×,
    /// of the whole-output beam search where the exact search's parents would
    /// not fit (0 = exact window DPs).
    int beam = 16;
    /// Windows whose current cost is below this per frame (E units) are left alone.
    float good_enough = 0.02f;
    int overlap_run = 100;  ///< repeats this long with the nearest duplicate are re-synthesized
    /// Only pieces (runs of source frames without a transition) at least this
    /// long are compared with the nearest duplicate (the paper: 100, the scene
    /// file's default); 1 compares every frame (stricter than the paper).
    int overlap_piece = 1;
    int overlap_attempts = 3;  ///< re-syntheses per instance at most
    float repel = 0.5f;        ///< re-synthesis: cost per frame shared with the duplicate
    float seam_band = 0.15f;   ///< seam blend band, fraction of the bounding-box diagonal (0 = off)
    /// Frames a piece plays before the walk may jump again (1 = any): keeps a
    /// group from dithering between a few frames that match the force best.
    int min_piece = 8;
    float initial_window = 0.1f;  ///< initial section: windows of this fraction of F
    float speed_ref_mps = 0.0f;   ///< dynamic: speed of |arrow| = 1 (0 = the source's top root speed)
    /// Dynamic (layered, traditional): re-time each instance's root along its
    /// path so that it advances by what the source's root advanced in the frames
    /// the ground-contact group plays (scaled per gait window to keep the path's
    /// timing), so planted feet stay put. Off: the root follows the path's timing.
    bool foot_lock = true;

    bool operator==(const SynthesisOptions&) const = default;
};

/// Every field of SynthesisOptions once, in the order the plan encodes them,
/// with the scene-file key of [synthesis] that sets it ("" = none): the plan's
/// encoding and decoding (plan.cpp), and so the scene hash, and the pipeline's
/// copy from the scene file all walk this list; a new option is added here.
/// f(name, scene_key, field&) for SynthesisOptions or const SynthesisOptions.
template <typename Options, typename F>
void for_each_option(Options& o, F&& f) {
    f("frames", "", o.frames);  // [scene] frames
    f("fps", "", o.fps);        // [scene] fps
    f("method", "", o.method);  // [scene] method
    f("alpha", "alpha", o.alpha);
    f("beta", "beta", o.beta);
    f("iterations", "iterations", o.iterations);
    f("replace_span", "", o.replace_span);
    f("beam", "beam", o.beam);
    f("good_enough", "", o.good_enough);
    f("overlap_run", "overlap_run", o.overlap_run);
    f("overlap_piece", "overlap_piece", o.overlap_piece);
    f("overlap_attempts", "", o.overlap_attempts);
    f("repel", "", o.repel);
    f("seam_band", "seam_band", o.seam_band);
    f("initial_window", "initial_section", o.initial_window);
    f("speed_ref_mps", "", o.speed_ref_mps);
    f("foot_lock", "", o.foot_lock);
    f("min_piece", "min_piece", o.min_piece);
}

struct Plan;  // plan.h

/// Synthesize every instance. Parallel over instances; results depend only on
/// the inputs and seeds, never on the thread count.
/// @param[in] templates  the templates (layers, source clips)
/// @param[in] requests   one per instance
/// @param[in] options    see SynthesisOptions
/// @param[in] previous   a plan from the same templates, instances and options
///                       whose constraints may since have changed: instances
///                       with unchanged targets are kept, the others are
///                       re-optimised from their previous walks (nullptr = scratch)
Plan synthesize(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                const SynthesisOptions& options, const Plan* previous = nullptr);

/// The exact minimum of E (the energy synthesize() minimises, without the
/// neighbour repulsion) over every walk of group `group` that starts at source
/// frame `start` and covers options.frames output frames; a DP over (source
/// frame, output frame, piece age). energy is +inf when no walk exists or the
/// DP would need more than 128 MB (source frames × output frames × piece age).
struct WalkOptimum {
    std::vector<int32_t> walk;
    float energy = 0.0f;
};
WalkOptimum optimal_walk(const TemplateMotion& tm, int group, const std::vector<Vec3f>& target, int start,
                         const SynthesisOptions& options);
/// E of one group's walk under the same objective (a step the group's graph
/// does not hold costs β, as naive looping's wrap).
float walk_energy(const TemplateMotion& tm, int group, const std::vector<Vec3f>& target,
                  const std::vector<int32_t>& walk, const SynthesisOptions& options);
/// Whether the bound the search keeps a walk by, without its exact pass,
/// proves `walk` optimal: no walk of the group from walk[0] has a lower E.
bool walk_proven_optimal(const TemplateMotion& tm, int group, const std::vector<Vec3f>& target,
                         const std::vector<int32_t>& walk, const SynthesisOptions& options);

/// How far a plan's walks are from the exact optimum from the same starts:
/// gap = (E_plan − E_opt) / E_opt summed over the given instances and their
/// groups (weighted as in E; layered: with the seam cost against every other
/// group's final walk, as synthesis's second pass searched it). Naive plans
/// (no search) give an empty result, as do groups too large for the exact DP.
struct OptimalityGap {
    int instances = 0;
    float plan_energy = 0.0f, optimal_energy = 0.0f, gap = 0.0f;
};
OptimalityGap optimality_gap(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                             const Plan& plan, const std::vector<size_t>& instances);

/// Kovar's C¹ blend: weight of the outgoing (continuation) motion at blend
/// frame p of k: α(p) = 2s³ − 3s² + 1 with s = (p+1)/(k+1) (α(−1) = 1, α(k) = 0,
/// zero slope at both ends; every blend frame keeps some of the outgoing motion).
/// Both motions keep playing through the blend, so the output's position and
/// velocity are both continuous (a C¹ crossfade).
float blend_weight(int p, int k);

/// Bytes one synthesis worker holds for the exact whole-output search of a
/// group of `source_frames` over `output_frames` (its parents per output and
/// source frame, bounded: past the bound the beam search runs instead).
double search_scratch_bytes(int source_frames, int output_frames);

}  // namespace synth
