// Analysis pipeline: metadata, PNG writer, cache, the analyze command, and the
// paper's claim on the real animals (per-group layers beat the whole mesh).
#include <gtest/gtest.h>
#include <zlib.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numeric>
#include <random>

#include "analysis/analysis.h"
#include "analysis/images.h"
#include "analysis/metadata.h"
#include "analysis/png.h"
#include "base/error.h"
#include "base/file_util.h"
#include "base/parallel.h"
#include "graph/motion_graph.h"
#include "sample/samples.h"
#include "test_util.h"

using namespace synth;
using bltest::TempDir;

namespace {

// Two flapping "wings" on a body: a w by h grid whose left and right halves
// swing with different periods over a looping clip of F frames.
MeshAnimation flapping_clip(int w, int h, int frames, uint32_t seed = 1) {
    MeshAnimation a;
    a.num_vertices = w * h;
    a.num_frames = frames;
    a.fps = 24;
    a.source_name = "flap";
    for (int y = 0; y + 1 < h; ++y)
        for (int x = 0; x + 1 < w; ++x) {
            int v = y * w + x;
            a.triangles.push_back({v, v + 1, v + w});
            a.triangles.push_back({v + 1, v + w + 1, v + w});
        }
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> jitter(-0.02f, 0.02f);
    std::vector<float> j(a.num_vertices);
    for (auto& x : j) x = jitter(rng);
    a.positions.resize(size_t(frames) * a.num_vertices * 3);
    for (int f = 0; f < frames; ++f) {
        double t = 2 * M_PI * f / frames;
        for (int v = 0; v < a.num_vertices; ++v) {
            int x = v % w, y = v / w;
            double side = x < w / 2 ? std::sin(2 * t) : std::sin(3 * t + 1);
            float* p = a.frame(f) + size_t(v) * 3;
            p[0] = float(x) + j[v];
            p[1] = float(y);
            p[2] = float(0.15 * std::abs(x - w / 2.0) * side);
        }
    }
    return a;
}

// Rest OBJ + PC2, written here so that the test depends only on the formats.
void write_obj_pc2_by_hand(const fs::path& prefix, const MeshAnimation& a) {
    std::ofstream obj(prefix.string() + ".obj");
    for (int v = 0; v < a.num_vertices; ++v) {
        Vec3f p = a.vertex(0, v);
        obj << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
    }
    for (const auto& t : a.triangles) obj << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
    std::ofstream pc2(prefix.string() + ".pc2", std::ios::binary);
    pc2.write("POINTCACHE2\0", 12);
    int32_t version = 1, points = a.num_vertices, samples = a.num_frames;
    float start = 0, rate = 1;
    pc2.write(reinterpret_cast<const char*>(&version), 4);
    pc2.write(reinterpret_cast<const char*>(&points), 4);
    pc2.write(reinterpret_cast<const char*>(&start), 4);
    pc2.write(reinterpret_cast<const char*>(&rate), 4);
    pc2.write(reinterpret_cast<const char*>(&samples), 4);
    pc2.write(reinterpret_cast<const char*>(a.positions.data()), std::streamsize(a.positions.size() * 4));
}

uint32_t be32(const std::string& s, size_t at) {
    return uint32_t(uint8_t(s[at])) << 24 | uint32_t(uint8_t(s[at + 1])) << 16 | uint32_t(uint8_t(s[at + 2])) << 8 |
           uint32_t(uint8_t(s[at + 3]));
}

float len(const Vec3f& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

// Bytes of an analysis that must not depend on the run (timings zeroed).
std::string stable_bytes(Analysis a) {
    a.seg.seconds = 0;
    return encode_analysis(a, "0123456789abcdef");
}

// The built-in dove walked along a circle instead of its straight line: frame f
// turned about its centroid by the yaw ω·f (R_y, the RootPose convention) and
// set on the circle whose tangent is the turned direction of travel, at the
// dove's own speed. In place (translation and heading out) it is the same walk.
MeshAnimation turning_dove(const MeshAnimation& dove, float omega) {
    MeshAnimation a = dove;
    const int nf = a.num_frames, nv = a.num_vertices;
    auto centroid = [&](int f) {
        double c[3] = {0, 0, 0};
        for (int v = 0; v < nv; ++v)
            for (int k = 0; k < 3; ++k) c[k] += dove.frame(f)[size_t(v) * 3 + k];
        return std::array<double, 3>{c[0] / nv, c[1] / nv, c[2] / nv};
    };
    auto c0 = centroid(0), c1 = centroid(nf - 1);
    const double step = std::hypot(c1[0] - c0[0], c1[2] - c0[2]) / (nf - 1);
    const double radius = step / omega;
    for (int f = 0; f < nf; ++f) {
        auto c = centroid(f);
        const double th = double(omega) * f, cs = std::cos(th), sn = std::sin(th);
        // The dove walks +z; R_y(θ) turns +z to (sin θ, cos θ): the circle's tangent here.
        const double px = c0[0] + radius * (1 - cs), pz = c0[2] + radius * sn;
        for (int v = 0; v < nv; ++v) {
            const float* s = dove.frame(f) + size_t(v) * 3;
            float* d = a.frame(f) + size_t(v) * 3;
            double x = s[0] - c[0], z = s[2] - c[2];
            d[0] = float(px + x * cs + z * sn);
            d[2] = float(pz - x * sn + z * cs);
        }
    }
    return a;
}

// Each frame less its own ground-plane centroid only (what the graphs removed
// before they took the heading out too), as a clip with no root motion left.
MeshAnimation translation_removed(const MeshAnimation& src) {
    MeshAnimation a = src;
    for (int f = 0; f < a.num_frames; ++f) {
        double x = 0, z = 0;
        for (int v = 0; v < a.num_vertices; ++v) x += a.frame(f)[size_t(v) * 3], z += a.frame(f)[size_t(v) * 3 + 2];
        x /= a.num_vertices, z /= a.num_vertices;
        for (int v = 0; v < a.num_vertices; ++v)
            a.frame(f)[size_t(v) * 3] -= float(x), a.frame(f)[size_t(v) * 3 + 2] -= float(z);
    }
    return a;
}

// Costs, scale, transitions and component of two graphs agree within `tol` × the
// largest cost of `a` (the same motion up to float rounding).
void expect_same_graph(const MotionGraph& a, const MotionGraph& b, float tol) {
    ASSERT_EQ(a.num_frames, b.num_frames);
    EXPECT_EQ(a.loops, b.loops);
    EXPECT_NEAR(b.frame_step_cost, a.frame_step_cost, 1e-3f * a.frame_step_cost);
    const float scale = *std::max_element(a.cost.begin(), a.cost.end());
    for (int p = 0; p < a.num_frames; ++p)
        for (int q = 0; q < a.num_frames; ++q) ASSERT_NEAR(b.at(p, q), a.at(p, q), tol * scale) << p << " " << q;
    ASSERT_EQ(b.transitions.size(), a.transitions.size());
    for (size_t k = 0; k < a.transitions.size(); ++k) {
        EXPECT_EQ(b.transitions[k].from, a.transitions[k].from);
        EXPECT_EQ(b.transitions[k].to, a.transitions[k].to);
        EXPECT_NEAR(b.transitions[k].cost, a.transitions[k].cost, 1e-3f * a.frame_step_cost);
        EXPECT_EQ(b.transitions[k].blend_frames, a.transitions[k].blend_frames);
    }
    EXPECT_EQ(b.alive, a.alive);
    EXPECT_EQ(b.out_edges, a.out_edges);
}

void expect_identical_graph(const MotionGraph& a, const MotionGraph& b) {
    EXPECT_EQ(a.loops, b.loops);
    EXPECT_EQ(a.cost, b.cost);
    EXPECT_EQ(a.frame_step_cost, b.frame_step_cost);
    EXPECT_EQ(a.threshold_used, b.threshold_used);
    ASSERT_EQ(a.transitions.size(), b.transitions.size());
    for (size_t k = 0; k < a.transitions.size(); ++k) {
        EXPECT_EQ(a.transitions[k].from, b.transitions[k].from);
        EXPECT_EQ(a.transitions[k].to, b.transitions[k].to);
        EXPECT_EQ(a.transitions[k].cost, b.transitions[k].cost);
        EXPECT_EQ(a.transitions[k].blend_frames, b.transitions[k].blend_frames);
    }
    EXPECT_EQ(a.out_edges, b.out_edges);
}

}  // namespace

// ---- PNG ------------------------------------------------------------------------

TEST(Png, ChecksumsMatchTheirStandards) {
    const char* digits = "123456789";
    EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(digits), 9), 0xCBF43926u);
    const char* wiki = "Wikipedia";
    EXPECT_EQ(adler32(reinterpret_cast<const uint8_t*>(wiki), 9), 0x11E60398u);
}

TEST(Png, ChunksCarryValidCrcsAndDecodeToTheImage) {
    RgbImage img(300, 160);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            uint8_t* p = img.at(x, y);
            p[0] = uint8_t(x), p[1] = uint8_t(y), p[2] = uint8_t(x ^ y);
        }
    std::string png = encode_png(img);
    ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    // Walk the chunks, checking every CRC: IHDR first, IEND last, image data between.
    size_t at = 8;
    std::vector<std::string> types;
    std::string idat;
    while (at + 12 <= png.size()) {
        uint32_t n = be32(png, at);
        ASSERT_LE(at + 12 + n, png.size());
        std::string type = png.substr(at + 4, 4);
        types.push_back(type);
        uint32_t crc = be32(png, at + 8 + n);
        EXPECT_EQ(crc, crc32(reinterpret_cast<const uint8_t*>(png.data() + at + 4), n + 4)) << type;
        if (type == "IHDR") {
            EXPECT_EQ(be32(png, at + 8), 300u);
            EXPECT_EQ(be32(png, at + 12), 160u);
            EXPECT_EQ(uint8_t(png[at + 16]), 8) << "8-bit";
            EXPECT_EQ(uint8_t(png[at + 17]), 2) << "RGB";
        }
        if (type == "IDAT") idat += png.substr(at + 8, n);
        at += 12 + n;
    }
    EXPECT_EQ(at, png.size());
    ASSERT_GE(types.size(), 3u);
    EXPECT_EQ(types.front(), "IHDR");
    EXPECT_EQ(types.back(), "IEND");
    // zlib inflates the image data to one filter byte plus 900 bytes per row.
    std::string raw(size_t(160) * (1 + 300 * 3), '\0');
    uLongf n = uLongf(raw.size());
    ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &n, reinterpret_cast<const Bytef*>(idat.data()),
                         uLong(idat.size())),
              Z_OK);
    EXPECT_EQ(n, raw.size());
    EXPECT_EQ(decode_png(png).rgb, img.rgb);
}

namespace {
// A PNG of our own making from raw rows (filter byte 0 each): IHDR, IDAT, IEND.
std::string handmade_png(uint32_t w, uint32_t h, int depth, int color, const std::string& rows) {
    auto be = [](std::string& o, uint32_t v) {
        for (int s = 24; s >= 0; s -= 8) o.push_back(char((v >> s) & 0xFF));
    };
    auto chunk = [&](std::string& o, const char* type, const std::string& data) {
        be(o, uint32_t(data.size()));
        std::string body = std::string(type, 4) + data;
        o += body;
        be(o, crc32(reinterpret_cast<const uint8_t*>(body.data()), body.size()));
    };
    std::string ihdr;
    be(ihdr, w);
    be(ihdr, h);
    ihdr += char(depth);
    ihdr += char(color);
    ihdr += std::string(3, '\0');
    uLongf zn = compressBound(uLong(rows.size()));
    std::string z(zn, '\0');
    EXPECT_EQ(compress(reinterpret_cast<Bytef*>(z.data()), &zn, reinterpret_cast<const Bytef*>(rows.data()),
                       uLong(rows.size())),
              Z_OK);
    z.resize(zn);
    std::string out("\x89PNG\r\n\x1a\n", 8);
    chunk(out, "IHDR", ihdr);
    chunk(out, "IDAT", z);
    chunk(out, "IEND", "");
    return out;
}
}  // namespace

TEST(Png, DecodesGreyAlphaAnd16BitAndRejectsCorruption) {
    // 2x1 grey + alpha: grey spreads to RGB, alpha is dropped (not composited).
    std::string ga = handmade_png(2, 1, 8, 4, std::string("\0\x40\x00\xC0\xFF", 5));
    RgbImage a = decode_png(ga, "ga.png");
    ASSERT_EQ(a.width, 2);
    EXPECT_EQ(a.rgb, (std::vector<uint8_t>{0x40, 0x40, 0x40, 0xC0, 0xC0, 0xC0}));
    // 1x1 16-bit RGB: reduced to 8 bits.
    std::string rgb16 = handmade_png(1, 1, 16, 2, std::string("\0\xFF\xFF\x00\x00\x80\x80", 7));
    RgbImage b = decode_png(rgb16, "rgb16.png");
    ASSERT_EQ(b.rgb.size(), 3u);
    EXPECT_EQ(b.rgb[0], 255);
    EXPECT_EQ(b.rgb[1], 0);
    EXPECT_GT(b.rgb[2], 100);  // mid grey (libpng applies the file's transfer)
    EXPECT_LT(b.rgb[2], 200);
    // A flipped bit in the image data, a cut file, not a PNG at all: Exit::data.
    std::string bad = ga;
    bad[bad.size() - 20] ^= 0x10;
    for (const std::string& s : {bad, ga.substr(0, 30), std::string("GIF89a")}) {
        try {
            decode_png(s, "x.png");
            ADD_FAILURE() << "accepted a broken PNG";
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), Exit::data);
            EXPECT_NE(e.describe().find("x.png"), std::string::npos) << e.describe();
        }
    }
}

// ---- metadata ---------------------------------------------------------------------

TEST(Metadata, KeysInterpolateStrengthLinearlyDirectionBySlerp) {
    std::vector<MetadataKey> keys = {{10, {0, 0, 1.0f}}, {2, {0.5f, 0, 0}}};
    auto m = interpolate_metadata_keys(keys, 15);
    ASSERT_EQ(m.size(), 15u);
    for (int f = 0; f <= 2; ++f) EXPECT_NEAR(m[f][0], 0.5f, 1e-6f) << "held before the first key";
    for (int f = 10; f < 15; ++f) EXPECT_NEAR(m[f][2], 1.0f, 1e-6f) << "held after the last key";
    for (int f = 2; f <= 10; ++f) {
        float s = (f - 2) / 8.0f;
        EXPECT_NEAR(len(m[f]), 0.5f + 0.5f * s, 1e-5f) << f;
        // The angle from +x grows linearly to 90 degrees in the ground plane.
        EXPECT_NEAR(std::atan2(m[f][2], m[f][0]), s * M_PI / 2, 1e-4) << f;
        EXPECT_NEAR(m[f][1], 0.0f, 1e-6f);
    }
    EXPECT_THROW(interpolate_metadata_keys({{3, {2, 0, 0}}}, 10), Error);
    EXPECT_THROW(interpolate_metadata_keys({{3, {0, 0, 0}}, {3, {0, 0, 0}}}, 10), Error);
    EXPECT_THROW(interpolate_metadata_keys({{10, {0, 0, 0}}}, 10), Error);
    EXPECT_TRUE(interpolate_metadata_keys({}, 10).empty());
}

TEST(Metadata, SphericalFormRoundTrips) {
    for (Vec3f a : {Vec3f{0.3f, 0.1f, -0.4f}, Vec3f{0, 1, 0}, Vec3f{-0.2f, -0.5f, 0.1f}}) {
        SphericalArrow c = to_spherical(a);
        EXPECT_NEAR(c.tau, len(a), 1e-6f);
        EXPECT_GE(c.theta, 0.0f);
        EXPECT_LE(c.theta, float(M_PI));
        Vec3f b = from_spherical(c);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 1e-5f);
    }
    SphericalArrow east = to_spherical({0.5f, 0, 0});
    EXPECT_NEAR(east.phi, 0.0f, 1e-6f);
    EXPECT_NEAR(east.theta, float(M_PI / 2), 1e-6f);
}

TEST(Metadata, RootVelocityOfADynamicObject) {
    MeshAnimation a = flapping_clip(6, 3, 20);
    // Walk along +z, speeding up: the centroid's speed grows with the frame.
    for (int f = 0; f < a.num_frames; ++f)
        for (int v = 0; v < a.num_vertices; ++v) a.frame(f)[v * 3 + 2] += 0.01f * f * f;
    auto m = estimate_root_metadata(a, false);
    ASSERT_EQ(m.size(), 20u);
    float longest = 0;
    for (int f = 0; f < 20; ++f) {
        EXPECT_LE(len(m[f]), 1.0f + 1e-6f);
        EXPECT_EQ(m[f][1], 0.0f);
        longest = std::max(longest, len(m[f]));
    }
    EXPECT_NEAR(longest, 1.0f, 1e-6f);
    EXPECT_GT(m[15][2], m[5][2]) << "faster later";
    EXPECT_GT(m[10][2], 0.0f) << "heading +z";
    // A mesh whose centroid never moves has no root motion to report.
    MeshAnimation still = flapping_clip(6, 3, 20);
    for (int f = 1; f < 20; ++f) std::copy_n(still.frame(0), still.num_vertices * 3, still.frame(f));
    EXPECT_TRUE(estimate_root_metadata(still, true).empty());
}

TEST(Metadata, AnalysisPicksItsSource) {
    MeshAnimation a = flapping_clip(8, 4, 24);
    AnalysisOptions o;
    o.segment.groups = 2;
    Analysis none = analyze(a, o);
    EXPECT_EQ(none.metadata_origin, MetadataOrigin::none);
    EXPECT_TRUE(none.metadata.empty());
    o.metadata_keys = {{0, {0.2f, 0, 0}}, {23, {0, 0, 0.8f}}};
    Analysis keyed = analyze(a, o);
    EXPECT_EQ(keyed.metadata_origin, MetadataOrigin::keys);
    ASSERT_EQ(keyed.metadata.size(), 24u);
    a.metadata.assign(24, Vec3f{0, 0, 0.5f});
    o.metadata_keys.clear();
    Analysis sidecar = analyze(a, o);
    EXPECT_EQ(sidecar.metadata_origin, MetadataOrigin::source);
    EXPECT_EQ(sidecar.metadata, a.metadata);
    // A dynamic object without annotations: its root's velocity.
    MeshAnimation walker = flapping_clip(8, 4, 24);
    for (int f = 0; f < 24; ++f)
        for (int v = 0; v < walker.num_vertices; ++v) walker.frame(f)[v * 3] -= 0.1f * f;
    o.kind = ObjectKind::dynamic;
    Analysis walked = analyze(walker, o);
    EXPECT_EQ(walked.metadata_origin, MetadataOrigin::estimated);
    ASSERT_EQ(walked.metadata.size(), 24u);
    float longest = 0;
    for (const auto& m : walked.metadata) {
        EXPECT_LT(m[0], 0.0f) << "heading -x";
        longest = std::max(longest, len(m));
    }
    EXPECT_NEAR(longest, 1.0f, 1e-5f);
    o.kind = ObjectKind::stationary;
    EXPECT_EQ(analyze(walker, o).metadata_origin, MetadataOrigin::none);
}

// ---- the pipeline and its cache ---------------------------------------------------

TEST(Analysis, CacheHitMissStaleAndCorrupt) {
    TempDir tmp;
    MeshAnimation a = flapping_clip(10, 6, 30);
    AnalysisOptions o;
    o.segment.groups = 2;
    fs::path cache = tmp / "x.cache";
    Analysis first = analyze(a, o, cache);
    EXPECT_EQ(first.cache, CacheStatus::miss);
    ASSERT_TRUE(fs::exists(cache));
    Analysis second = analyze(a, o, cache);
    EXPECT_EQ(second.cache, CacheStatus::hit);
    EXPECT_EQ(stable_bytes(first), stable_bytes(second));
    EXPECT_EQ(second.seconds.segmentation, 0.0);

    // Another parameter: stale, rebuilt, and the file now holds the new key.
    o.graph.threshold = 3.0f;
    EXPECT_EQ(analyze(a, o, cache).cache, CacheStatus::rebuilt);
    EXPECT_EQ(analyze(a, o, cache).cache, CacheStatus::hit);
    // Another source content: stale.
    MeshAnimation b = a;
    b.frame(3)[0] += 0.25f;
    EXPECT_EQ(analyze(b, o, cache).cache, CacheStatus::rebuilt);

    // One flipped byte in the payload, a truncated file, junk: all rebuilt.
    std::string bytes = read_file_text(cache);
    for (std::string bad : {bytes.substr(0, bytes.size() / 2), std::string("not a cache"), bytes}) {
        if (bad == bytes) bad[bad.size() - 7] ^= 0x5A;
        write_file_atomic(cache, bad);
        Analysis r = analyze(b, o, cache);
        EXPECT_EQ(r.cache, CacheStatus::rebuilt);
        EXPECT_EQ(analyze(b, o, cache).cache, CacheStatus::hit) << "the rebuilt cache is valid again";
    }
    EXPECT_EQ(analyze(b, o).cache, CacheStatus::off);
}

TEST(Analysis, DeterministicAtAnyThreadCount) {
    MeshAnimation a = flapping_clip(30, 20, 40);
    AnalysisOptions o;
    set_thread_count(1);
    std::string one = stable_bytes(analyze(a, o));
    set_thread_count(2);
    std::string two = stable_bytes(analyze(a, o));
    std::string again = stable_bytes(analyze(a, o));
    set_thread_count(0);
    EXPECT_EQ(one, two);
    EXPECT_EQ(two, again);
}

TEST(Analysis, TravellingCharactersLoseTheirRootPath) {
    MeshAnimation a = flapping_clip(12, 6, 36);
    EXPECT_FALSE(travels(a));
    AnalysisOptions o;
    o.segment.groups = 2;
    EXPECT_FALSE(analyze(a, o).root_motion_removed);
    for (int f = 0; f < a.num_frames; ++f)
        for (int v = 0; v < a.num_vertices; ++v) a.frame(f)[v * 3 + 2] += 0.3f * f;
    EXPECT_TRUE(travels(a));
    Analysis r = analyze(a, o);
    EXPECT_TRUE(r.root_motion_removed);
    EXPECT_TRUE(r.loops) << "the flapping cycle loops once the path is out";
    EXPECT_FALSE(r.whole.empty());
    o.kind = ObjectKind::stationary;
    EXPECT_FALSE(analyze(a, o).root_motion_removed);
}

TEST(Analysis, LayersCoverTheGroups) {
    MeshAnimation a = flapping_clip(12, 6, 36);
    AnalysisOptions o;
    Analysis r = analyze(a, o);
    ASSERT_GE(r.num_groups(), 1);
    ASSERT_EQ(r.layers.size(), size_t(r.num_groups()));
    auto sizes = r.group_sizes();
    EXPECT_EQ(std::accumulate(sizes.begin(), sizes.end(), 0), a.num_vertices);
    EXPECT_TRUE(r.loops);
    for (const auto& g : r.layers) {
        EXPECT_EQ(g.num_frames, 36);
        for (int p = 0; p < 36; ++p)
            if (g.alive[p]) {
                EXPECT_FALSE(g.out_edges[p].empty());
            }
    }
    EXPECT_EQ(r.whole.num_frames, 36);
}

TEST(Analysis, PicturesShowGroupsAndCosts) {
    MeshAnimation a = flapping_clip(12, 6, 36);
    std::vector<int32_t> group(a.num_vertices);
    for (int v = 0; v < a.num_vertices; ++v) group[v] = (v % 12) < 6;
    RgbImage seg = render_segmentation(a, group, 0, 256);
    EXPECT_EQ(std::max(seg.width, seg.height), 256);
    // Both group colours appear (flat shading scales them, so compare hues by channel order).
    auto c0 = group_color(0), c1 = group_color(1);
    EXPECT_NE(c0, c1);
    int covered = 0;
    for (int y = 0; y < seg.height; ++y)
        for (int x = 0; x < seg.width; ++x)
            if (seg.at(x, y)[0] != 40 || seg.at(x, y)[1] != 40 || seg.at(x, y)[2] != 40) ++covered;
    EXPECT_GT(covered, seg.width * seg.height / 4);
    MotionGraph g = build_motion_graph(a, {});
    RgbImage cost = render_cost_matrix(g);
    EXPECT_EQ(cost.width, cost.height);
    EXPECT_GE(cost.width, 256);
    int s = cost.width / 36;
    for (const auto& t : g.transitions) {
        const uint8_t* px = cost.at(t.to * s, t.from * s);
        EXPECT_EQ(px[0], 255);
        EXPECT_LT(px[1], 64);
    }
}

TEST(AnalysisPictures, LongClipCostMatrixShowsBlocksOfFrames) {
    // A 10,000-frame clip drew 10,000² pixels per layer (300 MB, minutes of PNG encoding).
    MotionGraph g;
    g.num_frames = MAX_COST_PICTURE_SIDE + 52;  // blocks of 2 x 2 frames
    const int nf = g.num_frames;
    g.cost.assign(size_t(nf) * nf, 1.0f);
    g.cost[size_t(1001) * nf + 301] = 0.0f;  // a valley, inside block (500, 150)
    g.transitions.push_back({1001, 301});
    RgbImage img = render_cost_matrix(g);
    EXPECT_EQ(img.width, (nf + 1) / 2);
    EXPECT_EQ(img.height, img.width);
    EXPECT_EQ(img.at(150, 500)[0], 255);  // red: the block holds a transition
    EXPECT_LT(img.at(150, 500)[1], 64);
    EXPECT_EQ(img.at(151, 500)[0], 255);  // white elsewhere (the largest cost)
    EXPECT_EQ(img.at(151, 500)[1], 255);
}

TEST(AnalysisMemory, GraphMemoryIsEstimatedAndCappedBeforeAnyWork) {
    // Memory of analysis grows as frames² per group: S groups of a 10,000-frame clip
    // hold S + 6 matrices of 10⁸ cells (measured: 3.64 GB peak for 20 vertices, S = 2).
    EXPECT_EQ(graph_memory_bytes(10000, 20, 2), uint64_t(100000000) * (16 + 5 * 4));
    EXPECT_GT(graph_memory_bytes(10000, 20, 8), graph_memory_bytes(10000, 20, 2));
    EXPECT_LT(graph_memory_bytes(10000, 100000, 2), graph_memory_bytes(10000, 20, 2) + uint64_t(500000000));
    MeshAnimation anim = make_sample("flag");
    anim.source_name = "long_flag";
    check_graph_memory(anim, 4, uint64_t(1) << 30);  // a few hundred frames: well under
    anim.num_frames = 9000;                          // the count alone decides (no frame is read)
    try {
        check_graph_memory(anim, 4, uint64_t(1) << 30);
        ADD_FAILURE() << "9000 frames in 4 groups fit in 1 GiB?";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), Exit::data);
        EXPECT_NE(e.describe().find("long_flag: motion graphs of 9000 frames in 4 groups need about 3.6 GB"),
                  std::string::npos)
            << e.describe();
        EXPECT_NE(e.describe().find("more than the 1.1 GB"), std::string::npos) << e.describe();
    }
}

// ---- the command ------------------------------------------------------------------

TEST(AnalyzeCommand, JsonCachePicturesAndCorruption) {
    TempDir tmp;
    write_obj_pc2_by_hand(tmp / "flap", flapping_clip(10, 6, 30));
    std::string src = (tmp / "flap.obj").string(), dir = (tmp / "an").string();
    auto r = bltest::run_synth("analyze " + src + " --json --groups 2 -o " + dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["groups"], 2);
    EXPECT_EQ(j["group_sizes"].size(), 2u);
    EXPECT_EQ(j["group_sizes"][0].get<int>() + j["group_sizes"][1].get<int>(), 60);
    EXPECT_GE(j["segments"].get<int>(), 2);
    ASSERT_EQ(j["layers"].size(), 2u);
    for (const auto& l : j["layers"])
        for (const char* k : {"nodes", "edges", "transitions", "mean_cost_ratio"}) EXPECT_TRUE(l.contains(k)) << k;
    EXPECT_TRUE(j["whole"].contains("transitions"));
    EXPECT_TRUE(j["seconds"].contains("segmentation"));
    EXPECT_TRUE(j["seconds"].contains("graphs"));
    EXPECT_EQ(j["cache"], "miss");
    for (const char* f : {"segmentation.png", "cost_group0.png", "cost_group1.png", "cost_whole.png"}) {
        std::string png = read_file_text(fs::path(dir) / f);
        EXPECT_EQ(png.substr(1, 3), "PNG") << f;
    }
    auto again = bltest::run_synth("analyze " + src + " --json --groups 2 -o " + dir);
    ASSERT_EQ(again.exit_code, 0) << again.err;
    auto j2 = nlohmann::json::parse(again.out);
    EXPECT_EQ(j2["cache"], "hit");
    EXPECT_EQ(j2["layers"], j["layers"]);
    EXPECT_EQ(j2["whole"], j["whole"]);
    // A hit keeps the pictures drawn from the same analysis, redraws a missing one.
    fs::remove(fs::path(dir) / "cost_whole.png");
    auto third = bltest::run_synth("analyze " + src + " --json --groups 2 -o " + dir);
    ASSERT_EQ(third.exit_code, 0) << third.err;
    EXPECT_EQ(nlohmann::json::parse(third.out)["cache"], "hit");
    EXPECT_EQ(read_file_text(fs::path(dir) / "cost_whole.png").substr(1, 3), "PNG");

    // Corrupt the cache: a warning, a rebuild, the same answer.
    fs::path cache = fs::path(dir) / "analysis.cache";
    std::string bytes = read_file_text(cache);
    bytes[bytes.size() / 2] ^= 0x01;
    write_file_atomic(cache, bytes);
    auto fixed = bltest::run_synth("analyze " + src + " --json --groups 2 -o " + dir);
    ASSERT_EQ(fixed.exit_code, 0) << fixed.err;
    EXPECT_NE(fixed.err.find("warning"), std::string::npos) << fixed.err;
    EXPECT_NE(fixed.err.find("corrupt"), std::string::npos) << fixed.err;
    auto j3 = nlohmann::json::parse(fixed.out);
    EXPECT_EQ(j3["cache"], "rebuilt");
    EXPECT_EQ(j3["layers"], j["layers"]);

    auto off = bltest::run_synth("analyze " + src + " --json --no-cache --groups 2 -o " + dir);
    EXPECT_EQ(nlohmann::json::parse(off.out)["cache"], "off");
    EXPECT_EQ(bltest::run_synth("analyze " + (tmp / "missing.obj").string()).exit_code, 66);
    EXPECT_EQ(bltest::run_synth("analyze " + src + " --window -3").exit_code, 64);
}

// ---- the paper's claim on the real animals -----------------------------------------

TEST(RealAnimals, LayersFindMoreAndCheaperTransitionsThanTheWholeMesh) {
    BL_REQUIRE_SHARED_DATA();
    for (const char* name : {"crab", "eagle", "fish1", "owl"}) {
        fs::path src = bltest::shared_data() / "pc2" / (std::string(name) + ".obj");
        MeshAnimation anim = load_source(src.string());
        AnalysisOptions o;
        Analysis r = analyze(anim, o);
        // Each transition's cost in units of its own graph's frame step.
        std::vector<double> layer_ratios;
        std::string per_layer;
        for (const auto& g : r.layers) {
            for (const auto& t : g.transitions) layer_ratios.push_back(t.cost / g.frame_step_cost);
            per_layer += str_cat(" ", g.stats.transitions, "@", g.stats.mean_cost_ratio);
            for (int p = 0; p < g.num_frames; ++p)
                if (g.alive[p]) {
                    EXPECT_FALSE(g.out_edges[p].empty()) << name;
                }
        }
        std::sort(layer_ratios.begin(), layer_ratios.end());
        const size_t m = r.whole.transitions.size();
        auto mean = [](const std::vector<double>& v, size_t n) {
            double s = 0;
            for (size_t i = 0; i < n; ++i) s += v[i];
            return n ? s / n : 0.0;
        };
        double layer_mean = mean(layer_ratios, layer_ratios.size());
        double layer_best_m = mean(layer_ratios, std::min(m, layer_ratios.size()));
        std::printf(
            "[ figures  ] %-6s S=%d (segments %d): layers%s -> %zu transitions, mean cost/step %.3f "
            "(best %zu: %.3f); whole mesh %zu transitions, mean cost/step %.3f\n",
            name, r.num_groups(), r.seg.num_segments, per_layer.c_str(), layer_ratios.size(), layer_mean, m,
            layer_best_m, m, r.whole.stats.mean_cost_ratio);
        // At least as many transitions under the same threshold...
        EXPECT_GE(layer_ratios.size(), m) << name;
        // ...and, counted alike (the whole mesh's number of cheapest ones), cheaper.
        if (m > 0) {
            EXPECT_LE(layer_best_m, r.whole.stats.mean_cost_ratio * (1 + 1e-6)) << name;
        }
    }
}

TEST(Analysis, TurningWalkGetsTheStraightWalksGraphs) {
    const MeshAnimation dove = make_sample("dove", SampleOptions{});
    const MeshAnimation turn = turning_dove(dove, 0.06f);  // 1.1 rad over the 20 frames
    // Taking out the path alone leaves the turn in: frames compare by their yaw
    // difference too, so the two walks' graphs differ.
    const MotionGraph s_old = build_motion_graph(translation_removed(dove), {});
    const MotionGraph t_old = build_motion_graph(translation_removed(turn), {});
    EXPECT_GT(std::abs(t_old.frame_step_cost - s_old.frame_step_cost), 0.1f * s_old.frame_step_cost);
    // In place (path and heading out, as synthesis plays them) they are the same
    // motion up to one global yaw: the graphs agree.
    GraphOptions g;
    g.remove_root_motion = true;
    const MotionGraph s = build_motion_graph(dove, {}, g), t = build_motion_graph(turn, {}, g);
    ASSERT_GT(s.frame_step_cost, 0.0f);
    expect_same_graph(s, t, 1e-4f);
    const float scale = *std::max_element(t.cost.begin(), t.cost.end());
    for (int p : {0, 7, 13})
        for (int q : {2, 11, 19})
            EXPECT_NEAR(t.at(p, q), brute_force_cost(turn, {}, g, t.loops, p, q), 1e-3f * scale) << p << " " << q;
    // The analysis of a dynamic object compares in the same space.
    AnalysisOptions o;
    o.kind = ObjectKind::dynamic;
    o.segment.groups = 2;
    Analysis as = analyze(dove, o), at = analyze(turn, o);
    EXPECT_TRUE(at.root_motion_removed);
    EXPECT_EQ(as.loops, at.loops);
    expect_same_graph(as.whole, at.whole, 1e-4f);
    expect_same_graph(s, at.whole, 1e-4f);
}

TEST(Analysis, StationaryGraphsUseThePositionsAsGiven) {
    // A flapping clip whose centroid sways and whose frames turn a little: root
    // motion removal would change its graphs, but a stationary object keeps
    // every graph on its own positions, bit for bit.
    MeshAnimation a = flapping_clip(12, 6, 36);
    for (int f = 0; f < a.num_frames; ++f) {
        const float th = 0.05f * std::sin(2 * float(M_PI) * f / a.num_frames), c = std::cos(th), sn = std::sin(th);
        for (int v = 0; v < a.num_vertices; ++v) {
            float* p = a.frame(f) + size_t(v) * 3;
            const float x = p[0], z = p[2];
            p[0] = c * x + sn * z + 0.05f * std::cos(0.3f * f);
            p[2] = -sn * x + c * z;
        }
    }
    for (ObjectKind kind : {ObjectKind::stationary, ObjectKind::unknown}) {
        AnalysisOptions o;
        o.kind = kind;
        o.segment.groups = 2;
        Analysis r = analyze(a, o);
        ASSERT_FALSE(r.root_motion_removed);
        GraphOptions g = o.graph;
        g.loop = r.loops ? LoopMode::loop : LoopMode::clamp;
        EXPECT_EQ(r.loops, detect_loop(a));
        MotionGraph whole;
        std::vector<MotionGraph> layers = build_layers(a, r.seg.group_of_vertex, r.seg.num_groups, g, &whole);
        ASSERT_EQ(layers.size(), r.layers.size());
        for (size_t k = 0; k < layers.size(); ++k) expect_identical_graph(layers[k], r.layers[k]);
        expect_identical_graph(whole, r.whole);
        g.remove_root_motion = true;
        MotionGraph in_place;
        build_layers(a, r.seg.group_of_vertex, r.seg.num_groups, g, &in_place);
        EXPECT_NE(in_place.cost, r.whole.cost) << "root motion removal would have changed the graph";
    }
}

namespace {

TEST(AnalyzeCommand, GroundTruthSidecarAriAndGroupChoice) {
    // `sample composite` writes PREFIX.truth.csv; analyze of the written files
    // finds it and reports the ARI beside both S choices and their evidence.
    TempDir tmp;
    std::string prefix = (tmp / "comp").string();
    auto w = bltest::run_synth("sample composite --parts 3 --seed 2 --json -o " + prefix);
    ASSERT_EQ(w.exit_code, 0) << w.err;
    ASSERT_TRUE(std::filesystem::exists(prefix + ".truth.csv"));
    auto r = bltest::run_synth("analyze " + prefix + ".obj --json --no-images -o " + (tmp / "an").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    ASSERT_TRUE(j["truth"].is_object()) << r.out;
    EXPECT_EQ(j["truth"]["parts"], 3);
    EXPECT_GE(j["truth"]["adjusted_rand_index"].get<double>(), 0.9);
    EXPECT_EQ(j["groups"], 3);
    const auto& c = j["group_choice"];
    EXPECT_EQ(c["rule"], "transitions");
    EXPECT_EQ(c["transitions_groups"], 3);
    EXPECT_TRUE(c["alpha_groups"].is_number());
    EXPECT_GE(c["evidence"].size(), 3u);

    // The paper's rule on request; an impossible count is an error, not fewer groups.
    auto a = bltest::run_synth("analyze " + prefix + ".obj --json --no-images --no-cache --rule alpha -o " +
                               (tmp / "al").string());
    ASSERT_EQ(a.exit_code, 0) << a.err;
    auto ja = nlohmann::json::parse(a.out);
    EXPECT_EQ(ja["group_choice"]["rule"], "alpha");
    EXPECT_EQ(ja["groups"], ja["group_choice"]["alpha_groups"]);
    auto bad = bltest::run_synth("analyze " + prefix + ".obj --json --no-images --no-cache --groups 40 -o " +
                                 (tmp / "bad").string());
    EXPECT_EQ(bad.exit_code, 65);
    EXPECT_NE(bad.err.find("cannot make 40 groups"), std::string::npos) << bad.err;

    // A malformed sidecar is a clear error with file and line.
    std::ofstream(prefix + ".truth.csv") << "vertex,part\n0,1\nx,2\n";
    auto broken =
        bltest::run_synth("analyze " + prefix + ".obj --json --no-images --no-cache -o " + (tmp / "br").string());
    EXPECT_EQ(broken.exit_code, 65);
    EXPECT_NE(broken.err.find("comp.truth.csv:3"), std::string::npos) << broken.err;
}

}  // namespace
