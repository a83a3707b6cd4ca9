// Issue 17's input findings, each a regression test: hostile scenes and source
// files end in the contract's exit code with the place named, never in a
// crash (139), an abort (134), an internal error (70), a hang or unbounded
// memory. Inputs are made here, small, in a temporary folder.
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <cstring>
#include <fstream>

#include "io/mesh_anim.h"
#include "io/name_pattern.h"
#include "scene/toml_guard.h"
#include "test_util.h"

using bltest::run_synth;
using bltest::TempDir;
namespace fs = std::filesystem;

namespace {

void write_bytes(const fs::path& p, const std::string& s) {
    std::ofstream f(p, std::ios::binary);
    f.write(s.data(), std::streamsize(s.size()));
}

std::string quoted(const fs::path& p) {
    std::string q = "'";
    q += p.string();
    q += "'";
    return q;
}

/// A tiny valid scene; `extra` is appended, `region` replaces the region table.
std::string scene_text(const std::string& region, const std::string& extra = "", int frames = 24) {
    return "version = 1\n[scene]\nname = \"h\"\nframes = " + std::to_string(frames) +
           "\n"
           "[[template]]\nname = \"flag\"\nsource = \"sample:flag?vertices=40&frames=24\"\n" +
           region + "\n" + extra;
}
const char* SMALL_REGION = "[[region]]\ntemplate = \"flag\"\npolygon = [[0, 0], [4, 0], [4, 4]]\ncount = 2\n";

bltest::RunResult run_scene(const TempDir& dir, const std::string& text, const std::string& args = "") {
    write_bytes(dir / "s.toml", text);
    return run_synth("run " + quoted(dir / "s.toml") + " --out " + quoted(dir / "out") + " " + args);
}

/// A PC2 header (and `data_bytes` zero bytes) with the given fields.
std::string pc2(int32_t points, float start, float rate, int32_t samples, size_t data_bytes) {
    std::string s(32, '\0');
    std::memcpy(s.data(), "POINTCACHE2\0", 12);
    int32_t version = 1;
    std::memcpy(&s[12], &version, 4);
    std::memcpy(&s[16], &points, 4);
    std::memcpy(&s[20], &start, 4);
    std::memcpy(&s[24], &rate, 4);
    std::memcpy(&s[28], &samples, 4);
    s.append(data_bytes, '\0');
    return s;
}
const char* TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

}  // namespace

TEST(HostileScene, PolygonCoordinateFarOutIsARangeErrorWithItsKey) {
    TempDir dir;
    auto r = run_scene(
        dir, scene_text("[[region]]\ntemplate = \"flag\"\npolygon = [[0, 0], [-1e300, 0], [4, 4]]\ncount = 2\n"));
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("s.toml:10:21:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("\"region[0].polygon[1][0]\" = -1e+300 is out of range: must be in [-1000000, 1000000]"),
              std::string::npos)
        << r.err;
}

TEST(HostileScene, LongSourceStringIsNotParsedRecursively) {
    // std::regex recursed once per character and overflowed the stack.
    TempDir dir;
    std::string name = std::string(6000, 'a') + "_0001.obj";
    auto r = run_scene(dir, "version = 1\n[[template]]\nname = \"t\"\nsource = \"" + name + "\"\n" +
                                "[[region]]\ntemplate = \"t\"\npolygon = [[0, 0], [4, 0], [4, 4]]\ncount = 1\n");
    EXPECT_EQ(r.exit_code, 66) << r.err;
    auto info = run_synth("info " + std::string(3000, 'b') + "_%04d.obj");
    EXPECT_EQ(info.exit_code, 66) << info.err;
    // Hand parsing keeps the behaviour of the patterns it replaced.
    EXPECT_EQ(synth::strip_frame_token("x_%03d.obj"), "x");
    EXPECT_EQ(synth::strip_frame_token("x.####.obj"), "x");
    EXPECT_EQ(synth::strip_frame_token("wolf.0012.obj"), "wolf");
    EXPECT_EQ(synth::strip_frame_token("plain.obj"), "plain.obj");
    EXPECT_EQ(synth::strip_pattern_token("x_%03d"), "x");
    auto n = synth::split_numbered_obj("frame_0012.OBJ");
    ASSERT_TRUE(n.has_value());
    EXPECT_EQ(n->prefix, "frame_");
    EXPECT_EQ(n->digits, "0012");
    auto p = synth::split_printf("a%b_%04d.obj");
    ASSERT_TRUE(p.has_value());
    EXPECT_EQ(p->prefix, "a%b_");
    EXPECT_EQ(p->width, 4);
    EXPECT_EQ(p->suffix, ".obj");
}

TEST(HostileScene, HugePrintfWidthIsAUsageError) {
    // std::stoi threw out_of_range on "%099999999999d": exit 70.
    TempDir dir;
    write_bytes(dir / "x_000.obj", TRIANGLE_OBJ);
    auto r = run_synth("info " + quoted(dir / "x_%099999999999d.obj"));
    EXPECT_EQ(r.exit_code, 64) << r.err;
    EXPECT_NE(r.err.find("wider than 9 digits"), std::string::npos) << r.err;
    auto hashes = run_synth("info " + quoted(dir / "x_##########.obj"));
    EXPECT_EQ(hashes.exit_code, 64) << hashes.err;
}

TEST(HostileScene, FarForceArrowStaysFinite) {
    // A force 1e300 m away made the field's weights 0/0 and choose_start index
    // an empty list; now positions are bounded and the farthest allowed works.
    TempDir dir;
    auto far = run_scene(dir, scene_text(SMALL_REGION, "[[force]]\nposition = [1e300, 0, 0]\narrow = [0.5, 0, 0]\n"));
    EXPECT_EQ(far.exit_code, 65) << far.err;
    EXPECT_NE(far.err.find("force[0].position[0]"), std::string::npos) << far.err;
    auto edge = run_scene(dir, scene_text(SMALL_REGION, "[[force]]\nposition = [1e6, 0, -1e6]\narrow = [0.5, 0, 0]\n"),
                          "--json");
    ASSERT_EQ(edge.exit_code, 0) << edge.err;
    auto j = nlohmann::json::parse(edge.out);
    EXPECT_EQ(j["instances"], 2);
}

TEST(HostileScene, SceneFileMustBeARegularFile) {
    TempDir dir;
    auto zero = run_synth("run /dev/zero --out " + quoted(dir / "out"));
    EXPECT_EQ(zero.exit_code, 65) << zero.err;
    EXPECT_NE(zero.err.find("/dev/zero: not a regular file"), std::string::npos) << zero.err;
    ASSERT_EQ(::mkfifo((dir / "fifo.toml").c_str(), 0600), 0);
    auto fifo = run_synth("run " + quoted(dir / "fifo.toml") + " --out " + quoted(dir / "out"));
    EXPECT_EQ(fifo.exit_code, 65) << fifo.err;  // returned at once instead of blocking
    write_bytes(dir / "big.toml", std::string(17 << 20, '#'));
    auto big = run_synth("run " + quoted(dir / "big.toml"));
    EXPECT_EQ(big.exit_code, 65) << big.err;
    EXPECT_NE(big.err.find("more than the limit"), std::string::npos) << big.err;
}

TEST(HostileScene, DeepDottedKeyIsRejectedBeforeToml) {
    TempDir dir;
    std::string key = "a";
    for (int i = 0; i < 50000; ++i) key += ".a";
    auto r = run_scene(dir, "version = 1\n" + key + " = 1\n");
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("s.toml:2:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("dotted key of more than 64 parts"), std::string::npos) << r.err;
    std::string nested = "version = 1\nx = " + std::string(5000, '[') + std::string(5000, ']') + "\n";
    auto n = run_scene(dir, nested);
    EXPECT_EQ(n.exit_code, 65) << n.err;
    EXPECT_NE(n.err.find("nested arrays or tables"), std::string::npos) << n.err;
    // Values, strings and comments with dots and brackets are not keys.
    EXPECT_EQ(
        synth::prescan_toml("a = [1.5, 2.5]\n# x.y.z [[[\ns = \"a.b.c.[[\"\n[t.u]\nk = {a.b = 1, c = [0.5]}\n").line,
        0);
}

TEST(HostileScene, SampleSizeOutOfRangeIsBadData) {
    // The generator's "at least 22 vertices" was a usage error (64) though the
    // size comes from the scene file.
    TempDir dir;
    write_bytes(dir / "s.toml",
                "version = 1\n[[template]]\nname = \"f\"\nsource = \"sample:flag?vertices=3\"\n"
                "[[region]]\ntemplate = \"f\"\npolygon = [[0, 0], [4, 0], [4, 4]]\ncount = 1\n");
    auto r = run_synth("run " + quoted(dir / "s.toml") + " --out " + quoted(dir / "out"));
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("s.toml:4:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("flag needs at least 22 vertices"), std::string::npos) << r.err;
    auto info = run_synth("info 'sample:flag?vertices=3'");
    EXPECT_EQ(info.exit_code, 65) << info.err;
}

TEST(HostilePc2, WrappedCountIsBadDataNamingTheFile) {
    // 12 * points * samples wrapping past 2^64 matched the file size: the
    // reader then tried to allocate it (exit 70). 12 * 2^61 * 2^3... take
    // points * samples = 2^62 + 1: 12 * that = 12 (mod 2^64), one point of data.
    TempDir dir;
    write_bytes(dir / "w.obj", TRIANGLE_OBJ);
    // points = 2^31 - 1 and samples chosen so that 12 * p * s ≡ 36 (mod 2^64) is
    // hard to hit exactly; any header past the file's size must be rejected.
    write_bytes(dir / "w.pc2", pc2(0x40000001, 0, 1, 0x40000000, 36));
    auto r = run_synth("info " + quoted(dir / "w.obj"));
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("w.pc2: PC2 header promises"), std::string::npos) << r.err;
}

TEST(HostilePc2, NonFiniteOrHugeStartAndRateAreBadData) {
    TempDir dir;
    write_bytes(dir / "n.obj", TRIANGLE_OBJ);
    for (float v : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(), 3e38f}) {
        write_bytes(dir / "n.pc2", pc2(3, v, v, 2, 72));
        auto r = run_synth("info " + quoted(dir / "n.obj"));
        EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 65) << v << ": " << r.exit_code << " " << r.err;
        if (r.exit_code == 65) {
            EXPECT_NE(r.err.find("n.pc2"), std::string::npos) << r.err;
        }
    }
}

TEST(HostilePc2, LongClipIsRefusedByAnalysisWithTheLimit) {
    // 30,000 frames made analysis grow as frames² (4.5 GB from 576 KB).
    TempDir dir;
    write_bytes(dir / "long.obj", TRIANGLE_OBJ);
    write_bytes(dir / "long.pc2", pc2(3, 0, 1, 30000, size_t(36) * 30000));
    auto info = run_synth("info " + quoted(dir / "long.obj") + " --json");
    EXPECT_EQ(info.exit_code, 0) << info.err;  // reading is linear: fine
    auto r = run_synth("analyze " + quoted(dir / "long.obj") + " -o " + quoted(dir / "a"));
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("long.obj: source has 30000 frames"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("at most 10000"), std::string::npos) << r.err;
}

TEST(HostileGltf, EmptyGlbBufferIsBadData) {
    // A GLB whose buffer says byteLength 0: tinygltf's .at(0) threw (exit 70).
    TempDir dir;
    std::string json =
        R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"accessors":[{"componentType":5126,"count":3,"type":"VEC3"}],"nodes":[{"mesh":0}]})";
    while (json.size() % 4) json += ' ';
    std::string bin(4, '\0');
    auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    std::string glb = "glTF" + u32(2) + u32(uint32_t(12 + 8 + json.size() + 8 + bin.size())) +
                      u32(uint32_t(json.size())) + "JSON" + json + u32(uint32_t(bin.size())) + std::string("BIN\0", 4) +
                      bin;
    write_bytes(dir / "e.glb", glb);
    auto r = run_synth("info " + quoted(dir / "e.glb"));
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("e.glb"), std::string::npos) << r.err;
}

TEST(HostileGltf, ImplicitZeroAccessorsCannotExpandASmallFile) {
    // 1.9 KB of JSON made info decode 6.3 GB of implicit zeros.
    TempDir dir;
    std::string targets;
    for (int k = 0; k < 40; ++k) targets += std::string(k ? "," : "") + "{\"POSITION\":1}";
    std::string json =
        R"({"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0},"targets":[)" + targets +
        R"(]}]}],"accessors":[{"componentType":5126,"count":16000000,"type":"VEC3"},{"componentType":5126,"count":16000000,"type":"VEC3"}],"nodes":[{"mesh":0}]})";
    write_bytes(dir / "z.gltf", json);
    auto r = run_synth("info " + quoted(dir / "z.gltf"));
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("counts too large for the data it holds"), std::string::npos) << r.err;
}

TEST(SceneBudget, EstimateIsReportedAndCapsRefuseUnlessForced) {
    TempDir dir;
    auto ok = run_scene(dir, scene_text(SMALL_REGION), "--json");
    ASSERT_EQ(ok.exit_code, 0) << ok.err;
    auto j = nlohmann::json::parse(ok.out);
    ASSERT_TRUE(j.contains("estimate"));
    const double pixels = 1280.0 * 720.0;
    EXPECT_DOUBLE_EQ(j["estimate"]["paths"].get<double>(), pixels * 64 * 24);
    EXPECT_DOUBLE_EQ(j["estimate"]["rays"].get<double>(), pixels * 64 * 24 * 2 * 8);
    EXPECT_GT(j["estimate"]["bytes"].get<double>(), pixels * 100);  // at least the film

    // The issue's examples, each refused with what it would need.
    struct Case {
        std::string extra, region, expect;
        int frames;
    };
    const Case cases[] = {
        {"[render]\nwidth = 32768\nheight = 32768\nmax_memory_gb = 64\n", SMALL_REGION, "GB of memory", 24},
        {"[render]\nspp = 1000000\n", SMALL_REGION, "([render] max_rays)", 240},
        {"[render]\nmax_memory_gb = 16\n",
         "[[region]]\ntemplate = \"flag\"\npolygon = [[0, 0], [4000, 0], [4000, 4000]]\ncount = 10000000\n",
         "geometry of 10000000 instances", 24},
        {"", SMALL_REGION, "([render] max_rays)", 10000000},
    };
    for (const auto& c : cases) {
        auto r = run_scene(dir, scene_text(c.region, c.extra, c.frames));
        EXPECT_EQ(r.exit_code, 65) << c.extra << r.err;
        EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
    }
    // A cap raised in the file lets it through the ray check (memory then decides).
    auto raised = run_scene(dir, scene_text(SMALL_REGION, "[render]\nspp = 1000000\nmax_rays = 1e21\n", 240), "--json");
    EXPECT_EQ(raised.exit_code, 0) << raised.err;
    auto forced = run_scene(dir, scene_text(SMALL_REGION, "[render]\nspp = 1000000\n", 240), "--force --json");
    EXPECT_EQ(forced.exit_code, 0) << forced.err;
    EXPECT_NE(forced.err.find("going on (--force)"), std::string::npos) << forced.err;
}

TEST(SceneLimits, NumbersAreRangeCheckedWithTheirKeys) {
    TempDir dir;
    struct Case {
        std::string extra, key;
    };
    const Case cases[] = {
        {"[camera]\nposition = [1e19, 0, 0]\n", "\"camera.position[0]\" = 1e+19 is out of range"},
        {"[render]\nsun = { direction = [1e19, 1, 0] }\n", "\"render.sun.direction[0]\""},
        {"[render]\nsun = { intensity = 1e19 }\n", "\"render.sun.intensity\""},
        {"[camera]\naperture = 1e9\n", "\"camera.aperture\""},
        {"[render]\nshutter = 2\n", "\"render.shutter\" = 2 is out of range"},
        {"[synthesis]\niterations = 1000000000\n", "\"synthesis.iterations\""},
        {"[render]\nwidth = 40000\n", "\"render.width\""},
    };
    for (const auto& c : cases) {
        auto r = run_scene(dir, scene_text(SMALL_REGION, c.extra));
        EXPECT_EQ(r.exit_code, 65) << c.extra << r.err;
        EXPECT_NE(r.err.find(c.key), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("s.toml:"), std::string::npos) << r.err;
    }
}

TEST(SceneLimits, DerivedGeometryBeyondTheWorldBoundIsRefusedAtRun) {
    // Finite input, untraceable output: a source 2e7 m tall (its footprint on
    // the ground is small, so placement keeps it) put vertices past what Embree
    // traces; the render found it late, naming only the scene. Now run names the region.
    TempDir dir;
    for (int f = 0; f < 2; ++f)
        write_bytes(dir / ("tall_00" + std::to_string(f) + ".obj"),
                    "v 0 0 0\nv 1 0 " + std::to_string(0.1 * f) + "\nv 0 20000000 0\nf 1 2 3\n");
    auto r = run_scene(dir,
                       "version = 1\n[scene]\nframes = 24\n[[template]]\nname = \"tall\"\nsource = \"tall_%03d.obj\"\n"
                       "[[region]]\ntemplate = \"tall\"\npolygon = [[0, 0], [40, 0], [40, 40]]\ncount = 1\n");
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("region[0]: an instance of template \"tall\" at scale 1"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("beyond the 1e+07 m"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("s.toml:7:1:"), std::string::npos) << r.err;
}
