// Source loading throughput. The paper's largest input (Bamboo2) as a PC2:
// 24,732 vertices x 400 frames = 119 MB. Target: memory-bandwidth speed.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "io/mesh_anim.h"

namespace {

namespace fs = std::filesystem;

// Writes (once) a deforming grid of about `vertices` x `frames` as OBJ + PC2.
std::string bench_source(int vertices, int frames) {
    fs::path dir = fs::temp_directory_path() / "backlot-bench";
    std::string prefix = (dir / ("grid_" + std::to_string(vertices) + "x" + std::to_string(frames))).string();
    if (fs::exists(prefix + ".pc2")) return prefix;
    fs::create_directories(dir);
    synth::MeshAnimation a;
    int w = int(std::sqrt(double(vertices)));
    int h = vertices / w;
    a.num_vertices = w * h;
    a.num_frames = frames;
    for (int y = 0; y + 1 < h; ++y)
        for (int x = 0; x + 1 < w; ++x) {
            int v = y * w + x;
            a.triangles.push_back({v, v + 1, v + w});
            a.triangles.push_back({v + 1, v + w + 1, v + w});
        }
    a.positions.resize(size_t(frames) * a.num_vertices * 3);
    for (int f = 0; f < frames; ++f)
        for (int v = 0; v < a.num_vertices; ++v) {
            float* p = a.frame(f) + size_t(v) * 3;
            p[0] = float(v % w);
            p[1] = float(v / w);
            p[2] = std::sin(0.05f * f + 0.01f * v);
        }
    synth::write_obj_pc2(prefix, a);
    return prefix;
}

void BM_ReadPc2(benchmark::State& state) {
    std::string prefix = bench_source(24732, 400);
    size_t bytes = fs::file_size(prefix + ".pc2");
    for (auto _ : state) {
        auto pc = synth::read_pc2(prefix + ".pc2");
        benchmark::DoNotOptimize(pc.positions.data());
    }
    state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(bytes));
}
BENCHMARK(BM_ReadPc2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LoadSourceObjPc2(benchmark::State& state) {
    std::string prefix = bench_source(24732, 400);
    size_t bytes = fs::file_size(prefix + ".pc2");
    for (auto _ : state) {
        auto anim = synth::load_source(prefix + ".obj");
        benchmark::DoNotOptimize(anim.positions.data());
    }
    state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(bytes));
}
BENCHMARK(BM_LoadSourceObjPc2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
