// Pipeline role: render stage 1: a prepared scene and its plan (or a render bank)
// become the renderer's RenderScene.
// Builds the renderer's scene from a prepared scene file and its plan: one
// mesh per instance, evaluated from the plan at any (fractional) frame, the
// templates' materials, the ground, camera keys, sun and sky.
#pragma once

#include <memory>

#include "bank/render_bank.h"
#include "pipeline/pipeline.h"
#include "world/render_scene.h"

namespace render {

/// Everything a frame batch needs; keeps the plan and its evaluator alive for
/// the meshes' evaluate callbacks.
struct SceneForRender {
    RenderScene scene;
    std::shared_ptr<const synth::Plan> plan;
    std::shared_ptr<const synth::PlanEvaluator> evaluator;
    std::shared_ptr<const synth::RenderFiles> files;  ///< the render scene and template bank it was built from
    std::shared_ptr<const std::vector<synth::EvaluatorTemplate>> templates;
};

/// From a prepared scene (its render files made in memory: the same scene
/// build_render_scene(files) gives once they are written and read back).
SceneForRender build_render_scene(const synth::PreparedScene& prepared, synth::Plan plan);

/// From the render files alone (OUT/render_scene.bin, template_bank.bin and
/// plan.bin): no scene source is read. `out_dir` holds the environment map copy.
SceneForRender build_render_scene(synth::RenderFiles files, const std::filesystem::path& out_dir);

}  // namespace render
