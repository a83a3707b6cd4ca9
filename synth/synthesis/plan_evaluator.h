// Playing a plan back: the evaluator that turns a plan into vertex positions
// at any output frame, and the seam weights it blends groups with.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "synthesis/plan_format.h"

namespace synth {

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
PlanEvaluator::SeamWeights compute_seam_weights(const MeshAnimation& anim, const std::vector<int32_t>& group_of_vertex,
                                                int num_groups, float band, const std::vector<uint8_t>& still = {});

}  // namespace synth
