// The scene pipeline through backlot-synth as users run it: run, export,
// plan reuse and incremental edits, determinism, bad scenes.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "io/mesh_anim.h"
#include "synthesis/plan.h"
#include "test_util.h"

using bltest::run_synth;
using bltest::TempDir;
namespace fs = std::filesystem;

namespace {

// A small but real scene: sample flags under a wind that turns, a dove on a path.
// Flags keep their authored yaw: the sample's wind blows within about ±45° of +x,
// and the wind here turns inside that range, so a walk can follow it.
std::string small_scene(const std::string& wind_end = "[0.6, 0.0, 0.5]") {
    return R"(version = 1
[scene]
name = "small"
frames = 120
fps = 24
seed = 5

[[template]]
name = "flag"
source = "sample:flag"
kind = "stationary"
material = { color = [0.8, 0.1, 0.1], two_sided = true }

[[template]]
name = "dove"
source = "sample:dove"
kind = "dynamic"

[[region]]
template = "flag"
polygon = [[-6, -6], [6, -6], [6, 6], [-6, 6]]
count = 12
yaw_deg = [0, 0]

[[force]]
position = [0, 0, 0]
keys = [ { frame = 0, arrow = [0.9, 0.0, 0.0] }, { frame = 119, arrow = )" +
           wind_end + R"( } ]

[[path]]
template = "dove"
count = 2
points = [[-3, -8], [3, -8]]
speed = 0.15
)";
}

// Instances of one stationary template in a square, under a wind turning from
// +x towards `wind_end` over the output; `template_keys` and `region_keys` are
// added lines.
std::string field_scene(const std::string& source, int frames, int count, const std::string& half_side,
                        const std::string& template_keys, const std::string& region_keys, const std::string& wind_end) {
    const std::string h = half_side, last = std::to_string(frames - 1);
    return "version = 1\n[scene]\nname = \"field\"\nframes = " + std::to_string(frames) +
           "\nseed = 5\n[[template]]\nname = \"clip\"\nsource = \"" + source + "\"\nkind = \"stationary\"\n" +
           template_keys + "[[region]]\ntemplate = \"clip\"\npolygon = [[-" + h + ", -" + h + "], [" + h + ", -" + h +
           "], [" + h + ", " + h + "], [-" + h + ", " + h + "]]\ncount = " + std::to_string(count) + "\n" +
           region_keys +
           "[[force]]\nposition = [0, 0, 0]\nkeys = [ { frame = 0, arrow = [0.9, 0.0, 0.0] }, { frame = " + last +
           ", arrow = " + wind_end + " } ]\n";
}

void write_text(const fs::path& p, const std::string& s) {
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << s;
}

std::string read_bytes(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

nlohmann::json run_json(const fs::path& scene, const std::string& extra) {
    auto r = run_synth("run --json " + scene.string() + " " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0 ? nlohmann::json::parse(r.out) : nlohmann::json{};
}

}  // namespace

TEST(Pipeline, RunJsonHasTheContractFields) {
    TempDir dir;
    write_text(dir / "s.toml", small_scene());
    auto j = run_json(dir / "s.toml", "--out " + (dir / "out").string());
    ASSERT_FALSE(j.is_null());
    EXPECT_EQ(j["instances"], 14);  // 12 flags + 2 doves
    EXPECT_EQ(j["frames"], 120);
    EXPECT_EQ(j["method"], "layered");
    for (const char* key : {"transitions_per_instance", "constraint_error", "max_overlap_run", "pop_ratio",
                            "seam_stretch", "seconds", "plan_bytes"})
        EXPECT_TRUE(j.contains(key)) << key;
    EXPECT_GT(j["plan_bytes"].get<int>(), 0);
    EXPECT_LE(j["pop_ratio"]["median"].get<double>(), j["pop_ratio"]["max"].get<double>());
    EXPECT_GT(j["pop_ratio"]["median"].get<double>(), 0.0);
    EXPECT_TRUE(fs::exists(dir / "out" / "plan.bin"));
    EXPECT_GE(j["templates"][0]["groups"].get<int>(), 2) << "the flag splits into layers";
}

TEST(Pipeline, PlanIsByteIdenticalAtOneAndTwoThreads) {
    TempDir dir;
    write_text(dir / "s.toml", small_scene());
    run_json(dir / "s.toml", "--out " + (dir / "a").string() + " --from-scratch");
    auto r = run_synth("--threads 1 run " + (dir / "s.toml").string() + " --out " + (dir / "b").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::string a = read_bytes(dir / "a" / "plan.bin"), b = read_bytes(dir / "b" / "plan.bin");
    ASSERT_FALSE(a.empty());
    EXPECT_EQ(a, b);
}

TEST(Pipeline, SecondRunReusesThePlanAndAWindEditReoptimises) {
    TempDir dir;
    write_text(dir / "s.toml", small_scene());
    std::string out = "--out " + (dir / "out").string();
    auto first = run_json(dir / "s.toml", out);
    EXPECT_EQ(first["reused_plan"], false);
    auto second = run_json(dir / "s.toml", out);
    EXPECT_EQ(second["reused_plan"], true);
    EXPECT_EQ(second["templates"][0]["cache"], "hit");
    write_text(dir / "s.toml", small_scene("[0.7, 0.0, -0.3]"));
    auto edited = run_json(dir / "s.toml", out);
    EXPECT_EQ(edited["reused_plan"], false);
    EXPECT_EQ(edited["incremental"], true);
}

TEST(Pipeline, LayeredFollowsTheWindBetterThanNaiveLooping) {
    TempDir dir;
    write_text(dir / "s.toml", small_scene());
    auto layered = run_json(dir / "s.toml", "--out " + (dir / "l").string());
    auto naive = run_json(dir / "s.toml", "--method naive --out " + (dir / "n").string());
    EXPECT_EQ(naive["method"], "naive");
    std::printf("constraint error: layered %.3f, naive %.3f\n", layered["constraint_error"].get<double>(),
                naive["constraint_error"].get<double>());
    EXPECT_LT(layered["constraint_error"].get<double>(), naive["constraint_error"].get<double>());
}

TEST(Pipeline, ExportBakesOneInstanceToObjPc2) {
    TempDir dir;
    write_text(dir / "s.toml", small_scene());
    auto r = run_synth("export " + (dir / "s.toml").string() + " --instance 3 -o " + (dir / "baked").string() +
                       " --out " + (dir / "out").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    synth::MeshAnimation a = synth::load_source((dir / "baked.obj").string());
    EXPECT_EQ(a.num_frames, 120);
    EXPECT_EQ(a.num_vertices, 115);
    auto bad = run_synth("export " + (dir / "s.toml").string() + " --instance 99 -o " + (dir / "x").string() +
                         " --out " + (dir / "out").string());
    EXPECT_EQ(bad.exit_code, 64);
    EXPECT_NE(bad.err.find("--instance 99"), std::string::npos) << bad.err;
}

TEST(Pipeline, BadSceneReportsEveryErrorWithItsLocation) {
    TempDir dir;
    std::string text = small_scene();
    text.replace(text.find("fps = 24"), 8, "fsp = 24");
    text.replace(text.find("count = 12"), 10, "count = -3");
    auto line_of = [&](const std::string& needle) {
        return 1 + std::count(text.begin(), text.begin() + text.find(needle), '\n');
    };
    write_text(dir / "s.toml", text);
    auto r = run_synth("run " + (dir / "s.toml").string());
    EXPECT_EQ(r.exit_code, 65);
    std::string file = (dir / "s.toml").string();
    EXPECT_NE(r.err.find(file + ":" + std::to_string(line_of("fsp")) + ":1: unknown key \"fsp\""), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("did you mean \"fps\""), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(file + ":" + std::to_string(line_of("count = -3")) + ":9:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("2 errors"), std::string::npos) << r.err;
}

TEST(Pipeline, MissingSceneAndMissingSourceExit66) {
    TempDir dir;
    EXPECT_EQ(run_synth("run " + (dir / "nope.toml").string()).exit_code, 66);
    std::string text = small_scene();
    text.replace(text.find("sample:dove"), 11, "no_such_dove.obj");
    write_text(dir / "s.toml", text);
    auto r = run_synth("run " + (dir / "s.toml").string() + " --out " + (dir / "out").string());
    EXPECT_EQ(r.exit_code, 66) << r.err;
    EXPECT_NE(r.err.find("no_such_dove.obj"), std::string::npos) << r.err;
}

TEST(Pipeline, PopRatioOnTheSampleFlagStaysNaturalForBothGraphMethods) {
    TempDir dir;
    // The cloth in two layers besides the pole (the automatic S keeps the cloth whole).
    write_text(dir / "s.toml", field_scene("sample:flag", 240, 8, "6", "analysis = { groups = 3 }\n",
                                           "yaw_deg = [0, 0]\n", "[0.6, 0.0, 0.5]"));
    auto layered = run_json(dir / "s.toml", "--out " + (dir / "l").string());
    auto traditional = run_json(dir / "s.toml", "--method traditional --out " + (dir / "t").string());
    double pl = layered["pop_ratio"]["max"], pt = traditional["pop_ratio"]["max"];
    std::printf("pop ratio (max over instances): layered %.3f, traditional %.3f\n", pl, pt);
    // Issue 12's bound for both methods (which of the two pops less is not a
    // property of either: with the exact search both stay well under it).
    EXPECT_LE(pl, 2.0);
    EXPECT_LE(pt, 2.0);
}

TEST(Pipeline, OverlapPieceReachesTheNeighbourCheck) {
    TempDir dir;
    std::string text = small_scene();
    text.insert(text.find("[[template]]"), "[synthesis]\noverlap_run = 30\noverlap_piece = 60\n\n");
    write_text(dir / "s.toml", text);
    auto r = run_synth("run --json " + (dir / "s.toml").string() + " --out " + (dir / "out").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err.find("overlap_piece"), std::string::npos) << "no longer an unused key: " << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_LE(j["max_overlap_run_checked"].get<int>(), j["max_overlap_run"].get<int>());
    EXPECT_EQ(j["overlap_pairs_over_limit"], 0);
    // A different overlap_piece is a different plan: not reused.
    text.replace(text.find("overlap_piece = 60"), 18, "overlap_piece = 61");
    write_text(dir / "s.toml", text);
    auto again = run_synth("run --json " + (dir / "s.toml").string() + " --out " + (dir / "out").string());
    ASSERT_EQ(again.exit_code, 0) << again.err;
    EXPECT_EQ(nlohmann::json::parse(again.out)["reused_plan"], false);
}

// A field of doves under one wind: neighbours see almost the same target, and
// an exact search from the same start finds the same walk. Under the paper's
// rule (only pieces of 100 frames and more are compared) a dove that jumps
// every 10 frames played in step with its neighbour for the whole output;
// now no nearest-neighbour pair shows the same frames for overlap_run frames.
TEST(Pipeline, NoNeighbourInAFieldPlaysInStepForOverlapRunFrames) {
    TempDir dir;
    write_text(dir / "s.toml", field_scene("sample:dove", 300, 200, "30", "", "", "[0.0, 0.0, 0.8]"));
    auto in_step = run_json(dir / "s.toml", "--out " + (dir / "a").string());
    EXPECT_EQ(in_step["instances"], 200);
    EXPECT_LT(in_step["max_overlap_run"].get<int>(), 100);
    EXPECT_EQ(in_step["overlap_pairs_over_limit"], 0);
    EXPECT_GT(in_step["transitions_per_instance"].get<double>(), 10.0);  // the doves do walk their graphs
}

// The sample flag's pole never moves, and a group that never moves plays from
// a random frame: it differs between neighbours whose cloth is in step, which
// hid such pairs from the check (400 flags x 1000 frames: 14 pairs with the
// same cloth frames throughout). The cloth (group 0) is compared here
// directly on the plan, not through the metric the check shares.
TEST(Pipeline, NoTwoNeighbouringFlagsWaveTheirClothInStep) {
    TempDir dir;
    write_text(dir / "s.toml", field_scene("sample:flag", 1000, 400, "72", "", "", "[-0.5, 0.0, 0.5]"));
    auto j = run_json(dir / "s.toml", "--out " + (dir / "a").string());
    ASSERT_EQ(j["instances"], 400);
    const synth::Plan plan = synth::read_plan(dir / "a" / "plan.bin");
    const std::vector<int32_t> nn = synth::nearest_neighbours(plan);
    int worst = 0;
    for (size_t i = 0; i < nn.size(); ++i) {
        if (nn[i] < 0) continue;
        const std::vector<int32_t> a = synth::plan_walk(plan, int(i), 0), b = synth::plan_walk(plan, nn[i], 0);
        for (size_t t = 0, run = 0; t < a.size(); ++t) {
            run = a[t] == b[t] ? run + 1 : 0;
            worst = std::max(worst, int(run));
        }
    }
    EXPECT_LT(worst, 100);
    EXPECT_LT(j["max_overlap_run"].get<int>(), 100);
}

#include "pipeline/pipeline.h"

namespace {

// Doves on a straight path and on a bending one.
std::string dove_scene(int frames, double speed, const std::string& extra = "") {
    return R"(version = 1
[scene]
name = "doves"
frames = )" +
           std::to_string(frames) + R"(
seed = 9
)" + extra +
           R"(
[[template]]
name = "dove"
source = "sample:dove"
kind = "dynamic"
[[path]]
template = "dove"
count = 3
points = [[-4, 0], [4, 0]]
speed = )" +
           std::to_string(speed) + R"(
[[path]]
template = "dove"
count = 3
points = [[-4, 3], [0, 3], [2, 5], [2, 8]]
speed = )" +
           std::to_string(speed) + R"(
)";
}

}  // namespace

// Foot sliding of the sample dove walking two paths at about its own pace:
// the foot lock (layered and traditional) against the same walks without it
// and against naive looping. Figures printed for BENCHMARKS.md.
TEST(Pipeline, DoveFeetStayPlantedWithEveryMethod) {
    TempDir dir;
    write_text(dir / "s.toml", dove_scene(240, 0.15));
    synth::PipelineOptions po;
    po.out_dir = dir / "out";
    auto scene = synth::prepare_scene(dir / "s.toml", po);
    using M = synth::SynthesisOptions::Method;
    auto sliding = [&](M m, bool lock) {
        synth::SynthesisOptions o = scene->options;
        o.method = m;
        o.foot_lock = lock;
        synth::Plan plan = synth::synthesize(scene->motions, scene->requests, o);
        return synth::compute_metrics(scene->motions, scene->requests, plan).foot_sliding_mps;
    };
    float naive = sliding(M::naive, false), layered = sliding(M::layered, true),
          layered_free = sliding(M::layered, false), trad = sliding(M::traditional, true),
          trad_free = sliding(M::traditional, false);
    std::printf("foot sliding (m/s): naive %.4f, layered %.4f (no lock %.4f), traditional %.4f (no lock %.4f)\n", naive,
                layered, layered_free, trad, trad_free);
    // Path walkers are stride-matched and bent along their path (crowd/crowd.h):
    // every method plants the feet the same way, and the lock never makes it
    // worse. The built-in dove (a travelling clip, root motion) measures 0.27 x
    // its speed: under 0.3 here, above the 0.2 the in-place walkers meet.
    synth::Plan plan = synth::synthesize(scene->motions, scene->requests, scene->options);
    synth::PlanMetrics m = synth::compute_metrics(scene->motions, scene->requests, plan);
    ASSERT_GT(m.body_speed_mps, 0.0f);
    EXPECT_GT(naive, 0.0f);
    for (float s : {naive, layered, layered_free, trad, trad_free}) EXPECT_LE(s, 0.3f * m.body_speed_mps);
    EXPECT_LE(layered, layered_free * 1.001f);
    EXPECT_LE(trad, trad_free * 1.001f);
}

TEST(Pipeline, DoveWalkingAPathEndsAtItsEnd) {
    TempDir dir;
    // 1.2 m at 0.15 m/s takes 8 s: the dove arrives and stops before frame 239.
    write_text(dir / "s.toml", R"(version = 1
[scene]
name = "one_dove"
frames = 240
[[template]]
name = "dove"
source = "sample:dove"
kind = "dynamic"
[[path]]
template = "dove"
points = [[0, 0], [0.8, 0], [0.8, 0.4]]
speed = 0.15
)");
    synth::PipelineOptions po;
    po.out_dir = dir / "out";
    auto scene = synth::prepare_scene(dir / "s.toml", po);
    synth::SynthesisRun run = synth::synthesize_scene(*scene, false);
    synth::PlanEvaluator eval(scene->motions, run.plan);
    const int n = eval.num_vertices(0);
    std::vector<float> xyz(size_t(n) * 3);
    auto centroid = [&](int t) {
        synth::instance_world_positions(*scene, eval, 0, float(t), xyz.data());
        double x = 0, z = 0;
        for (int v = 0; v < n; ++v) {
            x += xyz[size_t(v) * 3];
            z += xyz[size_t(v) * 3 + 2];
        }
        return std::array<double, 2>{x / n, z / n};
    };
    auto end = centroid(239);
    EXPECT_NEAR(end[0], 0.8, 0.02);
    EXPECT_NEAR(end[1], 0.4, 0.02);
    // Half-way along the first leg it walks along +x, facing it: its source
    // walks along its authored heading, so the head is ahead of the centroid.
    auto mid = centroid(24 * 2);
    EXPECT_NEAR(mid[1], 0.0, 0.02);
    EXPECT_GT(mid[0], 0.2);
    EXPECT_LT(mid[0], 0.4);
}

// Freshness is decided by the options as the plan encodes them: an option the
// scene file cannot set (here `repel`) still makes old plans stale when its
// default changes, and an unchanged scene keeps its hash.
TEST(Pipeline, EveryEncodedOptionReachesTheSceneHash) {
    TempDir dir;
    write_text(dir / "s.toml", small_scene());
    synth::PipelineOptions po;
    po.out_dir = dir / "out";
    auto scene = synth::prepare_scene(dir / "s.toml", po);
    const std::string before = scene->scene_hash, layout_before = scene->layout_hash;
    synth::set_method(*scene, scene->desc.method);
    EXPECT_EQ(scene->scene_hash, before);
    scene->options.repel += 0.25f;
    synth::set_method(*scene, scene->desc.method);
    EXPECT_NE(scene->layout_hash, layout_before);
    EXPECT_NE(scene->scene_hash, before);
}
