// Bridges from synth's data: a RenderScene from one static OBJ file
// (benchmark/debug mode: one mesh per OBJ object/group so Cryptomatte can tell
// them apart, default lighting), and a keyed Mesh from a MeshAnimation.
#pragma once

#include <filesystem>

#include "world/render_scene.h"

namespace synth {
struct MeshAnimation;
}

namespace render {

struct ObjSceneOptions {
    Material material;        ///< used for every mesh
    bool split_parts = true;  ///< one mesh per "o"/"g" part when parts are vertex-disjoint
};

/// Reads with synth::read_obj (errors name file:line). Camera, lights: defaults
/// for the caller to override.
RenderScene scene_from_obj(const std::filesystem::path& path, const ObjSceneOptions& options = {});

/// A Mesh playing `anim` with its frame k at output frame start_frame + k
/// (linear between frames, held at the ends). Copies positions (F by N by 3).
/// Throws synth::Error (Exit::data) if the animation fails validate().
Mesh mesh_from_animation(const synth::MeshAnimation& anim, const std::string& name, double start_frame = 0);

}  // namespace render
