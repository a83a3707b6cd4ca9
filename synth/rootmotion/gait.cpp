#include "rootmotion/gait.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>

#include "base/error.h"

namespace synth {
namespace {

// Vertices of the clip's own mirror plane: the vertical plane through the
// centroid with normal n (x, z) maps the mean pose onto itself this well
// (mean distance of each reflected vertex to the nearest vertex).
double mirror_error(const std::vector<float>& mean_pose, int n, double cx, double cz, double nx, double nz) {
    double err = 0;
    for (int v = 0; v < n; ++v) {
        double x = mean_pose[size_t(v) * 3] - cx, y = mean_pose[size_t(v) * 3 + 1],
               z = mean_pose[size_t(v) * 3 + 2] - cz;
        double d = x * nx + z * nz;
        double rx = x - 2 * d * nx, rz = z - 2 * d * nz;
        double best = 1e300;
        for (int u = 0; u < n; ++u) {
            double ex = mean_pose[size_t(u) * 3] - cx - rx, ey = mean_pose[size_t(u) * 3 + 1] - y,
                   ez = mean_pose[size_t(u) * 3 + 2] - cz - rz;
            best = std::min(best, ex * ex + ey * ey + ez * ez);
        }
        err += std::sqrt(best);
    }
    return err / std::max(1, n);
}

// Facing of a clip without stance feet (a flyer): the horizontal axis lying in
// the body's mirror plane (wings flap symmetrically), pointing the way the wing
// tips sweep on the downstroke; without a wing beat, to the end that moves least.
float mirror_heading(const std::vector<float>& X, int F, int n) {
    std::vector<float> mean(size_t(n) * 3, 0.0f);
    for (int f = 0; f < F; ++f)
        for (size_t k = 0; k < mean.size(); ++k) mean[k] += X[size_t(f) * n * 3 + k] / float(F);
    double cx = 0, cz = 0;
    for (int v = 0; v < n; ++v) {
        cx += mean[size_t(v) * 3] / n;
        cz += mean[size_t(v) * 3 + 2] / n;
    }
    // Candidate mirror normals every 5 degrees (a half turn covers all planes).
    double best_err = 1e300, best_a = 0;
    int stride = std::max(1, n / 400);  // bound the O(n²) test on big meshes
    std::vector<float> sub;
    for (int v = 0; v < n; v += stride) sub.insert(sub.end(), mean.begin() + v * 3, mean.begin() + v * 3 + 3);
    int m = int(sub.size() / 3);
    for (int k = 0; k < 36; ++k) {
        double a = M_PI * k / 36.0;
        double e = mirror_error(sub, m, cx, cz, std::cos(a), std::sin(a));
        if (e < best_err) {
            best_err = e;
            best_a = a;
        }
    }
    // Forward lies in the plane: perpendicular to its normal.
    double fx = -std::sin(best_a), fz = std::cos(best_a);
    // Sign, first from the wing beat: a flapping wing's tip sweeps forward on
    // the downstroke and back on the upstroke (the stroke plane tilts forward),
    // so over the cycle the tips' downward and forward motions go together.
    double reach = 0;
    for (int v = 0; v < n; ++v)
        reach = std::max(reach, std::abs((mean[size_t(v) * 3] - cx) * -fz + (mean[size_t(v) * 3 + 2] - cz) * fx));
    double beat = 0, beat_abs = 0;
    for (int v = 0; v < n && reach > 0; ++v) {
        double side = std::abs((mean[size_t(v) * 3] - cx) * -fz + (mean[size_t(v) * 3 + 2] - cz) * fx);
        if (side < 0.7 * reach) continue;  // the tips
        for (int f = 0; f < F; ++f) {
            int p = f == 0 ? F - 1 : f - 1;
            const float* a = X.data() + (size_t(f) * n + v) * 3;
            const float* b = X.data() + (size_t(p) * n + v) * 3;
            double dy = a[1] - b[1], along = (a[0] - b[0]) * fx + (a[2] - b[2]) * fz;
            beat -= dy * along;
            beat_abs += std::abs(dy * along);
        }
    }
    if (beat_abs > 0 && std::abs(beat) >= 0.2 * beat_abs) {
        if (beat < 0) {
            fx = -fx;
            fz = -fz;
        }
        return float(std::atan2(-fz, fx));
    }
    // No wing beat (a fish, a glide): the end that moves least leads (tails
    // and trailing edges swing).
    double front_motion = 0, back_motion = 0, front_n = 0, back_n = 0;
    for (int v = 0; v < n; ++v) {
        double s2 = 0;
        for (int f = 0; f < F; ++f)
            for (int c = 0; c < 3; ++c) {
                double d = X[(size_t(f) * n + v) * 3 + c] - mean[size_t(v) * 3 + c];
                s2 += d * d;
            }
        double along = (mean[size_t(v) * 3] - cx) * fx + (mean[size_t(v) * 3 + 2] - cz) * fz;
        double side = std::abs((mean[size_t(v) * 3] - cx) * -fz + (mean[size_t(v) * 3 + 2] - cz) * fx);
        (void)side;
        if (along > 0) {
            front_motion += std::sqrt(s2 / F);
            front_n += 1;
        } else {
            back_motion += std::sqrt(s2 / F);
            back_n += 1;
        }
    }
    if (front_n > 0 && back_n > 0 && front_motion / front_n > back_motion / back_n) {
        fx = -fx;
        fz = -fz;
    }
    return float(std::atan2(-fz, fx));
}

void fill_extents(Gait& g, const std::vector<float>& X, size_t count) {
    const float fx = std::cos(g.heading), fz = -std::sin(g.heading);
    g.back = g.right = 1e30f;
    g.front = g.left = -1e30f;
    for (size_t i = 0; i + 2 < count; i += 3) {
        float x = X[i], z = X[i + 2];
        float along = x * fx + z * fz, side = -x * fz + z * fx;
        g.back = std::min(g.back, along);
        g.front = std::max(g.front, along);
        g.right = std::min(g.right, side);
        g.left = std::max(g.left, side);
    }
    if (g.back > g.front) g.back = g.front = g.right = g.left = 0.0f;
}

// Does an in-place clip loop? Its wrap step is then a step like the others.
bool clip_loops(const std::vector<float>& X, int F, int n) {
    auto P = [&](int f, int v) { return X.data() + (size_t(f) * n + v) * 3; };
    double step_sum = 0, wrap = 0;
    for (int v = 0; v < n; ++v) {
        for (int f = 1; f < F; ++f) step_sum += std::hypot(P(f, v)[0] - P(f - 1, v)[0], P(f, v)[2] - P(f - 1, v)[2]);
        wrap += std::hypot(P(0, v)[0] - P(F - 1, v)[0], P(0, v)[2] - P(F - 1, v)[2]);
    }
    return F >= 3 && wrap <= 2.0 * step_sum / (F - 1);
}

// Vertices that reach a tenth of the body's height above the ground;
// `touching` counts those that reach the contact band.
std::vector<int> low_vertices(const std::vector<float>& X, int F, int n, float ground, float body_h, float band,
                              size_t& touching) {
    auto P = [&](int f, int v) { return X.data() + (size_t(f) * n + v) * 3; };
    std::vector<int> feet;
    for (int v = 0; v < n; ++v) {
        float mn = 1e30f;
        for (int f = 0; f < F; ++f) mn = std::min(mn, P(f, v)[1]);
        if (mn <= ground + 0.1f * body_h) feet.push_back(v);
        touching += mn <= band;
    }
    return feet;
}

// Adds each foot's lowness-weighted forward velocity to (cx, cz).
void feet_forward(const std::vector<float>& X, int F, int n, bool loops, float ground, float body_h,
                  const std::vector<int>& feet, double& cx, double& cz) {
    auto P = [&](int f, int v) { return X.data() + (size_t(f) * n + v) * 3; };
    for (int v : feet) {
        double ym = 0;
        for (int f = 0; f < F; ++f) ym += P(f, v)[1] / F;
        for (int f = 0; f < F; ++f) {
            int a = f - 1, c = f + 1;
            if (loops) {
                a = (a + F) % F;
                c %= F;
            } else {
                a = std::max(a, 0);
                c = std::min(c, F - 1);
            }
            // Only the foot's time near the ground counts (a lowness weight):
            // a belly or tail that stays low and still adds nothing.
            double low = std::max(0.0, double(ground) + 0.25 * body_h - P(f, v)[1]);
            (void)ym;
            cx -= low * (P(c, v)[0] - P(a, v)[0]);
            cz -= low * (P(c, v)[2] - P(a, v)[2]);
        }
    }
}

// Per frame, each foot's backward step with its lowness weight; sums the
// contacts' motion off and along the ground.
void stance_steps(const std::vector<float>& X, int F, int n, bool loops, const std::vector<float>& lows, float ground,
                  float body_h, float reach, const std::vector<int>& feet, float fx, float fz,
                  std::vector<std::vector<std::pair<float, float>>>& per_frame, double& off_ground,
                  double& along_ground) {
    auto P = [&](int f, int v) { return X.data() + (size_t(f) * n + v) * 3; };
    std::vector<std::array<float, 3>> strict;  // (along, sideways, up) steps within the contact band
    for (int f = loops ? 0 : 1; f < F; ++f) {
        int prev = f == 0 ? F - 1 : f - 1;
        // The body stands on whatever is lowest in these frames, unless it is aloft.
        float floor_f = std::max(lows[size_t(f)], lows[size_t(prev)]);
        if (floor_f > ground + 0.1f * body_h) continue;
        strict.clear();
        for (int v : feet) {
            float hi = std::max(P(f, v)[1], P(prev, v)[1]) - ground;
            float w = hi <= 0.5f * reach ? 1.0f : 2.0f * (1.0f - hi / reach);
            if (w <= 0.0f) continue;
            const float dx = P(f, v)[0] - P(prev, v)[0], dz = P(f, v)[2] - P(prev, v)[2];
            const float back = -(dx * fx + dz * fz);
            per_frame[size_t(f)].push_back({back, w});
            if (w >= 1.0f) strict.push_back({back, -dx * fz + dz * fx, P(f, v)[1] - P(prev, v)[1]});
        }
        double side = 0;
        for (const auto& e : strict) side += e[1] / double(strict.size());
        for (const auto& e : strict) {
            off_ground += std::abs(e[1] - side) + std::abs(e[2]);
            along_ground += std::abs(e[0]);
        }
    }
}

// A [1 4 1] / 6 kernel over the cycle (see estimate_gait).
void smooth_advance(std::vector<float>& advance, int F, bool loops) {
    std::vector<float> a = advance;
    const int first = loops ? 0 : 1;
    for (int f = first; f < F; ++f) {
        int b = f - 1, c = f + 1;
        if (loops) {
            b = (b + F) % F;
            c %= F;
        } else {
            b = std::max(b, first);
            c = std::min(c, F - 1);
        }
        advance[size_t(f)] = (a[size_t(b)] + 4.0f * a[size_t(f)] + a[size_t(c)]) / 6.0f;
    }
}

// Per frame with a planted foot: the weighted median of its feet's backward
// steps (at least 0) into advance, marked in `planted`, summed into total.
void median_advance(std::vector<std::vector<std::pair<float, float>>>& per_frame, int F, std::vector<float>& advance,
                    std::vector<uint8_t>& planted, int& seen, double& total) {
    for (int f = 0; f < F; ++f) {
        auto& st = per_frame[size_t(f)];
        if (st.empty()) continue;
        std::sort(st.begin(), st.end());
        double all = 0, acc = 0;
        for (auto& e : st) all += e.second;
        float med = st.back().first;
        for (auto& e : st) {
            acc += e.second;
            if (acc >= 0.5 * all) {
                med = e.first;
                break;
            }
        }
        // A planted body that does not push (a toad sitting between hops) advances 0.
        float adv = std::max(0.0f, med);
        advance[size_t(f)] = adv;
        planted[size_t(f)] = 1;
        total += adv;
        ++seen;
    }
}

// Per frame: the lowest point and the height of the body.
void frame_lows(const std::vector<float>& X, int F, int n, std::vector<float>& lows, std::vector<float>& heights) {
    auto P = [&](int f, int v) { return X.data() + (size_t(f) * n + v) * 3; };
    for (int f = 0; f < F; ++f) {
        float mn = 1e30f, mx_y = -1e30f;
        for (int v = 0; v < n; ++v) {
            mn = std::min(mn, P(f, v)[1]);
            mx_y = std::max(mx_y, P(f, v)[1]);
        }
        lows[size_t(f)] = mn;
        heights[size_t(f)] = mx_y - mn;
    }
}

}  // namespace

Gait estimate_gait(const MeshAnimation& anim) { return estimate_gait(anim, compute_root_motion(anim)); }

Gait estimate_gait(const MeshAnimation& anim, const RootMotion& motion, GaitMode mode) {
    Gait g;
    const int F = anim.num_frames, n = anim.num_vertices;
    if (F < 2 || n < 1) return g;
    BL_CHECK(int(motion.track.size()) == F);
    const std::vector<RootPose>& root = motion.track;
    const std::vector<float>& X = motion.in_place;

    // The ground: a low percentile of the per-frame lowest points (one vertex
    // dipping once does not move it); heights in units of the body's own height.
    std::vector<float> lows(static_cast<size_t>(F)), heights(static_cast<size_t>(F));
    frame_lows(X, F, n, lows, heights);
    std::vector<float> sorted_lows = lows;
    std::sort(sorted_lows.begin(), sorted_lows.end());
    const float ground = sorted_lows[size_t(0.1 * (F - 1))];
    std::vector<float> sorted_h = heights;
    std::nth_element(sorted_h.begin(), sorted_h.begin() + F / 2, sorted_h.end());
    const float body_h = std::max(1e-9f, sorted_h[size_t(F / 2)]);
    const float band = ground + 0.04f * body_h;
    g.ground = ground;
    auto b = anim.bounds();
    const double size = std::max(1e-12, double(std::hypot(b[1][0] - b[0][0], b[1][2] - b[0][2])));

    // Does the clip loop? Its wrap step is then a step like the others.
    const bool loops = clip_loops(X, F, n);
    const int steps = loops ? F : F - 1;
    int grounded = 0;
    for (int f = 0; f < F; ++f) grounded += lows[size_t(f)] <= band;

    // Feet: vertices that reach the ground. A foot in an in-place cycle moves
    // backward while down and forward while up, so the covariance of its
    // height with its horizontal velocity points forward (summed over feet:
    // no thresholds on speed, no cluster to pick).
    double cx = 0, cz = 0;
    // Candidates reach a tenth of the body's height (a part that stays low at
    // one height adds nothing: its velocities sum to zero over the cycle).
    size_t touching = 0;  // vertices that reach the ground itself
    const std::vector<int> feet = low_vertices(X, F, n, ground, body_h, band, touching);
    feet_forward(X, F, n, loops, ground, body_h, feet, cx, cz);
    g.advance.assign(size_t(F), 0.0f);
    const double c_len = std::hypot(cx, cz);
    if (c_len > 0 && !feet.empty()) {
        const float fx = float(cx / c_len), fz = float(cz / c_len);
        // Stance: a foot on the ground in two frames running; its backward step is the advance.
        // Stance: a foot touching the ground in two frames running; its
        // backward step is the advance. Each step counts by how low it stays
        // (fully within the contact band, fading out to twice it), and the
        // frame takes the weighted median: a few low vertices of a lifting or
        // landing foot do not outvote the foot that carries the body.
        std::vector<std::vector<std::pair<float, float>>> per_frame(static_cast<size_t>(F));
        const float reach = 2.0f * 0.04f * body_h;
        // What touches the ground moves with it: along the walk, all contacts
        // of a frame alike. Off that motion (sideways from the contacts' common
        // step, and up or down) a stance foot moves less than along it; a wing
        // tip at the bottom of its stroke, the lowest part of a flying bird,
        // sweeps in and up faster than it moves back (../shared/data: the
        // walkers at most 0.51 of their along motion, the birds 1.29 and more).
        double off_ground = 0, along_ground = 0;
        stance_steps(X, F, n, loops, lows, ground, body_h, reach, feet, fx, fz, per_frame, off_ground, along_ground);
        int seen = 0;
        double total = 0;
        std::vector<uint8_t> planted(static_cast<size_t>(F), 0);
        median_advance(per_frame, F, g.advance, planted, seen, total);
        g.support = float(seen) / float(steps);
        float mean_adv = seen ? float(total / seen) : 0.0f;
        // Frames without a planted foot (a leap's flight) carry on at the stance pace.
        for (int f = 0; f < F; ++f)
            if (!planted[size_t(f)]) g.advance[size_t(f)] = mean_adv;
        if (!loops) g.advance[0] = mean_adv;
        // The body keeps its momentum: a frame in which no foot pushes (or one
        // that lands late) slows it rather than stopping it dead for a frame
        // and surging the next, which shakes the whole mesh (the gator's
        // stance alternates 0 and 16 cm a frame: a pop of 2.15 at rate 1).
        // A [1 4 1] / 6 kernel over the cycle keeps the stride; the stance
        // lock (plant_stance_feet) then matches the feet to it. A wider one
        // ([1 2 1] / 4) shakes less but corrects hoppers' feet more (toad:
        // sliding 0.12 -> 0.17 of the speed against 0.15 here).
        smooth_advance(g.advance, F, loops);
        double cycle = 0;
        for (int f = loops ? 0 : 1; f < F; ++f) cycle += g.advance[size_t(f)];
        mean_adv = float(cycle / steps);
        // Ground contact: the body is on the ground in a good share of frames and
        // its feet push backward there.
        // A stride shorter than a tenth of the body is no walk (a fish's fins).
        const double stride = double(mean_adv) * F;
        const bool detected = seen > 0 && stride >= 0.1 * size &&
                              (double(grounded) / F >= 0.3 || double(touching) >= 0.03 * n) &&
                              off_ground <= along_ground;
        g.contact = mode == GaitMode::walk ? seen > 0 && stride > 0 : mode == GaitMode::fly ? false : detected;
        if (g.contact) {
            g.heading = std::atan2(-fz, fx);
            g.natural_speed = mean_adv * anim.fps;
        }
    }
    if (!g.contact) g.advance.assign(size_t(F), 0.0f);

    // A clip that travels on its own: its root says where and how fast.
    double net = std::hypot(root.back().x - root.front().x, root.back().z - root.front().z);
    if (net > 0.25 * size) {
        g.from_root_motion = true;
        g.heading = motion.heading;
        g.advance = motion.advance;
        double s = 0;
        for (float a : g.advance) s += a;
        g.natural_speed = float(s / F * anim.fps);
    } else if (!g.contact) {
        g.heading = mirror_heading(X, F, n);
    }
    fill_extents(g, X, X.size());
    return g;
}

Gait estimate_gait(const MeshAnimation& anim, const RootMotion& root, const float forward_xz[2], float natural_speed,
                   GaitMode mode) {
    Gait g = estimate_gait(anim, root, mode);
    if (forward_xz && (forward_xz[0] != 0.0f || forward_xz[1] != 0.0f)) {
        g.heading = std::atan2(-forward_xz[1], forward_xz[0]);
        fill_extents(g, root.in_place, root.in_place.size());
    }
    if (natural_speed > 0.0f && !g.advance.empty()) {
        double s = 0;
        for (float a : g.advance) s += a;
        double target = double(natural_speed) / anim.fps * double(g.advance.size());
        if (s > 0)
            for (float& a : g.advance) a = float(a * target / s);
        else
            std::fill(g.advance.begin(), g.advance.end(), natural_speed / anim.fps);
        g.natural_speed = natural_speed;
    }
    return g;
}

}  // namespace synth

namespace synth {
namespace {

// Share of the body's height above the ground within which a vertex touches it.
constexpr float CONTACT_BAND = 0.04f;
// Frames over which a foot's correction fades in before and out after a contact.
constexpr int LOCK_FADE = 2;
// The correction reaches the leg above within this share of the body's height.
constexpr float LOCK_REACH = 0.25f;

// Moves every vertex by its correction: its own, or near a foot (up to the
// legs' height) the distance-weighted corrections of the touching ones.
void follow_feet(const Gait& g, std::vector<float>& X, int F, int N, float body_h, const std::vector<float>& corr,
                 const std::vector<float>& weight) {
    auto P = [&](int f, int v) { return X.data() + (size_t(f) * N + v) * 3; };
    const float reach = LOCK_REACH * body_h, legs = g.ground + 2.0f * LOCK_REACH * body_h;
    std::vector<float> out = corr;
    std::vector<int> seeds;
    for (int f = 0; f < F; ++f) {
        seeds.clear();
        for (int v = 0; v < N; ++v)
            if (weight[size_t(f) * N + v] > 0.0f) seeds.push_back(v);
        if (seeds.empty()) continue;
        for (int u = 0; u < N; ++u) {
            size_t ku = size_t(f) * N + u;
            if (weight[ku] >= 1.0f || P(f, u)[1] > legs) continue;
            double sx = 0, sz = 0, sw = weight[ku];
            sx = corr[ku * 2] * sw;
            sz = corr[ku * 2 + 1] * sw;
            for (int s : seeds) {
                if (s == u) continue;
                const float* a = P(f, u);
                const float* b = P(f, s);
                float d = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                    (a[2] - b[2]) * (a[2] - b[2]));
                if (d >= reach) continue;
                double w = (1.0 - d / reach) * (1.0 - d / reach) * weight[size_t(f) * N + s];
                sx += w * corr[(size_t(f) * N + s) * 2];
                sz += w * corr[(size_t(f) * N + s) * 2 + 1];
                sw += w;
            }
            double norm = std::max(1.0, sw);
            out[ku * 2] = float(sx / norm);
            out[ku * 2 + 1] = float(sz / norm);
        }
    }
    for (int f = 0; f < F; ++f)
        for (int v = 0; v < N; ++v) {
            size_t k = size_t(f) * N + v;
            P(f, v)[0] += out[k * 2];
            P(f, v)[2] += out[k * 2 + 1];
        }
}

}  // namespace

float plant_stance_feet(const Gait& g, std::vector<float>& X, int F, int N) {
    if (!g.contact || F < 2 || N < 1 || g.advance.size() != size_t(F) || X.size() != size_t(F) * N * 3) return 0.0f;
    auto P = [&](int f, int v) { return X.data() + (size_t(f) * N + v) * 3; };
    std::vector<float> heights(static_cast<size_t>(F));
    for (int f = 0; f < F; ++f) {
        float lo = 1e30f, hi = -1e30f;
        for (int v = 0; v < N; ++v) {
            lo = std::min(lo, P(f, v)[1]);
            hi = std::max(hi, P(f, v)[1]);
        }
        heights[size_t(f)] = hi - lo;
    }
    std::nth_element(heights.begin(), heights.begin() + F / 2, heights.end());
    const float body_h = std::max(1e-9f, heights[size_t(F / 2)]);
    const float top = g.ground + CONTACT_BAND * body_h;
    const bool loops = clip_loops(X, F, N);
    const float fx = std::cos(g.heading), fz = -std::sin(g.heading);

    // Own corrections (x, z) and their weights per frame and vertex.
    std::vector<float> corr(size_t(F) * N * 2, 0.0f), weight(size_t(F) * N, 0.0f);
    auto put = [&](int f, int v, float cx, float cz, float w) {
        size_t k = size_t(f) * N + v;
        if (w <= weight[k]) return;
        weight[k] = w;
        corr[k * 2] = cx;
        corr[k * 2 + 1] = cz;
    };
    float largest = 0.0f;
    std::vector<uint8_t> down(static_cast<size_t>(F));
    std::vector<int> run;
    for (int v = 0; v < N; ++v) {
        // down[f]: touching in prev(f) and f (f = 0 only for a loop: the wrap step).
        int count = 0;
        for (int f = 0; f < F; ++f) {
            int prev = f == 0 ? F - 1 : f - 1;
            down[size_t(f)] = (f > 0 || loops) && P(f, v)[1] <= top && P(prev, v)[1] <= top;
            count += down[size_t(f)];
        }
        // Never lifting (a belly, a dragged tail): no foot, and a loop cannot plant it.
        if (count == 0 || (loops && count == F)) continue;
        int start = 0;
        if (loops)
            while (down[size_t(start)]) ++start;  // begin scanning at a lifted step
        auto plant = [&]() {
            if (run.empty()) return;
            // Contact frames: the one before the first planted step, then each step's frame.
            const int first = loops ? (run[0] + F - 1) % F : run[0] - 1;
            std::vector<int> frames{first};
            frames.insert(frames.end(), run.begin(), run.end());
            std::vector<double> qx(frames.size(), 0.0), qz(frames.size(), 0.0);
            double ox = 0, oz = 0;
            for (size_t j = 0; j < frames.size(); ++j) {
                if (j > 0) {
                    double a = g.advance[size_t(frames[j])];
                    qx[j] = qx[j - 1] - a * fx;
                    qz[j] = qz[j - 1] - a * fz;
                }
                ox += (P(frames[j], v)[0] - qx[j]) / double(frames.size());
                oz += (P(frames[j], v)[2] - qz[j]) / double(frames.size());
            }
            for (size_t j = 0; j < frames.size(); ++j) {
                float cx = float(ox + qx[j] - P(frames[j], v)[0]), cz = float(oz + qz[j] - P(frames[j], v)[2]);
                largest = std::max(largest, std::hypot(cx, cz));
                put(frames[j], v, cx, cz, 1.0f);
            }
            // Fade in before the contact and out after it.
            const float* c0 = &corr[(size_t(frames.front()) * N + v) * 2];
            const float* c1 = &corr[(size_t(frames.back()) * N + v) * 2];
            float in[2] = {c0[0], c0[1]}, out[2] = {c1[0], c1[1]};
            for (int k = 1; k <= LOCK_FADE; ++k) {
                float w = 1.0f - float(k) / float(LOCK_FADE + 1);
                int b = frames.front() - k, a = frames.back() + k;
                if (loops) {
                    b = (b % F + F) % F;
                    a %= F;
                }
                if (b >= 0 && b < F) put(b, v, in[0] * w, in[1] * w, w);
                if (a >= 0 && a < F) put(a, v, out[0] * w, out[1] * w, w);
            }
            run.clear();
        };
        for (int k = 0; k < F; ++k) {
            int f = loops ? (start + k) % F : k;
            if (down[size_t(f)])
                run.push_back(f);
            else
                plant();
        }
        plant();
    }
    if (largest == 0.0f) return 0.0f;

    // The leg follows its foot: vertices without a correction of their own take
    // the distance-weighted corrections of the touching ones nearby.
    follow_feet(g, X, F, N, body_h, corr, weight);
    return largest;
}

}  // namespace synth
