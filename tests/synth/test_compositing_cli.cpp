// Scene keys and command-line habits for compositing: start_frame numbering,
// background / ground choices, one-line TOML errors, --version, -q, render
// inputs checked by `run`, and `export`'s OBJ parts.
#include <algorithm>
#include <fstream>
#include <regex>

#include "io/mesh_anim.h"
#include "scene/scene_parser.h"
#include "test_util.h"

using namespace synth;
using bltest::run_command;
using bltest::run_synth;
namespace fs = std::filesystem;

namespace {

SceneParseResult parse(const std::string& body) {
    return parse_scene_string("version = 1\n" + body + "[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n",
                              "s.toml", "/scenes");
}

std::string errors(const SceneParseResult& r) {
    std::string s;
    for (const auto& d : r.diagnostics) s += d.str() + "\n";
    return s;
}

// A small scene renderable in well under a second.
constexpr const char* TINY = R"(version = 1
[scene]
name = "tiny"
frames = 3
start_frame = 1001
[[template]]
name = "flag"
source = "sample:flag?frames=24"
[[region]]
template = "flag"
polygon = [[-1, -1], [1, -1], [1, 1], [-1, 1]]
count = 1
[render]
width = 16
height = 12
spp = 1
max_depth = 1
background = "transparent"
)";

}  // namespace

TEST(SceneKeys, StartFrameShiftsSceneKeysButNotTemplateMetadata) {
    auto r = parse(R"([scene]
frames = 100
start_frame = 1001
[[force]]
position = [0, 0, 0]
keys = [ { frame = 1001, arrow = [0.5, 0, 0] }, { frame = 1051, arrow = [0, 0, 0.5] } ]
[camera]
keys = [ { frame = 1010 }, { frame = 1090, position = [1, 2, 3] } ]
)");
    ASSERT_TRUE(r.ok()) << errors(r);
    EXPECT_EQ(r.scene.start_frame, 1001);
    ASSERT_EQ(r.scene.forces.size(), 1u);
    EXPECT_EQ(r.scene.forces[0].keys[0].frame, 0);
    EXPECT_EQ(r.scene.forces[0].keys[1].frame, 50);
    EXPECT_EQ(r.scene.camera.keys[0].frame, 9);
    EXPECT_EQ(r.scene.camera.keys[1].frame, 89);
    // Default 0: keys as written.
    auto d = parse("[camera]\nkeys = [ { frame = 5 }, { frame = 9 } ]\n");
    ASSERT_TRUE(d.ok()) << errors(d);
    EXPECT_EQ(d.scene.start_frame, 0);
    EXPECT_EQ(d.scene.camera.keys[0].frame, 5);
    // A constant arrow (one key, held) is fine whatever start_frame is.
    auto c = parse("[scene]\nstart_frame = 1001\n[[force]]\nposition = [0, 0, 0]\narrow = [0.5, 0, 0]\n");
    ASSERT_TRUE(c.ok()) << errors(c);
}

TEST(SceneKeys, KeyBeforeStartFrameAndBadChoicesAreErrorsWithTheirLine) {
    auto r = parse("[scene]\nstart_frame = 1001\n[camera]\nkeys = [ { frame = 12 }, { frame = 1020 } ]\n");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(errors(r).find("s.toml:5:"), std::string::npos) << errors(r);
    EXPECT_NE(errors(r).find("before scene.start_frame = 1001"), std::string::npos) << errors(r);
    auto b = parse("[render]\nbackground = \"transparnt\"\nground = \"catcher\"\n");
    ASSERT_FALSE(b.ok());
    EXPECT_NE(errors(b).find(
                  "s.toml:3:14: error: \"render.background\" = \"transparnt\" is not one of \"sky\", \"transparent\"; "
                  "did you mean \"transparent\"?"),
              std::string::npos)
        << errors(b);
    EXPECT_NE(errors(b).find("s.toml:4:"), std::string::npos) << errors(b);
    auto ok = parse("[render]\nbackground = \"sky\"\nground = \"hidden\"\n");
    ASSERT_TRUE(ok.ok()) << errors(ok);
    EXPECT_EQ(ok.scene.render.ground, GroundMode::hidden);
    EXPECT_EQ(ok.scene.render.background, Background::sky);
}

TEST(SceneKeys, TomlSyntaxErrorsAreOneLineWithFileLineColumn) {
    auto r = parse_scene_string("version = 1\n[render]\ndwaa = tru\n", "bad.toml", "/scenes");
    ASSERT_FALSE(r.ok());
    ASSERT_FALSE(r.diagnostics.empty());
    const std::string line = r.diagnostics[0].str();
    EXPECT_EQ(line.find('\n'), std::string::npos) << line;
    EXPECT_TRUE(std::regex_search(line, std::regex("^bad\\.toml:3:[0-9]+: error: TOML syntax: "))) << line;
    // Through the CLI: one "error:" line.
    bltest::TempDir dir;
    std::ofstream(dir / "bad.toml") << "version = 1\n[scene]\nname = tiny\n";
    auto c = run_synth("run " + (dir / "bad.toml").string());
    EXPECT_EQ(c.exit_code, 65);
    EXPECT_EQ(std::count(c.err.begin(), c.err.end(), '\n'), 1) << c.err;
    EXPECT_NE(c.err.find("bad.toml:3:"), std::string::npos) << c.err;
}

TEST(Habits, VersionOnBothTools) {
    for (const char* tool : {"backlot-synth", "backlot-render"}) {
        auto r = run_command((bltest::bin_dir() / tool).string() + " --version");
        EXPECT_EQ(r.exit_code, 0) << tool << r.err;
        EXPECT_TRUE(std::regex_search(r.out, std::regex(std::string("^") + tool + " [0-9]+\\.[0-9]+"))) << r.out;
    }
}

TEST(Habits, RunChecksTexturesAndEnvironmentWithTheirLine) {
    bltest::TempDir dir;
    std::ofstream(dir / "s.toml") << "version = 1\n[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n"
                                     "material = { texture = \"missing.png\" }\n"
                                     "[[region]]\ntemplate = \"flag\"\npolygon = [[0,0],[1,0],[1,1]]\ncount = 1\n";
    auto r = run_synth("run " + (dir / "s.toml").string() + " --out " + (dir / "out").string());
    EXPECT_EQ(r.exit_code, 66) << r.err;
    EXPECT_NE(r.err.find("s.toml:5:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;
    // A file that is there but not an image, and an environment that is not EXR.
    std::ofstream(dir / "notes.png") << "not a png";
    std::ofstream(dir / "t.toml") << "version = 1\n[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n"
                                     "material = { texture = \"notes.png\" }\n";
    auto t = run_synth("run " + (dir / "t.toml").string() + " --out " + (dir / "out").string());
    EXPECT_EQ(t.exit_code, 65) << t.err;
    EXPECT_NE(t.err.find("t.toml:5:"), std::string::npos) << t.err;
    EXPECT_NE(t.err.find("not a PNG or JPEG"), std::string::npos) << t.err;
    std::ofstream(dir / "u.toml") << "version = 1\n[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n"
                                     "[render]\nenvironment = \"notes.png\"\n";
    auto u = run_synth("run " + (dir / "u.toml").string() + " --out " + (dir / "out").string());
    EXPECT_EQ(u.exit_code, 65) << u.err;
    EXPECT_NE(u.err.find("u.toml:6:"), std::string::npos) << u.err;
    EXPECT_NE(u.err.find("not an OpenEXR image"), std::string::npos) << u.err;
}

TEST(Habits, QuietRenderPrintsNothingAndFramesStartAtStartFrame) {
    const bltest::SceneDir tiny("tiny", TINY);
    const std::string render = tiny.render_command("out");
    auto q = run_command(render + " -q");
    ASSERT_EQ(q.exit_code, 0) << q.err;
    EXPECT_EQ(q.err, "") << "-q prints no progress";
    for (int f : {1001, 1002, 1003}) EXPECT_TRUE(fs::exists(tiny.frame("out", f))) << f;
    EXPECT_FALSE(fs::exists(tiny.frame("out", 0)));
    // --frames counts in the scene's numbers.
    auto one = run_command(render + " -q --frames 1002");
    EXPECT_EQ(one.exit_code, 0) << one.err;
    auto outside = run_command(render + " -q --frames 0-2");
    EXPECT_EQ(outside.exit_code, 64);
    EXPECT_NE(outside.err.find("outside the scene's frames 1001..1003"), std::string::npos) << outside.err;
    // Without -q the progress shows.
    auto loud = run_command(render + " --frames 1001");
    EXPECT_NE(loud.err.find("render: 1/1 frames"), std::string::npos) << loud.err;
}

TEST(Export, EachPartIsItsOwnObjectWithItsFacesAfterItsVertices) {
    bltest::TempDir dir;
    MeshAnimation a;
    a.num_vertices = 6;
    a.num_frames = 1;
    a.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 0, 0, 6, 0, 0, 5, 1, 0};
    a.triangles = {{3, 4, 5}, {0, 1, 2}};  // out of part order on purpose
    a.parts = {{"cloth", 0, 3}, {"pole", 3, 6}};
    write_obj(dir / "p.obj", a);
    std::ifstream in(dir / "p.obj");
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);)
        if (!l.empty() && l[0] != '#') lines.push_back(l);
    const std::vector<std::string> want = {"o cloth", "v 0 0 0", "v 1 0 0", "v 0 1 0", "f 1 2 3",
                                           "o pole",  "v 5 0 0", "v 6 0 0", "v 5 1 0", "f 4 5 6"};
    EXPECT_EQ(lines, want);
    // Read back: the same vertices in the same order, both parts named.
    MeshAnimation b = load_source((dir / "p.obj").string());
    EXPECT_EQ(b.num_vertices, 6);
    ASSERT_EQ(b.parts.size(), 2u);
    EXPECT_EQ(b.parts[0].name, "cloth");
    EXPECT_EQ(b.parts[1].name, "pole");
    EXPECT_EQ(b.triangles.size(), 2u);
}

TEST(ExportScene, WithoutBlenderFailsNamingIt) {
    const bltest::SceneDir tiny("tiny", TINY);
    const fs::path& dir = tiny.dir.path();
    auto r = run_synth("export-scene " + tiny.scene.string() + " --format abc -o " + (dir / "x.abc").string() +
                       " --blender /nonexistent/blender");
    EXPECT_EQ(r.exit_code, 66);
    EXPECT_NE(r.err.find("Blender"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("/nonexistent/blender"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "x.abc"));
    auto bad = run_synth("export-scene " + tiny.scene.string() + " --format fbx -o " + (dir / "x.fbx").string());
    EXPECT_EQ(bad.exit_code, 64) << bad.err;
}
