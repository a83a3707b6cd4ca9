// backlot-synth sample NAME -o PREFIX [--vertices N] [--frames F] [--seed S] [--json]
// Writes a built-in sample source as PREFIX.obj + PREFIX.pc2 + PREFIX.meta.csv,
// and PREFIX.truth.csv (the true part of each vertex) where the sample knows it.
// Hidden --time prints the generation time on stderr (for BENCHMARKS.md).
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>

#include "base/error.h"
#include "base/log.h"
#include "cmd/command.h"
#include "io/mesh_anim.h"
#include "sample/samples.h"

namespace synth::cmd {
namespace {

struct SampleArgs {
    std::string name;
    std::string prefix;
    int vertices = 0;
    int frames = 0;
    uint64_t seed = 1;
    int parts = 0;
    bool json = false;
    bool time = false;
};

int run_sample(const SampleArgs& a) {
    SampleOptions opt;
    opt.vertices = a.vertices;
    opt.frames = a.frames;
    opt.seed = a.seed;
    opt.parts = a.parts;
    auto t0 = std::chrono::steady_clock::now();
    SampleDetails d = make_sample_details(a.name, opt);
    double gen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const MeshAnimation& anim = d.anim;

    write_obj_pc2(a.prefix, anim);
    std::vector<std::string> files = {a.prefix + ".obj", a.prefix + ".pc2"};
    if (anim.has_metadata()) files.push_back(a.prefix + ".meta.csv");
    if (!d.truth.empty()) {
        write_truth_csv(a.prefix + ".truth.csv", d.truth);
        files.push_back(a.prefix + ".truth.csv");
    }
    if (a.time) std::fprintf(stderr, "sample %s: generated in %.4f s\n", a.name.c_str(), gen_s);

    if (a.json) {
        nlohmann::ordered_json j;
        j["sample"] = a.name;
        put_animation_size(j, anim);
        j["seed"] = a.seed;
        j["metadata"] = anim.has_metadata();
        j["arrow_scale_mps"] = d.arrow_scale_mps;
        j["files"] = files;
        j["hash"] = anim.content_hash();
        if (a.time) j["generation_s"] = gen_s;
        std::printf("%s\n", j.dump().c_str());
    } else {
        std::string list;
        for (const auto& f : files) list += (list.empty() ? "" : ", ") + f;
        std::printf("%s: %d vertices, %d triangles, %d frames at %g fps -> %s\n", a.name.c_str(), anim.num_vertices,
                    anim.num_triangles(), anim.num_frames, anim.fps, list.c_str());
    }
    return 0;
}

std::string names_list() {
    std::string s;
    for (const auto& n : sample_names()) s += (s.empty() ? "" : ", ") + n;
    return s;
}

void add_sample_options(CLI::App& sub, SampleArgs& a) {
    sub.add_option("NAME", a.name, "sample: " + names_list())->required();
    sub.add_option("-o,--output", a.prefix, "output prefix (PREFIX.obj, PREFIX.pc2, PREFIX.meta.csv)")->required();
    sub.add_option("--vertices", a.vertices, "target vertex count (default: the paper's size)")
        ->check(CLI::PositiveNumber);
    sub.add_option("--frames", a.frames, "frames at 24 fps (default: the paper's length)")->check(CLI::PositiveNumber);
    sub.add_option("--seed", a.seed, "random seed (same seed: byte-identical files)");
    sub.add_option("--parts", a.parts, "independent parts: bamboo stalks, composite strips (default: the sample's)")
        ->check(CLI::Range(1, 64));
    sub.add_flag("--json", a.json, "one JSON object on stdout");
    // Hidden: generation timing for BENCHMARKS.md.
    sub.add_flag("--time", a.time, "print the generation time on stderr")->group("");
}

RegisterCommand reg{
    command("sample",
            "write a built-in sample source (flag, bamboo, dove, quadruped, composite) as PREFIX.obj + .pc2 + "
            ".meta.csv (+ .truth.csv)",
            5, add_sample_options, run_sample)};

}  // namespace
}  // namespace synth::cmd
