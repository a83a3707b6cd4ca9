// Scene files (parser + validation), placement and constraint fields.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "scene/constraints.h"
#include "scene/placement.h"
#include "scene/random.h"
#include "scene/scene_parser.h"
#include "test_util.h"

using namespace synth;
namespace fs = std::filesystem;

namespace {

fs::path scenes() { return bltest::test_data() / "scenes"; }

std::string read_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::vector<Diagnostic> errors_of(const SceneParseResult& r) {
    std::vector<Diagnostic> e;
    for (const auto& d : r.diagnostics)
        if (d.severity == Diagnostic::Severity::error) e.push_back(d);
    return e;
}

std::string dump(const SceneParseResult& r) {
    std::string s;
    for (const auto& d : r.diagnostics) s += d.str() + "\n";
    return s;
}

/// Parse scene text given inline; `version = 1` and a template are added in front.
SceneParseResult parse_snippet(const std::string& body, bool with_template = true) {
    std::string text = "version = 1\n";
    if (with_template) text += "[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n";
    return parse_scene_string(text + body, "snippet.toml", "/scenes");
}

void expect_near3(const Vec3d& a, const Vec3d& b, double tol = 1e-9) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << "component " << i;
}

double len3(const Vec3d& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

}  // namespace

// ---- parsing ---------------------------------------------------------------------

TEST(SceneParse, DesignExampleParses) {
    fs::path file = scenes() / "meadow.toml";
    SceneParseResult r = parse_scene_file(file);
    ASSERT_TRUE(r.ok()) << dump(r);
    EXPECT_TRUE(r.diagnostics.empty()) << dump(r);
    const SceneDesc& s = r.scene;
    EXPECT_EQ(s.version, 1);
    EXPECT_EQ(s.name, "meadow");
    EXPECT_EQ(s.frames, 240);
    EXPECT_EQ(s.fps, 24.0);
    EXPECT_EQ(s.seed, 7u);
    EXPECT_EQ(s.method, SynthMethod::layered);

    ASSERT_EQ(s.templates.size(), 2u);
    EXPECT_EQ(s.templates[0].name, "flag");
    EXPECT_EQ(s.templates[0].source.sample, "flag");
    EXPECT_EQ(s.templates[0].kind, TemplateKind::stationary);
    EXPECT_EQ(s.templates[0].material.color, (std::array<double, 3>{0.8, 0.1, 0.1}));
    EXPECT_TRUE(s.templates[0].material.two_sided);
    EXPECT_EQ(s.templates[0].loc.line, 9);
    EXPECT_EQ(s.templates[1].name, "dove");
    EXPECT_EQ(s.templates[1].source.sample, "dove");
    EXPECT_EQ(s.templates[1].kind, TemplateKind::dynamic);
    EXPECT_FALSE(s.templates[1].material.two_sided);

    ASSERT_EQ(s.regions.size(), 1u);
    EXPECT_EQ(s.regions[0].template_index, 0);
    EXPECT_EQ(s.regions[0].count, 300);
    ASSERT_EQ(s.regions[0].polygon.size(), 4u);
    EXPECT_EQ(s.regions[0].polygon[2], (Vec2d{20, 20}));
    EXPECT_EQ(s.regions[0].loc.str(), file.string() + ":20:1");

    ASSERT_EQ(s.forces.size(), 1u);
    ASSERT_EQ(s.forces[0].keys.size(), 2u);
    EXPECT_EQ(s.forces[0].keys[0].frame, 0);
    EXPECT_EQ(s.forces[0].keys[1].frame, 120);
    EXPECT_EQ(s.forces[0].keys[1].arrow, (Vec3d{0, 0, 0.4}));

    ASSERT_EQ(s.paths.size(), 1u);
    EXPECT_EQ(s.paths[0].template_index, 1);
    EXPECT_EQ(s.paths[0].count, 3);
    EXPECT_EQ(s.paths[0].points.size(), 3u);
    ASSERT_EQ(s.paths[0].speed.size(), 1u);
    EXPECT_EQ(s.paths[0].speed[0].speed, 0.5);
    EXPECT_FALSE(s.paths[0].loop);

    EXPECT_EQ(s.camera.position, (Vec3d{0, 6, -45}));
    EXPECT_EQ(s.camera.look_at, (Vec3d{0, 1, 0}));
    EXPECT_EQ(s.camera.fov_deg, 40.0);
    EXPECT_EQ(s.render.width, 1280);
    EXPECT_EQ(s.render.height, 720);
    EXPECT_EQ(s.render.spp, 64);
    EXPECT_FALSE(s.output_folder.has_value());
}

// The fixture must stay the contract: byte-identical to DESIGN.md's example.
TEST(SceneParse, DesignExampleFixtureMatchesDesignDoc) {
    fs::path design = bltest::shared_data().parent_path() / "DESIGN.md";
    if (!fs::exists(design)) GTEST_SKIP() << "no " << design;
    std::string doc = read_text(design);
    size_t a = doc.find("```toml\n");
    ASSERT_NE(a, std::string::npos);
    a += 8;
    size_t b = doc.find("```", a);
    ASSERT_NE(b, std::string::npos);
    EXPECT_EQ(doc.substr(a, b - a), read_text(scenes() / "meadow.toml"));
}

TEST(SceneParse, EveryKeyIsRead) {
    fs::path file = scenes() / "full.toml";
    SceneParseResult r = parse_scene_file(file);
    ASSERT_TRUE(r.ok()) << dump(r);
    const SceneDesc& s = r.scene;
    fs::path folder = file.parent_path();
    EXPECT_EQ(s.name, "full-test_1.0");
    EXPECT_EQ(s.frames, 500);
    EXPECT_EQ(s.fps, 30.0);
    EXPECT_EQ(s.seed, 12345u);
    EXPECT_EQ(s.method, SynthMethod::traditional);

    EXPECT_EQ(s.synthesis.alpha, 2.5);
    EXPECT_EQ(s.synthesis.beta, 0.25);
    EXPECT_EQ(s.synthesis.iterations, 200);
    EXPECT_EQ(s.synthesis.cost_window, 3);
    EXPECT_EQ(s.synthesis.blend_frames, 6);
    EXPECT_EQ(s.synthesis.initial_section, 0.2);
    EXPECT_EQ(s.synthesis.overlap_run, 80);
    EXPECT_EQ(s.synthesis.overlap_piece, 90);
    EXPECT_EQ(s.synthesis.min_piece, 12);
    EXPECT_EQ(s.synthesis.seam_band, 0.25);
    EXPECT_EQ(s.synthesis.beam, 6);

    ASSERT_EQ(s.templates.size(), 2u);
    const TemplateDesc& bamboo = s.templates[0];
    EXPECT_EQ(bamboo.source.sample, "bamboo");
    EXPECT_EQ(bamboo.source.vertices, 8188);
    EXPECT_EQ(bamboo.source.frames, 300);
    EXPECT_TRUE(bamboo.source.has_seed);
    EXPECT_EQ(bamboo.source.seed, 9u);
    EXPECT_EQ(bamboo.material.color, (std::array<double, 3>{0.2, 0.6, 0.1}));
    EXPECT_TRUE(bamboo.material.two_sided);
    EXPECT_EQ(bamboo.material.transmission, 0.3);
    EXPECT_EQ(bamboo.material.roughness, 0.8);
    EXPECT_EQ(bamboo.material.texture, (folder / "textures/leaf.png").lexically_normal());
    EXPECT_EQ(bamboo.scale.min, 0.8);
    EXPECT_EQ(bamboo.scale.max, 1.2);
    EXPECT_EQ(bamboo.yaw_deg.min, -45);
    EXPECT_EQ(bamboo.analysis.groups, 3);
    ASSERT_TRUE(bamboo.analysis.alpha.has_value());
    EXPECT_EQ(*bamboo.analysis.alpha, 0.85);
    ASSERT_EQ(bamboo.metadata_keys.size(), 2u);
    EXPECT_EQ(bamboo.metadata_keys[1].frame, 150);
    EXPECT_EQ(bamboo.metadata_keys[1].arrow, (Vec3d{0, 0, 0.9}));
    const TemplateDesc& bird = s.templates[1];
    EXPECT_FALSE(bird.source.is_sample());
    EXPECT_EQ(bird.source.path, (folder / "../clips/bird.obj").lexically_normal());
    EXPECT_EQ(bird.kind, TemplateKind::dynamic);

    ASSERT_EQ(s.regions.size(), 2u);
    EXPECT_EQ(s.regions[0].yaw_deg.max, 90);  // own range wins
    EXPECT_EQ(s.regions[0].scale.max, 2);
    EXPECT_EQ(s.regions[0].margin, 0.1);
    EXPECT_EQ(s.regions[1].yaw_deg.min, -45);  // template's range by default
    EXPECT_EQ(s.regions[1].scale.min, 0.8);

    ASSERT_EQ(s.forces.size(), 2u);
    ASSERT_EQ(s.forces[0].keys.size(), 1u);  // constant arrow = one key
    EXPECT_EQ(s.forces[0].keys[0].arrow, (Vec3d{0, 0, -0.5}));
    EXPECT_EQ(s.forces[1].keys[1].frame, 50);

    ASSERT_EQ(s.paths.size(), 1u);
    const PathDesc& p = s.paths[0];
    EXPECT_TRUE(p.loop);
    EXPECT_EQ(p.points.size(), 3u);  // the repeated closing point is dropped
    ASSERT_EQ(p.speed.size(), 2u);
    EXPECT_EQ(p.speed[1].frame, 60);
    EXPECT_EQ(p.speed[1].speed, 2.0);
    EXPECT_EQ(p.spacing, 1.5);
    EXPECT_EQ(p.scale.min, 0.5);

    EXPECT_EQ(s.camera.up, (Vec3d{0, 1, 0.1}));
    EXPECT_EQ(s.camera.aperture, 0.05);
    EXPECT_EQ(s.camera.focus_distance, 12);
    ASSERT_EQ(s.camera.keys.size(), 2u);
    EXPECT_EQ(s.camera.keys[0].position, s.camera.position);  // omitted fields take the base values
    EXPECT_EQ(s.camera.keys[1].position, (Vec3d{5, 2, 3}));
    EXPECT_EQ(s.camera.keys[1].look_at, s.camera.look_at);
    EXPECT_EQ(s.camera.keys[1].fov_deg, 50);

    EXPECT_EQ(s.render.width, 640);
    EXPECT_EQ(s.render.max_depth, 4);
    expect_near3(s.render.sun.direction, {0, 1, 0});
    EXPECT_EQ(s.render.sun.angular_diameter_deg, 1.0);
    EXPECT_EQ(s.render.sun.intensity, 5);
    EXPECT_EQ(s.render.environment, (folder / "sky/sky.exr").lexically_normal());
    EXPECT_EQ(s.render.environment_intensity, 0.5);
    EXPECT_EQ(s.render.exposure, -1.5);
    EXPECT_EQ(s.render.shutter, 0.5);
    EXPECT_TRUE(s.render.dwaa);
    EXPECT_EQ(s.render.dwaa_level, 60);
    EXPECT_EQ(s.render.background, Background::transparent);
    EXPECT_EQ(s.render.ground, GroundMode::shadow_catcher);
    ASSERT_TRUE(s.output_folder.has_value());
    EXPECT_EQ(*s.output_folder, (folder / "renders/full").lexically_normal());
}

TEST(SceneParse, DefaultsWhenOmitted) {
    SceneParseResult r = parse_snippet("");
    ASSERT_TRUE(r.ok()) << dump(r);
    const SceneDesc& s = r.scene;
    EXPECT_EQ(s.name, "snippet");  // the file's stem
    EXPECT_EQ(s.frames, 240);
    EXPECT_EQ(s.fps, 24.0);
    EXPECT_EQ(s.seed, 0u);
    EXPECT_EQ(s.method, SynthMethod::layered);
    EXPECT_EQ(s.synthesis.overlap_run, 100);
    EXPECT_EQ(s.synthesis.overlap_piece, 1);
    EXPECT_EQ(s.templates[0].kind, TemplateKind::stationary);
    EXPECT_EQ(s.templates[0].scale.min, 1.0);
    EXPECT_EQ(s.templates[0].yaw_deg.max, 360.0);
    EXPECT_EQ(s.render.spp, 64);
    EXPECT_NEAR(len3(s.render.sun.direction), 1.0, 1e-12);
}

// Each bad fixture lists its expected errors as "# expect: LINE:COL: message
// substring" lines; the parser must report exactly those, in that order.
TEST(SceneParse, BadCorpusReportsExactLocations) {
    std::regex expect_re("^# expect: (\\d+):(\\d+): (.*)$");
    int files = 0;
    for (const auto& entry : fs::directory_iterator(scenes() / "bad")) {
        if (entry.path().extension() != ".toml") continue;
        ++files;
        SCOPED_TRACE(entry.path().filename().string());
        std::vector<std::tuple<int, int, std::string>> expected;
        std::istringstream lines(read_text(entry.path()));
        for (std::string line; std::getline(lines, line);) {
            std::smatch m;
            if (std::regex_match(line, m, expect_re))
                expected.emplace_back(std::stoi(m[1]), std::stoi(m[2]), m[3].str());
        }
        ASSERT_FALSE(expected.empty()) << "fixture without expectations";
        SceneParseResult r = parse_scene_file(entry.path());
        EXPECT_FALSE(r.ok());
        std::vector<Diagnostic> errs = errors_of(r);
        ASSERT_EQ(errs.size(), expected.size()) << dump(r);
        for (size_t i = 0; i < errs.size(); ++i) {
            auto& [line, col, text] = expected[i];
            EXPECT_EQ(errs[i].loc.file, entry.path().string());
            EXPECT_EQ(errs[i].loc.line, line) << errs[i].str();
            EXPECT_EQ(errs[i].loc.col, col) << errs[i].str();
            EXPECT_NE(errs[i].message.find(text), std::string::npos) << errs[i].str() << "\nexpected: " << text;
            EXPECT_EQ(errs[i].str().rfind(str_cat(entry.path().string(), ":", line, ":", col, ": error: "), 0), 0u);
        }
    }
    EXPECT_GE(files, 10);
}

TEST(SceneParse, BadCorpusCoversEveryErrorKind) {
    for (const char* name : {"unknown_key", "wrong_type", "out_of_range", "dangling_template", "missing_version",
                             "version2", "arrow_too_long", "polygon_two_points", "syntax_error", "many_errors"})
        EXPECT_TRUE(fs::exists(scenes() / "bad" / (std::string(name) + ".toml"))) << name;
}

TEST(SceneParse, LoadSceneThrowsOneErrorWithEveryLine) {
    fs::path file = scenes() / "bad" / "many_errors.toml";
    SceneParseResult r = parse_scene_file(file);
    int n = r.error_count();
    ASSERT_GE(n, 5);
    try {
        load_scene(file);
        FAIL() << "no throw";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), Exit::data);
        EXPECT_EQ(e.loc().line, errors_of(r)[0].loc.line);
        // main prints "error: " + describe(): one "error: file:line:col: ..." line per problem.
        std::string printed = "error: " + e.describe();
        std::istringstream in(printed);
        int lines = 0;
        for (std::string line; std::getline(in, line); ++lines)
            EXPECT_EQ(line.rfind("error: " + file.string() + ":", 0), 0u) << line;
        EXPECT_EQ(lines, n + 1);  // + the "N errors" summary
        for (const auto& d : errors_of(r)) EXPECT_NE(printed.find(d.loc.str() + ": " + d.message), std::string::npos);
    }
    EXPECT_NO_THROW(load_scene(scenes() / "meadow.toml"));
}

TEST(SceneParse, UnusedTemplateIsAWarning) {
    SceneParseResult r = parse_snippet("");
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_EQ(r.diagnostics[0].severity, Diagnostic::Severity::warning);
    EXPECT_EQ(r.diagnostics[0].str(),
              "snippet.toml:2:1: warning: template \"flag\" is used by no [[region]] or [[path]]");
    EXPECT_NO_THROW(take_scene_or_throw(std::move(r)));  // warnings go to the log
}

TEST(SceneParse, MissingFileIsNoInput) {
    try {
        parse_scene_file(scenes() / "does_not_exist.toml");
        FAIL() << "no throw";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), Exit::no_input);
    }
    EXPECT_THROW(parse_scene_file(scenes()), Error);
}

TEST(SceneParse, RangeChecksAtTheBoundaries) {
    struct Case {
        std::string body;
        std::string error;  // "" = valid
        bool with_template = true;
    };
    const std::vector<Case> cases = {
        {"[scene]\nframes = 1\n", ""},
        {"[scene]\nframes = 0\n", "\"scene.frames\" = 0 is out of range: must be in [1, 10000000]"},
        {"[scene]\nfps = 0\n", "\"scene.fps\" = 0 is out of range"},
        {"[scene]\nfps = 23.976\n", ""},
        {"[scene]\nseed = -1\n", "\"scene.seed\" = -1 is out of range: must be >= 0"},
        {"[scene]\nfps = nan\n", "\"scene.fps\" must be finite"},
        {"[scene]\nname = \"a/b\"\n", "\"scene.name\" = \"a/b\" must be"},
        {"[camera]\nfov_deg = 180\n", "\"camera.fov_deg\" = 180 is out of range: must be in (0, 180)"},
        {"[camera]\nposition = [0, 1, 0]\nlook_at = [0, 1, 0]\n", "camera look_at equals its position"},
        {"[camera]\nposition = [0, 1]\n", "\"camera.position\" must have 3 numbers, not 2"},
        {"[render]\nsun = { direction = [0, 0, 0] }\n", "\"render.sun.direction\" must not be zero"},
        {"[[template]]\nname = \"x\"\nsource = \"sample:flag\"\nmaterial = { colour = [1, 1, 1] }\n",
         "unknown key \"colour\" in template[1].material; did you mean \"color\"?"},
        {"[render]\nspp = 0\n", "\"render.spp\" = 0 is out of range"},
        {"[synthesis]\nwindow = 0\n", "\"synthesis.window\" = 0 is out of range: must be in [1, 64]"},
        {"[synthesis]\ninitial_section = 1\n", ""},
        {"[[force]]\nposition = [0, 0, 0]\narrow = [0.6, 0, 0.8]\n", ""},  // |arrow| = 1 exactly
        {"[[force]]\nposition = [0, 0, 0]\n", "\"force[0]\" needs \"keys\""},
        {"[[force]]\nposition = [0, 0, 0]\narrow = [1, 0, 0]\nkeys = [{ frame = 0, arrow = [1, 0, 0] }]\n",
         "exclude each other"},
        {"[[force]]\nposition = [0, 0, 0]\nkeys = [{ frame = 0, arow = [1, 0, 0] }]\n",
         "unknown key \"arow\" in force[0].keys[0]; did you mean \"arrow\"?"},
        {"[[region]]\ntemplate = \"flag\"\npolygon = [[0, 0], [1, 0], [2, 0]]\ncount = 1\n", "has zero area"},
        {"[[region]]\ntemplate = \"flag\"\npolygon = [[0, 0], [1, 0], [1, 1]]\n",
         "missing required key \"region[0].count\""},
        {"[[region]]\ntemplate = \"flag\"\npolygon = [[0, 0], [1, 0], [1, 1]]\ncount = -1\n",
         "\"region[0].count\" = -1"},
        {"[[template]]\nname = \"flag\"\nsource = \"sample:dove\"\n",
         "template \"flag\" is already defined at snippet.toml:2:1"},
        {"[[template]]\nname = \"x\"\nsource = \"sample:flag?frames=1\"\n", "frames = 1 is out of range"},
        {"[[template]]\nname = \"x\"\nsource = \"sample:flag?vertics=10\"\n", "did you mean \"vertices\"?"},
        {"[[template]]\nname = \"x\"\nsource = \"\"\n", "must not be empty"},
        {"[[template]]\nname = \"d\"\nsource = \"sample:dove\"\nkind = \"dynamic\"\n[[path]]\ntemplate = \"d\"\n"
         "points = [[0, 0], [0, 0]]\nspeed = 1\n",
         "\"path[0].points[1]\" repeats the previous point"},
        {"[[template]]\nname = \"d\"\nsource = \"sample:dove\"\nkind = \"dynamic\"\n[[path]]\ntemplate = \"d\"\n"
         "points = [[0, 0], [1, 0]]\nspeed = -1\n",
         "\"path[0].speed\" = -1 is out of range"},
        {"region = []\n[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n", "", false},
        {"region = [1, 2]\n[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n",
         "\"region\" must be an array of tables ([[region]]), not an array", false},
        {"scene = 3\n", "\"scene\" must be a table, not an integer", false},
        {"[template]\nname = \"x\"\n", "\"template\" must be an array of tables ([[template]]), not a table", false},
    };
    for (const auto& c : cases) {
        SCOPED_TRACE(c.body);
        SceneParseResult r = parse_snippet(c.body, c.with_template);
        if (c.error.empty()) {
            EXPECT_TRUE(r.ok()) << dump(r);
        } else {
            ASSERT_FALSE(r.ok());
            EXPECT_NE(dump(r).find(c.error), std::string::npos) << dump(r);
        }
    }
    // No template at all.
    EXPECT_NE(dump(parse_snippet("", false)).find("the scene has no [[template]]"), std::string::npos);
}

TEST(SceneParse, SuggestionsByEditDistance) {
    EXPECT_EQ(edit_distance("", "abc"), 3);
    EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
    EXPECT_EQ(edit_distance("fsp", "fps"), 1);  // transposition
    EXPECT_EQ(closest_match("fsp", {"frames", "fps", "seed"}), "fps");
    EXPECT_EQ(closest_match("colour", {"color", "roughness"}), "color");
    EXPECT_EQ(closest_match("zzzz", {"fps", "seed"}), "");
}

TEST(SceneParse, SourceReferences) {
    std::string err;
    SourceRef a = parse_source_ref("sample:dove", "/s", err);
    EXPECT_TRUE(err.empty());
    EXPECT_EQ(a.sample, "dove");
    EXPECT_EQ(a.vertices, 0);
    SourceRef b = parse_source_ref("sample:bamboo?frames=400&vertices=24732", "/s", err);
    EXPECT_TRUE(err.empty()) << err;
    EXPECT_EQ(b.frames, 400);
    EXPECT_EQ(b.vertices, 24732);
    EXPECT_FALSE(b.has_seed);
    parse_source_ref("sample:bamboo?frames=abc", "/s", err);
    EXPECT_NE(err.find("non-negative integer"), std::string::npos);
    SourceRef c = parse_source_ref("clips/x.obj", "/scenes/a", err);
    EXPECT_TRUE(err.empty());
    EXPECT_EQ(c.path, fs::path("/scenes/a/clips/x.obj"));
    SourceRef d = parse_source_ref("../x_%03d.obj", "/scenes/a", err);
    EXPECT_EQ(d.path, fs::path("/scenes/x_%03d.obj"));
    SourceRef e = parse_source_ref("/abs/x.glb", "/scenes/a", err);
    EXPECT_EQ(e.path, fs::path("/abs/x.glb"));
}

// ---- placement -------------------------------------------------------------------

namespace {

/// Independent of the library: winding number of a polygon around p.
bool inside_by_winding(const std::vector<Vec2d>& poly, const Vec2d& p) {
    double total = 0;
    for (size_t i = 0; i < poly.size(); ++i) {
        const Vec2d& a = poly[i];
        const Vec2d& b = poly[(i + 1) % poly.size()];
        double a0 = std::atan2(a[1] - p[1], a[0] - p[0]), a1 = std::atan2(b[1] - p[1], b[0] - p[0]);
        double d = a1 - a0;
        while (d > M_PI) d -= 2 * M_PI;
        while (d < -M_PI) d += 2 * M_PI;
        total += d;
    }
    return std::abs(total) > M_PI;
}

/// Corners of an instance's footprint, computed from the Instance alone.
std::array<Vec2d, 4> corners(const TemplateFootprint& fp, const Instance& in, double margin) {
    std::array<Vec2d, 4> local = {Vec2d{fp.min[0] * in.scale - margin, fp.min[1] * in.scale - margin},
                                  Vec2d{fp.max[0] * in.scale + margin, fp.min[1] * in.scale - margin},
                                  Vec2d{fp.max[0] * in.scale + margin, fp.max[1] * in.scale + margin},
                                  Vec2d{fp.min[0] * in.scale - margin, fp.max[1] * in.scale + margin}};
    std::array<Vec2d, 4> w;
    double c = std::cos(in.yaw), s = std::sin(in.yaw);
    for (int i = 0; i < 4; ++i)
        w[i] = {in.position[0] + local[i][0] * c + local[i][1] * s, in.position[2] - local[i][0] * s + local[i][1] * c};
    return w;
}

/// Do two convex quads (counter-clockwise or clockwise) share interior? Brute
/// force: shrink both by a hair, then test edge crossings and containment.
bool quads_overlap(const std::array<Vec2d, 4>& a, const std::array<Vec2d, 4>& b) {
    auto shrink = [](std::array<Vec2d, 4> q) {
        Vec2d c{0, 0};
        for (auto& p : q) c[0] += p[0] / 4, c[1] += p[1] / 4;
        for (auto& p : q) p = {c[0] + (p[0] - c[0]) * (1 - 1e-9), c[1] + (p[1] - c[1]) * (1 - 1e-9)};
        return q;
    };
    auto A = shrink(a), B = shrink(b);
    auto orient = [](const Vec2d& o, const Vec2d& p, const Vec2d& q) {
        double v = (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]);
        return (v > 0) - (v < 0);
    };
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            const Vec2d &p1 = A[i], &p2 = A[(i + 1) % 4], &q1 = B[j], &q2 = B[(j + 1) % 4];
            if (orient(p1, p2, q1) * orient(p1, p2, q2) < 0 && orient(q1, q2, p1) * orient(q1, q2, p2) < 0) return true;
        }
    std::vector<Vec2d> pa(A.begin(), A.end()), pb(B.begin(), B.end());
    return inside_by_winding(pa, B[0]) || inside_by_winding(pb, A[0]);
}

SceneDesc two_region_scene(int count_a, int count_b) {
    SceneParseResult r = parse_scene_string(str_cat(R"(version = 1
[scene]
seed = 99
[[template]]
name = "bush"
source = "sample:flag"
yaw_deg = [0, 360]
scale = [0.5, 1.5]
[[template]]
name = "stone"
source = "sample:flag"
[[region]]   # concave "U"
template = "bush"
polygon = [[0, 0], [30, 0], [30, 30], [20, 30], [20, 10], [10, 10], [10, 30], [0, 30]]
count = )",
                                                    count_a, R"(
[[region]]   # overlaps the first; clockwise
template = "stone"
polygon = [[5, 5], [5, 25], [25, 25], [25, 5]]
count = )",
                                                    count_b, "\nmargin = 0.05\n"),
                                            "two.toml", "/");
    EXPECT_TRUE(r.ok()) << dump(r);
    return r.scene;
}

const std::vector<TemplateFootprint> FOOTPRINTS = {{{-0.4, -0.2}, {0.6, 0.3}}, {{-0.5, -0.5}, {0.5, 0.5}}};

void expect_no_overlaps(const SceneDesc& s, const std::vector<Instance>& inst) {
    std::vector<std::array<Vec2d, 4>> q;
    for (const auto& in : inst)
        q.push_back(
            corners(FOOTPRINTS[in.template_index], in, in.region_index >= 0 ? s.regions[in.region_index].margin : 0));
    int bad = 0;
    for (size_t i = 0; i < q.size(); ++i)
        for (size_t j = i + 1; j < q.size(); ++j)
            if (quads_overlap(q[i], q[j])) ++bad;
    EXPECT_EQ(bad, 0);
}

}  // namespace

TEST(Placement, InsidePolygonsWithinRangesNoOverlaps) {
    SceneDesc s = two_region_scene(200, 60);
    PlacementResult r = place_scene_instances(s, FOOTPRINTS);
    ASSERT_EQ(r.regions.size(), 2u);
    EXPECT_EQ(r.regions[0].requested, 200);
    EXPECT_EQ(r.regions[0].placed, 200);
    EXPECT_EQ(r.regions[1].placed, 60);
    EXPECT_TRUE(r.warnings.empty());
    ASSERT_EQ(r.instances.size(), 260u);
    std::map<int, int> per_region;
    for (const auto& in : r.instances) {
        ASSERT_GE(in.region_index, 0);
        const RegionDesc& reg = s.regions[in.region_index];
        ++per_region[in.region_index];
        EXPECT_EQ(in.template_index, reg.template_index);
        EXPECT_TRUE(inside_by_winding(reg.polygon, {in.position[0], in.position[2]}))
            << in.position[0] << ", " << in.position[2];
        EXPECT_TRUE(point_in_polygon(reg.polygon, {in.position[0], in.position[2]}));
        EXPECT_EQ(in.position[1], 0.0);
        EXPECT_GE(in.yaw, reg.yaw_deg.min * M_PI / 180 - 1e-12);
        EXPECT_LE(in.yaw, reg.yaw_deg.max * M_PI / 180 + 1e-12);
        EXPECT_GE(in.scale, reg.scale.min);
        EXPECT_LE(in.scale, reg.scale.max);
    }
    EXPECT_EQ(per_region[0], 200);
    EXPECT_EQ(per_region[1], 60);
    expect_no_overlaps(s, r.instances);  // also across the two overlapping regions
}

TEST(Placement, TooSmallRegionReportsShortfall) {
    SceneParseResult p = parse_snippet(R"([[region]]
template = "flag"
polygon = [[0, 0], [3, 0], [3, 3], [0, 3]]
count = 5000
)");
    ASSERT_TRUE(p.ok()) << dump(p);
    std::vector<TemplateFootprint> fp = {{{-0.5, -0.5}, {0.5, 0.5}}};
    PlacementResult r = place_scene_instances(p.scene, fp);
    EXPECT_EQ(r.regions[0].requested, 5000);
    EXPECT_GT(r.regions[0].placed, 0);
    // 9 m² of 1 m² boxes plus overhang: far fewer than requested.
    EXPECT_LT(r.regions[0].placed, 30);
    EXPECT_EQ(static_cast<int>(r.instances.size()), r.regions[0].placed);
    ASSERT_EQ(r.warnings.size(), 1u);
    EXPECT_EQ(r.warnings[0].rfind("snippet.toml:5:1: region[0] placed ", 0), 0u) << r.warnings[0];
    EXPECT_NE(r.warnings[0].find(" of 5000 "), std::string::npos);
    std::vector<Instance> inst = r.instances;
    SceneDesc s = p.scene;
    std::vector<std::array<Vec2d, 4>> q;
    for (const auto& in : inst) q.push_back(corners(fp[0], in, 0));
    for (size_t i = 0; i < q.size(); ++i)
        for (size_t j = i + 1; j < q.size(); ++j) EXPECT_FALSE(quads_overlap(q[i], q[j]));
}

TEST(Placement, DeterministicPerSeedAndRegion) {
    SceneDesc s = two_region_scene(150, 40);
    std::vector<Instance> a = place_instances(s, FOOTPRINTS);
    std::vector<Instance> b = place_instances(s, FOOTPRINTS);
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].position, b[i].position);
        EXPECT_EQ(a[i].yaw, b[i].yaw);
        EXPECT_EQ(a[i].scale, b[i].scale);
    }
    s.seed = 100;
    std::vector<Instance> c = place_instances(s, FOOTPRINTS);
    int same = 0;
    for (size_t i = 0; i < std::min(a.size(), c.size()); ++i) same += a[i].position == c[i].position;
    EXPECT_EQ(same, 0);
    // A region's draws come from its own stream: removing the second region
    // leaves the first one's instances (placed first) unchanged.
    s.seed = 99;
    s.regions.pop_back();
    std::vector<Instance> d = place_instances(s, FOOTPRINTS);
    ASSERT_EQ(d.size(), 150u);
    for (size_t i = 0; i < d.size(); ++i) EXPECT_EQ(d[i].position, a[i].position);
}

TEST(Placement, UniformOverTheArea) {
    // Points (zero footprints) in an L-shaped polygon: the share in each part
    // follows its area (within 4 standard deviations).
    SceneParseResult p = parse_snippet(R"([[region]]
template = "flag"
polygon = [[0, 0], [20, 0], [20, 10], [10, 10], [10, 30], [0, 30]]
count = 8000
yaw_deg = [0, 0]
)");
    ASSERT_TRUE(p.ok()) << dump(p);
    std::vector<TemplateFootprint> fp = {{{0, 0}, {0, 0}}};
    std::vector<Instance> inst = place_instances(p.scene, fp);
    ASSERT_EQ(inst.size(), 8000u);
    int foot = 0, left_half_of_foot = 0;
    for (const auto& in : inst) {
        if (in.position[2] < 10) {
            ++foot;
            left_half_of_foot += in.position[0] < 10;
        }
    }
    double n = 8000, pf = 200.0 / 400.0;
    EXPECT_NEAR(foot / n, pf, 4 * std::sqrt(pf * (1 - pf) / n));
    EXPECT_NEAR(left_half_of_foot / double(foot), 0.5, 4 * std::sqrt(0.25 / foot));
}

TEST(Placement, TriangulationCoversConcavePolygons) {
    std::vector<std::vector<Vec2d>> polys = {
        {{0, 0}, {30, 0}, {30, 30}, {20, 30}, {20, 10}, {10, 10}, {10, 30}, {0, 30}},  // U, ccw
        {{0, 0}, {0, 30}, {10, 30}, {10, 10}, {20, 10}, {20, 30}, {30, 30}, {30, 0}},  // U, cw
        {{0, 0}, {4, 0}, {4, 1}, {2, 1}, {2, 2}, {4, 2}, {4, 3}, {0, 3}, {0, 2}, {1, 1.5}, {0, 1}},
        {{0, 0}, {1, 0}, {2, 0}, {2, 2}, {0, 2}},  // collinear vertex
    };
    for (const auto& poly : polys) {
        auto tris = triangulate_polygon(poly);
        EXPECT_EQ(tris.size(), poly.size() - 2);
        double area = 0, tri_area = 0;
        for (size_t i = 0; i < poly.size(); ++i) {
            const Vec2d& a = poly[i];
            const Vec2d& b = poly[(i + 1) % poly.size()];
            area += 0.5 * (a[0] * b[1] - b[0] * a[1]);
        }
        for (const auto& t : tris) {
            const Vec2d &a = poly[t[0]], &b = poly[t[1]], &c = poly[t[2]];
            tri_area += 0.5 * std::abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
            Vec2d centroid{(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3};
            EXPECT_TRUE(inside_by_winding(poly, centroid));
        }
        EXPECT_NEAR(tri_area, std::abs(area), 1e-9);
    }
}

TEST(Placement, BoxOverlapTest) {
    TemplateFootprint unit{{-0.5, -0.5}, {0.5, 0.5}};
    GroundBox a = instance_box(unit, 0, 0, 0, 1);
    EXPECT_FALSE(boxes_overlap(a, instance_box(unit, 1.0, 0, 0, 1)));  // touching edges
    EXPECT_TRUE(boxes_overlap(a, instance_box(unit, 0.99, 0, 0, 1)));
    // Rotated 45°: reaches √2/2 ≈ 0.707 along x.
    EXPECT_TRUE(boxes_overlap(a, instance_box(unit, 1.2, 0, M_PI / 4, 1)));
    EXPECT_FALSE(boxes_overlap(a, instance_box(unit, 1.22, 0, M_PI / 4, 1)));
    // Diagonal neighbours whose bounding boxes overlap but the rectangles do not.
    EXPECT_FALSE(boxes_overlap(instance_box(unit, 0, 0, M_PI / 4, 1), instance_box(unit, 0.75, 0.75, M_PI / 4, 1)));
    // Off-centre footprint: yaw turns it about the instance origin.
    TemplateFootprint off{{1, -0.1}, {2, 0.1}};
    GroundBox r = instance_box(off, 0, 0, M_PI / 2, 1);  // local +x -> world -z
    EXPECT_NEAR(r.center[0], 0, 1e-12);
    EXPECT_NEAR(r.center[1], -1.5, 1e-12);
    EXPECT_NEAR(instance_box(off, 0, 0, 0, 2).center[0], 3.0, 1e-12);
}

TEST(Placement, TenThousandInstancesExactAndOverlapFree) {
    SceneParseResult p = parse_snippet(R"([[region]]
template = "flag"
polygon = [[-100, -100], [100, -100], [100, 100], [-100, 100]]
count = 10000
)");
    ASSERT_TRUE(p.ok()) << dump(p);
    std::vector<TemplateFootprint> fp = {{{-0.4, -0.05}, {0.4, 0.05}}};
    PlacementResult r = place_scene_instances(p.scene, fp);
    ASSERT_EQ(r.instances.size(), 10000u);
    // Overlap check against a sort-and-sweep over x (exact test on candidates).
    std::vector<GroundBox> boxes;
    for (const auto& in : r.instances)
        boxes.push_back(instance_box(fp[0], in.position[0], in.position[2], in.yaw, in.scale));
    std::vector<int> order(boxes.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return boxes[a].center[0] < boxes[b].center[0]; });
    double reach = std::hypot(0.8, 0.1);  // any two boxes closer than this along x may overlap
    std::vector<std::array<Vec2d, 4>> quads;
    for (const auto& in : r.instances) quads.push_back(corners(fp[0], in, 0));
    int bad = 0, tested = 0;
    for (size_t i = 0; i < order.size(); ++i)
        for (size_t j = i + 1; j < order.size() && boxes[order[j]].center[0] - boxes[order[i]].center[0] < reach; ++j) {
            if (std::abs(boxes[order[j]].center[1] - boxes[order[i]].center[1]) >= reach) continue;
            ++tested;
            bad += quads_overlap(quads[order[i]], quads[order[j]]);
        }
    EXPECT_EQ(bad, 0);
    EXPECT_GT(tested, 100);  // the density makes close pairs common: the check is not empty
}

TEST(Placement, PathInstancesFollowTheirPaths) {
    SceneParseResult p = parse_scene_file(scenes() / "meadow.toml");
    ASSERT_TRUE(p.ok());
    std::vector<TemplateFootprint> fp = {{{-0.6, -0.05}, {0.6, 0.05}}, {{-0.2, -0.2}, {0.2, 0.2}}};
    PlacementResult r = place_scene_instances(p.scene, fp);
    EXPECT_EQ(r.regions[0].placed, 300);
    ASSERT_EQ(r.instances.size(), 303u);
    PathTrack track(p.scene.paths[0], p.scene.fps);
    for (int k = 0; k < 3; ++k) {
        const Instance& in = r.instances[300 + k];
        EXPECT_EQ(in.template_index, 1);
        EXPECT_EQ(in.region_index, -1);
        EXPECT_EQ(in.path_index, 0);
        EXPECT_EQ(in.path_slot, k);
        EXPECT_EQ(in.position, track.pose(k, 0).position);
        EXPECT_EQ(in.yaw, track.pose(k, 0).yaw);
    }
    PlacementOptions no_paths;
    no_paths.include_paths = false;
    EXPECT_EQ(place_scene_instances(p.scene, fp, no_paths).instances.size(), 300u);
}

TEST(Placement, RandomStreamsAreFixed) {
    // SplitMix64's published first output for seed 0 (bit-exact on every platform).
    SplitMix64 rng(0);
    EXPECT_EQ(rng.next(), 0xE220A8397B1DCDAFull);
    SplitMix64 u(derive_seed(7, 3));
    for (int i = 0; i < 1000; ++i) {
        double x = u.uniform();
        ASSERT_GE(x, 0.0);
        ASSERT_LT(x, 1.0);
    }
    EXPECT_NE(derive_seed(7, 0), derive_seed(7, 1));
    EXPECT_NE(derive_seed(7, 0), derive_seed(8, 0));
}

// ---- constraint fields -----------------------------------------------------------

TEST(Constraints, ForceKeysInterpolateAndHold) {
    std::vector<ForceKey> keys = {{{}, 10, {1, 0, 0}}, {{}, 110, {0, 0, 0.4}}};
    expect_near3(force_arrow_at(keys, 10), {1, 0, 0});
    expect_near3(force_arrow_at(keys, 110), {0, 0, 0.4});
    expect_near3(force_arrow_at(keys, -5), {1, 0, 0});      // hold before the first key
    expect_near3(force_arrow_at(keys, 1000), {0, 0, 0.4});  // and after the last
    // Midpoint: strength (1 + 0.4) / 2, direction halfway round (45°).
    double m = 0.7 / std::sqrt(2.0);
    expect_near3(force_arrow_at(keys, 60), {m, 0, m});
    // A quarter: 22.5°, strength 0.85.
    Vec3d q = force_arrow_at(keys, 35);
    EXPECT_NEAR(len3(q), 0.85, 1e-12);
    EXPECT_NEAR(std::atan2(q[2], q[0]), M_PI / 8, 1e-12);
    // Single key: constant.
    expect_near3(force_arrow_at({{{}, 5, {0, 0.5, 0}}}, 0), {0, 0.5, 0});
}

TEST(Constraints, SlerpEdgeCases) {
    // A zero arrow fades in along the other's direction.
    expect_near3(slerp_arrow({0, 0, 0}, {0, 0, 1}, 0.25), {0, 0, 0.25});
    expect_near3(slerp_arrow({0, 0, 0}, {0, 0, 0}, 0.5), {0, 0, 0});
    // Opposite arrows: a deterministic horizontal turn, length linear.
    Vec3d h = slerp_arrow({1, 0, 0}, {-0.5, 0, 0}, 0.5);
    EXPECT_NEAR(len3(h), 0.75, 1e-12);
    EXPECT_NEAR(h[0], 0, 1e-12);
    EXPECT_NEAR(h[1], 0, 1e-12);
    EXPECT_EQ(slerp_arrow({1, 0, 0}, {-0.5, 0, 0}, 0.5), h);
    // Vertical opposite arrows turn through a horizontal direction.
    Vec3d v = slerp_arrow({0, 1, 0}, {0, -1, 0}, 0.5);
    EXPECT_NEAR(len3(v), 1, 1e-12);
    EXPECT_NEAR(v[1], 0, 1e-12);
    // Equal directions, different lengths.
    expect_near3(slerp_arrow({0, 1, 0}, {0, 0.5, 0}, 0.5), {0, 0.75, 0});
}

TEST(Constraints, InverseDistanceWeights) {
    ForceDesc a, b;
    a.position = {0, 0, 0};
    a.keys = {{{}, 0, {1, 0, 0}}};
    b.position = {10, 0, 0};
    b.keys = {{{}, 0, {0, 0, 1}}, {{}, 100, {0, 0, -1}}};
    ForceField field({a, b});
    // d = 2 and 8: weights (1/2, 1/8) / (5/8) = (0.8, 0.2).
    expect_near3(field.at({2, 0, 0}, 0), {0.8, 0, 0.2});
    std::vector<double> w;
    field.weights({2, 0, 0}, w);
    ASSERT_EQ(w.size(), 2u);
    EXPECT_NEAR(w[0], 0.8, 1e-12);
    EXPECT_NEAR(w[1], 0.2, 1e-12);
    // Off the axis: distances √(25+144)=13 and √(25+144)=13 -> equal weights.
    expect_near3(field.at({5, 0, 12}, 0), {0.5, 0, 0.5});
    // Exactly on an arrow: that arrow alone.
    expect_near3(field.at({10, 0, 0}, 0), {0, 0, 1});
    expect_near3(field.at({0, 0, 0}, 0), {1, 0, 0});
    // Time enters through each arrow's keys (b turns through the horizontal).
    Vec3d mid = field.at({2, 0, 0}, 50);
    Vec3d b_mid = force_arrow_at(b.keys, 50);
    expect_near3(mid, {0.8 + 0.2 * b_mid[0], 0.2 * b_mid[1], 0.2 * b_mid[2]});
    // A mean of arrows no longer than 1 is no longer than 1.
    for (double x = -20; x <= 20; x += 2.5)
        for (double f = 0; f <= 100; f += 25) EXPECT_LE(len3(field.at({x, 1, 3}, f)), 1.0 + 1e-12);
    // No arrows: no force.
    expect_near3(ForceField({}).at({1, 2, 3}, 7), {0, 0, 0});
}

TEST(Constraints, StraightPathAtConstantSpeed) {
    PathDesc p;
    p.points = {{0, 0}, {10, 0}};
    p.count = 2;
    p.spacing = 3;
    p.speed = {{{}, 0, 2.0}};  // 2 m/s
    PathTrack t(p, 24);
    EXPECT_DOUBLE_EQ(t.length(), 10);
    for (int sec = 0; sec <= 6; ++sec) {
        double frame = 24.0 * sec;
        EXPECT_NEAR(t.distance_at(frame), 2.0 * sec, 1e-12);
        PathPose lead = t.pose(0, frame), tail = t.pose(1, frame);
        // The leader starts one spacing ahead; each stops so that they queue at the end.
        EXPECT_NEAR(lead.position[0], std::min(3.0 + 2 * sec, 10.0), 1e-12) << sec;
        EXPECT_NEAR(tail.position[0], std::min(0.0 + 2 * sec, 7.0), 1e-12) << sec;
        EXPECT_EQ(lead.position[2], 0.0);
        EXPECT_EQ(lead.stopped, 3.0 + 2 * sec >= 10.0);
        expect_near3(lead.heading, {1, 0, 0});
        EXPECT_NEAR(lead.yaw, 0.0, 1e-12);
    }
    // Half-way through a second at 12 frames.
    EXPECT_NEAR(t.pose(1, 12).position[0], 1.0, 1e-12);
    EXPECT_NEAR(t.pose(1, 24).speed, 2.0, 1e-12);
    EXPECT_EQ(t.pose(0, 24 * 6).speed, 0.0);
}

TEST(Constraints, PolylineHeadingAndLoop) {
    PathDesc p;
    p.points = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
    p.loop = true;
    p.count = 4;
    p.speed = {{{}, 0, 10.0}};
    PathTrack t(p, 10);  // 10 fps: 1 m per frame
    EXPECT_DOUBLE_EQ(t.length(), 40);
    EXPECT_DOUBLE_EQ(t.spacing(), 10);  // length / count on loops
    PathPose s = t.point_at(15);
    expect_near3(s.position, {10, 0, 5});
    expect_near3(s.heading, {0, 0, 1});
    // rotate_y(yaw) maps local +x onto the heading: (cos, -sin) = (0, 1).
    EXPECT_NEAR(std::cos(s.yaw), 0, 1e-12);
    EXPECT_NEAR(-std::sin(s.yaw), 1, 1e-12);
    // Wraps past the end of the loop (the closing edge runs back to the start).
    expect_near3(t.point_at(35).position, {0, 0, 5});
    expect_near3(t.point_at(45).position, t.point_at(5).position);
    // Instance 3 starts at 0; after 47 frames it is at 47 - 40 = 7 m.
    expect_near3(t.pose(3, 47).position, {7, 0, 0});
    // The four instances stay evenly spread (10 m apart) at any time.
    for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(std::fmod(t.pose(k, 13).arclength - t.pose(k + 1, 13).arclength + 40, 40), 10, 1e-9);
    EXPECT_FALSE(t.pose(0, 1e6).stopped);
}

TEST(Constraints, SpeedKeysIntegrateExactly) {
    PathDesc p;
    p.points = {{0, 0}, {0, 100}};
    p.speed = {{{}, 24, 0.0}, {{}, 72, 2.0}};  // rest for 1 s, ramp to 2 m/s over 2 s
    PathTrack t(p, 24);
    EXPECT_EQ(t.speed_at(0), 0.0);
    EXPECT_DOUBLE_EQ(t.speed_at(48), 1.0);
    EXPECT_EQ(t.speed_at(500), 2.0);
    EXPECT_EQ(t.distance_at(24), 0.0);
    EXPECT_NEAR(t.distance_at(48), 0.5, 1e-12);  // ½·1 s·1 m/s
    EXPECT_NEAR(t.distance_at(72), 2.0, 1e-12);  // ½·2 s·2 m/s
    EXPECT_NEAR(t.distance_at(96), 4.0, 1e-12);  // + 1 s at 2 m/s
    // Default spacing on an open path: length / (2 count).
    EXPECT_DOUBLE_EQ(t.spacing(), 50);
    expect_near3(t.pose(0, 96).position, {0, 0, 4});
    expect_near3(t.pose(0, 96).heading, {0, 0, 1});
}

TEST(Constraints, CameraKeys) {
    CameraDesc c;
    c.position = {0, 1, 0};
    c.look_at = {0, 1, 10};
    c.fov_deg = 40;
    CameraPose still = camera_at(c, 55);
    EXPECT_EQ(still.position, c.position);
    c.keys = {{{}, 10, {0, 1, 0}, {0, 1, 10}, 40}, {{}, 20, {10, 1, 0}, {0, 1, 10}, 60}};
    expect_near3(camera_at(c, 0).position, {0, 1, 0});
    expect_near3(camera_at(c, 15).position, {5, 1, 0});
    EXPECT_DOUBLE_EQ(camera_at(c, 15).fov_deg, 50);
    expect_near3(camera_at(c, 99).position, {10, 1, 0});
}
