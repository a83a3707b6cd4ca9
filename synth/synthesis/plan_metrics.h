// Measuring a plan (DESIGN.md "Metrics"): constraint error, transitions,
// accelerations and pops, seam stretch, foot sliding, overlap with neighbours.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "synthesis/plan_format.h"

namespace synth {

/// DESIGN.md "Metrics". Per-vertex metrics (acceleration, pops, seam stretch,
/// foot sliding) are averaged over an evenly spaced sample of at most
/// `max_sampled` instances; the others use every instance.
struct PlanMetrics {
    int sampled_instances = 0;
    float a_src = 0.0f;              ///< 99th percentile of the source's a_t (first sampled template)
    float pop_ratio = 0.0f;          ///< max over sampled instances of max_t a_t / a_src(template)
    float pop_ratio_mean = 0.0f;     ///< mean over sampled instances
    float pop_ratio_median = 0.0f;   ///< median over sampled instances
    float pop_fraction = 0.0f;       ///< fraction of sampled frames with a_t > 2·a_src
    float seam_stretch_mean = 0.0f;  ///< mean over cross-group edges and frames of excess/rest length
    float seam_stretch_max = 0.0f;
    float constraint_error = 0.0f;          ///< mean over instances, frames (and groups, by vertex count) of |c − ĉ|
    float transitions_per_instance = 0.0f;  ///< summed over groups (a looping clip's wrap is no transition)
    int repetition_max = 0;                 ///< longest shared run with the nearest same-template neighbour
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
    int64_t foot_contacts = 0;        ///< vertex-frames foot_sliding_mps averages (0: no contact found, no figure)
    float energy = 0.0f;              ///< mean E per instance
    int64_t pop_frames = 0;           ///< sampled frames with a_t > 2·a_src
    int64_t sampled_frames = 0;       ///< a_t values looked at (sampled instances × (F̂ − 2))
};

/// The instances compute_metrics samples for per-vertex metrics: at most
/// max_sampled, evenly spaced.
std::vector<size_t> sampled_instances(size_t instances, int max_sampled);

/// @param[out] tracks  optional: per sampled instance (sampled_instances order),
///                     a_t / a_src at each output frame (0 at the first and last)
PlanMetrics compute_metrics(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                            const Plan& plan, int max_sampled = 64, std::vector<std::vector<float>>* tracks = nullptr);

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

/// The run the neighbour check (and the repetition metric) measures: like
/// shared_run, but over the groups that move only (a group that never moves
/// shows one pose whatever frame it plays; all groups where none moves), and
/// only output frames that lie, in every such group, inside a piece of
/// instance a at least `min_piece` frames long count. A piece here is a run of
/// source frames without a transition: in a looping layer the step from the
/// last frame to frame 0 continues it. min_piece <= 1: every frame.
int shared_run(const std::vector<TemplateMotion>& templates, const Plan& plan, int a, int b, int min_piece);

/// Per instance: the nearest other instance of the same template by ground_xz
/// (uniform grid; ties to the lower index), −1 when alone.
std::vector<int32_t> nearest_neighbours(const Plan& plan);

}  // namespace synth
