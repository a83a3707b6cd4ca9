// Scene stage: parsing the DESIGN.md example and placing many instances.
// Target (issue): 10,000 instances placed well under 0.1 s.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "scene/constraints.h"
#include "scene/placement.h"
#include "scene/scene_parser.h"

namespace {

synth::SceneDesc square_scene(int count, double half_side) {
    std::string h = std::to_string(half_side);
    std::string text =
        "version = 1\n[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n[[region]]\n"
        "template = \"flag\"\npolygon = [[-" +
        h + ", -" + h + "], [" + h + ", -" + h + "], [" + h + ", " + h + "], [-" + h + ", " + h +
        "]]\ncount = " + std::to_string(count) + "\n";
    return synth::take_scene_or_throw(synth::parse_scene_string(text, "bench.toml", "."));
}

// Footprint 0.8 m x 0.1 m (a small flag seen from above), random yaw; the
// square's side keeps the covered fraction of the ground near 2 %.
void BM_PlaceInstances(benchmark::State& state) {
    int n = static_cast<int>(state.range(0));
    synth::SceneDesc scene = square_scene(n, n >= 100000 ? 316 : 100);
    std::vector<synth::TemplateFootprint> fp = {{{-0.4, -0.05}, {0.4, 0.05}}};
    size_t placed = 0;
    for (auto _ : state) {
        synth::PlacementResult r = synth::place_scene_instances(scene, fp);
        placed = r.instances.size();
        benchmark::DoNotOptimize(r.instances.data());
    }
    state.counters["placed"] = static_cast<double>(placed);
    state.counters["per_instance_ns"] = benchmark::Counter(
        static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PlaceInstances)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

// A full region: how long placement takes to give up (bounded attempts).
void BM_PlaceOverfullRegion(benchmark::State& state) {
    synth::SceneDesc scene = square_scene(10000, 5);
    std::vector<synth::TemplateFootprint> fp = {{{-0.5, -0.5}, {0.5, 0.5}}};
    size_t placed = 0;
    for (auto _ : state) {
        synth::PlacementResult r = synth::place_scene_instances(scene, fp);
        placed = r.instances.size();
    }
    state.counters["placed"] = static_cast<double>(placed);
}
BENCHMARK(BM_PlaceOverfullRegion)->Unit(benchmark::kMillisecond);

// ĉ for 10,000 instances x 1,000 frames with 8 arrows (weights precomputed per instance).
void BM_ForceField(benchmark::State& state) {
    std::vector<synth::ForceDesc> forces(8);
    for (int k = 0; k < 8; ++k) {
        forces[k].position = {k * 5.0, 0, k % 3 * 7.0};
        forces[k].keys = {{{}, 0, {0.5, 0, 0}}, {{}, 500, {0, 0.1, 0.9}}, {{}, 1000, {-0.7, 0, 0}}};
    }
    synth::ForceField field(forces);
    std::vector<std::vector<double>> w(10000);
    for (int i = 0; i < 10000; ++i) field.weights({i % 100 * 0.5, 0, i / 100 * 0.5}, w[i]);
    std::vector<synth::Vec3d> arrows;
    for (auto _ : state) {
        double acc = 0;
        for (int f = 0; f < 1000; ++f) {
            field.arrows_at(f, arrows);
            for (int i = 0; i < 10000; ++i) acc += synth::ForceField::combine(w[i], arrows)[0];
        }
        benchmark::DoNotOptimize(acc);
    }
}
BENCHMARK(BM_ForceField)->Unit(benchmark::kMillisecond);

void BM_ParseDesignExample(benchmark::State& state) {
    std::filesystem::path path = std::filesystem::path(BL_TEST_DATA) / "scenes/meadow.toml";
    for (auto _ : state) benchmark::DoNotOptimize(synth::parse_scene_file(path).scene.templates.size());
}
BENCHMARK(BM_ParseDesignExample)->Unit(benchmark::kMicrosecond);

}  // namespace
