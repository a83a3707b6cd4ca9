// Target of the texture and environment-map loaders (render image/world).
#include <cstring>

#include "image/image_io.h"
#include "targets.h"
#include "world/texture.h"

namespace fuzz {

namespace fs = std::filesystem;

/// EXR (by magic) through the environment-map reader, else PNG/JPEG.
void texture(std::string_view in) {
    if (in.size() >= 4 && std::memcmp(in.data(), "\x76\x2f\x31\x01", 4) == 0) {
        fs::path p = fresh_dir() / "in.exr";
        write_bytes(p, in);
        render::read_exr_rgb(p, int64_t(1) << 22);
    } else {
        render::decode_texture(reinterpret_cast<const uint8_t*>(in.data()), in.size(), "fuzz.png");
    }
}

}  // namespace fuzz
