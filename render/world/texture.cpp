#include "world/texture.h"

#include <cmath>
#include <fstream>
#include <iterator>

#include "base/error.h"
#include "image/image_io.h"

namespace render {

using synth::Exit;
using synth::fail;
using synth::FileLoc;

float srgb_to_linear(float x) {
    if (!(x > 0)) return 0;
    if (x >= 1) return 1;
    return x <= 0.04045f ? x / 12.92f : std::pow((x + 0.055f) / 1.055f, 2.4f);
}

Color Texture::lookup(float u, float v) const {
    if (width <= 0 || height <= 0) return Color{1, 1, 1};
    // Texel centres sit at (i + 0.5) / width; v runs up, rows run down.
    float x = u * float(width) - 0.5f, y = (1.0f - v) * float(height) - 0.5f;
    if (!std::isfinite(x) || !std::isfinite(y)) return texels[0];
    const float fx = std::floor(x), fy = std::floor(y);
    const float tx = x - fx, ty = y - fy;
    auto wrap = [](float c, int n) {
        long long i = static_cast<long long>(c) % n;
        return int(i < 0 ? i + n : i);
    };
    const int x0 = wrap(fx, width), x1 = (x0 + 1) % width;
    const int y0 = wrap(fy, height), y1 = (y0 + 1) % height;
    const Color* r0 = &texels[size_t(y0) * width];
    const Color* r1 = &texels[size_t(y1) * width];
    return (r0[x0] * (1 - tx) + r0[x1] * tx) * (1 - ty) + (r1[x0] * (1 - tx) + r1[x1] * tx) * ty;
}

Texture decode_texture(const uint8_t* bytes, size_t size, const std::string& what) {
    // Only PNG and JPEG, told by their first bytes (never by a name).
    Rgb8Image img = decode_png_or_jpeg(bytes, size, what, MAX_TEXTURE_SIDE);
    Texture t;
    t.name = what;
    t.width = img.width, t.height = img.height;
    t.texels.resize(size_t(t.width) * t.height);
    float lut[256];
    for (int k = 0; k < 256; ++k) lut[k] = srgb_to_linear(k / 255.0f);
    for (size_t i = 0; i < t.texels.size(); ++i)
        t.texels[i] = Color{lut[img.rgb[i * 3]], lut[img.rgb[i * 3 + 1]], lut[img.rgb[i * 3 + 2]]};
    return t;
}

Texture load_texture(const std::filesystem::path& path) {
    FileLoc loc{path.string()};
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) fail(Exit::no_input, loc, "texture not found");
    const auto size = std::filesystem::file_size(path, ec);
    if (ec || size > (uintmax_t(1) << 30)) fail(Exit::data, loc, "texture file is unreadable or too large");
    std::ifstream f(path, std::ios::binary);
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (!f.good() && !f.eof()) fail(Exit::io, loc, "cannot read the texture");
    return decode_texture(bytes.data(), bytes.size(), path.string());
}

}  // namespace render
