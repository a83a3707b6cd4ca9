// Target of the scene-file parser (bl_scene).
#include "scene/scene_parser.h"
#include "targets.h"

namespace fuzz {

namespace fs = std::filesystem;

void scene(std::string_view in) {
    fs::path d = fresh_dir();
    auto result = synth::parse_scene_string(in, "fuzz.toml", d);
    synth::take_scene_or_throw(std::move(result));  // throws Exit::data listing the errors
}

}  // namespace fuzz
