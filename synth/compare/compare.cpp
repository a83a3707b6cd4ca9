#include "compare/compare.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "base/error.h"
#include "base/file_util.h"
#include "base/log.h"
#include "base/parallel.h"
#include "compare/report.h"

namespace synth {

namespace fs = std::filesystem;
using Method = SynthesisOptions::Method;

namespace {

const Layer& layer_of(const TemplateMotion& tm, Method method, size_t group) {
    return method == Method::layered && group < tm.layers.size() ? tm.layers[group] : tm.whole;
}

// RMS over the layer's vertices (all when it lists none) of X[a] − X[b].
double pose_distance(const MeshAnimation& A, const Layer& L, int a, int b) {
    double s = 0;
    size_t n = L.vertices.empty() ? size_t(A.num_vertices) : L.vertices.size();
    for (size_t k = 0; k < n; ++k) {
        int v = L.vertices.empty() ? int(k) : L.vertices[k];
        Vec3f p = A.vertex(a, v), q = A.vertex(b, v);
        for (int c = 0; c < 3; ++c) s += double(p[size_t(c)] - q[size_t(c)]) * (p[size_t(c)] - q[size_t(c)]);
    }
    return n ? std::sqrt(s / double(n)) : 0.0;
}

double mean_step_distance(const MeshAnimation& A, const Layer& L) {
    double s = 0;
    for (int f = 0; f + 1 < A.num_frames; ++f) s += pose_distance(A, L, f, f + 1);
    return A.num_frames > 1 ? s / (A.num_frames - 1) : 0.0;
}

// D/d_step of the jump p → q on layer L (see PlanMeasures::mean_cost_ratio).
double transition_ratio(const MeshAnimation& A, const Layer& L, int p, int q, double& step_cache) {
    if (size_t(p) < L.out.size())
        for (const LayerEdge& e : L.out[size_t(p)])
            if (e.to == q) return L.frame_step_cost > 0 ? double(e.cost) / L.frame_step_cost : 0.0;
    if (step_cache < 0) step_cache = mean_step_distance(A, L);
    if (step_cache <= 0) return 0.0;
    // X[p+1] is what natural playback would have shown; past the last frame,
    // the jump p → q stands in for one natural step.
    if (p + 1 < A.num_frames) return pose_distance(A, L, p + 1, q) / step_cache;
    return std::max(0.0, pose_distance(A, L, p, q) / step_cache - 1.0);
}

// Output frames where a group jumps (a looping clip's wrap is no jump).
std::vector<int> transition_frames(const TemplateMotion& tm, Method method, const InstancePlan& ip) {
    std::vector<int> t;
    for (size_t g = 0; g < ip.groups.size(); ++g) {
        const auto& pieces = ip.groups[g].pieces;
        for (size_t k = 1; k < pieces.size(); ++k)
            if (!natural_step(layer_of(tm, method, g), pieces[k - 1].src_start + pieces[k - 1].length - 1,
                              pieces[k].src_start))
                t.push_back(pieces[k].out_start);
    }
    std::sort(t.begin(), t.end());
    t.erase(std::unique(t.begin(), t.end()), t.end());
    return t;
}

// a_t / a_src per output frame of one instance (0 at both ends).
std::vector<float> accel_track(const PlanEvaluator& eval, const Plan& plan, int instance, float a_src) {
    const int F = plan.frames(), N = eval.num_vertices(instance);
    std::vector<float> out(size_t(std::max(F, 0)), 0.0f);
    std::vector<float> win[3];
    for (auto& w : win) w.resize(size_t(N) * 3);
    for (int t = 0; t < F; ++t) {
        eval.evaluate(instance, float(t), win[t % 3].data());
        if (t < 2) continue;
        float at = frame_acceleration(win[(t - 2) % 3].data(), win[(t - 1) % 3].data(), win[t % 3].data(), N);
        out[size_t(t - 1)] = a_src > 0 ? at / a_src : 0.0f;
    }
    return out;
}

}  // namespace

PlanMeasures measure_plan(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                          const Plan& plan, int max_sampled, int radius) {
    PlanMeasures pm;
    std::vector<std::vector<float>> tracks;
    pm.metrics = compute_metrics(templates, requests, plan, max_sampled, &tracks);
    const Method method = plan.options.method;
    const size_t n = plan.instances.size();
    pm.taken.resize(templates.size());

    // ---- transitions taken, over every instance ---------------------------------
    double ratio_sum = 0;
    std::vector<std::vector<double>> step_cache(templates.size());
    for (size_t t = 0; t < templates.size(); ++t) step_cache[t].assign(std::max<size_t>(1, templates[t].layers.size()), -1.0);
    for (const InstancePlan& ip : plan.instances) {
        const size_t ti = size_t(ip.template_index);
        const TemplateMotion& tm = templates[ti];
        auto& taken = pm.taken[ti];
        if (taken.size() < ip.groups.size()) taken.resize(ip.groups.size());
        for (size_t g = 0; g < ip.groups.size(); ++g) {
            const Layer& L = layer_of(tm, method, g);
            const auto& pieces = ip.groups[g].pieces;
            for (size_t k = 1; k < pieces.size(); ++k) {
                int p = pieces[k - 1].src_start + pieces[k - 1].length - 1, q = pieces[k].src_start;
                if (natural_step(L, p, q)) continue;
                ratio_sum += transition_ratio(*tm.anim, L, p, q, step_cache[ti][std::min(g, step_cache[ti].size() - 1)]);
                pm.transitions_taken++;
                taken[g].push_back({p, q});
            }
        }
    }
    for (auto& tg : pm.taken)
        for (auto& g : tg) {
            std::sort(g.begin(), g.end());
            g.erase(std::unique(g.begin(), g.end()), g.end());
        }
    pm.mean_cost_ratio = pm.transitions_taken ? float(ratio_sum / pm.transitions_taken) : 0.0f;

    // ---- the graphs walked -------------------------------------------------------
    if (method != Method::naive) {
        double edges = 0, cost = 0;
        int layers = 0;
        std::vector<bool> seen(templates.size(), false);
        for (const InstancePlan& ip : plan.instances) seen[size_t(ip.template_index)] = true;
        for (size_t t = 0; t < templates.size(); ++t) {
            if (!seen[t]) continue;
            const TemplateMotion& tm = templates[t];
            size_t groups = method == Method::layered ? tm.layers.size() : 1;
            for (size_t g = 0; g < groups; ++g) {
                const Layer& L = layer_of(tm, method, g);
                ++layers;
                for (int p = 0; p < int(L.out.size()); ++p) {
                    if (!L.alive.empty() && !L.alive[size_t(p)]) continue;
                    for (const LayerEdge& e : L.out[size_t(p)]) {
                        if (natural_step(L, p, e.to)) continue;
                        edges += 1;
                        cost += L.frame_step_cost > 0 ? e.cost / L.frame_step_cost : 0.0;
                    }
                }
            }
        }
        pm.graph_transitions = layers ? float(edges / layers) : 0.0f;
        pm.graph_cost_ratio = edges > 0 ? float(cost / edges) : 0.0f;
    }

    // ---- acceleration around the transitions of the sampled instances
    if (n == 0) return pm;
    const std::vector<size_t> sample = sampled_instances(n, max_sampled);
    const int F = plan.frames();
    std::vector<double> prof(size_t(2 * radius + 1), 0.0);
    std::vector<int> prof_n(size_t(2 * radius + 1), 0);
    for (size_t k = 0; k < sample.size(); ++k) {
        const std::vector<float>& a = tracks[k];
        const InstancePlan& ip = plan.instances[sample[k]];
        for (int t0 : transition_frames(templates[size_t(ip.template_index)], method, ip)) {
            pm.profile_transitions++;
            for (int d = -radius; d <= radius; ++d) {
                int t = t0 + d;
                if (t < 1 || t + 1 >= F) continue;
                prof[size_t(d + radius)] += a[size_t(t)];
                prof_n[size_t(d + radius)]++;
            }
        }
    }
    pm.profile.resize(prof.size());
    for (size_t d = 0; d < prof.size(); ++d) pm.profile[d] = prof_n[d] ? float(prof[d] / prof_n[d]) : 0.0f;
    return pm;
}

InstanceTrack instance_track(const std::vector<TemplateMotion>& templates, const Plan& plan, int instance) {
    BL_CHECK(instance >= 0 && size_t(instance) < plan.instances.size());
    InstanceTrack tr;
    tr.instance = instance;
    const InstancePlan& ip = plan.instances[size_t(instance)];
    PlanEvaluator eval(templates, plan);
    tr.accel = accel_track(eval, plan, instance, natural_acceleration(templates[size_t(ip.template_index)]));
    for (size_t g = 0; g < ip.groups.size(); ++g) tr.walks.push_back(plan_walk(plan, instance, int(g)));
    tr.transition_frames = transition_frames(templates[size_t(ip.template_index)], plan.options.method, ip);
    return tr;
}

int choose_strip_first(const InstanceTrack& track, int frames, int strip_frames, int requested) {
    strip_frames = std::clamp(strip_frames, 1, std::max(1, frames));
    const int last_first = std::max(0, frames - strip_frames);
    if (requested >= 0) return std::min(requested, last_first);
    const int before = strip_frames / 2;
    for (int t : track.transition_frames)
        if (t >= before) return std::min(t - before, last_first);
    return std::clamp(frames / 2 - before, 0, last_first);
}

nlohmann::ordered_json plan_metrics_json(const PlanMetrics& m) {
    nlohmann::ordered_json j;
    j["pop_ratio"] = {{"median", m.pop_ratio_median}, {"mean", m.pop_ratio_mean}, {"max", m.pop_ratio},
                      {"fraction_over_2x", m.pop_fraction}, {"sampled_instances", m.sampled_instances}};
    j["seam_stretch"] = {{"mean", m.seam_stretch_mean}, {"max", m.seam_stretch_max}};
    j["constraint_error"] = m.constraint_error;
    j["transitions_per_instance"] = m.transitions_per_instance;
    j["max_overlap_run"] = m.repetition_max;
    j["max_overlap_run_checked"] = m.repetition_checked_max;
    j["overlap_pairs_over_limit"] = m.repetition_pairs_over;
    j["coverage"] = m.coverage;
    j["foot_sliding_mps"] = m.foot_contacts > 0 ? nlohmann::ordered_json(m.foot_sliding_mps) : nlohmann::ordered_json();
    j["foot_contacts"] = m.foot_contacts;
    j["foot_sliding_unit"] = "scene units (m) per second";
    j["foot_sliding_per_body_speed"] =
        m.foot_contacts > 0 && m.body_speed_mps > 0 ? nlohmann::ordered_json(m.foot_sliding_ratio) : nlohmann::ordered_json();
    j["energy"] = m.energy;
    return j;
}

std::string compare_json(const CompareResult& r) {
    nlohmann::ordered_json j;
    for (const MethodResult& m : r.methods) {
        nlohmann::ordered_json o = plan_metrics_json(m.measures.metrics);
        o["pop_frames"] = m.measures.metrics.pop_frames;
        o["transitions"] = m.measures.metrics.transitions_per_instance;
        o["mean_cost_ratio"] = m.measures.mean_cost_ratio;
        o["graph_transitions_per_layer"] = m.measures.graph_transitions;
        o["graph_cost_ratio"] = m.measures.graph_cost_ratio;
        o["seconds"] = m.seconds;
        o["plan_bytes"] = m.plan_bytes;
        j[to_string(m.method)] = o;
    }
    return j.dump(2) + "\n";
}

CompareResult run_compare(const fs::path& scene_file, const CompareOptions& opt) {
    CompareResult res;
    res.strip_frames = std::max(1, opt.strip_frames);
    const SynthMethod order[] = {SynthMethod::naive, SynthMethod::traditional, SynthMethod::layered};
    // One preparation (load, analysis, placement) serves the three methods.
    PipelineOptions po;
    po.out_dir = opt.out_dir;
    std::unique_ptr<PreparedScene> ps = prepare_scene(scene_file, po);
    res.scene_name = ps->desc.name;
    res.dir = ps->out_dir / "compare";
    res.frames = ps->desc.frames;
    res.instances = int(ps->instances.size());
    res.seed = ps->desc.seed;
    if (res.instances == 0) fail(Exit::data, FileLoc{scene_file.string()}, "the scene places no instances");
    if (opt.strip_instance < 0 || opt.strip_instance >= res.instances)
        fail(Exit::usage, {}, "--instance ", opt.strip_instance, " is not an instance of this scene (0..",
             res.instances - 1, ")");
    for (SynthMethod m : order) {
        set_method(*ps, m);
        // Plans go under compare/<method>/ so that the scene's own plan is left alone.
        ps->out_dir = res.dir / to_string(m);
        MethodResult mr;
        mr.method = m;
        SynthesisRun run = synthesize_scene(*ps, false);
        mr.seconds = run.seconds;
        mr.plan_bytes = run.plan_bytes;
        mr.plan_path = ps->plan_path();
        mr.measures = measure_plan(ps->motions, ps->requests, run.plan, opt.max_sampled);
        mr.track = instance_track(ps->motions, run.plan, opt.strip_instance);
        info(to_string(m), ": ", run.seconds, " s synthesis, pop ratio ", mr.measures.metrics.pop_ratio, " (max)");
        res.methods.push_back(std::move(mr));
    }
    res.strip_instance = opt.strip_instance;
    res.strip_first = choose_strip_first(res.methods[1].track, res.frames, res.strip_frames, opt.strip_first);
    res.strip_frames = std::min(res.strip_frames, res.frames - res.strip_first);

    ReportInputs in;
    in.scene = ps.get();
    in.pictures = write_compare_pictures(*in.scene, res);
    if (opt.render) in.strips = render_strips(scene_file, res, opt);
    write_file_atomic(res.dir / "metrics.json", compare_json(res));
    write_report_html(res.dir / "report.html", res, in);
    return res;
}

}  // namespace synth
