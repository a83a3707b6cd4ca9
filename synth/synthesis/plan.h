// The playback plan: for every instance and group, the pieces of source frames
// with the transitions and blends between them. Its size grows with instances
// × transitions (dynamic instances add their root path), never with vertices.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "synthesis/synthesis.h"

namespace synth {

/// Piece::past_end: how a blend's outgoing motion goes on past the clip's
/// end (detail::continuation): with its last step, the clip played backwards,
/// or a looping layer's wrap.
inline constexpr int32_t PAST_END_CARRY_ON = 0, PAST_END_BACKWARDS = 1, PAST_END_LOOP_ON = 2;

/// Output frames [out_start, out_start + length) show source frames
/// src_start, src_start + 1, ... . A piece after the first is entered by a
/// transition from the previous piece's last frame p, blended over `blend`
/// frames: frame i < blend shows α(i)·X[p+1+i] + (1 − α(i))·X[src_start+i]
/// (X[p+1+i] past the clip's end as `past_end` says).
struct Piece {
    int32_t out_start = 0;
    int32_t src_start = 0;
    int32_t length = 0;
    /// <= length (the last piece: <= 65536, as the output's end may cut it
    /// short of its blend, whose weights still run over all `blend` frames);
    /// 0 for the first piece.
    int32_t blend = 0;
    int32_t past_end = PAST_END_CARRY_ON;  ///< int32: the plan file holds pieces as they lie in memory, no padding
    bool operator==(const Piece&) const = default;
};

struct GroupTrack {
    std::vector<Piece> pieces;  ///< cover 0..frames-1 (or the clock's walk frames) in order, without gaps
    bool operator==(const GroupTrack&) const = default;
};

struct InstancePlan {
    int32_t template_index = 0;
    std::array<float, 2> ground_xz = {0.0f, 0.0f};
    uint64_t seed = 0;
    std::vector<GroupTrack> groups;   ///< S (layered) or 1 (traditional, naive)
    std::vector<RootPose> root_path;  ///< dynamic: one per output frame (else empty)
    /// Stride-matched path instances (Locomotion): the walk frame per output
    /// frame, the root's arclength on `curve` per output frame and the heading
    /// of the in-place motion taken as forward. Empty clock: pieces are output frames.
    std::vector<float> clock;
    std::vector<float> arclength;
    PathCurve curve;
    float facing = 0.0f;
    /// Hash of the target per block of TARGET_BLOCK output frames (incremental edits).
    std::vector<uint64_t> target_hash;
    float energy_initial = 0.0f;      ///< E of the greedy initial walks (before beam search and hill climbing)
    float energy = 0.0f;              ///< E after it
    int32_t resyntheses = 0;          ///< neighbour-check re-syntheses it took
    bool operator==(const InstancePlan&) const = default;
};

inline constexpr int TARGET_BLOCK = 64;

struct Plan {
    /// 4: blend weights over k + 1 intervals (no blend frame is a cut) and blends
    /// fitted to the pop bound. 5: instances carry clock, arclength, curve, facing.
    /// 6: pieces carry past_end.
    static constexpr uint32_t VERSION = 6;
    std::string scene_hash;  ///< caller-given (stale-plan detection)
    SynthesisOptions options;
    std::vector<InstancePlan> instances;
    bool operator==(const Plan&) const = default;

    int frames() const { return options.frames; }
    /// Total pieces over all instances and groups.
    size_t num_pieces() const;
};

/// Source frame group `group` of `instance` shows at each output frame (the
/// blend target during blends): F̂ entries.
std::vector<int32_t> plan_walk(const Plan& plan, int instance, int group);

/// The options exactly as a plan stores them: what decides a plan's freshness
/// is hashed from this, so no option can be left out of the hash.
std::string encode_options(const SynthesisOptions& options);

/// Versioned little-endian binary ("BLPLAN", version, options, instances),
/// written atomically. Round trip is byte-identical.
std::string encode_plan(const Plan& plan);
Plan decode_plan(const std::string& bytes, const std::string& name = "plan");
void write_plan(const std::filesystem::path& path, const Plan& plan);
/// Throws Exit::no_input (missing), Exit::data (corrupt, wrong version).
Plan read_plan(const std::filesystem::path& path);

struct EvaluatorTemplate;

/// Vertex positions of any instance at any (fractional) output frame, in the
/// template's local space. Holds per-template precomputations (seam weights,
/// in-place motion of dynamic templates); cheap to query from many threads.
class PlanEvaluator {
public:
    PlanEvaluator(const std::vector<TemplateMotion>& templates, const Plan& plan);
    /// From what a template bank keeps (no analysis needed); `templates` must outlive it.
    PlanEvaluator(const std::vector<EvaluatorTemplate>& templates, const Plan& plan);

    /// @param[in]  t    output frame, fractional allowed (clamped to [0, F̂−1])
    /// @param[out] xyz  N by 3 floats of the instance's template
    void evaluate(int instance, float t, float* xyz) const;
    int num_vertices(int instance) const;

    /// Per vertex (N+1 offsets into seam_groups/seam_weights): the groups blended there.
    struct SeamWeights {
        std::vector<int32_t> offsets;
        std::vector<int32_t> groups;
        std::vector<float> weights;
    };
    const SeamWeights& seam_weights(int template_index) const;

    /// Source frames (and weights) one group shows at some time: its vertices
    /// are at sum_k weight[k] * frame[k] of local_frames.
    /// Up to 2 output frames (motion blur) × (a blend's continuation, up to 5
    /// terms, and the new piece).
    struct Mix {
        int n = 0;
        int32_t frame[12];
        float weight[12];
        void add(int32_t f, float w);
    };
    /// What evaluate blends at t: one Mix per group of the instance's template.
    void group_mixes(int instance, float t, Mix* mixes) const;
    /// Whether evaluate bends the instance along its path curve: its pose is then
    /// no rigid transform of shared geometry.
    bool bends(int instance) const { return m_curves[size_t(instance)] != nullptr; }
    /// The root pose evaluate applies at t (dynamic instances; false = none).
    bool root_pose_at(int instance, float t, float& x, float& z, float& heading) const;
    int num_groups(int template_index) const;
    int num_frames(int template_index) const;
    /// F by N by 3 frames the mixes index (the in-place motion of dynamic templates).
    const float* local_frames(int template_index) const;

    struct TemplateData;
    ~PlanEvaluator();
    PlanEvaluator(const PlanEvaluator&) = delete;
    PlanEvaluator& operator=(const PlanEvaluator&) = delete;

private:
    void init_walks();
    const Plan* m_plan;  // not owned: templates and plan must outlive the evaluator
    std::vector<std::unique_ptr<TemplateData>> m_data;
    // Clocked path instances: the curve lookups and the walk length, per instance.
    std::vector<std::unique_ptr<CurveSampler>> m_curves;
    std::vector<int32_t> m_walk_frames;
};

/// What the evaluator needs of one template: its local frames (the in-place
/// motion of dynamic templates), whether each group's layer loops, and the
/// seam weights (PlanEvaluator::seam_weights of an evaluator built from analysis).
struct EvaluatorTemplate {
    int num_vertices = 0, num_frames = 0, num_groups = 1;
    const float* frames = nullptr;  ///< F by N by 3
    std::vector<uint8_t> loops;     ///< per group
    PlanEvaluator::SeamWeights seams;
};

/// Seam weights for one template: per vertex, each group within `band`
/// metres along mesh edges (multi-source Dijkstra from every group), weighted
/// by 1 − 3s² + 2s³ with s = distance/band, normalised; at most 4 groups. A
/// group flagged still (`still`, per group; empty = none) lends its frames to
/// no other group's vertices: it shows the same pose whatever it plays, so its
/// frames would only replay its neighbours at other times. Its seams bound the
/// other bands: none crosses it, and one reaching towards its seam ends
/// half-way there (s = distance / min(band, half the way)), so the vertices
/// beside it show their own group alone.
PlanEvaluator::SeamWeights compute_seam_weights(const MeshAnimation& anim,
                                                const std::vector<int32_t>& group_of_vertex,
                                                int num_groups, float band,
                                                const std::vector<uint8_t>& still = {});

/// DESIGN.md "Metrics". Per-vertex metrics (acceleration, pops, seam stretch,
/// foot sliding) are averaged over an evenly spaced sample of at most
/// `max_sampled` instances; the others use every instance.
struct PlanMetrics {
    int sampled_instances = 0;
    float a_src = 0.0f;             ///< 99th percentile of the source's a_t (first sampled template)
    float pop_ratio = 0.0f;         ///< max over sampled instances of max_t a_t / a_src(template)
    float pop_ratio_mean = 0.0f;    ///< mean over sampled instances
    float pop_ratio_median = 0.0f;  ///< median over sampled instances
    float pop_fraction = 0.0f;      ///< fraction of sampled frames with a_t > 2·a_src
    float seam_stretch_mean = 0.0f; ///< mean over cross-group edges and frames of excess/rest length
    float seam_stretch_max = 0.0f;
    float constraint_error = 0.0f;  ///< mean over instances, frames (and groups, by vertex count) of |c − ĉ|
    float transitions_per_instance = 0.0f;  ///< summed over groups (a looping clip's wrap is no transition)
    int repetition_max = 0;         ///< longest shared run with the nearest same-template neighbour
    /// Longest shared run as the neighbour check counts it (frames inside pieces
    /// of at least options.overlap_piece frames); <= repetition_max.
    int repetition_checked_max = 0;
    int repetition_pairs_over = 0;  ///< instances whose checked run >= options.overlap_run
    float coverage = 0.0f;          ///< mean over templates and groups of the fraction of source frames shown
    /// Dynamic: mean horizontal speed of ground-contact vertices, in scene units
    /// (metres) per second: template-local motion times the instance scale.
    float foot_sliding_mps = 0.0f;
    float body_speed_mps = 0.0f;      ///< dynamic with contact: mean root speed, scene units per second
    float foot_sliding_ratio = 0.0f;  ///< foot_sliding_mps / body_speed_mps (0 without contact or motion)
    int64_t foot_contacts = 0;      ///< vertex-frames foot_sliding_mps averages (0: no contact found, no figure)
    float energy = 0.0f;            ///< mean E per instance
    int64_t pop_frames = 0;         ///< sampled frames with a_t > 2·a_src
    int64_t sampled_frames = 0;     ///< a_t values looked at (sampled instances × (F̂ − 2))
};

/// The instances compute_metrics samples for per-vertex metrics: at most
/// max_sampled, evenly spaced.
std::vector<size_t> sampled_instances(size_t instances, int max_sampled);

/// @param[out] tracks  optional: per sampled instance (sampled_instances order),
///                     a_t / a_src at each output frame (0 at the first and last)
PlanMetrics compute_metrics(const std::vector<TemplateMotion>& templates,
                            const std::vector<InstanceRequest>& requests, const Plan& plan,
                            int max_sampled = 64, std::vector<std::vector<float>>* tracks = nullptr);

/// The constraint error of the per-frame oracle: at every output frame the
/// source frame whose arrow is nearest ĉ, smoothness ignored; averaged as PlanMetrics::constraint_error.
float oracle_constraint_error(const std::vector<TemplateMotion>& templates,
                              const std::vector<InstanceRequest>& requests, const SynthesisOptions& options);

/// a_t at the middle of three frames of N by 3 floats: RMS over vertices of
/// ‖next − 2 cur + prev‖ (DESIGN.md "acceleration").
float frame_acceleration(const float* prev, const float* cur, const float* next, int num_vertices);
/// a_t for t = 1..n−2 of an animation given as n frames of N by 3 floats.
std::vector<float> acceleration_track(const float* frames, int n, int num_vertices);
/// 99th percentile of a_t over a clip.
float source_acceleration(const MeshAnimation& anim);
/// a_src of a template: source_acceleration of its clip, of the in-place
/// motion for dynamic templates (as synthesis plays them).
float natural_acceleration(const TemplateMotion& motion);
/// Whether entering source frame q after p is the clip's own step (p + 1, or
/// the wrap of a looping layer).
inline bool natural_step(const Layer& layer, int p, int q) {
    return q == p + 1 || (layer.loops && p == layer.num_frames - 1 && q == 0);
}

/// Longest run of output frames in which instances a and b show the same
/// source frame in every group (0 when their templates or group counts differ).
int shared_run(const Plan& plan, int a, int b);

/// The run the neighbour check measures: like shared_run, but only output
/// frames that lie, in every group, inside a piece of instance a at least
/// `min_piece` frames long count. A piece here is a run of source frames without
/// a transition: in a looping layer the step from the last frame to frame 0
/// continues it. min_piece <= 1 gives shared_run.
int shared_run(const std::vector<TemplateMotion>& templates, const Plan& plan, int a, int b, int min_piece);

/// Per instance: the nearest other instance of the same template by ground_xz
/// (uniform grid; ties to the lower index), −1 when alone.
std::vector<int32_t> nearest_neighbours(const Plan& plan);

}  // namespace synth
