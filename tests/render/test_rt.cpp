// Embree scene building: validation of what Embree is handed, errors, refit.
#include <embree3/rtcore.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "base/error.h"
#include "embree/accel.h"
#include "io/mesh_anim.h"
#include "render_fixtures.h"
#include "world/obj_scene.h"

using namespace render;

TEST(SceneAccel, NonFiniteVertexIsAClearError) {
    RenderScene s = bltest::furnace_scene(1.0f);
    s.meshes.push_back(bltest::quad_mesh("broken_quad", 0, 1, 0, 1));
    s.meshes.back().positions[4] = std::numeric_limits<float>::quiet_NaN();
    Device device;
    SceneAccel accel(device, s, AccelOptions{});
    try {
        accel.update(0);
        FAIL() << "expected an error";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), synth::Exit::data);
        EXPECT_NE(std::string(e.what()).find("broken_quad"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("vertex 1"), std::string::npos) << e.what();
    }
}

TEST(SceneAccel, EvaluatedInfinityAtALaterFrameIsCaught) {
    RenderScene s = bltest::waving_scene();
    Mesh& m = s.meshes[2];
    auto inner = m.evaluate;
    m.evaluate = [inner](double t, float* out) {
        inner(t, out);
        if (t > 4.5) out[7] = std::numeric_limits<float>::infinity();
    };
    Device device;
    SceneAccel accel(device, s, AccelOptions{});
    EXPECT_NO_THROW(accel.update(1));
    try {
        accel.update(5);
        FAIL() << "expected an error";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), synth::Exit::data);
        EXPECT_NE(std::string(e.what()).find("sheet2"), std::string::npos) << e.what();
    }
}

TEST(SceneAccel, HugeCoordinatesAreRejected) {
    RenderScene s = bltest::furnace_scene(1.0f);
    s.meshes[0].positions[0] = 1e20f;
    Device device;
    SceneAccel accel(device, s, AccelOptions{});
    EXPECT_THROW(accel.update(0), synth::Error);
}

TEST(SceneAccel, OutOfRangeIndexIsRejectedBeforeEmbree) {
    RenderScene s = bltest::furnace_scene(1.0f);
    s.meshes[0].triangles[3][1] = s.meshes[0].num_vertices;
    Device device;
    try {
        SceneAccel accel(device, s, AccelOptions{});
        FAIL() << "expected an error";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), synth::Exit::data);
        EXPECT_NE(std::string(e.what()).find("ball"), std::string::npos);
    }
}

TEST(SceneAccel, BuffersFollowTheFrameAndBlurKeepsTwoSteps) {
    RenderScene s = bltest::waving_scene();
    for (bool preview : {false, true}) {
        Device device;
        SceneAccel accel(device, s, AccelOptions{preview, true, true});
        EXPECT_TRUE(accel.blurred());
        EXPECT_EQ(accel.num_objects(), int(s.meshes.size()) + 1);
        EXPECT_EQ(accel.ground_id(), int(s.meshes.size()));
        std::vector<float> expect(size_t(s.meshes[0].num_vertices) * 3);
        for (int f : {0, 3, 10}) {
            accel.update(f);
            const AccelObject& o = accel.object(0);
            s.meshes[0].positions_at(f + s.camera.shutter_open, expect.data());
            for (size_t k = 0; k < expect.size(); ++k) ASSERT_EQ(o.open[k], expect[k]);
            s.meshes[0].positions_at(f + s.camera.shutter_close, expect.data());
            for (size_t k = 0; k < expect.size(); ++k) ASSERT_EQ(o.close[k], expect[k]);
            s.meshes[0].positions_at(f + s.camera.shutter_open + 1, expect.data());
            for (size_t k = 0; k < expect.size(); ++k) ASSERT_EQ(o.next[k], expect[k]);
        }
        EXPECT_EQ(device.error_count(), 0);
    }
}

// Refitting scenes bound each blurred triangle over the shutter and intersect
// it at the ray's time themselves: the hits must be those of Embree's own
// motion-blur triangles (flat rebuild), up to ties on shared edges.
TEST(SceneAccel, SweptBlurGeometryHitsWhatEmbreeMotionBlurHits) {
    RenderScene s = bltest::waving_scene();
    s.camera.shutter_open = -2.0f, s.camera.shutter_close = 2.0f;  // large motion
    Device device;
    AccelOptions swept_opts{false, true, false};
    swept_opts.refit_final_triangles = 1;
    AccelOptions flat_opts = swept_opts;
    flat_opts.refit_final_triangles = 0;
    SceneAccel swept(device, s, swept_opts), flat(device, s, flat_opts);
    ASSERT_TRUE(swept.refits());
    ASSERT_FALSE(flat.refits());
    swept.update(2);
    swept.update(7);
    flat.update(7);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    uint64_t state = 99;
    auto next = [&] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return float(state >> 40) * 0x1p-24f;
    };
    int hits = 0, sheet_hits = 0, differ = 0, occl_differ = 0;
    const int n = 4000;
    for (int i = 0; i < n; ++i) {
        // From in front of the sheets towards them, at a random shutter time.
        const float o[3] = {-2.5f + 5 * next(), 0.2f + next(), -3.0f};
        const float target[3] = {-2 + 4 * next(), 0.1f + 1.2f * next(), 0.5f * next() - 0.25f};
        const float time = next();
        auto shoot = [&](const SceneAccel& a) {
            RTCRayHit rh;
            rh.ray.org_x = o[0], rh.ray.org_y = o[1], rh.ray.org_z = o[2];
            rh.ray.dir_x = target[0] - o[0], rh.ray.dir_y = target[1] - o[1], rh.ray.dir_z = target[2] - o[2];
            rh.ray.tnear = 0, rh.ray.tfar = INFINITY, rh.ray.time = time;
            rh.ray.mask = ~0u, rh.ray.id = 0, rh.ray.flags = 0;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(a.handle(), &ctx, &rh);
            RTCRay sr = rh.ray;
            sr.tfar = INFINITY;
            rtcOccluded1(a.handle(), &ctx, &sr);
            return std::make_pair(rh, sr.tfar < 0);
        };
        auto [a, a_occ] = shoot(swept);
        auto [b, b_occ] = shoot(flat);
        occl_differ += a_occ != b_occ;
        if (a.hit.geomID != b.hit.geomID || a.hit.primID != b.hit.primID) {
            ++differ;
            continue;
        }
        if (a.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        ++hits;
        sheet_hits += int(a.hit.geomID) != swept.ground_id();
        EXPECT_NEAR(a.ray.tfar, b.ray.tfar, 1e-4f * b.ray.tfar);
        EXPECT_NEAR(a.hit.u, b.hit.u, 1e-3f);
        EXPECT_NEAR(a.hit.v, b.hit.v, 1e-3f);
        const float na = std::sqrt(a.hit.Ng_x * a.hit.Ng_x + a.hit.Ng_y * a.hit.Ng_y + a.hit.Ng_z * a.hit.Ng_z);
        const float nb = std::sqrt(b.hit.Ng_x * b.hit.Ng_x + b.hit.Ng_y * b.hit.Ng_y + b.hit.Ng_z * b.hit.Ng_z);
        const float cosang = (a.hit.Ng_x * b.hit.Ng_x + a.hit.Ng_y * b.hit.Ng_y + a.hit.Ng_z * b.hit.Ng_z) / (na * nb);
        EXPECT_GT(cosang, 0.9999f);  // same orientation too
    }
    EXPECT_GT(sheet_hits, n / 10);  // the rays do exercise the moving sheets
    EXPECT_GT(hits, n / 2);
    EXPECT_LT(differ, n / 200) << differ;
    EXPECT_LT(occl_differ, n / 200) << occl_differ;
    EXPECT_EQ(device.error_count(), 0);
}

TEST(Mesh, KeyedPositionsInterpolateAndClamp) {
    Mesh m = bltest::quad_mesh("q", 0, 1, 0, 1);
    std::vector<float> second = m.positions;
    for (size_t i = 1; i < second.size(); i += 3) second[i] += 2.0f;
    m.positions.insert(m.positions.end(), second.begin(), second.end());
    m.key_start = 10;
    m.key_step = 2;
    float out[12];
    m.positions_at(11, out);
    EXPECT_FLOAT_EQ(out[1], 1.0f);
    m.positions_at(0, out);
    EXPECT_FLOAT_EQ(out[1], 0.0f);
    m.positions_at(99, out);
    EXPECT_FLOAT_EQ(out[1], 2.0f);
}

TEST(Mesh, FromAnimationPlaysItsFrames) {
    synth::MeshAnimation anim;
    anim.num_vertices = 3;
    anim.num_frames = 3;
    anim.triangles = {{0, 1, 2}};
    for (int f = 0; f < 3; ++f)
        for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) anim.positions.push_back(v + f);
    Mesh m = mesh_from_animation(anim, "tri", 10);
    float out[9];
    m.positions_at(11.5, out);
    EXPECT_FLOAT_EQ(out[0], 1.5f);
    m.positions_at(0, out);
    EXPECT_FLOAT_EQ(out[0], 0.0f);
    EXPECT_FALSE(m.is_static());
    anim.positions[4] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(mesh_from_animation(anim, "tri"), synth::Error);
}
