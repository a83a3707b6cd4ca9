// Source-animation I/O: round trips with exact counts, the real clips in
// ../shared/data, and the reader's strictness.
#include <bit>
#include <cctype>
#include <cmath>
#include <fstream>

#include "base/error.h"
#include "base/file_util.h"
#include "io/mesh_anim.h"
#include "test_util.h"

using namespace synth;
using bltest::TempDir;

namespace {

// A small deforming quad strip: 2*(n+1) vertices, 2n triangles, F frames.
MeshAnimation make_strip(int n, int frames) {
    MeshAnimation a;
    a.num_vertices = 2 * (n + 1);
    a.num_frames = frames;
    a.fps = 30;
    for (int i = 0; i < n; ++i) {
        int v = 2 * i;
        a.triangles.push_back({v, v + 1, v + 2});
        a.triangles.push_back({v + 1, v + 3, v + 2});
    }
    a.positions.resize(size_t(frames) * a.num_vertices * 3);
    for (int f = 0; f < frames; ++f)
        for (int v = 0; v < a.num_vertices; ++v) {
            float* p = a.frame(f) + v * 3;
            p[0] = float(v / 2) * 0.1f;
            p[1] = float(v % 2) + 0.01f * std::sin(0.3f * f + v);
            p[2] = 0.05f * std::cos(0.2f * f * (v + 1)) + 1e-7f * v;
        }
    return a;
}

void write_text(const fs::path& p, const std::string& s) {
    std::ofstream f(p, std::ios::binary);
    f << s;
}

// Expect load_source(source) to throw with `code` and a message containing `needle`.
void expect_error(const std::string& source, Exit code, const std::string& needle, const LoadOptions& opt = {}) {
    try {
        load_source(source, opt);
        FAIL() << "expected an error loading " << source;
    } catch (const Error& e) {
        EXPECT_EQ(int(e.code()), int(code)) << e.describe();
        EXPECT_NE(e.describe().find(needle), std::string::npos) << "message: " << e.describe();
    }
}

}  // namespace

TEST(Io, ObjPc2RoundTripIsExact) {
    TempDir dir;
    MeshAnimation a = make_strip(7, 13);
    a.metadata.assign(13, Vec3f{0.5f, 0.0f, 0.25f});
    write_obj_pc2((dir / "strip").string(), a);
    MeshAnimation b = load_source((dir / "strip.obj").string());
    EXPECT_EQ(b.num_vertices, 16);
    EXPECT_EQ(b.num_triangles(), 14);
    EXPECT_EQ(b.num_frames, 13);
    EXPECT_EQ(b.triangles, a.triangles);
    EXPECT_EQ(b.positions, a.positions);  // bit-exact through text and binary
    ASSERT_TRUE(b.has_metadata());
    EXPECT_FLOAT_EQ(b.metadata[12][2], 0.25f);
}

TEST(Io, ObjSequenceRoundTripAllPatternForms) {
    TempDir dir;
    MeshAnimation a = make_strip(3, 6);
    write_obj_sequence((dir / "s.%04d.obj").string(), a);
    for (std::string src : {(dir / "s.%04d.obj").string(), (dir / "s.####.obj").string(), dir.path().string(),
                            (dir / "s.0000.obj").string()}) {
        MeshAnimation b = load_source(src);
        EXPECT_EQ(b.num_frames, 6) << src;
        EXPECT_EQ(b.num_vertices, 8) << src;
        EXPECT_EQ(b.positions, a.positions) << src;
    }
}

TEST(Io, SequenceGapIsNamed) {
    TempDir dir;
    write_obj_sequence((dir / "g_%02d.obj").string(), make_strip(2, 5));
    fs::remove(dir / "g_03.obj");
    expect_error((dir / "g_%02d.obj").string(), Exit::data, "frame 3");
}

TEST(Io, SequenceVertexCountMismatchIsNamed) {
    TempDir dir;
    write_obj_sequence((dir / "m_%02d.obj").string(), make_strip(2, 3));
    write_obj(dir / "m_01.obj", make_strip(3, 1));
    expect_error((dir / "m_%02d.obj").string(), Exit::data, "m_01.obj: has 8 vertices");
}

TEST(Io, MddWithAndWithoutRestFrame) {
    TempDir dir;
    MeshAnimation a = make_strip(2, 4);
    write_obj(dir / "r.obj", a, 0);
    auto be32 = [](std::string& s, uint32_t v) {
        for (int k = 3; k >= 0; --k) s.push_back(char((v >> (8 * k)) & 0xff));
    };
    for (bool rest : {false, true}) {
        std::string s;
        be32(s, 4);
        be32(s, uint32_t(a.num_vertices));
        for (int f = 0; f < 4; ++f) {
            float t = f / 25.0f;
            be32(s, std::bit_cast<uint32_t>(t));
        }
        if (rest)
            for (int i = 0; i < a.num_vertices * 3; ++i) be32(s, std::bit_cast<uint32_t>(99.0f));
        for (float v : a.positions) be32(s, std::bit_cast<uint32_t>(v));
        write_text(dir / "r.mdd", s);
        LoadOptions opt;
        opt.cache = dir / "r.mdd";
        MeshAnimation b = load_source((dir / "r.obj").string(), opt);
        EXPECT_EQ(b.num_frames, 4);
        EXPECT_EQ(b.positions, a.positions) << "rest frame variant: " << rest;
        EXPECT_NEAR(b.fps, 25.0f, 1e-3);
    }
}

TEST(Io, ObjAcceptsBomCrlfAndNegativeIndices) {
    TempDir dir;
    write_text(dir / "q.obj", "\xEF\xBB\xBFv 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\nf -4 -3 -2 -1\r\n");
    MeshAnimation b = load_source((dir / "q.obj").string());
    EXPECT_EQ(b.num_vertices, 4);  // the BOM did not eat the first vertex
    EXPECT_EQ(b.num_triangles(), 2);
    EXPECT_EQ(b.num_frames, 1);
}

TEST(Io, WeldMergesSeamVerticesAndKeepsMap) {
    MeshAnimation a = make_strip(2, 3);
    // Duplicate vertex 2 as vertex 6 (a UV seam) and use it in the last triangle.
    std::vector<float> pos;
    for (int f = 0; f < 3; ++f) {
        pos.insert(pos.end(), a.frame(f), a.frame(f) + 18);
        pos.insert(pos.end(), a.frame(f) + 6, a.frame(f) + 9);
    }
    a.num_vertices = 7;
    a.positions = pos;
    a.triangles.back()[2] = 6;
    weld_by_position(a);
    EXPECT_EQ(a.num_vertices, 6);
    ASSERT_EQ(a.vertex_of_stored.size(), 7u);
    EXPECT_EQ(a.vertex_of_stored[6], a.vertex_of_stored[2]);
}

TEST(Io, MetadataInterpolatesStrengthLinearlyDirectionBySlerp) {
    TempDir dir;
    write_text(dir / "m.meta.csv", "frame,x,y,z\n0,1,0,0\n10,0,0,0.5\n");
    auto arrows = read_metadata_csv(dir / "m.meta.csv", 12);
    ASSERT_EQ(arrows.size(), 12u);
    auto len = [](const Vec3f& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); };
    EXPECT_NEAR(len(arrows[5]), 0.75f, 1e-5);
    EXPECT_NEAR(std::atan2(arrows[5][2], arrows[5][0]), M_PI / 4, 1e-4);  // halfway round
    EXPECT_NEAR(arrows[11][2], 0.5f, 1e-6);                               // held after the last key
}

TEST(Io, AtomicWriteLeavesNoTempFile) {
    TempDir dir;
    write_file_atomic(dir / "a.txt", "hello");
    int files = 0;
    for (auto& e : fs::directory_iterator(dir.path())) {
        ++files;
        EXPECT_EQ(e.path().filename(), "a.txt");
    }
    EXPECT_EQ(files, 1);
}

// Every clip in ../shared/data loads with the counts its README gives.
struct RealClip {
    const char* source;  ///< relative to the shared data folder
    int vertices, triangles, frames, parts;
};

void PrintTo(const RealClip& c, std::ostream* os) { *os << c.source; }

class RealData : public ::testing::TestWithParam<RealClip> {};

TEST_P(RealData, LoadsWithReadmeCounts) {
    BL_REQUIRE_SHARED_DATA();
    const RealClip& c = GetParam();
    MeshAnimation a = load_source((bltest::shared_data() / c.source).string());
    EXPECT_EQ(a.num_vertices, c.vertices);
    EXPECT_EQ(a.num_triangles(), c.triangles);
    EXPECT_EQ(a.num_frames, c.frames);
    EXPECT_EQ(int(a.parts.size()), c.parts);
    EXPECT_NO_THROW(a.validate());
}

INSTANTIATE_TEST_SUITE_P(
    SharedData, RealData,
    ::testing::Values(RealClip{"pc2/owl.obj", 315, 626, 20, 0}, RealClip{"pc2/fish1.obj", 118, 232, 19, 0},
                      RealClip{"pc2/crab.obj", 491, 978, 29, 0}, RealClip{"pc2/eagle.obj", 315, 626, 26, 0},
                      RealClip{"pc2/threejs_flag.obj", 595, 1056, 48, 2}, RealClip{"objseq/flamingo", 273, 542, 14, 0},
                      RealClip{"objseq/flamingo/flamingo_flyA_%03d.obj", 273, 542, 14, 0},
                      RealClip{"objseq/wolf/wolfRunA_v009001.obj", 383, 762, 17, 0}),
    [](const auto& info) {
        std::string s = info.param.source;
        std::string out;
        for (char ch : s) out += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
        return out;
    });

TEST(RealDataDetail, WolfKeepsItsPolygonsAndFlagItsTwoObjects) {
    BL_REQUIRE_SHARED_DATA();
    ObjMesh wolf = read_obj(bltest::shared_data() / "objseq/wolf/wolfRunA_v009001.obj");
    EXPECT_EQ(wolf.polygons, 396);
    MeshAnimation flag = load_source((bltest::shared_data() / "pc2/threejs_flag.obj").string());
    ASSERT_EQ(flag.parts.size(), 2u);
    EXPECT_EQ(
        flag.parts[0].vertex_end - flag.parts[0].vertex_begin + flag.parts[1].vertex_end - flag.parts[1].vertex_begin,
        595);
}

TEST(Io, SidecarOfANameEndingInADigitIsFound) {
    TempDir dir;
    MeshAnimation a = make_strip(2, 3);
    a.metadata.assign(3, Vec3f{0.1f, 0.2f, 0.3f});
    write_obj_pc2((dir / "bamboo1").string(), a);
    MeshAnimation b = load_source((dir / "bamboo1.obj").string());
    ASSERT_TRUE(b.has_metadata());
    EXPECT_FLOAT_EQ(b.metadata[2][1], 0.2f);
}
