// Levels of detail in the renderer (render/embree/shared_geometry.h): the
// projected-error bound the choice rests on, the choice itself, and a grove
// rendered with levels of detail against full detail and its own noise.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "base/parallel.h"
#include "bridge/scene_bridge.h"
#include "camera/camera.h"
#include "embree/accel.h"
#include "embree/shared_geometry.h"
#include "integrator/path_tracer.h"
#include "pipeline/pipeline.h"
#include "render/synthesized_scene.h"
#include "util/murmur3.h"

using namespace render;

namespace {

CameraState camera(std::mt19937& rng) {
    std::uniform_real_distribution<float> u(-1, 1);
    CameraDesc d;
    CameraKey k;
    k.position = {u(rng) * 5, 2 + u(rng), -10 + u(rng) * 3};
    k.look_at = {u(rng), 1 + u(rng), 0};
    k.fov_deg = 30 + 30 * (u(rng) + 1);
    d.keys = {k};
    return evaluate_camera(d, 0);
}

}  // namespace

TEST(LodChoice, ProjectedPixelsBoundTheImageMotionOfSmallDisplacementsInView) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1, 1);
    const int W = 320, H = 180;
    int checked = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        const CameraState cam = camera(rng);
        const Vec3 center{u(rng) * 8, u(rng) * 2 + 1, u(rng) * 15 + 10};
        const float radius = 0.5f + 2 * (u(rng) + 1);
        const double len = 1e-3;
        const double bound = projected_pixels(cam, W, H, center, radius, len);
        // A point of the sphere and a displacement of that length in a random direction.
        Vec3 off{u(rng), u(rng), u(rng)};
        if (length(off) > 1 || length(off) == 0) continue;
        const Vec3 p = center + off * radius;
        Vec3 d = normalize(Vec3{u(rng), u(rng), u(rng)}) * float(len);
        float x0, y0, x1, y1;
        if (!camera_project(cam, W, H, p, x0, y0) || !camera_project(cam, W, H, p + d, x1, y1)) continue;
        if (x0 < 0 || x0 > W || y0 < 0 || y0 > H) continue;  // the bound is for points in view
        ++checked;
        const double moved = std::hypot(double(x1 - x0), double(y1 - y0));
        EXPECT_LE(moved, bound * 1.001) << "trial " << trial;
    }
    EXPECT_GT(checked, 200);
}

TEST(LodChoice, StretchBoundsEveryTransformedLength) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int trial = 0; trial < 500; ++trial) {
        float xf[12];
        for (float& x : xf) x = u(rng) * 3;
        const float s = max_stretch(xf);
        for (int k = 0; k < 20; ++k) {
            const Vec3 v = normalize(Vec3{u(rng), u(rng), u(rng)});
            const Vec3 w{xf[0] * v.x + xf[1] * v.y + xf[2] * v.z, xf[4] * v.x + xf[5] * v.y + xf[6] * v.z,
                         xf[8] * v.x + xf[9] * v.y + xf[10] * v.z};
            EXPECT_LE(length(w), s * 1.0001f);
        }
    }
    // A rotation times a uniform scale stretches by exactly that scale.
    const float c = std::cos(0.7f) * 2, s = std::sin(0.7f) * 2;
    const float rot[12] = {c, 0, s, 5, 0, 2, 0, 1, -s, 0, c, 3};
    EXPECT_NEAR(max_stretch(rot), 2.0f, 1e-4f);
}

TEST(LodChoice, TheChosenLevelIsTheCoarsestWithinThePixelBound) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1, 1);
    const std::vector<float> errors = {0.01f, 0.05f, 0.2f};
    int coarse = 0, full = 0;
    for (int trial = 0; trial < 1000; ++trial) {
        const CameraState cam = camera(rng);
        const Vec3 center{u(rng) * 8, 1, 5 + (u(rng) + 1) * 100};
        const float radius = 1.5f, stretch = 1 + 0.5f * (u(rng) + 1);
        const int l = choose_level(errors, stretch, cam, 1280, 720, center, radius, 0.5);
        ASSERT_GE(l, 0);
        ASSERT_LE(l, 3);
        if (l > 0) {
            EXPECT_LE(projected_pixels(cam, 1280, 720, center, radius, errors[size_t(l) - 1] * stretch), 0.5);
        }
        if (l < 3) {
            EXPECT_GT(projected_pixels(cam, 1280, 720, center, radius, errors[size_t(l)] * stretch), 0.5);
        }
        (l > 0 ? coarse : full)++;
    }
    EXPECT_GT(coarse, 50);
    EXPECT_GT(full, 50);
    // A sphere reaching the camera plane is always at full detail.
    const CameraState cam = camera(rng);
    EXPECT_EQ(choose_level(errors, 1, cam, 1280, 720, cam.position, 1, 0.5), 0);
}

namespace {

// Bamboo clumps on a slope seen from one side, near ones and far ones.
const char* GROVE = R"(version = 1
[scene]
name = "lod_grove"
frames = 12
fps = 24
seed = 9

[[template]]
name = "bamboo"
source = "sample:bamboo?vertices=2000&frames=48"
kind = "stationary"
material = { color = [0.35, 0.55, 0.2], two_sided = true }

[[region]]
template = "bamboo"
polygon = [[-14, -10], [14, -10], [14, 18], [-14, 18]]
count = 90

[[force]]
position = [0, 0, 0]
arrow = [0.8, 0.0, 0.2]

[camera]
position = [0, 2.5, -17]
look_at = [0, 2.8, 0]
fov_deg = 40

[render]
width = 96
height = 54
spp = 64
max_depth = 3
lod = true
)";

double rms(const std::vector<float>& a, const std::vector<float>& b) {
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i) s += double(a[i] - b[i]) * double(a[i] - b[i]);
    return std::sqrt(s / double(a.size()));
}

}  // namespace

TEST(LodRender, GroveWithLevelsOfDetailDiffersFromFullDetailByLessThanItsNoise) {
    const bltest::SynthesizedScene grove("lod_grove", GROVE);
    ASSERT_TRUE(grove.scene->desc.render.lod) << "[render] lod = true is parsed";
    const SceneForRender& sr = grove.render;
    ASSERT_FALSE(sr.scene.meshes.empty());
    ASSERT_FALSE(sr.scene.meshes[0].animated->levels.empty()) << "the bank holds levels of detail";

    RenderSettings rs;
    rs.width = 96, rs.height = 54, rs.spp = 64, rs.max_path_length = 3;
    const int frame = 5;
    // Levels are really used: some instances coarser, fewer triangles drawn.
    {
        AccelOptions ao;
        ao.lod = LodChoice{true, rs.lod_max_pixels, rs.width, rs.height};
        Device device;
        SceneAccel accel(device, sr.scene, ao);
        accel.update(frame);
        ASSERT_TRUE(accel.sharing());
        EXPECT_GT(accel.sharing()->coarse, int64_t(sr.scene.meshes.size()) / 2);
        EXPECT_LT(accel.sharing()->triangles_drawn, accel.sharing()->triangles_full / 2);
    }
    FrameImage full = FrameRenderer(sr.scene, rs).render(frame);
    RenderSettings with_lod = rs;
    with_lod.lod = true;
    FrameImage lod = FrameRenderer(sr.scene, with_lod).render(frame);
    RenderScene other_seed = sr.scene;
    other_seed.seed += 1;
    FrameImage noise = FrameRenderer(other_seed, rs).render(frame);
    // Where the clumps show (any Cryptomatte rank naming an instance, not the
    // ground): the LOD difference and the noise are measured there, so the sky
    // and the ground do not dilute them.
    const uint32_t ground = cryptomatte_id(sr.scene.ground.name);
    const size_t ranks = size_t(full.crypto_ranks);
    auto shows_clump = [&](const FrameImage& img, size_t i) {
        for (size_t k = 0; k < ranks; ++k) {
            const float id = img.crypto_instance[(i * ranks + k) * 2],
                        cover = img.crypto_instance[(i * ranks + k) * 2 + 1];
            uint32_t bits;
            std::memcpy(&bits, &id, 4);
            if (cover >= 0.1f && bits != ground && bits != 0) return true;
        }
        return false;
    };
    std::vector<float> a, b, c;
    for (size_t i = 0; i < full.pixels(); ++i)
        if (shows_clump(full, i) || shows_clump(lod, i))
            for (int ch = 0; ch < 3; ++ch) {
                a.push_back(full.rgba[i * 4 + size_t(ch)]);
                b.push_back(lod.rgba[i * 4 + size_t(ch)]);
                c.push_back(noise.rgba[i * 4 + size_t(ch)]);
            }
    EXPECT_GT(a.size() / 3, full.pixels() / 10) << "the clumps should show in a good part of the frame";
    const double lod_diff = rms(b, a), noise_diff = rms(c, a);
    EXPECT_GT(noise_diff, 0.0);
    EXPECT_LT(lod_diff, noise_diff) << "LOD vs full " << lod_diff << ", two seeds of full " << noise_diff;
    RecordProperty("lod_rms", std::to_string(lod_diff));
    RecordProperty("noise_rms", std::to_string(noise_diff));
    std::printf("over %zu clump pixels: LOD vs full RMS %.5f, two seeds of full %.5f\n", a.size() / 3, lod_diff,
                noise_diff);
}

TEST(LodRender, PixelsIndependentOfThreadsAndOfFramesRenderedBefore) {
    const bltest::SynthesizedScene grove("lod_grove", GROVE);
    const SceneForRender& sr = grove.render;
    RenderSettings rs;
    rs.width = 64, rs.height = 36, rs.spp = 2, rs.max_path_length = 3, rs.lod = true;
    const int before = synth::thread_count();
    synth::set_thread_count(1);
    FrameImage one = FrameRenderer(sr.scene, rs).render(6);
    synth::set_thread_count(2);
    FrameRenderer r(sr.scene, rs);
    r.render(11);
    r.render(1);
    const FrameImage two = r.render(6);
    synth::set_thread_count(before);
    EXPECT_EQ(one.rgba, two.rgba);
    EXPECT_EQ(one.crypto_instance, two.crypto_instance);
    EXPECT_EQ(one.motion, two.motion);
}
