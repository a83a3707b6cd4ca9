// Placeholder until the glTF reader lands from its branch.
#include "base/error.h"
#include "io/mesh_anim.h"
namespace synth {
MeshAnimation read_gltf(const std::filesystem::path& path, const LoadOptions&) {
    fail(Exit::usage, {path.string()}, "glTF reading is not built yet");
}
}  // namespace synth
