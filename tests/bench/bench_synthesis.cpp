// Motion synthesis throughput (DESIGN.md targets): per instance per 1,000
// output frames ≤ 5 ms (dove 20 f, flag 300 f), ≤ 20 ms (bamboo1 300 f),
// ≤ 30 ms (bamboo2 400 f); 10,000 instances × 1,000 frames ≤ 10 s on 2 cores;
// plan ≤ 100 MB. BM_SynthesizeSample* time the built-in samples as the
// pipeline analyses them (DESIGN.md's table); BM_SynthesizeInstance and
// BM_SynthesizeScene10k time synthetic layers (3 groups, 3–6 random
// transitions per node: ten to thirty times denser than the samples' graphs).
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "base/parallel.h"
#include "pipeline/pipeline.h"
#include "synthesis/plan.h"
#include "synthesis/synthesis.h"

namespace {

using namespace synth;
using Method = SynthesisOptions::Method;

struct Model {
    const char* name;
    int vertices;
    int frames;
};
constexpr Model MODELS[] = {{"dove", 215, 20}, {"flag", 115, 300}, {"bamboo1", 8188, 300}, {"bamboo2", 24732, 400}};

struct BenchTemplate {
    MeshAnimation anim;
    std::vector<TemplateMotion> tms;
};

Layer random_layer(int F, uint64_t seed, std::vector<int32_t> verts) {
    Layer L;
    L.num_frames = F;
    L.out.resize(size_t(F));
    L.loops = true;
    L.frame_step_cost = 1.0f;
    L.vertices = std::move(verts);
    uint64_t x = seed;
    auto rnd = [&] {
        x = x * 6364136223846793005ull + 1442695040888963407ull;
        return uint32_t(x >> 33);
    };
    for (int p = 0; p < F; ++p) {
        L.out[size_t(p)].push_back({(p + 1) % F, p + 1 < F ? 0.0f : 0.8f, p + 1 < F ? 0 : 4});
        int k = 3 + int(rnd() % 4);
        for (int e = 0; e < k && F > 4; ++e) {
            int q = int(rnd() % uint32_t(F));
            if (q == p + 1 || q == p) continue;
            L.out[size_t(p)].push_back({q, 0.5f + float(rnd() % 1000) / 400.0f, 4});
        }
    }
    return L;
}

// A template of the model's size; positions only when `with_positions` (evaluation).
std::unique_ptr<BenchTemplate> make_template(const Model& m, bool with_positions) {
    auto b = std::make_unique<BenchTemplate>();
    MeshAnimation& a = b->anim;
    a.num_vertices = m.vertices;
    a.num_frames = m.frames;
    for (int f = 0; f < m.frames; ++f) {
        float ang = 4.0f * 3.14159265f * float(f) / float(m.frames);
        a.metadata.push_back({0.6f * std::cos(ang), 0.0f, 0.6f * std::sin(ang)});
    }
    int w = std::max(2, int(std::sqrt(double(m.vertices))));
    if (with_positions) {
        a.positions.resize(size_t(m.frames) * m.vertices * 3);
        for (int f = 0; f < m.frames; ++f)
            for (int v = 0; v < m.vertices; ++v) {
                float* p = a.frame(f) + size_t(v) * 3;
                p[0] = float(v % w);
                p[1] = float(v / w);
                p[2] = std::sin(0.05f * float(f) + 0.01f * float(v));
            }
        for (int y = 0; y + 1 < m.vertices / w; ++y)
            for (int x = 0; x + 1 < w; ++x) {
                int v = y * w + x;
                a.triangles.push_back({v, v + 1, v + w});
                a.triangles.push_back({v + 1, v + w + 1, v + w});
            }
    }
    TemplateMotion tm;
    tm.anim = &a;
    const int S = 3;
    std::vector<std::vector<int32_t>> verts(S);
    std::vector<int32_t> all;
    for (int v = 0; v < m.vertices; ++v) {
        int g = std::min(S - 1, (v % w) * S / w);
        tm.group_of_vertex.push_back(g);
        verts[size_t(g)].push_back(v);
        all.push_back(v);
    }
    for (int g = 0; g < S; ++g) tm.layers.push_back(random_layer(m.frames, 11 + uint64_t(g), verts[size_t(g)]));
    tm.whole = random_layer(m.frames, 99, all);
    b->tms.push_back(std::move(tm));
    return b;
}

std::vector<InstanceRequest> requests(int n, int frames) {
    std::vector<InstanceRequest> r(static_cast<size_t>(n));
    int side = int(std::ceil(std::sqrt(double(n))));
    for (int i = 0; i < n; ++i) {
        r[size_t(i)].ground_xz = {2.0f * float(i % side), 2.0f * float(i / side)};
        for (int t = 0; t < frames; ++t) {
            float s = float(t) / float(frames);
            r[size_t(i)].target.push_back({0.8f * (1 - s), 0.0f, 0.5f * s});
        }
        r[size_t(i)].seed = uint64_t(i) + 1;
    }
    return r;
}

// One instance, 1,000 output frames, single thread.
void BM_SynthesizeInstance(benchmark::State& state) {
    const Model& m = MODELS[state.range(0)];
    Method method = Method(state.range(1));
    auto b = make_template(m, false);
    auto req = requests(1, 1000);
    SynthesisOptions o;
    o.frames = 1000;
    o.method = method;
    set_thread_count(1);
    size_t pieces = 0;
    for (auto _ : state) {
        Plan p = synthesize(b->tms, req, o);
        pieces = p.num_pieces();
        benchmark::DoNotOptimize(p.instances.data());
    }
    set_thread_count(0);
    state.SetLabel(std::string(m.name) + (method == Method::layered ? " layered" : " traditional"));
    state.counters["pieces"] = double(pieces);
}
BENCHMARK(BM_SynthesizeInstance)->ArgsProduct({{0, 1, 2, 3}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();

// A whole scene synthesized at state.range(0) threads: the encoded plan's
// size and the neighbour re-syntheses reported.
void time_scene(benchmark::State& state, const std::vector<TemplateMotion>& tms,
                const std::vector<InstanceRequest>& req, const SynthesisOptions& o) {
    set_thread_count(int(state.range(0)));
    size_t bytes = 0;
    int redone = 0;
    for (auto _ : state) {
        Plan p = synthesize(tms, req, o);
        bytes = encode_plan(p).size();
        redone = 0;
        for (auto& ip : p.instances) redone += ip.resyntheses;
        benchmark::DoNotOptimize(p.instances.data());
    }
    set_thread_count(0);
    state.counters["plan_MB"] = double(bytes) / 1e6;
    state.counters["resyntheses"] = redone;
}

// 10,000 flag instances × 1,000 frames at 2 threads; plan size reported.
void BM_SynthesizeScene10k(benchmark::State& state) {
    auto b = make_template(MODELS[1], false);
    SynthesisOptions o;
    o.frames = 1000;
    time_scene(state, b->tms, requests(10000, 1000), o);
}
BENCHMARK(BM_SynthesizeScene10k)
    ->Arg(2)
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

// A built-in sample as `backlot-synth run` prepares it (analysed, placed,
// targets from a wind that turns by 135°), `count` stationary instances ×
// 1,000 frames; prepared once per (sample, count) and kept.
const PreparedScene& sample_scene(const std::string& sample, int count) {
    static std::map<std::pair<std::string, int>, std::unique_ptr<PreparedScene>> scenes;
    auto& ps = scenes[{sample, count}];
    if (ps) return *ps;
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("bl_bench_" + sample + "_" + std::to_string(count));
    fs::create_directories(dir);
    const float half = 1.5f * std::sqrt(float(count)) + 4.0f;  // about 9 m² per instance
    std::ofstream(dir / "s.toml")
        << "version = 1\n[scene]\nname = \"bench\"\nframes = 1000\nseed = 7\n"
        << "[[template]]\nname = \"t\"\nsource = \"sample:" << sample
        << "\"\nkind = \"stationary\"\n[[region]]\ntemplate = \"t\"\npolygon = [[" << -half << ", " << -half << "], ["
        << half << ", " << -half << "], [" << half << ", " << half << "], [" << -half << ", " << half
        << "]]\ncount = " << count
        << "\n[[force]]\nposition = [0, 0, 0]\nkeys = [ { frame = 0, arrow = [0.9, 0, 0] },"
           " { frame = 499, arrow = [0, 0, 0.8] }, { frame = 999, arrow = [-0.5, 0, 0.5] } ]\n"
        << "[output]\nfolder = \"" << (dir / "out").string() << "\"\n";
    ps = prepare_scene(dir / "s.toml");
    fs::remove_all(dir);
    return *ps;
}

const char* const SAMPLES[] = {"dove", "flag", "bamboo1", "bamboo2"};

// Built-in sample instances × 1,000 frames, single thread, the per-template
// preparation (blend fits, seam couplings) inside the timing: 1 instance is
// Table 1's figure; (16 instances − 1) / 15 is the cost of one more instance.
void BM_SynthesizeSample(benchmark::State& state) {
    const std::string sample = SAMPLES[state.range(0)];
    const PreparedScene& ps = sample_scene(sample, int(state.range(2)));
    SynthesisOptions o = ps.options;
    o.method = Method(state.range(1));
    set_thread_count(1);
    size_t pieces = 0;
    for (auto _ : state) {
        Plan p = synthesize(ps.motions, ps.requests, o);
        pieces = p.num_pieces();
        benchmark::DoNotOptimize(p.instances.data());
    }
    set_thread_count(0);
    state.SetLabel(sample + (o.method == Method::layered ? " layered" : " traditional"));
    state.counters["instances"] = double(ps.requests.size());
    state.counters["groups"] = double(o.method == Method::layered ? ps.motions[0].layers.size() : 1);
    state.counters["pieces"] = double(pieces);
}
BENCHMARK(BM_SynthesizeSample)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1}, {1, 16}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// 10,000 built-in flags × 1,000 frames at 2 threads (layered); plan size reported.
void BM_SynthesizeSampleScene10k(benchmark::State& state) {
    const PreparedScene& ps = sample_scene("flag", 10000);
    time_scene(state, ps.motions, ps.requests, ps.options);
    state.counters["instances"] = double(ps.requests.size());
}
BENCHMARK(BM_SynthesizeSampleScene10k)
    ->Arg(2)
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

// Interactive edit: 10 % of 1,000 instances get a changed wind over 100 frames.
void BM_Incremental(benchmark::State& state) {
    bool incremental = state.range(0) != 0;
    auto b = make_template(MODELS[1], false);
    auto req = requests(1000, 1000);
    SynthesisOptions o;
    o.frames = 1000;
    set_thread_count(1);
    Plan before = synthesize(b->tms, req, o);
    for (size_t i = 0; i < req.size(); i += 10)
        for (int t = 500; t < 600; ++t) req[i].target[size_t(t)] = {0.0f, 0.0f, -0.7f};
    double e = 0;
    for (auto _ : state) {
        Plan p = synthesize(b->tms, req, o, incremental ? &before : nullptr);
        e = 0;
        for (auto& ip : p.instances) e += ip.energy;
        benchmark::DoNotOptimize(p.instances.data());
    }
    set_thread_count(0);
    state.SetLabel(incremental ? "from previous plan" : "from scratch");
    state.counters["mean_E"] = e / double(req.size());
}
BENCHMARK(BM_Incremental)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// Evaluating one instance's vertex positions for one frame (the renderer's per-frame work).
void BM_EvaluateFrame(benchmark::State& state) {
    const Model& m = MODELS[state.range(0)];
    auto b = make_template(m, true);
    auto req = requests(16, 240);
    SynthesisOptions o;
    o.frames = 240;
    Plan p = synthesize(b->tms, req, o);
    PlanEvaluator ev(b->tms, p);
    std::vector<float> x(size_t(m.vertices) * 3);
    int t = 0;
    for (auto _ : state) {
        ev.evaluate(t % 16, float(t % 240) + 0.5f, x.data());
        benchmark::DoNotOptimize(x.data());
        ++t;
    }
    state.SetLabel(m.name);
    state.SetItemsProcessed(int64_t(state.iterations()) * m.vertices);
}
BENCHMARK(BM_EvaluateFrame)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);

}  // namespace
