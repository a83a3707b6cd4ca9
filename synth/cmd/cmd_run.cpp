// backlot-synth run SCENE.toml [--json] [--method M] [--out DIR] [--from-scratch]
//   writes OUT/plan.bin and what rendering needs beside it (bank/render_bank.h)
// backlot-synth export SCENE.toml --instance I -o PREFIX
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>

#include "bank/render_bank.h"
#include "base/error.h"
#include "base/log.h"
#include "cmd/command.h"
#include "compare/compare.h"
#include "pipeline/pipeline.h"
#include "scene/options.h"

namespace synth::cmd {
namespace {

struct RunArgs {
    std::string scene;
    std::string method;
    std::string out;
    bool json = false;
    bool from_scratch = false;
    bool force = false;
};

int run_run(const RunArgs& a) {
    PipelineOptions po;
    po.method = method_option(a.method);
    po.out_dir = a.out;
    po.force = a.force;
    auto scene = prepare_scene(a.scene, po);
    SynthesisRun run = synthesize_scene(*scene, !a.from_scratch);
    // What backlot-render needs beside the plan, so it never reads the sources.
    write_render_files(*scene, run.plan);
    PlanMetrics m = compute_metrics(scene->motions, scene->requests, run.plan);

    nlohmann::ordered_json j;
    j["scene"] = scene->desc.name;
    j["method"] = to_string(scene->desc.method);
    j["instances"] = run.plan.instances.size();
    j["frames"] = run.plan.frames();
    j["templates"] = nlohmann::json::array();
    for (size_t t = 0; t < scene->templates.size(); ++t) {
        const auto& st = scene->templates[t];
        nlohmann::ordered_json tj;
        tj["name"] = scene->desc.templates[t].name;
        tj["vertices"] = st.anim.num_vertices;
        tj["frames"] = st.anim.num_frames;
        tj["groups"] = st.analysis.num_groups();
        tj["cache"] = to_string(st.analysis.cache);
        j["templates"].push_back(tj);
    }
    j["placed"] = nlohmann::json::array();
    for (const auto& r : scene->placement) j["placed"].push_back({{"requested", r.requested}, {"placed", r.placed}});
    j.update(plan_metrics_json(m));
    j["plan"] = scene->plan_path().string();
    j["plan_bytes"] = run.plan_bytes;
    j["render_scene"] = render_scene_path(scene->out_dir).string();
    j["template_bank"] = template_bank_path(scene->out_dir).string();
    j["reused_plan"] = run.reused;
    j["incremental"] = run.incremental;
    j["seconds"] = {{"load", scene->seconds_load}, {"analysis", scene->seconds_analysis}, {"synthesis", run.seconds}};
    const BudgetEstimate& e = scene->estimate;
    j["estimate"] = {{"bytes", e.bytes()},
                     {"bytes_parts",
                      {{"synthesis", e.synthesis_bytes},
                       {"analysis", e.analysis_bytes},
                       {"geometry", e.geometry_bytes},
                       {"film", e.film_bytes}}},
                     {"paths", e.paths},
                     {"rays", e.rays},
                     {"max_memory_bytes", memory_cap_bytes(scene->desc)},
                     {"max_rays", scene->desc.render.max_rays}};
    if (a.json) {
        std::printf("%s\n", j.dump().c_str());
    } else {
        std::printf("%s: %zu instances x %d frames (%s)%s\n", scene->desc.name.c_str(), run.plan.instances.size(),
                    run.plan.frames(), to_string(scene->desc.method),
                    run.reused        ? ", plan up to date"
                    : run.incremental ? ", re-optimised"
                                      : "");
        std::printf("  transitions/instance %.2f  constraint error %.3f  pop ratio %.2f (max)  seam stretch %.4f\n",
                    m.transitions_per_instance, m.constraint_error, m.pop_ratio, m.seam_stretch_mean);
        std::printf("  longest overlap with a neighbour %d frames  coverage %.2f\n", m.repetition_max, m.coverage);
        std::printf("  plan %s (%zu bytes)  %.2f s load, %.2f s analysis, %.2f s synthesis\n",
                    scene->plan_path().string().c_str(), run.plan_bytes, scene->seconds_load, scene->seconds_analysis,
                    run.seconds);
    }
    return 0;
}

struct ExportArgs {
    std::string scene, prefix, out, method;
    int instance = 0;
};

int run_export(const ExportArgs& a) {
    PipelineOptions po;
    po.method = method_option(a.method);
    po.out_dir = a.out;
    auto scene = prepare_scene(a.scene, po);
    if (a.instance < 0 || size_t(a.instance) >= scene->instances.size())
        fail(Exit::usage, {}, "--instance ", a.instance, " is not an instance of this scene (0..",
             int(scene->instances.size()) - 1, ")");
    SynthesisRun run = synthesize_scene(*scene, true);
    PlanEvaluator eval(scene->motions, run.plan);
    const int ti = scene->instances[size_t(a.instance)].template_index;
    const MeshAnimation& src = scene->templates[size_t(ti)].anim;
    MeshAnimation out;
    out.num_vertices = src.num_vertices;
    out.num_frames = run.plan.frames();
    out.fps = float(scene->desc.fps);
    out.triangles = src.triangles;
    out.corner_uvs = src.corner_uvs;
    out.parts = src.parts;
    out.positions.resize(size_t(out.num_frames) * out.num_vertices * 3);
    for (int f = 0; f < out.num_frames; ++f) instance_world_positions(*scene, eval, a.instance, float(f), out.frame(f));
    write_obj_pc2(a.prefix, out);
    std::printf("exported %s: %d vertices x %d frames -> %s.obj + %s.pc2\n", instance_name(*scene, a.instance).c_str(),
                out.num_vertices, out.num_frames, a.prefix.c_str(), a.prefix.c_str());
    return 0;
}

void add_run_options(CLI::App& sub, RunArgs& a) {
    sub.add_option("SCENE", a.scene, "scene file (TOML)")->required();
    sub.add_option("--method", a.method, "layered, traditional or naive (default: the scene's)");
    sub.add_option("--out", a.out, "output folder (default out/<scene name>)");
    sub.add_flag("--from-scratch", a.from_scratch, "ignore a previous plan");
    sub.add_flag("--force", a.force, "go on although the scene's estimate is over its budget");
    sub.add_flag("--json", a.json, "one JSON object on stdout");
    sub.footer("\nScene-file keys (backlot-synth options):\n" + options_text());
}

RegisterCommand reg_run{command("run", "validate a scene, analyse its templates (cached), synthesize, write the plan",
                                30, add_run_options, run_run)};

void add_export_options(CLI::App& sub, ExportArgs& a) {
    sub.add_option("SCENE", a.scene, "scene file (TOML)")->required();
    sub.add_option("--instance", a.instance, "instance index")->required();
    sub.add_option("-o,--output", a.prefix, "output prefix (PREFIX.obj, PREFIX.pc2)")->required();
    sub.add_option("--method", a.method, "layered, traditional or naive");
    sub.add_option("--out", a.out, "scene output folder (default out/<scene name>)");
}

RegisterCommand reg_export{
    command("export", "bake one instance to OBJ + PC2 for a DCC", 40, add_export_options, run_export)};

}  // namespace
}  // namespace synth::cmd
