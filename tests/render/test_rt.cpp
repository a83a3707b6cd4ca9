// Embree scene building: validation of what Embree is handed, errors, refit.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "base/error.h"
#include "embree/accel.h"
#include "io/mesh_anim.h"
#include "world/obj_scene.h"
#include "render_fixtures.h"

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
