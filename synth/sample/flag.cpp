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
constexpr int POLE_SIDES = 8;  // two rings: 16 vertices
constexpr double FPS = 24.0;
constexpr int SUBSTEPS = 16, ITERATIONS = 1;
constexpr int MAX_VERTICES = 1000;  // finer grids would need more substeps to stay stable
constexpr double PREROLL_S = 3.0;
constexpr double AREA_DENSITY = 0.3;  // kg/m^2, a sturdy flag fabric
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

/// Long-range attachment: a cloth vertex and the pinned vertex it may not drift beyond.
struct Tether {
    int v, pin;
    double rest;
};

/// The cloth's vertex grid: nx along the flag, ny down the pole, pinned column i = 0.
struct Grid {
    int nx, ny;
    double dx, dy;
    int cid(int i, int j) const { return j * nx + i; }
};

// ---- mesh: cloth grid in the x-y plane (pinned column i = 0 on the pole axis), then the pole
void add_cloth(const Grid& g, MeshBuilder& mb, std::vector<float>& uvs) {
    const int nx = g.nx, ny = g.ny;
    auto cid = [&g](int i, int j) { return g.cid(i, j); };
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) mb.add({i * g.dx, FLAG_TOP - FLAG_H + j * g.dy, 0.0});
    for (int j = 0; j + 1 < ny; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
            int a = cid(i, j), b = cid(i + 1, j), c = cid(i + 1, j + 1), d = cid(i, j + 1);
            // Alternate the diagonal so the cloth has no preferred shear direction.
            std::array<std::array<int, 3>, 2> q = ((i + j) % 2 == 0)
                                                      ? std::array<std::array<int, 3>, 2>{{{a, b, c}, {a, c, d}}}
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
}

void add_pole(MeshBuilder& mb, std::vector<float>& uvs) {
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
}

// ---- constraints: structural, shear, bending (two cells apart)
std::vector<Constraint> cloth_constraints(const Grid& g, const MeshBuilder& mb) {
    std::vector<Constraint> cons;
    auto link = [&](int i0, int j0, int i1, int j1, double compliance) {
        if (i1 < 0 || i1 >= g.nx || j1 < 0 || j1 >= g.ny) return;
        int a = g.cid(i0, j0), b = g.cid(i1, j1);
        if (i0 == 0 && i1 == 0) return;  // both pinned
        cons.push_back({a, b, length(mb.rest[a] - mb.rest[b]), compliance});
    };
    for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
            link(i, j, i + 1, j, 0.0);
            link(i, j, i, j + 1, 0.0);
            link(i, j, i + 1, j + 1, SHEAR_COMPLIANCE);
            link(i + 1, j, i, j + 1, SHEAR_COMPLIANCE);
            link(i, j, i + 2, j, BEND_COMPLIANCE);
            link(i, j, i, j + 2, BEND_COMPLIANCE);
        }
    return cons;
}

// ---- long-range attachments (Kim, Chentanez, Mueller 2012): no cloth vertex may
// drift further from a pinned vertex than its rest distance, which keeps a
// hanging cloth from stretching at any grid size with one solver sweep.
std::vector<Tether> cloth_tethers(const Grid& g, const MeshBuilder& mb) {
    std::vector<Tether> tethers;
    for (int j = 0; j < g.ny; ++j)
        for (int i = 1; i < g.nx; ++i)
            for (int pj : {j, 0, g.ny - 1}) {
                if (pj != j && (j == 0 || j == g.ny - 1)) continue;  // same pin as the row's own
                int v = g.cid(i, j), pin = g.cid(0, pj);
                tethers.push_back({v, pin, length(mb.rest[v] - mb.rest[pin])});
            }
    return tethers;
}

/// The wind the flag flies in, with travelling ripples that make the cloth
/// flutter rather than settle.
struct FlagWind {
    Wind wind;
    double ripple_k, ripple_phase, ripple_k2, ripple_phase2;
};

// ---- wind
FlagWind flag_wind(const SampleOptions& o) {
    Rng rng(sample_seed(o.seed, 100));
    const double clip_s = o.frames / FPS;
    const Wind::Params wp{.heading_rad = rng.uniform(-0.35, 0.35),
                          .heading_swing = 0.6,
                          .speed_mps = rng.uniform(2.5, 3.5),
                          .speed_swing = 2.3,
                          .gust_mps = 3.0};
    Wind wind(sample_seed(o.seed, 101), wp, -PREROLL_S, clip_s);
    const double ripple_k = 2 * M_PI / rng.uniform(0.7, 1.0), ripple_phase = rng.uniform(0, 2 * M_PI);
    const double ripple_k2 = 2 * M_PI / rng.uniform(0.3, 0.45), ripple_phase2 = rng.uniform(0, 2 * M_PI);
    return {std::move(wind), ripple_k, ripple_phase, ripple_k2, ripple_phase2};
}

/// The cloth's XPBD state between substeps (the first nc vertices of the mesh).
struct ClothSim {
    const FlagWind& fw;
    const std::vector<Constraint>& cons;
    const std::vector<Tether>& tethers;
    const std::vector<std::array<int32_t, 3>>& cloth_tris;
    std::vector<double> inv_mass, mass;
    int nc;
    double dt;
    std::vector<V3> x, v, p, force;
    std::vector<double> lambda, alpha_tilde, inv_denom;
    double damp;

    // ---- masses from triangle areas (pinned column: infinite)
    ClothSim(const FlagWind& w, const std::vector<Constraint>& c, const std::vector<Tether>& t,
             const std::vector<std::array<int32_t, 3>>& tris, const MeshBuilder& mb, int nx, int nc_)
        : fw(w), cons(c), tethers(t), cloth_tris(tris), inv_mass(nc_, 0.0), mass(nc_, 0.0), nc(nc_) {
        for (const auto& tr : cloth_tris) {
            double area = 0.5 * length(cross(mb.rest[tr[1]] - mb.rest[tr[0]], mb.rest[tr[2]] - mb.rest[tr[0]]));
            for (int k = 0; k < 3; ++k) mass[tr[k]] += AREA_DENSITY * area / 3;
        }
        for (int i = 0; i < nc; ++i) inv_mass[i] = (i % nx == 0) ? 0.0 : 1.0 / mass[i];
        x.assign(mb.rest.begin(), mb.rest.begin() + nc);
        v.resize(nc), p.resize(nc), force.resize(nc);
        lambda.resize(cons.size());
        dt = 1.0 / (FPS * SUBSTEPS);
        // Per-constraint XPBD terms are fixed (masses and step do not change).
        alpha_tilde.resize(cons.size()), inv_denom.resize(cons.size());
        for (size_t ci = 0; ci < cons.size(); ++ci) {
            alpha_tilde[ci] = cons[ci].compliance / (dt * dt);
            inv_denom[ci] = 1.0 / (inv_mass[cons[ci].a] + inv_mass[cons[ci].b] + alpha_tilde[ci]);
        }
        damp = std::exp(-DAMPING_PER_S * dt);
    }

    // Forces: gravity plus aerodynamic pressure (normal) and skin drag (tangent) per triangle.
    void gather_forces(double t) {
        V3 w = fw.wind.at(t);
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
            double r1 = std::sin(fw.ripple_k * (s - ws * t) + fw.ripple_phase);
            double r2 = std::sin(fw.ripple_k2 * (s - 0.8 * ws * t) + fw.ripple_phase2);
            V3 wl = w + (V3{0, 1, 0} * (0.18 * r1) + side * (0.12 * r2)) * ws;
            V3 u = wl - (v[tr[0]] + v[tr[1]] + v[tr[2]]) * (1.0 / 3.0);
            double un = dot(u, nh);
            V3 ut = u - nh * un;
            double area = 0.5 * area2;
            V3 fa = nh * (0.5 * RHO_AIR * C_NORMAL * area * std::abs(un) * un) +
                    ut * (0.5 * RHO_AIR * C_TANGENT * area * length(ut));
            for (int k = 0; k < 3; ++k) force[tr[k]] += fa * (1.0 / 3.0);
        }
    }

    // XPBD projection, Gauss-Seidel in a fixed order (deterministic), then the tethers.
    void project() {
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
    }

    /// One substep from time t.
    void step(double t) {
        gather_forces(t);
        for (int i = 0; i < nc; ++i) {
            if (inv_mass[i] > 0) v[i] = (v[i] + force[i] * (dt * inv_mass[i])) * damp;
            p[i] = x[i] + v[i] * dt;
        }
        project();
        for (int i = 0; i < nc; ++i) {
            v[i] = (p[i] - x[i]) * (1.0 / dt);
            x[i] = p[i];
        }
    }
};

}  // namespace

SampleDetails make_flag(const SampleOptions& o) {
    const int pole_vertices = 2 * POLE_SIDES;
    if (o.vertices < pole_vertices + 6)
        fail(Exit::usage, FileLoc{}, "flag needs at least ", pole_vertices + 6, " vertices, got ", o.vertices);
    if (o.vertices > MAX_VERTICES)
        fail(Exit::usage, FileLoc{}, "flag supports up to ", MAX_VERTICES, " vertices, got ", o.vertices);
    auto [nx, ny] = pick_grid(o.vertices - pole_vertices);
    const Grid grid{nx, ny, FLAG_W / (nx - 1), FLAG_H / (ny - 1)};
    const int nc = nx * ny;

    MeshBuilder mb;
    std::vector<float> uvs;
    add_cloth(grid, mb, uvs);
    add_pole(mb, uvs);
    const int n = int(mb.rest.size());
    const std::vector<Constraint> cons = cloth_constraints(grid, mb);
    const std::vector<Tether> tethers = cloth_tethers(grid, mb);
    const std::vector<std::array<int32_t, 3>> cloth_tris(mb.tris.begin(), mb.tris.begin() + 2 * (nx - 1) * (ny - 1));
    const FlagWind fw = flag_wind(o);

    // ---- simulate
    ClothSim sim(fw, cons, tethers, cloth_tris, mb, nx, nc);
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
        for (int i = 0; i < nc; ++i) put(dst + size_t(i) * 3, sim.x[i]);
        for (int i = nc; i < n; ++i) put(dst + size_t(i) * 3, mb.rest[i]);
        arrows[f] = fw.wind.at(t);
    };
    for (int step = 0; step <= total_steps; ++step) {
        double t = -PREROLL_S + step * sim.dt;
        if (step >= preroll_steps && (step - preroll_steps) % SUBSTEPS == 0)
            record((step - preroll_steps) / SUBSTEPS, t);
        if (step == total_steps) break;
        sim.step(t);
    }
    out.arrow_scale_mps = float(set_normalized_metadata(anim, arrows));
    return out;
}

}  // namespace synth::sample
