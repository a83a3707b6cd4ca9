// One camera evaluation: the renderer's camera at any time is the scene's
// (synth::camera_at, compare's framing), also when built from render_scene.bin alone.
#include <gtest/gtest.h>

#include <numbers>

#include "bank/render_bank.h"
#include "bridge/scene_bridge.h"
#include "camera/camera.h"
#include "pipeline/pipeline.h"
#include "render/synthesized_scene.h"
#include "scene/constraints.h"

using namespace render;

namespace {

// Animated keys (position, look_at, fov), a tilted up and a thin lens, under motion blur.
const char* DOF_SCENE = R"(version = 1
[scene]
name = "camera_dof"
frames = 12
fps = 24
seed = 5

[[template]]
name = "flag"
source = "sample:flag"
kind = "stationary"
material = { color = [0.78, 0.12, 0.10], two_sided = true, transmission = 0.3 }

[[region]]
template = "flag"
polygon = [[-4, 0], [4, 0], [4, 6], [-4, 6]]
count = 6

[[force]]
position = [0, 0, 0]
arrow = [0.8, 0.0, 0.2]

[camera]
position = [0, 2.2, -9]
look_at = [0, 1.4, 3]
up = [0.05, 1, 0]
fov_deg = 42
aperture = 0.35
focus_distance = 9.5
keys = [ { frame = 0, position = [-2.5, 2.0, -9], look_at = [0.5, 1.4, 3], fov_deg = 38 },
         { frame = 11, position = [3.0, 2.8, -7.5], look_at = [-0.7, 1.2, 2], fov_deg = 50 } ]

[render]
width = 160
height = 90
spp = 16
max_depth = 3
shutter = 0.5
)";

void expect_same_pose(const synth::CameraPose& a, const synth::CameraPose& b) {
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.position, b.position);
    EXPECT_EQ(a.look_at, b.look_at);
    EXPECT_EQ(a.up, b.up);
    EXPECT_EQ(a.fov_deg, b.fov_deg);
    EXPECT_EQ(a.aperture_radius, b.aperture_radius);
    EXPECT_EQ(a.focus_distance, b.focus_distance);
}

void expect_same_state(const CameraState& a, const CameraState& b) {
    for (auto [x, y] : {std::pair{a.position, b.position}, {a.forward, b.forward}, {a.right, b.right}, {a.up, b.up}}) {
        EXPECT_EQ(x.x, y.x);
        EXPECT_EQ(x.y, y.y);
        EXPECT_EQ(x.z, y.z);
    }
    EXPECT_EQ(a.tan_half_fov, b.tan_half_fov);
    EXPECT_EQ(a.aperture_radius, b.aperture_radius);
    EXPECT_EQ(a.focus_distance, b.focus_distance);
}

}  // namespace

TEST(CameraEval, RendererCameraIsTheScenesCameraAtEveryShutterTime) {
    const bltest::SynthesizedScene dof("camera_dof", DOF_SCENE);
    const synth::CameraDesc& scene_camera = dof.scene->desc.camera;
    const SceneForRender& sr = dof.render;
    const CameraDesc& cam = sr.scene.camera;
    ASSERT_EQ(cam.keys.size(), 2u);
    EXPECT_EQ(cam.shutter_open, -0.25f);
    EXPECT_EQ(cam.shutter_close, 0.25f);
    // The same keys again from render_scene.bin's bytes alone (a farm node has no scene file).
    const synth::RenderSceneFile bank =
        synth::decode_render_scene(synth::encode_render_scene(sr.files->scene), "render_scene.bin");
    const std::vector<synth::CameraPose> bank_keys = synth::camera_pose_keys(bank.camera);

    // Frame times and shutter ends, before, between and after the keys.
    for (double frame : {-2.0, 0.0, 0.25, 3.0, 5.5, 7.75, 10.75, 11.0, 14.0}) {
        for (double t : {frame + cam.shutter_open, frame, frame + cam.shutter_close}) {
            SCOPED_TRACE(t);
            const synth::CameraPose want = synth::camera_at(scene_camera, t);
            expect_same_pose(synth::camera_pose_at(cam.keys, t), want);
            expect_same_pose(synth::camera_pose_at(bank_keys, t), want);
            expect_same_state(evaluate_camera(cam, t), camera_state(want));
        }
    }
    // Every keyed field is live: between the keys the camera moves and zooms,
    // and up and the lens come from [camera] (radius = aperture / 2).
    const synth::CameraPose mid = synth::camera_at(scene_camera, 5.5);
    EXPECT_DOUBLE_EQ(mid.position[0], 0.25);
    EXPECT_DOUBLE_EQ(mid.position[2], -8.25);
    EXPECT_DOUBLE_EQ(mid.look_at[1], 1.3);
    EXPECT_DOUBLE_EQ(mid.fov_deg, 44);
    EXPECT_EQ(mid.up, (std::array<double, 3>{0.05, 1, 0}));
    EXPECT_DOUBLE_EQ(mid.aperture_radius, 0.175);
    EXPECT_DOUBLE_EQ(mid.focus_distance, 9.5);
    const CameraState s = evaluate_camera(cam, 5.5);
    EXPECT_FLOAT_EQ(s.aperture_radius, 0.175f);
    EXPECT_FLOAT_EQ(s.focus_distance, 9.5f);
    EXPECT_FLOAT_EQ(s.tan_half_fov, float(std::tan(22 * std::numbers::pi / 180)));
}

TEST(CameraEval, PoseInterpolatesEveryFieldAndClamps) {
    synth::CameraPose a, b;
    a.time = 2, b.time = 6;
    b.position = {4, 0, -10};
    b.look_at = {0, 4, 0};
    b.up = {1, 1, 0};
    b.fov_deg = 60;
    b.aperture_radius = 0.5;
    b.focus_distance = 8;
    const std::vector<synth::CameraPose> keys{a, b};
    const synth::CameraPose q = synth::camera_pose_at(keys, 3);  // a quarter of the way
    EXPECT_EQ(q.time, 3);
    EXPECT_EQ(q.position, (std::array<double, 3>{1, 0, -10}));
    EXPECT_EQ(q.look_at, (std::array<double, 3>{0, 1, 0}));
    EXPECT_EQ(q.up, (std::array<double, 3>{0.25, 1, 0}));
    EXPECT_EQ(q.fov_deg, 45);
    EXPECT_EQ(q.aperture_radius, 0.125);
    EXPECT_EQ(q.focus_distance, 2);
    EXPECT_EQ(synth::camera_pose_at(keys, -7).position, a.position);
    EXPECT_EQ(synth::camera_pose_at(keys, 99).fov_deg, 60);
    EXPECT_EQ(synth::camera_pose_at({}, 4).position, synth::CameraPose{}.position);
}
