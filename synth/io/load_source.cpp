// load_source: the SOURCE forms of the command-line contract, in one place.
#include <algorithm>
#include <cctype>
#include <cstdio>

#include "base/error.h"
#include "base/file_util.h"
#include "base/log.h"
#include "io/mesh_anim.h"
#include "io/name_pattern.h"

namespace synth {
namespace fs = std::filesystem;
namespace {

std::string lower_ext(const fs::path& p) {
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
    return e;
}

MeshAnimation from_obj(const ObjMesh& obj, const std::string& name) {
    for (const auto& w : obj.warnings) warn(w);
    MeshAnimation anim;
    anim.num_vertices = int(obj.positions.size() / 3);
    anim.triangles = obj.triangles;
    anim.corner_uvs = obj.corner_uvs;
    anim.parts = obj.parts;
    anim.source_name = name;
    return anim;
}

MeshAnimation rest_plus_cache(const fs::path& obj_path, const fs::path& cache_path) {
    ObjMesh obj = read_obj(obj_path);
    int n = int(obj.positions.size() / 3);
    std::string ext = lower_ext(cache_path);
    PointCache pc;
    if (ext == ".pc2")
        pc = read_pc2(cache_path);
    else if (ext == ".mdd")
        pc = read_mdd(cache_path, n);
    else
        fail(Exit::usage, {cache_path.string()}, "unknown point cache format \"", ext, "\" (expected .pc2 or .mdd)");
    if (pc.num_points != n)
        fail(Exit::data, {cache_path.string()}, "cache has ", pc.num_points, " points but the rest mesh ",
             obj_path.filename().string(), " has ", n, " vertices");
    MeshAnimation anim = from_obj(obj, obj_path.string());
    anim.num_frames = pc.num_frames;
    anim.positions = std::move(pc.positions);
    // PC2 stores no frame rate; MDD stores sample times.
    anim.fps = (ext == ".mdd" && pc.sample_rate > 0) ? pc.sample_rate : 24.0f;
    return anim;
}

bool numbered_siblings(const fs::path& obj) {
    auto mine = split_numbered_obj(obj.filename().string());
    if (!mine) return false;
    std::error_code ec;
    int count = 0;
    fs::path dir = obj.parent_path().empty() ? fs::path(".") : obj.parent_path();
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        auto other = split_numbered_obj(e.path().filename().string());
        if (other && other->prefix == mine->prefix && other->digits.size() == mine->digits.size()) ++count;
        if (count > 1) return true;
    }
    return false;
}

}  // namespace

fs::path metadata_path_for(const fs::path& source) {
    std::error_code ec;
    if (fs::is_directory(source, ec)) return source / (source.filename().string() + ".meta.csv");
    std::string name = source.filename().string();
    // Sequences: drop the frame-number token and the separator before it.
    std::string stem = strip_frame_token(name);
    if (stem == name) stem = source.stem().string();
    if (stem.empty()) stem = source.stem().string();
    return source.parent_path() / (stem + ".meta.csv");
}

MeshAnimation load_source(const std::string& source, const LoadOptions& opt) {
    fs::path path(source);
    std::error_code ec;
    MeshAnimation anim;
    std::string ext = lower_ext(path);
    bool pattern = source.find('%') != std::string::npos || source.find('#') != std::string::npos;

    bool sequence = false;
    if (fs::is_directory(path, ec) || pattern) {
        sequence = true;
        anim = read_obj_sequence(source);
    } else if (ext == ".gltf" || ext == ".glb") {
        anim = read_gltf(path, opt);
    } else if (ext == ".obj") {
        file_size_checked(path);  // missing rest mesh -> exit 66
        fs::path pc2 = fs::path(path).replace_extension(".pc2");
        fs::path mdd = fs::path(path).replace_extension(".mdd");
        if (!opt.cache.empty()) {
            file_size_checked(opt.cache);
            anim = rest_plus_cache(path, opt.cache);
        } else if (fs::exists(pc2, ec)) {
            anim = rest_plus_cache(path, pc2);
        } else if (fs::exists(mdd, ec)) {
            anim = rest_plus_cache(path, mdd);
        } else if (numbered_siblings(path)) {
            sequence = true;
            anim = read_obj_sequence(source);
        } else {
            ObjMesh obj = read_obj(path);
            warn(source, ": no point cache beside it (", pc2.filename().string(), "); loading a static 1-frame mesh");
            anim = from_obj(obj, source);
            anim.num_frames = 1;
            anim.positions = std::move(obj.positions);
        }
    } else if (ext == ".pc2" || ext == ".mdd") {
        fs::path obj = fs::path(path).replace_extension(".obj");
        file_size_checked(path);
        if (!fs::exists(obj, ec))
            fail(Exit::no_input, {obj.string()}, "a point cache needs its rest mesh beside it (",
                 obj.filename().string(), ")");
        anim = rest_plus_cache(obj, path);
    } else {
        file_size_checked(path);
        fail(Exit::data, {source}, "unknown source format \"", ext,
             "\" (expected .obj with .pc2/.mdd, a numbered .obj sequence or folder, .gltf or .glb)");
    }
    if (opt.fps > 0 && ext != ".gltf" && ext != ".glb") anim.fps = opt.fps;
    anim.source_name = source;

    if (opt.read_metadata) {
        // A plain file's sidecar keeps its whole stem ("bamboo1.meta.csv"); only
        // sequences drop their frame number.
        fs::path meta =
            sequence ? metadata_path_for(source) : path.parent_path() / (path.stem().string() + ".meta.csv");
        if (fs::exists(meta, ec)) anim.metadata = read_metadata_csv(meta, anim.num_frames);
    }
    anim.validate();
    return anim;
}

void write_obj_pc2(const std::string& prefix, const MeshAnimation& anim) {
    write_obj(prefix + ".obj", anim, 0);
    write_pc2(prefix + ".pc2", anim);
    if (anim.has_metadata()) write_metadata_csv(prefix + ".meta.csv", anim.metadata);
}

void write_obj_sequence(const std::string& pattern, const MeshAnimation& anim) {
    if (std::count(pattern.begin(), pattern.end(), '%') != 1 ||
        pattern.find('d', pattern.find('%')) == std::string::npos)
        fail(Exit::usage, {pattern}, "expected a printf pattern with one integer field, such as x.%04d.obj");
    std::vector<char> buf(pattern.size() + 32);
    for (int f = 0; f < anim.num_frames; ++f) {
        std::snprintf(buf.data(), buf.size(), pattern.c_str(), f);
        write_obj(buf.data(), anim, f);
    }
    if (anim.has_metadata()) write_metadata_csv(metadata_path_for(pattern), anim.metadata);
}

}  // namespace synth
