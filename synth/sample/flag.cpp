// The flag: a rectangular cloth pinned along one edge to a static pole,
// simulated with small-step XPBD (distance constraints, several substeps per
// frame: unconditionally stable) under a drifting, gusting wind. Each frame's
// metadata is the simulator's wind arrow, normalised by the run's top speed.
#include <algorithm>
#include <cmath>
#include <limits>

#include "base/error.h"
#include "sample/sample_util.h"

namespace synth::sample {
namespace {

constexpr double FLAG_W = 1.5, FLAG_H = 1.0;  // metres
constexpr double FLAG_TOP = 2.95, POLE_H = 3.0, POLE_R = 0.03;
constexpr int POLE_SIDES = 8;                 // two rings: 16 vertices
constexpr double FPS = 24.0;
constexpr int SUBSTEPS = 16, ITERATIONS = 1;
constexpr int MAX_VERTICES = 1000;  // finer grids would need more substeps to stay stable
constexpr double PREROLL_S = 3.0;
constexpr double AREA_DENSITY = 0.3;           // kg/m^2, a sturdy flag fabric
constexpr double RHO_AIR = 1.2, C_NORMAL = 1.2, C_TANGENT = 0.05;
constexpr double DAMPING_PER_S = 0.4;
// XPBD compliances (m/N): stretch is hard, shear and bending soft so the cloth drapes.
constexpr double SHEAR_COMPLIANCE = 2e-2, BEND_COMPLIANCE = 5.0;

/// Grid size (along the flag, down the pole) whose vertex count is nearest
/// `target`, preferring cells close to square.
std::pair<int, int> pick_grid(int target) {
    std::pair<int, int> best{3, 2};
    double best_cost = std::numeric_limits<double>::infinity();
    for (int ny = 2; ny <= 2000 && ny * 2 <= target; ++ny)
        for (int nx = std::max(2, target / ny - 2); nx <= target / ny + 2; ++nx) {
            double cell = (FLAG_W / (nx - 1)) / (FLAG_H / (ny - 1));
            double cost = std::abs(nx * ny - target) / double(target) + 0.1 * std::abs(std::log(cell));
            if (cost < best_cost) best_cost = cost, best = {nx, ny};
        }
    return best;
}

struct Constraint {
    int a, b;
    double rest, compliance;
};

}  // namespace

SampleDetails make_flag(const SampleOptions& o) {
    const int pole_vertices = 2 * POLE_SIDES;
    if (o.vertices < pole_vertices + 6)
        fail(Exit::usage, FileLoc{}, "flag needs at least ", pole_vertices + 6, " vertices, got ", o.vertices);
    if (o.vertices > MAX_VERTICES)
        fail(Exit::usage, FileLoc{}, "flag supports up to ", MAX_VERTICES, " vertices, got ", o.vertices);
    auto [nx, ny] = pick_grid(o.vertices - pole_vertices);
    // Gauss-Seidel needs more sweeps the more edges a constraint chain has.
    const int nc = nx * ny;
    const double dx = FLAG_W / (nx - 1), dy = FLAG_H / (ny - 1);
    auto cid = [nx](int i, int j) { return j * nx + i; };

    // ---- mesh: cloth grid in the x-y plane (pinned column i = 0 on the pole axis), then the pole
    MeshBuilder mb;
    std::vector<float> uvs;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) mb.add({i * dx, FLAG_TOP - FLAG_H + j * dy, 0.0});
    for (int j = 0; j + 1 < ny; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
            int a = cid(i, j), b = cid(i + 1, j), c = cid(i + 1, j + 1), d = cid(i, j + 1);
            // Alternate the diagonal so the cloth has no preferred shear direction.
            std::array<std::array<int, 3>, 2> q = ((i + j) % 2 == 0) ? std::array<std::array<int, 3>, 2>{{{a, b, c}, {a, c, d}}}
                                                                     : std::array<std::array<int, 3>, 2>{{{a, b, d}, {b, c, d}}};
            for (auto& t : q) {
                mb.tri_facing(t[0], t[1], t[2], {0, 0, 1});
                for (int k = 0; k < 3; ++k) {
                    int v = mb.tris.back()[k];
                    uvs.push_back(float((v % nx) / double(nx - 1)));
                    uvs.push_back(float((v / nx) / double(ny - 1)));
                }
            }
        }
    const int pole0 = int(mb.rest.size());
    for (int r = 0; r < 2; ++r)
        for (int k = 0; k < POLE_SIDES; ++k) {
            double a = 2 * M_PI * k / POLE_SIDES;
            mb.add({POLE_R * std::cos(a), r * POLE_H, POLE_R * std::sin(a)});
        }
    auto pid = [pole0](int r, int k) { return pole0 + r * POLE_SIDES + (k % POLE_SIDES); };
    for (int k = 0; k < POLE_SIDES; ++k) {
        double mid = 2 * M_PI * (k + 0.5) / POLE_SIDES;
        V3 outward{std::cos(mid), 0, std::sin(mid)};
        int a = pid(0, k), b = pid(0, k + 1), c = pid(1, k + 1), d = pid(1, k);
        for (auto t : {std::array<int, 3>{a, b, c}, std::array<int, 3>{a, c, d}}) {
            mb.tri_facing(t[0], t[1], t[2], outward);
            for (int corner = 0; corner < 3; ++corner) {
                int local = mb.tris.back()[corner] - pole0;
                // Corners on the face's far side take u = (k+1)/S, so the seam face wraps to u = 1.
                int ku = (local % POLE_SIDES == k) ? k : k + 1;
                uvs.push_back(float(ku / double(POLE_SIDES)));
                uvs.push_back(float(local / POLE_SIDES));
            }
        }
    }
    for (int r = 0; r < 2; ++r)
        for (int k = 1; k + 1 < POLE_SIDES; ++k) {
            mb.tri_facing(pid(r, 0), pid(r, k), pid(r, k + 1), {0, r == 0 ? -1.0 : 1.0, 0});
            for (int c = 0; c < 3; ++c) {
                const V3& p = mb.rest[mb.tris.back()[c]];
                uvs.push_back(float(0.5 + 0.5 * p.x / POLE_R));
                uvs.push_back(float(0.5 + 0.5 * p.z / POLE_R));
            }
        }
    const int n = int(mb.rest.size());

    // ---- constraints: structural, shear, bending (two cells apart)
    std::vector<Constraint> cons;
    auto link = [&](int i0, int j0, int i1, int j1, double compliance) {
        if (i1 < 0 || i1 >= nx || j1 < 0 || j1 >= ny) return;
        int a = cid(i0, j0), b = cid(i1, j1);
        if (i0 == 0 && i1 == 0) return;  // both pinned
        cons.push_back({a, b, length(mb.rest[a] - mb.rest[b]), compliance});
    };
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            link(i, j, i + 1, j, 0.0);
            link(i, j, i, j + 1, 0.0);
            link(i, j, i + 1, j + 1, SHEAR_COMPLIANCE);
            link(i + 1, j, i, j + 1, SHEAR_COMPLIANCE);
            link(i, j, i + 2, j, BEND_COMPLIANCE);
            link(i, j, i, j + 2, BEND_COMPLIANCE);
        }

    // ---- long-range attachments (Kim, Chentanez, Mueller 2012): no cloth vertex may
    // drift further from a pinned vertex than its rest distance, which keeps a
    // hanging cloth from stretching at any grid size with one solver sweep.
    struct Tether {
        int v, pin;
        double rest;
    };
    std::vector<Tether> tethers;
    for (int j = 0; j < ny; ++j)
        for (int i = 1; i < nx; ++i)
            for (int pj : {j, 0, ny - 1}) {
                if (pj != j && (j == 0 || j == ny - 1)) continue;  // same pin as the row's own
                int v = cid(i, j), pin = cid(0, pj);
                tethers.push_back({v, pin, length(mb.rest[v] - mb.rest[pin])});
            }

    // ---- masses from triangle areas (pinned column: infinite)
    std::vector<double> inv_mass(nc, 0.0), mass(nc, 0.0);
    std::vector<std::array<int32_t, 3>> cloth_tris(mb.tris.begin(), mb.tris.begin() + 2 * (nx - 1) * (ny - 1));
    for (const auto& t : cloth_tris) {
        double area = 0.5 * length(cross(mb.rest[t[1]] - mb.rest[t[0]], mb.rest[t[2]] - mb.rest[t[0]]));
        for (int c = 0; c < 3; ++c) mass[t[c]] += AREA_DENSITY * area / 3;
    }
    for (int v = 0; v < nc; ++v) inv_mass[v] = (v % nx == 0) ? 0.0 : 1.0 / mass[v];

    // ---- wind
    Rng rng(sample_seed(o.seed, 100));
    const double clip_s = o.frames / FPS;
    Wind::Params wp;
    wp.heading_rad = rng.uniform(-0.35, 0.35);
    wp.heading_swing = 0.6;
    wp.speed_mps = rng.uniform(2.5, 3.5);
    wp.speed_swing = 2.3;
    wp.gust_mps = 3.0;
    Wind wind(sample_seed(o.seed, 101), wp, -PREROLL_S, clip_s);
    // Travelling ripples in the wind make the cloth flutter rather than settle.
    const double ripple_k = 2 * M_PI / rng.uniform(0.7, 1.0), ripple_phase = rng.uniform(0, 2 * M_PI);
    const double ripple_k2 = 2 * M_PI / rng.uniform(0.3, 0.45), ripple_phase2 = rng.uniform(0, 2 * M_PI);

    // ---- simulate
    std::vector<V3> x(mb.rest.begin(), mb.rest.begin() + nc), v(nc), p(nc), force(nc);
    std::vector<double> lambda(cons.size());
    const double dt = 1.0 / (FPS * SUBSTEPS);
    // Per-constraint XPBD terms are fixed (masses and step do not change).
    std::vector<double> alpha_tilde(cons.size()), inv_denom(cons.size());
    for (size_t ci = 0; ci < cons.size(); ++ci) {
        alpha_tilde[ci] = cons[ci].compliance / (dt * dt);
        inv_denom[ci] = 1.0 / (inv_mass[cons[ci].a] + inv_mass[cons[ci].b] + alpha_tilde[ci]);
    }
    const double damp = std::exp(-DAMPING_PER_S * dt);
    SampleDetails out;
    MeshAnimation& anim = out.anim;
    anim.num_vertices = n;
    anim.num_frames = o.frames;
    anim.fps = float(FPS);
    anim.triangles = mb.tris;
    anim.corner_uvs = std::move(uvs);
    anim.parts = {{"cloth", 0, nc}, {"pole", nc, n}};
    anim.positions.resize(size_t(o.frames) * n * 3);
    std::vector<V3> arrows(o.frames);
    out.unloaded.resize(size_t(n) * 3);
    for (int i = 0; i < n; ++i) put(&out.unloaded[size_t(i) * 3], mb.rest[i]);

    const int preroll_steps = int(std::lround(PREROLL_S * FPS)) * SUBSTEPS;
    const int total_steps = preroll_steps + (o.frames - 1) * SUBSTEPS;
    auto record = [&](int f, double t) {
        float* dst = anim.frame(f);
        for (int i = 0; i < nc; ++i) put(dst + size_t(i) * 3, x[i]);
        for (int i = nc; i < n; ++i) put(dst + size_t(i) * 3, mb.rest[i]);
        arrows[f] = wind.at(t);
    };
    for (int step = 0; step <= total_steps; ++step) {
        double t = -PREROLL_S + step * dt;
        if (step >= preroll_steps && (step - preroll_steps) % SUBSTEPS == 0) record((step - preroll_steps) / SUBSTEPS, t);
        if (step == total_steps) break;

        // Forces: gravity plus aerodynamic pressure (normal) and skin drag (tangent) per triangle.
        V3 w = wind.at(t);
        double ws = length(w);
        V3 wd = ws > 0 ? w * (1.0 / ws) : V3{1, 0, 0};
        V3 side = normalized(cross({0, 1, 0}, wd));
        for (int i = 0; i < nc; ++i) force[i] = {0, -9.81 * mass[i], 0};
        for (const auto& tr : cloth_tris) {
            const V3 &a = x[tr[0]], &b = x[tr[1]], &c = x[tr[2]];
            V3 nrm = cross(b - a, c - a);
            double area2 = length(nrm);
            if (area2 < 1e-12) continue;
            V3 nh = nrm * (1.0 / area2);
            V3 mid = (a + b + c) * (1.0 / 3.0);
            double s = dot(mid, wd);
            double r1 = std::sin(ripple_k * (s - ws * t) + ripple_phase);
            double r2 = std::sin(ripple_k2 * (s - 0.8 * ws * t) + ripple_phase2);
            V3 wl = w + (V3{0, 1, 0} * (0.18 * r1) + side * (0.12 * r2)) * ws;
            V3 u = wl - (v[tr[0]] + v[tr[1]] + v[tr[2]]) * (1.0 / 3.0);
            double un = dot(u, nh);
            V3 ut = u - nh * un;
            double area = 0.5 * area2;
            V3 fa = nh * (0.5 * RHO_AIR * C_NORMAL * area * std::abs(un) * un) +
                    ut * (0.5 * RHO_AIR * C_TANGENT * area * length(ut));
            for (int k = 0; k < 3; ++k) force[tr[k]] += fa * (1.0 / 3.0);
        }
        for (int i = 0; i < nc; ++i) {
            if (inv_mass[i] > 0) v[i] = (v[i] + force[i] * (dt * inv_mass[i])) * damp;
            p[i] = x[i] + v[i] * dt;
        }
        // XPBD projection, Gauss-Seidel in a fixed order (deterministic).
        std::fill(lambda.begin(), lambda.end(), 0.0);
        for (int it = 0; it < ITERATIONS; ++it)
            for (size_t ci = 0; ci < cons.size(); ++ci) {
                const Constraint& k = cons[ci];
                V3 d = p[k.a] - p[k.b];
                double len = length(d);
                if (len < 1e-12) continue;
                double dl = (-(len - k.rest) - alpha_tilde[ci] * lambda[ci]) * inv_denom[ci];
                lambda[ci] += dl;
                V3 g = d * (dl / len);
                p[k.a] += g * inv_mass[k.a];
                p[k.b] -= g * inv_mass[k.b];
            }
        for (const Tether& tt : tethers) {
            V3 d = p[tt.v] - p[tt.pin];
            double len = length(d);
            if (len > tt.rest) p[tt.v] -= d * ((len - tt.rest) / len);
        }
        for (int i = 0; i < nc; ++i) {
            v[i] = (p[i] - x[i]) * (1.0 / dt);
            x[i] = p[i];
        }
    }
    out.arrow_scale_mps = float(set_normalized_metadata(anim, arrows));
    return out;
}

}  // namespace synth::sample
