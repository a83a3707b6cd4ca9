#include <algorithm>
#include <cmath>
#include <numeric>

#include "base/error.h"
#include "base/parallel.h"
#include "synthesis/internal.h"
#include "synthesis/plan.h"

namespace synth {

using Method = SynthesisOptions::Method;

namespace {

float percentile99(std::vector<float> v) {
    if (v.empty()) return 0.0f;
    std::sort(v.begin(), v.end());
    size_t k = size_t(std::ceil(0.99 * double(v.size()))) - 1;
    return v[std::min(k, v.size() - 1)];
}

struct Edge {
    int32_t a, b;
    float rest, lo, hi;
};

}  // namespace

float frame_acceleration(const float* prev, const float* cur, const float* next, int N) {
    double s = 0;
    for (int k = 0; k < N * 3; ++k) {
        double a = double(next[k]) - 2.0 * cur[k] + prev[k];
        s += a * a;
    }
    return N > 0 ? float(std::sqrt(s / N)) : 0.0f;
}

std::vector<float> acceleration_track(const float* frames, int n, int num_vertices) {
    std::vector<float> a;
    size_t stride = size_t(num_vertices) * 3;
    for (int t = 1; t + 1 < n; ++t)
        a.push_back(frame_acceleration(frames + size_t(t - 1) * stride, frames + size_t(t) * stride,
                                       frames + size_t(t + 1) * stride, num_vertices));
    return a;
}

float source_acceleration(const MeshAnimation& anim) {
    return percentile99(acceleration_track(anim.positions.data(), anim.num_frames, anim.num_vertices));
}

float natural_acceleration(const TemplateMotion& tm) {
    const MeshAnimation& A = *tm.anim;
    if (!tm.dynamic) return source_acceleration(A);
    return percentile99(acceleration_track(tm.played_frames(), A.num_frames, A.num_vertices));
}

std::vector<size_t> sampled_instances(size_t n, int max_sampled) {
    size_t ns = std::min(n, size_t(std::max(1, max_sampled)));
    std::vector<size_t> sample(ns);
    for (size_t k = 0; k < ns; ++k) sample[k] = k * n / ns;
    return sample;
}

namespace {

// ---- plan-level metrics over every instance --------------------------------
void plan_level_metrics(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                        const Plan& plan, PlanMetrics& m) {
    const SynthesisOptions& o = plan.options;
    const size_t n = plan.instances.size();
    const int frames = o.frames;
    double cerr = 0, trans = 0, energy = 0;
    std::vector<std::vector<std::vector<uint8_t>>> used(templates.size());
    // Per template and group: the arrows c of its source frames (computed once).
    std::vector<std::vector<std::vector<Vec3f>>> metas(templates.size());
    for (size_t ti = 0; ti < templates.size(); ++ti)
        for (int g = 0; g < detail::group_count(templates[ti], o.method); ++g)
            metas[ti].push_back(
                detail::group_metadata(templates[ti], detail::layer_for(templates[ti], o.method, g), o.speed_ref_mps));
    for (size_t i = 0; i < n; ++i) {
        const InstancePlan& ip = plan.instances[i];
        const TemplateMotion& tm = templates[size_t(ip.template_index)];
        std::vector<Vec3f> target = detail::request_target(tm, requests[i], o);
        if (!ip.clock.empty() && !requests[i].locomotion.clock.empty()) {
            // A clocked walk's pieces count walk frames: read the target where the clock is.
            int walk = frames;
            for (const GroupTrack& g : ip.groups)
                if (!g.pieces.empty()) walk = std::max(walk, g.pieces.back().out_start + g.pieces.back().length);
            target = detail::clocked_target(requests[i].locomotion, target, walk);
        }
        auto& u = used[size_t(ip.template_index)];
        if (u.empty()) u.assign(ip.groups.size(), std::vector<uint8_t>(size_t(tm.anim->num_frames), 0));
        double ci = 0;
        for (size_t g = 0; g < ip.groups.size(); ++g) {
            const std::vector<Vec3f>& meta = metas[size_t(ip.template_index)][g];
            float share = detail::group_share(tm, o.method, int(g));
            const GroupTrack& tr = ip.groups[g];
            const Layer& L = detail::layer_for(tm, o.method, int(g));
            for (size_t k = 1; k < tr.pieces.size(); ++k)
                trans +=
                    natural_step(L, tr.pieces[k - 1].src_start + tr.pieces[k - 1].length - 1, tr.pieces[k].src_start)
                        ? 0.0
                        : 1.0;
            double cg = 0;
            for (const Piece& p : tr.pieces)
                for (int k = 0; k < p.length; ++k) {
                    cg += detail::arrow_distance(meta[size_t(p.src_start + k)], target[size_t(p.out_start + k)]);
                    u[g][size_t(p.src_start + k)] = 1;
                }
            ci += share * cg / frames;
        }
        cerr += ci;
        energy += ip.energy;
    }
    m.constraint_error = float(cerr / double(n));
    m.transitions_per_instance = float(trans / double(n));
    m.energy = float(energy / double(n));
    {
        double cov = 0;
        int cnt = 0;
        for (auto& tg : used)
            for (auto& g : tg) {
                cov += double(std::count(g.begin(), g.end(), uint8_t(1))) / double(g.size());
                ++cnt;
            }
        m.coverage = cnt ? float(cov / cnt) : 0.0f;
    }
    std::vector<int32_t> nn = nearest_neighbours(plan);
    for (size_t i = 0; i < n; ++i) {
        if (nn[i] < 0) continue;
        int r = shared_run(templates, plan, int(i), nn[i], 1);
        m.repetition_max = std::max(m.repetition_max, r);
        int rc = o.overlap_piece > 1 ? shared_run(templates, plan, int(i), nn[i], o.overlap_piece) : r;
        m.repetition_checked_max = std::max(m.repetition_checked_max, rc);
        if (o.overlap_run > 0 && rc >= o.overlap_run) m.repetition_pairs_over++;
    }
}

// Per template: a_src (dynamic: on the in-place motion), cross-group edges with their source ranges.
struct TplInfo {
    float a_src = 0;
    std::vector<Edge> seam;
    float ground = 0, contact_eps = 0;
    // Vertices that leave the ground somewhere in the cycle: feet. One that
    // never lifts (a belly, a dragged tail) slides by nature, not by a lock.
    std::vector<uint8_t> lifts;
    bool ready = false;
};

// Cross-group edges of the layered method, with their lengths' range over the source.
std::vector<Edge> seam_edges(const TemplateMotion& tm) {
    const MeshAnimation& A = *tm.anim;
    std::vector<Edge> seam;
    for (const auto& e : detail::cross_group_edges(tm)) {
        Edge ed{e[0], e[1], 0, 1e30f, 0};
        for (int f = 0; f < A.num_frames; ++f) {
            Vec3f p = A.vertex(f, e[0]), q = A.vertex(f, e[1]);
            float len = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                  (p[2] - q[2]) * (p[2] - q[2]));
            if (f == 0) ed.rest = len;
            ed.lo = std::min(ed.lo, len);
            ed.hi = std::max(ed.hi, len);
        }
        if (ed.rest > 0) seam.push_back(ed);
    }
    return seam;
}

void fill_template_info(const TemplateMotion& tm, Method method, TplInfo& ti_info) {
    const MeshAnimation& A = *tm.anim;
    ti_info.a_src = natural_acceleration(tm);
    auto b = tm.bounds();
    ti_info.ground = b[0][1];
    ti_info.contact_eps = 0.02f * (b[1][1] - b[0][1]);
    // A walker's ground as its gait found it (a low percentile of the frames' lowest points).
    if (tm.dynamic && tm.gait.contact) ti_info.ground = tm.gait.ground;
    ti_info.lifts.assign(size_t(A.num_vertices), 0);
    {
        std::vector<float> src = tm.dynamic ? in_place_positions(A) : A.positions;
        for (int f = 0; f < A.num_frames; ++f)
            for (int v = 0; v < A.num_vertices; ++v)
                if (src[(size_t(f) * A.num_vertices + v) * 3 + 1] > ti_info.ground + ti_info.contact_eps)
                    ti_info.lifts[size_t(v)] = 1;
    }
    if (method == Method::layered && int(tm.group_of_vertex.size()) == A.num_vertices) ti_info.seam = seam_edges(tm);
}

/// One sampled instance's sums over its frames.
struct Acc {
    float pop = 0;
    double over = 0, frames = 0, seam_sum = 0, seam_n = 0, slide_sum = 0, slide_n = 0, speed_sum = 0, speed_n = 0;
    float seam_max = 0;
};

// ---- per-vertex metrics of one sampled instance (k-th of the sample)
void sample_instance(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                     const Plan& plan, const PlanEvaluator& eval, const TplInfo& ti, size_t i, size_t k, Acc& a,
                     std::vector<std::vector<float>>* tracks) {
    const SynthesisOptions& o = plan.options;
    const int frames = o.frames;
    const InstancePlan& ip = plan.instances[i];
    const TemplateMotion& tm = templates[size_t(ip.template_index)];
    int N = tm.anim->num_vertices;
    std::vector<float> win[3];
    for (auto& w : win) w.resize(size_t(N) * 3);
    std::vector<float> heights(static_cast<size_t>(N));
    // Rolling window of three evaluated frames: memory stays at 3 N.
    for (int t = 0; t < frames; ++t) {
        std::vector<float>& cur = win[t % 3];
        eval.evaluate(int(i), float(t), cur.data());
        if (t >= 2) {
            float at = frame_acceleration(win[(t - 2) % 3].data(), win[(t - 1) % 3].data(), cur.data(), N);
            // Dynamic: the root path is included (uniform root motion adds nothing).
            // A stride-matched walk played faster than authored accelerates by the
            // rate squared with no pop at all: its natural level is the clip's at
            // that rate (never below the authored one: slow playback earns nothing).
            float natural = ti.a_src;
            if (ip.clock.size() == size_t(frames) && t - 2 >= 0) {
                float step = 0.5f * (ip.clock[size_t(t)] - ip.clock[size_t(t - 2)]);
                natural *= std::max(1.0f, step * step);  // source frames per output frame, squared
            }
            float ratio = natural > 0 ? at / natural : 0.0f;
            a.pop = std::max(a.pop, ratio);
            a.over += at > 2.0f * natural ? 1 : 0;
            if (tracks) (*tracks)[k][size_t(t - 1)] = ratio;
            a.frames += 1;
        }
        for (const Edge& ed : ti.seam) {
            const float* p = cur.data() + size_t(ed.a) * 3;
            const float* q = cur.data() + size_t(ed.b) * 3;
            float len = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                  (p[2] - q[2]) * (p[2] - q[2]));
            float ex = std::max({0.0f, len - ed.hi, ed.lo - len}) / ed.rest;
            a.seam_sum += ex;
            a.seam_n += 1;
            a.seam_max = std::max(a.seam_max, ex);
        }
        // A flyer has no feet to slide.
        const bool grounded = !tm.gait.flies();
        // Scene units: the instance's scale maps template-local units to the world.
        const double to_world = requests[i].scale > 0 ? double(requests[i].scale) : 1.0;
        if (tm.dynamic && grounded && t >= 1 && !ip.root_path.empty()) {
            const RootPose& r0 = ip.root_path[size_t(t - 1)];
            const RootPose& r1 = ip.root_path[size_t(t)];
            a.speed_sum += std::hypot(r1.x - r0.x, r1.z - r0.z) * o.fps * to_world;
            a.speed_n += 1;
        }
        if (tm.dynamic && grounded && t >= 1) {
            // Foot sliding: lowest 5 % of vertices that touch the ground in both frames.
            const std::vector<float>& pr = win[(t - 1) % 3];
            for (int v = 0; v < N; ++v) heights[size_t(v)] = cur[size_t(v) * 3 + 1];
            size_t kth = size_t(std::max(0, int(0.05 * N) - 1));
            std::nth_element(heights.begin(), heights.begin() + long(kth), heights.end());
            float cut = std::min(heights[kth], ti.ground + ti.contact_eps);
            for (int v = 0; v < N; ++v) {
                float y0 = pr[size_t(v) * 3 + 1], y1 = cur[size_t(v) * 3 + 1];
                if (y1 > cut || y0 > ti.ground + ti.contact_eps || !ti.lifts[size_t(v)]) continue;
                float dx = cur[size_t(v) * 3] - pr[size_t(v) * 3];
                float dz = cur[size_t(v) * 3 + 2] - pr[size_t(v) * 3 + 2];
                a.slide_sum += std::sqrt(dx * dx + dz * dz) * o.fps * to_world;
                a.slide_n += 1;
            }
        }
    }
}

// The sampled instances' sums into the plan's metrics.
void add_sampled(const std::vector<Acc>& acc, PlanMetrics& m) {
    const size_t ns = acc.size();
    double pop_sum = 0, over = 0, fr = 0, seam_sum = 0, seam_n = 0, slide_sum = 0, slide_n = 0, speed_sum = 0,
           speed_n = 0;
    for (const Acc& a : acc) {
        m.pop_ratio = std::max(m.pop_ratio, a.pop);
        pop_sum += a.pop;
        over += a.over;
        fr += a.frames;
        seam_sum += a.seam_sum;
        seam_n += a.seam_n;
        slide_sum += a.slide_sum;
        slide_n += a.slide_n;
        speed_sum += a.speed_sum;
        speed_n += a.speed_n;
        m.seam_stretch_max = std::max(m.seam_stretch_max, a.seam_max);
    }
    m.pop_ratio_mean = float(pop_sum / double(ns));
    std::vector<float> pops;
    for (const Acc& a : acc) pops.push_back(a.pop);
    if (!pops.empty()) {
        std::sort(pops.begin(), pops.end());
        size_t mid = pops.size() / 2;
        m.pop_ratio_median = pops.size() % 2 ? pops[mid] : 0.5f * (pops[mid - 1] + pops[mid]);
    }
    m.pop_fraction = fr > 0 ? float(over / fr) : 0.0f;
    m.pop_frames = int64_t(over);
    m.sampled_frames = int64_t(fr);
    m.seam_stretch_mean = seam_n > 0 ? float(seam_sum / seam_n) : 0.0f;
    m.foot_sliding_mps = slide_n > 0 ? float(slide_sum / slide_n) : 0.0f;
    m.foot_contacts = int64_t(slide_n);
    m.body_speed_mps = speed_n > 0 ? float(speed_sum / speed_n) : 0.0f;
    m.foot_sliding_ratio = slide_n > 0 && m.body_speed_mps > 0 ? m.foot_sliding_mps / m.body_speed_mps : 0.0f;
}

}  // namespace

PlanMetrics compute_metrics(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                            const Plan& plan, int max_sampled, std::vector<std::vector<float>>* tracks) {
    PlanMetrics m;
    const SynthesisOptions& o = plan.options;
    size_t n = plan.instances.size();
    int frames = o.frames;
    if (n == 0) return m;
    BL_CHECK(requests.size() == n);
    plan_level_metrics(templates, requests, plan, m);

    // ---- per-vertex metrics on a sample ------------------------------------------
    const std::vector<size_t> sample = sampled_instances(n, max_sampled);
    const size_t ns = sample.size();
    if (tracks) tracks->assign(ns, std::vector<float>(size_t(frames), 0.0f));
    m.sampled_instances = int(ns);
    PlanEvaluator eval(templates, plan);
    std::vector<TplInfo> info(templates.size());
    for (size_t k : sample) {
        int ti = plan.instances[k].template_index;
        TplInfo& ti_info = info[size_t(ti)];
        if (ti_info.ready) continue;
        ti_info.ready = true;
        fill_template_info(templates[size_t(ti)], o.method, ti_info);
    }
    if (!templates.empty()) m.a_src = info[size_t(plan.instances[sample[0]].template_index)].a_src;

    std::vector<Acc> acc(ns);
    parallel_for(0, int64_t(ns), 1, [&](int64_t b, int64_t e) {
        for (int64_t k = b; k < e; ++k) {
            size_t i = sample[size_t(k)];
            sample_instance(templates, requests, plan, eval, info[size_t(plan.instances[i].template_index)], i,
                            size_t(k), acc[size_t(k)], tracks);
        }
    });
    add_sampled(acc, m);
    return m;
}

}  // namespace synth
