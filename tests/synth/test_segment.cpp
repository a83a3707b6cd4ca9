// Segmentation (paper §4.1): randomized-cuts over-segments, k-means groups.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "base/error.h"
#include "base/parallel.h"
#include "segment/segmentation.h"
#include "test_util.h"

#include "sample/samples.h"

namespace {

using synth::MeshAnimation;
using synth::Segmentation;
using synth::SegmentOptions;
constexpr double PI = 3.14159265358979323846;

/// Append a grid of (nu+1) x (nv+1) vertices whose positions come from `at(u, v, frame)`;
/// `flip` reverses the winding. Returns the first vertex index.
template <typename At>
int add_grid(MeshAnimation& m, std::vector<std::vector<float>>& frames, int nu, int nv, bool flip, At at) {
    int base = m.num_vertices;
    for (int f = 0; f < int(frames.size()); ++f)
        for (int j = 0; j <= nv; ++j)
            for (int i = 0; i <= nu; ++i) {
                auto p = at(double(i) / nu, double(j) / nv, f);
                frames[f].insert(frames[f].end(), {float(p[0]), float(p[1]), float(p[2])});
            }
    auto id = [&](int i, int j) { return base + j * (nu + 1) + i; };
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            std::array<int32_t, 3> t0{id(i, j), id(i + 1, j), id(i + 1, j + 1)};
            std::array<int32_t, 3> t1{id(i, j), id(i + 1, j + 1), id(i, j + 1)};
            if (flip) std::swap(t0[1], t0[2]), std::swap(t1[1], t1[2]);
            m.triangles.push_back(t0);
            m.triangles.push_back(t1);
        }
    m.num_vertices += (nu + 1) * (nv + 1);
    return base;
}

void finish(MeshAnimation& m, const std::vector<std::vector<float>>& frames) {
    m.num_frames = int(frames.size());
    m.positions.clear();
    for (const auto& f : frames) m.positions.insert(m.positions.end(), f.begin(), f.end());
    m.validate();
}

/// Two flat flaps meeting at a concave right-angle hinge (the z axis), each
/// swinging about it with its own unrelated motion. Flap A: vertices
/// [0, flap_vertices), flap B: the rest; hinge vertices are duplicated per flap
/// and welded below so the mesh is one connected piece.
struct Flaps {
    MeshAnimation anim;
    std::vector<int> flap;  ///< 0 or 1 per vertex; -1 on the hinge
};
Flaps make_flaps(int frames = 60, int n = 8) {
    Flaps out;
    std::vector<std::vector<float>> fr(frames);
    auto angle_a = [&](int f) { return 0.35 * std::sin(2 * PI * f / frames); };
    auto angle_b = [&](int f) { return PI / 2 + 0.35 * std::sin(2 * PI * 2.7 * f / frames + 1.3); };
    // Winding chosen so both normals face into the wedge: the hinge is a valley.
    add_grid(out.anim, fr, n, n, true, [&](double u, double v, int f) {
        double a = angle_a(f);
        return std::array<double, 3>{u * std::cos(a), u * std::sin(a), v};
    });
    add_grid(out.anim, fr, n, n, false, [&](double u, double v, int f) {
        double a = angle_b(f);
        return std::array<double, 3>{u * std::cos(a), u * std::sin(a), v};
    });
    // Weld flap B's hinge column (u = 0) onto flap A's.
    int per = (n + 1) * (n + 1);
    std::vector<int32_t> remap(2 * per);
    int next = 0;
    for (int v = 0; v < 2 * per; ++v) {
        bool hinge_b = v >= per && (v - per) % (n + 1) == 0;
        remap[v] = hinge_b ? remap[v - per] : next++;
    }
    MeshAnimation m;
    m.num_vertices = next;
    for (auto& t : out.anim.triangles) m.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
    std::vector<std::vector<float>> welded(frames, std::vector<float>(size_t(next) * 3));
    for (int f = 0; f < frames; ++f)
        for (int v = 0; v < 2 * per; ++v)
            for (int a = 0; a < 3; ++a) welded[f][3 * remap[v] + a] = fr[f][3 * v + a];
    out.flap.assign(next, 0);
    for (int v = 0; v < 2 * per; ++v) {
        bool hinge = v % (n + 1) == 0 || (v >= per && (v - per) % (n + 1) == 0);
        out.flap[remap[v]] = hinge ? -1 : (v < per ? 0 : 1);
    }
    out.anim = m;
    finish(out.anim, welded);
    return out;
}

/// A waving cloth attached to a static pole (a separate, unwelded component),
/// like the flag sample. Pole vertices: [0, pole_vertices).
struct FlagFixture {
    MeshAnimation anim;
    int pole_vertices = 0;
};
FlagFixture make_flag(int frames = 48, int nu = 12, int nv = 8) {
    FlagFixture out;
    std::vector<std::vector<float>> fr(frames);
    // Pole: a thin square tube from y = -1 to 1 at x = -0.03.
    add_grid(out.anim, fr, 8, 4, false, [&](double u, double v, int) {
        double a = 2 * PI * u;
        return std::array<double, 3>{-0.03 + 0.02 * std::cos(a), -1.2 + 2.2 * v, 0.02 * std::sin(a)};
    });
    out.pole_vertices = out.anim.num_vertices;
    // Cloth: a travelling wave whose amplitude grows away from the pole.
    add_grid(out.anim, fr, nu, nv, false, [&](double u, double v, int f) {
        double t = 2 * PI * f / frames;
        double z = 0.25 * u * std::sin(5.0 * u - 2 * t) + 0.05 * u * std::sin(3.0 * v + t);
        return std::array<double, 3>{1.5 * u, v, z};
    });
    finish(out.anim, fr);
    return out;
}

/// Every vertex in exactly one group, ids 0..S-1, all non-empty; segments likewise.
void expect_valid(const MeshAnimation& anim, const Segmentation& s) {
    ASSERT_EQ(int(s.group_of_vertex.size()), anim.num_vertices);
    ASSERT_EQ(int(s.segment_of_vertex.size()), anim.num_vertices);
    ASSERT_GE(s.num_groups, 1);
    ASSERT_LE(s.num_groups, s.num_segments);
    std::vector<int> gsize(s.num_groups, 0), ssize(s.num_segments, 0);
    for (int v = 0; v < anim.num_vertices; ++v) {
        ASSERT_GE(s.group_of_vertex[v], 0);
        ASSERT_LT(s.group_of_vertex[v], s.num_groups);
        ASSERT_GE(s.segment_of_vertex[v], 0);
        ASSERT_LT(s.segment_of_vertex[v], s.num_segments);
        ++gsize[s.group_of_vertex[v]];
        ++ssize[s.segment_of_vertex[v]];
        EXPECT_EQ(s.group_of_vertex[v], s.group_of_segment[s.segment_of_vertex[v]]);
    }
    for (int g = 0; g < s.num_groups; ++g) EXPECT_GT(gsize[g], 0) << "group " << g;
    for (int j = 0; j < s.num_segments; ++j) EXPECT_GT(ssize[j], 0) << "segment " << j;
    ASSERT_EQ(s.edges.size(), s.edge_partition.size());
    for (float p : s.edge_partition) {
        EXPECT_GE(p, 0.0f);
        EXPECT_LE(p, 1.0f);
    }
    // Boundary edges are exactly the edges across groups.
    size_t across = 0;
    for (const auto& e : s.edges) across += s.group_of_vertex[e[0]] != s.group_of_vertex[e[1]];
    EXPECT_EQ(across, s.boundary_edges.size());
}

TEST(Segment, FlapsGiveTwoGroupsMatchingTheFlaps) {
    Flaps fl = make_flaps();
    Segmentation s = synth::segment_animation(fl.anim);
    expect_valid(fl.anim, s);
    EXPECT_EQ(s.num_groups, 2);
    std::set<int> in_a, in_b;
    for (int v = 0; v < fl.anim.num_vertices; ++v) {
        if (fl.flap[v] == 0) in_a.insert(s.group_of_vertex[v]);
        if (fl.flap[v] == 1) in_b.insert(s.group_of_vertex[v]);
    }
    EXPECT_EQ(in_a.size(), 1u);
    EXPECT_EQ(in_b.size(), 1u);
    EXPECT_NE(*in_a.begin(), *in_b.begin());
    std::printf("flaps: %d segments, %d groups\n", s.num_segments, s.num_groups);
}

TEST(Segment, ConcaveHingeCarriesTheHighestPartition) {
    Flaps fl = make_flaps();
    Segmentation s = synth::segment_animation(fl.anim);
    double hinge = 0, rest = 0;
    int nh = 0, nr = 0;
    for (size_t e = 0; e < s.edges.size(); ++e) {
        bool on_hinge = fl.flap[s.edges[e][0]] < 0 && fl.flap[s.edges[e][1]] < 0;
        (on_hinge ? hinge : rest) += s.edge_partition[e];
        (on_hinge ? nh : nr) += 1;
    }
    ASSERT_GT(nh, 0);
    hinge /= nh;
    rest /= nr;
    std::printf("mean partition: hinge %.3f, elsewhere %.3f (%d samples over %d frames)\n", hinge, rest, s.num_samples,
                s.frames_used);
    EXPECT_GT(hinge, 0.8);
    EXPECT_LT(rest, 0.5 * hinge);
}

TEST(Segment, FlagFixtureSeparatesPoleAndCloth) {
    FlagFixture fx = make_flag();
    Segmentation s = synth::segment_animation(fx.anim);
    expect_valid(fx.anim, s);
    std::printf("flag fixture: %d segments, %d groups\n", s.num_segments, s.num_groups);
    EXPECT_GE(s.num_groups, 2);
    // The pole is one group; the cloth's free edge lies in another.
    std::set<int> pole;
    for (int v = 0; v < fx.pole_vertices; ++v) pole.insert(s.group_of_vertex[v]);
    ASSERT_EQ(pole.size(), 1u);
    int free_edge_v = fx.anim.num_vertices - 1;  // u = 1 corner of the cloth
    EXPECT_NE(s.group_of_vertex[free_edge_v], *pole.begin());
    // No segment spans the two components.
    for (int v = 0; v < fx.pole_vertices; ++v)
        for (int w = fx.pole_vertices; w < fx.anim.num_vertices; ++w)
            ASSERT_NE(s.segment_of_vertex[v], s.segment_of_vertex[w]);
}

TEST(Segment, StaticAndTranslatingMeshesAreOneGroup) {
    FlagFixture fx = make_flag(24);
    MeshAnimation still = fx.anim, moving = fx.anim;
    for (int f = 0; f < still.num_frames; ++f) {
        std::memcpy(still.frame(f), fx.anim.frame(0), sizeof(float) * 3 * still.num_vertices);
        std::memcpy(moving.frame(f), fx.anim.frame(0), sizeof(float) * 3 * still.num_vertices);
        for (int v = 0; v < moving.num_vertices; ++v) moving.frame(f)[3 * v] += 0.1f * f;
    }
    for (const MeshAnimation* m : {&still, &moving}) {
        Segmentation s = synth::segment_animation(*m);
        expect_valid(*m, s);
        EXPECT_EQ(s.num_groups, 1);
        EXPECT_GE(s.num_segments, 2);  // the two components at least
    }
}

TEST(Segment, TinyMeshAndLooseVertices) {
    // Two triangles (too small to cut) plus two vertices that belong to no triangle.
    MeshAnimation m;
    m.num_vertices = 6;
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    std::vector<std::vector<float>> fr(10);
    for (int f = 0; f < 10; ++f) {
        float z = 0.1f * std::sin(float(f));
        fr[f] = {0, 0, 0, 1, 0, z, 1, 1, 0, 0, 1, z, 3, 3, 3, 4, 4, float(f)};
    }
    finish(m, fr);
    Segmentation s = synth::segment_animation(m);
    expect_valid(m, s);
    EXPECT_EQ(s.num_segments, 3);  // the quad, and each loose vertex alone
    EXPECT_EQ(s.segment_of_vertex[0], s.segment_of_vertex[3]);
    EXPECT_NE(s.segment_of_vertex[4], s.segment_of_vertex[5]);
    for (float p : s.edge_partition) EXPECT_EQ(p, 0.0f);

    // A single segment is a single group.
    MeshAnimation q = m;
    q.num_vertices = 4;
    std::vector<std::vector<float>> fq(10);
    for (int f = 0; f < 10; ++f) fq[f].assign(fr[f].begin(), fr[f].begin() + 12);
    finish(q, fq);
    Segmentation t = synth::segment_animation(q);
    expect_valid(q, t);
    EXPECT_EQ(t.num_segments, 1);
    EXPECT_EQ(t.num_groups, 1);
}

TEST(Segment, ManyLeavesArePooledAndGroupedByMotion) {
    // 300 separate two-triangle leaves (more segments than k-means takes
    // directly): even leaves sway along x, odd ones bob along y at another rate.
    const int leaves = 300, frames = 40;
    MeshAnimation m;
    std::vector<std::vector<float>> fr(frames);
    for (int l = 0; l < leaves; ++l) {
        double ox = 3.0 * (l % 20), oy = 3.0 * (l / 20);
        double jitter = 0.05 * ((l * 37) % 11);
        add_grid(m, fr, 1, 1, false, [&](double u, double v, int f) {
            double t = 2 * PI * f / frames;
            double dx = l % 2 == 0 ? std::sin(t + jitter) : 0.0;
            double dy = l % 2 == 1 ? 1.2 * std::sin(2 * t + 0.5 + jitter) : 0.0;
            return std::array<double, 3>{ox + u + dx, oy + v + dy, 0.0};
        });
    }
    finish(m, fr);
    synth::set_thread_count(1);
    Segmentation a = synth::segment_animation(m);
    synth::set_thread_count(2);
    Segmentation b = synth::segment_animation(m);
    synth::set_thread_count(0);
    expect_valid(m, a);
    EXPECT_EQ(a.num_segments, leaves);
    EXPECT_EQ(a.group_of_vertex, b.group_of_vertex);
    EXPECT_EQ(a.max_motion_difference, b.max_motion_difference);
    ASSERT_EQ(a.num_groups, 2);
    for (int v = 0; v < m.num_vertices; ++v) EXPECT_EQ(a.group_of_vertex[v], (v / 4) % 2) << "vertex " << v;
}

TEST(Segment, FrameBudgetSubsamplesEvenly) {
    FlagFixture fx = make_flag();  // 48 frames
    SegmentOptions o;
    EXPECT_EQ(synth::segment_animation(fx.anim, o).frames_used, 48);
    o.max_frames = 10;
    o.samples_per_frame = 3;
    o.levels_per_sample = 4;
    Segmentation s = synth::segment_animation(fx.anim, o);
    expect_valid(fx.anim, s);
    EXPECT_EQ(s.frames_used, 10);
    EXPECT_EQ(s.num_samples, 10 * 3 * 4);
    // Partition values are sample fractions: multiples of 1 / num_samples.
    for (float p : s.edge_partition) EXPECT_NEAR(p * s.num_samples, std::round(p * s.num_samples), 1e-3);
}

TEST(Segment, ManualGroupCount) {
    FlagFixture fx = make_flag();
    SegmentOptions o;
    for (int g : {1, 2, 3}) {
        o.groups = g;
        Segmentation s = synth::segment_animation(fx.anim, o);
        expect_valid(fx.anim, s);
        EXPECT_EQ(s.num_groups, g);
        EXPECT_TRUE(s.groups_given);
    }
    // More groups than the floor allows: a clear failure, never fewer groups.
    o.groups = 40;
    try {
        synth::segment_animation(fx.anim, o);
        ADD_FAILURE() << "40 groups on " << fx.anim.num_vertices << " vertices should fail";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), synth::Exit::data);
        EXPECT_NE(std::string(e.what()).find("40 groups"), std::string::npos) << e.what();
    }
}

/// Sizes of the groups of a segmentation.
std::vector<int> group_sizes(const Segmentation& s) {
    std::vector<int> n(s.num_groups, 0);
    for (int g : s.group_of_vertex) ++n[g];
    return n;
}

/// A banner pinned along its top edge, free below, blown by a gusting wind:
/// a smooth sheet without a crease (randomized cuts find no boundary on it).
MeshAnimation make_banner(int frames = 120, int nu = 24, int nv = 16) {
    MeshAnimation m;
    std::vector<std::vector<float>> fr(frames);
    add_grid(m, fr, nu, nv, false, [&](double u, double v, int f) {
        double t = f / 24.0;
        double gust = 0.6 + 0.4 * std::sin(2 * PI * 0.23 * t) * std::sin(2 * PI * 0.41 * t + 1.0);
        double hang = v * v;  // the pinned top row (v = 0) never moves
        double z = hang * (0.25 * gust * std::sin(2 * PI * (1.1 * t - 1.3 * u)) +
                           0.08 * std::sin(2 * PI * (2.7 * t + 0.9 * u)));
        double x = 2.0 * u + 0.05 * hang * std::sin(2 * PI * 0.7 * t + 3 * v);
        return std::array<double, 3>{x, -1.5 * v, z};
    });
    finish(m, fr);
    return m;
}

TEST(Segment, PinnedBannerIsOverSegmentedAndGrouped) {
    MeshAnimation m = make_banner();
    Segmentation s = synth::segment_animation(m);
    expect_valid(m, s);
    std::printf("banner: %d segments, %d groups (S by transitions %d, by alpha %d)\n", s.num_segments, s.num_groups,
                s.transitions_groups, s.alpha_groups);
    // Geometry has no cut here; the motion split must over-segment the sheet.
    EXPECT_GE(s.num_segments, 4);
    EXPECT_GT(s.num_groups, 1);
    for (int g : {2, 3, 4}) {
        SegmentOptions o;
        o.groups = g;
        Segmentation t = synth::segment_animation(m, o);
        expect_valid(m, t);
        EXPECT_EQ(t.num_groups, g);
    }
}

TEST(Segment, NoGroupUnderTheFloor) {
    // A large flap and a tiny one with motions of their own: the tiny one
    // (under 3 % of the vertices) may not stand as a group.
    MeshAnimation banner = make_banner(60);
    Flaps fl = make_flaps();
    for (const MeshAnimation* m : {&banner, &fl.anim}) {
        for (int g : {0, 2, 3}) {
            SegmentOptions o;
            o.groups = g;
            o.min_group_fraction = 0.1f;
            o.min_group_vertices = 8;
            Segmentation s = synth::segment_animation(*m, o);
            expect_valid(*m, s);
            const int floor_size = std::max(8, int(std::ceil(0.1 * m->num_vertices)));
            EXPECT_EQ(s.min_group_size, floor_size);
            for (int n : group_sizes(s)) EXPECT_GE(n, floor_size) << "groups " << g;
        }
    }
}

TEST(SegmentSample, CompositeGroundTruthIsRecovered) {
    // K strips of one sheet, each its own period and phase, one static, widths
    // 2..10: the groups must be the strips (ARI >= 0.9) and S = K.
    for (int K = 1; K <= 6; ++K) {
        SCOPED_TRACE(K);
        synth::SampleOptions so;
        so.parts = K;
        so.seed = 3;
        synth::SampleDetails d = synth::make_sample_details("composite", so);
        Segmentation s = synth::segment_animation(d.anim);
        expect_valid(d.anim, s);
        double ari = synth::adjusted_rand_index(d.truth, s.group_of_vertex);
        std::printf("composite K=%d: %d v, %d segments, S %d (transitions %d, alpha %d), ARI %.3f, %.3f s\n", K,
                    d.anim.num_vertices, s.num_segments, s.num_groups, s.transitions_groups, s.alpha_groups, ari,
                    s.seconds);
        EXPECT_EQ(s.num_groups, K);
        EXPECT_GE(ari, 0.9);
        for (int n : group_sizes(s)) EXPECT_GE(n, s.min_group_size);
    }
}

TEST(SegmentSample, CompositeGroupsGivenAreExact) {
    synth::SampleOptions so;
    so.parts = 3;
    synth::SampleDetails d = synth::make_sample_details("composite", so);
    for (int g = 1; g <= 5; ++g) {
        SegmentOptions o;
        o.groups = g;
        Segmentation s = synth::segment_animation(d.anim, o);
        expect_valid(d.anim, s);
        EXPECT_EQ(s.num_groups, g);
    }
}

TEST(Segment, AdjustedRandIndex) {
    std::vector<int32_t> a = {0, 0, 0, 1, 1, 1, 2, 2};
    std::vector<int32_t> renamed = {5, 5, 5, 3, 3, 3, 9, 9};
    EXPECT_DOUBLE_EQ(synth::adjusted_rand_index(a, renamed), 1.0);
    std::vector<int32_t> one(8, 0);
    EXPECT_LT(synth::adjusted_rand_index(a, one), 0.01);
    std::vector<int32_t> off = {0, 0, 1, 1, 1, 1, 2, 2};
    double r = synth::adjusted_rand_index(a, off);
    EXPECT_GT(r, 0.3);
    EXPECT_LT(r, 1.0);
}

TEST(Segment, SameSeedSameResultAtAnyThreadCount) {
    FlagFixture fx = make_flag();
    SegmentOptions o;
    o.seed = 7;
    synth::set_thread_count(1);
    Segmentation a = synth::segment_animation(fx.anim, o);
    synth::set_thread_count(2);
    Segmentation b = synth::segment_animation(fx.anim, o);
    Segmentation c = synth::segment_animation(fx.anim, o);
    synth::set_thread_count(0);
    for (const Segmentation* x : {&b, &c}) {
        EXPECT_EQ(a.edge_partition, x->edge_partition);
        EXPECT_EQ(a.segment_of_vertex, x->segment_of_vertex);
        EXPECT_EQ(a.group_of_vertex, x->group_of_vertex);
    }
    // A different seed samples different cuts.
    o.seed = 8;
    Segmentation d = synth::segment_animation(fx.anim, o);
    EXPECT_NE(a.edge_partition, d.edge_partition);
}

}  // namespace

namespace {

MeshAnimation load_pc2_clip(const std::string& name) {
    return synth::load_source((bltest::shared_data() / "pc2" / (name + ".obj")).string());
}

TEST(SegmentReal, AnimalsGetGroupsAndSensibleSegments) {
    BL_REQUIRE_SHARED_DATA();
    for (const char* name : {"crab", "eagle", "fish1", "owl"}) {
        SCOPED_TRACE(name);
        MeshAnimation a = load_pc2_clip(name);
        Segmentation s = synth::segment_animation(a);
        expect_valid(a, s);
        std::vector<int> gs(s.num_groups);
        for (int g : s.group_of_vertex) ++gs[g];
        std::printf("%-6s %4d v %4d t %3d f: %3d segments, %d groups (sizes", name, a.num_vertices, a.num_triangles(),
                    a.num_frames, s.num_segments, s.num_groups);
        for (int g : gs) std::printf(" %d", g);
        std::printf("), D %.4g, %d samples, %.3f s\n", s.max_motion_difference, s.num_samples, s.seconds);
        // Limbs, wings and fins are cut off the body, yet the mesh is not shattered.
        EXPECT_GE(s.num_segments, 2);
        EXPECT_LE(s.num_segments, SegmentOptions{}.max_segments);
        EXPECT_GE(s.num_groups, 1);
        // Segments are mesh-connected pieces: each over-segment is one edge-connected set.
        std::vector<int> parent(a.num_vertices);
        for (int v = 0; v < a.num_vertices; ++v) parent[v] = v;
        auto find = [&](int v) {
            while (parent[v] != v) v = parent[v] = parent[parent[v]];
            return v;
        };
        for (const auto& e : s.edges)
            if (s.segment_of_vertex[e[0]] == s.segment_of_vertex[e[1]]) parent[find(e[0])] = find(e[1]);
        std::map<int, std::set<int>> pieces;
        for (int v = 0; v < a.num_vertices; ++v) pieces[s.segment_of_vertex[v]].insert(find(v));
        for (const auto& [seg, roots] : pieces) EXPECT_EQ(roots.size(), 1u) << "segment " << seg;
    }
}

TEST(SegmentReal, ThreejsFlagSeparatesClothAndPole) {
    BL_REQUIRE_SHARED_DATA();
    MeshAnimation a = load_pc2_clip("threejs_flag");
    ASSERT_EQ(a.parts.size(), 2u);
    Segmentation s = synth::segment_animation(a);
    expect_valid(a, s);
    std::printf("threejs_flag: %d segments, %d groups, %.3f s\n", s.num_segments, s.num_groups, s.seconds);
    EXPECT_GE(s.num_groups, 2);
    // The cloth splits along its travelling wave; the pole, which sways a
    // little with the hoist, may go with the hoist's group. No over-segment
    // crosses the two objects, and no group is under the floor.
    std::set<int> segments_of[2];
    for (int p = 0; p < 2; ++p)
        for (int v = a.parts[p].vertex_begin; v < a.parts[p].vertex_end; ++v)
            segments_of[p].insert(s.segment_of_vertex[v]);
    for (int j : segments_of[0]) EXPECT_EQ(segments_of[1].count(j), 0u);
    for (int n : group_sizes(s)) EXPECT_GE(n, s.min_group_size);
}

TEST(SegmentReal, DeterministicAcrossThreadCounts) {
    BL_REQUIRE_SHARED_DATA();
    MeshAnimation a = load_pc2_clip("crab");
    synth::set_thread_count(1);
    Segmentation one = synth::segment_animation(a);
    synth::set_thread_count(2);
    Segmentation two = synth::segment_animation(a);
    synth::set_thread_count(0);
    EXPECT_EQ(one.edge_partition, two.edge_partition);
    EXPECT_EQ(one.segment_of_vertex, two.segment_of_vertex);
    EXPECT_EQ(one.group_of_vertex, two.group_of_vertex);
}

}  // namespace

namespace {

TEST(SegmentSample, FlagSeparatesPoleAndCloth) {
    MeshAnimation a = synth::make_sample("flag", {});
    Segmentation s = synth::segment_animation(a);
    expect_valid(a, s);
    std::printf("sample flag: %d segments, %d groups, %.3f s\n", s.num_segments, s.num_groups, s.seconds);
    const MeshAnimation::Part* pole = nullptr;
    for (const auto& p : a.parts)
        if (p.name == "pole") pole = &p;
    ASSERT_NE(pole, nullptr);
    std::set<int> pole_groups, cloth_groups;
    for (int v = 0; v < a.num_vertices; ++v)
        (v >= pole->vertex_begin && v < pole->vertex_end ? pole_groups : cloth_groups).insert(s.group_of_vertex[v]);
    ASSERT_EQ(pole_groups.size(), 1u);
    EXPECT_EQ(cloth_groups.count(*pole_groups.begin()), 0u);
}

TEST(SegmentSample, BambooStalksAreTheGroups) {
    // Each stalk its own stiffness and gust delay: the default analysis finds
    // one group per stalk (not height bands), at a reduced size to stay fast.
    for (int stalks : {3, 4}) {
        SCOPED_TRACE(stalks);
        synth::SampleOptions so;
        so.vertices = 4000;
        so.frames = 150;
        so.parts = stalks;
        synth::SampleDetails d = synth::make_sample_details("bamboo", so);
        Segmentation s = synth::segment_animation(d.anim);
        expect_valid(d.anim, s);
        double ari = synth::adjusted_rand_index(d.truth, s.group_of_vertex);
        std::printf("bamboo %d stalks: %d segments, %d groups, ARI %.3f, %.3f s\n", stalks, s.num_segments,
                    s.num_groups, ari, s.seconds);
        EXPECT_EQ(s.num_groups, stalks);
        EXPECT_GE(ari, 0.9);
    }
}

TEST(SegmentSample, DoveIsCovered) {
    MeshAnimation a = synth::make_sample("dove", {});
    Segmentation s = synth::segment_animation(a);
    expect_valid(a, s);
    EXPECT_GE(s.num_segments, 2);
    std::printf("sample dove: %d segments, %d groups, %.3f s\n", s.num_segments, s.num_groups, s.seconds);
}

}  // namespace
