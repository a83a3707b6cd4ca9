#include "compare/compare.h"

#include "bank/render_bank.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "base/error.h"
#include "base/file_util.h"
#include "base/log.h"
#include "base/parallel.h"
#include "compare/report.h"
#include "scene/constraints.h"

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

// Every group's jump, by output frame then group (a looping clip's wrap is no jump).
std::vector<TrackJump> track_jumps(const TemplateMotion& tm, Method method, const InstancePlan& ip) {
    std::vector<TrackJump> j;
    for (size_t g = 0; g < ip.groups.size(); ++g) {
        const auto& pieces = ip.groups[g].pieces;
        for (size_t k = 1; k < pieces.size(); ++k) {
            const int p = pieces[k - 1].src_start + pieces[k - 1].length - 1, q = pieces[k].src_start;
            if (!natural_step(layer_of(tm, method, g), p, q)) j.push_back({pieces[k].out_start, int(g), p, q});
        }
    }
    std::sort(j.begin(), j.end(), [](const TrackJump& a, const TrackJump& b) {
        return a.frame != b.frame ? a.frame < b.frame : a.group < b.group;
    });
    return j;
}

// Output frames where a group jumps.
std::vector<int> transition_frames(const TemplateMotion& tm, Method method, const InstancePlan& ip) {
    std::vector<int> t;
    for (const TrackJump& j : track_jumps(tm, method, ip)) t.push_back(j.frame);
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
    for (size_t t = 0; t < templates.size(); ++t)
        step_cache[t].assign(std::max<size_t>(1, templates[t].layers.size()), -1.0);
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
                ratio_sum +=
                    transition_ratio(*tm.anim, L, p, q, step_cache[ti][std::min(g, step_cache[ti].size() - 1)]);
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
    tr.jumps = track_jumps(templates[size_t(ip.template_index)], plan.options.method, ip);
    for (const TrackJump& j : tr.jumps)
        if (tr.transition_frames.empty() || tr.transition_frames.back() != j.frame)
            tr.transition_frames.push_back(j.frame);
    return tr;
}

int choose_strip_first(const InstanceTrack& track, int frames, int strip_frames, int requested) {
    strip_frames = std::clamp(strip_frames, 1, std::max(1, frames));
    const int last_first = std::max(0, frames - strip_frames);
    if (requested >= 0) return std::min(requested, last_first);
    int worst = -1;
    float worst_a = 0;
    for (size_t t = 0; t < track.accel.size(); ++t)
        if (track.accel[t] > worst_a) worst_a = track.accel[t], worst = int(t);
    if (worst < 0) return std::clamp((frames - strip_frames) / 2, 0, last_first);
    // A jump at t0 shows in a_{t0−1} and a_t0: start the second half of the
    // strip at the transition so that the cut falls between two columns.
    int t0 = -1;
    for (int t : track.transition_frames)
        if (t == worst || t == worst + 1) {
            t0 = t;
            break;
        }
    const int first = t0 >= 0 ? t0 - strip_frames / 2 : worst - (strip_frames - 1) / 2;
    return std::clamp(first, 0, last_first);
}

int choose_wrap_first(const InstanceTrack& track, int frames, int strip_frames) {
    if (track.walks.empty() || strip_frames > frames) return -1;
    const std::vector<int32_t>& w = track.walks[0];
    for (size_t t = 1; t < w.size(); ++t) {
        if (w[t] == w[t - 1] + 1) continue;
        const int first = std::clamp(int(t) - strip_frames / 2, 0, frames - strip_frames);
        return first;
    }
    return -1;
}

CloseupCamera frame_box(const Vec3d& lo, const Vec3d& hi, const Vec3d& view, const Vec3d& up_hint, double fov_deg,
                        double aspect, double margin) {
    auto unit_or = [](const Vec3d& a, const Vec3d& fallback) { return norm(a) > 1e-12 ? unit(a) : fallback; };
    const Vec3d fwd = unit_or(view, Vec3d{0, 0, 1});
    Vec3d right = unit_or(cross(fwd, up_hint), Vec3d{});
    if (right == Vec3d{}) right = unit_or(cross(fwd, Vec3d{0, 0, 1}), Vec3d{1, 0, 0});  // looking along up
    const Vec3d up = cross(right, fwd);
    const double ty = std::tan(std::clamp(fov_deg, 1.0, 170.0) * 0.5 * 3.14159265358979 / 180.0),
                 tx = ty * std::max(aspect, 1e-3);
    // Aim at the box's middle in the image plane, then back off until every
    // corner fits: a corner at (u, v) across and w along the view, seen from
    // distance D before the centre, needs |u| ≤ tx (D + w) and |v| ≤ ty (D + w).
    const Vec3d c = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
    double dist = 0;
    for (int k = 0; k < 8; ++k) {
        const Vec3d corner = {k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]};
        const Vec3d d = sub(corner, c);
        const double u = dot(d, right) * margin, v = dot(d, up) * margin, w = dot(d, fwd);
        dist = std::max({dist, std::abs(u) / tx - w, std::abs(v) / ty - w});
    }
    // Never inside the box, and never a degenerate box at distance 0.
    const double extent = norm(sub(hi, lo));
    dist = std::max({dist, 0.5 * extent * 1.01, 1e-3});
    CloseupCamera cam;
    cam.look_at = c;
    cam.position = {c[0] - fwd[0] * dist, c[1] - fwd[1] * dist, c[2] - fwd[2] * dist};
    cam.up = up_hint;
    cam.fov_deg = fov_deg;
    return cam;
}

nlohmann::ordered_json plan_metrics_json(const PlanMetrics& m) {
    nlohmann::ordered_json j;
    j["pop_ratio"] = {{"median", m.pop_ratio_median},
                      {"mean", m.pop_ratio_mean},
                      {"max", m.pop_ratio},
                      {"fraction_over_2x", m.pop_fraction},
                      {"sampled_instances", m.sampled_instances}};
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
    j["foot_sliding_per_body_speed"] = m.foot_contacts > 0 && m.body_speed_mps > 0
                                           ? nlohmann::ordered_json(m.foot_sliding_ratio)
                                           : nlohmann::ordered_json();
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
        o["oracle_constraint_error"] = m.oracle_error;
        o["oracle_ratio"] = m.oracle_error > 0
                                ? nlohmann::ordered_json(m.measures.metrics.constraint_error / m.oracle_error)
                                : nlohmann::ordered_json();
        o["optimality_gap"] =
            m.optimality.instances > 0 ? nlohmann::ordered_json(m.optimality.gap) : nlohmann::ordered_json();
        o["seconds"] = m.seconds;
        o["plan_bytes"] = m.plan_bytes;
        j[to_string(m.method)] = o;
    }
    // The oracle (best-matching source frame at every output frame, smoothness
    // ignored) under the whole-mesh metadata, the floor of every method.
    for (const MethodResult& m : r.methods)
        if (m.method == SynthMethod::traditional) j["oracle"] = {{"constraint_error", m.oracle_error}};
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
    std::vector<Plan> plans;
    for (SynthMethod m : order) {
        set_method(*ps, m);
        // Plans go under compare/<method>/ so that the scene's own plan is left alone.
        ps->out_dir = res.dir / to_string(m);
        MethodResult mr;
        mr.method = m;
        SynthesisRun run = synthesize_scene(*ps, false);
        // backlot-render then renders the strip from these, without preparing the scene again.
        if (opt.render) write_render_files(*ps, run.plan);
        mr.seconds = run.seconds;
        mr.plan_bytes = run.plan_bytes;
        mr.plan_path = ps->plan_path();
        mr.measures = measure_plan(ps->motions, ps->requests, run.plan, opt.max_sampled);
        mr.track = instance_track(ps->motions, run.plan, opt.strip_instance);
        mr.oracle_error = oracle_constraint_error(ps->motions, ps->requests, run.plan.options);
        if (opt.optimality_sampled > 0)
            mr.optimality = optimality_gap(ps->motions, ps->requests, run.plan,
                                           sampled_instances(run.plan.instances.size(), opt.optimality_sampled));
        info(to_string(m), ": ", run.seconds, " s synthesis, pop ratio ", mr.measures.metrics.pop_ratio, " (max)");
        res.methods.push_back(std::move(mr));
        plans.push_back(std::move(run.plan));
    }
    res.strip_instance = opt.strip_instance;
    res.strip_first = choose_strip_first(res.methods[1].track, res.frames, res.strip_frames, opt.strip_first);
    res.strip_frames = std::min(res.strip_frames, res.frames - res.strip_first);
    res.wrap_first = choose_wrap_first(res.methods[0].track, res.frames, res.strip_frames);
    // The flipbook: centred on the strips, holding them.
    if (opt.flipbook_frames > 0) {
        const int n = std::min(res.frames, std::max(opt.flipbook_frames, res.strip_frames));
        const int first = std::clamp(res.strip_first + res.strip_frames / 2 - n / 2, 0, res.frames - n);
        res.flipbook_first = std::min(first, res.strip_first);
        res.flipbook_frames = std::max(first + n, res.strip_first + res.strip_frames) - res.flipbook_first;
    }
    if (opt.render && !opt.scene_camera) {
        // Close-up: the bounds of the instance's moving part over every frame
        // rendered (a flag's cloth, not its still pole: the pops are in what
        // moves), seen along the scene camera's view at the strips' middle.
        std::vector<int> frames;
        for (int f = 0; f < res.strip_frames; ++f) frames.push_back(res.strip_first + f);
        for (int f = 0; f < res.flipbook_frames; ++f) frames.push_back(res.flipbook_first + f);
        std::vector<std::array<float, 3>> vlo, vhi;
        std::vector<float> xyz;
        for (size_t k = 0; k < plans.size(); ++k) {
            PlanEvaluator eval(ps->motions, plans[k]);
            const size_t nv = size_t(eval.num_vertices(res.strip_instance));
            xyz.resize(nv * 3);
            vlo.resize(nv, {1e30f, 1e30f, 1e30f}), vhi.resize(nv, {-1e30f, -1e30f, -1e30f});
            std::vector<int> these = frames;
            if (k == 0 && res.wrap_first >= 0)
                for (int f = 0; f < res.strip_frames; ++f) these.push_back(res.wrap_first + f);
            for (int f : these) {
                instance_world_positions(*ps, eval, res.strip_instance, float(f), xyz.data());
                for (size_t v = 0; v < nv; ++v)
                    for (size_t a = 0; a < 3; ++a)
                        if (std::isfinite(xyz[v * 3 + a]))
                            vlo[v][a] = std::min(vlo[v][a], xyz[v * 3 + a]),
                            vhi[v][a] = std::max(vhi[v][a], xyz[v * 3 + a]);
            }
        }
        auto travel = [&](size_t v) {
            double s2 = 0;
            for (size_t a = 0; a < 3; ++a) s2 += double(vhi[v][a] - vlo[v][a]) * double(vhi[v][a] - vlo[v][a]);
            return vlo[v][0] <= vhi[v][0] ? std::sqrt(s2) : -1.0;
        };
        double most = 0;
        for (size_t v = 0; v < vlo.size(); ++v) most = std::max(most, travel(v));
        Vec3d lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
        for (size_t v = 0; v < vlo.size(); ++v) {
            const double t = travel(v);
            if (t < 0 || (most > 0 && t < 0.2 * most)) continue;  // a still instance keeps every vertex
            for (size_t a = 0; a < 3; ++a)
                lo[a] = std::min(lo[a], double(vlo[v][a])), hi[a] = std::max(hi[a], double(vhi[v][a]));
        }
        if (lo[0] <= hi[0]) {
            const CameraPose view = camera_at(ps->desc.camera, res.strip_first + 0.5 * res.strip_frames);
            res.camera = frame_box(lo, hi, sub(view.look_at, view.position), view.up, view.fov_deg,
                                   double(opt.render_width) / double(opt.render_height));
        }
    }

    ReportInputs in;
    in.scene = ps.get();
    in.pictures = write_compare_pictures(*in.scene, res);
    if (opt.render) in.rendered = render_strips(scene_file, res, opt);
    write_file_atomic(res.dir / "metrics.json", compare_json(res));
    write_report_html(res.dir / "report.html", res, in);
    return res;
}

}  // namespace synth
