// glTF reader: known answers on handmade assets (tests/data/gltf, written by
// make_fixtures.py there), the real three.js exports, and one case per kind of
// broken file (tests/data/bad/gltf).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <string>

#include "base/error.h"
#include "base/parallel.h"
#include "io/mesh_anim.h"
#include "test_util.h"

namespace {

namespace fs = std::filesystem;
using bltest::test_data;
using synth::Exit;
using synth::LoadOptions;
using synth::MeshAnimation;
using synth::read_gltf;

fs::path fixture(const std::string& name) { return test_data() / "gltf" / name; }
fs::path bad_fixture(const std::string& name) { return test_data() / "bad" / "gltf" / name; }

LoadOptions opts(float fps = 0.0f, bool weld = true) {
    LoadOptions o;
    o.fps = fps;
    o.weld = weld;
    return o;
}

/// Reading `name` from tests/data/bad/gltf fails with `code`, naming the file
/// and saying `expect`, on one line.
void expect_error(const std::string& name, Exit code, const std::string& expect) {
    try {
        read_gltf(bad_fixture(name), opts());
        ADD_FAILURE() << name << ": no error";
    } catch (const synth::Error& e) {
        EXPECT_EQ(int(e.code()), int(code)) << e.describe();
        EXPECT_NE(e.describe().find(name), std::string::npos) << e.describe();
        EXPECT_NE(e.describe().find(expect), std::string::npos) << e.describe();
        EXPECT_EQ(e.describe().find('\n'), std::string::npos) << e.describe();
    }
}

// ---- known answers -------------------------------------------------------------

// The quad: stored vertices 2 and 4 share a corner (a UV seam), the target moves
// vertex 1 by +1 in x and the seam corner by +2 in z, the node adds x += 10.
TEST(Gltf, MorphQuadBakesKeysExactly) {
    MeshAnimation a = read_gltf(fixture("morph_quad.gltf"), opts(0.0f, /*weld=*/false));
    ASSERT_EQ(a.num_frames, 2);
    ASSERT_EQ(a.num_vertices, 5);
    EXPECT_EQ(a.num_triangles(), 2);
    EXPECT_FLOAT_EQ(a.fps, 1.0f);  // keys 1 s apart
    // Frame 0: weight 0, rest pose moved by the node.
    EXPECT_EQ(a.vertex(0, 1), (synth::Vec3f{11, 0, 0}));
    EXPECT_EQ(a.vertex(0, 2), (synth::Vec3f{11, 1, 0}));
    // Frame 1: weight 1.
    EXPECT_EQ(a.vertex(1, 0), (synth::Vec3f{10, 0, 0}));
    EXPECT_EQ(a.vertex(1, 1), (synth::Vec3f{12, 0, 0}));
    EXPECT_EQ(a.vertex(1, 2), (synth::Vec3f{11, 1, 2}));
    EXPECT_EQ(a.vertex(1, 4), (synth::Vec3f{11, 1, 2}));
    ASSERT_EQ(a.parts.size(), 1u);
    EXPECT_EQ(a.parts[0].name, "quad");
    EXPECT_TRUE(a.vertex_of_stored.empty());
}

TEST(Gltf, MorphQuadWeldsSeamAndKeepsCornerUvs) {
    MeshAnimation a = read_gltf(fixture("morph_quad.gltf"), opts());
    ASSERT_EQ(a.num_vertices, 4);
    ASSERT_EQ(a.vertex_of_stored.size(), 5u);
    EXPECT_EQ(a.vertex_of_stored[2], a.vertex_of_stored[4]);
    ASSERT_EQ(a.corner_uvs.size(), 12u);
    // Triangle 1 is stored (0, 4, 3): its seam corner keeps uv (0.5, 0.5) while
    // triangle 0 sees the same vertex with uv (1, 0) -> flipped to v-up (1, 1).
    EXPECT_EQ(a.triangles[1][1], a.triangles[0][2]);
    EXPECT_FLOAT_EQ(a.corner_uvs[0 * 6 + 2 * 2 + 0], 1.0f);
    EXPECT_FLOAT_EQ(a.corner_uvs[0 * 6 + 2 * 2 + 1], 1.0f);
    EXPECT_FLOAT_EQ(a.corner_uvs[1 * 6 + 1 * 2 + 0], 0.5f);
    EXPECT_FLOAT_EQ(a.corner_uvs[1 * 6 + 1 * 2 + 1], 0.5f);
    // Vertex 0 stored with v = 1 (glTF top) reads as v = 0 (OBJ bottom).
    EXPECT_FLOAT_EQ(a.corner_uvs[1], 0.0f);
}

TEST(Gltf, MorphQuadKeepsEncodedBaseColourTexture) {
    MeshAnimation a = read_gltf(fixture("morph_quad.gltf"), opts());
    EXPECT_EQ(a.texture_mime, "image/png");
    ASSERT_GT(a.texture_bytes.size(), 8u);
    EXPECT_EQ(std::string(a.texture_bytes.begin() + 1, a.texture_bytes.begin() + 4), "PNG");
}

// GLB exporters put the image in the BIN chunk: its bytes come through untouched.
TEST(Gltf, GlbBufferViewTexture) {
    MeshAnimation a = read_gltf(fixture("morph_quad_texture.glb"), opts());
    EXPECT_EQ(a.texture_mime, "image/png");
    ASSERT_GT(a.texture_bytes.size(), 8u);
    EXPECT_EQ(a.texture_bytes[0], 0x89);
    // PNG ends with the IEND chunk: the whole image, not the padded view tail.
    std::string tail(a.texture_bytes.end() - 8, a.texture_bytes.end() - 4);
    EXPECT_EQ(tail, "IEND");
}

TEST(Gltf, ResamplesLinearAtFps) {
    MeshAnimation a = read_gltf(fixture("morph_quad.gltf"), opts(4.0f, false));
    ASSERT_EQ(a.num_frames, 5);  // t = 0, 0.25, ..., 1
    EXPECT_FLOAT_EQ(a.fps, 4.0f);
    for (int f = 0; f < 5; ++f) {
        float w = f / 4.0f;
        EXPECT_FLOAT_EQ(a.vertex(f, 1)[0], 11.0f + w) << "frame " << f;
        EXPECT_FLOAT_EQ(a.vertex(f, 4)[2], 2.0f * w) << "frame " << f;
    }
}

// Frames bake in parallel: the result must not depend on the thread count.
TEST(Gltf, SameResultAtAnyThreadCount) {
    const int before = synth::thread_count();
    synth::set_thread_count(1);
    MeshAnimation one = read_gltf(fixture("node_trs.gltf"), opts(240.0f));
    synth::set_thread_count(0);
    MeshAnimation many = read_gltf(fixture("node_trs.gltf"), opts(240.0f));
    synth::set_thread_count(before);
    ASSERT_EQ(one.num_frames, 241);
    EXPECT_EQ(one.positions, many.positions);
    EXPECT_EQ(one.content_hash(), many.content_hash());
}

TEST(Gltf, GlbMatchesGltf) {
    MeshAnimation text = read_gltf(fixture("morph_quad.gltf"), opts(3.0f));
    MeshAnimation bin = read_gltf(fixture("morph_quad.glb"), opts(3.0f));
    EXPECT_EQ(text.positions, bin.positions);
    EXPECT_EQ(text.triangles, bin.triangles);
    EXPECT_EQ(text.corner_uvs, bin.corner_uvs);
    EXPECT_EQ(text.texture_bytes, bin.texture_bytes);
}

// The same morph target stored as a sparse accessor (no bufferView: zeros, plus
// three replaced elements) bakes to the same positions.
TEST(Gltf, SparseMorphTargetMatchesDense) {
    MeshAnimation dense = read_gltf(fixture("morph_quad.gltf"), opts(4.0f, false));
    MeshAnimation sparse = read_gltf(fixture("morph_sparse.gltf"), opts(4.0f, false));
    EXPECT_EQ(sparse.positions, dense.positions);
    EXPECT_EQ(sparse.vertex(4, 1), (synth::Vec3f{12, 0, 0}));
}

TEST(Gltf, HugeFpsIsRefused) {
    try {
        read_gltf(fixture("morph_quad.gltf"), opts(1e7f));
        ADD_FAILURE() << "no error";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), Exit::usage);
        EXPECT_NE(e.describe().find("more than a million frames"), std::string::npos) << e.describe();
    }
}

TEST(Gltf, StepHoldsPreviousKey) {
    // Keys at 0, 0.5, 1 s with weights 0, 1, 0.5.
    MeshAnimation keys = read_gltf(fixture("morph_step.gltf"), opts(0.0f, false));
    ASSERT_EQ(keys.num_frames, 3);
    EXPECT_FLOAT_EQ(keys.fps, 2.0f);
    MeshAnimation a = read_gltf(fixture("morph_step.gltf"), opts(4.0f, false));
    ASSERT_EQ(a.num_frames, 5);
    const float expect[5] = {0.0f, 0.0f, 1.0f, 1.0f, 0.5f};
    for (int f = 0; f < 5; ++f) EXPECT_FLOAT_EQ(a.vertex(f, 1)[0], 11.0f + expect[f]) << "frame " << f;
}

TEST(Gltf, CubicSplineUsesTangents) {
    // Key 0: value 0, out-tangent 1; key 1: value 1, in-tangent 0; dt = 1 s.
    MeshAnimation a = read_gltf(fixture("morph_cubic.gltf"), opts(4.0f, false));
    ASSERT_EQ(a.num_frames, 5);
    for (int f = 0; f < 5; ++f) {
        double u = f / 4.0;
        double w = (-2 * u * u * u + 3 * u * u) + (u * u * u - 2 * u * u + u) * 1.0;
        EXPECT_NEAR(a.vertex(f, 1)[0], 11.0 + w, 1e-5) << "frame " << f;
    }
    EXPECT_FLOAT_EQ(a.vertex(0, 1)[0], 11.0f);
    EXPECT_FLOAT_EQ(a.vertex(4, 1)[0], 12.0f);
}

TEST(Gltf, NodeTrsAnimationAndStripFan) {
    // Parent translates (0,0,0) -> (0,2,0); the mesh node rotates 0 -> 90 deg about z.
    MeshAnimation a = read_gltf(fixture("node_trs.gltf"), opts(2.0f, false));
    ASSERT_EQ(a.num_frames, 3);
    ASSERT_EQ(a.num_vertices, 9);
    EXPECT_EQ(a.num_triangles(), 2 + 3);  // strip of 4, fan of 5
    ASSERT_EQ(a.parts.size(), 2u);
    EXPECT_EQ(a.parts[0].name, "spinner/0");
    EXPECT_EQ(a.parts[1].vertex_begin, 4);
    EXPECT_EQ(a.parts[1].vertex_end, 9);
    // Strip: second triangle flipped to keep the winding.
    EXPECT_EQ(a.triangles[0], (std::array<int32_t, 3>{0, 1, 2}));
    EXPECT_EQ(a.triangles[1], (std::array<int32_t, 3>{2, 1, 3}));
    EXPECT_EQ(a.triangles[2], (std::array<int32_t, 3>{4, 5, 6}));
    // Stored vertex 0 at (1, 0, 0).
    const double s = std::sqrt(0.5);
    auto v0 = a.vertex(1, 0);  // t = 0.5: 45 deg, y += 1
    EXPECT_NEAR(v0[0], s, 1e-6);
    EXPECT_NEAR(v0[1], s + 1.0, 1e-6);
    auto v2 = a.vertex(2, 0);  // t = 1: 90 deg, y += 2
    EXPECT_NEAR(v2[0], 0.0, 1e-6);
    EXPECT_NEAR(v2[1], 3.0, 1e-6);
    EXPECT_EQ(a.vertex(0, 0), (synth::Vec3f{1, 0, 0}));
}

TEST(Gltf, NoAnimationGivesOneFrame) {
    MeshAnimation a = read_gltf(fixture("static_quad.gltf"), opts());
    EXPECT_EQ(a.num_frames, 1);
    EXPECT_EQ(a.num_vertices, 4);
    EXPECT_EQ(a.vertex(0, 2), (synth::Vec3f{2, 2, 0}));  // node scale 2
    EXPECT_FALSE(a.has_uvs());
}

TEST(Gltf, MissingFileIsNoInput) {
    try {
        read_gltf(fixture("no_such_file.glb"), opts());
        ADD_FAILURE() << "no error";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), Exit::no_input);
        EXPECT_NE(e.describe().find("no_such_file.glb"), std::string::npos);
    }
}

// ---- real exports (three.js GLTFExporter, UV seams) ----------------------------------

struct RealCase {
    const char* file;
    int stored, welded, triangles, frames;
};

void check_real(const RealCase& c) {
    fs::path path = bltest::shared_data() / "gltf" / c.file;
    MeshAnimation raw = read_gltf(path, opts(0.0f, false));
    EXPECT_EQ(raw.num_vertices, c.stored);
    MeshAnimation a = read_gltf(path, opts());
    EXPECT_EQ(a.num_vertices, c.welded);
    EXPECT_EQ(int(a.vertex_of_stored.size()), c.stored);
    EXPECT_EQ(a.num_triangles(), c.triangles);
    EXPECT_EQ(a.num_frames, c.frames);
    EXPECT_FLOAT_EQ(a.fps, 10.0f);
    EXPECT_EQ(int(a.corner_uvs.size()), c.triangles * 6);
    // The morph animation really moves the mesh.
    float moved = 0;
    for (int v = 0; v < a.num_vertices; ++v)
        for (int ax = 0; ax < 3; ++ax)
            moved = std::max(moved, std::abs(a.vertex(c.frames / 2, v)[ax] - a.vertex(0, v)[ax]));
    EXPECT_GT(moved, 1.0f);
    a.validate();
}

TEST(Gltf, RealHorse) {
    BL_REQUIRE_SHARED_DATA();
    check_real({"Horse.glb", 796, 494, 984, 16});
}
TEST(Gltf, RealFlamingo) {
    BL_REQUIRE_SHARED_DATA();
    check_real({"Flamingo.glb", 337, 273, 542, 15});
}
TEST(Gltf, RealParrot) {
    BL_REQUIRE_SHARED_DATA();
    check_real({"Parrot.glb", 497, 315, 626, 13});
}

TEST(Gltf, RealHorseResampledAtFps) {
    BL_REQUIRE_SHARED_DATA();
    MeshAnimation keys = read_gltf(bltest::shared_data() / "gltf" / "Horse.glb", opts());
    MeshAnimation a = read_gltf(bltest::shared_data() / "gltf" / "Horse.glb", opts(20.0f));
    EXPECT_EQ(a.num_frames, 31);  // 1.5 s at 20 fps, both ends included
    EXPECT_EQ(a.num_vertices, keys.num_vertices);
    // Even frames land on the keys.
    for (int v = 0; v < a.num_vertices; v += 37)
        for (int ax = 0; ax < 3; ++ax) EXPECT_NEAR(a.vertex(6, v)[ax], keys.vertex(3, v)[ax], 1e-3);
}

// load_source dispatches .glb here; the CLI reports the welded counts and exit codes.
TEST(Gltf, InfoCommandReadsGlb) {
    BL_REQUIRE_SHARED_DATA();
    auto r = bltest::run_synth("info '" + (bltest::shared_data() / "gltf" / "Flamingo.glb").string() + "' --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["vertices"], 273);
    EXPECT_EQ(j["triangles"], 542);
    EXPECT_EQ(j["frames"], 15);
}

TEST(Gltf, InfoCommandBadGltfExits65) {
    auto r = bltest::run_synth("info '" + bad_fixture("dotdot_uri.gltf").string() + "'");
    EXPECT_EQ(r.exit_code, 65);
    EXPECT_NE(r.err.find("dotdot_uri.gltf"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("leaves the asset's folder"), std::string::npos) << r.err;
}

// ---- broken files: one case each ------------------------------------------------

TEST(GltfBad, AccessorPastBuffer) { expect_error("accessor_past_buffer.gltf", Exit::data, "runs past its bufferView"); }
TEST(GltfBad, BufferViewPastBuffer) { expect_error("view_past_buffer.gltf", Exit::data, "but buffer 0 holds"); }
TEST(GltfBad, WrongComponentType) {
    expect_error("wrong_component.gltf", Exit::data, "component type UNSIGNED_SHORT, expected FLOAT");
}
TEST(GltfBad, WrongAccessorType) { expect_error("wrong_type.gltf", Exit::data, "has type VEC2, expected VEC3"); }
TEST(GltfBad, DotDotUri) { expect_error("dotdot_uri.gltf", Exit::data, "leaves the asset's folder"); }
TEST(GltfBad, AbsoluteUri) { expect_error("absolute_uri.gltf", Exit::data, "is an absolute path"); }
TEST(GltfBad, SchemeUri) { expect_error("scheme_uri.gltf", Exit::data, "URI scheme other than data:"); }
TEST(GltfBad, MissingBufferFile) { expect_error("missing_buffer_file.gltf", Exit::data, "missing.bin"); }
TEST(GltfBad, Version1) { expect_error("version1.gltf", Exit::data, "expected a glTF 2.x asset"); }
TEST(GltfBad, SparseIndexOutOfRange) {
    expect_error("sparse_index_range.gltf", Exit::data, "sparse index 2 is 7, but the accessor has 5 elements");
}
TEST(GltfBad, SparseIndicesUnsorted) {
    expect_error("sparse_unsorted.gltf", Exit::data, "sparse indices must increase");
}
TEST(GltfBad, SparsePastView) {
    expect_error("sparse_past_view.gltf", Exit::data, "sparse indices run past bufferView");
}
TEST(GltfBad, Skinned) {
    expect_error("skinned.gltf", Exit::data, "skinning is not supported; bake it to a point cache");
}
TEST(GltfBad, DracoRequired) { expect_error("draco_required.gltf", Exit::data, "KHR_draco_mesh_compression"); }
TEST(GltfBad, ExtensionRequired) {
    expect_error("extension_required.gltf", Exit::data, "KHR_mesh_quantization is required but not supported");
}
TEST(GltfBad, NoMesh) { expect_error("no_mesh.gltf", Exit::data, "holds no mesh"); }
TEST(GltfBad, LinesMode) { expect_error("lines_mode.gltf", Exit::data, "mode LINES"); }
TEST(GltfBad, IndexOutOfRange) {
    expect_error("index_out_of_range.gltf", Exit::data, "is 99, but the primitive has 5");
}
TEST(GltfBad, NanPosition) { expect_error("nan_position.gltf", Exit::data, "is not finite"); }
TEST(GltfBad, InfKeyTime) { expect_error("inf_key_time.gltf", Exit::data, "is not finite"); }
TEST(GltfBad, TimesBackwards) { expect_error("times_backwards.gltf", Exit::data, "input times must increase"); }
TEST(GltfBad, WeightsCount) { expect_error("weights_count.gltf", Exit::data, "expected 2 (2 keys x 1 morph targets)"); }
TEST(GltfBad, NodeCycle) { expect_error("node_cycle.gltf", Exit::data, "is the child of node"); }
// A newline inside a quoted URI must not break the one-line message.
TEST(GltfBad, UriWithNewline) { expect_error("uri_newline.gltf", Exit::data, "URI \"../x?second line.bin\" leaves"); }
TEST(GltfBad, ImagePastBuffer) { expect_error("image_past_buffer.glb", Exit::data, "used by image 0, spans bytes"); }
TEST(GltfBad, BadJson) { expect_error("bad_json.gltf", Exit::data, "not a valid glTF file"); }
TEST(GltfBad, TruncatedGlb) { expect_error("truncated.glb", Exit::data, "truncated GLB"); }
TEST(GltfBad, DummyExport) { expect_error("dummy.glb", Exit::data, "placeholder left by a failed export"); }
TEST(GltfBad, OneByteFile) { expect_error("one_byte.glb", Exit::data, "file is 1 byte, too short to be glTF"); }
TEST(GltfBad, NotGlb) { expect_error("not_glb.glb", Exit::data, "\"glTF\" magic"); }

// A symbolic link inside the asset's folder must not lead outside it.
TEST(GltfBad, SymlinkOutOfFolder) {
    bltest::TempDir dir;
    fs::create_directories(dir / "asset");
    {
        std::ofstream secret(dir / "secret.bin", std::ios::binary);
        secret << std::string(256, 'x');
    }
    fs::create_symlink(dir / "secret.bin", dir / "asset" / "quad.bin");
    std::ofstream(dir / "asset" / "link.gltf")
        << R"({"asset":{"version":"2.0"},"buffers":[{"uri":"quad.bin","byteLength":256}]})";
    try {
        read_gltf(dir / "asset" / "link.gltf", opts());
        ADD_FAILURE() << "no error";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), Exit::data);
        EXPECT_NE(e.describe().find("resolves outside the asset's folder"), std::string::npos) << e.describe();
    }
}

}  // namespace
