// Shared geometry through Embree instancing (render/embree/shared_geometry.h):
// the split of a template into parts, and frames rendered through shared
// bottom-level scenes against the flat scene of every instance's own mesh, on
// a synthesized scene with blends, seam bands and motion blur.
#include <algorithm>
#include <cmath>
#include <map>

#include "base/parallel.h"
#include "bridge/scene_bridge.h"
#include "embree/accel.h"
#include "embree/shared_geometry.h"
#include "integrator/path_tracer.h"
#include "pipeline/pipeline.h"
#include "render/synthesized_scene.h"

using namespace render;

namespace {

// Flags (layered: several groups, seam bands, blended transitions) under a
// half-frame shutter; stationary, so the instance transforms hold still and
// only deformation blurs. (80 frames: in 40 the groups play on in step,
// without a transition to blend.)
const char* GROVE = R"(version = 1
[scene]
name = "shared"
frames = 80
fps = 24
seed = 5

[[template]]
name = "flag"
source = "sample:flag"
kind = "stationary"
material = { color = [0.8, 0.2, 0.1], two_sided = true }
analysis = { groups = 3 }  # pole and two cloth groups: seam bands between them

[[region]]
template = "flag"
polygon = [[-5, 0], [5, 0], [5, 4], [-5, 4]]
count = 8

[[force]]
position = [0, 0, 0]
arrow = [0.9, 0.0, 0.1]

[camera]
position = [0, 2.0, -8]
look_at = [0, 1.2, 2]
fov_deg = 45

[render]
width = 64
height = 40
spp = 2
max_depth = 3
shutter = 0.5
)";

RenderSettings settings_for(const synth::SceneDesc& d, bool instancing) {
    RenderSettings rs;
    rs.width = d.render.width, rs.height = d.render.height, rs.spp = d.render.spp;
    rs.max_path_length = d.render.max_depth;
    rs.motion_blur = d.render.shutter > 0;
    rs.instancing = instancing;
    rs.max_seam_fraction = 1.0;  // the flags are mostly seam: share them anyway, to test seams
    return rs;
}

// Frames of the plan where some instance's group is inside a transition blend.
std::vector<int> blend_frames(const synth::Plan& plan) {
    std::vector<int> frames;
    for (const auto& ip : plan.instances)
        for (const auto& g : ip.groups)
            for (const auto& piece : g.pieces)
                for (int i = 0; i < piece.blend; ++i) frames.push_back(piece.out_start + i);
    std::sort(frames.begin(), frames.end());
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    return frames;
}

}  // namespace

TEST(SharedGeometry, SplitPutsEveryTriangleInOnePartAndSeamsWhereGroupsBlend) {
    const bltest::SynthesizedScene p("shared", GROVE);
    const Mesh& mesh = p.render.scene.meshes.at(0);
    ASSERT_TRUE(mesh.animated);
    const AnimatedTemplate& t = *mesh.animated;
    ASSERT_GT(t.num_groups, 1) << "the flag should segment into several groups";
    const std::vector<TemplatePart> parts = split_template(t);
    std::vector<int> seen(t.triangles.size(), 0);
    bool any_seam = false;
    for (const TemplatePart& part : parts) {
        ASSERT_EQ(part.triangles.size(), part.source_triangles.size());
        any_seam = any_seam || part.seam;
        if (!part.seam) {
            EXPECT_EQ(part.groups.size(), 1u);
        }
        for (size_t k = 0; k < part.triangles.size(); ++k) {
            const int src = part.source_triangles[k];
            ++seen[size_t(src)];
            // Part-local triangles name the template's vertices.
            for (int c = 0; c < 3; ++c)
                EXPECT_EQ(part.vertices[size_t(part.triangles[k][c])], t.triangles[size_t(src)][c]);
        }
        // Every vertex the part evaluates is moved only by the part's groups.
        for (int32_t v : part.vertices)
            for (int32_t j = t.seam_offsets[size_t(v)]; j < t.seam_offsets[size_t(v) + 1]; ++j)
                EXPECT_TRUE(std::binary_search(part.groups.begin(), part.groups.end(), t.seam_groups[size_t(j)]));
    }
    for (int n : seen) ASSERT_EQ(n, 1);
    EXPECT_TRUE(any_seam) << "a layered flag with a seam band has seam parts";
}

TEST(SharedGeometry, MatchesTheFlatSceneWithBlendsSeamsAndMotionBlur) {
    const bltest::SynthesizedScene p("shared", GROVE);
    const synth::SceneDesc& d = p.scene->desc;
    const std::vector<int> blends = blend_frames(*p.render.plan);
    ASSERT_FALSE(blends.empty()) << "the plan should blend some transitions";
    const int frames[] = {blends.front(), blends[blends.size() / 2], 0};
    FrameRenderer shared(p.render.scene, settings_for(d, true));
    FrameRenderer flat(p.render.scene, settings_for(d, false));
    for (int f : frames) {
        const FrameImage a = shared.render(f), b = flat.render(f);
        ASSERT_EQ(a.rgba.size(), b.rgba.size());
        // Float rounding moves hit points by ulps: a ray grazing an edge may
        // rarely flip, so count pixels that differ visibly, and the mean.
        size_t off = 0, covered = 0;
        double diff = 0, sum = 0;
        for (size_t i = 0; i < a.pixels(); ++i) {
            float worst = 0;
            for (int c = 0; c < 4; ++c) {
                worst = std::max(worst, std::abs(a.rgba[i * 4 + c] - b.rgba[i * 4 + c]));
                diff += std::abs(a.rgba[i * 4 + c] - b.rgba[i * 4 + c]);
                sum += std::abs(b.rgba[i * 4 + c]);
            }
            if (worst > 1e-3f) ++off;
            if (b.rgba[i * 4 + 3] > 0) ++covered;
        }
        EXPECT_GT(covered, a.pixels() / 10) << "frame " << f << ": the flags should fill the view";
        EXPECT_LE(off, a.pixels() / 100) << "frame " << f;
        EXPECT_LT(diff, 1e-3 * sum) << "frame " << f;
        // Cryptomatte still names instances: the same IDs in the same pixels.
        size_t id_off = 0;
        for (size_t i = 0; i < a.crypto_instance.size(); i += 2)
            if (a.crypto_instance[i] != b.crypto_instance[i]) ++id_off;
        EXPECT_LE(id_off, a.crypto_instance.size() / 2 / 100) << "frame " << f;
        EXPECT_EQ(a.instance_names, b.instance_names);
        // Motion vectors of shared geometry (local next-frame positions, transformed):
        // the forward pair (channels 2, 3 of 4). Shared parts keep no earlier frame,
        // so their backward pair is the forward one mirrored, not the flat scene's.
        double mdiff = 0, msum = 0;
        for (size_t i = 2; i < a.motion.size(); i += 4)
            for (size_t c = i; c < i + 2; ++c)
                mdiff += std::abs(a.motion[c] - b.motion[c]), msum += std::abs(b.motion[c]);
        EXPECT_GT(msum, 0.0) << "frame " << f << ": flags move";
        EXPECT_LT(mdiff, 1e-2 * msum) << "frame " << f;
    }
}

TEST(SharedGeometry, PixelsIndependentOfThreadsAndOfFramesRenderedBefore) {
    const bltest::SynthesizedScene p("shared", GROVE);
    const synth::SceneDesc& d = p.scene->desc;
    const int before = synth::thread_count();
    synth::set_thread_count(1);
    FrameImage one;
    {
        FrameRenderer r(p.render.scene, settings_for(d, true));
        one = r.render(7);
    }
    synth::set_thread_count(2);
    FrameRenderer r(p.render.scene, settings_for(d, true));
    r.render(30);
    r.render(6);
    const FrameImage two = r.render(7);  // mostly from the cache now
    synth::set_thread_count(before);
    EXPECT_EQ(one.rgba, two.rgba);
    EXPECT_EQ(one.crypto_instance, two.crypto_instance);
    EXPECT_EQ(one.motion, two.motion);
}

// Unblurred, the motion-vector positions one frame on are the next frame's
// scenes: frame t's update builds them, frame t+1's finds them, and no pixel
// depends on which update built what.
TEST(SharedGeometry, UnblurredMotionVectorsBuildTheNextFramesScenesAhead) {
    const bltest::SynthesizedScene p("shared", GROVE);
    AccelOptions ahead_opts;
    ahead_opts.motion_blur = false;
    ahead_opts.max_seam_fraction = 1.0;
    AccelOptions lazy_opts = ahead_opts;
    lazy_opts.motion_vectors = false;
    Device device;
    SceneAccel ahead(device, p.render.scene, ahead_opts), lazy(device, p.render.scene, lazy_opts);
    ahead.update(3);
    lazy.update(3);
    const int64_t lazy3 = lazy.sharing()->built;
    lazy.update(4);
    ASSERT_GT(lazy.sharing()->built, 0) << "the flags wave: frame 4 shows scenes frame 3 did not";
    EXPECT_EQ(ahead.sharing()->built, lazy3 + lazy.sharing()->built) << "frame 3 built frame 4's new scenes";
    ahead.update(4);
    EXPECT_EQ(ahead.sharing()->distinct, lazy.sharing()->distinct);
    EXPECT_EQ(ahead.sharing()->triangles_unique, lazy.sharing()->triangles_unique) << "only drawn uses count";

    RenderSettings rs = settings_for(p.scene->desc, true);
    rs.motion_blur = false;
    const int before = synth::thread_count();
    synth::set_thread_count(1);
    FrameImage one;
    {
        FrameRenderer r(p.render.scene, rs);
        one = r.render(7);
    }
    synth::set_thread_count(2);
    FrameRenderer r(p.render.scene, rs);
    r.render(30);
    r.render(6);  // builds frame 7's scenes ahead
    const FrameImage two = r.render(7);
    synth::set_thread_count(before);
    EXPECT_EQ(one.rgba, two.rgba);
    EXPECT_EQ(one.motion, two.motion);
    rs.instancing = false;
    FrameRenderer flat(p.render.scene, rs);
    const FrameImage f = flat.render(7);
    ASSERT_EQ(f.motion.size(), two.motion.size());
    // The forward pair (channels 2, 3): shared parts mirror it backwards (MatchesTheFlatScene).
    double mdiff = 0, msum = 0;
    for (size_t i = 2; i < f.motion.size(); i += 4)
        for (size_t c = i; c < i + 2; ++c)
            mdiff += std::abs(two.motion[c] - f.motion[c]), msum += std::abs(f.motion[c]);
    EXPECT_GT(msum, 0.0);
    EXPECT_LT(mdiff, 1e-2 * msum) << "motion vectors as the flat scene's";
}

TEST(SharedGeometry, CacheKeepsGeometryAcrossFramesAndEvictsUnderItsBudget) {
    const bltest::SynthesizedScene p("shared", GROVE);
    AccelOptions ao;
    ao.motion_blur = true;
    ao.max_seam_fraction = 1.0;
    Device device;
    SceneAccel accel(device, p.render.scene, ao);
    accel.update(3);
    ASSERT_TRUE(accel.sharing());
    const SharingStats first = *accel.sharing();
    EXPECT_EQ(first.references % int64_t(p.render.scene.meshes.size()), 0) << "every instance has all parts";
    EXPECT_EQ(first.triangles_drawn,
              int64_t(p.render.scene.meshes.size()) * int64_t(p.render.scene.meshes[0].tris().size()));
    EXPECT_GT(first.built, 0);
    // The poles hold still: one shared scene for all of them.
    EXPECT_LT(first.distinct, first.references);
    accel.update(3);
    EXPECT_EQ(accel.sharing()->built, 0) << "a frame shown again is all in the cache";
    EXPECT_EQ(accel.sharing()->distinct, first.distinct);

    // A budget of one byte keeps only what the current frame uses.
    AccelOptions tiny = ao;
    tiny.geometry_cache_bytes = 1;
    SceneAccel small(device, p.render.scene, tiny);
    small.update(3);
    small.update(20);
    EXPECT_GT(small.sharing()->evicted, 0);
    small.update(3);
    EXPECT_GT(small.sharing()->built, 0) << "frame 3's geometry was evicted";
}

TEST(SharedGeometry, WalkersBlurByInstanceMotionLikeTheFlatScene) {
    // Doves walking a path: their root motion is the instance transform, so
    // the shutter blurs them by Embree instance motion (open and close
    // transforms) around the deformation blur of their shared geometry.
    const char* WALK = R"(version = 1
[scene]
name = "walk"
frames = 12
fps = 24
seed = 8

[[template]]
name = "dove"
source = "sample:dove"
kind = "dynamic"
scale = [6, 6]

[[path]]
template = "dove"
points = [[-2, 0], [2, 0.5]]
speed = 1.5
count = 3
spacing = 1.2

[camera]
position = [0, 1.5, -5]
look_at = [0, 0.3, 0]
fov_deg = 40

[render]
width = 64
height = 40
spp = 2
max_depth = 2
shutter = 0.8
)";
    const bltest::SynthesizedScene p("walk", WALK);
    const synth::SceneDesc& d = p.scene->desc;
    FrameRenderer shared(p.render.scene, settings_for(d, true));
    FrameRenderer flat(p.render.scene, settings_for(d, false));
    for (int f : {3, 8}) {
        const FrameImage a = shared.render(f), b = flat.render(f);
        size_t off = 0, covered = 0;
        double diff = 0, sum = 0;
        for (size_t i = 0; i < a.pixels(); ++i) {
            for (int c = 0; c < 4; ++c) {
                diff += std::abs(a.rgba[i * 4 + c] - b.rgba[i * 4 + c]);
                sum += std::abs(b.rgba[i * 4 + c]);
            }
            if (std::abs(a.rgba[i * 4 + 3] - b.rgba[i * 4 + 3]) > 0.26f) ++off;
            if (b.rgba[i * 4 + 3] > 0) ++covered;
        }
        ASSERT_GT(covered, 20u) << "frame " << f << ": the doves should be in view";
        // Matrices blend linearly where the flat scene blends posed vertices:
        // the same blur up to a sliver of coverage at the moving edges.
        EXPECT_LE(off, covered / 10) << "frame " << f;
        EXPECT_LT(diff, 2e-2 * sum) << "frame " << f;
        double motion = 0;
        for (float m : a.motion) motion += std::abs(m);
        EXPECT_GT(motion, 0.0) << "walking doves have motion vectors";
    }
}

TEST(SharedGeometry, TemplatesMostlyInSeamsStayFlat) {
    const bltest::SynthesizedScene p("shared", GROVE);
    const auto parts = split_template(*p.render.scene.meshes.at(0).animated);
    size_t seam = 0, all = 0;
    for (const auto& part : parts) all += part.triangles.size(), seam += part.seam ? part.triangles.size() : 0;
    const double fraction = double(seam) / double(all);
    ASSERT_GT(fraction, 0.0);
    ASSERT_LT(fraction, 1.0);
    Device device;
    AccelOptions ao;
    ao.max_seam_fraction = fraction * 0.99;
    SceneAccel flat(device, p.render.scene, ao);
    EXPECT_FALSE(flat.sharing()) << "more seam than allowed: no instancing";
    ao.max_seam_fraction = fraction;
    SceneAccel shared(device, p.render.scene, ao);
    EXPECT_TRUE(shared.sharing());
}
