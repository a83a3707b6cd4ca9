// backlot-synth analyze SOURCE [--json] [-o DIR]: motion analysis (paper §4) of
// one source; writes DIR/analysis.cache, DIR/analysis.json, DIR/segmentation.png
// and one cost-matrix picture per layer (DIR/cost_group<g>.png, DIR/cost_whole.png).
// Where the true parts are known (a sample that has them, or a PREFIX.truth.csv
// sidecar beside the source, as `backlot-synth sample` writes), the summary
// gives the adjusted Rand index of the groups against them.
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "analysis/analysis.h"
#include "analysis/images.h"
#include "base/file_util.h"
#include "base/log.h"
#include "cmd/command.h"
#include "io/mesh_anim.h"
#include "io/name_pattern.h"
#include "pipeline/pipeline.h"
#include "rootmotion/gait.h"
#include "sample/samples.h"
#include "scene/scene_parser.h"

namespace synth::cmd {
namespace {

struct AnalyzeArgs : SourceArgs {
    std::string out_dir, kind = "auto", loop = "auto", rule = "transitions", truth;
    bool json = false, no_cache = false, no_images = false;
    AnalysisOptions options;
};

// out/<stem>/analysis for x.obj, x.####.obj, x_%03d.obj or a folder x/.
fs::path default_out_dir(const std::string& source) {
    fs::path p(source);
    while (!p.empty() && !p.has_filename()) p = p.parent_path();
    std::string stem = fs::is_directory(p) ? p.filename().string() : p.stem().string();
    stem = strip_pattern_token(stem);
    if (stem.empty()) stem = "source";
    return fs::path("out") / stem / "analysis";
}

nlohmann::ordered_json graph_json(const MotionGraph& g, int vertices) {
    nlohmann::ordered_json j;
    j["vertices"] = vertices;
    j["nodes"] = g.stats.nodes;
    j["edges"] = g.stats.edges;
    j["transitions"] = g.stats.transitions;
    j["candidates"] = g.candidate_transitions;
    if (g.stats.transitions > 0)
        j["mean_cost_ratio"] = g.stats.mean_cost_ratio;
    else
        j["mean_cost_ratio"] = nullptr;
    j["frame_step_cost"] = g.frame_step_cost;
    j["threshold_used"] = g.threshold_used;
    j["empty"] = g.empty();
    return j;
}

/// The source, and its true parts where known (empty otherwise).
MeshAnimation load_with_truth(const AnalyzeArgs& a, const LoadOptions& lopt, std::vector<int32_t>& truth,
                              std::string& truth_from) {
    truth.clear();
    if (a.source.rfind("sample:", 0) == 0) {
        std::string error;
        SourceRef ref = parse_source_ref(a.source, {}, error);
        if (!error.empty()) fail(Exit::usage, FileLoc{a.source}, error);
        SampleOptions so;
        so.vertices = ref.vertices;
        so.frames = ref.frames;
        so.parts = ref.parts;
        if (ref.has_seed) so.seed = ref.seed;
        SampleDetails d = make_sample_details(ref.sample, so);
        d.anim.source_name = a.source;
        truth = std::move(d.truth);
        if (!truth.empty()) truth_from = "sample";
        if (!a.truth.empty())
            fail(Exit::usage, FileLoc{a.truth}, "--truth is for file sources; this sample knows its own");
        return std::move(d.anim);
    }
    MeshAnimation anim = load_source(a.source, lopt);
    fs::path sidecar = a.truth;
    if (sidecar.empty()) {
        fs::path p(a.source);
        while (!p.empty() && !p.has_filename()) p = p.parent_path();
        sidecar = fs::is_directory(p) ? p.parent_path() / (p.filename().string() + ".truth.csv")
                                      : p.parent_path() / (p.stem().string() + ".truth.csv");
        std::error_code ec;
        if (!fs::exists(sidecar, ec)) return anim;
    }
    // Labels are per stored vertex; welding maps them onto the mesh's vertices.
    const bool welded = !anim.vertex_of_stored.empty();
    std::vector<int32_t> stored =
        read_truth_csv(sidecar.string(), welded ? int(anim.vertex_of_stored.size()) : anim.num_vertices);
    truth.assign(anim.num_vertices, 0);
    for (size_t i = 0; i < stored.size(); ++i) truth[welded ? anim.vertex_of_stored[i] : int(i)] = stored[i];
    truth_from = sidecar.string();
    return anim;
}

// How the number of groups was chosen: the rule, both rules' S and the evidence per S.
nlohmann::ordered_json group_choice_json(const Segmentation& s, float alpha) {
    nlohmann::ordered_json c;
    c["rule"] = s.groups_given ? "given" : to_string(s.rule);
    c["transitions_groups"] = s.transitions_groups > 0 ? nlohmann::ordered_json(s.transitions_groups) : nullptr;
    c["alpha_groups"] = s.alpha_groups > 0 ? nlohmann::ordered_json(s.alpha_groups) : nullptr;
    c["alpha"] = alpha;
    c["min_group_size"] = s.min_group_size;
    c["static_group"] = s.has_static_group;
    c["evidence"] = nlohmann::ordered_json::array();
    for (const auto& e : s.evidence)
        c["evidence"].push_back({{"groups", e.groups},
                                 {"sizes", e.sizes},
                                 {"transitions", e.transitions},
                                 {"new_transitions", e.new_transitions},
                                 {"parent_transitions", e.parent_transitions},
                                 {"split_distance", e.split_distance},
                                 {"closest", e.closest},
                                 {"pays", e.pays}});
    return c;
}

// The human-readable summary of `analyze` (without --json).
void print_summary(const AnalyzeArgs& a, const Analysis& r, const std::vector<int32_t>& truth,
                   const std::string& truth_from, const std::vector<int>& sizes, double total, const fs::path& dir) {
    std::printf("%s: %d vertices, %d frames%s\n", a.source.c_str(), r.num_vertices, r.num_frames,
                r.loops ? " (loops)" : "");
    std::printf("  segments %d -> groups %d, metadata %s, cache %s\n", r.seg.num_segments, r.num_groups(),
                to_string(r.metadata_origin), to_string(r.cache));
    std::printf("  S by rule transitions %d, by rule alpha %d (%s used), floor %d vertices\n", r.seg.transitions_groups,
                r.seg.alpha_groups, r.seg.groups_given ? "given" : to_string(r.seg.rule), r.seg.min_group_size);
    if (!truth.empty())
        std::printf("  adjusted Rand index against the true parts (%s): %.3f\n", truth_from.c_str(),
                    adjusted_rand_index(truth, r.seg.group_of_vertex));
    std::printf("  %-8s %8s %6s %6s %11s %10s\n", "layer", "vertices", "nodes", "edges", "transitions", "cost/step");
    auto row = [](const std::string& name, const MotionGraph& g, int verts) {
        std::printf("  %-8s %8d %6d %6d %11d %10.3f%s\n", name.c_str(), verts, g.stats.nodes, g.stats.edges,
                    g.stats.transitions, g.stats.mean_cost_ratio, g.empty() ? "  EMPTY" : "");
    };
    for (size_t g = 0; g < r.layers.size(); ++g) row("group" + std::to_string(g), r.layers[g], sizes[g]);
    row("whole", r.whole, r.num_vertices);
    std::printf("  seconds: segmentation %.3f, graphs %.3f, total %.3f\n", r.seconds.segmentation, r.seconds.graphs,
                total);
    std::printf("  wrote %s\n", dir.string().c_str());
}

int run_analyze(AnalyzeArgs& a) {
    auto t0 = std::chrono::steady_clock::now();
    std::vector<int32_t> truth;
    std::string truth_from;
    MeshAnimation anim = load_with_truth(a, a.load_options(), truth, truth_from);

    AnalysisOptions& opt = a.options;
    opt.kind = a.kind == "dynamic"      ? ObjectKind::dynamic
               : a.kind == "stationary" ? ObjectKind::stationary
                                        : ObjectKind::unknown;
    opt.graph.loop = a.loop == "yes" ? LoopMode::loop : a.loop == "no" ? LoopMode::clamp : LoopMode::detect;
    opt.segment.rule = a.rule == "alpha" ? GroupRule::alpha : GroupRule::transitions;
    fs::path dir = a.out_dir.empty() ? default_out_dir(a.source) : fs::path(a.out_dir);
    fs::path cache_file = a.no_cache ? fs::path() : dir / "analysis.cache";
    Analysis r = analyze(anim, opt, cache_file);

    // ---- pictures -----------------------------------------------------------
    std::vector<std::string> images;
    if (!a.no_images)
        for (const auto& p :
             write_analysis_pictures(anim, r, dir, r.cache == CacheStatus::hit ? cache_file : fs::path()))
            images.push_back(p.string());

    // ---- summary ------------------------------------------------------------
    auto sizes = r.group_sizes();
    nlohmann::ordered_json j;
    j["source"] = a.source;
    j["hash"] = r.source_hash;
    j["vertices"] = r.num_vertices;
    j["frames"] = r.num_frames;
    j["loops"] = r.loops;
    j["root_motion_removed"] = r.root_motion_removed;
    j["groups"] = r.num_groups();
    j["group_sizes"] = sizes;
    j["segments"] = r.seg.num_segments;
    j["group_choice"] = group_choice_json(r.seg, opt.segment.alpha);
    if (!truth.empty()) {
        int parts = 0;
        for (int32_t t : truth) parts = std::max(parts, t + 1);
        j["truth"] = {{"from", truth_from},
                      {"parts", parts},
                      {"adjusted_rand_index", adjusted_rand_index(truth, r.seg.group_of_vertex)}};
    } else {
        j["truth"] = nullptr;
    }
    j["metadata"] = to_string(r.metadata_origin);
    j["kind"] = to_string(opt.kind);
    {
        // Facing and walking speed read from the motion (rootmotion/gait.h).
        Gait gait = r.root.empty() ? estimate_gait(anim) : estimate_gait(anim, r.root);
        j["forward"] = {std::cos(gait.heading), 0.0, -std::sin(gait.heading)};
        j["natural_speed"] = gait.natural_speed;
        j["ground_contact"] = gait.contact;
        j["gait_from"] = gait.from_root_motion ? "root motion" : gait.contact ? "stance feet" : "mirror plane";
        j["body_length"] = gait.length();
        j["body_width"] = gait.width();
    }
    j["window"] = opt.graph.window;
    j["threshold"] = opt.graph.threshold;
    j["layers"] = nlohmann::ordered_json::array();
    for (size_t g = 0; g < r.layers.size(); ++g) {
        auto lj = graph_json(r.layers[g], sizes[g]);
        j["layers"].push_back(lj);
    }
    j["whole"] = graph_json(r.whole, r.num_vertices);
    j["cache"] = to_string(r.cache);
    j["cache_file"] = cache_file.string();
    j["out_dir"] = dir.string();
    j["images"] = images;
    double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    j["seconds"] = {{"segmentation", r.seconds.segmentation},
                    {"metadata", r.seconds.metadata},
                    {"graphs", r.seconds.graphs},
                    {"cache", r.seconds.cache},
                    {"analysis", r.seconds.total},
                    {"total", total}};
    write_file_atomic(dir / "analysis.json", j.dump(2) + "\n");

    if (a.json) {
        std::printf("%s\n", j.dump().c_str());
        return 0;
    }
    print_summary(a, r, truth, truth_from, sizes, total, dir);
    return 0;
}

void add_analyze_options(CLI::App& sub, AnalyzeArgs& a) {
    auto& o = a.options;
    a.add_source_options(sub);
    sub.add_option("-o,--out", a.out_dir, "output folder (default out/<stem>/analysis)");
    sub.add_flag("--json", a.json, "one JSON object on stdout");
    sub.add_flag("--no-cache", a.no_cache, "neither read nor write the analysis cache");
    sub.add_flag("--no-images", a.no_images, "skip the PNG pictures");
    sub.add_option("--groups", o.segment.groups, "group count S (0 = automatic)")->check(CLI::NonNegativeNumber);
    sub.add_option("--rule", a.rule,
                   "how S is chosen when --groups is 0: transitions (the largest S whose "
                   "layers buy transitions) or alpha (the paper's αD rule)")
        ->check(CLI::IsMember({"transitions", "alpha"}));
    sub.add_option("--truth", a.truth,
                   "true part of each vertex (vertex,part CSV; default PREFIX.truth.csv beside "
                   "the source when present): report the adjusted Rand index");
    sub.add_option("--alpha", o.segment.alpha,
                   "threshold α of --rule alpha, αD (default 0.6; the paper uses 0.7..0.9 on its own over-segments)")
        ->check(CLI::Range(0.0f, 1.0f));
    sub.add_option("--seed", o.segment.seed, "segmentation seed");
    sub.add_option("--window", o.graph.window, "window half-width n of the transition cost")->check(CLI::Range(0, 64));
    sub.add_option("--threshold", o.graph.threshold, "transition threshold, in units of the mean frame-step cost")
        ->check(CLI::PositiveNumber);
    sub.add_option("--position-weight", o.graph.position_weight, "α of D_v")->check(CLI::NonNegativeNumber);
    sub.add_option("--velocity-weight", o.graph.velocity_weight, "β of D_v̂")->check(CLI::NonNegativeNumber);
    sub.add_option("--blend-max", o.graph.blend_max_fraction, "B_max as a fraction of F")
        ->check(CLI::Range(0.0f, 1.0f));
    sub.add_option("--loop", a.loop, "source loops: auto, yes, no")->check(CLI::IsMember({"auto", "yes", "no"}));
    sub.add_option("--kind", a.kind, "auto, stationary or dynamic (root-velocity metadata)")
        ->check(CLI::IsMember({"auto", "stationary", "dynamic"}));
}

RegisterCommand reg{command("analyze", "motion analysis: segmentation, metadata, motion-graph layers; cache + pictures",
                            30, add_analyze_options, run_analyze)};

}  // namespace
}  // namespace synth::cmd
