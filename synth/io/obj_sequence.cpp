// Numbered OBJ sequences: "x.####.obj", printf patterns "x_%03d.obj", or a
// folder of numbered files. Every frame must match frame 0's topology.
#include <algorithm>
#include <exception>
#include <map>

#include "base/error.h"
#include "base/log.h"
#include "base/parallel.h"
#include "io/mesh_anim.h"
#include "io/name_pattern.h"

namespace synth {
namespace fs = std::filesystem;
namespace {

struct SequenceSpec {
    fs::path dir;
    std::string prefix, suffix;
    int width = 0;  ///< exact digit count, 0 = any
};

// Split "x_%03d.obj" / "x.####.obj" into prefix, width, suffix.
std::optional<SequenceSpec> parse_pattern(const std::string& pattern) {
    fs::path p(pattern);
    std::string name = p.filename().string();
    SequenceSpec spec;
    spec.dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
    if (auto field = split_printf(name)) {
        if (field->width_too_big)
            fail(Exit::usage, {pattern}, "frame-number field is wider than ", MAX_FRAME_DIGITS,
                 " digits (expected a pattern such as x_%04d.obj)");
        spec.prefix = field->prefix;
        spec.suffix = field->suffix;
        spec.width = field->width;
        return spec;
    }
    size_t h = name.find('#');
    if (h != std::string::npos) {
        size_t e = name.find_first_not_of('#', h);
        spec.prefix = name.substr(0, h);
        spec.suffix = e == std::string::npos ? "" : name.substr(e);
        spec.width = static_cast<int>((e == std::string::npos ? name.size() : e) - h);
        if (spec.width > MAX_FRAME_DIGITS)
            fail(Exit::usage, {pattern}, "frame-number field is wider than ", MAX_FRAME_DIGITS,
                 " digits (expected a pattern such as x.####.obj)");
        return spec;
    }
    return std::nullopt;
}

// Frame numbers of files in spec.dir matching prefix + digits + suffix.
std::map<long, fs::path> list_frames(const SequenceSpec& spec) {
    std::map<long, fs::path> frames;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(spec.dir, ec)) {
        if (!entry.is_regular_file()) continue;
        std::string name = entry.path().filename().string();
        if (name.size() <= spec.prefix.size() + spec.suffix.size()) continue;
        if (name.compare(0, spec.prefix.size(), spec.prefix) != 0) continue;
        if (name.compare(name.size() - spec.suffix.size(), spec.suffix.size(), spec.suffix) != 0) continue;
        std::string digits = name.substr(spec.prefix.size(), name.size() - spec.prefix.size() - spec.suffix.size());
        if (digits.empty() || digits.size() > size_t(MAX_FRAME_DIGITS) ||
            !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
            continue;
        if (spec.width && int(digits.size()) != spec.width) continue;
        long number = 0;
        for (char c : digits) number = number * 10 + (c - '0');  // at most 9 digits: fits
        frames[number] = entry.path();
    }
    return frames;
}

// A folder: find the one numbered-name pattern its .obj files follow.
SequenceSpec spec_for_folder(const fs::path& dir) {
    std::map<std::tuple<std::string, std::string, int>, int> counts;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
        if (!entry.is_regular_file()) continue;
        auto m = split_numbered_obj(entry.path().filename().string());
        if (m && int(m->digits.size()) <= MAX_FRAME_DIGITS) ++counts[{m->prefix, m->suffix, int(m->digits.size())}];
    }
    if (counts.empty()) fail(Exit::no_input, {dir.string()}, "folder holds no numbered .obj files");
    auto best = std::max_element(counts.begin(), counts.end(),
                                 [](const auto& a, const auto& b) { return a.second < b.second; });
    if (counts.size() > 1)
        warn(dir.string(), ": several numbered patterns; using \"", std::get<0>(best->first), "<",
             std::get<2>(best->first), " digits>", std::get<1>(best->first), "\"");
    return {dir, std::get<0>(best->first), std::get<1>(best->first), std::get<2>(best->first)};
}

MeshAnimation read_spec(const SequenceSpec& spec, const std::string& shown) {
    auto frames = list_frames(spec);
    if (frames.empty()) fail(Exit::no_input, {shown}, "no files match this numbered sequence");
    long first = frames.begin()->first, last = frames.rbegin()->first;
    if (long(frames.size()) != last - first + 1) {
        for (long f = first; f <= last; ++f)
            if (!frames.count(f)) {
                std::string digits = std::to_string(f);
                if (spec.width) digits.insert(0, std::max(0, spec.width - int(digits.size())), '0');
                fail(Exit::data, {shown}, "gap in the numbered sequence: frame ", f, " (",
                     (spec.dir / (spec.prefix + digits + spec.suffix)).string(), ") is missing between ", first,
                     " and ", last);
            }
    }
    std::vector<fs::path> files;
    for (auto& [n, path] : frames) files.push_back(path);
    std::vector<ObjMesh> meshes(files.size());
    std::vector<std::exception_ptr> errors(files.size());
    parallel_for(0, int64_t(files.size()), 1, [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) {
            try {
                meshes[i] = read_obj(files[i]);
            } catch (...) {
                errors[i] = std::current_exception();
            }
        }
    });
    // Report the first failing frame, whatever the thread schedule.
    for (auto& err : errors)
        if (err) std::rethrow_exception(err);

    // Every frame of an export repeats the same findings: say them once.
    for (const auto& w : meshes[0].warnings) warn(w);
    size_t repeated = 0;
    for (size_t f = 1; f < meshes.size(); ++f) repeated += meshes[f].warnings.size();
    if (repeated) warn(shown, ": ", repeated, " similar warning(s) in the other frames");

    const ObjMesh& m0 = meshes[0];
    MeshAnimation anim;
    anim.num_vertices = int(m0.positions.size() / 3);
    anim.num_frames = int(files.size());
    anim.fps = 24.0f;
    anim.triangles = m0.triangles;
    anim.corner_uvs = m0.corner_uvs;
    anim.parts = m0.parts;
    anim.source_name = shown;
    anim.positions.resize(size_t(anim.num_frames) * anim.num_vertices * 3);
    for (size_t f = 0; f < meshes.size(); ++f) {
        const ObjMesh& m = meshes[f];
        if (m.positions.size() != m0.positions.size())
            fail(Exit::data, {files[f].string()}, "has ", m.positions.size() / 3, " vertices but ",
                 files[0].filename().string(), " has ", anim.num_vertices,
                 " (a sequence needs the same vertices every frame)");
        if (m.triangles != m0.triangles)
            fail(Exit::data, {files[f].string()}, "face list differs from ", files[0].filename().string(),
                 " (a sequence needs the same connectivity every frame)");
        std::copy(m.positions.begin(), m.positions.end(), anim.frame(int(f)));
    }
    return anim;
}

}  // namespace

MeshAnimation read_obj_sequence(const std::string& pattern) {
    std::error_code ec;
    if (fs::is_directory(pattern, ec)) return read_spec(spec_for_folder(pattern), pattern);
    auto spec = parse_pattern(pattern);
    if (!spec) {
        // A single numbered file names its sequence: "x_000.obj" -> "x_%03d.obj".
        fs::path p(pattern);
        auto m = split_numbered_obj(p.filename().string());
        if (!m) fail(Exit::usage, {pattern}, "not a numbered OBJ sequence");
        if (int(m->digits.size()) > MAX_FRAME_DIGITS)
            fail(Exit::usage, {pattern}, "frame number has more than ", MAX_FRAME_DIGITS, " digits");
        spec = SequenceSpec{p.parent_path().empty() ? fs::path(".") : p.parent_path(), m->prefix, m->suffix,
                            int(m->digits.size())};
    }
    if (!fs::is_directory(spec->dir, ec)) fail(Exit::no_input, {spec->dir.string()}, "no such folder");
    return read_spec(*spec, pattern);
}

}  // namespace synth
