// Builds the renderer's scene from a prepared scene file and its plan: one
// mesh per instance, evaluated from the plan at any (fractional) frame, the
// templates' materials, the ground, camera keys, sun and sky.
#pragma once

#include <memory>

#include "pipeline/pipeline.h"
#include "world/render_scene.h"

namespace render {

/// Everything a frame batch needs; keeps the plan and its evaluator alive for
/// the meshes' evaluate callbacks.
struct SceneForRender {
    RenderScene scene;
    std::shared_ptr<const synth::Plan> plan;
    std::shared_ptr<const synth::PlanEvaluator> evaluator;
};

/// @param[in] prepared  must outlive the result (meshes read its instances)
SceneForRender build_render_scene(const synth::PreparedScene& prepared, synth::Plan plan);

}  // namespace render
