// Light transport against analytic answers, and determinism.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstring>

#include "analysis/png.h"
#include "base/error.h"
#include "base/parallel.h"
#include "integrator/path_tracer.h"
#include "render_fixtures.h"
#include "test_util.h"

using namespace render;

namespace {

// Transparent sky, so that alpha is the geometry's coverage (tests select by it).
RenderSettings small(int spp = 32, int len = 6) {
    RenderSettings rs;
    rs.transparent_background = true;
    rs.width = 32;
    rs.height = 32;
    rs.spp = spp;
    rs.max_path_length = len;
    return rs;
}

// Mean of channel c over pixels whose alpha is exactly 1 (fully on geometry).
double covered_mean(const FrameImage& img, int c, int* count = nullptr) {
    double sum = 0;
    int n = 0;
    for (size_t i = 0; i < img.pixels(); ++i)
        if (img.rgba[i * 4 + 3] == 1.0f) sum += img.rgba[i * 4 + c], ++n;
    if (count) *count = n;
    return n ? sum / n : 0;
}

struct ThreadCap {
    explicit ThreadCap(int n) { synth::set_thread_count(n); }
    ~ThreadCap() { synth::set_thread_count(0); }
};

}  // namespace

// White furnace: an albedo-1 diffuse sphere under radiance 1 is invisible.
TEST(Furnace, WhiteSphereUnderUniformLightIsOne) {
    RenderSettings rs = small(64);
    rs.transparent_background = false;  // every pixel, sphere or sky, is radiance 1
    FrameImage img = render_frame(bltest::furnace_scene(1.0f), 0, rs);
    int n = 0;
    for (int c = 0; c < 3; ++c) {
        double m = covered_mean(img, c, &n);
        EXPECT_NEAR(m, 1.0, 0.01) << "channel " << c;
    }
    EXPECT_GT(n, 100);
    for (size_t i = 0; i < img.pixels(); ++i) {
        ASSERT_NEAR(img.rgba[i * 4], 1.0, 0.25) << "pixel " << i;
    }
}

// A convex sphere of albedo a: one bounce then escape, so exactly a.
TEST(Furnace, GreySphereReflectsItsAlbedo) {
    FrameImage img = render_frame(bltest::furnace_scene(0.5f), 0, small(64));
    EXPECT_NEAR(covered_mean(img, 1), 0.5, 0.006);
    // Transparent background: nothing there, premultiplied (RGB = 0 where A = 0).
    EXPECT_FLOAT_EQ(img.rgba[0], 0.0f);
    EXPECT_FLOAT_EQ(img.rgba[3], 0.0f);
    // An opaque sky is content: the environment itself, with A = 1 everywhere.
    RenderSettings rs = small(4);
    rs.transparent_background = false;
    FrameImage sky = render_frame(bltest::furnace_scene(0.5f), 0, rs);
    EXPECT_FLOAT_EQ(sky.rgba[0], 1.0f);
    for (size_t i = 0; i < sky.pixels(); ++i) ASSERT_EQ(sky.rgba[i * 4 + 3], 1.0f) << i;
}

// The same furnace lit by a constant lat-long EXR map: exercises map sampling pdfs.
TEST(Furnace, ConstantEnvironmentMapIsOne) {
    bltest::TempDir tmp;
    auto path = (tmp / "env.exr").string();
    {
        std::vector<float> px(64 * 32 * 3, 1.0f);
        auto out = OIIO::ImageOutput::create("openexr");
        ASSERT_TRUE(out->open(path, OIIO::ImageSpec(64, 32, 3, OIIO::TypeDesc::FLOAT)));
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
        out->close();
    }
    RenderScene s = bltest::furnace_scene(1.0f);
    s.environment.kind = EnvironmentDesc::Kind::map;
    s.environment.map_path = path;
    FrameImage img = render_frame(s, 0, small(64));
    EXPECT_NEAR(covered_mean(img, 0), 1.0, 0.015);
}

TEST(Environment, MissingOrOversizedMapIsAnError) {
    bltest::TempDir tmp;
    RenderScene s = bltest::furnace_scene(1.0f);
    s.environment.kind = EnvironmentDesc::Kind::map;
    s.environment.map_path = (tmp / "nope.exr").string();
    try {
        render_frame(s, 0, small(1));
        FAIL();
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), synth::Exit::no_input);
    }
    auto path = (tmp / "big.exr").string();
    std::vector<float> px(64 * 32 * 3, 1.0f);
    auto out = OIIO::ImageOutput::create("openexr");
    ASSERT_TRUE(out->open(path, OIIO::ImageSpec(64, 32, 3, OIIO::TypeDesc::FLOAT)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
    out->close();
    s.environment.map_path = path;
    s.environment.max_map_pixels = 1000;
    EXPECT_THROW(render_frame(s, 0, small(1)), synth::Error);
}

// Sun-lit Lambertian plane: radiance = albedo / pi * E * cos(theta).
TEST(Sun, LambertianPlaneFollowsTheCosineLaw) {
    RenderScene s;
    s.materials[0].base = Color{0.5f};
    s.meshes.push_back(bltest::quad_mesh("plane", -50, 50, -50, 50));
    s.camera = bltest::look({0, 5, 0}, {0, 0, 0}, 30, {0, 0, 1});
    s.environment.kind = EnvironmentDesc::Kind::none;
    s.sun.enabled = true;
    s.sun.irradiance = Color{1.0f};
    auto radiance_at = [&](float theta_deg) {
        float th = theta_deg * PI / 180;
        s.sun.direction = {std::sin(th), std::cos(th), 0};
        FrameImage img = render_frame(s, 0, small(16, 2));
        return covered_mean(img, 0);
    };
    double l0 = radiance_at(0), l60 = radiance_at(60), l75 = radiance_at(75);
    EXPECT_NEAR(l0, 0.5 / M_PI, 1e-3);
    EXPECT_NEAR(l60 / l0, 0.5, 2e-3);
    EXPECT_NEAR(l75 / l0, std::cos(75 * M_PI / 180), 2e-3);
    EXPECT_EQ(radiance_at(95), 0.0);  // sun below the plane
}

// Preetham: brighter towards the sun than opposite it, never negative.
TEST(Sky, PreethamIsBrightestNearTheSun) {
    Vec3 sun = normalize(Vec3{0.5f, 0.5f, 0.0f});
    Color near = preetham_sky(normalize(Vec3{0.55f, 0.5f, 0.05f}), sun, 3);
    Color far = preetham_sky(normalize(Vec3{-0.6f, 0.5f, 0.0f}), sun, 3);
    EXPECT_GT(luminance(near), 2 * luminance(far));
    for (int i = 0; i < 200; ++i) {
        Vec3 d = latlong_direction((i % 20 + 0.5f) / 20, (i / 20 + 0.5f) / 10);
        Color c = preetham_sky(d, sun, 4);
        EXPECT_TRUE(is_finite(c));
        EXPECT_GE(std::min(c.x, std::min(c.y, c.z)), 0.0f);
    }
    // Blue sky: zenith more blue than red.
    Color zenith = preetham_sky({0, 1, 0}, sun, 3);
    EXPECT_GT(zenith.z, zenith.x);
}

namespace {
bool same_pixels(const FrameImage& a, const FrameImage& b) {
    auto eq = [](const std::vector<float>& x, const std::vector<float>& y) {
        return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0;
    };
    return eq(a.rgba, b.rgba) && eq(a.depth, b.depth) && eq(a.normal, b.normal) && eq(a.albedo, b.albedo) &&
           eq(a.position, b.position) && eq(a.motion, b.motion) && eq(a.crypto_instance, b.crypto_instance) &&
           eq(a.crypto_template, b.crypto_template);
}
}  // namespace

TEST(Determinism, FrameAloneEqualsFrameInSequence) {
    RenderScene s = bltest::waving_scene();
    RenderSettings rs = small(8, 4);
    FrameImage alone = render_frame(s, 5, rs);
    FrameRenderer r(s, rs);
    r.render(3);
    r.render(4);
    FrameImage seq = r.render(5);
    EXPECT_TRUE(same_pixels(alone, seq));
    FrameImage other = render_frame(s, 6, rs);
    EXPECT_FALSE(same_pixels(alone, other));
}

TEST(Determinism, OneAndTwoThreadsAndTileSizesAreBitIdentical) {
    RenderScene s = bltest::waving_scene();
    RenderSettings rs = small(8, 4);
    FrameImage one, two, tiles;
    {
        ThreadCap cap(1);
        one = render_frame(s, 2, rs);
    }
    {
        ThreadCap cap(2);
        two = render_frame(s, 2, rs);
        rs.tile_size = 5;
        tiles = render_frame(s, 2, rs);
    }
    EXPECT_TRUE(same_pixels(one, two));
    EXPECT_TRUE(same_pixels(one, tiles));
}

TEST(Determinism, PreviewRefitMatchesFreshPreviewBuild) {
    RenderScene s = bltest::waving_scene();
    RenderSettings rs = small(4, 3);
    rs.preview = true;
    FrameRenderer r(s, rs);
    r.render(0);
    FrameImage refit = r.render(8);
    FrameImage fresh = render_frame(s, 8, rs);
    // Both build at frame 0 and refit to frame 8: the same BVH, the same pixels.
    EXPECT_TRUE(same_pixels(refit, fresh));
}

// Large scenes refit per-mesh BVHs built at frame 0: a frame must still not
// depend on the frames rendered before it, and must match the flat rebuild up
// to the rare tie between triangles sharing an edge.
TEST(Determinism, RefitFinalFramesMatchAloneAndTheFlatRebuild) {
    RenderScene s = bltest::waving_scene();
    RenderSettings rs = small(4, 3);
    rs.motion_blur = false;  // refit applies to single-step geometry
    rs.refit_final_triangles = 1;
    FrameRenderer r(s, rs);
    r.render(2);
    r.render(3);
    FrameImage seq = r.render(6);
    FrameImage alone = render_frame(s, 6, rs);
    EXPECT_TRUE(same_pixels(alone, seq));
    rs.refit_final_triangles = 0;
    FrameImage flat = render_frame(s, 6, rs);
    double diff = 0;
    for (size_t i = 0; i < flat.rgba.size(); ++i) diff += std::abs(flat.rgba[i] - alone.rgba[i]);
    EXPECT_LT(diff / flat.rgba.size(), 1e-4);
}

// Blurred meshes of refitting scenes refit swept bounds built at frame 0: a
// frame must not depend on the frames before it, and must match Embree's own
// motion-blur rebuild up to edge ties.
TEST(Determinism, RefitBlurredFramesMatchAloneAndTheMotionBlurRebuild) {
    RenderScene s = bltest::waving_scene();
    s.camera.shutter_open = -1.0f, s.camera.shutter_close = 1.0f;
    RenderSettings rs = small(4, 3);
    rs.refit_final_triangles = 1;
    rs.sweep_samples_per_triangle = 1e9;  // the swept geometry even for this tiny grid
    FrameRenderer r(s, rs);
    r.render(2);
    r.render(3);
    FrameImage seq = r.render(6);
    FrameImage alone = render_frame(s, 6, rs);
    EXPECT_TRUE(same_pixels(alone, seq));
    rs.refit_final_triangles = 0;
    FrameImage flat = render_frame(s, 6, rs);
    double diff = 0;
    for (size_t i = 0; i < flat.rgba.size(); ++i) diff += std::abs(flat.rgba[i] - alone.rgba[i]);
    EXPECT_LT(diff / flat.rgba.size(), 1e-4);
    rs.motion_blur = false;  // and blur does change the picture
    FrameImage sharp = render_frame(s, 6, rs);
    double blur_diff = 0;
    for (size_t i = 0; i < flat.rgba.size(); ++i) blur_diff += std::abs(flat.rgba[i] - sharp.rgba[i]);
    EXPECT_GT(blur_diff / flat.rgba.size(), 10 * diff / flat.rgba.size() + 1e-4);
}

TEST(Passes, NoNaNOrInfAnywhere) {
    RenderScene s = bltest::waving_scene();
    FrameImage img = render_frame(s, 1, small(16, 6));
    for (const auto* v : {&img.rgba, &img.depth, &img.normal, &img.albedo, &img.position, &img.motion,
                          &img.crypto_instance, &img.crypto_template})
        for (float x : *v) ASSERT_TRUE(std::isfinite(x));
    EXPECT_EQ(img.dropped_samples, 0u);
    EXPECT_GT(img.rays, img.pixels() * 16);
}

TEST(Passes, DataPassesDescribeTheFirstHit) {
    RenderScene s = bltest::furnace_scene(0.5f);
    s.template_colors = {};
    FrameImage img = render_frame(s, 0, small(4));
    const size_t c = 16 * 32 + 16;  // centre pixel: the front of the ball
    EXPECT_EQ(img.rgba[c * 4 + 3], 1.0f);
    EXPECT_NEAR(img.depth[c], 3.0f, 0.02f);
    EXPECT_NEAR(img.normal[c * 3 + 2], -1.0f, 0.02f);
    EXPECT_NEAR(img.position[c * 3 + 2], -1.0f, 0.02f);
    EXPECT_FLOAT_EQ(img.albedo[c * 3], 0.5f);
    EXPECT_EQ(img.depth[0], FLT_MAX);
    for (float m : img.motion) EXPECT_EQ(m, 0.0f);  // nothing moves
}

TEST(Passes, MotionVectorsFollowAMovingCamera) {
    RenderScene s = bltest::furnace_scene(0.5f);
    s.camera.keys.push_back(s.camera.keys[0]);
    s.camera.keys[1].time = 10;
    s.camera.keys[1].position = {1, 0, -4};  // the camera slides right by 0.1 per frame
    s.camera.keys[1].look_at = {1, 0, 0};
    FrameImage img = render_frame(s, 2, small(4));
    const size_t c = 16 * 32 + 16;
    // Right-handed camera looking +z: image right is world -x, so the ball moves
    // right in the image by 0.1 / (depth 3 * tan 15deg) * 16 pixels per frame.
    const float expect = 0.1f / (3.0f * std::tan(15.0f * PI / 180)) * 16;
    // Stored as offsets to the previous and the next frame's position, image axes.
    EXPECT_NEAR(img.motion[c * 4 + 2], expect, 0.03f);
    EXPECT_NEAR(img.motion[c * 4 + 3], 0.0f, 1e-3f);
    EXPECT_NEAR(img.motion[c * 4 + 0], -expect, 0.03f);
    EXPECT_NEAR(img.motion[c * 4 + 1], 0.0f, 1e-3f);
}

// Interpolated vertex normals follow the true sphere normal far better than facets.
TEST(Passes, SmoothNormalsApproximateTheSurface) {
    auto normal_error = [](bool smooth) {
        RenderScene s = bltest::furnace_scene(0.5f);
        s.meshes[0] = bltest::sphere_mesh("ball", {0, 0, 0}, 1.0f, 8, 16);  // coarse
        s.meshes[0].smooth_normals = smooth;
        RenderSettings rs = small(1, 1);
        FrameImage img = render_frame(s, 0, rs);
        double err = 0;
        int n = 0;
        for (size_t i = 0; i < img.pixels(); ++i) {
            if (img.rgba[i * 4 + 3] < 1) continue;
            Vec3 p{img.position[i * 3], img.position[i * 3 + 1], img.position[i * 3 + 2]};
            Vec3 nn{img.normal[i * 3], img.normal[i * 3 + 1], img.normal[i * 3 + 2]};
            err += length(nn - normalize(p)), ++n;
        }
        return err / n;
    };
    double smooth = normal_error(true), flat = normal_error(false);
    EXPECT_LT(smooth, 0.5 * flat) << smooth << " vs " << flat;
    EXPECT_LT(smooth, 0.05);
}

// Glossy and thin materials under the furnace: never create energy, lose little.
TEST(Furnace, GlossyAndThinSpheresStayNearOne) {
    for (MaterialType type : {MaterialType::glossy, MaterialType::thin}) {
        RenderScene s = bltest::furnace_scene(1.0f);
        s.materials[0].type = type;
        s.materials[0].roughness = 0.4f;
        s.materials[0].transmission = 0.5f;
        FrameImage img = render_frame(s, 0, small(64, 16));
        double m = covered_mean(img, 1);
        EXPECT_LT(m, 1.02) << int(type);
        EXPECT_GT(m, 0.85) << int(type);
    }
}

// A diffuse square textured with a 2 x 2 checker of four sRGB colours, facing
// the camera under a uniform environment of radiance 1: each quadrant's
// radiance and albedo pass equal its texel's linear colour (its only light is
// the sky over its hemisphere), top-left texel in the top-left quadrant.
TEST(Texture, CheckerPlaneShowsEachTexelInItsQuadrant) {
    const uint8_t texel[4][3] = {{230, 40, 40}, {40, 230, 40}, {40, 40, 230}, {200, 200, 200}};
    synth::RgbImage img(2, 2);
    for (int k = 0; k < 4; ++k) std::copy_n(texel[k], 3, img.at(k % 2, k / 2));
    const std::string png = synth::encode_png(img);
    RenderScene s;
    s.name = "checker";
    s.textures.push_back(decode_texture(reinterpret_cast<const uint8_t*>(png.data()), png.size(), "checker"));
    s.materials[0].base = Color{0.5f};  // replaced by the texture
    s.materials[0].texture = 0;
    Mesh m;
    m.name = "square";
    m.positions = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
    m.num_vertices = 4;
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    m.corner_uvs = std::make_shared<const std::vector<float>>(std::vector<float>{0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1});
    s.meshes.push_back(std::move(m));
    // 65 x 65 pixels over [-h, h]^2 with h = 65/64: pixel centres 16 and 48 land on
    // the texel centres x, y = -0.5 and 0.5 (the camera's right is +x, up is +y).
    // A pixel spans 1/32 texel, so bilinear filtering moves its mean by at most
    // ~1.6% of the contrast; the rest of the tolerance is noise.
    const float h = 65.0f / 64.0f, dist = 4;
    s.camera = bltest::look({0, 0, dist}, {0, 0, 0}, 2 * std::atan(h / dist) * 180 / PI);
    s.environment.kind = EnvironmentDesc::Kind::constant;
    s.environment.constant = Color{1.0f};
    RenderSettings rs = small(256, 3);
    rs.width = rs.height = 65;
    FrameImage out = render_frame(s, 0, rs);
    const int at[4][2] = {{16, 16}, {48, 16}, {16, 48}, {48, 48}};  // (x, y), y down: TL, TR, BL, BR
    for (int k = 0; k < 4; ++k) {
        const size_t i = size_t(at[k][1]) * rs.width + at[k][0];
        for (int c = 0; c < 3; ++c) {
            const float want = srgb_to_linear(texel[k][c] / 255.0f);
            EXPECT_NEAR(out.albedo[i * 3 + c], want, 0.02f) << "quadrant " << k << " channel " << c;
            EXPECT_NEAR(out.rgba[i * 4 + c], want, 0.04f) << "quadrant " << k << " channel " << c;
        }
    }
}
