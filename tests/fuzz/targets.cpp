#include "targets.h"

#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <stdexcept>
#include <string_view>

#include "analysis/analysis.h"
#include "base/error.h"
#include "base/log.h"
#include "base/parallel.h"
#include "image/image_io.h"
#include "io/mesh_anim.h"
#include "scene/scene_parser.h"
#include "synthesis/plan.h"
#include "world/texture.h"

namespace fuzz {
namespace {

namespace fs = std::filesystem;

/// A private folder per process, emptied before every input.
const fs::path& work_dir() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("bl_fuzz." + std::to_string(::getpid()));
        fs::create_directories(d);
        synth::set_log_level(synth::LogLevel::quiet);
        synth::set_thread_count(1);
        return d;
    }();
    return dir;
}

fs::path fresh_dir() {
    const fs::path& d = work_dir();
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec)) fs::remove_all(e.path(), ec);
    return d;
}

void write_bytes(const fs::path& path, std::string_view bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
}

/// A rest mesh of `n` vertices (a fan of triangles when n >= 3) for caches.
void write_rest_obj(const fs::path& path, int n) {
    std::string obj;
    for (int i = 0; i < n; ++i) obj += "v " + std::to_string(i % 7) + " " + std::to_string(i / 7) + " 0\n";
    for (int i = 1; i + 1 < n; ++i) obj += "f 1 " + std::to_string(i + 1) + " " + std::to_string(i + 2) + "\n";
    write_bytes(path, obj);
}

int32_t le32(std::string_view b, size_t at) {
    if (b.size() < at + 4) return 0;
    int32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return v;
}
int32_t be32(std::string_view b, size_t at) {
    if (b.size() < at + 4) return 0;
    const auto* p = reinterpret_cast<const uint8_t*>(b.data() + at);
    return int32_t((uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3]);
}

/// Points of a cache header, as a rest-mesh size the harness can afford.
int rest_size(int32_t points) { return points >= 3 && points <= 20000 ? points : 3; }

void obj(std::string_view in) {
    fs::path p = fresh_dir() / "in.obj";
    write_bytes(p, in);
    synth::read_obj(p);
}

void pc2(std::string_view in) {
    fs::path d = fresh_dir();
    write_bytes(d / "in.pc2", in);
    write_rest_obj(d / "in.obj", rest_size(le32(in, 16)));
    synth::load_source((d / "in.obj").string());
}

void mdd(std::string_view in) {
    fs::path d = fresh_dir();
    write_bytes(d / "in.mdd", in);
    write_rest_obj(d / "in.obj", rest_size(be32(in, 4)));
    synth::load_source((d / "in.mdd").string());
}

/// Up to 16 frames separated by lines "#---"; a first line "pattern: NAME"
/// names the source (a printf or #### pattern, or one numbered file).
void obj_sequence(std::string_view in) {
    fs::path d = fresh_dir() / "seq";
    fs::create_directories(d);
    std::string pattern = "s_%03d.obj";
    if (in.rfind("pattern: ", 0) == 0) {
        size_t nl = in.find('\n');
        pattern = std::string(in.substr(9, nl == std::string_view::npos ? std::string_view::npos : nl - 9));
        std::replace(pattern.begin(), pattern.end(), '/', '_');
        pattern.erase(std::remove(pattern.begin(), pattern.end(), '\0'), pattern.end());
        if (pattern.empty() || pattern.size() > 200) pattern = "s_%03d.obj";  // a file name must fit NAME_MAX
        in = nl == std::string_view::npos ? std::string_view() : in.substr(nl + 1);
    }
    int frame = 0;
    size_t start = 0;
    while (frame < 16) {
        size_t sep = in.find("\n#---\n", start);
        std::string_view part = in.substr(start, sep == std::string_view::npos ? std::string_view::npos : sep - start);
        char name[32];
        std::snprintf(name, sizeof name, "s_%03d.obj", frame++);
        write_bytes(d / name, part);
        if (sep == std::string_view::npos) break;
        start = sep + 6;
    }
    synth::LoadOptions opt;
    synth::load_source((d / pattern).string(), opt);
}

void gltf(std::string_view in) {
    bool binary = in.size() >= 4 && in.substr(0, 4) == "glTF";
    fs::path p = fresh_dir() / (binary ? "in.glb" : "in.gltf");
    write_bytes(p, in);
    synth::read_gltf(p, synth::LoadOptions{});
}

void metadata(std::string_view in) {
    fs::path p = fresh_dir() / "in.meta.csv";
    write_bytes(p, in);
    synth::read_metadata_csv(p, 300);
}

void scene(std::string_view in) {
    fs::path d = fresh_dir();
    auto result = synth::parse_scene_string(in, "fuzz.toml", d);
    if (result.ok()) synth::take_scene_or_throw(std::move(result));
}

void plan(std::string_view in) { synth::decode_plan(std::string(in), "fuzz.plan"); }

/// The key is taken from the header so that the payload parser is reached.
void analysis_cache(std::string_view in) {
    std::string key = "0000000000000000";
    if (in.size() >= 24) {
        uint64_t k;
        std::memcpy(&k, in.data() + 16, 8);
        char hex[17];
        std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(k));
        key = hex;
    }
    synth::Analysis a;
    std::string why;
    bool stale = false;
    synth::decode_analysis(std::string(in), key, a, why, stale);
}

/// EXR (by magic) through the environment-map reader, else PNG/JPEG.
void texture(std::string_view in) {
    if (in.size() >= 4 && std::memcmp(in.data(), "\x76\x2f\x31\x01", 4) == 0) {
        fs::path p = fresh_dir() / "in.exr";
        write_bytes(p, in);
        render::read_exr_rgb(p, int64_t(1) << 22);
    } else {
        render::decode_texture(reinterpret_cast<const uint8_t*>(in.data()), in.size(), "fuzz.png");
    }
}

using Fn = void (*)(std::string_view);
const std::vector<std::pair<std::string, Fn>>& table() {
    static const std::vector<std::pair<std::string, Fn>> t = {
        {"obj", obj},           {"pc2", pc2},   {"mdd", mdd},   {"obj_sequence", obj_sequence},
        {"gltf", gltf},         {"metadata", metadata},         {"scene", scene},
        {"plan", plan},         {"analysis_cache", analysis_cache}, {"texture", texture},
    };
    return t;
}

}  // namespace

const std::vector<std::string>& target_names() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> n;
        for (const auto& [name, fn] : table()) n.push_back(name);
        return n;
    }();
    return names;
}

Outcome run_target(const std::string& name, const uint8_t* data, size_t size, std::string* what) {
    Fn fn = nullptr;
    for (const auto& [n, f] : table())
        if (n == name) fn = f;
    if (!fn) throw std::invalid_argument("unknown fuzz target " + name);
    std::string_view in(reinterpret_cast<const char*>(data), size);
    try {
        fn(in);
        return Outcome::accepted;
    } catch (const synth::Error& e) {
        if (what) *what = e.describe();
        return e.code() == synth::Exit::internal ? Outcome::bug : Outcome::rejected;
    } catch (const std::exception& e) {
        if (what) *what = std::string("uncaught exception: ") + e.what();
        return Outcome::bug;
    }
}

}  // namespace fuzz
