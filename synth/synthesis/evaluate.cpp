#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>

#include "base/error.h"
#include "synthesis/internal.h"
#include "synthesis/plan.h"

namespace synth {

using Method = SynthesisOptions::Method;

PlanEvaluator::SeamWeights compute_seam_weights(const MeshAnimation& anim, const std::vector<int32_t>& group_of_vertex,
                                                int num_groups, float band, const std::vector<uint8_t>& still) {
    int N = anim.num_vertices;
    PlanEvaluator::SeamWeights sw;
    sw.offsets.assign(size_t(N) + 1, 0);
    // Adjacency (CSR) with rest-frame edge lengths.
    const std::vector<std::array<int32_t, 2>> edges =
        detail::mesh_edges(anim.triangles, [](int32_t, int32_t) { return true; });
    std::vector<int32_t> adj_start(size_t(N) + 1, 0), adj;
    std::vector<float> adj_len;
    for (auto& e : edges) {
        adj_start[size_t(e[0]) + 1]++;
        adj_start[size_t(e[1]) + 1]++;
    }
    for (int v = 0; v < N; ++v) adj_start[size_t(v) + 1] += adj_start[size_t(v)];
    adj.resize(size_t(adj_start[size_t(N)]));
    adj_len.resize(adj.size());
    {
        std::vector<int32_t> fill(adj_start.begin(), adj_start.end() - 1);
        for (auto& e : edges) {
            Vec3f a = anim.vertex(0, e[0]), b = anim.vertex(0, e[1]);
            float len = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                  (a[2] - b[2]) * (a[2] - b[2]));
            adj[size_t(fill[size_t(e[0])])] = e[1];
            adj_len[size_t(fill[size_t(e[0])]++)] = len;
            adj[size_t(fill[size_t(e[1])])] = e[0];
            adj_len[size_t(fill[size_t(e[1])]++)] = len;
        }
    }
    // Per vertex: (group, raw weight); own group 1, others fall off with
    // distance. A still group lends no frames, and its seams bound the other
    // bands: no band crosses a still group, and one that reaches towards a
    // still group's seam ends half-way to it, so that the vertices beside a
    // still group show their own group's motion alone (their neighbours'
    // frames would play their own poses at other times there, and the seam
    // with the group that cannot follow would tear).
    std::vector<std::vector<std::pair<int32_t, float>>> near(static_cast<size_t>(N));
    for (int v = 0; v < N; ++v) near[size_t(v)].push_back({group_of_vertex[size_t(v)], 1.0f});
    if (band > 0.0f && num_groups > 1) {
        const float inf = std::numeric_limits<float>::infinity();
        auto is_still = [&](int32_t g) { return size_t(g) < still.size() && still[size_t(g)] != 0; };
        // Per vertex: (distance, group) of every other group's seam within reach.
        std::vector<std::vector<std::pair<float, int32_t>>> seams_at{size_t(N)};
        std::vector<float> dist(size_t(N), inf);
        std::vector<int32_t> touched;
        using Item = std::pair<float, int32_t>;
        const float reach = 2.0f * band;  // a still seam up to here still shortens a band
        for (int g = 0; g < num_groups; ++g) {
            // Multi-source Dijkstra from g's boundary vertices, bounded by the reach.
            std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
            for (int v = 0; v < N; ++v) {
                if (group_of_vertex[size_t(v)] != g) continue;
                for (int32_t k = adj_start[size_t(v)]; k < adj_start[size_t(v) + 1]; ++k)
                    if (group_of_vertex[size_t(adj[size_t(k)])] != g) {
                        dist[size_t(v)] = 0.0f;
                        touched.push_back(v);
                        pq.push({0.0f, v});
                        break;
                    }
            }
            while (!pq.empty()) {
                auto [d, v] = pq.top();
                pq.pop();
                if (d > dist[size_t(v)]) continue;
                const int32_t gv = group_of_vertex[size_t(v)];
                if (gv != g && is_still(gv)) continue;  // into a still group, not through it
                for (int32_t k = adj_start[size_t(v)]; k < adj_start[size_t(v) + 1]; ++k) {
                    int32_t u = adj[size_t(k)];
                    if (group_of_vertex[size_t(u)] == g) continue;
                    float nd = d + adj_len[size_t(k)];
                    if (nd < reach && nd < dist[size_t(u)]) {
                        if (dist[size_t(u)] == inf) touched.push_back(u);
                        dist[size_t(u)] = nd;
                        pq.push({nd, u});
                    }
                }
            }
            for (int32_t v : touched) {
                if (group_of_vertex[size_t(v)] != g) seams_at[size_t(v)].push_back({dist[size_t(v)], g});
                dist[size_t(v)] = inf;
            }
            touched.clear();
        }
        for (int v = 0; v < N; ++v) {
            float to_still = inf;
            for (auto [d, g] : seams_at[size_t(v)])
                if (is_still(g)) to_still = std::min(to_still, d);
            for (auto [d, g] : seams_at[size_t(v)]) {
                if (is_still(g)) continue;
                // Against moving groups' seams the bands overlap:
                // narrow groups side by side (a banner cut into stripes) need
                // the band's width to part smoothly.
                const float b = std::min(band, 0.5f * (d + to_still));
                if (!(d < b)) continue;
                float sd = d / b;
                float w = 1.0f - 3.0f * sd * sd + 2.0f * sd * sd * sd;
                if (w > 1e-4f) near[size_t(v)].push_back({g, w});
            }
        }
    }
    for (int v = 0; v < N; ++v) {
        auto& l = near[size_t(v)];
        std::stable_sort(l.begin() + 1, l.end(), [](auto& a, auto& b) { return a.second > b.second; });
        if (l.size() > 4) l.resize(4);
        float sum = 0.0f;
        for (auto& gw : l) sum += gw.second;
        for (auto& gw : l) {
            sw.groups.push_back(gw.first);
            sw.weights.push_back(gw.second / sum);
        }
        sw.offsets[size_t(v) + 1] = int32_t(sw.groups.size());
    }
    return sw;
}

namespace detail {
PlanEvaluator::SeamWeights template_seam_weights(const TemplateMotion& tm, Method method, float seam_band) {
    const int N = tm.anim->num_vertices, S = group_count(tm, method);
    std::vector<int32_t> gov(size_t(N), 0);
    if (method == Method::layered) {
        if (int(tm.group_of_vertex.size()) == N) {
            gov = tm.group_of_vertex;
        } else {
            for (int g = 0; g < S; ++g)
                for (int32_t v : tm.layers[size_t(g)].vertices) gov[size_t(v)] = g;
        }
    }
    float band = 0.0f;
    if (method == Method::layered && S > 1 && seam_band > 0.0f) {
        auto b = tm.bounds();
        float dx = b[1][0] - b[0][0], dy = b[1][1] - b[0][1], dz = b[1][2] - b[0][2];
        band = seam_band * std::sqrt(dx * dx + dy * dy + dz * dz);
    }
    std::vector<uint8_t> still(size_t(S), 0);
    for (int g = 0; g < S; ++g) still[size_t(g)] = !layer_for(tm, method, g).responds;
    return compute_seam_weights(*tm.anim, gov, S, band, still);
}
}  // namespace detail

namespace {
// Walk frames every group of a plan instance covers.
int walk_frames_of(const InstancePlan& ip) {
    int n = 0;
    for (const GroupTrack& g : ip.groups)
        if (!g.pieces.empty()) {
            int e = g.pieces.back().out_start + g.pieces.back().length;
            n = n == 0 ? e : std::min(n, e);
        }
    return n;
}
}  // namespace

struct PlanEvaluator::TemplateData {
    int N = 0, F = 0, S = 1;
    const float* X = nullptr;    // F by N by 3 frames evaluated (in-place for dynamic)
    std::vector<uint8_t> loops;  // per group
    SeamWeights seams;
    std::vector<std::vector<int32_t>> solo;  // per group: vertices shown by that group alone
    std::vector<int32_t> mixed;              // vertices blended across groups
};

namespace {
// Which vertices one group alone shows, and which blend across groups.
void split_solo(PlanEvaluator::TemplateData& d);
}  // namespace

PlanEvaluator::PlanEvaluator(const std::vector<TemplateMotion>& templates, const Plan& plan) : m_plan(&plan) {
    Method method = plan.options.method;
    for (const TemplateMotion& tm : templates) {
        m_data.push_back(std::make_unique<TemplateData>());
        TemplateData* d = m_data.back().get();
        d->N = tm.anim->num_vertices;
        d->F = tm.anim->num_frames;
        d->S = detail::group_count(tm, method);
        d->X = tm.played_frames();
        for (int g = 0; g < d->S; ++g) d->loops.push_back(detail::layer_for(tm, method, g).loops);
        d->seams = detail::template_seam_weights(tm, method, plan.options.seam_band);
        split_solo(*d);
    }
    init_walks();
}

// Per instance, the walk length and curve lookups of clocked path walks.
void PlanEvaluator::init_walks() {
    const Plan& plan = *m_plan;
    m_curves.resize(plan.instances.size());
    m_walk_frames.assign(plan.instances.size(), 0);
    for (size_t i = 0; i < plan.instances.size(); ++i) {
        const InstancePlan& ip = plan.instances[i];
        m_walk_frames[i] = walk_frames_of(ip);
        if (!ip.clock.empty() && ip.curve.points.size() >= 2) m_curves[i] = std::make_unique<CurveSampler>(ip.curve);
    }
}

PlanEvaluator::PlanEvaluator(const std::vector<EvaluatorTemplate>& templates, const Plan& plan) : m_plan(&plan) {
    for (const EvaluatorTemplate& t : templates) {
        m_data.push_back(std::make_unique<TemplateData>());
        TemplateData* d = m_data.back().get();
        d->N = t.num_vertices, d->F = t.num_frames, d->S = t.num_groups;
        d->X = t.frames;
        d->loops = t.loops;
        d->seams = t.seams;
        BL_CHECK(int(d->loops.size()) == d->S && d->seams.offsets.size() == size_t(d->N) + 1);
        split_solo(*d);
    }
    init_walks();
}

namespace {
void split_solo(PlanEvaluator::TemplateData& d) {
    d.solo.resize(size_t(d.S));
    for (int v = 0; v < d.N; ++v) {
        if (d.seams.offsets[size_t(v) + 1] - d.seams.offsets[size_t(v)] == 1)
            d.solo[size_t(d.seams.groups[size_t(d.seams.offsets[size_t(v)])])].push_back(v);
        else
            d.mixed.push_back(v);
    }
}
}  // namespace

PlanEvaluator::~PlanEvaluator() = default;

int PlanEvaluator::num_vertices(int instance) const {
    return m_data[size_t(m_plan->instances[size_t(instance)].template_index)]->N;
}

const PlanEvaluator::SeamWeights& PlanEvaluator::seam_weights(int template_index) const {
    return m_data[size_t(template_index)]->seams;
}

void PlanEvaluator::Mix::add(int32_t f, float w) {
    if (w == 0.0f) return;
    for (int i = 0; i < n; ++i)
        if (frame[i] == f) {
            weight[i] += w;
            return;
        }
    frame[n] = f;
    weight[n++] = w;
}

int PlanEvaluator::num_groups(int template_index) const { return m_data[size_t(template_index)]->S; }
int PlanEvaluator::num_frames(int template_index) const { return m_data[size_t(template_index)]->F; }
const float* PlanEvaluator::local_frames(int template_index) const { return m_data[size_t(template_index)]->X; }

namespace {

using FrameMix = PlanEvaluator::Mix;

// Source frames (and weights) one track shows at integer output frame t.
void track_at(const GroupTrack& track, int t, int F, float scale, FrameMix& mix) {
    auto it = std::upper_bound(track.pieces.begin(), track.pieces.end(), t,
                               [](int tt, const Piece& p) { return tt < p.out_start; });
    size_t k = size_t(it - track.pieces.begin()) - 1;
    const Piece& p = track.pieces[k];
    int i = t - p.out_start;
    int src = p.src_start + i;
    if (k > 0 && i < p.blend) {
        const Piece& prev = track.pieces[k - 1];
        // The motion we left keeps playing from its last frame and fades out
        // (past the clip's end as the piece says: detail::continuation).
        float a = blend_weight(i, p.blend);
        int32_t frames[detail::MAX_CONTINUATION];
        float weights[detail::MAX_CONTINUATION];
        int nc = detail::continuation(prev.src_start + prev.length + i, F, p.past_end, frames, weights);
        for (int c = 0; c < nc; ++c) mix.add(frames[c], scale * a * weights[c]);
        mix.add(src, scale * (1.0f - a));
    } else {
        mix.add(src, scale);
    }
}

}  // namespace

void detail::track_mix(const GroupTrack& track, int t, int F, FrameMix& mix) {
    mix.n = 0;
    if (!track.pieces.empty()) track_at(track, t, F, 1.0f, mix);
}

void PlanEvaluator::group_mixes(int instance, float t, Mix* mixes) const {
    const InstancePlan& ip = m_plan->instances[size_t(instance)];
    const TemplateData& d = *m_data[size_t(ip.template_index)];
    int frames = m_plan->frames();
    t = std::clamp(t, 0.0f, float(frames - 1));
    if (!ip.clock.empty()) {
        // A clocked walk: output frame t shows walk time clock(t) (linear between frames).
        int a = int(std::floor(t)), b = std::min(a + 1, frames - 1);
        float u = ip.clock[size_t(a)] + (t - float(a)) * (ip.clock[size_t(b)] - ip.clock[size_t(a)]);
        frames = std::max(1, m_walk_frames[size_t(instance)]);
        t = std::clamp(u, 0.0f, float(frames - 1));
    }
    int t0 = int(std::floor(t));
    float f = t - float(t0);
    int t1 = std::min(t0 + 1, frames - 1);
    for (int g = 0; g < d.S; ++g) {
        mixes[g] = Mix{};
        track_at(ip.groups[size_t(g)], t0, d.F, 1.0f - f, mixes[size_t(g)]);
        if (f > 0.0f) track_at(ip.groups[size_t(g)], t1, d.F, f, mixes[size_t(g)]);
    }
}

bool PlanEvaluator::root_pose_at(int instance, float t, float& x, float& z, float& heading) const {
    const InstancePlan& ip = m_plan->instances[size_t(instance)];
    if (ip.root_path.empty()) return false;
    int frames = m_plan->frames();
    t = std::clamp(t, 0.0f, float(frames - 1));
    int t0 = int(std::floor(t));
    float f = t - float(t0);
    int t1 = std::min(t0 + 1, frames - 1);
    // Linear between output frames; the heading the short way round.
    const RootPose& a = ip.root_path[size_t(t0)];
    const RootPose& b = ip.root_path[size_t(t1)];
    x = a.x + f * (b.x - a.x), z = a.z + f * (b.z - a.z);
    heading = a.heading + f * std::remainder(b.heading - a.heading, 2.0f * float(M_PI));
    return true;
}

void PlanEvaluator::evaluate(int instance, float t, float* xyz) const {
    const InstancePlan& ip = m_plan->instances[size_t(instance)];
    const TemplateData& d = *m_data[size_t(ip.template_index)];
    // Up to 16 groups on the stack: evaluation runs per vertex buffer in hot render loops.
    FrameMix local[16];
    std::vector<FrameMix> heap;
    FrameMix* mixes = local;
    if (d.S > 16) {
        heap.resize(size_t(d.S));
        mixes = heap.data();
    }
    group_mixes(instance, t, mixes);
    size_t stride = size_t(d.N) * 3;
    // The render accel (render/embree/shared_geometry.cpp) sums in this order too.
    auto at = [&](const FrameMix& m, int v, float* out) {
        float x = 0, y = 0, z = 0;
        for (int k = 0; k < m.n; ++k) {
            const float* p = d.X + size_t(m.frame[k]) * stride + size_t(v) * 3;
            x += m.weight[k] * p[0];
            y += m.weight[k] * p[1];
            z += m.weight[k] * p[2];
        }
        out[0] = x;
        out[1] = y;
        out[2] = z;
    };
    for (int g = 0; g < d.S; ++g)
        for (int32_t v : d.solo[size_t(g)]) at(mixes[size_t(g)], v, xyz + size_t(v) * 3);
    for (int32_t v : d.mixed) {
        float acc[3] = {0, 0, 0}, tmp[3];
        for (int32_t k = d.seams.offsets[size_t(v)]; k < d.seams.offsets[size_t(v) + 1]; ++k) {
            at(mixes[size_t(d.seams.groups[size_t(k)])], v, tmp);
            float w = d.seams.weights[size_t(k)];
            acc[0] += w * tmp[0];
            acc[1] += w * tmp[1];
            acc[2] += w * tmp[2];
        }
        std::copy(acc, acc + 3, xyz + size_t(v) * 3);
    }
    if (const CurveSampler* curve = m_curves[size_t(instance)].get()) {
        // Bend the body along its path: each vertex keeps its offsets along
        // and across the forward axis, the along-offset taken on the curve.
        const float t_out = std::clamp(t, 0.0f, float(m_plan->frames() - 1));
        int a = int(std::floor(t_out)), b = std::min(a + 1, m_plan->frames() - 1);
        double s = ip.arclength[size_t(a)] + (t_out - float(a)) * (ip.arclength[size_t(b)] - ip.arclength[size_t(a)]);
        const float fx = std::cos(ip.facing), fz = -std::sin(ip.facing);
        for (int v = 0; v < d.N; ++v) {
            float* p = xyz + size_t(v) * 3;
            double along = p[0] * fx + p[2] * fz, side = -p[0] * fz + p[2] * fx;
            auto c = curve->position(s + along);
            auto tg = curve->tangent(s + along);
            p[0] = float(c[0] - side * tg[1]);
            p[1] = float(p[1] + c[1]);
            p[2] = float(c[2] + side * tg[0]);
        }
        return;
    }
    float rx, rz, h;
    if (root_pose_at(instance, t, rx, rz, h)) {
        // Pose the in-place motion at the root.
        float c = std::cos(h), s = std::sin(h);
        for (int v = 0; v < d.N; ++v) {
            float* p = xyz + size_t(v) * 3;
            float x = p[0], z = p[2];
            p[0] = c * x + s * z + rx;
            p[2] = -s * x + c * z + rz;
        }
    }
}

}  // namespace synth
