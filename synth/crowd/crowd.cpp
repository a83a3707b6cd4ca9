#include "crowd/crowd.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "base/error.h"
#include "scene/constraints.h"
#include "scene/random.h"

namespace synth {
namespace {

constexpr double GOLDEN = 0.6180339887498949;

double max_scale(const PathDesc& p) { return std::max(p.scale.min, p.scale.max); }

double path_length(const PathDesc& p) {
    double L = 0;
    for (size_t i = 1; i < p.points.size(); ++i)
        L += std::hypot(p.points[i][0] - p.points[i - 1][0], p.points[i][1] - p.points[i - 1][1]);
    if (p.loop && p.points.size() > 2)
        L += std::hypot(p.points.front()[0] - p.points.back()[0], p.points.front()[1] - p.points.back()[1]);
    return L;
}

// Stride done over the natural cycle from `phase`, at walk time u (source frames).
struct Stride {
    const std::vector<float>* advance = nullptr;
    int phase = 0;
    double cycle = 0;  // one pass of the clip
    double at(double u) const {
        const std::vector<float>& a = *advance;
        const int F = int(a.size());
        if (F == 0) return 0;
        double whole = std::floor(u / F);
        double rest = u - whole * F;
        double d = whole * cycle;
        int k = int(std::floor(rest));
        for (int i = 1; i <= k; ++i) d += a[size_t((phase + i) % F)];
        d += (rest - k) * a[size_t((phase + k + 1) % F)];
        return d;
    }
};

struct Walker {
    int instance = -1, path = -1, slot = 0, tmpl = -1;
    double scale = 1, yaw = 0;
    double stop = 1e300;  // open paths: where it stops (world arclength)
    double height_lo = 0, height_hi = 0;
    std::vector<double> s;          // world arclength per output frame
    std::vector<float> clock;       // walk frames per output frame
    std::array<double, 4> reach{};  // world bounds of its path, grown by its body
};

}  // namespace

double path_yaw_offset(const TemplateDesc& t, uint64_t seed) {
    if (!t.yaw_deg_given) return 0.0;
    SplitMix64 r(seed);
    return r.uniform(t.yaw_deg.min, t.yaw_deg.max) * M_PI / 180.0;
}

PathCurve world_curve(const PathDesc& path, double smooth) {
    PathCurve c;
    for (size_t i = 0; i < path.points.size(); ++i) {
        double y = i < path.heights.size() ? path.heights[i] : 0.0;
        c.points.push_back({float(path.points[i][0]), float(y), float(path.points[i][1])});
    }
    if (path.loop && !c.points.empty()) c.points.push_back(c.points.front());
    c.loop = path.loop;
    c.smooth = float(smooth);
    return c;
}

GroundBox path_footprint(const CurveSampler& curve, const Gait& gait, double scale, double s, double margin,
                         double yaw_offset) {
    GroundBox b;
    double mid = 0.5 * (gait.front + gait.back) * scale, side_mid = 0.5 * (gait.left + gait.right) * scale;
    double h = curve.heading(s) + yaw_offset;
    b.u = {std::cos(h), -std::sin(h)};
    b.v = {-b.u[1], b.u[0]};
    auto p = curve.position(s);
    b.center = {p[0] + b.u[0] * mid + b.v[0] * side_mid, p[2] + b.u[1] * mid + b.v[1] * side_mid};
    double L = gait.length() * scale, W = gait.width() * scale;
    b.hu = 0.5 * L + margin * L;
    b.hv = 0.5 * W + margin * L;
    return b;
}

std::vector<std::string> fit_paths(SceneDesc& scene, const std::vector<CrowdTemplate>& templates,
                                   const CrowdOptions& o) {
    std::vector<std::string> warnings;
    for (size_t pi = 0; pi < scene.paths.size(); ++pi) {
        PathDesc& p = scene.paths[pi];
        if (p.template_index < 0 || size_t(p.template_index) >= templates.size() || p.points.size() < 2) continue;
        const Gait& g = templates[size_t(p.template_index)].gait;
        const std::string& name = scene.templates[size_t(p.template_index)].name;
        double body = g.length() * max_scale(p);
        if (!(body > 0)) continue;
        double need = body * (1.0 + o.margin), length = path_length(p);
        if (p.spacing > 0 && p.spacing < need) {
            warnings.push_back(str_cat(p.loc.str(), ": path[", pi, "] (\"", name, "\"): spacing ", p.spacing,
                                       " is shorter than a body (", body, " + ", int(std::lround(o.margin * 100)),
                                       " % margin); using ", need));
            p.spacing = need;
        } else if (p.spacing <= 0) {
            double automatic = p.loop ? length / p.count : length / (2.0 * p.count);
            p.spacing = std::max(automatic, need);
        }
        int fit = p.loop ? int(std::floor(length / p.spacing + 1e-9)) : int(std::floor(length / p.spacing + 1e-9)) + 1;
        fit = std::max(1, fit);
        if (p.count > fit) {
            warnings.push_back(str_cat(p.loc.str(), ": path[", pi, "] (\"", name, "\"): ", p.count,
                                       " instances asked but only ", fit, " fit its length ", length, " at spacing ",
                                       p.spacing, " (body ", body, " + margin); placing ", fit));
            p.count = fit;
        }
    }
    return warnings;
}

namespace {

// A walker's identity on its path, and where on it it starts (world arclength).
Walker new_walker(const SceneDesc& scene, const Instance& inst, size_t i, const PathDesc& p, const PathTrack& track,
                  double& start) {
    Walker w;
    w.instance = int(i);
    w.path = inst.path_index;
    w.slot = inst.path_slot;
    w.tmpl = inst.template_index;
    w.scale = inst.scale;
    w.yaw = path_yaw_offset(scene.templates[size_t(inst.template_index)], derive_seed(scene.seed, uint64_t(i), 13));
    start = (track.count() - 1 - w.slot) * track.spacing();
    if (!p.loop) {
        w.stop = std::max(0.0, track.length() - w.slot * track.spacing());
        start = std::min(start, w.stop);
    }
    return w;
}

// Neighbours on a path, and paths among themselves, start at spread phases.
void start_locomotion(Locomotion& lc, const Walker& w, const Gait& g, int F) {
    // A golden-ratio step coprime with F: up to F instances all differ, and
    // neighbours differ by about 0.38 or 0.62 of a cycle.
    int step = std::max(1, int(std::lround(F * GOLDEN)));
    while (F > 1 && std::gcd(step, F) != 1) ++step;
    int offset = int(std::floor(std::fmod(0.5 + w.path * GOLDEN * GOLDEN, 1.0) * F));
    lc.phase = int((int64_t(w.slot) * step + offset) % F);
    lc.facing = float(g.heading - w.yaw);
    lc.lock = g.contact;
    lc.natural_target = !g.from_root_motion;
}

// Heights and ground bounds a walker's path can take it to.
void walker_reach(Walker& w, const PathCurve& curve, const Gait& g, bool loop) {
    double lo_y = 1e30, hi_y = -1e30;
    for (const auto& q : curve.points) {
        lo_y = std::min(lo_y, double(q[1]));
        hi_y = std::max(hi_y, double(q[1]));
    }
    w.height_lo = lo_y;
    w.height_hi = hi_y + 1.0 * g.length() * w.scale;  // a body stands about its length tall at most
    // Where its path can take it: world bounds grown by its body.
    double grow =
        (std::max(std::abs(g.front), std::abs(g.back)) + std::max(std::abs(g.left), std::abs(g.right))) * w.scale;
    w.reach = {1e300, 1e300, -1e300, -1e300};
    for (const auto& q : curve.points) {
        w.reach[0] = std::min(w.reach[0], q[0] - grow);
        w.reach[1] = std::min(w.reach[1], q[2] - grow);
        w.reach[2] = std::max(w.reach[2], q[0] + grow);
        w.reach[3] = std::max(w.reach[3], q[2] + grow);
    }
    if (!loop) {  // open ends continue straight a little
        for (int c = 0; c < 2; ++c) {
            w.reach[size_t(c)] -= grow;
            w.reach[size_t(c) + 2] += grow;
        }
    }
}

// The walker's curve, clock and arclength in root space (world divided by the instance scale).
void finish_locomotion(Locomotion& lc, const Walker& w, const PathCurve& world, int T) {
    lc.curve = world;
    for (auto& q : lc.curve.points)
        for (float& c : q) c = float(c / w.scale);
    lc.curve.smooth = float(lc.curve.smooth / w.scale);
    lc.clock = w.clock;
    lc.arclength.resize(size_t(T));
    for (int t = 0; t < T; ++t) lc.arclength[size_t(t)] = float(w.s[size_t(t)] / w.scale);
}

// Source frames per output frame the path asks for (its speed over the natural
// one, within the rate limits: warned once per path where it asks for more).
std::vector<double> path_pace(const SceneDesc& scene, const PathDesc& p, const PathTrack& track,
                              const CrowdTemplate& ct, const Walker& w, bool strided, double v0, const CrowdOptions& o,
                              std::vector<uint8_t>& warned_rate, std::vector<std::string>& warnings) {
    const int T = scene.frames;
    const double fps = scene.fps;
    std::vector<double> du(size_t(T), 0.0);
    for (int t = 0; t < T; ++t) {
        double v = track.speed_at(t);
        double rate = 1.0;
        if (strided) {
            double want = v0 > 0 ? v / v0 : 1.0;
            if (v > 0 && (want < o.rate_min - 1e-9 || want > o.rate_max + 1e-9) && !warned_rate[size_t(w.path)]) {
                warned_rate[size_t(w.path)] = 1;
                const double kept = std::clamp(want, o.rate_min, o.rate_max);
                warnings.push_back(str_cat(
                    p.loc.str(), ": path[", w.path, "] speed ", v, " asks \"", scene.templates[size_t(w.tmpl)].name,
                    "\" to play at ", want, " x its natural speed ", v0, " (limits ", o.rate_min, "..", o.rate_max,
                    "): it plays at ", kept, " x (", kept * v0, " per second), feet planted, ",
                    want > 1 ? "falling behind its path's timing" : "ahead of its path's timing"));
            }
            rate = v > 0 ? std::clamp(want, o.rate_min, o.rate_max) : 0.0;
        } else {
            rate = v > 0 ? 1.0 : 0.0;
        }
        du[size_t(t)] = rate * double(ct.source_fps) / fps;
    }
    return du;
}

// Higher-priority walkers whose reach meets this one's.
std::vector<const Walker*> may_meet(const std::vector<Walker>& walkers, const Walker& w) {
    std::vector<const Walker*> others;
    for (const Walker& q : walkers)
        if (q.reach[0] <= w.reach[2] && w.reach[0] <= q.reach[2] && q.reach[1] <= w.reach[3] &&
            w.reach[1] <= q.reach[3] && q.height_lo <= w.height_hi && w.height_lo <= q.height_hi)
            others.push_back(&q);
    return others;
}

// Per path: its timing, its world curve (smoothed over half a body) and a sampler of it.
void path_curves(const SceneDesc& scene, const std::vector<CrowdTemplate>& templates, std::vector<PathTrack>& tracks,
                 std::vector<CurveSampler>& curves, std::vector<PathCurve>& world) {
    const double fps = scene.fps;
    for (const PathDesc& p : scene.paths) {
        tracks.emplace_back(p, fps);
        const Gait* g = p.template_index >= 0 && size_t(p.template_index) < templates.size()
                            ? &templates[size_t(p.template_index)].gait
                            : nullptr;
        double smooth = g ? 0.5 * g->length() * max_scale(p) : 0.0;
        world.push_back(world_curve(p, smooth));
        curves.emplace_back(world.back());
    }
}

}  // namespace

CrowdPlan plan_crowd(const SceneDesc& scene, const std::vector<Instance>& instances,
                     const std::vector<CrowdTemplate>& templates, const CrowdOptions& o) {
    CrowdPlan out;
    out.locomotion.resize(instances.size());
    const int T = scene.frames;
    const double fps = scene.fps;
    std::vector<PathTrack> tracks;
    std::vector<CurveSampler> curves;
    std::vector<PathCurve> world;
    path_curves(scene, templates, tracks, curves, world);
    std::vector<uint8_t> warned_rate(scene.paths.size(), 0);

    std::vector<Walker> walkers;
    for (size_t i = 0; i < instances.size(); ++i) {
        const Instance& inst = instances[i];
        if (inst.path_index < 0 || size_t(inst.path_index) >= scene.paths.size()) continue;
        const PathDesc& p = scene.paths[size_t(inst.path_index)];
        if (p.points.size() < 2 || inst.template_index < 0) continue;
        const CrowdTemplate& ct = templates[size_t(inst.template_index)];
        const Gait& g = ct.gait;
        const PathTrack& track = tracks[size_t(inst.path_index)];
        const CurveSampler& curve = curves[size_t(inst.path_index)];
        double start = 0;
        Walker w = new_walker(scene, inst, i, p, track, start);
        int F = std::max(1, ct.source_frames);
        Locomotion& lc = out.locomotion[i];
        start_locomotion(lc, w, g, F);
        Stride stride{&g.advance, lc.phase, 0.0};
        for (float a : g.advance) stride.cycle += a;
        const bool strided = g.natural_speed > 0 && stride.cycle > 0;
        if (!strided && !g.contact) {
            // A flyer: the clip plays as authored and is carried along at the path's speed.
        }
        double v0 = g.natural_speed * w.scale;  // world units per second at rate 1
        walker_reach(w, world[size_t(w.path)], g, p.loop);

        // The pace the path asks for, per frame: source frames per output frame
        // and world distance per output frame at full pace.
        const std::vector<double> du = path_pace(scene, p, track, ct, w, strided, v0, o, warned_rate, out.warnings);
        bool clamped = false;
        auto step_of = [&](int t, double u, double m, double s) {
            // (new u, new s) after one output frame at pace multiplier m.
            double nu = u + m * du[size_t(t)];
            double ns = strided ? s + w.scale * (stride.at(nu) - stride.at(u)) : s + m * track.speed_at(t) / fps;
            clamped = ns > w.stop;
            if (ns > w.stop) {
                double part = ns > s ? (w.stop - s) / (ns - s) : 0.0;
                nu = u + part * (nu - u);
                ns = w.stop;
            }
            return std::pair<double, double>{nu, ns};
        };
        // Higher-priority walkers this one may meet.
        const std::vector<const Walker*> others = may_meet(walkers, w);
        // On its own path a walker follows the ones ahead of it now; one behind
        // it now (the loop's leader, coming round) is not its to dodge, even
        // where it would pass a walker that brakes in the look-ahead: braking
        // cannot get out of the way of what comes from behind, and the walkers
        // of one path keep their spacing by walking at the same rate.
        std::vector<uint8_t> behind(others.size(), 0);
        auto clear = [&](double s, int t) {
            if (others.empty()) return true;
            GroundBox me = path_footprint(curve, g, w.scale, s, o.footprint_margin, w.yaw);
            for (size_t k = 0; k < others.size(); ++k) {
                const Walker* q = others[k];
                if (behind[k]) continue;
                const CrowdTemplate& qt = templates[size_t(q->tmpl)];
                GroundBox b = path_footprint(curves[size_t(q->path)], qt.gait, q->scale, q->s[size_t(t)],
                                             o.footprint_margin, q->yaw);
                if (boxes_overlap(me, b)) return false;
            }
            return true;
        };
        w.s.assign(size_t(T), start);
        w.clock.assign(size_t(T), 0.0f);
        double u = 0, s = start, m = 1.0;
        const double dm = 1.0 / std::max(1, o.ramp_frames);
        for (int t = 1; t < T; ++t) {
            for (size_t k = 0; k < others.size(); ++k) {
                const Walker* q = others[k];
                if (q->path != w.path) continue;
                double gap = q->s[size_t(t - 1)] - s;
                if (p.loop && track.length() > 0) gap = std::remainder(gap, track.length());
                behind[k] = gap < 0;
            }
            double chosen = std::max(0.0, m - dm);
            if (!others.empty() || w.stop < 1e299) {
                for (double cand : {std::min(1.0, m + dm), m, std::max(0.0, m - dm)}) {
                    // Safe when braking from this pace and then standing stays clear for the horizon.
                    double cu = u, cs = s, cm = cand;
                    bool ok = true;
                    for (int k = 0; k < o.horizon && t + k < T && ok; ++k) {
                        auto [nu, ns] = step_of(t + k, cu, cm, cs);
                        // An open path's end is met at a standstill, not at full pace.
                        ok = !(clamped && cm > dm + 1e-9);
                        cu = nu;
                        cs = ns;
                        ok = ok && clear(cs, t + k);
                        cm = std::max(0.0, cm - dm);
                    }
                    if (ok) {
                        chosen = cand;
                        break;
                    }
                }
            } else {
                chosen = std::min(1.0, m + dm);
            }
            m = chosen;
            auto [nu, ns] = step_of(t, u, m, s);
            u = nu;
            s = ns;
            w.s[size_t(t)] = s;
            w.clock[size_t(t)] = float(u);
        }
        finish_locomotion(lc, w, world[size_t(w.path)], T);
        walkers.push_back(std::move(w));
    }
    return out;
}

}  // namespace synth
