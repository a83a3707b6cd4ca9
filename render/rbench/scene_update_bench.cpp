// Per-frame scene update of many deforming flags: mesh evaluation (parallel)
// plus BVH commit, final (MEDIUM rebuild) vs preview (LOW + refit), with and
// without motion blur. Usage: backlot-render-bench [FLAGS=400] [RES=32] [FRAMES=5] [THREADS=0]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/parallel.h"
#include "embree/accel.h"

using namespace render;

int main(int argc, char** argv) {
    const int flags = argc > 1 ? std::atoi(argv[1]) : 400;
    const int res = argc > 2 ? std::atoi(argv[2]) : 32;
    const int frames = argc > 3 ? std::atoi(argv[3]) : 5;
    synth::set_thread_count(argc > 4 ? std::atoi(argv[4]) : 0);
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
    scene.camera.shutter_open = -0.25f;
    scene.camera.shutter_close = 0.25f;
    const double tris = double(flags) * 2 * res * res;
    std::printf("%d flags x %d triangles = %.0f triangles, %d threads, best of %d frames\n", flags,
                2 * res * res, tris, synth::thread_count(), frames);
    std::printf("%-22s %10s %10s %10s %14s\n", "mode", "eval_ms", "bvh_ms", "total_ms", "Mtris/s(bvh)");
    for (bool preview : {false, true})
        for (bool blur : {false, true}) {
            Device device;
            SceneAccel accel(device, scene, AccelOptions{preview, blur, false});
            accel.update(0);  // first build (allocations)
            double e = 1e30, b = 1e30;
            for (int f = 1; f <= frames; ++f) {
                accel.update(f);
                e = std::min(e, accel.last_eval_seconds());
                b = std::min(b, accel.last_build_seconds());
            }
            char mode[64];
            std::snprintf(mode, sizeof mode, "%s%s", preview ? "preview LOW+refit" : "final MEDIUM",
                          blur ? " +blur" : "");
            std::printf("%-22s %10.1f %10.1f %10.1f %14.1f\n", mode, e * 1e3, b * 1e3, (e + b) * 1e3,
                        tris / b * 1e-6);
        }
    return 0;
}
