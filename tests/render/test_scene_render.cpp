// backlot-render SCENE.toml end to end: the plan is synthesized when missing,
// frames are identical whatever the range, chunking or thread count, and a
// resume re-renders exactly the missing or broken frames.
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <csignal>
#include <fstream>

#include <sys/types.h>
#include <unistd.h>

#include "render/exr_pixels.h"
#include "test_util.h"

using bltest::run_command;
namespace fs = std::filesystem;

namespace {

const char* TINY_SCENE = R"(version = 1
[scene]
name = "tiny"
frames = 6
fps = 24
seed = 2

[[template]]
name = "flag"
source = "sample:flag"
kind = "stationary"
material = { color = [0.8, 0.1, 0.1], two_sided = true }
yaw_deg = [0, 0]

[[template]]
name = "dove"
source = "sample:dove"
kind = "dynamic"
scale = [3, 3]

[[region]]
template = "flag"
polygon = [[-3, 0], [3, 0], [3, 3], [-3, 3]]
count = 3

[[force]]
position = [0, 0, 0]
arrow = [0.8, 0.0, 0.2]

[[path]]
template = "dove"
points = [[-2, -1], [2, -1]]
speed = 0.4

[camera]
position = [0, 2.5, -7]
look_at = [0, 1, 1]
fov_deg = 50

[render]
width = 48
height = 32
spp = 2
max_depth = 3
)";

using bltest::exr_pixels;

struct TinyScene : bltest::SceneDir {
    TinyScene() : SceneDir("tiny", TINY_SCENE) {}
};

}  // namespace

TEST(SceneRender, SynthesizesThenWritesFramesPreviewsAndSheet) {
    TinyScene t;
    auto r = t.render("a", "--frames 0-5x2 --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["rendered"], 3);
    for (int f : {0, 2, 4}) EXPECT_TRUE(fs::exists(t.frame("a", f))) << f;
    EXPECT_FALSE(fs::exists(t.frame("a", 1)));
    EXPECT_TRUE(fs::exists(t.dir / "a" / "plan.bin"));
    EXPECT_TRUE(fs::exists(t.dir / "a" / "preview" / "tiny.0002.png"));
    EXPECT_TRUE(fs::exists(t.dir / "a" / "contact_sheet.png"));
    for (auto& e : fs::directory_iterator(t.dir / "a" / "frames"))
        EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << "temp file left: " << e.path();
}

TEST(SceneRender, FrameAloneEqualsFrameInRangeChunkAndOtherThreadCount) {
    TinyScene t;
    ASSERT_EQ(t.render("all", "--frames 0-5").exit_code, 0);
    ASSERT_EQ(t.render("alone", "--frames 3 --threads 1").exit_code, 0);
    ASSERT_EQ(t.render("chunk", "--chunk 2/2").exit_code, 0);  // frames 3-5
    auto ref = exr_pixels(t.frame("all", 3));
    ASSERT_FALSE(ref.empty());
    EXPECT_EQ(exr_pixels(t.frame("alone", 3)), ref);
    EXPECT_EQ(exr_pixels(t.frame("chunk", 3)), ref);
    EXPECT_FALSE(fs::exists(t.frame("chunk", 2)));
    for (float v : ref) EXPECT_TRUE(std::isfinite(v) || v == std::numeric_limits<float>::max());
}

TEST(SceneRender, SkipExistingRerendersOnlyMissingEmptyOrCorruptFrames) {
    TinyScene t;
    ASSERT_EQ(t.render("r", "--frames 0-3").exit_code, 0);
    fs::remove(t.frame("r", 1));
    std::ofstream(t.frame("r", 2), std::ios::trunc).close();          // 0 bytes
    std::ofstream(t.frame("r", 3), std::ios::trunc) << "not an exr";  // junk
    auto r = t.render("r", "--frames 0-3 --skip-existing --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["rendered"], 3);
    EXPECT_EQ(j["skipped"], 1);
    EXPECT_FALSE(exr_pixels(t.frame("r", 2)).empty());
}

TEST(SceneRender, BadArgumentsAndScenesGetTheContractExitCodes) {
    TinyScene t;
    EXPECT_EQ(t.render("x", "--frames 9").exit_code, 64);
    EXPECT_EQ(t.render("x", "--chunk 3/2").exit_code, 64);
    EXPECT_EQ(bltest::run_render((t.dir / "missing.toml").string()).exit_code, 66);
    auto r = bltest::run_render(t.write("bad.toml", "version = 1\n[scene]\nframes = \"many\"\n").string());
    EXPECT_EQ(r.exit_code, 65);
    EXPECT_NE(r.err.find("bad.toml:3:"), std::string::npos) << r.err;
}

TEST(SceneRender, SigtermMidBatchLeavesNoPartialFileAndResumeFinishes) {
    TinyScene t;
    fs::path frames = t.dir / "k" / "frames", pidfile = t.dir / "pid";
    // A batch slow enough to interrupt: more samples per frame.
    std::string cmd = bltest::tool_command(
        "backlot-render", t.scene.string() + " --out " + (t.dir / "k").string() + " --spp 48 --width 96 --height 64");
    ASSERT_EQ(std::system((cmd + " >/dev/null 2>&1 & echo $! > " + pidfile.string()).c_str()), 0);
    pid_t pid = 0;
    for (int i = 0; i < 100 && pid == 0; ++i) {
        std::ifstream(pidfile) >> pid;
        if (!pid) usleep(20000);
    }
    ASSERT_GT(pid, 0);
    // Wait for the first finished frame, then stop the process mid-batch.
    for (int i = 0; i < 3000 && !fs::exists(t.frame("k", 0)); ++i) usleep(10000);
    ASSERT_TRUE(fs::exists(t.frame("k", 0)));
    kill(pid, SIGTERM);
    for (int i = 0; i < 500 && kill(pid, 0) == 0; ++i) usleep(10000);
    ASSERT_NE(kill(pid, 0), 0) << "renderer did not stop";
    int complete = 0;
    for (auto& e : fs::directory_iterator(frames)) {
        EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << "temp file left: " << e.path();
        EXPECT_FALSE(exr_pixels(e.path()).empty()) << "unreadable frame: " << e.path();
        ++complete;
    }
    ASSERT_LT(complete, 6) << "the batch finished before the signal; nothing was tested";
    auto r = run_command(cmd + " --skip-existing --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["skipped"], complete);
    EXPECT_EQ(j["rendered"], 6 - complete);
}

// A scene's material.texture reaches the renderer: the flag sample has UVs, so
// with a uniform sRGB (40, 160, 220) texture every flag pixel's albedo is that
// colour in linear (the template colour [0.8, 0.1, 0.1] must not show), while
// a texture file that does not exist is a missing-input error.
TEST(SceneRender, MaterialTextureBecomesTheBaseColour) {
    std::string scene = R"(version = 1
[scene]
name = "textured"
frames = 2
seed = 1
[[template]]
name = "flag"
source = "sample:flag"
material = { color = [0.8, 0.1, 0.1], two_sided = true, texture = "TEX" }
yaw_deg = [0, 0]
[[region]]
template = "flag"
polygon = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
count = 1
[camera]
position = [0, 1.5, -4]
look_at = [0, 1.2, 0]
fov_deg = 40
[render]
width = 48
height = 32
spp = 2
max_depth = 2
)";
    auto with_texture = [&](const std::string& tex) {
        std::string s = scene;
        s.replace(s.find("TEX"), 3, tex);
        return s;
    };
    bltest::SceneDir t("textured", with_texture("blue.png"));
    {
        // 4 x 4 PNG of one colour, written by OIIO (an independent encoder).
        auto out = OIIO::ImageOutput::create("png");
        ASSERT_TRUE(out);
        OIIO::ImageSpec spec(4, 4, 3, OIIO::TypeDesc::UINT8);
        ASSERT_TRUE(out->open((t.dir / "blue.png").string(), spec));
        std::vector<uint8_t> px(4 * 4 * 3);
        for (size_t i = 0; i < px.size(); i += 3) px[i] = 40, px[i + 1] = 160, px[i + 2] = 220;
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
        out->close();
    }
    auto r = t.render("o", "--frames 0");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto in = OIIO::ImageInput::open(t.frame("o", 0).string());
    ASSERT_TRUE(in);
    const auto& spec = in->spec();
    std::vector<float> px(size_t(spec.width) * spec.height * spec.nchannels);
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    const int ar = spec.channelindex("albedo.R"), ag = spec.channelindex("albedo.G"),
              ab = spec.channelindex("albedo.B");
    auto lin = [](float b) { return b <= 0.04045f ? b / 12.92f : std::pow((b + 0.055f) / 1.055f, 2.4f); };
    const float want[3] = {lin(40 / 255.0f), lin(160 / 255.0f), lin(220 / 255.0f)};
    int textured = 0, template_colour = 0;
    for (size_t i = 0; i < size_t(spec.width) * spec.height; ++i) {
        const float* p = &px[i * spec.nchannels];
        if (std::abs(p[ar] - want[0]) < 1e-4f && std::abs(p[ag] - want[1]) < 1e-4f && std::abs(p[ab] - want[2]) < 1e-4f)
            ++textured;
        if (std::abs(p[ar] - 0.8f) < 1e-3f && std::abs(p[ag] - 0.1f) < 1e-3f) ++template_colour;
    }
    EXPECT_GT(textured, 20) << "flag pixels with the texture's colour";
    EXPECT_EQ(template_colour, 0);

    bltest::write_file(t.scene, with_texture("missing.png"));
    r = t.render("m", "--frames 0");
    EXPECT_EQ(r.exit_code, 66) << r.err;
    EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;
}
