// A scene file prepared and synthesized in process, then bridged to the
// renderer: the set-up of the render tests that check frames or cameras
// against the scene's own.
#pragma once

#include <memory>
#include <string>

#include "bridge/scene_bridge.h"
#include "pipeline/pipeline.h"
#include "test_util.h"

namespace bltest {

struct SynthesizedScene {
    /// NAME.toml holding `toml`, prepared with its output in out/ and
    /// synthesized from scratch.
    SynthesizedScene(const std::string& name, const std::string& toml) : files(name, toml) {
        synth::PipelineOptions po;
        po.out_dir = files.dir / "out";
        scene = synth::prepare_scene(files.scene, po);
        render = render::build_render_scene(*scene, synth::synthesize_scene(*scene, false).plan);
    }
    SceneDir files;
    std::unique_ptr<synth::PreparedScene> scene;
    render::SceneForRender render;
};

}  // namespace bltest
