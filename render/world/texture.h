// Base-colour textures: PNG or JPEG images (a file named by the scene, or the
// bytes a glTF source embeds), decoded once to linear RGB and looked up
// bilinearly with wrapping.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "util/vec.h"

namespace render {

struct Texture {
    std::string name;  ///< for messages
    int width = 0, height = 0;
    std::vector<Color> texels;  ///< height by width, linear RGB, row 0 at the top

    /// Bilinear lookup at (u, v) with v up (OBJ convention; v = 1 is the image's
    /// top row), wrapping in both directions.
    Color lookup(float u, float v) const;
};

/// Largest accepted image (either side), against decompression bombs.
constexpr int MAX_TEXTURE_SIDE = 16384;

/// Decode PNG or JPEG bytes (the type is told by the first bytes, never by a
/// name) with libpng / libjpeg. Texels are taken as sRGB-encoded (16-bit PNGs
/// are reduced to 8 bits first) and converted to linear; alpha is ignored.
/// Throws synth::Error (Exit::data) naming `what`.
Texture decode_texture(const uint8_t* bytes, size_t size, const std::string& what);

/// Read and decode an image file. Throws synth::Error (Exit::no_input when it is
/// missing, Exit::data when it is not a readable PNG/JPEG).
Texture load_texture(const std::filesystem::path& path);

/// sRGB transfer to linear, for one value in [0, 1].
float srgb_to_linear(float x);

}  // namespace render
