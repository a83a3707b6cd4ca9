// Pipeline role: none: a benchmark of render stage 2 (the per-frame geometry
// update and BVH commit).
// Per-frame scene update: mesh evaluation (parallel) plus BVH commit, final
// (MEDIUM rebuild) vs preview (LOW + refit), with and without motion blur.
//   backlot-render-bench [FLAGS=400] [RES=32] [FRAMES=5] [THREADS=0]
//       many procedural deforming flags
//   backlot-render-bench bamboo [INSTANCES=1000] [FRAMES=5] [THREADS=0] [--blur]
//       the real bamboo1 sample (8,188 vertices, 300 frames) played back by every
//       instance at its own offset and place, as an unsynthesized scene renders;
//       mode "final shared" gives the same playback as shared instanced geometry
//       (the 1,000-instance, ~8 M triangle target: evaluation + BVH <= 1 s)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include <embree3/rtcore.h>

#include <chrono>

#include "base/parallel.h"
#include "embree/accel.h"
#include "sample/samples.h"

using namespace render;

namespace {

RenderScene flag_scene(int flags, int res) {
    RenderScene scene;
    const int cols = static_cast<int>(std::ceil(std::sqrt(double(flags))));
    for (int f = 0; f < flags; ++f) {
        Mesh m;
        m.name = "flag" + std::to_string(f);
        m.num_vertices = (res + 1) * (res + 1);
        for (int j = 0; j < res; ++j)
            for (int i = 0; i < res; ++i) {
                int a = j * (res + 1) + i;
                m.triangles.push_back({a, a + 1, a + res + 2});
                m.triangles.push_back({a, a + res + 2, a + res + 1});
            }
        const float cx = (f % cols) * 3.0f, cz = (f / cols) * 3.0f, phase = f * 0.7f;
        m.evaluate = [=](double t, float* out) {
            for (int j = 0; j <= res; ++j)
                for (int i = 0; i <= res; ++i) {
                    float u = float(i) / res, v = float(j) / res;
                    float* p = out + (j * (res + 1) + i) * 3;
                    p[0] = cx - 1 + 2 * u;
                    p[1] = 0.5f + 1.5f * v;
                    p[2] = cz + 0.25f * u * std::sin(6 * u + 2 * v + phase + float(t) * 0.3f);
                }
        };
        scene.meshes.push_back(std::move(m));
    }
    return scene;
}

// Every instance plays the clip from its own start frame (looping), translated
// onto a grid with 2 m spacing: what an unsynthesized scene does per frame.
RenderScene bamboo_scene(int instances) {
    auto clip = std::make_shared<const synth::MeshAnimation>(synth::make_sample("bamboo1"));
    RenderScene scene;
    // The same playback as shared geometry (one group; "final shared" mode).
    auto animated = std::make_shared<AnimatedTemplate>();
    animated->name = "bamboo1";
    animated->num_vertices = clip->num_vertices;
    animated->num_frames = clip->num_frames;
    animated->frames = clip->positions.data();
    animated->frames_owner = clip;
    animated->triangles = clip->triangles;
    animated->seam_offsets.resize(size_t(clip->num_vertices) + 1);
    for (int v = 0; v <= clip->num_vertices; ++v) animated->seam_offsets[size_t(v)] = v;
    animated->seam_groups.assign(size_t(clip->num_vertices), 0);
    animated->seam_weights.assign(size_t(clip->num_vertices), 1.0f);
    const int cols = static_cast<int>(std::ceil(std::sqrt(double(instances))));
    const int n = clip->num_vertices, frames = clip->num_frames;
    for (int k = 0; k < instances; ++k) {
        Mesh m;
        m.name = "bamboo" + std::to_string(k);
        m.num_vertices = n;
        m.triangles = clip->triangles;
        const float dx = (k % cols) * 2.0f, dz = (k / cols) * 2.0f;
        const double offset = double((k * 7919) % frames);
        m.evaluate = [clip, n, frames, dx, dz, offset](double t, float* out) {
            double f = std::fmod(t + offset, double(frames));
            if (f < 0) f += frames;
            const int f0 = std::min(frames - 1, int(f)), f1 = (f0 + 1) % frames;
            const float s = float(f - f0);
            const float* a = clip->frame(f0);
            const float* b = clip->frame(f1);
            for (int v = 0; v < n; ++v) {
                const float* pa = a + size_t(v) * 3;
                const float* pb = b + size_t(v) * 3;
                float* o = out + size_t(v) * 3;
                o[0] = pa[0] + (pb[0] - pa[0]) * s + dx;
                o[1] = pa[1] + (pb[1] - pa[1]) * s;
                o[2] = pa[2] + (pb[2] - pa[2]) * s + dz;
            }
        };
        m.animated = animated;
        m.state = [frames, dx, dz, offset](double t, GroupMix* mix, float xf[12]) {
            double f = std::fmod(t + offset, double(frames));
            if (f < 0) f += frames;
            const int f0 = std::min(frames - 1, int(f)), f1 = (f0 + 1) % frames;
            const float s = float(f - f0);
            mix[0] = GroupMix{};
            mix[0].frame[mix[0].n] = f0, mix[0].weight[mix[0].n++] = 1 - s;
            if (s > 0) mix[0].frame[mix[0].n] = f1, mix[0].weight[mix[0].n++] = s;
            const float m[12] = {1, 0, 0, dx, 0, 1, 0, 0, 0, 0, 1, dz};
            std::copy(m, m + 12, xf);
        };
        scene.meshes.push_back(std::move(m));
    }
    return scene;
}

// Single-ray throughput through the committed BVH (1 thread): rays from a
// point above and before the scene into its bounds, fixed pseudo-random
// directions, so flat and refitted BVHs are compared on the same rays.
double trace_mrays(const SceneAccel& accel, Vec3 lo, Vec3 hi, int n) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    uint64_t state = 12345;
    auto next = [&] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return float(state >> 40) * 0x1p-24f;
    };
    const Vec3 c = (lo + hi) * 0.5f, ext = hi - lo;
    const Vec3 eye{c.x, hi.y + 0.5f * ext.y, lo.z - 0.3f * ext.z};
    int hits = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) {
        const Vec3 target{lo.x + ext.x * next(), lo.y + ext.y * next(), lo.z + ext.z * next()};
        const Vec3 d = normalize(target - eye);
        RTCRayHit rh;
        rh.ray.org_x = eye.x, rh.ray.org_y = eye.y, rh.ray.org_z = eye.z;
        rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
        rh.ray.tnear = 0, rh.ray.tfar = INFINITY, rh.ray.time = 0.5f;
        rh.ray.mask = ~0u, rh.ray.id = 0, rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(accel.handle(), &ctx, &rh);
        hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return hits >= 0 ? n / s * 1e-6 : 0;
}

}  // namespace

int main(int argc, char** argv) {
    const bool bamboo = argc > 1 && std::strcmp(argv[1], "bamboo") == 0;
    const int a0 = bamboo ? 2 : 1;
    bool blur_modes = !bamboo;
    const char* only = nullptr;  // --mode=WORD: only modes whose name contains WORD
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--blur") == 0) blur_modes = true;
        if (std::strncmp(argv[i], "--mode=", 7) == 0) only = argv[i] + 7;
    }
    auto arg = [&](int i, int def) { return argc > a0 + i && argv[a0 + i][0] != '-' ? std::atoi(argv[a0 + i]) : def; };
    RenderScene scene;
    int frames = 5;
    if (bamboo) {
        const int instances = arg(0, 1000);
        frames = arg(1, 5);
        synth::set_thread_count(arg(2, 0));
        scene = bamboo_scene(instances);
    } else {
        const int flags = arg(0, 400), res = arg(1, 32);
        frames = arg(2, 5);
        synth::set_thread_count(arg(3, 0));
        scene = flag_scene(flags, res);
    }
    scene.camera.shutter_open = -0.25f;
    scene.camera.shutter_close = 0.25f;
    double tris = 0;
    Vec3 lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
    {
        std::vector<float> p;
        for (const auto& m : scene.meshes) {
            tris += double(m.tris().size());
            p.resize(size_t(m.num_vertices) * 3);
            m.positions_at(0, p.data());
            for (size_t i = 0; i < p.size(); i += 3)
                for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[i + a]), hi[a] = std::max(hi[a], p[i + a]);
        }
    }
    std::printf("%s: %zu meshes, %.0f triangles, %d threads, best of %d frames\n",
                bamboo ? "bamboo1 playback" : "flags", scene.meshes.size(), tris, synth::thread_count(), frames);
    std::printf("%-30s %10s %10s %10s %14s %12s\n", "mode", "eval_ms", "bvh_ms", "total_ms", "Mtris/s(bvh)",
                "Mrays/s(1t)");
    struct Mode {
        const char* name;
        bool preview;
        int64_t refit_final;  // AccelOptions::refit_final_triangles
        bool shared = false;  // AccelOptions::instancing
    };
    // The flat rebuild is what final frames of small scenes get; large ones
    // (>= 1 M moving triangles by default) refit per-mesh BVHs built at frame 0.
    const Mode modes[] = {{"final flat MEDIUM", false, 0},
                          {"final default", false, AccelOptions{}.refit_final_triangles},
                          {"preview LOW+refit", true, 0},
                          {"final shared (instanced)", false, 0, true}};
    for (const Mode& md : modes)
        for (bool blur : {false, true}) {
            if (blur && !blur_modes) continue;
            if (only && !std::strstr(md.name, only)) continue;
            Device device;
            AccelOptions ao{md.preview, blur, false};
            ao.refit_final_triangles = md.refit_final;
            ao.instancing = md.shared;
            if (md.shared && !bamboo) continue;  // the flags are not instances of a template
            SceneAccel accel(device, scene, ao);
            accel.update(0);  // first build (allocations)
            double e = 1e30, b = 1e30, t = 1e30;
            for (int f = 1; f <= frames; ++f) {
                accel.update(f);
                e = std::min(e, accel.last_eval_seconds());
                b = std::min(b, accel.last_build_seconds());
                t = std::min(t, accel.last_eval_seconds() + accel.last_build_seconds());
            }
            char mode[64];
            std::snprintf(mode, sizeof mode, "%s%s%s", md.name, accel.refits() ? " (refit)" : "", blur ? " +blur" : "");
            if (const SharingStats* st = accel.sharing())
                std::printf(
                    "  [%s: %lld instance parts on %lld scenes, %lld built in the last frame, %.2f M of "
                    "%.2f M triangles stored, cache %lld MB]\n",
                    mode, (long long)st->references, (long long)st->distinct, (long long)st->built,
                    st->triangles_stored * 1e-6, st->triangles_drawn * 1e-6, (long long)(st->cache_bytes >> 20));
            std::printf("%-30s %10.1f %10.1f %10.1f %14.1f %12.2f\n", mode, e * 1e3, b * 1e3, t * 1e3, tris / b * 1e-6,
                        trace_mrays(accel, lo, hi, 1 << 18));
        }
    return 0;
}
