// The quadruped: a procedural walk cycle of a four-legged animal about 1.4 m
// long, played in place the way game and web walk cycles are (no root motion,
// no velocity metadata): a walker the gait estimate has to read from its stance
// feet. Lateral-sequence walk (left hind, left fore, right hind, right fore a
// quarter cycle apart), each foot planted for 65 % of the cycle and sliding
// backward on the ground at the walking speed while planted, then lifted and
// swung forward; two-bone legs reach from the hips to the feet. The body bobs
// twice per cycle and the head nods. It faces +z, like the real clips.
#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "sample/sample_util.h"

namespace synth::sample {
namespace {

constexpr double FPS = 24.0;
constexpr double SPEED = 1.2;  // m/s at the authored rate
constexpr double DUTY = 0.65;  // share of a cycle a foot is planted
constexpr double FOOT_LIFT = 0.12, THIGH = 0.42, SHANK = 0.42;
constexpr int BODY_RINGS = 12, BODY_SIDES = 10, HEAD_RINGS = 5, HEAD_SIDES = 8, LEG_SIDES = 4;
const V3 BODY_CENTRE{0, 0.88, 0}, BODY_AXES{0.22, 0.25, 0.7};
const V3 HEAD_CENTRE{0, 1.12, 0.86}, HEAD_AXES{0.11, 0.12, 0.2};
// Hips (x right-left, z along the body) and each leg's phase offset in the cycle.
const V3 HIP[4] = {{0.14, 0.8, -0.48}, {0.14, 0.8, 0.5}, {-0.14, 0.8, -0.48}, {-0.14, 0.8, 0.5}};
constexpr double LEG_PHASE[4] = {0.0, 0.25, 0.5, 0.75};

double smoothstep(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3 - 2 * x);
}

// Ellipsoid as rings between two poles, in a fixed vertex order.
void ellipsoid(std::vector<V3>& P, const V3& c, const V3& ax, int rings, int sides) {
    P.push_back(c + V3{0, 0, -ax.z});
    for (int r = 1; r <= rings; ++r) {
        double a = M_PI * r / (rings + 1);
        for (int s = 0; s < sides; ++s) {
            double b = 2 * M_PI * s / sides;
            P.push_back(c +
                        V3{ax.x * std::sin(a) * std::cos(b), ax.y * std::sin(a) * std::sin(b), -ax.z * std::cos(a)});
        }
    }
    P.push_back(c + V3{0, 0, ax.z});
}

void ellipsoid_tris(MeshBuilder& mb, int v0, int rings, int sides, const V3& centre) {
    auto ring = [&](int r, int s) { return v0 + 1 + r * sides + (s % sides); };
    for (int s = 0; s < sides; ++s) mb.tri_facing_away(v0, ring(0, s), ring(0, s + 1), centre);
    for (int r = 0; r + 1 < rings; ++r)
        for (int s = 0; s < sides; ++s) {
            mb.tri_facing_away(ring(r, s), ring(r + 1, s), ring(r + 1, s + 1), centre);
            mb.tri_facing_away(ring(r, s), ring(r + 1, s + 1), ring(r, s + 1), centre);
        }
    int last = v0 + 1 + rings * sides;
    for (int s = 0; s < sides; ++s) mb.tri_facing_away(last, ring(rings - 1, s), ring(rings - 1, s + 1), centre);
}

// Foot on the ground plane relative to its hip's ground point at cycle phase p.
V3 foot(double p, double stride) {
    const double reach = stride * DUTY;  // distance a planted foot travels
    p -= std::floor(p);
    if (p < DUTY) return {0, 0, reach * (0.5 - p / DUTY)};
    double q = (p - DUTY) / (1 - DUTY);
    return {0, FOOT_LIFT * std::sin(M_PI * q), reach * (-0.5 + smoothstep(q))};
}

// Knee of a two-bone leg from hip h to ankle a, bending towards `bend`.
V3 knee(const V3& h, const V3& a, const V3& bend) {
    V3 d = a - h;
    double L = std::clamp(length(d), 1e-6, THIGH + SHANK - 1e-6);
    V3 u = normalized(d);
    double along = (THIGH * THIGH - SHANK * SHANK + L * L) / (2 * L);
    double out = std::sqrt(std::max(0.0, THIGH * THIGH - along * along));
    V3 side = normalized(bend - u * dot(bend, u));
    return h + u * along + side * out;
}

void pose(double t, double cycle_s, std::vector<V3>& P) {
    P.clear();
    const double phase = t / cycle_s, stride = SPEED * cycle_s;
    const V3 bob{0, 0.02 * std::cos(4 * M_PI * phase), 0};
    ellipsoid(P, BODY_CENTRE + bob, BODY_AXES, BODY_RINGS, BODY_SIDES);
    const V3 nod{0, 0.03 * std::sin(4 * M_PI * phase), 0};
    ellipsoid(P, HEAD_CENTRE + bob + nod, HEAD_AXES, HEAD_RINGS, HEAD_SIDES);
    for (int leg = 0; leg < 4; ++leg) {
        V3 h = HIP[leg] + bob;
        V3 f = foot(phase + LEG_PHASE[leg], stride);
        V3 ankle{h.x, 0.04 + f.y, h.z + f.z};
        // Fore knees bend back, hind knees forward (hocks), as the animals' do.
        V3 k = knee(h, ankle, HIP[leg].z > 0 ? V3{0, 0, -1} : V3{0, 0, 1});
        const V3 joints[3] = {h, k, ankle};
        const double radius[3] = {0.07, 0.05, 0.04};
        for (int j = 0; j < 3; ++j)
            for (int s = 0; s < LEG_SIDES; ++s) {
                double b = 2 * M_PI * (s + 0.5) / LEG_SIDES;
                P.push_back(joints[j] + V3{radius[j] * std::cos(b), 0, radius[j] * std::sin(b)});
            }
        P.push_back(V3{ankle.x, ankle.y - 0.04, ankle.z});  // the sole
    }
}

}  // namespace

SampleDetails make_quadruped(const SampleOptions& o) {
    const int F = std::max(2, o.frames);
    // One walk cycle over the clip (at least half a second), so it loops.
    const double cycle_s = F / FPS;
    std::vector<V3> P;
    pose(0.0, cycle_s, P);
    const int n = int(P.size());
    MeshBuilder mb;
    mb.rest = P;
    int v = 0;
    ellipsoid_tris(mb, v, BODY_RINGS, BODY_SIDES, BODY_CENTRE);
    v += BODY_RINGS * BODY_SIDES + 2;
    ellipsoid_tris(mb, v, HEAD_RINGS, HEAD_SIDES, HEAD_CENTRE);
    v += HEAD_RINGS * HEAD_SIDES + 2;
    MeshAnimation anim;
    anim.parts.push_back({"body", 0, BODY_RINGS * BODY_SIDES + 2});
    anim.parts.push_back({"head", BODY_RINGS * BODY_SIDES + 2, v});
    const char* names[4] = {"leg_left_hind", "leg_left_fore", "leg_right_hind", "leg_right_fore"};
    for (int leg = 0; leg < 4; ++leg) {
        int v0 = v;
        for (int j = 0; j + 1 < 3; ++j) {
            // Inside the segment: the midpoint of its two ring centres.
            V3 axis{0, 0, 0};
            for (int s = 0; s < 2 * LEG_SIDES; ++s) axis += P[size_t(v0 + j * LEG_SIDES + s)];
            axis = axis * (1.0 / (2 * LEG_SIDES));
            for (int s = 0; s < LEG_SIDES; ++s) {
                int a = v0 + j * LEG_SIDES + s, b = v0 + j * LEG_SIDES + (s + 1) % LEG_SIDES;
                mb.tri_facing_away(a, a + LEG_SIDES, b + LEG_SIDES, axis);
                mb.tri_facing_away(a, b + LEG_SIDES, b, axis);
            }
        }
        int sole = v0 + 3 * LEG_SIDES;
        V3 above = P[size_t(sole)] + V3{0, 1, 0};
        for (int s = 0; s < LEG_SIDES; ++s)
            mb.tri_facing(v0 + 2 * LEG_SIDES + s, v0 + 2 * LEG_SIDES + (s + 1) % LEG_SIDES, sole,
                          P[size_t(sole)] - above);
        v = sole + 1;
        anim.parts.push_back({names[leg], v0, v});
    }
    BL_CHECK(v == n);
    anim.num_vertices = n;
    anim.num_frames = F;
    anim.fps = float(FPS);
    anim.triangles = std::move(mb.tris);
    anim.positions.resize(size_t(F) * n * 3);
    for (int f = 0; f < F; ++f) {
        pose(f / FPS, cycle_s, P);
        for (int i = 0; i < n; ++i) put(anim.frame(f) + size_t(i) * 3, P[size_t(i)]);
    }
    SampleDetails out;
    out.anim = std::move(anim);
    return out;
}

}  // namespace synth::sample
