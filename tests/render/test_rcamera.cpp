// Camera: projection inverts ray generation, thin lens focuses, keys interpolate.
#include <gtest/gtest.h>

#include "camera/camera.h"
#include "integrator/path_tracer.h"
#include "render_fixtures.h"

using namespace render;

TEST(Camera, ProjectionInvertsPinholeRays) {
    CameraDesc d = bltest::look({1, 2, -6}, {0, 0.5f, 0}, 35);
    CameraState c = evaluate_camera(d, 0);
    for (float fx : {0.5f, 10.25f, 63.9f})
        for (float fy : {0.5f, 20.0f, 47.5f}) {
            Vec3 o, dir;
            camera_ray(c, 64, 48, fx, fy, 0.3f, 0.7f, o, dir);
            float px, py;
            ASSERT_TRUE(camera_project(c, 64, 48, o + dir * 7.0f, px, py));
            EXPECT_NEAR(px, fx, 1e-3);
            EXPECT_NEAR(py, fy, 1e-3);
        }
    // worldToNDC agrees with the projection, in OpenEXR's NDC: (0,0) at the
    // upper-left corner, (1,1) at the lower right, y down.
    Mat4 m = world_to_ndc(c, 64, 48);
    for (auto [fx, fy] : {std::pair{0.0f, 0.0f}, {64.0f, 48.0f}, {10.5f, 40.5f}}) {
        Vec3 o, dir;
        camera_ray(c, 64, 48, fx, fy, 0, 0, o, dir);
        Vec3 p = o + dir * 3.0f;
        float x = m.m[0] * p.x + m.m[1] * p.y + m.m[2] * p.z + m.m[3];
        float y = m.m[4] * p.x + m.m[5] * p.y + m.m[6] * p.z + m.m[7];
        float w = m.m[12] * p.x + m.m[13] * p.y + m.m[14] * p.z + m.m[15];
        EXPECT_NEAR(x / w, fx / 64, 1e-4);
        EXPECT_NEAR(y / w, fy / 48, 1e-4);
    }
    // Invertible: the z row is not zero (4x4 determinant by cofactors of a 2x2 split).
    auto at = [&](int r, int k) { return double(m.m[r * 4 + k]); };
    double det = 0;
    for (int perm = 0; perm < 24; ++perm) {
        int p[4] = {0, 1, 2, 3}, idx = perm, sign = 1;
        for (int i = 0; i < 4; ++i) {
            int j = i + idx % (4 - i);
            idx /= 4 - i;
            if (j != i) std::swap(p[i], p[j]), sign = -sign;
        }
        det += sign * at(0, p[0]) * at(1, p[1]) * at(2, p[2]) * at(3, p[3]);
    }
    EXPECT_GT(std::abs(det), 1e-6);
    // worldToCamera: OpenEXR's left-handed camera space, +z looks forward.
    Mat4 wc = world_to_camera(c);
    Vec3 ahead = c.position + c.forward * 5.0f;
    EXPECT_NEAR(wc.m[8] * ahead.x + wc.m[9] * ahead.y + wc.m[10] * ahead.z + wc.m[11], 5.0f, 1e-4);
}

TEST(Camera, ThinLensRaysMeetOnTheFocusPlane) {
    CameraDesc d = bltest::look({0, 0, -5}, {0, 0, 0}, 40);
    d.keys[0].aperture_radius = 0.2f;
    d.keys[0].focus_distance = 4;
    CameraState c = evaluate_camera(d, 0);
    Vec3 o0, d0;
    camera_ray(c, 32, 32, 9.5f, 20.5f, 0.5f, 0.5f, o0, d0);  // lens centre
    for (auto [u, v] : {std::pair{0.1f, 0.9f}, {0.95f, 0.2f}, {0.3f, 0.3f}}) {
        Vec3 o, dir;
        camera_ray(c, 32, 32, 9.5f, 20.5f, u, v, o, dir);
        EXPECT_GT(length(o - c.position), 1e-3f);
        EXPECT_LE(length(o - c.position), 0.2f + 1e-5f);
        // Both rays reach the plane at view depth 4 in the same point.
        float t0 = (4 - dot(o0 - c.position, c.forward)) / dot(d0, c.forward);
        float t1 = (4 - dot(o - c.position, c.forward)) / dot(dir, c.forward);
        Vec3 a = o0 + d0 * t0, b = o + dir * t1;
        EXPECT_LT(length(a - b), 1e-4f);
    }
}

TEST(Camera, KeysInterpolateLinearlyAndClamp) {
    CameraDesc d = bltest::look({0, 0, -5}, {0, 0, 0}, 40);
    d.keys.push_back(d.keys[0]);
    d.keys[1].time = 10;
    d.keys[1].position = {10, 0, -5};
    d.keys[1].fov_deg = 60;
    EXPECT_NEAR(evaluate_camera(d, 2.5).position.x, 2.5f, 1e-5);
    EXPECT_NEAR(evaluate_camera(d, 5).tan_half_fov, std::tan(25 * PI / 180), 1e-5);
    EXPECT_NEAR(evaluate_camera(d, -3).position.x, 0.0f, 1e-6);
    EXPECT_NEAR(evaluate_camera(d, 30).position.x, 10.0f, 1e-6);
}

// A fast-moving quad: with the shutter open its edges smear over many pixels.
TEST(MotionBlur, MovingEdgesBlurOnlyWithAnOpenShutter) {
    RenderScene s;
    Mesh m = bltest::quad_mesh("slider", -0.5f, 0.5f, -0.5f, 0.5f);
    // Keys at frames -5 and 5, x from -10 to +10: centred at frame 0, moving
    // 2 units (about 15 pixels) per frame.
    std::vector<float> moved = m.positions;
    for (size_t i = 0; i < moved.size(); i += 3) moved[i] += 10.0f, m.positions[i] -= 10.0f;
    m.positions.insert(m.positions.end(), moved.begin(), moved.end());
    m.key_start = -5;
    m.key_step = 10;
    s.meshes.push_back(m);
    s.camera = bltest::look({0, 6, 0}, {0, 0, 0}, 40, {0, 0, 1});
    s.environment.constant = Color{1};
    RenderSettings rs;
    rs.transparent_background = true;  // alpha = the ball's coverage
    rs.width = rs.height = 32;
    rs.spp = 32;
    rs.max_path_length = 1;
    auto partial = [&](float shutter) {
        s.camera.shutter_open = -shutter, s.camera.shutter_close = shutter;
        FrameImage img = render_frame(s, 0, rs);
        int n = 0;
        for (size_t i = 0; i < img.pixels(); ++i) n += img.rgba[i * 4 + 3] > 0.05f && img.rgba[i * 4 + 3] < 0.95f;
        return n;
    };
    int sharp = partial(0), blurred = partial(0.5f);
    EXPECT_GT(blurred, 3 * sharp + 40) << sharp << " vs " << blurred;
}
