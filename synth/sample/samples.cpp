#include "sample/samples.h"

#include "base/error.h"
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
    {"flag", 115, 300, sample::make_flag},
    {"bamboo", 8188, 300, sample::make_bamboo},
    {"bamboo1", 8188, 300, sample::make_bamboo},
    {"bamboo2", 24732, 400, sample::make_bamboo},
    {"dove", 215, 20, sample::make_dove},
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
    if (double(o.vertices) * o.frames > 2.0e8)
        fail(Exit::usage, FileLoc{}, "sample of ", o.vertices, " vertices x ", o.frames,
             " frames is too large (limit 2e8 vertex-frames)");
    SampleDetails d = e.make(o);
    d.anim.source_name = str_cat("sample:", name);
    d.anim.validate();
    return d;
}

MeshAnimation make_sample(const std::string& name, const SampleOptions& options) {
    return make_sample_details(name, options).anim;
}

}  // namespace synth
