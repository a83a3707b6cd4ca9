// glTF morph-target baking: the real three.js Horse and a synthetic GLB of the
// paper's largest size (24,649 vertices, 30 morph targets, 31 keys).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/mesh_anim.h"

namespace {

namespace fs = std::filesystem;

template <typename T>
size_t append(std::vector<uint8_t>& bin, const std::vector<T>& values) {
    size_t offset = bin.size();
    bin.resize(offset + values.size() * sizeof(T));
    std::memcpy(bin.data() + offset, values.data(), values.size() * sizeof(T));
    return offset;
}

// Writes (once) a GLB: a w x w grid, K one-hot keyed morph targets, LINEAR.
std::string synthetic_glb(int w, int targets) {
    fs::path path = fs::temp_directory_path() / "backlot-bench" /
                    ("morph_" + std::to_string(w) + "x" + std::to_string(targets) + ".glb");
    if (fs::exists(path)) return path.string();
    fs::create_directories(path.parent_path());
    const int n = w * w, keys = targets + 1;
    std::vector<uint8_t> bin;
    std::string views, accessors;
    auto add = [&](size_t offset, size_t length, int ctype, int count, const char* type) {
        int i = accessors.empty() ? 0 : int(std::count(accessors.begin(), accessors.end(), '{'));
        views += std::string(views.empty() ? "" : ",") + "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) +
                 ",\"byteLength\":" + std::to_string(length) + "}";
        accessors += std::string(accessors.empty() ? "" : ",") + "{\"bufferView\":" + std::to_string(i) +
                     ",\"componentType\":" + std::to_string(ctype) + ",\"count\":" + std::to_string(count) +
                     ",\"type\":\"" + type + "\"}";
        return i;
    };
    std::vector<float> pos(size_t(n) * 3);
    for (int v = 0; v < n; ++v) {
        pos[v * 3] = float(v % w);
        pos[v * 3 + 1] = 0.0f;
        pos[v * 3 + 2] = float(v / w);
    }
    add(append(bin, pos), pos.size() * 4, 5126, n, "VEC3");
    std::vector<uint32_t> idx;
    for (int y = 0; y + 1 < w; ++y)
        for (int x = 0; x + 1 < w; ++x) {
            uint32_t v = uint32_t(y * w + x);
            idx.insert(idx.end(), {v, v + uint32_t(w), v + 1, v + 1, v + uint32_t(w), v + uint32_t(w) + 1});
        }
    add(append(bin, idx), idx.size() * 4, 5125, int(idx.size()), "SCALAR");
    std::string target_list;
    for (int k = 0; k < targets; ++k) {
        std::vector<float> d(size_t(n) * 3, 0.0f);
        for (int v = 0; v < n; ++v) d[v * 3 + 1] = std::sin(0.2f * k + 0.05f * float(v % w));
        int a = add(append(bin, d), d.size() * 4, 5126, n, "VEC3");
        target_list += std::string(k ? "," : "") + "{\"POSITION\":" + std::to_string(a) + "}";
    }
    std::vector<float> times(keys), weights(size_t(keys) * targets, 0.0f);
    for (int f = 0; f < keys; ++f) {
        times[f] = float(f) / 30.0f;
        if (f > 0) weights[size_t(f) * targets + f - 1] = 1.0f;
    }
    int t_in = add(append(bin, times), times.size() * 4, 5126, keys, "SCALAR");
    int w_out = add(append(bin, weights), weights.size() * 4, 5126, int(weights.size()), "SCALAR");
    std::string json =
        "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
        "\"nodes\":[{\"mesh\":0}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},"
        "\"indices\":1,\"targets\":[" +
        target_list +
        "]}]}],"
        "\"animations\":[{\"samplers\":[{\"input\":" +
        std::to_string(t_in) + ",\"output\":" + std::to_string(w_out) +
        "}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":"
        "\"weights\"}}]}],\"buffers\":[{\"byteLength\":" +
        std::to_string(bin.size()) +
        "}],"
        "\"bufferViews\":[" +
        views + "],\"accessors\":[" + accessors + "]}";
    while (json.size() % 4) json += ' ';
    while (bin.size() % 4) bin.push_back(0);
    auto u32 = [](std::ofstream& f, uint32_t x) { f.write(reinterpret_cast<const char*>(&x), 4); };
    std::ofstream f(path, std::ios::binary);
    f.write("glTF", 4);
    u32(f, 2);
    u32(f, uint32_t(12 + 8 + json.size() + 8 + bin.size()));
    u32(f, uint32_t(json.size()));
    u32(f, 0x4E4F534A);
    f.write(json.data(), std::streamsize(json.size()));
    u32(f, uint32_t(bin.size()));
    u32(f, 0x004E4942);
    f.write(reinterpret_cast<const char*>(bin.data()), std::streamsize(bin.size()));
    return path.string();
}

void bake(benchmark::State& state, const std::string& path, float fps) {
    synth::LoadOptions opt;
    opt.fps = fps;
    size_t coords = 0;
    for (auto _ : state) {
        auto anim = synth::read_gltf(path, opt);
        coords = anim.positions.size();
        benchmark::DoNotOptimize(anim.positions.data());
    }
    state.counters["vertex_frames/s"] =
        benchmark::Counter(double(coords / 3) * double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_ReadGltfHorse(benchmark::State& state) {
    // The shared data lies beside the checkout: <root>/../shared/data.
    fs::path horse = fs::path(BL_SHARED_DATA) / "gltf/Horse.glb";
    if (!fs::exists(horse)) {
        state.SkipWithError("shared data absent");
        return;
    }
    bake(state, horse.string(), 0.0f);
}

void BM_ReadGltfSynthetic(benchmark::State& state) { bake(state, synthetic_glb(157, 30), 0.0f); }
void BM_ReadGltfSynthetic60fps(benchmark::State& state) { bake(state, synthetic_glb(157, 30), 60.0f); }

BENCHMARK(BM_ReadGltfHorse)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadGltfSynthetic)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadGltfSynthetic60fps)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
