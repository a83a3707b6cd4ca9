// Pipeline role: the driver of stages 1 to 4 for one scene: parse, analyse (cached),
// place, constrain, synthesize, then write the plan and the render bank.
// The scene pipeline shared by backlot-synth and backlot-render: read and
// validate a scene file, load and analyse its templates (cached), place the
// instances, evaluate their constraints, synthesize (or reuse a fresh plan) and
// map an instance's animation into world space.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "analysis/analysis.h"
#include "io/mesh_anim.h"
#include "pipeline/budget.h"
#include "scene/placement.h"
#include "scene/scene_desc.h"
#include "synthesis/plan.h"
#include "synthesis/synthesis.h"

namespace synth {

struct PipelineOptions {
    std::optional<SynthMethod> method;  ///< overrides [scene] method (--method)
    std::filesystem::path out_dir;      ///< overrides out/<scene name>/ (--out)
    bool analysis_cache = true;
    /// Budgets (pipeline/budget.h): go on over the caps (--force), the command
    /// line's render settings, and whether rays are checked here (off when the
    /// caller renders a subset of the frames and checks them itself).
    bool force = false;
    RenderOverrides render;
    bool check_rays = true;
};

struct SceneTemplate {
    MeshAnimation anim;
    Analysis analysis;
    /// Dynamic templates: the heading the gait walks along (Gait::heading: the
    /// scene's forward or the estimate; radians, RootPose convention).
    float authored_heading = 0.0f;
};

/// A validated scene with everything synthesis and rendering need. Not movable:
/// `motions` point into `templates`.
struct PreparedScene {
    SceneDesc desc;
    std::filesystem::path out_dir;
    std::string scene_hash;                ///< everything that shapes the plan
    std::string layout_hash;               ///< the same without the constraints (incremental edits)
    std::vector<SceneTemplate> templates;  ///< parallel to desc.templates
    std::vector<TemplateMotion> motions;   ///< parallel to desc.templates
    std::vector<Instance> instances;
    std::vector<InstanceRequest> requests;  ///< parallel to instances
    std::vector<RegionPlacement> placement;
    SynthesisOptions options;
    double seconds_load = 0, seconds_analysis = 0;
    BudgetEstimate estimate;  ///< with the templates loaded

    PreparedScene() = default;
    PreparedScene(const PreparedScene&) = delete;
    PreparedScene& operator=(const PreparedScene&) = delete;

    std::filesystem::path plan_path() const { return out_dir / "plan.bin"; }
};

/// A SOURCE as the command line gives it: a path (load_source), or a built-in
/// sample as scene files name them ("sample:flag", "sample:bamboo?vertices=8188").
MeshAnimation load_source_or_sample(const std::string& text, const LoadOptions& options = {});

/// Parse, validate (all errors at once, exit 65), load and analyse the
/// templates, place instances and build their synthesis requests.
std::unique_ptr<PreparedScene> prepare_scene(const std::filesystem::path& scene_file,
                                             const PipelineOptions& options = {});

/// Vertices, triangles and frames of each loaded template (for estimate_budget).
std::vector<TemplateSize> template_sizes(const PreparedScene& scene);

/// Switch a prepared scene to another synthesis method (as --method would
/// have), re-hashing it so its plans stay apart from the other methods'.
void set_method(PreparedScene& scene, SynthMethod method);

struct SynthesisRun {
    Plan plan;
    bool reused = false;       ///< a fresh plan was on disk
    bool incremental = false;  ///< started from the previous plan (constraints changed)
    double seconds = 0;
    size_t plan_bytes = 0;
};

/// Synthesize the scene and write out_dir/plan.bin. With `reuse`, a plan on
/// disk whose scene hash matches is returned as is; one whose layout matches
/// but whose constraints changed is re-optimised incrementally.
SynthesisRun synthesize_scene(const PreparedScene& scene, bool reuse = true);

/// The plan on disk when it matches the scene, else nullopt.
std::optional<Plan> fresh_plan(const PreparedScene& scene);

/// World-space vertex positions of `instance` at output frame `t` (fractional
/// allowed): local animation from the evaluator, then root pose (dynamic), yaw,
/// scale and position. @param[out] xyz  N by 3
void instance_world_positions(const PreparedScene& scene, const PlanEvaluator& eval, int instance, float t, float* xyz);

/// Set the SynthesisOptions that [synthesis] keys name (synthesis/synthesis.h
/// for_each_option gives each option's key); the analysis keys (window,
/// blend_frames) set the motion graphs instead. Exit::internal for a key that
/// reaches neither: a new key must be wired, not dropped.
void apply_synthesis_keys(const SynthesisDesc& desc, SynthesisOptions& options);
/// The [synthesis] keys that shape the analysis rather than the walk.
bool is_analysis_key(std::string_view key);

/// Human-readable instance name for outputs ("flag.0012").
std::string instance_name(const PreparedScene& scene, int instance);

}  // namespace synth
