// Pipeline role: the front door of synthesis: backlot-synth's subcommands (sample, analyze,
// run, export, compare, ...) each drive one or more stages.
// Subcommands of backlot-synth register themselves here, one file each
// (cmd_info.cpp, cmd_sample.cpp, ...), so that modules add commands without
// touching main.cpp.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "io/mesh_anim.h"

namespace synth::cmd {

/// An animation's size as `info` and `sample` report it, one key name for both:
/// "vertices", "triangles", "frames", "fps", in that order (a JSON object).
template <typename Json>
void put_animation_size(Json& j, const MeshAnimation& anim) {
    j["vertices"] = anim.num_vertices;
    j["triangles"] = anim.num_triangles();
    j["frames"] = anim.num_frames;
    j["fps"] = anim.fps;
}

/// The arguments `info` and `analyze` name and load a source animation with.
struct SourceArgs {
    std::string source;
    std::string cache;
    float fps = 0;
    bool no_weld = false;

    /// SOURCE, --cache, --fps and --no-weld.
    void add_source_options(CLI::App& sub) {
        sub.add_option("SOURCE", source, "x.obj (+x.pc2), x.####.obj, folder, .gltf/.glb")->required();
        sub.add_option("--cache", cache, "point cache for a rest OBJ (.pc2 or .mdd)");
        sub.add_option("--fps", fps, "bake glTF animations at this rate")->check(CLI::PositiveNumber);
        sub.add_flag("--no-weld", no_weld, "keep vertices split at UV seams");
    }
    LoadOptions load_options() const {
        LoadOptions opt;
        opt.cache = cache;
        opt.fps = fps;
        opt.weld = !no_weld;
        return opt;
    }
};

/// Add the options of one subcommand to `sub` and return the function that runs
/// it once parsed. It returns an exit code and may throw synth::Error.
using CommandSetup = std::function<std::function<int()>(CLI::App& sub)>;

struct CommandInfo {
    std::string name;
    std::string description;
    int order;  ///< position in --help
    CommandSetup setup;
};

std::vector<CommandInfo>& command_registry();

/// A subcommand whose arguments fill one `Args`, made afresh for each parse and
/// kept by the function that runs it: add(sub, args) declares the options,
/// run(args) runs once they are parsed.
template <typename Args, typename Run>
CommandInfo command(std::string name, std::string description, int order, void (*add)(CLI::App&, Args&), Run run) {
    return {std::move(name), std::move(description), order, [add, run](CLI::App& sub) -> std::function<int()> {
                auto a = std::make_shared<Args>();
                add(sub, *a);
                return [a, run] { return run(*a); };
            }};
}

struct RegisterCommand {
    RegisterCommand(CommandInfo info) { command_registry().push_back(std::move(info)); }
};

}  // namespace synth::cmd
