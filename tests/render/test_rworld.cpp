// Base-colour textures: decoding (PNG from a glTF source, sRGB to linear),
// bilinear lookup with wrapping and the v-up convention, and clear errors.
#include <gtest/gtest.h>

#include <fstream>

#include "analysis/png.h"
#include "base/error.h"
#include "image/image_io.h"
#include "io/mesh_anim.h"
#include "test_util.h"
#include "world/texture.h"

using namespace render;

namespace {

std::vector<uint8_t> png_bytes(const synth::RgbImage& img) {
    std::string s = synth::encode_png(img);
    return std::vector<uint8_t>(s.begin(), s.end());
}

synth::Exit error_code_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const synth::Error& e) {
        return e.code();
    }
    return synth::Exit::ok;
}

}  // namespace

TEST(Texture, GltfEmbeddedPngDecodesToLinearColour) {
    synth::MeshAnimation a = synth::load_source((bltest::test_data() / "gltf" / "morph_quad_texture.glb").string());
    ASSERT_FALSE(a.texture_bytes.empty());
    Texture t = decode_texture(a.texture_bytes.data(), a.texture_bytes.size(), "fixture");
    ASSERT_EQ(t.width, 1);
    ASSERT_EQ(t.height, 1);
    // make_fixtures.py embeds a 1x1 PNG of sRGB (10, 200, 30).
    EXPECT_NEAR(t.texels[0].x, srgb_to_linear(10 / 255.0f), 1e-6f);
    EXPECT_NEAR(t.texels[0].y, srgb_to_linear(200 / 255.0f), 1e-6f);
    EXPECT_NEAR(t.texels[0].z, srgb_to_linear(30 / 255.0f), 1e-6f);
    EXPECT_NEAR(srgb_to_linear(200 / 255.0f), 0.5776f, 1e-3f);  // the sRGB curve itself
}

TEST(Texture, BilinearLookupWrapsWithVUp) {
    synth::RgbImage img(2, 2);
    const uint8_t v[4] = {0, 255, 255, 0};  // row 0 (top): black, white; row 1: white, black
    for (int k = 0; k < 4; ++k) std::fill_n(img.at(k % 2, k / 2), 3, v[k]);
    auto bytes = png_bytes(img);
    Texture t = decode_texture(bytes.data(), bytes.size(), "checker");
    ASSERT_EQ(t.width, 2);
    // Texel centres: exact; v = 0.75 is the top row.
    EXPECT_FLOAT_EQ(t.lookup(0.25f, 0.75f).x, 0.0f);
    EXPECT_FLOAT_EQ(t.lookup(0.75f, 0.75f).x, 1.0f);
    EXPECT_FLOAT_EQ(t.lookup(0.25f, 0.25f).x, 1.0f);
    EXPECT_FLOAT_EQ(t.lookup(0.75f, 0.25f).x, 0.0f);
    // Between centres, across the wrap seam at u = 0 and u = 1, and a whole period away.
    EXPECT_NEAR(t.lookup(0.5f, 0.75f).x, 0.5f, 1e-6f);
    EXPECT_NEAR(t.lookup(0.0f, 0.75f).x, 0.5f, 1e-6f);
    EXPECT_NEAR(t.lookup(0.125f, 0.75f).x, 0.25f, 1e-6f);  // quarter way to the wrapped white texel
    EXPECT_NEAR(t.lookup(-0.75f, 2.75f).x, t.lookup(0.25f, 0.75f).x, 1e-6f);
    EXPECT_NEAR(t.lookup(3.75f, -0.25f).x, t.lookup(0.75f, 0.75f).x, 1e-6f);
}

TEST(Texture, BadOrMissingImagesAreClearErrors) {
    const uint8_t junk[16] = {'G', 'I', 'F', '8', '9', 'a'};
    EXPECT_EQ(error_code_of([&] { decode_texture(junk, sizeof junk, "junk"); }), synth::Exit::data);
    synth::RgbImage img(4, 4, 128);
    auto bytes = png_bytes(img);
    bytes.resize(bytes.size() / 2);  // truncated
    EXPECT_EQ(error_code_of([&] { decode_texture(bytes.data(), bytes.size(), "cut"); }), synth::Exit::data);
    bltest::TempDir dir;
    EXPECT_EQ(error_code_of([&] { load_texture(dir / "missing.png"); }), synth::Exit::no_input);
    std::ofstream(dir / "t.png", std::ios::binary)
        .write(reinterpret_cast<const char*>(png_bytes(img).data()), std::streamsize(png_bytes(img).size()));
    Texture t = load_texture(dir / "t.png");
    EXPECT_EQ(t.width, 4);
    EXPECT_NEAR(t.texels[5].y, srgb_to_linear(128 / 255.0f), 1e-6f);
}

namespace {

/// An EXR header: magic, version 2 (single-part scanline), then the attributes.
std::string exr_head(const std::string& attributes) {
    return std::string("\x76\x2f\x31\x01\x02\x00\x00\x00", 8) + attributes;
}
std::string exr_attribute(const std::string& name, const std::string& type, int32_t size, const std::string& value) {
    std::string a = name + '\0' + type + '\0';
    for (int k = 0; k < 4; ++k) a += char(uint32_t(size) >> (8 * k));
    return a + value;
}
std::string read_error(const std::filesystem::path& p) {
    try {
        read_exr_rgb(p, int64_t(1) << 22);
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), synth::Exit::data) << e.describe();
        return e.describe();
    }
    return "accepted";
}

}  // namespace

TEST(EnvironmentMap, ExrHeaderClaimsBeyondTheFileAreRefusedBeforeOpenExrAllocates) {
    // Fuzz finding: OpenEXR 3.1 allocated an attribute's claimed 1.7 GB for a 1 KB file;
    // a huge data window likewise sizes its line-offset table before any check.
    bltest::TempDir dir;
    std::ofstream(dir / "attr.exr", std::ios::binary) << exr_head(exr_attribute("Exif:Ima", "string", 0x7fffff00, "x"));
    EXPECT_NE(read_error(dir / "attr.exr").find("\"Exif:Ima\" (string) claims 2147483392 bytes"), std::string::npos)
        << read_error(dir / "attr.exr");
    std::string box;
    for (int32_t v : {0, 0, 1 << 30, 1 << 30})
        for (int k = 0; k < 4; ++k) box += char(uint32_t(v) >> (8 * k));
    std::ofstream(dir / "window.exr", std::ios::binary)
        << exr_head(exr_attribute("dataWindow", "box2i", 16, box)) + std::string(1, '\0');
    EXPECT_NE(read_error(dir / "window.exr").find("EXR size 1073741825x1073741825 is outside the allowed range"),
              std::string::npos)
        << read_error(dir / "window.exr");
    std::ofstream(dir / "cut.exr", std::ios::binary) << exr_head(exr_attribute("owner", "string", 5, "ab"));
    EXPECT_NE(read_error(dir / "cut.exr").find("claims 5 bytes"), std::string::npos) << read_error(dir / "cut.exr");
    // Second finding: a channel list that does not end where its size says; OpenEXR read on
    // and took the next bytes for an attribute size (1.85 GB).
    std::string channel = std::string("Y") + '\0' + std::string(16, '\1');  // 18 bytes, no terminating empty name
    std::ofstream(dir / "chlist.exr", std::ios::binary)
        << exr_head(exr_attribute("channels", "chlist", 19, channel + "r") + "m" + '\0' + "pc" + '\0' + "oess");
    EXPECT_NE(read_error(dir / "chlist.exr").find("\"channels\" (chlist) does not end within its 19 bytes"),
              std::string::npos)
        << read_error(dir / "chlist.exr");
    // A fixed-size type with another size would put OpenEXR's reading out of step too.
    std::ofstream(dir / "float.exr", std::ios::binary)
        << exr_head(exr_attribute("pixelAspectRatio", "float", 9, std::string(9, '\0'))) + std::string(1, '\0');
    EXPECT_NE(read_error(dir / "float.exr").find("has 9 bytes, its type has 4"), std::string::npos)
        << read_error(dir / "float.exr");
}

TEST(Texture, PngChunkClaimingMoreThanTheFileIsRefusedBeforeLibpngAllocates) {
    // Fuzz finding: a 332-byte PNG whose tEXt chunk claimed 1.7 GB took 1.6 GB and 12 s.
    synth::RgbImage img(4, 4, 128);
    auto bytes = png_bytes(img);
    const uint8_t chunk[] = {0x64, 0x64, 0x68, 0x68, 't', 'E', 'X', 't', 'a', 'b', 'c'};
    bytes.insert(bytes.begin() + 33, std::begin(chunk), std::end(chunk));  // after IHDR
    try {
        decode_texture(bytes.data(), bytes.size(), "long_text.png");
        ADD_FAILURE() << "accepted";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), synth::Exit::data);
        EXPECT_NE(e.describe().find("chunk tEXt at byte 33 claims 1684301928 bytes"), std::string::npos)
            << e.describe();
    }
}
