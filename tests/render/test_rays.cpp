// Rays and packets: odd image sizes (partial 4 x 4 packets) with textures,
// depth of field and motion blur; scenes whose numbers would give Embree rays
// it aborts on are refused with a message; the Embree ISA can be forced
// (BACKLOT_EMBREE_ISA) and Embree really takes it.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "analysis/png.h"
#include "base/error.h"
#include "base/parallel.h"
#include "embree/device.h"
#include "integrator/path_tracer.h"
#include "integrator/ray_check.h"
#include "render_fixtures.h"
#include "test_util.h"

using namespace render;

namespace {

// Sets an environment variable for one scope, restoring the old value after.
class ScopedEnv {
public:
    ScopedEnv(const char* name, const std::string& value) : m_name(name) {
        if (const char* old = std::getenv(name)) m_old = old, m_had = true;
        ::setenv(name, value.c_str(), 1);
    }
    ~ScopedEnv() {
        if (m_had)
            ::setenv(m_name, m_old.c_str(), 1);
        else
            ::unsetenv(m_name);
    }

private:
    const char* m_name;
    std::string m_old;
    bool m_had = false;
};

// The ISAs of Embree's that this CPU runs, as /proc/cpuinfo tells (scripts/test does the same).
std::vector<std::string> cpu_isas() {
    std::ifstream in("/proc/cpuinfo");
    std::string line, flags;
    while (std::getline(in, line))
        if (line.rfind("flags", 0) == 0) {
            flags = " " + line.substr(line.find(':') + 1) + " ";
            break;
        }
    auto has = [&](std::initializer_list<const char*> fs) {
        for (const char* f : fs)
            if (flags.find(std::string(" ") + f + " ") == std::string::npos) return false;
        return true;
    };
    std::vector<std::string> isas;
    if (has({"sse4_2"})) isas.push_back("sse4.2");
    if (has({"avx2", "fma", "bmi1", "bmi2"})) isas.push_back("avx2");
    if (has({"avx512f", "avx512dq", "avx512cd", "avx512bw", "avx512vl"})) isas.push_back("avx512");
    return isas;
}

// Embree's verbose report ("verbose=1" prints to stdout) of a device made the
// way the renderer makes its own: stdout goes to a file meanwhile.
std::string embree_report() {
    bltest::TempDir tmp;
    const std::string file = (tmp / "embree.txt").string();
    std::fflush(stdout);
    const int saved = ::dup(1);
    const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::close(fd);
    {
        ScopedEnv verbose(CONFIG_ENV, "verbose=1");
        Device device;
    }
    std::fflush(stdout);
    ::dup2(saved, 1);
    ::close(saved);
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// The "Targets" line of the report's "Config" section: the kernels Embree enabled.
std::string enabled_targets(const std::string& report) {
    const size_t config = report.find("Config");
    if (config == std::string::npos) return "";
    const size_t targets = report.find("Targets", config);
    if (targets == std::string::npos) return "";
    return report.substr(targets, report.find('\n', targets) - targets);
}

// A textured ground-facing quad, a sphere moving across the shutter and a
// camera that moves and has a lens: every camera-ray feature at once.
RenderScene feature_scene() {
    RenderScene s;
    s.name = "features";
    s.seed = 11;
    synth::RgbImage tex(4, 4);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
            const uint8_t v = (x + y) % 2 ? 230 : 30;
            const uint8_t px[3] = {v, uint8_t(255 - v), 90};
            std::copy_n(px, 3, tex.at(x, y));
        }
    const std::string png = synth::encode_png(tex);
    s.textures.push_back(decode_texture(reinterpret_cast<const uint8_t*>(png.data()), png.size(), "checker"));
    s.materials = {Material{"checker", MaterialType::diffuse, {0.5f, 0.5f, 0.5f}},
                   Material{"ball", MaterialType::glossy, {0.2f, 0.4f, 0.8f}, 0, 0.3f, 0.04f}};
    s.materials[0].texture = 0;
    Mesh floor = bltest::quad_mesh("floor", -3, 3, -3, 3);
    floor.corner_uvs =
        std::make_shared<const std::vector<float>>(std::vector<float>{0, 0, 2, 2, 2, 0, 0, 0, 0, 2, 2, 2});
    s.meshes.push_back(std::move(floor));
    Mesh ball = bltest::sphere_mesh("ball", {0, 0.6f, 0}, 0.5f, 12, 24);
    const std::vector<float> rest = ball.positions;
    ball.evaluate = [rest](double t, float* out) {
        for (size_t i = 0; i < rest.size(); ++i) out[i] = rest[i] + (i % 3 == 0 ? 0.3f * float(t) : 0.0f);
    };
    ball.material = 1;
    s.meshes.push_back(std::move(ball));
    s.camera = bltest::look({0, 2, -4}, {0, 0.4f, 0}, 50);
    s.camera.keys[0].aperture_radius = 0.05f;
    s.camera.keys.push_back(s.camera.keys[0]);
    s.camera.keys[1].time = 10;
    s.camera.keys[1].position = {1, 2, -4};
    s.camera.shutter_open = -0.4f;
    s.camera.shutter_close = 0.4f;
    s.sun.enabled = true;
    s.sun.direction = normalize(Vec3{0.3f, 1, -0.2f});
    s.environment.kind = EnvironmentDesc::Kind::sky;
    return s;
}

RenderSettings settings_of(int w, int h, int spp) {
    RenderSettings rs;
    rs.width = w, rs.height = h, rs.spp = spp;
    rs.max_path_length = 3;
    return rs;
}

void expect_sane(const FrameImage& img, const std::string& what) {
    EXPECT_EQ(img.dropped_samples, 0u) << what;
    EXPECT_GE(img.rays, uint64_t(img.pixels()) * uint64_t(img.spp)) << what;
    for (size_t i = 0; i < img.pixels(); ++i) {
        for (int c = 0; c < 4; ++c) ASSERT_TRUE(std::isfinite(img.rgba[i * 4 + c])) << what << " pixel " << i;
        ASSERT_GE(img.rgba[i * 4 + 3], 0.0f) << what;
        ASSERT_LE(img.rgba[i * 4 + 3], 1.0f) << what;
    }
}

}  // namespace

TEST(RayCheck, RejectsWhatEmbreeAssertsOn) {
    const Vec3 o{0, 0, 0}, d{0, 0, 1};
    EXPECT_TRUE(ray_is_valid(o, d, 0, INFINITY, 0.5f));
    EXPECT_FALSE(ray_is_valid({NAN, 0, 0}, d, 0, INFINITY, 0));
    EXPECT_FALSE(ray_is_valid({1e19f, 0, 0}, d, 0, INFINITY, 0));
    EXPECT_FALSE(ray_is_valid(o, {0, 0, 0}, 0, INFINITY, 0));
    EXPECT_FALSE(ray_is_valid(o, {INFINITY, 0, 0}, 0, INFINITY, 0));
    EXPECT_FALSE(ray_is_valid(o, d, 2, 1, 0));
    EXPECT_FALSE(ray_is_valid(o, d, 0, INFINITY, 1.5f));
    EXPECT_FALSE(ray_is_valid(o, d, 0, INFINITY, NAN));
    EXPECT_EQ(clamp_ray_time(-0.1f), 0.0f);
    EXPECT_EQ(clamp_ray_time(1.1f), 1.0f);
    EXPECT_EQ(clamp_ray_time(NAN), 0.0f);
    EXPECT_EQ(clamp_ray_time(0.25f), 0.25f);
    // An inactive lane is one no kernel traces: tnear > tfar.
    RTCRayHit16 packet;
    std::memset(&packet, 0x7f, sizeof packet);
    set_lane_inactive(packet, 5);
    EXPECT_GT(packet.ray.tnear[5], packet.ray.tfar[5]);
    EXPECT_EQ(packet.ray.time[5], 0.0f);
    EXPECT_EQ(packet.hit.geomID[5], RTC_INVALID_GEOMETRY_ID);
}

// Odd sizes leave packets partly off the image. Every pixel is finite, no
// sample is dropped, and the result does not depend on how the image is cut
// into tiles or threads, so no lane sees another's data.
TEST(OddSizes, PartialPacketsWithTextureLensAndBlurAreExactAndFinite) {
    const RenderScene s = feature_scene();
    for (auto [w, h] : {std::pair{1, 1}, std::pair{3, 5}, std::pair{65, 65}}) {
        RenderSettings rs = settings_of(w, h, 4);
        const std::string what = std::to_string(w) + "x" + std::to_string(h);
        FrameImage a = render_frame(s, 2, rs);
        expect_sane(a, what);
        rs.tile_size = 4;
        synth::set_thread_count(1);
        FrameImage b = render_frame(s, 2, rs);
        synth::set_thread_count(0);
        EXPECT_EQ(a.rgba, b.rgba) << what;
        EXPECT_EQ(a.albedo, b.albedo) << what;
        EXPECT_EQ(a.motion, b.motion) << what;
    }
}

// Full HD less one pixel each way, at 1 spp: the last column and row sit in
// partial packets. The checker texture shows (both texel colours in the
// albedo pass), and the edge column matches its neighbour (same scene content).
TEST(OddSizes, Nearly1080pRendersEveryEdgePixel) {
    const RenderScene s = feature_scene();
    const int w = 1919, h = 1079;
    RenderSettings rs = settings_of(w, h, 1);
    rs.max_path_length = 1;  // direct light: the size is what is tested, not transport
    rs.crypto_ranks = 0;
    FrameImage img = render_frame(s, 0, rs);
    expect_sane(img, "1919x1079");
    bool reddish = false, greenish = false;
    for (size_t i = 0; i < img.pixels(); ++i) {
        const float r = img.albedo[i * 3], g = img.albedo[i * 3 + 1];
        reddish = reddish || (r > 0.6f && g < 0.1f);
        greenish = greenish || (g > 0.6f && r < 0.1f);
    }
    EXPECT_TRUE(reddish && greenish) << "the checker texture does not show";
    auto column_alpha = [&](int x) {
        double sum = 0;
        for (int y = 0; y < h; ++y) sum += img.rgba[(size_t(y) * w + x) * 4 + 3];
        return sum / h;
    };
    auto row_alpha = [&](int y) {
        double sum = 0;
        for (int x = 0; x < w; ++x) sum += img.rgba[(size_t(y) * w + x) * 4 + 3];
        return sum / w;
    };
    EXPECT_NEAR(column_alpha(w - 1), column_alpha(w - 2), 0.02);
    EXPECT_NEAR(row_alpha(h - 1), row_alpha(h - 2), 0.02);
    EXPECT_GT(row_alpha(h - 1), 0.5);  // the floor fills the bottom row
}

// Numbers that would reach Embree as invalid rays are refused before any
// frame with the field named (exit 65), never an Embree abort.
TEST(SceneNumbers, HugeOrDegenerateCameraAndSunAreDataErrors) {
    auto expect_data_error = [](RenderScene s, const std::string& needle) {
        try {
            render_frame(s, 0, settings_of(8, 8, 1));
            ADD_FAILURE() << "accepted: " << needle;
        } catch (const synth::Error& e) {
            EXPECT_EQ(e.code(), synth::Exit::data) << e.what();
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    RenderScene s = feature_scene();
    s.camera.keys[0].position = {1e19f, 0, 0};
    expect_data_error(s, "position");
    s = feature_scene();
    s.camera.keys[1].look_at = {NAN, 0, 0};
    expect_data_error(s, "look_at");
    s = feature_scene();
    s.camera.keys[0].look_at = s.camera.keys[0].position;
    expect_data_error(s, "look_at equals position");
    s = feature_scene();
    s.camera.keys[0].up = {0, 0, 0};
    expect_data_error(s, "up");
    s = feature_scene();
    s.camera.keys[0].fov_deg = 180;
    expect_data_error(s, "fov");
    s = feature_scene();
    s.camera.keys[0].aperture_radius = INFINITY;
    expect_data_error(s, "aperture");
    s = feature_scene();
    s.camera.shutter_open = NAN;
    expect_data_error(s, "shutter");
    s = feature_scene();
    s.camera.shutter_open = 0.5f, s.camera.shutter_close = -0.5f;
    expect_data_error(s, "shutter");
    s = feature_scene();
    s.sun.direction = {1e19f, 1e19f, 0};
    expect_data_error(s, "sun");
    s = feature_scene();
    s.sun.irradiance = {NAN, 1, 1};
    expect_data_error(s, "sun");
    // Keys that are each fine can still meet: position and look_at cross mid-way.
    s = feature_scene();
    s.camera.keys[1].position = s.camera.keys[0].look_at;  // at time 1 both are the keys' midpoint
    s.camera.keys[1].look_at = s.camera.keys[0].position;
    s.camera.keys[1].time = 2;
    try {
        render_frame(s, 1, settings_of(8, 8, 1));
        ADD_FAILURE() << "a camera at its own look_at was accepted";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), synth::Exit::data) << e.what();
        EXPECT_NE(std::string(e.what()).find("camera at frame"), std::string::npos) << e.what();
    }
}

// BACKLOT_EMBREE_ISA reaches Embree: its report lists only the forced ISA's
// kernels. An unknown name is a usage error naming the variable.
TEST(EmbreeIsa, ForcedIsaIsTheOneEmbreeEnables) {
    const std::vector<std::string> isas = cpu_isas();
    ASSERT_FALSE(isas.empty()) << "no SSE4.2 on this CPU?";
    struct Want {
        const char* isa;
        const char* widest;      // must be enabled
        const char* next_wider;  // must not be
    };
    for (const Want& w :
         {Want{"sse4.2", "SSE4.2", "AVX"}, Want{"avx2", "AVX2", "AVX512"}, Want{"avx512", "AVX512", ""}}) {
        if (std::find(isas.begin(), isas.end(), w.isa) == isas.end()) {
            std::printf("skipping %s: not supported by this CPU\n", w.isa);
            continue;
        }
        ScopedEnv isa(ISA_ENV, w.isa);
        const std::string targets = enabled_targets(embree_report());
        ASSERT_FALSE(targets.empty()) << "no Embree report for " << w.isa;
        EXPECT_NE(targets.find(std::string(" ") + w.widest + " "), std::string::npos) << w.isa << ": " << targets;
        if (*w.next_wider) {
            EXPECT_EQ(targets.find(std::string(" ") + w.next_wider), std::string::npos) << w.isa << ": " << targets;
        }
    }
    {
        ScopedEnv isa(ISA_ENV, "avx9000");
        try {
            Device device;
            ADD_FAILURE() << "unknown ISA accepted";
        } catch (const synth::Error& e) {
            EXPECT_EQ(e.code(), synth::Exit::usage);
            EXPECT_NE(e.describe().find(ISA_ENV), std::string::npos) << e.describe();
        }
    }
    if (std::find(isas.begin(), isas.end(), "avx512") == isas.end()) {
        ScopedEnv isa(ISA_ENV, "avx512");
        try {
            Device device;
            ADD_FAILURE() << "AVX-512 forced on a CPU without it";
        } catch (const synth::Error& e) {
            EXPECT_EQ(e.code(), synth::Exit::usage) << e.describe();
        }
    }
}

// Across ISAs Embree promises the same hits up to floating-point rounding, not
// bit-identical results (4- and 8-wide BVHs, different intersection code), so
// frames agree closely rather than exactly; within one ISA they are
// bit-identical (the Determinism tests, which scripts/test reruns per ISA).
TEST(EmbreeIsa, FramesAgreeAcrossIsas) {
    const std::vector<std::string> isas = cpu_isas();
    if (isas.size() < 2) GTEST_SKIP() << "this CPU runs one Embree ISA only";
    const RenderScene s = feature_scene();
    const RenderSettings rs = settings_of(48, 32, 8);
    std::vector<FrameImage> frames;
    for (const auto& isa : isas) {
        ScopedEnv env(ISA_ENV, isa);
        frames.push_back(render_frame(s, 3, rs));
        FrameImage again = render_frame(s, 3, rs);
        EXPECT_EQ(again.rgba, frames.back().rgba) << isa << " is not deterministic";
    }
    for (size_t k = 1; k < frames.size(); ++k) {
        const FrameImage &a = frames[0], &b = frames[k];
        double diff = 0, level = 0;
        size_t alpha_same = 0;
        for (size_t i = 0; i < a.pixels(); ++i) {
            for (int c = 0; c < 3; ++c)
                diff += std::abs(a.rgba[i * 4 + c] - b.rgba[i * 4 + c]), level += a.rgba[i * 4 + c];
            alpha_same += a.rgba[i * 4 + 3] == b.rgba[i * 4 + 3];
        }
        EXPECT_LT(diff / level, 0.02) << isas[0] << " vs " << isas[k];
        EXPECT_GT(double(alpha_same) / a.pixels(), 0.97) << isas[0] << " vs " << isas[k];
    }
}
