// EXR/PNG output read back with OIIO: channels, types, metadata, Cryptomatte.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cstring>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>
#include "base/error.h"

#include "film/exr_output.h"
#include "integrator/path_tracer.h"
#include "render_fixtures.h"
#include "test_util.h"
#include "util/murmur3.h"

using namespace render;
namespace fs = std::filesystem;

namespace {

// Two quads side by side seen from above: "left" (x < 0) and "right" (x > 0).
RenderScene two_quads() {
    RenderScene s;
    s.name = "quads";
    s.meshes.push_back(bltest::quad_mesh("left_mesh", -2, -0.05f, -1, 1));
    s.meshes.push_back(bltest::quad_mesh("right_mesh", 0.05f, 2, -1, 1));
    s.instance_names = {"left", "right"};
    s.template_names = {"tile"};
    s.meshes[0].instance = 0;
    s.meshes[1].instance = 1;
    s.meshes[0].template_id = s.meshes[1].template_id = 0;
    s.camera = bltest::look({0, 4, 0}, {0, 0, 0}, 40, {0, 0, 1});
    s.environment.constant = Color{0.5f};
    return s;
}

FrameImage small_frame(const RenderScene& s, int spp = 8, bool transparent = false) {
    RenderSettings rs;
    rs.transparent_background = transparent;
    rs.width = 32;
    rs.height = 24;
    rs.spp = spp;
    rs.max_path_length = 3;
    return render_frame(s, 4, rs);
}

std::vector<std::string> files_in(const fs::path& dir) {
    std::vector<std::string> v;
    for (auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
}

}  // namespace

TEST(Exr, ChannelsTypesAndMetadataReadBack) {
    bltest::TempDir tmp;
    FrameImage img = small_frame(bltest::waving_scene());
    fs::path path = tmp / "f.0004.exr";
    write_frame_exr(path, img);
    auto in = OIIO::ImageInput::open(path.string());
    ASSERT_TRUE(in);
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(spec.width, 32);
    EXPECT_EQ(spec.height, 24);
    std::vector<std::string> want = {"R",         "G",         "B",          "A",         "Z",        "N.X",
                                     "N.Y",       "N.Z",       "albedo.R",   "albedo.G",  "albedo.B", "P.X",
                                     "P.Y",       "P.Z",       "Vector.X",   "Vector.Y",  "Vector.Z", "Vector.W",
                                     "forward.u", "forward.v", "backward.u", "backward.v"};
    for (const char* layer : {"CryptoInstance", "CryptoTemplate"})
        for (const char* l : {"00", "01"})
            for (const char* c : {"r", "g", "b", "a"}) want.push_back(std::string(layer) + l + "." + c);
    // OpenEXR stores channels sorted by name; compare as sets, then check each type.
    std::vector<std::string> got(spec.channelnames.begin(), spec.channelnames.end());
    std::vector<std::string> want_sorted = want;
    std::sort(got.begin(), got.end());
    std::sort(want_sorted.begin(), want_sorted.end());
    EXPECT_EQ(got, want_sorted);
    for (int c = 0; c < spec.nchannels; ++c) {
        const std::string& n = spec.channelnames[size_t(c)];
        bool beauty = n == "R" || n == "G" || n == "B" || n == "A";
        EXPECT_EQ(spec.channelformat(c), beauty ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT) << n;
    }
    EXPECT_EQ(spec.get_string_attribute("compression"), "zip");
    EXPECT_EQ(spec.get_int_attribute("backlot/frame"), 4);
    EXPECT_EQ(spec.get_int_attribute("backlot/spp"), 8);
    EXPECT_EQ(spec.get_string_attribute("backlot/scene"), "waving");
    EXPECT_EQ(spec.get_string_attribute("backlot/seed"), "7");
    EXPECT_NE(spec.find_attribute("worldtocamera"), nullptr);
    EXPECT_NE(spec.find_attribute("worldtoNDC"), nullptr);
    const std::string key = cryptomatte_key("CryptoInstance");
    EXPECT_EQ(spec.get_string_attribute("cryptomatte/" + key + "/name"), "CryptoInstance");
    EXPECT_EQ(spec.get_string_attribute("cryptomatte/" + key + "/hash"), "MurmurHash3_32");
    EXPECT_EQ(spec.get_string_attribute("cryptomatte/" + key + "/conversion"), "uint32_to_float32");
    auto manifest = nlohmann::json::parse(spec.get_string_attribute("cryptomatte/" + key + "/manifest"));
    EXPECT_EQ(manifest.size(), 5u);  // 4 sheets + ground
    EXPECT_EQ(manifest["sheet1"], hex8(cryptomatte_id("sheet1")));
    // Beauty round-trips through half within half precision.
    std::vector<float> px(img.pixels() * size_t(spec.nchannels));
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    int r = spec.channelindex("R"), z = spec.channelindex("Z");
    for (size_t i = 0; i < img.pixels(); ++i) {
        ASSERT_NEAR(px[i * spec.nchannels + r], img.rgba[i * 4], 2e-3 * std::max(1.0f, img.rgba[i * 4]));
        ASSERT_EQ(px[i * spec.nchannels + z], img.depth[i]);
    }
}

TEST(Exr, DwaaOnRequestKeepsDataLossless) {
    bltest::TempDir tmp;
    FrameImage img = small_frame(two_quads());
    ExrOptions o;
    o.compression = "dwaa";
    fs::path path = tmp / "d.exr";
    write_frame_exr(path, img, o);
    auto in = OIIO::ImageInput::open(path.string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().get_string_attribute("compression").substr(0, 4), "dwaa");
    const auto& spec = in->spec();
    std::vector<float> px(img.pixels() * size_t(spec.nchannels));
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    int pz = spec.channelindex("P.Z"), id = spec.channelindex("CryptoInstance00.r");
    for (size_t i = 0; i < img.pixels(); ++i) {
        ASSERT_EQ(px[i * spec.nchannels + pz], img.position[i * 3 + 2]);
        ASSERT_EQ(std::memcmp(&px[i * spec.nchannels + id], &img.crypto_instance[i * 8], 4), 0);
    }
    o.compression = "lzma";
    EXPECT_THROW(write_frame_exr(tmp / "x.exr", img, o), synth::Error);
}

TEST(Cryptomatte, IdsDecodeToTheRightInstance) {
    bltest::TempDir tmp;
    // Transparent sky: alpha is then the geometry's coverage, which Cryptomatte splits.
    FrameImage img = small_frame(two_quads(), 16, true);
    fs::path path = tmp / "c.exr";
    write_frame_exr(path, img);
    auto in = OIIO::ImageInput::open(path.string());
    ASSERT_TRUE(in);
    const auto& spec = in->spec();
    const std::string key = cryptomatte_key("CryptoInstance");
    auto manifest = nlohmann::json::parse(spec.get_string_attribute("cryptomatte/" + key + "/manifest"));
    std::map<std::string, std::string> by_hex;
    for (auto& [name, hex] : manifest.items()) by_hex[hex.get<std::string>()] = name;
    std::vector<float> px(img.pixels() * size_t(spec.nchannels));
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    int id_c = spec.channelindex("CryptoInstance00.r"), cov_c = spec.channelindex("CryptoInstance00.g");
    auto name_at = [&](int x, int y, float* coverage) {
        const float* p = &px[(size_t(y) * spec.width + x) * spec.nchannels];
        uint32_t bits;
        std::memcpy(&bits, &p[id_c], 4);
        *coverage = p[cov_c];
        auto it = by_hex.find(hex8(bits));
        return it == by_hex.end() ? std::string("?") : it->second;
    };
    // Camera right is -x when looking down with +z up: "right" (x > 0) is on the image's left.
    float cov;
    EXPECT_EQ(name_at(6, 12, &cov), "right");
    EXPECT_FLOAT_EQ(cov, 1.0f);
    EXPECT_EQ(name_at(25, 12, &cov), "left");
    EXPECT_FLOAT_EQ(cov, 1.0f);
    // The template layer names the shared template on both sides.
    int tid = spec.channelindex("CryptoTemplate00.r");
    uint32_t bits;
    std::memcpy(&bits, &px[(size_t(12) * spec.width + 6) * spec.nchannels + tid], 4);
    EXPECT_EQ(bits, cryptomatte_id("tile"));
    // Coverage of all ranks sums to alpha.
    for (size_t i = 0; i < img.pixels(); ++i) {
        float sum = 0;
        for (int r = 0; r < 4; ++r) sum += img.crypto_instance[i * 8 + r * 2 + 1];
        ASSERT_NEAR(sum, img.rgba[i * 4 + 3], 1e-5);
    }
}

TEST(AtomicOutput, NoTempFileLeftAndFailuresLeaveNothing) {
    bltest::TempDir tmp;
    FrameImage img = small_frame(two_quads(), 2);
    write_frame_exr(tmp / "frames" / "a.0004.exr", img);
    write_preview_png(tmp / "frames" / "a.0004.png", img);
    EXPECT_EQ(files_in(tmp / "frames"), (std::vector<std::string>{"a.0004.exr", "a.0004.png"}));
    // Overwriting keeps one file.
    write_frame_exr(tmp / "frames" / "a.0004.exr", img);
    EXPECT_EQ(files_in(tmp / "frames").size(), 2u);
    // A target folder that is a file: error, and nothing half-written.
    std::ofstream(tmp / "blocker") << "x";
    EXPECT_THROW(write_frame_exr(tmp / "blocker" / "b.exr", img), synth::Error);
    EXPECT_EQ(files_in(tmp.path()), (std::vector<std::string>{"blocker", "frames"}));
}

TEST(Preview, PngAndContactSheet) {
    bltest::TempDir tmp;
    std::vector<fs::path> pngs;
    RenderScene s = two_quads();
    for (int f = 0; f < 3; ++f) {
        FrameImage img = small_frame(s, 2);
        pngs.push_back(tmp / ("p" + std::to_string(f) + ".png"));
        write_preview_png(pngs.back(), img);
    }
    write_contact_sheet(tmp / "sheet.png", pngs, 2, 16);
    auto in = OIIO::ImageInput::open((tmp / "sheet.png").string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().width, 32);
    EXPECT_EQ(in->spec().height, 24);
    EXPECT_EQ(in->spec().nchannels, 3);
    EXPECT_THROW(write_contact_sheet(tmp / "x.png", {tmp / "missing.png"}), synth::Error);
    EXPECT_FLOAT_EQ(linear_to_srgb(1.0f), 1.0f);
    EXPECT_NEAR(linear_to_srgb(0.5f), 0.7354f, 1e-3);
}
