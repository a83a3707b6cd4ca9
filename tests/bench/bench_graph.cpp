// Motion analysis at the paper's Table 1 sizes (dove 215 v × 20 f, flag 115 × 300,
// bamboo1 8,188 × 300, bamboo2 24,732 × 400) on synthetic meshes with random
// smooth motion. Targets (DESIGN.md): the whole analysis ≤ 0.05 s for dove and
// flag, ≤ 2 s for bamboo1, ≤ 5 s for bamboo2, segmentation included.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "analysis/analysis.h"
#include "base/log.h"
#include "graph/motion_graph.h"
#include "sample/samples.h"

namespace {

namespace fs = std::filesystem;

// The synthetic sources have no metadata: keep that warning out of the tables.
const bool g_quiet = [] {
    synth::set_log_level(synth::LogLevel::quiet);
    return true;
}();

struct Size {
    const char* name;
    int vertices, frames;
};
constexpr Size SIZES[] = {{"dove", 215, 20}, {"flag", 115, 300}, {"bamboo1", 8188, 300}, {"bamboo2", 24732, 400}};

// A grid of exactly `vertices` vertices (rows of w, the last one partial and
// not triangulated) swaying with a few sinusoids whose phases vary smoothly
// over the grid: smooth in time and space, different in every region.
const synth::MeshAnimation& bench_mesh(int index) {
    static synth::MeshAnimation cache[std::size(SIZES)];
    synth::MeshAnimation& a = cache[index];
    if (a.num_vertices) return a;
    const Size& s = SIZES[index];
    int w = std::max(2, int(std::sqrt(double(s.vertices))));
    a.num_vertices = s.vertices;
    a.num_frames = s.frames;
    a.source_name = s.name;
    for (int y = 0; (y + 2) * w <= s.vertices; ++y)
        for (int x = 0; x + 1 < w; ++x) {
            int v = y * w + x;
            a.triangles.push_back({v, v + 1, v + w});
            a.triangles.push_back({v + 1, v + w + 1, v + w});
        }
    std::mt19937 rng(12345 + index);
    std::uniform_real_distribution<double> U(0, 1);
    double omega[3], kx[3], ky[3], amp[3];
    for (int k = 0; k < 3; ++k)
        omega[k] = 0.05 + 0.3 * U(rng), kx[k] = 3 * U(rng), ky[k] = 3 * U(rng), amp[k] = 0.1 + 0.3 * U(rng);
    a.positions.resize(size_t(s.frames) * s.vertices * 3);
    for (int f = 0; f < s.frames; ++f)
        for (int v = 0; v < s.vertices; ++v) {
            double u = double(v % w) / w, t = double(v / w) / w;
            double dz = 0, dx = 0;
            for (int k = 0; k < 3; ++k) {
                double ph = omega[k] * f + kx[k] * u + ky[k] * t;
                dz += amp[k] * t * std::sin(ph);
                dx += 0.3 * amp[k] * t * std::cos(1.3 * ph);
            }
            float* p = a.frame(f) + size_t(v) * 3;
            p[0] = float(u + dx);
            p[1] = float(t);
            p[2] = float(dz);
        }
    return a;
}

// The built-in samples at their paper sizes (generated once).
const synth::MeshAnimation& sample_mesh(int index) {
    static synth::MeshAnimation cache[std::size(SIZES)];
    synth::MeshAnimation& a = cache[index];
    if (!a.num_vertices) a = synth::make_sample(SIZES[index].name);
    return a;
}

// Three groups by height, as a segmentation of a plant or a flag would give.
std::vector<int32_t> bench_groups(const synth::MeshAnimation& a) {
    std::vector<int32_t> g(a.num_vertices);
    for (int v = 0; v < a.num_vertices; ++v) g[v] = std::min(2, int(3LL * v / a.num_vertices));
    return g;
}

void BM_GraphLayers(benchmark::State& state) {
    const auto& a = bench_mesh(int(state.range(0)));
    auto groups = bench_groups(a);
    state.SetLabel(SIZES[state.range(0)].name);
    int transitions = 0;
    for (auto _ : state) {
        synth::MotionGraph whole;
        auto layers = synth::build_layers(a, groups, 3, synth::GraphOptions{}, &whole);
        transitions = whole.stats.transitions;
        for (const auto& l : layers) transitions += l.stats.transitions;
        benchmark::DoNotOptimize(layers.data());
    }
    state.counters["transitions"] = transitions;
}
BENCHMARK(BM_GraphLayers)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Analyze(benchmark::State& state) {
    const auto& a = bench_mesh(int(state.range(0)));
    state.SetLabel(SIZES[state.range(0)].name);
    double seg = 0, graphs = 0;
    int groups = 0;
    for (auto _ : state) {
        synth::Analysis r = synth::analyze(a, synth::AnalysisOptions{});
        seg = r.seconds.segmentation;
        graphs = r.seconds.graphs;
        groups = r.num_groups();
        benchmark::DoNotOptimize(r.layers.data());
    }
    state.counters["segmentation_s"] = seg;
    state.counters["graphs_s"] = graphs;
    state.counters["groups"] = groups;
}
BENCHMARK(BM_Analyze)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

// A repeated analysis reads the cache instead (the ≥ 10× claim).
void BM_AnalyzeCacheHit(benchmark::State& state) {
    const auto& a = bench_mesh(int(state.range(0)));
    state.SetLabel(SIZES[state.range(0)].name);
    fs::path cache =
        fs::temp_directory_path() / "backlot-bench" / (std::string(SIZES[state.range(0)].name) + ".analysis");
    fs::create_directories(cache.parent_path());
    fs::remove(cache);
    synth::analyze(a, synth::AnalysisOptions{}, cache);
    for (auto _ : state) {
        synth::Analysis r = synth::analyze(a, synth::AnalysisOptions{}, cache);
        if (r.cache != synth::CacheStatus::hit) state.SkipWithError("cache not hit");
        benchmark::DoNotOptimize(r.layers.data());
    }
    state.counters["cache_bytes"] = double(fs::file_size(cache));
}
BENCHMARK(BM_AnalyzeCacheHit)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole analysis of the built-in samples (dove, flag, bamboo1, bamboo2).
void BM_AnalyzeSample(benchmark::State& state) {
    const auto& a = sample_mesh(int(state.range(0)));
    state.SetLabel(SIZES[state.range(0)].name);
    double seg = 0, graphs = 0;
    int groups = 0, transitions = 0;
    for (auto _ : state) {
        synth::Analysis r = synth::analyze(a, synth::AnalysisOptions{});
        seg = r.seconds.segmentation;
        graphs = r.seconds.graphs;
        groups = r.num_groups();
        transitions = 0;
        for (const auto& l : r.layers) transitions += l.stats.transitions;
        benchmark::DoNotOptimize(r.layers.data());
    }
    state.counters["segmentation_s"] = seg;
    state.counters["graphs_s"] = graphs;
    state.counters["groups"] = groups;
    state.counters["transitions"] = transitions;
}
BENCHMARK(BM_AnalyzeSample)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
