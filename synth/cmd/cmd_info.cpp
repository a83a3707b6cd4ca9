// backlot-synth info SOURCE [--json]
#include <nlohmann/json.hpp>

#include <cstdio>

#include "cmd/command.h"
#include "io/mesh_anim.h"
#include "pipeline/pipeline.h"

namespace synth::cmd {
namespace {

struct InfoArgs : SourceArgs {
    bool json = false;
};

int run_info(const InfoArgs& a) {
    MeshAnimation anim = load_source_or_sample(a.source, a.load_options());
    auto b = anim.bounds();
    nlohmann::ordered_json j;
    j["source"] = a.source;
    put_animation_size(j, anim);
    j["duration_s"] = anim.num_frames / anim.fps;
    j["metadata"] = anim.has_metadata();
    j["uvs"] = anim.has_uvs();
    j["texture"] = !anim.texture_bytes.empty();
    j["stored_vertices"] =
        anim.vertex_of_stored.empty() ? anim.num_vertices : static_cast<int>(anim.vertex_of_stored.size());
    j["parts"] = static_cast<int>(anim.parts.size());
    j["bounds"] = {{b[0][0], b[0][1], b[0][2]}, {b[1][0], b[1][1], b[1][2]}};
    j["hash"] = anim.content_hash();
    if (a.json) {
        std::printf("%s\n", j.dump().c_str());
    } else {
        std::printf("%s\n", a.source.c_str());
        std::printf("  vertices   %d (%d as stored)\n", anim.num_vertices, j["stored_vertices"].get<int>());
        std::printf("  triangles  %d\n", anim.num_triangles());
        std::printf("  frames     %d at %g fps (%.3g s)\n", anim.num_frames, anim.fps, anim.num_frames / anim.fps);
        std::printf("  metadata   %s\n", anim.has_metadata() ? "yes" : "no");
        std::printf("  uvs        %s\n", anim.has_uvs() ? "yes" : "no");
        std::printf("  bounds     [%g %g %g] .. [%g %g %g]\n", b[0][0], b[0][1], b[0][2], b[1][0], b[1][1], b[1][2]);
    }
    return 0;
}

void add_info_options(CLI::App& sub, InfoArgs& a) {
    a.add_source_options(sub);
    sub.add_flag("--json", a.json, "one JSON object on stdout");
}

RegisterCommand reg{command("info", "load a source animation and print its vertices, triangles, frames, fps, metadata",
                            10, add_info_options, run_info)};

}  // namespace
}  // namespace synth::cmd
