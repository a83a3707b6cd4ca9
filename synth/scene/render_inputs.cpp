#include "scene/render_inputs.h"

#include <cstring>
#include <fstream>

namespace synth {
namespace {

enum class Kind { texture, environment };

// The first bytes name the format; the renderer sniffs the same way.
const char* format_of(const unsigned char* b, size_t n) {
    if (n >= 8 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0) return "png";
    if (n >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "jpeg";
    if (n >= 4 && b[0] == 0x76 && b[1] == 0x2F && b[2] == 0x31 && b[3] == 0x01) return "exr";
    return "";
}

void check_file(const std::filesystem::path& path, const FileLoc& loc, const std::string& key, Kind kind) {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st))
        fail(Exit::no_input, loc, "\"", key, "\" = \"", path.string(), "\": file not found");
    if (!std::filesystem::is_regular_file(st))
        fail(Exit::data, loc, "\"", key, "\" = \"", path.string(), "\" is not a regular file");
    std::ifstream in(path, std::ios::binary);
    unsigned char head[8] = {};
    if (!in) fail(Exit::no_input, loc, "\"", key, "\" = \"", path.string(), "\": cannot open the file");
    in.read(reinterpret_cast<char*>(head), sizeof head);
    const std::string fmt = format_of(head, size_t(in.gcount()));
    if (kind == Kind::texture && fmt != "png" && fmt != "jpeg")
        fail(Exit::data, loc, "\"", key, "\" = \"", path.string(), "\" is not a PNG or JPEG image",
             fmt.empty() ? "" : str_cat(" (it is ", fmt, ")"));
    if (kind == Kind::environment && fmt != "exr")
        fail(Exit::data, loc, "\"", key, "\" = \"", path.string(), "\" is not an OpenEXR image",
             fmt.empty() ? "" : str_cat(" (it is ", fmt, ")"));
}

}  // namespace

void check_render_inputs(const SceneDesc& scene) {
    for (const auto& t : scene.templates)
        if (!t.material.texture.empty())
            check_file(t.material.texture, t.material.texture_loc.file.empty() ? t.loc : t.material.texture_loc,
                       "material.texture", Kind::texture);
    if (!scene.render.environment.empty())
        check_file(scene.render.environment,
                   scene.render.environment_loc.file.empty() ? scene.render.loc : scene.render.environment_loc,
                   "render.environment", Kind::environment);
}

}  // namespace synth
