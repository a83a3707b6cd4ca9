// Walkers on paths (issue 13): facing from the motion, stride-matched sliding,
// phase separation, spacing warnings, waits at a crossing, flight at height.
#include <algorithm>
#include <cmath>
#include <fstream>

#include "crowd/crowd.h"
#include "io/mesh_anim.h"
#include "pipeline/pipeline.h"
#include "rootmotion/gait.h"
#include "rootmotion/path_curve.h"
#include "sample/samples.h"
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

// A one-template scene of a contact walker at 1 unit per second (12 fps, 12 frames) whose ground
// footprint is half_length ahead and behind and half_width to each side.
CrowdTemplate beast_scene(SceneDesc& d, int frames, double half_length, double half_width) {
    d.frames = frames;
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
    ct.gait.back = -half_length;
    ct.gait.front = half_length;
    ct.gait.left = half_width;
    ct.gait.right = -half_width;
    ct.dynamic = true;
    return ct;
}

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

// A path scene prepared (outputs under `out`), synthesized from scratch and measured.
struct PathRun {
    std::unique_ptr<PreparedScene> ps;
    SynthesisRun run;
    PlanMetrics metrics;
};
PathRun run_paths(const fs::path& scene, const fs::path& out) {
    PipelineOptions po;
    po.out_dir = out;
    PathRun r;
    r.ps = prepare_scene(scene, po);
    r.run = synthesize_scene(*r.ps, false);
    r.metrics = compute_metrics(r.ps->motions, r.ps->requests, r.run.plan);
    return r;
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

// Flyers have no stance feet: the facing comes from the wing beat (tips sweep
// forward on the downstroke). The "3 Dreams of Black" birds face +z in their files.
TEST(Walkers, FacingOfTurnedFlyersWithinTenDegrees) {
    BL_REQUIRE_SHARED_DATA();
    for (const char* name : {"hummingbird", "raven", "vulture", "eagle", "owl"}) {
        MeshAnimation a = load_source(clip(name).string());
        for (double deg : {0.0, 71.0, 164.0, 229.0, 305.0}) {
            MeshAnimation b = a;
            double th = deg * M_PI / 180;
            turn(b, th);
            Gait g = estimate_gait(b);
            EXPECT_FALSE(g.contact) << name;
            EXPECT_LT(angle_deg(g.heading, -M_PI / 2 + th), 10.0) << name << " turned " << deg;
        }
    }
}

// The built-in in-place walker: facing and natural speed from its stance feet
// whichever way it is turned (it faces +z and walks 1.2 m/s as generated).
TEST(Walkers, SampleQuadrupedFacingAndSpeedFromItsFeet) {
    MeshAnimation a = make_sample("quadruped");
    for (double deg : {0.0, 58.0, 147.0, 212.0, 333.0}) {
        MeshAnimation b = a;
        double th = deg * M_PI / 180;
        turn(b, th);
        Gait g = estimate_gait(b);
        ASSERT_TRUE(g.contact) << deg;
        EXPECT_FALSE(g.from_root_motion);
        EXPECT_LT(angle_deg(g.heading, -M_PI / 2 + th), 5.0) << "turned " << deg;
        EXPECT_NEAR(g.natural_speed, 1.2, 0.12) << "turned " << deg;
        EXPECT_GT(g.length(), 1.4);
    }
}

// Sliding / speed of one walker clip on a straight and a curved path (scene
// units per second, the instance scale applied).
void expect_planted(const fs::path& dir, const fs::path& source, double scale, double v0, const char* what) {
    // Long enough that the walkers are still under way after 96 frames.
    const double k = std::max(1.0, 1.2 * v0 * 5.0 / 16.0);
    auto pt = [k](double x, double z) { return "[" + std::to_string(k * x) + ", " + std::to_string(k * z) + "]"; };
    for (int curved = 0; curved < 2; ++curved) {
        std::string pts = curved ? "points = [" + pt(-8, 0) + ", " + pt(-4, 2.5) + ", " + pt(0, 3.4) + ", " +
                                       pt(4, 2.5) + ", " + pt(8, 0) + "]\n"
                                 : "points = [" + pt(-10, 0) + ", " + pt(10, 0) + "]\n";
        fs::path f = write_scene(dir, source.string(), scale,
                                 "count = 3\n" + pts + "speed = " + std::to_string(1.2 * v0) + "\n");
        PathRun r = run_paths(f, dir / (std::string(what) + (curved ? "_curved" : "_straight")));
        const PlanMetrics& m = r.metrics;
        ASSERT_GT(m.foot_contacts, 0) << what;
        EXPECT_GT(m.body_speed_mps, 0.5 * v0) << what;
        EXPECT_LE(m.foot_sliding_ratio, 0.2) << what << (curved ? " curved" : " straight") << ": sliding "
                                             << m.foot_sliding_mps << " m/s at " << m.body_speed_mps << " m/s";
    }
}

TEST(Walkers, SampleQuadrupedKeepsItsFeetPlantedOnStraightAndCurvedPaths) {
    bltest::TempDir dir;
    MeshAnimation a = make_sample("quadruped");
    turn(a, 2.3);
    write_obj_pc2((dir / "beast").string(), a);
    expect_planted(dir.path(), dir / "beast.obj", 1.0, estimate_gait(a).natural_speed, "quadruped");
}

// A hopper, a galloper with a flight phase, a many-legged crawler whose body
// wobbles and a sideways walker: the stance lock holds for each.
TEST(Walkers, HoppersCrawlersAndGallopersKeepTheirFeetPlanted) {
    BL_REQUIRE_SHARED_DATA();
    bltest::TempDir dir;
    for (const char* name : {"rabbit", "mountainlion", "centipede", "crab", "toad"}) {
        MeshAnimation a = load_source(clip(name).string());
        turn(a, 0.7);
        write_obj_pc2((dir / name).string(), a);
        expect_planted(dir.path(), dir / (std::string(name) + ".obj"), 0.01, estimate_gait(a).natural_speed * 0.01,
                       name);
    }
}

// Outside the rate limits the walker keeps the nearest limit and the scene warns.
TEST(Walkers, RateOutsideTheLimitsWarnsAndKeepsTheNearestLimit) {
    for (double speed : {3.0, 0.3}) {
        SceneDesc d;
        CrowdTemplate ct = beast_scene(d, 48, 0.5, 0.2);
        PathDesc p;
        p.loc = FileLoc{"fast.toml", 9, 1};
        p.template_index = 0;
        p.count = 1;
        p.points = {{-50, 0}, {50, 0}};
        p.scale = {1, 1};
        p.speed.push_back(SpeedKey{{}, 0, speed});
        d.paths.push_back(p);
        ASSERT_TRUE(fit_paths(d, {ct}).empty());
        std::vector<TemplateFootprint> fp = {{{-0.5, -0.2}, {0.5, 0.2}}};
        PlacementResult placed = place_scene_instances(d, fp);
        ASSERT_EQ(placed.instances.size(), 1u);
        CrowdPlan cp = plan_crowd(d, placed.instances, {ct});
        ASSERT_EQ(cp.warnings.size(), 1u) << speed;
        EXPECT_NE(cp.warnings[0].find("fast.toml:9:1"), std::string::npos) << cp.warnings[0];
        EXPECT_NE(cp.warnings[0].find("limits 0.6..1.6"), std::string::npos) << cp.warnings[0];
        EXPECT_NE(cp.warnings[0].find("\"beast\""), std::string::npos) << cp.warnings[0];
        EXPECT_NE(cp.warnings[0].find(speed > 1 ? "plays at 1.6 x" : "plays at 0.6 x"), std::string::npos)
            << cp.warnings[0];
        const Locomotion& lc = cp.locomotion[0];
        // Source frames per output frame at full pace: the clamped rate x 12 / 24.
        double rate = (lc.clock[40] - lc.clock[20]) / 20.0 * 24.0 / 12.0;
        EXPECT_NEAR(rate, speed > 1 ? 1.6 : 0.6, 1e-3) << speed;
        // Feet stay planted: the body covers the stride of the frames it shows.
        EXPECT_NEAR(lc.arclength[40] - lc.arclength[20], (lc.clock[40] - lc.clock[20]) / 12.0, 1e-3);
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
        std::string pts =
            curved ? "points = [[-8, 0], [-4, 2.5], [0, 3.4], [4, 2.5], [8, 0]]\n" : "points = [[-10, 0], [10, 0]]\n";
        fs::path f = write_scene(dir.path(), "goat.obj", scale,
                                 "count = 3\n" + pts + "speed = " + std::to_string(1.2 * v0) + "\n");
        PathRun r = run_paths(f, dir / (curved ? "curved" : "straight"));
        const PlanMetrics& m = r.metrics;
        ASSERT_GT(m.foot_contacts, 0);
        EXPECT_GT(m.body_speed_mps, 0.5 * v0);
        EXPECT_LE(m.foot_sliding_ratio, 0.2) << (curved ? "curved" : "straight") << ": sliding " << m.foot_sliding_mps
                                             << " m/s at " << m.body_speed_mps << " m/s";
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
    CrowdTemplate ct = beast_scene(d, 240, 0.8, 0.3);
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

// A loop: the leader comes round behind the last walker. Nobody stops for it
// (braking cannot dodge what comes from behind) and no footprints overlap.
TEST(Walkers, LoopWalkersKeepTheirSpacingAndNeverOverlap) {
    SceneDesc d;
    d.frames = 240;
    d.fps = 24;
    d.templates.push_back({});
    d.templates[0].name = "beast";
    d.templates[0].kind = TemplateKind::dynamic;
    CrowdTemplate ct;
    ct.gait.contact = true;
    ct.gait.natural_speed = 1.0;
    // A stride that surges and slows within the cycle, as real ones do.
    for (int f = 0; f < 12; ++f) ct.gait.advance.push_back(float((1.0 + 0.6 * std::sin(2 * M_PI * f / 12)) / 12.0));
    ct.source_fps = 12;
    ct.source_frames = 12;
    ct.gait.back = -0.8;
    ct.gait.front = 0.8;
    ct.gait.left = 0.3;
    ct.gait.right = -0.3;
    ct.dynamic = true;
    PathDesc p;
    p.template_index = 0;
    p.count = 5;
    const double R = 2.0;
    for (int k = 0; k < 24; ++k) p.points.push_back({R * std::cos(2 * M_PI * k / 24), R * std::sin(2 * M_PI * k / 24)});
    p.loop = true;
    p.scale = {1, 1};
    p.speed.push_back(SpeedKey{{}, 0, 1.0});
    d.paths.push_back(p);
    ASSERT_TRUE(fit_paths(d, {ct}).empty());
    std::vector<TemplateFootprint> fp = {{{-0.8, -0.3}, {0.8, 0.3}}};
    PlacementResult placed = place_scene_instances(d, fp);
    ASSERT_EQ(placed.instances.size(), 5u);
    CrowdPlan cp = plan_crowd(d, placed.instances, {ct});
    CurveSampler curve(world_curve(d.paths[0], 0.8));
    int overlaps = 0;
    for (int t = 0; t < d.frames; ++t) {
        std::vector<GroundBox> boxes;
        for (size_t i = 0; i < 5; ++i)
            boxes.push_back(path_footprint(curve, ct.gait, 1.0, cp.locomotion[i].arclength[size_t(t)], 0.0));
        for (size_t i = 0; i < boxes.size(); ++i)
            for (size_t j = i + 1; j < boxes.size(); ++j) overlaps += boxes_overlap(boxes[i], boxes[j]);
    }
    EXPECT_EQ(overlaps, 0);
    // Each walks about as far as the others (10 s at about 1 unit/s).
    for (size_t i = 0; i < 5; ++i) {
        double walked = cp.locomotion[i].arclength.back() - cp.locomotion[i].arclength.front();
        EXPECT_GT(walked, 8.0) << "instance " << i;
    }
}

TEST(Walkers, FlyerIsCarriedAtThePathsHeightWithoutFootLock) {
    BL_REQUIRE_SHARED_DATA();
    bltest::TempDir dir;
    fs::path f = write_scene(dir.path(), clip("raven").string(), 0.01,
                             "count = 2\npoints = [[-5, 4, 0], [5, 6, 2]]\nspeed = 2\n", 48);
    PathRun r = run_paths(f, dir / "out");
    const PlanMetrics& m = r.metrics;
    EXPECT_FALSE(r.ps->motions[0].gait.contact);
    EXPECT_EQ(m.foot_contacts, 0);  // null sliding: no feet
    PlanEvaluator eval(r.ps->motions, r.run.plan);
    std::vector<float> xyz(size_t(r.ps->templates[0].anim.num_vertices) * 3);
    for (int t = 0; t < 48; t += 8) {
        instance_world_positions(*r.ps, eval, 0, float(t), xyz.data());
        double ymin = 1e30, ymax = -1e30;
        for (size_t v = 1; v < xyz.size(); v += 3) {
            ymin = std::min(ymin, double(xyz[v]));
            ymax = std::max(ymax, double(xyz[v]));
        }
        EXPECT_GT(ymin, 3.0) << "frame " << t;  // a raven (about 1 m) at 4..6 m
        EXPECT_LT(ymax, 7.5) << "frame " << t;
    }
}

// A flyer has no feet a crossfade would slide, so its loop wrap is blended
// like a stationary clip's: the eagle, whose wrap jumps at 2.14 x the clip's own
// acceleration, does not pop on its path (it did when played raw).
TEST(Walkers, FlyersLoopWrapIsBlendedOnItsPath) {
    BL_REQUIRE_SHARED_DATA();
    bltest::TempDir dir;
    fs::path f = write_scene(dir.path(), clip("eagle").string(), 0.01,
                             "count = 2\npoints = [[-6, 5, 0], [6, 5, 1]]\nspeed = 1.5\n", 96);
    PathRun r = run_paths(f, dir / "out");
    const PlanMetrics& m = r.metrics;
    ASSERT_FALSE(r.ps->motions[0].gait.contact);
    EXPECT_LE(m.pop_ratio, 2.0);
    EXPECT_GT(m.pop_ratio, 0.0);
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

// Every creature of ../shared/data is read as its README says it moves,
// whichever way it is turned: walkers, crawlers and hoppers stand on stance
// feet that move with the ground; birds (whose lowest parts, the wing tips at
// the bottom of the stroke, reach "the ground" too) and the fish have no
// ground contact. The built-in walking dove and quadruped walk.
TEST(Walkers, EveryClipIsReadAsWalkingOrFlyingWhicheverWayItFaces) {
    BL_REQUIRE_SHARED_DATA();
    const fs::path data = bltest::shared_data();
    struct Case {
        fs::path source;
        bool walks;
    };
    std::vector<Case> cases;
    for (const char* w : {"bearBrown", "centipede", "chowchow", "crab", "deer", "fox", "gator", "goat", "mountainlion",
                          "rabbit", "raccoon", "toad"})
        cases.push_back({clip(w), true});
    for (const char* f : {"eagle", "fish1", "hummingbird", "owl", "raven", "vulture"})
        cases.push_back({clip(f), false});
    cases.push_back({data / "objseq" / "wolf", true});
    cases.push_back({data / "objseq" / "flamingo", false});
    cases.push_back({data / "gltf" / "Horse.glb", true});
    cases.push_back({data / "gltf" / "Flamingo.glb", false});
    cases.push_back({data / "gltf" / "Parrot.glb", false});
    for (const Case& c : cases) {
        MeshAnimation a = load_source(c.source.string());
        for (double deg : {0.0, 83.0, 197.0, 289.0}) {
            MeshAnimation b = a;
            turn(b, deg * M_PI / 180);
            Gait g = estimate_gait(b);
            EXPECT_EQ(g.contact, c.walks) << c.source.filename() << " turned " << deg;
            // All of them face +z in their files.
            EXPECT_LT(angle_deg(g.heading, -M_PI / 2 + deg * M_PI / 180), 10.0)
                << c.source.filename() << " turned " << deg;
        }
    }
    for (const char* s : {"dove", "quadruped"}) EXPECT_TRUE(estimate_gait(make_sample(s)).contact) << s;
}

// The scene's word wins over the detection: `locomotion = "fly"` carries a
// walker without a foot lock, `"walk"` plants the stance feet of a clip read
// as a flyer; anything else is an error at its line.
TEST(Walkers, LocomotionKeyOverridesTheDetection) {
    BL_REQUIRE_SHARED_DATA();
    bltest::TempDir dir;
    auto scene = [&](const std::string& source, const std::string& locomotion) {
        fs::path f = dir / "loco.toml";
        std::ofstream o(f);
        o << "version = 1\n[scene]\nname = \"l\"\nframes = 24\nfps = 24\n[[template]]\nname = \"t\"\nsource = \""
          << source << "\"\nkind = \"dynamic\"\nscale = [0.01, 0.01]\nlocomotion = \"" << locomotion
          << "\"\n[[path]]\ntemplate = \"t\"\npoints = [[-5, 0], [5, 0]]\nspeed = 1\n";
        return f;
    };
    PipelineOptions po;
    po.out_dir = dir / "out";
    EXPECT_TRUE(prepare_scene(scene(clip("goat").string(), "detect"), po)->motions[0].gait.contact);
    EXPECT_FALSE(prepare_scene(scene(clip("goat").string(), "fly"), po)->motions[0].gait.contact);
    const std::string parrot = (bltest::shared_data() / "gltf" / "Parrot.glb").string();
    EXPECT_FALSE(prepare_scene(scene(parrot, "detect"), po)->motions[0].gait.contact);
    EXPECT_TRUE(prepare_scene(scene(parrot, "walk"), po)->motions[0].gait.contact);
    auto bad = parse_scene_string(
        "version = 1\n[scene]\nname = \"p\"\n[[template]]\nname = \"b\"\nsource = \"sample:dove\"\nkind = "
        "\"dynamic\"\nlocomotion = \"swim\"\n",
        "p.toml", ".");
    ASSERT_FALSE(bad.ok());
    bool named = false;
    for (const auto& dg : bad.diagnostics)
        named |= dg.message.find("locomotion") != std::string::npos && dg.message.find("\"walk\"") != std::string::npos;
    EXPECT_TRUE(named);
}

// A crawl whose stance feet push in some frames and not in others (the gator:
// 0 and 16 cm a frame) walks with its body's momentum, not in jerks: played
// at its natural rate round a loop, it does not pop.
TEST(Walkers, UnevenStanceDoesNotShakeTheBody) {
    BL_REQUIRE_SHARED_DATA();
    bltest::TempDir dir;
    MeshAnimation a = load_source(clip("gator").string());
    Gait g = estimate_gait(a);
    ASSERT_TRUE(g.contact);
    float lo = *std::min_element(g.advance.begin(), g.advance.end());
    float hi = *std::max_element(g.advance.begin(), g.advance.end());
    EXPECT_GT(lo, 0.0f);  // never stopped dead for a frame
    EXPECT_LT(hi, 2.5f * g.natural_speed / a.fps);
    const double scale = 0.01, v0 = g.natural_speed * scale, R = 4.0;
    std::string pts;
    for (int k = 0; k < 24; ++k)
        pts += (k ? ", [" : "[") + std::to_string(R * std::cos(2 * M_PI * k / 24)) + ", " +
               std::to_string(R * std::sin(2 * M_PI * k / 24)) + "]";
    fs::path f = write_scene(dir.path(), clip("gator").string(), scale,
                             "count = 3\nloop = true\npoints = [" + pts + "]\nspeed = " + std::to_string(v0) + "\n");
    PathRun r = run_paths(f, dir / "out");
    const PlanMetrics& m = r.metrics;
    EXPECT_LE(m.pop_ratio, 2.0);
    EXPECT_LE(m.foot_sliding_ratio, 0.2);
}

// A path's corners are rounded over the tangent's window: a body bent along it
// turns its vertices' velocities gradually, while straight stretches (and an
// open path's straight continuations) stay exactly where the points put them.
TEST(Walkers, PathCornersAreRoundedAndStraightsKept) {
    PathCurve c;
    c.points = {{0, 0, 0}, {10, 0, 0}, {10, 0, 10}};  // a right angle at s = 10
    c.smooth = 1.0f;
    CurveSampler cs(c);
    for (double s : {-3.0, 2.0, 8.5, 11.5, 18.0, 23.0}) {
        auto p = cs.position(s);
        double ex = s <= 10 ? s : 10.0, ez = s <= 10 ? 0.0 : s - 10;
        EXPECT_NEAR(p[0], ex, 1e-9) << s;
        EXPECT_NEAR(p[2], ez, 1e-9) << s;
    }
    // Through the corner the direction of travel turns by at most the step's
    // share of the 90 degrees spread over the window (2 units).
    const double ds = 0.01;
    double worst = 0;
    for (double s = 8.0; s < 12.0; s += ds) {
        auto a = cs.position(s - ds), b = cs.position(s), d = cs.position(s + ds);
        double h0 = std::atan2(b[2] - a[2], b[0] - a[0]), h1 = std::atan2(d[2] - b[2], d[0] - b[0]);
        worst = std::max(worst, std::abs(std::remainder(h1 - h0, 2 * M_PI)));
        // It moves the way tangent() points.
        auto tg = cs.tangent(s);
        EXPECT_LT(std::abs(std::remainder(std::atan2(tg[1], tg[0]) - std::atan2(d[2] - a[2], d[0] - a[0]), 2 * M_PI)),
                  5e-3)
            << s;
    }
    EXPECT_LT(worst, 2.0 * (M_PI / 2) * ds / 2.0);
}

}  // namespace
