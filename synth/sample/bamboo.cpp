// The bamboo clump: each stalk is a chain of rigid internodes joined by
// damped angular springs (stiffer at the base), bent by wind drag on the culm
// and on the leaves it carries, integrated backward-Euler in the linear terms
// (stable at any step). Leaves ride on twigs at the upper nodes, stream
// downwind with the wind's strength and flutter with their own phase. Each
// frame's metadata is the wind arrow at the clump, normalised by its top speed.
#include <algorithm>
#include <cmath>
#include <functional>

#include "base/error.h"
#include "base/memory.h"
#include "base/parallel.h"
#include "sample/sample_util.h"

namespace synth::sample {
namespace {

constexpr double FPS = 24.0;
constexpr int SUBSTEPS = 4;
constexpr double PREROLL_S = 4.0;
constexpr int SEGMENTS = 18;      // internodes per stalk
constexpr int SIDES = 8;          // culm cross-section
constexpr int RINGS_PER_SEG = 3;  // node bulge, just above it, just below the next node
constexpr int TWIGS_PER_NODE = 2, TWIG_VERTS = 6;
constexpr double LEAF_FROM = 0.45;  // leafy nodes start at this fraction of the stalk
constexpr double RHO_AIR = 1.2, CD_CULM = 1.0, CD_LEAVES = 0.35;
constexpr double CULM_DENSITY = 350.0;                 // kg/m^3 of a hollow-averaged culm
constexpr double U_REF = 8.0;                          // m/s at which the joints take their design bend
constexpr double BEND_BASE = 0.008, BEND_TIP = 0.035;  // rad per joint at U_REF: stiffer at the base
constexpr double DAMPING_RATIO = 0.12;
constexpr double REF_HEIGHT = 5.0;
// Spread of the stalks' own stiffness (factor on the joint springs) and of
// their delay behind the clump's gusts.
constexpr double STIFFNESS_MIN = 0.45, STIFFNESS_MAX = 2.2, GUST_DELAY_MAX_S = 1.6;

int stalk_structure_vertices() {
    int leafy = SEGMENTS - int(std::ceil(LEAF_FROM * SEGMENTS));
    return RINGS_PER_SEG * SEGMENTS * SIDES + 1 + leafy * TWIGS_PER_NODE * TWIG_VERTS;
}

struct Leaf {
    int stations;  // 3 or 4 pairs, plus the tip
    double along;  // position on the twig (m)
    double length, width, droop;
    V3 dir, lateral;  // rest direction and width axis, in the segment frame
    double freq, phase_roll, phase_pitch, amp;
};

struct Twig {
    int segment;     // rigid with this internode (its bottom node)
    V3 origin, dir;  // in the segment frame
    double length;
    std::vector<Leaf> leaves;
    std::vector<V3> local_vertices;  // TWIG_VERTS, in the segment frame
};

struct Stalk {
    V3 base;
    std::vector<double> seg_len, radius;  // per segment; radius at its bottom
    std::vector<V3> rest_bend;            // per joint, rotation vector in the parent frame
    std::vector<double> mass, leaf_area, leaf_mass, k, c, inertia;
    std::vector<Twig> twigs;
    double delay_s = 0, turb_amp = 0;
    uint64_t turb_seed = 0;
};

/// Forward kinematics: joint frames R[j] and positions p[j] (p has SEGMENTS+1 entries).
void forward(const Stalk& s, const std::vector<V3>& theta, std::vector<M3>& R, std::vector<V3>& p) {
    M3 parent;
    p[0] = s.base;
    for (int j = 0; j < SEGMENTS; ++j) {
        R[j] = parent * rotation(s.rest_bend[j] + theta[j]);
        p[j + 1] = p[j] + R[j] * V3{0, s.seg_len[j], 0};
        parent = R[j];
    }
}

double wind_profile(double h) { return std::pow(std::max(h, 0.3) / REF_HEIGHT, 0.2); }

// An artist's clump: every stalk its own stiffness and its own delay behind
// the gusts (shelter, where the gust front meets it). Both are stratified
// over the stalks, so no two sway alike however few there are.
void stalk_traits(int n_stalks, Rng& rng, std::vector<double>& stiffness, std::vector<double>& gust_delay) {
    std::vector<int> stiff_rank(n_stalks), delay_rank(n_stalks);
    for (int i = 0; i < n_stalks; ++i) stiff_rank[i] = delay_rank[i] = i;
    for (int i = n_stalks - 1; i > 0; --i) {
        std::swap(stiff_rank[i], stiff_rank[int(rng.next() % uint64_t(i + 1))]);
        std::swap(delay_rank[i], delay_rank[int(rng.next() % uint64_t(i + 1))]);
    }
    stiffness.resize(n_stalks), gust_delay.resize(n_stalks);
    for (int i = 0; i < n_stalks; ++i) {
        stiffness[i] = std::exp(std::log(STIFFNESS_MIN) + std::log(STIFFNESS_MAX / STIFFNESS_MIN) *
                                                              (stiff_rank[i] + rng.uniform(0.2, 0.8)) / n_stalks);
        gust_delay[i] = GUST_DELAY_MAX_S * (delay_rank[i] + rng.uniform(0.2, 0.8)) / n_stalks;
    }
}

// ---- stalks: positions in the clump, sizes, rest curvature, masses
std::vector<Stalk> make_stalks(int n_stalks, uint64_t seed, Rng& rng) {
    std::vector<Stalk> stalks(n_stalks);
    const double clump_r = 0.3 * std::sqrt(double(n_stalks));
    std::vector<V3> bases;
    for (int i = 0; i < n_stalks; ++i) {
        V3 b{0, 0, 0};
        // Dart throwing with a minimum spacing; deterministic, gives up gracefully.
        for (int attempt = 0; attempt < 200; ++attempt) {
            double a = rng.uniform(0, 2 * M_PI), r = clump_r * std::sqrt(rng.uniform());
            b = {r * std::cos(a), 0, r * std::sin(a)};
            bool ok = true;
            for (const auto& q : bases) ok = ok && length(q - b) > 0.22;
            if (ok || i == 0) break;
        }
        if (i == 0 && n_stalks == 1) b = {0, 0, 0};
        bases.push_back(b);
    }
    for (int i = 0; i < n_stalks; ++i) {
        Stalk& s = stalks[i];
        s.base = bases[i];
        double height = rng.uniform(5.0, 8.0), r0 = rng.uniform(0.03, 0.045);
        // Lean away from the clump's centre, arching further with height.
        V3 out = length(s.base) > 1e-6 ? normalized(s.base)
                                       : V3{std::cos(rng.uniform(0, 6.3)), 0, std::sin(rng.uniform(0, 6.3))};
        double lean = rng.uniform(0.03, 0.12), arch = rng.uniform(0.0, 0.012);
        V3 lean_axis = cross(V3{0, 1, 0}, out);  // rotating about it tilts towards `out`
        for (int j = 0; j < SEGMENTS; ++j) {
            double u = (j + 0.5) / SEGMENTS;
            // Internodes are longest mid-culm.
            s.seg_len.push_back(height / SEGMENTS * (0.75 + 0.5 * std::sin(M_PI * u)) / 1.068);
            s.radius.push_back(r0 * (1.0 - 0.65 * j / double(SEGMENTS)));
            s.rest_bend.push_back(lean_axis * ((j == 0 ? lean : arch) + rng.uniform(-0.004, 0.004)));
            s.mass.push_back(CULM_DENSITY * M_PI * s.radius[j] * s.radius[j] * s.seg_len[j] * 0.35);
        }
        s.leaf_area.assign(SEGMENTS, 0.0);
        s.leaf_mass.assign(SEGMENTS, 0.0);
        s.delay_s = 0;  // set once the wind is known
        s.turb_amp = rng.uniform(0.15, 0.3);
        s.turb_seed = sample_seed(seed, 1000 + i);
        int first_leafy = int(std::ceil(LEAF_FROM * SEGMENTS));
        for (int j = first_leafy; j < SEGMENTS; ++j)
            for (int t = 0; t < TWIGS_PER_NODE; ++t) {
                Twig tw;
                tw.segment = j;
                // Alternate sides up the culm, as bamboo branches do.
                double az = (j % 2) * M_PI / 2 + t * M_PI + rng.uniform(-0.4, 0.4);
                double el = rng.uniform(0.45, 0.75);
                tw.dir = {std::cos(az) * std::cos(el), std::sin(el), std::sin(az) * std::cos(el)};
                tw.origin = V3{std::cos(az), 0, std::sin(az)} * (0.6 * s.radius[j]) + V3{0, 0.01, 0};
                double u = (j - first_leafy + 0.5) / double(SEGMENTS - first_leafy);
                tw.length = rng.uniform(0.35, 0.6) * (1.1 - 0.5 * u);
                s.twigs.push_back(tw);
            }
    }
    return stalks;
}

// ---- leaves: fill the vertex budget exactly with 7- and 9-vertex leaves
void add_leaves(std::vector<Stalk>& stalks, int leaf_vertices, Rng& rng) {
    int total_twigs = 0;
    for (const auto& s : stalks) total_twigs += int(s.twigs.size());
    int nine = 0;
    while (nine < 7 && (leaf_vertices - 9 * nine) % 7 != 0) ++nine;
    const int seven = (leaf_vertices - 9 * nine) / 7;
    const int n_leaves = seven + nine;
    int twig_index = 0;
    for (auto& s : stalks)
        for (auto& tw : s.twigs) {
            int count = n_leaves / total_twigs + (twig_index < n_leaves % total_twigs ? 1 : 0);
            for (int q = 0; q < count; ++q) {
                Leaf lf;
                lf.stations = (twig_index < nine && q == 0) ? 4 : 3;
                lf.along = tw.length * (0.25 + 0.75 * (q + 0.5) / count);
                lf.length = rng.uniform(0.12, 0.2);
                lf.width = lf.length * rng.uniform(0.11, 0.15);
                lf.droop = rng.uniform(0.1, 0.3);
                double az = rng.uniform(-1.2, 1.2) + (q % 2 ? 0.6 : -0.6);
                // Leaves spread around the twig and hang somewhat below it.
                V3 side = normalized(cross(tw.dir, V3{0, 1, 0}));
                V3 down = normalized(cross(side, tw.dir));
                lf.dir = normalized(tw.dir * std::cos(az) + side * std::sin(az) - down * rng.uniform(0.2, 0.8));
                lf.lateral = normalized(cross(V3{0, 1, 0}, lf.dir));
                if (length(lf.lateral) < 0.5) lf.lateral = side;
                lf.freq = 2 * M_PI * rng.uniform(1.3, 2.8);
                lf.phase_roll = rng.uniform(0, 2 * M_PI);
                lf.phase_pitch = rng.uniform(0, 2 * M_PI);
                lf.amp = rng.uniform(0.25, 0.5);
                tw.leaves.push_back(lf);
                s.leaf_area[tw.segment] += 0.7 * lf.length * lf.width;
                s.leaf_mass[tw.segment] += 0.2 * 0.7 * lf.length * lf.width;  // 0.2 kg/m^2
            }
            ++twig_index;
        }
}

// ---- joint stiffness from the design bend at U_REF, damping, inertia (at rest)
void set_joint_springs(Stalk& s, double stiffness) {
    std::vector<M3> R(SEGMENTS);
    std::vector<V3> p(SEGMENTS + 1), zero(SEGMENTS);
    forward(s, zero, R, p);
    s.k.resize(SEGMENTS);
    s.c.resize(SEGMENTS);
    s.inertia.resize(SEGMENTS);
    for (int j = 0; j < SEGMENTS; ++j) {
        double torque = 0, inertia = 0, grav = 0;
        for (int m = j; m < SEGMENTS; ++m) {
            V3 c = (p[m] + p[m + 1]) * 0.5;
            double h = c.y, lever = length(c - p[j]);
            double u = U_REF * wind_profile(h);
            double force =
                0.5 * RHO_AIR * u * u * (CD_CULM * 2 * s.radius[m] * s.seg_len[m] + CD_LEAVES * s.leaf_area[m]);
            torque += force * (c.y - p[j].y);
            inertia += (s.mass[m] + s.leaf_mass[m]) * lever * lever;
            grav += (s.mass[m] + s.leaf_mass[m]) * 9.81 * (c.y - p[j].y);
        }
        double bend = BEND_BASE + (BEND_TIP - BEND_BASE) * j / double(SEGMENTS - 1);
        // The spring also carries the weight above it, so a bent culm cannot buckle.
        s.k[j] = stiffness * torque / bend + 2.0 * grav;
        // The chain above swings with the joint; lumping it as 3x its rigid inertia
        // brings the sway down to the ~1 Hz of real culms.
        s.inertia[j] = 3.0 * inertia;
        s.c[j] = 2 * DAMPING_RATIO * std::sqrt(s.k[j] * s.inertia[j]);
    }
}

/// Recorded poses of every stalk, flat: [stalk][frame][joint].
struct StalkPoses {
    int F;
    std::vector<M3> R;
    std::vector<V3> p;
    std::vector<double> strength;  // local wind / U_REF at the leaves
    std::vector<V3> wind_dir;
    StalkPoses(int n_stalks, int frames)
        : F(frames),
          R(size_t(n_stalks) * frames * SEGMENTS),
          p(size_t(n_stalks) * frames * (SEGMENTS + 1)),
          strength(size_t(n_stalks) * frames),
          wind_dir(size_t(n_stalks) * frames) {}
};

// ---- simulate one stalk (independent of the others), recording its frames
void simulate_stalk(const Stalk& s, int64_t si, const Wind& wind, double clip_s, StalkPoses& rec) {
    const int F = rec.F;
    const double dt = 1.0 / (FPS * SUBSTEPS);
    const int preroll_steps = int(std::lround(PREROLL_S * FPS)) * SUBSTEPS;
    const int total_steps = preroll_steps + (F - 1) * SUBSTEPS;
    SmoothNoise turb(s.turb_seed, 1.3, clip_s + 2);
    std::vector<V3> theta(SEGMENTS), omega(SEGMENTS), p(SEGMENTS + 1), prev_c(SEGMENTS), force(SEGMENTS), app(SEGMENTS);
    std::vector<M3> R(SEGMENTS);
    forward(s, theta, R, p);
    for (int j = 0; j < SEGMENTS; ++j) prev_c[j] = (p[j] + p[j + 1]) * 0.5;
    for (int step = 0; step <= total_steps; ++step) {
        double t = -PREROLL_S + step * dt;
        V3 w = wind.at(t - s.delay_s) * (1.0 + s.turb_amp * turb(std::max(t, 0.0)));
        if (step >= preroll_steps && (step - preroll_steps) % SUBSTEPS == 0) {
            size_t f = size_t(si) * F + (step - preroll_steps) / SUBSTEPS;
            std::copy(R.begin(), R.end(), rec.R.begin() + f * SEGMENTS);
            std::copy(p.begin(), p.end(), rec.p.begin() + f * (SEGMENTS + 1));
            rec.strength[f] = length(w) / U_REF;
            rec.wind_dir[f] = normalized(w);
        }
        if (step == total_steps) break;
        // Forces at each internode: culm drag on the normal component, leaf drag, weight.
        for (int j = 0; j < SEGMENTS; ++j) {
            V3 c = (p[j] + p[j + 1]) * 0.5;
            V3 vel = (c - prev_c[j]) * (1.0 / dt);
            prev_c[j] = c;
            V3 axis = R[j] * V3{0, 1, 0};
            V3 u = w * wind_profile(c.y) - vel;
            V3 un = u - axis * dot(u, axis);
            force[j] = un * (0.5 * RHO_AIR * CD_CULM * 2 * s.radius[j] * s.seg_len[j] * length(un)) +
                       u * (0.5 * RHO_AIR * CD_LEAVES * s.leaf_area[j] * length(u)) +
                       V3{0, -9.81 * (s.mass[j] + s.leaf_mass[j]), 0};
            app[j] = c;
        }
        // Torque about each joint from everything above it (suffix sums).
        V3 sum_f{}, sum_m{};
        for (int j = SEGMENTS - 1; j >= 0; --j) {
            sum_f += force[j];
            sum_m += cross(app[j], force[j]);
            V3 tau = sum_m - cross(p[j], sum_f);
            M3 parent = j > 0 ? R[j - 1] : M3{};
            V3 tl = parent.transposed() * tau;
            tl.y = 0;  // culms bend, they do not twist
            double I = s.inertia[j], k = s.k[j], cc = s.c[j];
            // Backward Euler in the spring and damper: stable at any step.
            omega[j] = (omega[j] + (tl - theta[j] * k) * (dt / I)) * (1.0 / (1.0 + dt * cc / I + dt * dt * k / I));
            theta[j] += omega[j] * dt;
        }
        forward(s, theta, R, p);
    }
}

// A thin tapered prism per twig, rigid in its internode's frame.
void add_twig_prisms(std::vector<Stalk>& stalks) {
    for (auto& s : stalks)
        for (auto& tw : s.twigs) {
            V3 side = normalized(cross(tw.dir, V3{0, 1, 0})), up = normalized(cross(side, tw.dir));
            for (int r = 0; r < 2; ++r)
                for (int k = 0; k < 3; ++k) {
                    double a = 2 * M_PI * k / 3, rad = r == 0 ? 0.006 : 0.0025;
                    tw.local_vertices.push_back(tw.origin + tw.dir * (r * tw.length) +
                                                (side * std::cos(a) + up * std::sin(a)) * rad);
                }
        }
}

/// The culm's cross-section directions.
struct RingTable {
    double cos[SIDES], sin[SIDES];
    RingTable() {
        for (int k = 0; k < SIDES; ++k)
            cos[k] = std::cos(2 * M_PI * k / SIDES), sin[k] = std::sin(2 * M_PI * k / SIDES);
    }
};

/// Writes one stalk's vertices for a pose; leaf flutter scales with `strength`.
void emit_stalk(const RingTable& ring, const Stalk& s, const M3* R, const V3* p, double t, double strength,
                const V3& wdir, float* dst) {
    int v = 0;
    auto out_v = [&](const V3& q) { put(dst + size_t(v++) * 3, q); };
    for (int j = 0; j < SEGMENTS; ++j) {
        double r_next = j + 1 < SEGMENTS ? s.radius[j + 1] : s.radius[j] * 0.8;
        const double ys[RINGS_PER_SEG] = {0.0, 0.05 * s.seg_len[j], 0.97 * s.seg_len[j]};
        const double rs[RINGS_PER_SEG] = {j == 0 ? s.radius[0] : s.radius[j] * 1.18, s.radius[j],
                                          0.5 * (s.radius[j] + r_next)};
        for (int r = 0; r < RINGS_PER_SEG; ++r)
            for (int k = 0; k < SIDES; ++k) {
                V3 local{rs[r] * ring.cos[k], ys[r], rs[r] * ring.sin[k]};
                // The ground ring keeps the unrotated frame: the base never moves.
                out_v(j == 0 && r == 0 ? s.base + local : p[j] + R[j] * local);
            }
    }
    out_v(p[SEGMENTS] + R[SEGMENTS - 1] * V3{0, 0.04, 0});
    for (const auto& tw : s.twigs)
        for (const V3& local : tw.local_vertices) out_v(p[tw.segment] + R[tw.segment] * local);
    for (const auto& tw : s.twigs) {
        const M3& Rj = R[tw.segment];
        for (const auto& lf : tw.leaves) {
            V3 base = p[tw.segment] + Rj * (tw.origin + tw.dir * lf.along);
            // Stream towards downwind with the wind's strength.
            V3 d = normalized(Rj * lf.dir + wdir * (1.4 * std::min(strength, 1.5)));
            V3 l = Rj * lf.lateral;
            l = normalized(l - d * dot(l, d));
            if (length(l) < 0.5) l = normalized(cross(V3{0, 1, 0}, d));
            V3 nrm = cross(d, l);
            // Flutter: roll about the midrib and pitch about the width axis, own phase.
            double amp = lf.amp * (0.08 + std::min(strength, 1.5));
            double roll = amp * std::sin(lf.freq * t + lf.phase_roll);
            double pitch = 0.5 * amp * std::sin(1.37 * lf.freq * t + lf.phase_pitch);
            V3 l2 = l * std::cos(roll) + nrm * std::sin(roll);
            V3 n2 = nrm * std::cos(roll) - l * std::sin(roll);
            V3 d2 = d * std::cos(pitch) + n2 * std::sin(pitch);
            n2 = n2 * std::cos(pitch) - d * std::sin(pitch);
            double droop = lf.droop * (1.0 - 0.6 * std::min(strength, 1.0));
            // Leaves curl under their weight: towards world down, across the midrib.
            V3 sag = V3{0, -1, 0} + d2 * d2.y;
            sag = length(sag) > 0.2 ? normalized(sag) : -n2;
            for (int st = 0; st <= lf.stations; ++st) {
                double u = double(st) / lf.stations;
                V3 mid = base + d2 * (u * lf.length) + sag * (droop * u * u * lf.length);
                if (st == lf.stations) {
                    out_v(mid);
                    break;
                }
                double half = 0.5 * lf.width * (0.3 + 0.7 * std::sin(M_PI * std::min(1.0, 0.25 + u)));
                out_v(mid - l2 * half);
                out_v(mid + l2 * half);
            }
        }
    }
}

// Topology of one stalk from the unloaded pose `at` (orientation decided there,
// fixed for all frames), from vertex v0 on; returns the vertex after it.
int add_stalk_triangles(const Stalk& s, int v0, const std::function<V3(int)>& at, MeshBuilder& mb) {
    int rings = RINGS_PER_SEG * SEGMENTS;
    auto ring_v = [&](int r, int k) { return v0 + r * SIDES + (k % SIDES); };
    for (int r = 0; r + 1 < rings; ++r)
        for (int k = 0; k < SIDES; ++k) {
            V3 axis_pt = (at(ring_v(r, 0)) + at(ring_v(r, SIDES / 2))) * 0.5;
            mb.tri_facing_away(ring_v(r, k), ring_v(r, k + 1), ring_v(r + 1, k + 1), axis_pt);
            mb.tri_facing_away(ring_v(r, k), ring_v(r + 1, k + 1), ring_v(r + 1, k), axis_pt);
        }
    int tip = v0 + rings * SIDES;
    V3 top_centre = (at(ring_v(rings - 1, 0)) + at(ring_v(rings - 1, SIDES / 2))) * 0.5;
    V3 top_axis = normalized(at(tip) - top_centre);
    for (int k = 0; k < SIDES; ++k) mb.tri_facing(ring_v(rings - 1, k), ring_v(rings - 1, k + 1), tip, top_axis);
    int v = tip + 1;
    for (size_t t = 0; t < s.twigs.size(); ++t, v += TWIG_VERTS) {
        V3 c0 = (at(v) + at(v + 1) + at(v + 2)) * (1.0 / 3.0);
        V3 c1 = (at(v + 3) + at(v + 4) + at(v + 5)) * (1.0 / 3.0);
        for (int k = 0; k < 3; ++k) {
            int a = v + k, b = v + (k + 1) % 3, c = v + 3 + (k + 1) % 3, d = v + 3 + k;
            V3 centre = (c0 + c1) * 0.5;
            mb.tri_facing_away(a, b, c, centre);
            mb.tri_facing_away(a, c, d, centre);
        }
    }
    for (const auto& tw : s.twigs)
        for (const auto& lf : tw.leaves) {
            V3 up = normalized(cross(at(v + 1) - at(v), at(v + 2) - at(v)));
            if (up.y < 0) up = -up;
            for (int st = 0; st + 1 < lf.stations; ++st) {
                int a = v + 2 * st, b = a + 1, c = a + 3, d = a + 2;
                mb.tri_facing(a, b, c, up);
                mb.tri_facing(a, c, d, up);
            }
            int last = v + 2 * (lf.stations - 1);
            mb.tri_facing(last, last + 1, last + 2, up);
            v += 2 * lf.stations + 1;
        }
    return v;
}

}  // namespace

SampleDetails make_bamboo(const SampleOptions& o) {
    const int per_stalk = stalk_structure_vertices();
    // The paper's clumps: 4 stalks (bamboo1), 5 from 20,000 vertices (bamboo2),
    // fewer where the vertex budget cannot hold them.
    const int n_stalks =
        o.parts > 0 ? o.parts : std::max(1, std::min(o.vertices >= 20000 ? 5 : 4, (o.vertices - 140) / per_stalk));
    const int min_vertices = n_stalks * per_stalk + 7 * 20;
    if (o.vertices < min_vertices)
        fail(Exit::usage, FileLoc{}, "bamboo with ", n_stalks, " stalks needs at least ", min_vertices,
             " vertices, got ", o.vertices);
    Rng rng(sample_seed(o.seed, 200));
    std::vector<double> stiffness, gust_delay;
    stalk_traits(n_stalks, rng, stiffness, gust_delay);
    std::vector<Stalk> stalks = make_stalks(n_stalks, o.seed, rng);
    add_leaves(stalks, o.vertices - n_stalks * per_stalk, rng);

    // ---- wind, with gust fronts crossing the clump
    const double clip_s = o.frames / FPS;
    // One braced list: its initialisers run in order, so the draws keep theirs.
    const Wind::Params wp{.heading_rad = rng.uniform(-0.3, 0.3),
                          .heading_swing = 0.5,
                          .speed_mps = rng.uniform(4.0, 5.0),
                          .speed_swing = 2.5,
                          .gust_mps = 4.0,
                          .min_mps = 0.5};
    Wind wind(sample_seed(o.seed, 201), wp, -PREROLL_S - 2, clip_s + 2);
    V3 mean_dir{std::cos(wp.heading_rad), 0, std::sin(wp.heading_rad)};
    for (int i = 0; i < n_stalks; ++i) stalks[i].delay_s = dot(stalks[i].base, mean_dir) / wp.speed_mps + gust_delay[i];
    for (int si = 0; si < n_stalks; ++si) set_joint_springs(stalks[si], stiffness[si]);

    // ---- simulate every stalk (independent: in parallel, each writes its own frames)
    const int F = o.frames;
    StalkPoses rec(n_stalks, F);
    parallel_for(0, n_stalks, 1, [&](int64_t b, int64_t e) {
        for (int64_t si = b; si < e; ++si) simulate_stalk(stalks[si], si, wind, clip_s, rec);
    });

    // ---- mesh topology and per-frame vertices
    SampleDetails out;
    MeshAnimation& anim = out.anim;
    anim.num_vertices = o.vertices;
    anim.num_frames = F;
    anim.fps = float(FPS);
    synth::resize_large(anim.positions, size_t(F) * o.vertices * 3);
    // Vertex layout per stalk: rings, tip, twigs (6 each), leaves.
    std::vector<int> stalk_first(n_stalks + 1, 0);
    for (int i = 0; i < n_stalks; ++i) {
        int count = per_stalk;
        for (const auto& tw : stalks[i].twigs)
            for (const auto& lf : tw.leaves) count += 2 * lf.stations + 1;
        stalk_first[i + 1] = stalk_first[i] + count;
        anim.parts.push_back({str_cat("stalk", i), stalk_first[i], stalk_first[i + 1]});
    }
    out.truth.resize(o.vertices);
    for (int i = 0; i < n_stalks; ++i)
        std::fill(out.truth.begin() + stalk_first[i], out.truth.begin() + stalk_first[i + 1], i);
    BL_CHECK(stalk_first[n_stalks] == o.vertices);
    add_twig_prisms(stalks);
    const RingTable ring;

    // Unloaded pose: rest kinematics, no wind.
    out.unloaded.resize(size_t(o.vertices) * 3);
    for (int i = 0; i < n_stalks; ++i) {
        std::vector<M3> R(SEGMENTS);
        std::vector<V3> p(SEGMENTS + 1), zero(SEGMENTS);
        forward(stalks[i], zero, R, p);
        emit_stalk(ring, stalks[i], R.data(), p.data(), 0.0, 0.0, {1, 0, 0},
                   out.unloaded.data() + size_t(stalk_first[i]) * 3);
    }
    // Topology from the unloaded pose (orientation decided there, fixed for all frames).
    {
        auto at = [&](int v) {
            const float* q = &out.unloaded[size_t(v) * 3];
            return V3{q[0], q[1], q[2]};
        };
        MeshBuilder mb;
        mb.rest.resize(o.vertices);
        for (int v = 0; v < o.vertices; ++v) mb.rest[v] = at(v);
        for (int i = 0; i < n_stalks; ++i) {
            int v = add_stalk_triangles(stalks[i], stalk_first[i], at, mb);
            BL_CHECK(v == stalk_first[i + 1]);
        }
        anim.triangles = std::move(mb.tris);
    }

    // Frames: independent, so in parallel; each writes its own slice.
    parallel_for(0, int64_t(F) * n_stalks, 8, [&](int64_t b, int64_t e) {
        for (int64_t job = b; job < e; ++job) {
            int f = int(job / n_stalks), i = int(job % n_stalks);
            size_t idx = size_t(i) * F + f;
            emit_stalk(ring, stalks[i], &rec.R[idx * SEGMENTS], &rec.p[idx * (SEGMENTS + 1)], f / FPS,
                       rec.strength[idx], rec.wind_dir[idx], anim.frame(f) + size_t(stalk_first[i]) * 3);
        }
    });

    std::vector<V3> arrows(F);
    for (int f = 0; f < F; ++f) arrows[f] = wind.at(f / FPS);
    out.arrow_scale_mps = float(set_normalized_metadata(anim, arrows));
    return out;
}

}  // namespace synth::sample
