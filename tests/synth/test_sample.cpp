// Built-in samples: sizes, physical plausibility, determinism, CLI round trip.
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iterator>

#include "base/error.h"
#include "io/mesh_anim.h"
#include "sample/samples.h"
#include "scene/scene_parser.h"
#include "test_util.h"

namespace {

using synth::MeshAnimation;
using synth::SampleDetails;
using synth::SampleOptions;

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
    double ma = 0, mb = 0;
    for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
    ma /= a.size();
    mb /= b.size();
    double sab = 0, saa = 0, sbb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return sab / std::sqrt(saa * sbb);
}

double dist(const float* p, const float* q) {
    double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
}

double arrow_len(const synth::Vec3f& a) {
    return std::sqrt(double(a[0]) * a[0] + double(a[1]) * a[1] + double(a[2]) * a[2]);
}

const MeshAnimation::Part& part(const MeshAnimation& a, const std::string& name) {
    for (const auto& p : a.parts)
        if (p.name == name) return p;
    throw std::runtime_error("no part " + name);
}

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

// Common invariants: finite, sizes agree, metadata one arrow per frame with max length 1.
void expect_well_formed(const MeshAnimation& a) {
    EXPECT_NO_THROW(a.validate());
    for (float x : a.positions) ASSERT_TRUE(std::isfinite(x));
    ASSERT_EQ(a.metadata.size(), size_t(a.num_frames));
    double top = 0;
    for (const auto& m : a.metadata) {
        EXPECT_LE(arrow_len(m), 1.0 + 1e-6);
        EXPECT_FLOAT_EQ(m[1], 0.0f);  // horizontal arrows
        top = std::max(top, arrow_len(m));
    }
    EXPECT_NEAR(top, 1.0, 1e-5);  // normalised by the run's maximum
    EXPECT_FLOAT_EQ(a.fps, 24.0f);
}

}  // namespace

TEST(Sample, UnknownNameIsUsageErrorListingValidNames) {
    try {
        synth::make_sample("flagg");
        FAIL() << "no error";
    } catch (const synth::Error& e) {
        EXPECT_EQ(e.code(), synth::Exit::usage);
        std::string msg = e.what();
        for (const auto& n : synth::sample_names()) EXPECT_NE(msg.find(n), std::string::npos) << msg;
    }
    EXPECT_THROW(synth::sample_default_size("x"), synth::Error);
}

TEST(Sample, PaperSizes) {
    // Vertex counts of the paper's Table 1 (bamboo at 2 frames: counts do not depend on length).
    EXPECT_EQ(synth::sample_default_size("flag"), std::make_pair(115, 300));
    EXPECT_EQ(synth::sample_default_size("dove"), std::make_pair(215, 20));
    EXPECT_EQ(synth::sample_default_size("bamboo2"), std::make_pair(24732, 400));
    MeshAnimation dove = synth::make_sample("dove");
    EXPECT_EQ(dove.num_vertices, 215);
    EXPECT_EQ(dove.num_frames, 20);
    for (int n : {8188, 24732}) {
        SampleOptions o;
        o.vertices = n;
        o.frames = 2;
        MeshAnimation b = synth::make_sample("bamboo", o);
        EXPECT_LE(std::abs(b.num_vertices - n), n / 100) << n;
        EXPECT_GE(b.parts.size(), 3u);
    }
}

TEST(Sample, SizesOutOfRangeRejectedAsUsage) {
    SampleOptions big;
    big.vertices = 5000;  // beyond what the flag's solver keeps stable
    EXPECT_THROW(synth::make_sample("flag", big), synth::Error);
    for (std::string name : {"flag", "bamboo", "dove"}) {
        SampleOptions o;
        o.vertices = 10;
        o.frames = 2;
        try {
            synth::make_sample(name, o);
            ADD_FAILURE() << name;
        } catch (const synth::Error& e) {
            EXPECT_EQ(e.code(), synth::Exit::usage) << name;
        }
    }
}

TEST(Sample, FlagEdgesKeepLengthAndDeflectionFollowsWind) {
    for (uint64_t seed : {1, 2}) {
        SampleOptions o;
        o.seed = seed;
        SampleDetails d = synth::make_sample_details("flag", o);
        const MeshAnimation& a = d.anim;
        expect_well_formed(a);
        EXPECT_EQ(a.num_vertices, 115);
        EXPECT_EQ(a.num_frames, 300);
        const auto& cloth = part(a, "cloth");
        const auto& pole = part(a, "pole");
        // Every cloth edge within +-15 % of its rest length, in every frame.
        double worst = 0;
        for (const auto& t : a.triangles) {
            if (t[0] >= cloth.vertex_end) continue;
            for (int e = 0; e < 3; ++e) {
                int i = t[e], j = t[(e + 1) % 3];
                double rest = dist(&d.unloaded[size_t(i) * 3], &d.unloaded[size_t(j) * 3]);
                for (int f = 0; f < a.num_frames; ++f) {
                    double l = dist(a.frame(f) + size_t(i) * 3, a.frame(f) + size_t(j) * 3);
                    worst = std::max(worst, std::abs(l / rest - 1));
                }
            }
        }
        EXPECT_LT(worst, 0.15) << "seed " << seed;
        // The pole is static.
        for (int v = pole.vertex_begin; v < pole.vertex_end; ++v)
            for (int f = 1; f < a.num_frames; ++f) ASSERT_EQ(dist(a.frame(f) + v * 3, a.frame(0) + v * 3), 0.0);
        // Deflection: the wind holds the cloth up against gravity (mean height of the
        // cloth) and stretches it out downwind (mean extent from the pole along the arrow).
        std::vector<double> strength, lift, extent;
        for (int f = 0; f < a.num_frames; ++f) {
            const auto& m = a.metadata[f];
            double s = arrow_len(m);
            double h = 0, x = 0;
            for (int v = cloth.vertex_begin; v < cloth.vertex_end; ++v) {
                const float* p = a.frame(f) + size_t(v) * 3;
                h += p[1];
                x += (p[0] * m[0] + p[2] * m[2]) / s;
            }
            strength.push_back(s);
            lift.push_back(h);
            extent.push_back(x);
        }
        EXPECT_GT(pearson(lift, strength), 0.5) << "seed " << seed;
        EXPECT_GT(pearson(extent, strength), 0.2) << "seed " << seed;
        EXPECT_GT(d.arrow_scale_mps, 2.0f);
        EXPECT_LT(d.arrow_scale_mps, 15.0f);
    }
}

TEST(Sample, FlagVerticesScaleTheClothGrid) {
    SampleOptions o;
    o.vertices = 400;
    o.frames = 48;
    SampleDetails d = synth::make_sample_details("flag", o);
    const MeshAnimation& a = d.anim;
    EXPECT_LE(std::abs(a.num_vertices - 400), 8);
    EXPECT_EQ(a.num_frames, 48);
    EXPECT_GT(part(a, "cloth").vertex_end, 300);
    EXPECT_TRUE(a.has_uvs());
    // The finer cloth keeps its edge lengths too.
    for (const auto& t : a.triangles) {
        if (t[0] >= part(a, "cloth").vertex_end) continue;
        for (int e = 0; e < 3; ++e) {
            int i = t[e], j = t[(e + 1) % 3];
            double rest = dist(&d.unloaded[size_t(i) * 3], &d.unloaded[size_t(j) * 3]);
            for (int f = 0; f < a.num_frames; ++f)
                ASSERT_NEAR(dist(a.frame(f) + size_t(i) * 3, a.frame(f) + size_t(j) * 3) / rest, 1.0, 0.15);
        }
    }
}

TEST(Sample, BambooTipsDeflectDownwindAndBaseStays) {
    SampleOptions o;
    o.frames = 120;
    SampleDetails d = synth::make_sample_details("bamboo", o);
    const MeshAnimation& a = d.anim;
    expect_well_formed(a);
    EXPECT_EQ(a.num_vertices, 8188);
    // The ground ring of every stalk never moves.
    int base = 0;
    for (int v = 0; v < a.num_vertices; ++v) {
        if (d.unloaded[size_t(v) * 3 + 1] != 0.0f) continue;
        ++base;
        for (int f = 0; f < a.num_frames; ++f) ASSERT_EQ(dist(a.frame(f) + v * 3, &d.unloaded[size_t(v) * 3]), 0.0);
    }
    EXPECT_GE(base, 3 * int(a.parts.size()));
    // Each tip (highest unloaded vertex of a stalk) is displaced downwind on average,
    // and the clump's mean downwind deflection rises and falls with the wind.
    std::vector<double> strength(a.num_frames), deflection(a.num_frames, 0.0);
    for (const auto& p : a.parts) {
        int tip = p.vertex_begin;
        for (int v = p.vertex_begin; v < p.vertex_end; ++v)
            if (d.unloaded[size_t(v) * 3 + 1] > d.unloaded[size_t(tip) * 3 + 1]) tip = v;
        double mean = 0;
        for (int f = 0; f < a.num_frames; ++f) {
            const auto& m = a.metadata[f];
            double s = arrow_len(m);
            const float* q = a.frame(f) + size_t(tip) * 3;
            const float* r = &d.unloaded[size_t(tip) * 3];
            double along = ((q[0] - r[0]) * m[0] + (q[2] - r[2]) * m[2]) / s;
            mean += along / a.num_frames;
            deflection[f] += along;
            strength[f] = s;
        }
        EXPECT_GT(mean, 0.05) << p.name << ": tip mean downwind deflection (m)";
    }
    // Stalks meet each gust up to 1.6 s late (their own delay): the best lag.
    double best = -1;
    for (int lag = 0; lag <= 40; ++lag) {
        std::vector<double> d2(deflection.begin() + lag, deflection.end()), s2(strength.begin(), strength.end() - lag);
        best = std::max(best, pearson(d2, s2));
    }
    EXPECT_GT(best, 0.5);
}

TEST(Sample, DoveRootAdvancesAtRecordedSpeed) {
    SampleDetails d = synth::make_sample_details("dove");
    const MeshAnimation& a = d.anim;
    expect_well_formed(a);
    const auto& body = part(a, "body");
    auto centroid = [&](int f) {
        std::array<double, 3> c{0, 0, 0};
        for (int v = body.vertex_begin; v < body.vertex_end; ++v)
            for (int k = 0; k < 3; ++k) c[k] += a.frame(f)[size_t(v) * 3 + k];
        for (auto& x : c) x /= (body.vertex_end - body.vertex_begin);
        return c;
    };
    for (int f = 1; f + 1 < a.num_frames; ++f) {
        auto p = centroid(f - 1), q = centroid(f + 1);
        double vx = (q[0] - p[0]) * a.fps / 2, vz = (q[2] - p[2]) * a.fps / 2;
        const auto& m = a.metadata[f];
        double recorded = arrow_len(m) * d.arrow_scale_mps;
        EXPECT_NEAR(std::hypot(vx, vz), recorded, 0.1 * recorded) << "frame " << f;
        // ...and along the arrow's direction.
        EXPECT_GT((vx * m[0] + vz * m[2]) / (std::hypot(vx, vz) * arrow_len(m)), 0.99) << "frame " << f;
    }
    // A walk: somewhere between a slow stroll and a run for a 0.3 m bird.
    EXPECT_GT(d.arrow_scale_mps, 0.08f);
    EXPECT_LT(d.arrow_scale_mps, 0.6f);
}

TEST(Sample, DoveFeetPlantedAndClipLoops) {
    SampleDetails d = synth::make_sample_details("dove");
    const MeshAnimation& a = d.anim;
    // Each foot is planted (on the ground and still) for a good part of the cycle.
    for (std::string leg : {"leg_left", "leg_right"}) {
        const auto& p = part(a, leg);
        int planted = 0;
        for (int f = 0; f + 1 < a.num_frames; ++f) {
            // The foot's vertices on the ground this frame, and how far they move by the next.
            int on_ground = 0;
            double moved = 0;
            for (int v = p.vertex_begin; v < p.vertex_end; ++v) {
                double y = a.frame(f)[size_t(v) * 3 + 1];
                EXPECT_GE(y, -1e-4) << leg << " below the ground at frame " << f;
                if (y > 0.003) continue;
                ++on_ground;
                moved = std::max(moved, dist(a.frame(f) + v * 3, a.frame(f + 1) + v * 3));
            }
            if (on_ground >= 3 && moved < 0.001) ++planted;
        }
        EXPECT_GE(planted, a.num_frames / 3) << leg;
    }
    // Root-relative poses: the step from the last frame back to the first is an
    // ordinary frame step, so the limb motion loops.
    auto local = [&](int f, int v) {
        const auto& m = a.metadata[f];
        double s = arrow_len(m), fx = m[0] / s, fz = m[2] / s;
        const float* p = a.frame(f) + size_t(v) * 3;
        const float* r = &d.root_track[size_t(f) * 3];
        double dx = p[0] - r[0], dz = p[2] - r[2];
        return std::array<double, 3>{dx * fz - dz * fx, p[1], dx * fx + dz * fz};
    };
    auto pose_step = [&](int f, int g) {
        double worst = 0;
        for (int v = 0; v < a.num_vertices; ++v) {
            auto p = local(f, v), q = local(g, v);
            worst = std::max(worst, std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
        }
        return worst;
    };
    double max_step = 0;
    for (int f = 0; f + 1 < a.num_frames; ++f) max_step = std::max(max_step, pose_step(f, f + 1));
    EXPECT_LE(pose_step(a.num_frames - 1, 0), 1.5 * max_step);
    EXPECT_GT(max_step, 0.005);  // limbs do move
}

TEST(Sample, DeterministicForASeed) {
    for (std::string name : {"flag", "dove", "bamboo"}) {
        SampleOptions o;
        o.frames = 30;
        o.vertices = name == "bamboo" ? 1500 : 0;
        o.seed = 7;
        MeshAnimation a = synth::make_sample(name, o), b = synth::make_sample(name, o);
        EXPECT_EQ(a.content_hash(), b.content_hash()) << name;
        o.seed = 8;
        MeshAnimation c = synth::make_sample(name, o);
        EXPECT_NE(a.content_hash(), c.content_hash()) << name;
        EXPECT_EQ(a.num_vertices, c.num_vertices) << name;
    }
}

TEST(Sample, CliWritesLoadableByteIdenticalFiles) {
    bltest::TempDir tmp;
    for (std::string name : {"dove", "flag"}) {
        std::string p1 = (tmp / (name + "_a")).string(), p2 = (tmp / (name + "_b")).string();
        auto r1 = bltest::run_synth("sample " + name + " -o " + p1 + " --frames 30 --seed 3");
        ASSERT_EQ(r1.exit_code, 0) << r1.err;
        EXPECT_NE(r1.out.find(name + ":"), std::string::npos) << r1.out;
        EXPECT_NE(r1.out.find(".meta.csv"), std::string::npos) << r1.out;
        auto r2 = bltest::run_synth("--threads 1 sample " + name + " -o " + p2 + " --frames 30 --seed 3");
        ASSERT_EQ(r2.exit_code, 0) << r2.err;
        for (std::string ext : {".obj", ".pc2", ".meta.csv"}) {
            std::string a = slurp(p1 + ext), b = slurp(p2 + ext);
            EXPECT_FALSE(a.empty()) << ext;
            EXPECT_EQ(a, b) << name << ext;
        }
        // Loadable by info, and the loaded animation is the generated one.
        auto info = bltest::run_synth("info --json " + p1 + ".obj");
        ASSERT_EQ(info.exit_code, 0) << info.err;
        auto j = nlohmann::json::parse(info.out);
        SampleOptions o;
        o.frames = 30;
        o.seed = 3;
        MeshAnimation gen = synth::make_sample(name, o);
        EXPECT_EQ(j["vertices"].get<int>(), gen.num_vertices);
        EXPECT_EQ(j["triangles"].get<int>(), gen.num_triangles());
        EXPECT_EQ(j["frames"].get<int>(), 30);
        EXPECT_TRUE(j["metadata"].get<bool>());
        MeshAnimation loaded = synth::load_source(p1 + ".obj");
        EXPECT_EQ(loaded.positions, gen.positions);
        ASSERT_EQ(loaded.metadata.size(), gen.metadata.size());
        for (size_t f = 0; f < gen.metadata.size(); ++f)
            for (int k = 0; k < 3; ++k) EXPECT_NEAR(loaded.metadata[f][k], gen.metadata[f][k], 1e-6);
    }
}

TEST(Sample, CliBambooSameBytesAtAnyThreadCount) {
    bltest::TempDir tmp;
    std::string p1 = (tmp / "grove_a").string(), p2 = (tmp / "grove_b").string();
    auto r1 = bltest::run_synth("--threads 1 sample bamboo --vertices 2000 --frames 12 -o " + p1);
    auto r2 = bltest::run_synth("--threads 2 sample bamboo --vertices 2000 --frames 12 -o " + p2 + " --json");
    ASSERT_EQ(r1.exit_code, 0) << r1.err;
    ASSERT_EQ(r2.exit_code, 0) << r2.err;
    auto j = nlohmann::json::parse(r2.out);
    EXPECT_EQ(j["sample"], "bamboo");
    EXPECT_EQ(j["vertices"].get<int>(), 2000);
    EXPECT_EQ(j["frames"].get<int>(), 12);
    EXPECT_EQ(j["files"].size(), 4u);  // obj, pc2, meta.csv, truth.csv
    EXPECT_EQ(slurp(p1 + ".pc2"), slurp(p2 + ".pc2"));
    EXPECT_EQ(slurp(p1 + ".obj"), slurp(p2 + ".obj"));
}

TEST(Sample, CliErrors) {
    bltest::TempDir tmp;
    auto r = bltest::run_synth("sample bogus -o " + (tmp / "x").string());
    EXPECT_EQ(r.exit_code, 64);
    EXPECT_NE(r.err.find("flag"), std::string::npos) << r.err;
    r = bltest::run_synth("sample flag");  // -o missing
    EXPECT_EQ(r.exit_code, 64);
    r = bltest::run_synth("sample dove --vertices 20 -o " + (tmp / "x").string());
    EXPECT_EQ(r.exit_code, 64);
    EXPECT_FALSE(std::filesystem::exists(tmp / "x.obj"));
}

TEST(Sample, SceneFilesParseAndNameBuiltInSamples) {
    // scenes/*.toml validate, and their sample sources are samples we make.
    auto names = synth::sample_names();
    int samples = 0;
    for (std::string scene : {"flags", "bamboo", "doves", "herd"}) {
        auto result = synth::parse_scene_file(bltest::test_data() / ".." / ".." / "scenes" / (scene + ".toml"));
        for (const auto& dg : result.diagnostics) ADD_FAILURE() << dg.str();
        ASSERT_TRUE(result.ok()) << scene;
        for (const auto& t : result.scene.templates) {
            if (!t.source.is_sample()) continue;
            ++samples;
            EXPECT_NE(std::find(names.begin(), names.end(), t.source.sample), names.end()) << scene;
            auto [v, f] = synth::sample_default_size(t.source.sample);
            EXPECT_GT(t.source.vertices ? t.source.vertices : v, 0);
            EXPECT_GT(t.source.frames ? t.source.frames : f, 0);
        }
    }
    EXPECT_EQ(samples, 6);  // herd: the flags and sample:quadruped
}
