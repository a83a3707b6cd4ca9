#include "world/texture.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <fstream>
#include <iterator>

#include "base/error.h"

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
    FileLoc loc{what};
    const char* format = nullptr;
    if (size >= 8 && bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N' && bytes[3] == 'G')
        format = "png";
    else if (size >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF)
        format = "jpeg";
    if (!format) fail(Exit::data, loc, "texture is neither PNG nor JPEG");
    // Name the reader: OIIO 2.4.7 would otherwise probe every plugin, and only
    // these two formats are accepted as textures.
    auto in = OIIO::ImageInput::create(format);
    if (!in || !in->supports("ioproxy")) fail(Exit::internal, loc, "OIIO cannot read ", format, " from memory");
    OIIO::Filesystem::IOMemReader mem(const_cast<uint8_t*>(bytes), size);
    OIIO::ImageSpec config;
    void* proxy = &mem;
    config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
    OIIO::ImageSpec spec;
    if (!in->open(std::string("texture.") + format, spec, config))
        fail(Exit::data, loc, "cannot decode the ", format, " texture: ", in->geterror());
    if (spec.width <= 0 || spec.height <= 0 || spec.width > MAX_TEXTURE_SIDE || spec.height > MAX_TEXTURE_SIDE ||
        spec.nchannels < 1)
        fail(Exit::data, loc, "texture size ", spec.width, "x", spec.height, " is outside the allowed range");
    const int nc = spec.nchannels;
    std::vector<float> px(size_t(spec.width) * spec.height * nc);
    if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, px.data()))
        fail(Exit::data, loc, "cannot decode the ", format, " texture: ", in->geterror());
    in->close();
    Texture t;
    t.name = what;
    t.width = spec.width, t.height = spec.height;
    t.texels.resize(size_t(t.width) * t.height);
    // Grey images (1-2 channels) repeat their first channel; alpha is dropped.
    const int g = nc >= 3 ? 1 : 0, b = nc >= 3 ? 2 : 0;
    for (size_t i = 0; i < t.texels.size(); ++i) {
        const float* p = &px[i * nc];
        t.texels[i] = Color{srgb_to_linear(p[0]), srgb_to_linear(p[g]), srgb_to_linear(p[b])};
    }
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
