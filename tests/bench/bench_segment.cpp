// Segmentation (randomized cuts + k-means grouping) at the paper's sizes: on
// synthetic waving grids (Bamboo2-sized 24,732 v x 400 f with twice its
// triangles; flag-sized 115 v x 300 f) and, once the sample module is merged,
// on the built-in samples. Targets: bamboo2 <= 2 s, flag and dove <= 0.02 s.
#include <benchmark/benchmark.h>

#include <cmath>

#include "segment/segmentation.h"
#if __has_include("sample/samples.h")
#include "sample/samples.h"
#define BL_HAVE_SAMPLES 1
#endif

namespace {

/// A w x h vertex grid made of `strips` separate strips (bamboo-like: many
/// components), each waving with its own phase.
synth::MeshAnimation waving_grid(int w, int h, int frames, int strips) {
    synth::MeshAnimation a;
    a.num_vertices = w * h;
    a.num_frames = frames;
    int strip_w = std::max(2, w / strips);
    for (int y = 0; y + 1 < h; ++y)
        for (int x = 0; x + 1 < w; ++x) {
            if ((x + 1) % strip_w == 0) continue;  // gap between strips
            int v = y * w + x;
            a.triangles.push_back({v, v + 1, v + w});
            a.triangles.push_back({v + 1, v + w + 1, v + w});
        }
    a.positions.resize(size_t(frames) * a.num_vertices * 3);
    for (int f = 0; f < frames; ++f)
        for (int v = 0; v < a.num_vertices; ++v) {
            int x = v % w, y = v / w, s = x / strip_w;
            float* p = a.frame(f) + size_t(v) * 3;
            float lift = float(y) / h;
            p[0] = float(x) + 2.0f * lift * std::sin(0.07f * f + 1.3f * s);
            p[1] = float(y);
            p[2] = 3.0f * lift * lift * std::sin(0.05f * f + 0.7f * s + 0.02f * y);
        }
    return a;
}

void BM_SegmentBamboo2Sized(benchmark::State& state) {
    synth::MeshAnimation a = waving_grid(108, 229, 400, 5);  // 24,732 vertices
    synth::Segmentation s;
    for (auto _ : state) s = synth::segment_animation(a);
    state.counters["vertices"] = a.num_vertices;
    state.counters["triangles"] = a.num_triangles();
    state.counters["segments"] = s.num_segments;
    state.counters["groups"] = s.num_groups;
    state.counters["samples"] = s.num_samples;
}
BENCHMARK(BM_SegmentBamboo2Sized)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SegmentFlagSized(benchmark::State& state) {
    synth::MeshAnimation a = waving_grid(23, 5, 300, 1);  // 115 vertices, 88 triangles
    synth::Segmentation s;
    for (auto _ : state) s = synth::segment_animation(a);
    state.counters["segments"] = s.num_segments;
    state.counters["groups"] = s.num_groups;
}
BENCHMARK(BM_SegmentFlagSized)->Unit(benchmark::kMillisecond)->UseRealTime();

#ifdef BL_HAVE_SAMPLES
void BM_SegmentSample(benchmark::State& state, const char* name) {
    synth::MeshAnimation a = synth::make_sample(name, {});
    synth::Segmentation s;
    for (auto _ : state) s = synth::segment_animation(a);
    state.counters["vertices"] = a.num_vertices;
    state.counters["triangles"] = a.num_triangles();
    state.counters["segments"] = s.num_segments;
    state.counters["groups"] = s.num_groups;
}
BENCHMARK_CAPTURE(BM_SegmentSample, flag, "flag")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SegmentSample, dove, "dove")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SegmentSample, bamboo1, "bamboo1")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SegmentSample, bamboo2, "bamboo2")->Unit(benchmark::kMillisecond)->UseRealTime();
#endif

}  // namespace
