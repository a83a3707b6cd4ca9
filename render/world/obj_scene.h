// A RenderScene from one static OBJ file (benchmark/debug mode): one mesh per
// OBJ object/group (so Cryptomatte can tell them apart), default lighting.
#pragma once

#include <filesystem>

#include "world/render_scene.h"

namespace render {

struct ObjSceneOptions {
    Material material;   ///< used for every mesh
    bool split_parts = true;  ///< one mesh per "o"/"g" part when parts are vertex-disjoint
};

/// Reads with synth::read_obj (errors name file:line). Camera, lights: defaults
/// for the caller to override.
RenderScene scene_from_obj(const std::filesystem::path& path, const ObjSceneOptions& options = {});

}  // namespace render
