// The files a render of a scene will open (textures, the environment map),
// checked up front so that `run` fails with the scene line, not the renderer
// hours later.
#pragma once

#include "scene/scene_desc.h"

namespace synth {

/// Every texture and the environment map exist, are readable regular files and
/// start like what the renderer decodes (PNG/JPEG textures, OpenEXR
/// environment). Throws Error (Exit::no_input for a missing file, Exit::data for
/// a wrong one) at the key's file:line:col.
void check_render_inputs(const SceneDesc& scene);

}  // namespace synth
