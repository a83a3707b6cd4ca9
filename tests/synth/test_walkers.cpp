// Walkers on paths (issue 13): facing from the motion, stride-matched sliding,
// phase separation, spacing warnings, waits at a crossing, flight at height.
#include <algorithm>
#include <cmath>
#include <fstream>

#include "crowd/crowd.h"
#include "io/mesh_anim.h"
#include "pipeline/pipeline.h"
#include "rootmotion/gait.h"
#include "scene/scene_parser.h"
#include "synthesis/plan.h"
#include "test_util.h"

namespace {

using namespace synth;
namespace fs = std::filesystem;

void turn(MeshAnimation& a, double angle) {
    double c = std::cos(angle), s = std::sin(angle);
    for (size_t i = 0; i + 2 < a.positions.size(); i += 3) {
        double x = a.positions[i], z = a.positions[i + 2];
        a.positions[i] = float(c * x + s * z);
        a.positions[i + 2] = float(-s * x + c * z);
    }
}

double angle_deg(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)) * 180 / M_PI; }

fs::path clip(const std::string& name) { return bltest::shared_data() / "pc2" / (name + ".obj"); }

// A scene with one walker template on one path; returns its path.
fs::path write_scene(const fs::path& dir, const std::string& source, double scale, const std::string& path_body,
                     int frames = 96, const std::string& method = "layered") {
    fs::path f = dir / "scene.toml";
    std::ofstream o(f);
    o << "version = 1\n[scene]\nname = \"w\"\nframes = " << frames << "\nfps = 24\nseed = 3\nmethod = \"" << method
      << "\"\n[[template]]\nname = \"walker\"\nsource = \"" << source << "\"\nkind = \"dynamic\"\nscale = [" << scale
      << ", " << scale << "]\n[[path]]\ntemplate = \"walker\"\n"
      << path_body;
    return f;
}

TEST(Walkers, FacingOfTurnedClipsWithinTenDegrees) {
    BL_REQUIRE_SHARED_DATA();
    for (const char* name : {"goat", "fox", "gator", "raccoon"}) {
        MeshAnimation a = load_source(clip(name).string());
        Gait g0 = estimate_gait(a);
        ASSERT_TRUE(g0.contact) << name;
        // These clips face +z in their files (heading −90° in the RootPose convention).
        EXPECT_LT(angle_deg(g0.heading, -M_PI / 2), 10.0) << name;
        for (double deg : {37.0, 133.0, 251.0, 318.0}) {
            MeshAnimation b = a;
            double th = deg * M_PI / 180;
            turn(b, th);
            Gait g = estimate_gait(b);
            EXPECT_TRUE(g.contact) << name << " " << deg;
            // R_y(θ) adds θ to the heading.
            EXPECT_LT(angle_deg(g.heading, -M_PI / 2 + th), 10.0) << name << " turned " << deg;
            EXPECT_NEAR(g.natural_speed, g0.natural_speed, 0.15 * g0.natural_speed) << name << " " << deg;
        }
    }
}

TEST(Walkers, SlidingStaysUnderAFifthOfTheSpeedOnStraightAndCurvedPaths) {
    BL_REQUIRE_SHARED_DATA();
    bltest::TempDir dir;
    MeshAnimation a = load_source(clip("goat").string());
    turn(a, 1.1);
    write_obj_pc2((dir / "goat").string(), a);
    Gait g = estimate_gait(a);
    double scale = 0.01, v0 = g.natural_speed * scale;
    for (int curved = 0; curved < 2; ++curved) {
        std::string pts = curved ? "points = [[-8, 0], [-4, 2.5], [0, 3.4], [4, 2.5], [8, 0]]\n"
                                 : "points = [[-10, 0], [10, 0]]\n";
        fs::path f = write_scene(dir.path(), "goat.obj", scale,
                                 "count = 3\n" + pts + "speed = " + std::to_string(1.2 * v0) + "\n");
        PipelineOptions po;
        po.out_dir = dir / (curved ? "curved" : "straight");
        auto ps = prepare_scene(f, po);
        SynthesisRun run = synthesize_scene(*ps, false);
        PlanMetrics m = compute_metrics(ps->motions, ps->requests, run.plan);
        ASSERT_GT(m.foot_contacts, 0);
        EXPECT_GT(m.body_speed_mps, 0.5 * v0);
        EXPECT_LE(m.foot_sliding_ratio, 0.2) << (curved ? "curved" : "straight") << ": sliding "
                                             << m.foot_sliding_mps << " m/s at " << m.body_speed_mps << " m/s";
    }
}

// Shown source frame of group 0 at each output frame.
std::vector<int> shown_frames(const Plan& plan, int i) {
    const InstancePlan& ip = plan.instances[size_t(i)];
    int wf = 0;
    for (const Piece& p : ip.groups[0].pieces) wf = std::max(wf, p.out_start + p.length);
    std::vector<int> walk(static_cast<size_t>(wf));
    for (const Piece& p : ip.groups[0].pieces)
        for (int k = 0; k < p.length; ++k) walk[size_t(p.out_start + k)] = p.src_start + k;
    std::vector<int> out;
    for (int t = 0; t < plan.frames(); ++t) {
        float u = ip.clock.empty() ? float(t) : ip.clock[size_t(t)];
        out.push_back(walk[size_t(std::clamp(int(std::lround(u)), 0, wf - 1))]);
    }
    return out;
}

TEST(Walkers, TransitionlessClipStillBreaksLockStep) {
    BL_REQUIRE_SHARED_DATA();
    bltest::TempDir dir;
    // naive: the clip only loops (no transitions at all); 240 frames.
    fs::path f = write_scene(dir.path(), clip("fox").string(), 0.01,
                             "count = 6\npoints = [[-30, 0], [30, 0]]\nspeed = 3.5\nloop = false\n", 240, "naive");
    PipelineOptions po;
    po.out_dir = dir / "out";
    auto ps = prepare_scene(f, po);
    SynthesisRun run = synthesize_scene(*ps, false);
    ASSERT_EQ(run.plan.instances.size(), 6u);
    int worst = 0;
    for (int i = 0; i < 6; ++i)
        for (int j = i + 1; j < 6; ++j) {
            auto a = shown_frames(run.plan, i), b = shown_frames(run.plan, j);
            int r = 0;
            for (size_t t = 0; t < a.size(); ++t) {
                r = a[t] == b[t] ? r + 1 : 0;
                worst = std::max(worst, r);
            }
        }
    EXPECT_LT(worst, 100);
}

TEST(Walkers, SpacingWarningNamesThePathAndHowManyFit) {
    SceneDesc d;
    d.templates.push_back({});
    d.templates[0].name = "cow";
    d.templates[0].kind = TemplateKind::dynamic;
    PathDesc p;
    p.loc = FileLoc{"herd.toml", 12, 1};
    p.template_index = 0;
    p.count = 30;
    p.points = {{0, 0}, {20, 0}};
    p.spacing = 2.0;
    p.scale = {1, 1};
    d.paths.push_back(p);
    CrowdTemplate ct;
    ct.gait.contact = true;
    ct.gait.back = -1.6;
    ct.gait.front = 1.55;  // a 3.15 m body
    ct.gait.left = 0.4;
    ct.gait.right = -0.4;
    std::vector<std::string> w = fit_paths(d, {ct});
    ASSERT_GE(w.size(), 2u);
    std::string all = w[0] + "\n" + w[1];
    EXPECT_NE(all.find("herd.toml:12:1"), std::string::npos) << all;
    EXPECT_NE(all.find("path[0]"), std::string::npos) << all;
    EXPECT_NE(all.find("only 6 fit"), std::string::npos) << all;  // floor(20 / 3.6225) + 1
    EXPECT_EQ(d.paths[0].count, 6);
    EXPECT_GE(d.paths[0].spacing, 3.15);
}

TEST(Walkers, FootprintsNeverOverlapWhereTwoPathsCross) {
    SceneDesc d;
    d.frames = 240;
    d.fps = 24;
    d.templates.push_back({});
    d.templates[0].name = "beast";
    d.templates[0].kind = TemplateKind::dynamic;
    CrowdTemplate ct;
    ct.gait.contact = true;
    ct.gait.natural_speed = 1.0;
    ct.gait.advance.assign(12, 1.0f / 12.0f);  // 1 unit per second at 12 fps
    ct.source_fps = 12;
    ct.source_frames = 12;
    ct.gait.back = -0.8;
    ct.gait.front = 0.8;
    ct.gait.left = 0.3;
    ct.gait.right = -0.3;
    ct.dynamic = true;
    // Two herds timed to meet at the origin.
    for (int k = 0; k < 2; ++k) {
        PathDesc p;
        p.template_index = 0;
        p.count = 3;
        p.points = k == 0 ? std::vector<Vec2d>{{-10, 0}, {10, 0}} : std::vector<Vec2d>{{0, -10}, {0, 10}};
        p.spacing = 2.2;
        p.scale = {1, 1};
        p.speed.push_back(SpeedKey{{}, 0, 1.0});
        d.paths.push_back(p);
    }
    ASSERT_TRUE(fit_paths(d, {ct}).empty());
    std::vector<TemplateFootprint> fp = {{{-0.8, -0.3}, {0.8, 0.3}}};
    PlacementResult placed = place_scene_instances(d, fp);
    ASSERT_EQ(placed.instances.size(), 6u);
    CrowdPlan cp = plan_crowd(d, placed.instances, {ct});
    std::vector<CurveSampler> curves;
    for (const PathDesc& p : d.paths) curves.emplace_back(world_curve(p, 0.8));
    int overlaps = 0;
    bool someone_waited = false;
    for (int t = 0; t < d.frames; ++t) {
        std::vector<GroundBox> boxes;
        for (size_t i = 0; i < placed.instances.size(); ++i) {
            const Locomotion& lc = cp.locomotion[i];
            ASSERT_EQ(lc.arclength.size(), size_t(d.frames));
            if (t > 0 && lc.arclength[size_t(t)] == lc.arclength[size_t(t - 1)] && lc.arclength[size_t(t)] < 19.0)
                someone_waited = true;
            boxes.push_back(path_footprint(curves[size_t(placed.instances[i].path_index)], ct.gait, 1.0,
                                           lc.arclength[size_t(t)], 0.0));
        }
        for (size_t i = 0; i < boxes.size(); ++i)
            for (size_t j = i + 1; j < boxes.size(); ++j) overlaps += boxes_overlap(boxes[i], boxes[j]);
    }
    EXPECT_EQ(overlaps, 0);
    EXPECT_TRUE(someone_waited);  // the lower-priority herd yields at the crossing
}

TEST(Walkers, FlyerIsCarriedAtThePathsHeightWithoutFootLock) {
    BL_REQUIRE_SHARED_DATA();
    bltest::TempDir dir;
    fs::path f = write_scene(dir.path(), clip("raven").string(), 0.01,
                             "count = 2\npoints = [[-5, 4, 0], [5, 6, 2]]\nspeed = 2\n", 48);
    PipelineOptions po;
    po.out_dir = dir / "out";
    auto ps = prepare_scene(f, po);
    EXPECT_FALSE(ps->motions[0].gait.contact);
    SynthesisRun run = synthesize_scene(*ps, false);
    PlanMetrics m = compute_metrics(ps->motions, ps->requests, run.plan);
    EXPECT_EQ(m.foot_contacts, 0);  // null sliding: no feet
    PlanEvaluator eval(ps->motions, run.plan);
    std::vector<float> xyz(size_t(ps->templates[0].anim.num_vertices) * 3);
    for (int t = 0; t < 48; t += 8) {
        instance_world_positions(*ps, eval, 0, float(t), xyz.data());
        double ymin = 1e30, ymax = -1e30;
        for (size_t v = 1; v < xyz.size(); v += 3) {
            ymin = std::min(ymin, double(xyz[v]));
            ymax = std::max(ymax, double(xyz[v]));
        }
        EXPECT_GT(ymin, 3.0) << "frame " << t;  // a raven (about 1 m) at 4..6 m
        EXPECT_LT(ymax, 7.5) << "frame " << t;
    }
}

TEST(Walkers, PathPointsTakeAnOptionalHeight) {
    auto r = parse_scene_string(
        "version = 1\n[scene]\nname = \"p\"\n[[template]]\nname = \"b\"\nsource = \"sample:dove\"\nkind = "
        "\"dynamic\"\nforward = [0, 0, 1]\nnatural_speed = 12.5\n[[path]]\ntemplate = \"b\"\npoints = [[0, 0], [1, 3, "
        "1], [2, 0]]\nspeed = 1\n",
        "p.toml", ".");
    ASSERT_TRUE(r.ok()) << (r.diagnostics.empty() ? "" : r.diagnostics[0].message);
    ASSERT_EQ(r.scene.paths[0].heights.size(), 3u);
    EXPECT_EQ(r.scene.paths[0].heights[1], 3.0);
    EXPECT_EQ(r.scene.paths[0].points[1][1], 1.0);
    ASSERT_TRUE(r.scene.templates[0].forward.has_value());
    EXPECT_EQ(*r.scene.templates[0].natural_speed, 12.5);
    auto bad = parse_scene_string(
        "version = 1\n[scene]\nname = \"p\"\n[[template]]\nname = \"b\"\nsource = \"sample:dove\"\nkind = "
        "\"dynamic\"\nforward = [0, 1, 0]\n",
        "p.toml", ".");
    EXPECT_FALSE(bad.ok());
}

}  // namespace
