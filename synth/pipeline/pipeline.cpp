#include "pipeline/pipeline.h"

#include "pipeline/instance_xform.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "base/error.h"
#include "base/file_util.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/parallel.h"
#include "crowd/crowd.h"
#include "sample/samples.h"
#include "scene/constraints.h"
#include "scene/options.h"
#include "scene/render_inputs.h"
#include "scene/scene_parser.h"

namespace synth {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Bumped whenever the way a scene becomes a plan, or a plan is evaluated, changes, so old
// plans (and the render banks baked from them) go stale. 6: path corners rounded.
constexpr const char* PIPELINE_VERSION = "backlot-pipeline-6";

MeshAnimation make_sample_source(const SourceRef& ref) {
    SampleOptions so;
    so.vertices = ref.vertices;
    so.frames = ref.frames;
    so.parts = ref.parts;
    if (ref.has_seed) so.seed = ref.seed;
    try {
        MeshAnimation a = make_sample(ref.sample, so);
        a.source_name = ref.text;
        return a;
    } catch (const Error& e) {
        // The size came from a source string ("sample:flag?vertices=3"), which is
        // input data, not the command line: exit 65 (README, "Source animations").
        if (e.code() != Exit::usage) throw;
        throw Error(Exit::data, e.loc(), str_cat(ref.text, ": ", e.what()));
    }
}

MeshAnimation load_template_source(const TemplateDesc& t) {
    try {
        if (t.source.is_sample()) return make_sample_source(t.source);
        return load_source(t.source.path.string());
    } catch (const Error& e) {
        // Point at the scene line too: the template's source is where to look.
        throw Error(e.code(), e.loc().file.empty() ? t.source_loc : e.loc(),
                    e.loc().file.empty()
                        ? std::string(e.what())
                        : str_cat(e.what(), " (template \"", t.name, "\" at ", t.source_loc.str(), ")"));
    }
}

Vec3f rotate_y(const Vec3d& v, double angle) {
    double c = std::cos(angle), s = std::sin(angle);
    return {float(c * v[0] + s * v[2]), float(v[1]), float(-s * v[0] + c * v[2])};
}

Layer layer_from_graph(const MotionGraph& g, std::vector<int32_t> vertices) {
    Layer layer;
    layer.num_frames = g.num_frames;
    layer.alive = g.alive;
    layer.vertices = std::move(vertices);
    layer.frame_step_cost = g.frame_step_cost > 0 ? g.frame_step_cost : 1.0f;
    layer.responds = g.frame_step_cost > 0;
    layer.loops = g.loops;
    layer.out.resize(size_t(g.num_frames));
    for (int p = 0; p < g.num_frames; ++p) {
        if (!g.alive.empty() && !g.alive[size_t(p)]) continue;
        int natural = g.successor(p);
        for (int next : g.out_edges[size_t(p)]) {
            if (next == natural) {
                layer.out[size_t(p)].push_back({next, 0.0f, 0});
                continue;
            }
            // A transition (p, q) continues with succ(q): find the cheapest such q.
            const Transition* best = nullptr;
            for (const Transition& tr : g.transitions)
                if (tr.from == p && g.successor(tr.to) == next && (!best || tr.cost < best->cost)) best = &tr;
            if (best) layer.out[size_t(p)].push_back({next, best->cost, best->blend_frames});
        }
    }
    return layer;
}

TemplateMotion motion_from_analysis(const MeshAnimation& anim, const Analysis& a, bool dynamic) {
    TemplateMotion m;
    m.anim = &anim;
    m.dynamic = dynamic;
    if (dynamic) m.root = &a.root;  // analysis computed it (kind dynamic removes root motion)
    m.metadata = a.metadata;
    m.group_of_vertex = a.seg.group_of_vertex;
    std::vector<std::vector<int32_t>> members(size_t(a.num_groups()));
    for (int v = 0; v < anim.num_vertices; ++v) members[size_t(a.seg.group_of_vertex[size_t(v)])].push_back(v);
    for (int g = 0; g < a.num_groups(); ++g)
        m.layers.push_back(layer_from_graph(a.layers[size_t(g)], members[size_t(g)]));
    m.whole = layer_from_graph(a.whole, {});
    m.clip_bounds = anim.bounds();
    return m;
}

}  // namespace

void apply_synthesis_keys(const SynthesisDesc& desc, SynthesisOptions& options) {
    for (const OptionSpec<SynthesisDesc>& spec : synthesis_option_specs()) {
        const double value = option_value(spec, desc);
        const bool plain = !std::holds_alternative<std::monostate>(spec.field);
        bool found = false;
        for_each_option(options, [&](const char*, const char* key, auto& v) {
            if (!plain || std::string_view(key) != spec.key) return;
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, int> || std::is_same_v<T, float>) v = T(value), found = true;
        });
        if (!found && !is_analysis_key(spec.key))
            fail(Exit::internal, FileLoc{}, "[synthesis] ", spec.key, " reaches no option");
    }
}

bool is_analysis_key(std::string_view key) { return key == "window" || key == "blend_frames"; }

namespace {

// The hashes: the layout (what is placed and how it moves) and the constraints on top.
void hash_scene(PreparedScene& scene) {
    const SceneDesc& d = scene.desc;
    const SynthesisOptions& so = scene.options;
    Hasher layout;
    // Every synthesis option as the plan encodes it: a changed default makes old plans stale.
    layout.add(PIPELINE_VERSION).add_pod(d.seed).add(encode_options(so));
    layout.add_pod(d.synthesis.cost_window).add_pod(d.synthesis.blend_frames);
    for (const auto& td : d.templates) {
        layout.add_pod(td.analysis.groups)
            .add_pod(td.analysis.alpha.value_or(-1.0))
            .add_pod(td.kind)
            .add_pod(td.analysis.rule);
        layout.add_pod(td.locomotion);
        for (const ForceKey& k : td.metadata_keys) layout.add_pod(k.frame).add_pod(k.arrow);
    }
    // The groups themselves: a plan made for other groups (another analysis version) is stale.
    for (const auto& st : scene.templates)
        layout.add(st.anim.content_hash())
            .add(st.analysis.source_hash)
            .add(st.analysis.seg.group_of_vertex.data(), st.analysis.seg.group_of_vertex.size() * sizeof(int32_t));
    for (const auto& inst : scene.instances)
        layout.add_pod(inst.template_index).add_pod(inst.position).add_pod(inst.yaw).add_pod(inst.scale);
    scene.layout_hash = layout.hex();
    Hasher full;
    full.add(scene.layout_hash);
    for (const auto& r : scene.requests) {
        full.add(r.target.data(), r.target.size() * sizeof(Vec3f));
        full.add(r.root_path.data(), r.root_path.size() * sizeof(RootPose));
        const Locomotion& lc = r.locomotion;
        full.add(lc.clock.data(), lc.clock.size() * sizeof(float))
            .add(lc.arclength.data(), lc.arclength.size() * sizeof(float));
        full.add(lc.curve.points.data(), lc.curve.points.size() * sizeof(lc.curve.points[0]));
        full.add_pod(lc.curve.smooth).add_pod(lc.curve.loop).add_pod(lc.facing).add_pod(lc.phase).add_pod(lc.lock);
        full.add_pod(lc.natural_target).add_pod(r.scale);
    }
    scene.scene_hash = full.hex();
}

}  // namespace

MeshAnimation load_source_or_sample(const std::string& text, const LoadOptions& options) {
    if (text.rfind("sample:", 0) != 0) return load_source(text, options);
    std::string error;
    SourceRef ref = parse_source_ref(text, {}, error);
    if (!error.empty()) fail(Exit::usage, FileLoc{text}, error);
    return make_sample_source(ref);
}

namespace {

// ---- templates: load (in parallel: bamboo generation dominates)
void load_templates(PreparedScene* ps) {
    const SceneDesc& d = ps->desc;
    const int T = int(d.templates.size());
    ps->templates.resize(size_t(T));
    std::vector<std::exception_ptr> errors(static_cast<size_t>(T));
    parallel_for(0, T, 1, [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) {
            try {
                ps->templates[size_t(i)].anim = load_template_source(d.templates[size_t(i)]);
            } catch (...) {
                errors[size_t(i)] = std::current_exception();
            }
        }
    });
    for (auto& err : errors)
        if (err) std::rethrow_exception(err);
}

// ---- and analyse (cached)
void analyse_templates(PreparedScene* ps, const PipelineOptions& opt) {
    const SceneDesc& d = ps->desc;
    const int T = int(d.templates.size());
    for (int i = 0; i < T; ++i) {
        const TemplateDesc& td = d.templates[size_t(i)];
        SceneTemplate& st = ps->templates[size_t(i)];
        if (st.anim.num_frames < 2)
            fail(Exit::data, td.source_loc, "template \"", td.name, "\": its source has ", st.anim.num_frames,
                 " frame(s); synthesis needs an animation");
        AnalysisOptions ao;
        ao.graph.window = d.synthesis.cost_window;
        if (d.synthesis.blend_frames > 0)
            ao.graph.blend_max_fraction = float(d.synthesis.blend_frames) / float(st.anim.num_frames);
        ao.kind = td.kind == TemplateKind::dynamic ? ObjectKind::dynamic : ObjectKind::stationary;
        ao.segment.groups = td.analysis.groups;
        if (td.analysis.alpha) ao.segment.alpha = float(*td.analysis.alpha);
        ao.segment.rule = td.analysis.rule == 1 ? GroupRule::alpha : GroupRule::transitions;
        for (const ForceKey& k : td.metadata_keys)
            ao.metadata_keys.push_back({k.frame, {float(k.arrow[0]), float(k.arrow[1]), float(k.arrow[2])}});
        std::filesystem::path cache;
        if (opt.analysis_cache) cache = ps->out_dir / "cache" / (td.name + ".analysis");
        st.analysis = analyze(st.anim, ao, cache);
    }
    for (int i = 0; i < T; ++i)
        ps->motions.push_back(motion_from_analysis(ps->templates[size_t(i)].anim, ps->templates[size_t(i)].analysis,
                                                   d.templates[size_t(i)].kind == TemplateKind::dynamic));
}

// Dynamic templates: facing, natural speed and stride from the motion (or the scene's overrides).
std::vector<CrowdTemplate> template_gaits(PreparedScene* ps) {
    const SceneDesc& d = ps->desc;
    const int T = int(d.templates.size());
    std::vector<CrowdTemplate> crowd(static_cast<size_t>(T));
    for (int i = 0; i < T; ++i) {
        const TemplateDesc& td = d.templates[size_t(i)];
        if (td.kind != TemplateKind::dynamic) continue;
        float fw[2] = {0.0f, 0.0f};
        if (td.forward) fw[0] = float((*td.forward)[0]), fw[1] = float((*td.forward)[2]);
        const SceneTemplate& st = ps->templates[size_t(i)];
        TemplateMotion& tm = ps->motions[size_t(i)];
        const GaitMode mode = td.locomotion == 1   ? GaitMode::walk
                              : td.locomotion == 2 ? GaitMode::fly
                                                   : GaitMode::detect;
        tm.gait = estimate_gait(st.anim, st.analysis.root, fw, float(td.natural_speed.value_or(0.0)), mode);
        if (mode == GaitMode::walk && !tm.gait.contact)
            warn(td.loc.str(), ": template \"", td.name,
                 "\": locomotion = \"walk\" but no part of its clip stands on the "
                 "ground in two frames running; it is carried along its path like a flyer (no foot lock)");
        // Its stance feet step back exactly at the stride the root advances by.
        if (tm.gait.contact && !st.analysis.root.empty()) {
            tm.planted = st.analysis.root.in_place;
            plant_stance_feet(tm.gait, tm.planted, st.anim.num_frames, st.anim.num_vertices);
        }
        crowd[size_t(i)] = {ps->motions[size_t(i)].gait, ps->templates[size_t(i)].anim.fps,
                            ps->templates[size_t(i)].anim.num_frames, true};
        ps->templates[size_t(i)].authored_heading = ps->motions[size_t(i)].gait.heading;
    }
    return crowd;
}

// ---- placement
void place_instances(PreparedScene* ps) {
    const SceneDesc& d = ps->desc;
    std::vector<TemplateFootprint> footprints;
    for (const TemplateMotion& tm : ps->motions) {
        auto b = tm.bounds();
        footprints.push_back({{b[0][0], b[0][2]}, {b[1][0], b[1][2]}});
    }
    PlacementResult placed = place_scene_instances(d, footprints);
    for (const auto& w : placed.warnings) warn(w);
    ps->instances = std::move(placed.instances);
    // Derived geometry: what placement and scale make of finite input must stay traceable.
    std::vector<float> template_radius;
    for (const TemplateMotion& tm : ps->motions) {
        auto b = tm.bounds();
        float r = 0;
        for (int a = 0; a < 3; ++a) r = std::max({r, std::abs(b[0][a]), std::abs(b[1][a])});
        template_radius.push_back(r * std::sqrt(3.0f));
    }
    check_world_extent(d, template_radius, ps->instances);
    ps->placement = std::move(placed.regions);
}

// ---- per-instance requests: the force field or the path
void make_requests(PreparedScene* ps) {
    const SceneDesc& d = ps->desc;
    ForceField field(d.forces);
    std::vector<PathTrack> tracks;
    for (const auto& p : d.paths) tracks.emplace_back(p, d.fps);
    std::vector<std::vector<Vec3d>> arrows_per_frame(size_t(d.frames));
    for (int f = 0; f < d.frames; ++f) field.arrows_at(f, arrows_per_frame[size_t(f)]);
    ps->requests.resize(ps->instances.size());
    parallel_for(0, int64_t(ps->instances.size()), 64, [&](int64_t b, int64_t e) {
        std::vector<double> w;
        for (int64_t i = b; i < e; ++i) {
            const Instance& inst = ps->instances[size_t(i)];
            InstanceRequest& r = ps->requests[size_t(i)];
            r.template_index = inst.template_index;
            r.ground_xz = {float(inst.position[0]), float(inst.position[2])};
            r.seed = Hasher().add_pod(d.seed).add_pod(int64_t(i)).add("instance").digest();
            const SceneTemplate& st = ps->templates[size_t(inst.template_index)];
            if (inst.path_index >= 0) {
                const PathTrack& track = tracks[size_t(inst.path_index)];
                r.root_path.resize(size_t(d.frames));
                for (int f = 0; f < d.frames; ++f) {
                    PathPose pose = track.pose(inst.path_slot, f);
                    // Root positions are divided by the scale that the world transform applies.
                    r.root_path[size_t(f)] = {float(pose.position[0] / inst.scale),
                                              float(pose.position[2] / inst.scale),
                                              float(pose.yaw - st.authored_heading)};
                }
            } else if (field.size() > 0) {
                field.weights(inst.position, w);
                r.target.resize(size_t(d.frames));
                for (int f = 0; f < d.frames; ++f)
                    r.target[size_t(f)] = rotate_y(ForceField::combine(w, arrows_per_frame[size_t(f)]), -inst.yaw);
            }
        }
    });
}

}  // namespace

std::unique_ptr<PreparedScene> prepare_scene(const std::filesystem::path& scene_file, const PipelineOptions& opt) {
    auto t0 = Clock::now();
    auto ps = std::make_unique<PreparedScene>();
    ps->desc = load_scene(scene_file);
    check_render_inputs(ps->desc);  // before hours of analysis and synthesis
    SceneDesc& d = ps->desc;
    if (opt.method) d.method = *opt.method;
    // Budgets before any work: counts, frames and sizes as written (file sources not loaded yet).
    enforce_budget(d, estimate_budget(d, {}, opt.render), opt.force, opt.check_rays);
    ps->out_dir = !opt.out_dir.empty()          ? opt.out_dir
                  : d.output_folder.has_value() ? *d.output_folder
                                                : std::filesystem::path("out") / d.name;

    load_templates(ps.get());
    ps->seconds_load = since(t0);
    ps->estimate = estimate_budget(d, template_sizes(*ps), opt.render);
    enforce_budget(d, ps->estimate, opt.force, opt.check_rays);

    auto t1 = Clock::now();
    analyse_templates(ps.get(), opt);
    std::vector<CrowdTemplate> crowd = template_gaits(ps.get());
    for (const std::string& w : fit_paths(d, crowd)) warn(w);
    ps->seconds_analysis = since(t1);

    place_instances(ps.get());

    // ---- synthesis options from [scene] and [synthesis]
    SynthesisOptions& so = ps->options;
    so.frames = d.frames;
    so.fps = float(d.fps);
    so.method = d.method;
    apply_synthesis_keys(d.synthesis, so);

    make_requests(ps.get());

    // Path instances: stride-matched clocks, phases and waits (crowd/crowd.h).
    CrowdPlan cp = plan_crowd(d, ps->instances, crowd);
    for (const auto& w : cp.warnings) warn(w);
    for (size_t i = 0; i < ps->instances.size(); ++i) {
        ps->requests[i].locomotion = std::move(cp.locomotion[i]);
        ps->requests[i].scale = float(ps->instances[i].scale);
    }

    hash_scene(*ps);
    return ps;
}

std::vector<TemplateSize> template_sizes(const PreparedScene& scene) {
    std::vector<TemplateSize> sizes;
    for (const auto& st : scene.templates)
        sizes.push_back({st.anim.num_vertices, st.anim.num_triangles(), st.anim.num_frames});
    return sizes;
}

void set_method(PreparedScene& scene, SynthMethod method) {
    scene.desc.method = method;
    scene.options.method = method;
    hash_scene(scene);
}

std::optional<Plan> fresh_plan(const PreparedScene& scene) {
    std::error_code ec;
    if (!std::filesystem::exists(scene.plan_path(), ec)) return std::nullopt;
    try {
        Plan p = read_plan(scene.plan_path());
        if (p.scene_hash == scene.scene_hash + ":" + scene.layout_hash) return p;
    } catch (const Error& e) {
        warn(scene.plan_path().string(), ": unreadable plan, synthesizing again (", e.what(), ")");
    }
    return std::nullopt;
}

SynthesisRun synthesize_scene(const PreparedScene& scene, bool reuse) {
    auto t0 = Clock::now();
    SynthesisRun run;
    const std::string key = scene.scene_hash + ":" + scene.layout_hash;
    std::optional<Plan> previous;
    std::error_code ec;
    if (reuse && std::filesystem::exists(scene.plan_path(), ec)) {
        try {
            previous = read_plan(scene.plan_path());
        } catch (const Error& e) {
            warn(scene.plan_path().string(), ": unreadable plan, synthesizing from scratch (", e.what(), ")");
        }
    }
    if (previous && previous->scene_hash == key) {
        run.plan = std::move(*previous);
        run.reused = true;
    } else {
        // Same layout, other constraints: the paper's interactive edit.
        const std::string& h = previous ? previous->scene_hash : key;
        bool same_layout = previous && h.find(':') != std::string::npos &&
                           h.substr(h.find(':') + 1) == scene.layout_hash &&
                           previous->instances.size() == scene.requests.size();
        run.incremental = same_layout;
        run.plan = synthesize(scene.motions, scene.requests, scene.options, same_layout ? &*previous : nullptr);
        run.plan.scene_hash = key;
        write_plan(scene.plan_path(), run.plan);
    }
    run.plan_bytes = std::filesystem::file_size(scene.plan_path(), ec);
    run.seconds = since(t0);
    return run;
}

void instance_world_positions(const PreparedScene& scene, const PlanEvaluator& eval, int instance, float t,
                              float* xyz) {
    instance_world_positions(scene.instances[size_t(instance)], eval, instance, t, xyz);
}

std::string instance_name(const PreparedScene& scene, int instance) {
    const Instance& inst = scene.instances[size_t(instance)];
    char buf[32];
    std::snprintf(buf, sizeof buf, ".%04d", instance);
    return scene.desc.templates[size_t(inst.template_index)].name + buf;
}

}  // namespace synth
