#include "sample/samples.h"

#include <fstream>
#include <sstream>

#include "base/error.h"
#include "base/file_util.h"
#include "sample/sample_util.h"

namespace synth {

namespace {

struct Entry {
    const char* name;
    int vertices, frames;
    SampleDetails (*make)(const SampleOptions&);
};

// Paper's Table 1 sizes.
constexpr Entry ENTRIES[] = {
    {"flag", 115, 300, sample::make_flag},          {"bamboo", 8188, 300, sample::make_bamboo},
    {"bamboo1", 8188, 300, sample::make_bamboo},    {"bamboo2", 24732, 400, sample::make_bamboo},
    {"dove", 215, 20, sample::make_dove},           {"composite", 2000, 240, sample::make_composite},
    {"quadruped", 216, 24, sample::make_quadruped},
};

const Entry& find_entry(const std::string& name) {
    for (const auto& e : ENTRIES)
        if (name == e.name) return e;
    std::string valid;
    for (const auto& e : ENTRIES) valid += std::string(valid.empty() ? "" : ", ") + e.name;
    fail(Exit::usage, FileLoc{}, "unknown sample \"", name, "\" (valid: ", valid, ")");
}

}  // namespace

std::vector<std::string> sample_names() {
    std::vector<std::string> names;
    for (const auto& e : ENTRIES) names.push_back(e.name);
    return names;
}

std::pair<int, int> sample_default_size(const std::string& name) {
    const Entry& e = find_entry(name);
    return {e.vertices, e.frames};
}

SampleDetails make_sample_details(const std::string& name, const SampleOptions& options) {
    const Entry& e = find_entry(name);
    if (options.vertices < 0) fail(Exit::usage, FileLoc{}, "--vertices must be positive, got ", options.vertices);
    if (options.frames < 0) fail(Exit::usage, FileLoc{}, "--frames must be positive, got ", options.frames);
    if (options.frames > 100000) fail(Exit::usage, FileLoc{}, "--frames ", options.frames, " is over the limit 100000");
    SampleOptions o = options;
    if (o.vertices == 0) o.vertices = e.vertices;
    if (o.frames == 0) o.frames = e.frames;
    if (options.parts < 0) fail(Exit::usage, FileLoc{}, "parts must be positive, got ", options.parts);
    if (double(o.vertices) * o.frames > 2.0e8)
        fail(Exit::usage, FileLoc{}, "sample of ", o.vertices, " vertices x ", o.frames,
             " frames is too large (limit 2e8 vertex-frames)");
    SampleDetails d = e.make(o);
    d.anim.source_name = str_cat("sample:", name);
    d.anim.validate();
    BL_CHECK(d.truth.empty() || int(d.truth.size()) == d.anim.num_vertices);
    return d;
}

MeshAnimation make_sample(const std::string& name, const SampleOptions& options) {
    return make_sample_details(name, options).anim;
}

void write_truth_csv(const std::string& path, const std::vector<int32_t>& truth) {
    std::string text = "# backlot ground truth: part of each vertex\nvertex,part\n";
    for (size_t v = 0; v < truth.size(); ++v) text += str_cat(v, ",", truth[v], "\n");
    write_file_atomic(path, text);
}

std::vector<int32_t> read_truth_csv(const std::string& path, int num_vertices) {
    std::ifstream in(path);
    if (!in) fail(Exit::no_input, FileLoc{path}, "cannot open the ground-truth file");
    std::vector<int32_t> truth(std::max(0, num_vertices), -1);
    std::string line;
    int line_no = 0;
    bool header = false;
    while (std::getline(in, line)) {
        ++line_no;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        if (!header) {
            if (line != "vertex,part")
                fail(Exit::data, FileLoc{path, line_no, 1}, "expected the header \"vertex,part\", got \"", line, "\"");
            header = true;
            continue;
        }
        std::istringstream row(line);
        long long v = -1, p = -1;
        char comma = 0;
        std::string rest;
        if (!(row >> v >> comma >> p) || comma != ',' || (row >> rest))
            fail(Exit::data, FileLoc{path, line_no, 1}, "expected \"vertex,part\" (two integers), got \"", line, "\"");
        if (v < 0 || v >= num_vertices)
            fail(Exit::data, FileLoc{path, line_no, 1}, "vertex ", v, " is out of range (the mesh has ", num_vertices,
                 " vertices)");
        if (p < 0 || p > 1000000) fail(Exit::data, FileLoc{path, line_no, 1}, "part ", p, " must lie in [0, 1000000]");
        truth[size_t(v)] = int32_t(p);
    }
    for (int v = 0; v < num_vertices; ++v)
        if (truth[v] < 0) fail(Exit::data, FileLoc{path}, "no part given for vertex ", v, " (every vertex needs one)");
    return truth;
}

}  // namespace synth
