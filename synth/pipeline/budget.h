// Budgets: what a scene will cost before any of it is spent. `run --json`
// reports the estimate; run and backlot-render refuse scenes over the caps of
// [render] max_memory_gb / max_rays unless --force. The figures are
// order-of-magnitude models of the data structures (see SCENE_FILE.md,
// "Budgets"), meant to stop a 32768² or count = 10⁷ typo, not to plan a farm.
#pragma once

#include <cstdint>
#include <vector>

#include "scene/scene_desc.h"

namespace synth {

struct BudgetEstimate {
    double synthesis_bytes = 0;    ///< per-instance targets and root paths, the plan
    double analysis_bytes = 0;     ///< template clips and their frames² cost matrices
    double geometry_bytes = 0;     ///< render: every instance's vertices and BVH
    double film_bytes = 0;         ///< render: one frame's channels
    double paths = 0;              ///< camera paths: pixels × spp × frames
    double rays = 0;               ///< upper bound: paths × 2 rays (continuation + shadow) × max_depth
    int64_t instances = 0;         ///< requested (regions' and paths' counts)
    int64_t frames = 0;            ///< frames the rays are counted for
    bool templates_known = false;  ///< false: file sources not loaded yet (their geometry counts 0)

    double bytes() const { return synthesis_bytes + analysis_bytes + geometry_bytes + film_bytes; }
};

/// Vertices, triangles and frames of a loaded template.
struct TemplateSize {
    int64_t vertices = 0, triangles = 0, frames = 0;
};

/// Settings the command line overrides (0 = the scene's).
struct RenderOverrides {
    int width = 0, height = 0, spp = 0;
    int64_t frames = 0;  ///< frames to render (0 = all of the scene's)
};

/// Estimate for `scene`. `templates` (parallel to scene.templates) when they
/// are loaded; empty: samples are sized from their parameters and file
/// sources count as nothing yet.
BudgetEstimate estimate_budget(const SceneDesc& scene, const std::vector<TemplateSize>& templates = {},
                               const RenderOverrides& overrides = {});

/// The memory cap in bytes: [render] max_memory_gb, or this machine's physical memory.
double memory_cap_bytes(const SceneDesc& scene);

/// Throws Exit::data (at the scene's [render] table, or the file) when the
/// estimate is over a cap, saying what it would need and how to proceed;
/// with `force` only logs a warning. `check_rays` false checks memory only
/// (the caller checks rays once it knows which frames it renders).
void enforce_budget(const SceneDesc& scene, const BudgetEstimate& estimate, bool force, bool check_rays = true);

/// Throws Exit::data, naming the key, when a placed instance's world-space
/// geometry would reach beyond MAX_WORLD_COORD: template extent × scale plus
/// its position (or the farthest point of its path).
struct Instance;
void check_world_extent(const SceneDesc& scene, const std::vector<float>& template_radius,
                        const std::vector<Instance>& instances);

}  // namespace synth
