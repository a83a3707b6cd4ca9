// Levels of detail (synth/lod): half-edge collapse keeps a subset of the
// template's vertices, so its frames animate every level by indexing; each
// level's stated error bounds the real deviation at every frame; the bank
// carries the levels, checksummed and range-checked.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "bank/render_bank.h"
#include "base/error.h"
#include "lod/lod.h"
#include "pipeline/pipeline.h"

using synth::LodLevel;

namespace {

std::set<int32_t> vertex_set(const std::vector<std::array<int32_t, 3>>& tris) {
    std::set<int32_t> s;
    for (const auto& t : tris) s.insert(t.begin(), t.end());
    return s;
}

}  // namespace

TEST(Lod, LevelsUseASubsetOfTheTemplatesVerticesAndStateBoundsThatHoldAtEveryFrame) {
    // The sample bamboo, small: leaves are open sheets, and the wind bends them.
    const synth::MeshAnimation a = synth::load_source_or_sample("sample:bamboo?vertices=700&frames=20");
    const std::vector<LodLevel> levels =
        synth::build_lods(a.num_vertices, a.triangles, a.positions.data(), a.num_frames);
    ASSERT_GE(levels.size(), 2u) << "a 700-vertex clump should have coarser levels";
    std::set<int32_t> previous = vertex_set(a.triangles);
    size_t previous_tris = a.triangles.size();
    float previous_error = 0;
    for (size_t l = 0; l < levels.size(); ++l) {
        const LodLevel& level = levels[l];
        const std::set<int32_t> vs = vertex_set(level.triangles);
        // Every level indexes original vertices, and each keeps a subset of the finer one's.
        EXPECT_TRUE(std::includes(previous.begin(), previous.end(), vs.begin(), vs.end())) << "level " << l + 1;
        EXPECT_EQ(int(vs.size()), level.vertices);
        EXPECT_LT(level.triangles.size(), previous_tris) << "level " << l + 1;
        EXPECT_LT(vs.size(), previous.size()) << "level " << l + 1;
        // Errors grow with coarseness, and a coarse level has a real one.
        EXPECT_GE(level.error, previous_error) << "level " << l + 1;
        EXPECT_GT(level.error, 0.0f);
        // The stated error bounds the distance of every template vertex, at every
        // frame (the level animated by indexing those frames), from the level's surface.
        const float real = synth::brute_force_lod_error(a.num_vertices, a.triangles, a.positions.data(), a.num_frames,
                                                        level.triangles);
        EXPECT_LE(real, level.error) << "level " << l + 1;
        EXPECT_GT(real, 0.0f);
        previous = vs;
        previous_tris = level.triangles.size();
        previous_error = level.error;
    }
    // Deterministic: the same levels again.
    const std::vector<LodLevel> again =
        synth::build_lods(a.num_vertices, a.triangles, a.positions.data(), a.num_frames);
    ASSERT_EQ(again.size(), levels.size());
    for (size_t l = 0; l < levels.size(); ++l) {
        EXPECT_EQ(again[l].triangles, levels[l].triangles);
        EXPECT_EQ(again[l].error, levels[l].error);
    }
}

TEST(Lod, PointTriangleDistanceMatchesTheClosestPointByCases) {
    const double a[3] = {0, 0, 0}, b[3] = {2, 0, 0}, c[3] = {0, 2, 0};
    const double above[3] = {0.5, 0.5, 3}, beyond_edge[3] = {2, 2, 0}, past_vertex[3] = {-1, -1, 0};
    EXPECT_DOUBLE_EQ(synth::point_triangle_distance(above, a, b, c), 3.0);
    EXPECT_NEAR(synth::point_triangle_distance(beyond_edge, a, b, c), std::sqrt(2.0), 1e-12);
    EXPECT_NEAR(synth::point_triangle_distance(past_vertex, a, b, c), std::sqrt(2.0), 1e-12);
    const double d[3] = {4, 0, 0}, p[3] = {1, 1, 0};  // degenerate (a line): distance to the segment
    EXPECT_NEAR(synth::point_triangle_distance(p, a, b, d), 1.0, 1e-12);
}

TEST(Lod, UvSeamsLeaveNoPerVertexUvsAndConsistentUvsFollowTheLevel) {
    const std::vector<std::array<int32_t, 3>> tris = {{0, 1, 2}, {0, 2, 3}};
    const std::vector<float> uvs = {0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1};
    const std::vector<std::array<int32_t, 3>> level = {{0, 1, 3}};
    EXPECT_EQ(synth::lod_corner_uvs(4, tris, uvs, level), (std::vector<float>{0, 0, 1, 0, 0, 1}));
    std::vector<float> seam = uvs;
    seam[6] = 0.5f;  // vertex 0 has another UV on the second triangle
    EXPECT_TRUE(synth::lod_corner_uvs(4, tris, seam, level).empty());
}

TEST(Lod, TheBankCarriesTheLevelsAndRejectsBadOnes) {
    const synth::MeshAnimation a = synth::load_source_or_sample("sample:bamboo?vertices=700&frames=20");
    synth::TemplateBank bank;
    synth::BankTemplate t;
    t.name = "bamboo";
    t.num_vertices = a.num_vertices, t.num_frames = a.num_frames, t.num_groups = 1;
    t.triangles = a.triangles;
    t.frames = a.positions;
    t.loops = {1};
    for (int v = 0; v <= a.num_vertices; ++v) t.seam_offsets.push_back(v);
    t.seam_groups.assign(size_t(a.num_vertices), 0);
    t.seam_weights.assign(size_t(a.num_vertices), 1.0f);
    for (LodLevel& l : synth::build_lods(a.num_vertices, a.triangles, a.positions.data(), a.num_frames))
        t.lods.push_back(synth::BankLod{std::move(l.triangles), {}, l.error});
    ASSERT_FALSE(t.lods.empty());
    bank.templates.push_back(t);
    const synth::TemplateBank back = synth::decode_template_bank(synth::encode_template_bank(bank), "bank");
    ASSERT_EQ(back.templates.size(), 1u);
    ASSERT_EQ(back.templates[0].lods.size(), t.lods.size());
    for (size_t l = 0; l < t.lods.size(); ++l) {
        EXPECT_EQ(back.templates[0].lods[l].triangles, t.lods[l].triangles);
        EXPECT_EQ(back.templates[0].lods[l].error, t.lods[l].error);
    }
    // A level indexing past the template, or errors out of order: corrupt (exit 65).
    auto rejects = [&](synth::TemplateBank b, const char* what) {
        try {
            synth::decode_template_bank(synth::encode_template_bank(b), "bank");
            ADD_FAILURE() << "accepted " << what;
        } catch (const synth::Error& e) {
            EXPECT_EQ(e.code(), synth::Exit::data) << what;
            EXPECT_NE(std::string(e.what()).find("level"), std::string::npos) << e.what();
        }
    };
    synth::TemplateBank bad = bank;
    bad.templates[0].lods[0].triangles[0][1] = a.num_vertices;
    rejects(bad, "a vertex out of range");
    bad = bank;
    bad.templates[0].lods.back().error = -1;
    rejects(bad, "a smaller error on a coarser level");
    bad = bank;
    bad.templates[0].lods[0].corner_uvs = {0, 0};
    rejects(bad, "UVs on a template without");
}
