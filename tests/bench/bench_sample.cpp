// Generation time of the built-in samples at the paper's sizes (Table 1):
// flag 115 x 300, bamboo1 8,188 x 300, bamboo2 24,732 x 400, dove 215 x 20.
// Scene files build them on the fly (source = "sample:..."), so they must be quick.
#include <benchmark/benchmark.h>

#include "sample/samples.h"

namespace {

void BM_MakeSample(benchmark::State& state, const char* name) {
    int64_t vertices = 0, frames = 0;
    for (auto _ : state) {
        synth::MeshAnimation a = synth::make_sample(name);
        vertices = a.num_vertices;
        frames = a.num_frames;
        benchmark::DoNotOptimize(a.positions.data());
    }
    state.counters["vertices"] = double(vertices);
    state.counters["frames"] = double(frames);
}
BENCHMARK_CAPTURE(BM_MakeSample, flag, "flag")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_MakeSample, bamboo1, "bamboo1")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_MakeSample, bamboo2, "bamboo2")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_MakeSample, dove, "dove")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
