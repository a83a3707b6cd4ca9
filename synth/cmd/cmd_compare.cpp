// backlot-synth compare SCENE.toml [--json] [--render [--scene-camera]] [--out DIR]
#include <cstdio>

#include "base/error.h"
#include "cmd/command.h"
#include "compare/compare.h"

namespace synth::cmd {
namespace {

struct CompareArgs {
    std::string scene, out;
    bool json = false;
    CompareOptions options;
};

int run_compare_cmd(CompareArgs& a) {
    a.options.out_dir = a.out;
    CompareResult r = run_compare(a.scene, a.options);
    if (a.json) {
        std::fputs(compare_json(r).c_str(), stdout);
        return 0;
    }
    std::printf("%s: %d instances x %d frames, seed %llu\n", r.scene_name.c_str(), r.instances, r.frames,
                static_cast<unsigned long long>(r.seed));
    std::printf("  %-12s %8s %8s %7s %9s %8s %8s %7s %8s %7s\n", "method", "pop med", "pop max", "pops", "seam",
                "c-error", "trans.", "cost", "overlap", "cover");
    for (const MethodResult& m : r.methods) {
        const PlanMetrics& pm = m.measures.metrics;
        std::printf("  %-12s %8.2f %8.2f %7d %9.4f %8.3f %8.2f %7.2f %8d %7.2f\n", to_string(m.method),
                    pm.pop_ratio_median, pm.pop_ratio, int(m.measures.metrics.pop_frames), pm.seam_stretch_mean,
                    pm.constraint_error, pm.transitions_per_instance, m.measures.mean_cost_ratio, pm.repetition_max,
                    pm.coverage);
    }
    std::printf("  report %s\n", (r.dir / "report.html").string().c_str());
    return 0;
}

void add_compare_options(CLI::App& sub, CompareArgs& a) {
    CompareOptions& o = a.options;
    sub.add_option("SCENE", a.scene, "scene file (TOML)")->required();
    sub.add_flag("--json", a.json, "print metrics.json on stdout");
    sub.add_flag("--render", o.render, "render labelled strips of the same frames (backlot-render)");
    sub.add_option("--out", a.out, "scene output folder (default out/<scene name>); writes OUT/compare/");
    sub.add_option("--instance", o.strip_instance, "instance of the strips, timelines and plots (default 0)")
        ->check(CLI::NonNegativeNumber);
    sub.add_flag("--scene-camera", o.scene_camera,
                 "render through the scene's camera (default: a close-up of the instance)");
    sub.add_option("--flipbook-frames", o.flipbook_frames,
                   "frames of the report's flipbook around the strips (default 48, 0: none)")
        ->check(CLI::Range(0, 240));
    sub.add_option("--strip-first", o.strip_first,
                   "first strip frame (default: around the instance's worst traditional pop)")
        ->check(CLI::NonNegativeNumber);
    sub.add_option("--strip-frames", o.strip_frames, "frames per strip (default 8)")->check(CLI::Range(1, 64));
    sub.add_option("--width", o.render_width, "strip frame width (default 320)")->check(CLI::Range(16, 4096));
    sub.add_option("--height", o.render_height, "strip frame height (default 180)")->check(CLI::Range(16, 4096));
    sub.add_option("--spp", o.render_spp, "strip samples per pixel (default 16)")->check(CLI::Range(1, 4096));
    sub.add_option("--sampled", o.max_sampled, "instances whose vertices are measured (default 64)")
        ->check(CLI::Range(1, 100000));
}

RegisterCommand reg{command("compare",
                            "traditional vs layered vs naive on one scene: metrics.json, pictures, report.html", 45,
                            add_compare_options, run_compare_cmd)};

}  // namespace
}  // namespace synth::cmd
