// The dove: a procedural walk cycle of a small bird about 0.3 m long. The body
// bobs, rolls and pitches with the steps, the head holds still in the world and
// then thrusts (as pigeons' heads do), stance feet stay planted on the ground
// (two-bone leg IK to hips on the body), the tail pumps and the folded wings
// twitch. The root advances along its heading at a speed that varies within the
// clip. Limb motion and speed are periodic over the clip, so it loops. Each
// frame's metadata is the velocity arrow, 1 = the clip's top speed.
#include <algorithm>
#include <cmath>
#include <limits>

#include "base/error.h"
#include "sample/sample_util.h"

namespace synth::sample {
namespace {

constexpr double FPS = 24.0;
constexpr double CYCLE_FRAMES = 20.0;  // one left + right step
constexpr double DUTY = 0.6;           // fraction of a cycle a foot is planted
constexpr int HEAD_SIDES = 8, HEAD_RINGS = 5, NECK_SIDES = 6, NECK_RINGS = 3;
constexpr int WING_ROWS = 3, WING_COLS = 5, TAIL_COLS = 5;
constexpr int LEG_SIDES = 3, TOES = 4;
// Everything but the body ellipsoid's rings; the body takes the rest of the budget.
constexpr int FIXED_VERTICES = (HEAD_SIDES * HEAD_RINGS + 2) + NECK_SIDES * NECK_RINGS + 5 + 2 * WING_ROWS * WING_COLS +
                               2 * TAIL_COLS + 2 * (3 * LEG_SIDES + 1 + 2 * TOES) + 2;

// Body-local frame: x left, y up, z forward; origin on the ground under the body.
const V3 BODY_CENTRE{0, 0.105, 0};
const V3 BODY_AXES{0.045, 0.05, 0.085};
const V3 HEAD_REST{0, 0.175, 0.072};
constexpr double HEAD_R = 0.022;
constexpr double THIGH = 0.05, SHANK = 0.046, FOOT_LIFT = 0.025, FOOT_H = 0.005;
const V3 HIP[2] = {{0.02, 0.08, 0.012}, {-0.02, 0.08, 0.012}};

double frac(double x) { return x - std::floor(x); }
double smoothstep(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3 - 2 * x);
}

struct Gait {
    double clip_s, cycle_s;
    double v_mean, v_swing, v_phase, yaw0, yaw_swing, yaw_phase;
    // Root positions over one clip period at fine steps, for periodic lookup.
    std::vector<V3> table;
    double table_dt;
    V3 period_shift;

    double speed(double t) const { return v_mean * (1 + v_swing * std::sin(2 * M_PI * t / clip_s + v_phase)); }
    double yaw(double t) const { return yaw0 + yaw_swing * std::sin(2 * M_PI * t / clip_s + yaw_phase); }
    V3 forward(double t) const { return {std::sin(yaw(t)), 0, std::cos(yaw(t))}; }
    V3 velocity(double t) const { return forward(t) * speed(t); }
    void build() {
        int n = 4096;
        table_dt = clip_s / n;
        table.assign(n + 1, V3{});
        // Midpoint integration of the periodic velocity.
        for (int i = 0; i < n; ++i) table[i + 1] = table[i] + velocity((i + 0.5) * table_dt) * table_dt;
        period_shift = table[n];
    }
    V3 root(double t) const {
        double k = std::floor(t / clip_s);
        double u = (t - k * clip_s) / table_dt;
        int i = std::min(int(u), int(table.size()) - 2);
        double s = u - i;
        return table[i] * (1 - s) + table[i + 1] * s + period_shift * k;
    }
    /// World frame of the root at time t: yaw about y.
    M3 frame(double t) const { return rot_y(yaw(t)); }
};

/// Where foot `leg` (hip offset `hip`) lands for the stance starting at t_down.
V3 touchdown(const Gait& g, int leg, double t_down) {
    double stride = g.speed(t_down + 0.5 * DUTY * g.cycle_s) * DUTY * g.cycle_s;
    V3 local{HIP[leg].x * 1.1, 0, HIP[leg].z + 0.5 * stride};
    return g.root(t_down) + g.frame(t_down) * local;
}

/// The body's frame at one instant: the root's world frame, then the body's
/// bob, waddle roll and pitch about its centre.
struct BodyFrame {
    double phase;
    V3 root;
    M3 W;
    double bob;
    M3 body_rot;
    V3 body_c;

    V3 world(const V3& local) const { return root + W * local; }
    V3 body(const V3& rel) const { return world(body_c + body_rot * rel); }  // rel: from body centre
};

/// Every vertex of the bird at time t, in a fixed order.
struct DovePose {
    const Gait& g;
    int body_sides, body_rings;
    double head_amp;

    void operator()(double t, std::vector<V3>& P) const {
        P.clear();
        const BodyFrame b = body_frame(t);
        add_body(b, P);
        add_head(b, P);
        add_wings(b, P);
        add_tail(b, P);
        for (int leg = 0; leg < 2; ++leg) add_leg(b, t, leg, P);
    }

    BodyFrame body_frame(double t) const {
        BodyFrame b;
        b.phase = frac(t / g.cycle_s);
        b.root = g.root(t);
        b.W = g.frame(t);
        // Body: bob twice a cycle (lowest at mid-stance), waddle roll, slight pitch.
        b.bob = 0.005 * std::cos(4 * M_PI * b.phase);
        double roll = 0.05 * std::sin(2 * M_PI * b.phase);
        double pitch = -0.26 + 0.03 * std::sin(4 * M_PI * b.phase + 0.5);
        b.body_rot = rot_z(roll) * rot_x(pitch);
        b.body_c = BODY_CENTRE + V3{0, b.bob, 0};
        return b;
    }

    // Body ellipsoid (poles along z).
    void add_body(const BodyFrame& b, std::vector<V3>& P) const {
        P.push_back(b.body({0, 0, BODY_AXES.z}));
        for (int i = 1; i <= body_rings; ++i) {
            double th = M_PI * i / (body_rings + 1);
            for (int k = 0; k < body_sides; ++k) {
                double ph = 2 * M_PI * k / body_sides;
                P.push_back(b.body({BODY_AXES.x * std::sin(th) * std::cos(ph),
                                    BODY_AXES.y * std::sin(th) * std::sin(ph), BODY_AXES.z * std::cos(th)}));
            }
        }
        P.push_back(b.body({0, 0, -BODY_AXES.z}));
    }

    // Head, neck and beak.
    void add_head(const BodyFrame& b, std::vector<V3>& P) const {
        // Head: hold (world-still) then thrust, once per step; a small nod.
        double q = frac(2 * b.phase);
        double z_off = q < 0.6 ? head_amp * (1 - 2 * q / 0.6) : -head_amp + 2 * head_amp * smoothstep((q - 0.6) / 0.4);
        V3 head_c = HEAD_REST + V3{0, b.bob + 0.004 * std::sin(2 * M_PI * q), z_off};
        double nod = 0.12 * std::sin(2 * M_PI * q + 0.8);
        M3 head_rot = rot_x(-nod);
        auto head = [&](const V3& rel) { return b.world(head_c + head_rot * rel); };
        P.push_back(head({0, 0, HEAD_R}));
        for (int i = 1; i <= HEAD_RINGS; ++i) {
            double th = M_PI * i / (HEAD_RINGS + 1);
            for (int k = 0; k < HEAD_SIDES; ++k) {
                double ph = 2 * M_PI * k / HEAD_SIDES;
                P.push_back(head({HEAD_R * 0.9 * std::sin(th) * std::cos(ph), HEAD_R * std::sin(th) * std::sin(ph),
                                  HEAD_R * 1.1 * std::cos(th)}));
            }
        }
        P.push_back(head({0, 0, -HEAD_R}));
        // Neck: rings from the shoulders to under the head, following both.
        V3 neck_a = b.body_c + b.body_rot * V3{0, 0.025, 0.055}, neck_b = head_c + head_rot * V3{0, -0.012, -0.006};
        V3 neck_axis = normalized(neck_b - neck_a);
        V3 neck_u = normalized(cross(neck_axis, V3{1, 0, 0})), neck_w = cross(neck_u, neck_axis);
        for (int r = 0; r < NECK_RINGS; ++r) {
            double u = r / double(NECK_RINGS - 1);
            V3 c = neck_a * (1 - u) + neck_b * u;
            double rad = 0.02 * (1 - u) + 0.014 * u;
            for (int k = 0; k < NECK_SIDES; ++k) {
                double ph = 2 * M_PI * k / NECK_SIDES;
                // Rings across the neck's axis; a little narrower side to side.
                P.push_back(b.world(c + (neck_w * (0.85 * std::cos(ph)) + neck_u * std::sin(ph)) * rad));
            }
        }
        // Beak: a four-sided cone.
        for (int k = 0; k < 4; ++k) {
            double ph = 2 * M_PI * k / 4 + M_PI / 4;
            P.push_back(head({0.005 * std::cos(ph), -0.004 + 0.004 * std::sin(ph), HEAD_R * 0.95}));
        }
        P.push_back(head({0, -0.007, HEAD_R + 0.017}));
    }

    // Folded wings along the body's sides, past its rear; tips twitch with the steps.
    void add_wings(const BodyFrame& b, std::vector<V3>& P) const {
        double twitch = 0.03 * std::sin(4 * M_PI * b.phase + 1.3);
        for (int side = 0; side < 2; ++side) {
            double sx = side == 0 ? 1 : -1;
            for (int r = 0; r < WING_ROWS; ++r)
                for (int c = 0; c < WING_COLS; ++c) {
                    double u = c / double(WING_COLS - 1), v = r / double(WING_ROWS - 1);
                    double z = 0.045 - 0.175 * u;
                    double y_top = 0.032 - 0.02 * u, y_bot = -0.012 + 0.022 * u;
                    double y = y_top * (1 - v) + y_bot * v;
                    double e = 1 - (y / BODY_AXES.y) * (y / BODY_AXES.y) - (z / BODY_AXES.z) * (z / BODY_AXES.z);
                    double x = BODY_AXES.x * std::sqrt(std::max(e, 0.0)) + 0.004 + 0.003 * v;
                    x = std::max(x, 0.012 + 0.01 * (1 - u));
                    V3 rel{sx * x, y + twitch * u * u * 0.5, z};
                    P.push_back(b.body(rel));
                }
        }
    }

    // Tail: a fan behind the body, pumping once per step.
    void add_tail(const BodyFrame& b, std::vector<V3>& P) const {
        double pump = 0.1 * std::sin(4 * M_PI * b.phase + 2.0);
        M3 tail_rot = rot_x(0.2 - pump);  // held a little above the body's axis
        V3 tail_base{0, 0.022, -0.07};
        for (int r = 0; r < 2; ++r)
            for (int c = 0; c < TAIL_COLS; ++c) {
                double u = c / double(TAIL_COLS - 1) * 2 - 1;
                double len = r == 0 ? 0.0 : 0.1, half = r == 0 ? 0.014 : 0.035;
                V3 rel{u * half, -0.004 * u * u - 0.01 * r, -len};
                P.push_back(b.body(tail_base + tail_rot * rel));
            }
    }

    // Legs: feet planted in stance, swung in an arc; two-bone IK to the hips.
    void add_leg(const BodyFrame& b, double t, int leg, std::vector<V3>& P) const {
        const M3& W = b.W;
        double lp = frac(b.phase + 0.5 * leg);
        V3 foot;
        double curl = 0;
        if (lp < DUTY) {
            foot = touchdown(g, leg, t - lp * g.cycle_s);
        } else {
            double s = (lp - DUTY) / (1 - DUTY);
            double t_lift = t - (lp - DUTY) * g.cycle_s;
            V3 a = touchdown(g, leg, t_lift - DUTY * g.cycle_s);
            V3 bb = touchdown(g, leg, t + (1 - lp) * g.cycle_s);
            foot = a * (1 - smoothstep(s)) + bb * smoothstep(s) + V3{0, FOOT_LIFT * std::sin(M_PI * s), 0};
            curl = 0.8 * std::sin(M_PI * s);
        }
        foot.y += FOOT_H;
        V3 hip = b.body(HIP[leg] - BODY_CENTRE);
        V3 d = foot - hip;
        double dist = std::clamp(length(d), std::abs(THIGH - SHANK) + 1e-3, THIGH + SHANK - 1e-3);
        V3 axis = normalized(d);
        // The bird's ankle points backwards: bend in the plane of the leg and the heading.
        V3 back = -(W * V3{0, 0, 1});
        V3 perp = normalized(back - axis * dot(back, axis));
        double a = (THIGH * THIGH - SHANK * SHANK + dist * dist) / (2 * dist);
        double h = std::sqrt(std::max(THIGH * THIGH - a * a, 0.0));
        V3 heel = hip + axis * a + perp * h;
        V3 foot_pt = hip + axis * dist;
        V3 joints[3] = {hip, heel, foot_pt};
        for (int j = 0; j < 3; ++j) {
            V3 dir = normalized(j == 0 ? heel - hip : j == 1 ? foot_pt - hip : foot_pt - heel);
            V3 u1 = normalized(cross(dir, W * V3{1, 0, 0}));
            if (length(u1) < 0.5) u1 = W * V3{0, 0, 1};
            V3 u2 = cross(dir, u1);
            double rad = j == 0 ? 0.006 : 0.0035;
            for (int k = 0; k < LEG_SIDES; ++k) {
                double ph = 2 * M_PI * k / LEG_SIDES;
                P.push_back(joints[j] + (u1 * std::cos(ph) + u2 * std::sin(ph)) * rad);
            }
        }
        // Foot: a centre and four toes (three forward, one back), curled in swing.
        V3 centre = foot_pt - V3{0, FOOT_H * 0.8, 0};
        P.push_back(centre);
        const double toe_yaw[TOES] = {-0.45, 0.0, 0.45, M_PI};
        const double toe_len[TOES] = {0.026, 0.032, 0.026, 0.018};
        for (int k = 0; k < TOES; ++k) {
            M3 R = W * rot_y(toe_yaw[k]) * rot_x(curl * (k == 3 ? -1 : 1));
            P.push_back(centre + R * V3{0, 0, toe_len[k]});
            P.push_back(centre + R * V3{0.004, 0, toe_len[k] * 0.25});
        }
    }
};

/// Triangles over the posed vertices, part by part in the pose's order: each
/// call takes the next vertices from `v` on and names them as one part.
struct DoveTopology {
    const std::vector<V3>& P;
    MeshBuilder& mb;
    std::vector<MeshAnimation::Part>& parts;
    int v = 0;

    void sphere(int sides, int rings, const std::string& name) {
        int v0 = v;
        V3 centre = (P[v0] + P[v0 + sides * rings + 1]) * 0.5;
        auto ring = [&](int i, int k) { return v0 + 1 + (i - 1) * sides + (k % sides); };
        for (int k = 0; k < sides; ++k) mb.tri_facing_away(v0, ring(1, k), ring(1, k + 1), centre);
        for (int i = 1; i < rings; ++i)
            for (int k = 0; k < sides; ++k) {
                mb.tri_facing_away(ring(i, k), ring(i, k + 1), ring(i + 1, k + 1), centre);
                mb.tri_facing_away(ring(i, k), ring(i + 1, k + 1), ring(i + 1, k), centre);
            }
        int last = v0 + sides * rings + 1;
        for (int k = 0; k < sides; ++k) mb.tri_facing_away(last, ring(rings, k), ring(rings, k + 1), centre);
        v = last + 1;
        parts.push_back({name, v0, v});
    }
    void tube(int sides, int rings, const std::string& name) {
        int v0 = v;
        for (int r = 0; r + 1 < rings; ++r) {
            V3 c{};
            for (int k = 0; k < sides; ++k) c += P[v0 + r * sides + k] + P[v0 + (r + 1) * sides + k];
            c = c * (0.5 / sides);
            for (int k = 0; k < sides; ++k) {
                int a = v0 + r * sides + k, b = v0 + r * sides + (k + 1) % sides;
                int cc = b + sides, d = a + sides;
                mb.tri_facing_away(a, b, cc, c);
                mb.tri_facing_away(a, cc, d, c);
            }
        }
        v = v0 + sides * rings;
        if (!name.empty()) parts.push_back({name, v0, v});
    }
    void grid(int rows, int cols, const V3& away_from, const std::string& name) {
        int v0 = v;
        for (int r = 0; r + 1 < rows; ++r)
            for (int c = 0; c + 1 < cols; ++c) {
                int a = v0 + r * cols + c, b = a + 1, cc = b + cols, d = a + cols;
                mb.tri_facing_away(a, b, cc, away_from);
                mb.tri_facing_away(a, cc, d, away_from);
            }
        v = v0 + rows * cols;
        parts.push_back({name, v0, v});
    }
    void beak() {
        int v0 = v;
        V3 c{};
        for (int k = 0; k < 5; ++k) c += P[v0 + k];
        c = c * 0.2;
        for (int k = 0; k < 4; ++k) mb.tri_facing_away(v0 + k, v0 + (k + 1) % 4, v0 + 4, c);
        mb.tri_facing_away(v0, v0 + 1, v0 + 2, c);
        mb.tri_facing_away(v0, v0 + 2, v0 + 3, c);
        v = v0 + 5;
        parts.push_back({"beak", v0, v});
    }
    void leg(const std::string& name) {
        int v0 = v;
        tube(LEG_SIDES, 3, "");
        int centre = v;
        V3 below = P[centre] - V3{0, 1, 0};
        for (int k = 0; k < TOES; ++k) mb.tri_facing_away(centre, centre + 1 + 2 * k, centre + 2 + 2 * k, below);
        v = centre + 1 + 2 * TOES;
        parts.push_back({name, v0, v});
    }
};

}  // namespace

SampleDetails make_dove(const SampleOptions& o) {
    // ---- body tessellation from the vertex budget
    const int body_target = o.vertices - FIXED_VERTICES;
    if (body_target < 6 * 3)
        fail(Exit::usage, FileLoc{}, "dove needs at least ", FIXED_VERTICES + 18, " vertices, got ", o.vertices);
    int body_sides = 6, body_rings = 3;
    {
        long best = std::numeric_limits<long>::max();
        for (int s = 6; s <= 512; s += 2)
            for (int r = 3; r <= 512; ++r) {
                long cost = 1000L * std::abs(s * r - body_target) + std::abs(2 * r - s);
                if (cost < best) best = cost, body_sides = s, body_rings = r;
            }
    }
    const int F = o.frames;
    Rng rng(sample_seed(o.seed, 300));
    Gait g;
    g.clip_s = F / FPS;
    const int cycles = std::max(1, int(std::lround(F / CYCLE_FRAMES)));
    g.cycle_s = g.clip_s / cycles;
    g.v_mean = rng.uniform(0.13, 0.17);
    g.v_swing = rng.uniform(0.2, 0.3);
    g.v_phase = rng.uniform(0, 2 * M_PI);
    g.yaw0 = 0;
    g.yaw_swing = rng.uniform(0.04, 0.12);
    g.yaw_phase = rng.uniform(0, 2 * M_PI);
    g.build();
    // Head holds still in the world for 60 % of each step at the mean speed.
    const double head_amp = 0.35 * g.v_mean * 0.6 * (g.cycle_s / 2);

    MeshAnimation anim;
    anim.num_frames = F;
    anim.fps = float(FPS);

    // ---- pose: every vertex of the bird at time t, in a fixed order
    const DovePose pose{g, body_sides, body_rings, head_amp};

    // ---- topology from frame 0
    std::vector<V3> P;
    pose(0.0, P);
    const int n = int(P.size());
    BL_CHECK(n == FIXED_VERTICES + body_sides * body_rings);
    MeshBuilder mb;
    mb.rest = P;
    DoveTopology topo{P, mb, anim.parts};
    V3 body_centre_0 = (P[0] + P[body_sides * body_rings + 1]) * 0.5;
    topo.sphere(body_sides, body_rings, "body");
    topo.sphere(HEAD_SIDES, HEAD_RINGS, "head");
    topo.tube(NECK_SIDES, NECK_RINGS, "neck");
    topo.beak();
    topo.grid(WING_ROWS, WING_COLS, body_centre_0, "wing_left");
    topo.grid(WING_ROWS, WING_COLS, body_centre_0, "wing_right");
    topo.grid(2, TAIL_COLS, body_centre_0 - V3{0, 1, 0}, "tail");
    topo.leg("leg_left");
    topo.leg("leg_right");
    BL_CHECK(topo.v == n);

    // ---- frames
    anim.num_vertices = n;
    anim.triangles = std::move(mb.tris);
    anim.positions.resize(size_t(F) * n * 3);
    SampleDetails out;
    std::vector<V3> arrows(F);
    out.root_track.resize(size_t(F) * 3);
    for (int f = 0; f < F; ++f) {
        double t = f / FPS;
        pose(t, P);
        for (int i = 0; i < n; ++i) put(anim.frame(f) + size_t(i) * 3, P[i]);
        arrows[f] = g.velocity(t);
        put(&out.root_track[size_t(f) * 3], g.root(t));
    }
    out.anim = std::move(anim);
    out.arrow_scale_mps = float(set_normalized_metadata(out.anim, arrows));
    return out;
}

}  // namespace synth::sample
