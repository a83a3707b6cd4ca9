// Render from OUT alone: `backlot-synth run` writes the render scene and the
// template bank beside the plan; `backlot-render` then reads only those (the
// sources may be gone, as on a farm node), and prepares the scene again only
// when they are missing or stale.
#include <OpenImageIO/imageio.h>

#include <cstring>
#include <fstream>

#include "bank/render_bank.h"
#include "render/exr_pixels.h"
#include "test_util.h"

using bltest::exr_pixels;
namespace fs = std::filesystem;

namespace {

const char* FARM_SCENE = R"(version = 1
[scene]
name = "farm"
frames = 8
seed = 4

[[template]]
name = "flag"
source = "src/flag.obj"
kind = "stationary"
material = { color = [0.7, 0.2, 0.1], two_sided = true }

[[region]]
template = "flag"
polygon = [[-3, 0], [3, 0], [3, 3], [-3, 3]]
count = 4

[[force]]
position = [0, 0, 0]
arrow = [0.8, 0.0, 0.1]

[camera]
position = [0, 2, -7]
look_at = [0, 1, 1]

[render]
width = 40
height = 24
spp = 2
max_depth = 3
shutter = 0.5
)";

// A farm node's scene: the flag's source is a file (src/flag.obj), so a test
// can take it away.
struct FarmScene : bltest::SceneDir {
    const fs::path out = dir / "out";
    FarmScene() : SceneDir("farm", FARM_SCENE) {
        fs::create_directories(dir / "src");
        auto r = bltest::run_synth("sample flag -o " + (dir / "src" / "flag").string());
        EXPECT_EQ(r.exit_code, 0) << r.err;
    }
    bltest::RunResult render(const std::string& extra = "") const {
        return SceneDir::render("out", "--frames 2-3 " + extra);
    }
    fs::path frame(int f) const { return SceneDir::frame("out", f); }
};

}  // namespace

TEST(RenderFromOut, RunWritesRenderFilesAndRenderNeedsNoSources) {
    FarmScene s;
    auto run = s.synth("run");
    ASSERT_EQ(run.exit_code, 0) << run.err;
    ASSERT_TRUE(fs::exists(synth::render_scene_path(s.out)));
    ASSERT_TRUE(fs::exists(synth::template_bank_path(s.out)));
    const synth::TemplateBank bank = synth::read_template_bank(synth::template_bank_path(s.out));
    ASSERT_EQ(bank.templates.size(), 1u);
    EXPECT_GT(bank.templates[0].num_frames, 1);

    // With the sources present: the reference frames, rendered from the files.
    auto first = s.render();
    ASSERT_EQ(first.exit_code, 0) << first.err;
    EXPECT_EQ(first.err.find("preparing"), std::string::npos) << first.err;
    const auto ref2 = exr_pixels(s.frame(2)), ref3 = exr_pixels(s.frame(3));
    ASSERT_FALSE(ref2.empty());

    // A farm node: no sources at all. Same frames, bit for bit.
    fs::rename(s.dir / "src", s.dir / "elsewhere");
    fs::remove_all(s.out / "frames");
    auto farm = s.render();
    ASSERT_EQ(farm.exit_code, 0) << farm.err;
    EXPECT_EQ(exr_pixels(s.frame(2)), ref2);
    EXPECT_EQ(exr_pixels(s.frame(3)), ref3);

    // An edited scene makes the files stale: rendering must prepare again,
    // which needs the sources (missing input, exit 66) ...
    { std::ofstream(s.scene, std::ios::app) << "# edited\n"; }
    auto stale = s.render();
    EXPECT_EQ(stale.exit_code, 66) << stale.err;
    EXPECT_NE(stale.err.find("scene file changed"), std::string::npos) << stale.err;
    // ... and with them back it re-prepares, rewrites the files and renders.
    fs::rename(s.dir / "elsewhere", s.dir / "src");
    auto again = s.render();
    ASSERT_EQ(again.exit_code, 0) << again.err;
    EXPECT_EQ(exr_pixels(s.frame(2)), ref2) << "a comment changes no pixel";
}

TEST(RenderFromOut, CorruptOrMismatchedFilesAreRebuiltNotTrusted) {
    FarmScene s;
    ASSERT_EQ(s.synth("run").exit_code, 0);
    // A flipped byte fails the bank's checksum: the files are stale, not used.
    const fs::path bank = synth::template_bank_path(s.out);
    std::string bytes;
    {
        std::ifstream in(bank, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    bytes[bytes.size() / 2] ^= 0x5a;
    std::ofstream(bank, std::ios::binary | std::ios::trunc) << bytes;
    std::string why;
    EXPECT_FALSE(synth::fresh_render_files(s.scene, s.out, synth::SynthMethod::layered, &why));
    EXPECT_NE(why.find("checksum"), std::string::npos) << why;
    auto r = s.render();
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("preparing"), std::string::npos) << r.err;
    EXPECT_TRUE(synth::fresh_render_files(s.scene, s.out, synth::SynthMethod::layered, &why)) << why;
    // Another method's files do not stand for this one.
    EXPECT_FALSE(synth::fresh_render_files(s.scene, s.out, synth::SynthMethod::naive, &why));
}

TEST(RenderFromOut, FilesRoundTripExactly) {
    FarmScene s;
    ASSERT_EQ(s.synth("run").exit_code, 0);
    const synth::RenderSceneFile rs = synth::read_render_scene(synth::render_scene_path(s.out));
    EXPECT_EQ(synth::encode_render_scene(rs),
              synth::encode_render_scene(synth::decode_render_scene(synth::encode_render_scene(rs), "x")));
    EXPECT_EQ(rs.instances.size(), rs.instance_names.size());
    EXPECT_EQ(rs.render.width, 40);
    EXPECT_DOUBLE_EQ(rs.render.shutter, 0.5);
    const synth::TemplateBank bank = synth::read_template_bank(synth::template_bank_path(s.out));
    EXPECT_EQ(bank.checksum, rs.bank_checksum);
    // Truncations are errors, never crashes.
    const std::string enc = synth::encode_template_bank(bank);
    for (size_t cut : {size_t(3), enc.size() / 3, enc.size() - 1})
        EXPECT_THROW(synth::decode_template_bank(enc.substr(0, cut), "cut"), synth::Error);
}

// The same scene gives the same bytes: an instance's padding (after
// template_index and after path_slot) is written as zeros, not as whatever
// memory held (two runs of one scene wrote different render scenes).
TEST(RenderFromOut, InstancePaddingIsWrittenAsZeros) {
    std::string bytes[2];
    for (int k = 0; k < 2; ++k) {
        synth::RenderSceneFile rs;
        rs.looks.resize(1);
        rs.instances.resize(1);
        rs.instance_names = {"i"};
        synth::Instance& i = rs.instances[0];
        std::memset(static_cast<void*>(&i), k ? 0xff : 0x00, sizeof i);
        i.template_index = 0, i.position = {1, 0, 2}, i.yaw = 0.5, i.scale = 1.5;
        i.region_index = 0, i.path_index = -1, i.path_slot = 0;
        bytes[k] = synth::encode_render_scene(rs);
        const synth::RenderSceneFile back = synth::decode_render_scene(bytes[k], "x");
        ASSERT_EQ(back.instances.size(), 1u);
        EXPECT_EQ(back.instances[0].position, i.position);
        EXPECT_EQ(back.instances[0].path_index, -1);
    }
    EXPECT_EQ(bytes[0], bytes[1]);
}
