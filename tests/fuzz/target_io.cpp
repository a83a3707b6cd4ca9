// Targets of the source readers (bl_io).
#include <algorithm>
#include <cstdio>
#include <cstring>

#include "io/mesh_anim.h"
#include "targets.h"

namespace fuzz {

namespace fs = std::filesystem;

namespace {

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
int rest_size(int32_t points) { return points >= 3 && points <= 2000 ? points : 3; }

}  // namespace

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

}  // namespace fuzz
