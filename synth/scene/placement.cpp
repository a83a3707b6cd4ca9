#include "scene/placement.h"

#include <algorithm>
#include <cmath>

#include "base/log.h"
#include "scene/constraints.h"
#include "scene/random.h"

namespace synth {

namespace {

constexpr double DEG = M_PI / 180.0;

double cross(const Vec2d& o, const Vec2d& a, const Vec2d& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

bool in_triangle(const Vec2d& p, const Vec2d& a, const Vec2d& b, const Vec2d& c) {
    // Counter-clockwise triangle; points on an edge count as inside so that a
    // reflex vertex touching the ear blocks it.
    return cross(a, b, p) >= 0 && cross(b, c, p) >= 0 && cross(c, a, p) >= 0;
}

/// Buckets of instance ids on a dense grid of ground cells over the scene's
/// regions. Each box goes into every cell its bounding box touches, so a query
/// looks only at the cells of its own box. Coordinates outside the grid clamp
/// to its border cells, which keeps overlapping boxes in shared cells.
class CellGrid {
public:
    CellGrid(double x0, double z0, double x1, double z1, double cell) : m_x0(x0), m_z0(z0) {
        // Cap the cell count (memory) by growing the cells for huge, sparse scenes.
        constexpr double MAX_CELLS = 1 << 22;
        double w = std::max(x1 - x0, 1e-9), h = std::max(z1 - z0, 1e-9);
        cell = std::max(cell, std::sqrt(w * h / MAX_CELLS));
        m_inv = 1.0 / cell;
        m_nx = static_cast<int>(std::min(w * m_inv + 1, MAX_CELLS));
        m_nz = static_cast<int>(std::min(h * m_inv + 1, MAX_CELLS / m_nx));
        m_head.assign(static_cast<size_t>(m_nx) * m_nz, -1);
    }

    template <typename F>
    void for_cells(const double* bb, F&& f) const {
        int i0 = cx(bb[0]), i1 = cx(bb[2]), j0 = cz(bb[1]), j1 = cz(bb[3]);
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i)
                if (!f(static_cast<size_t>(j) * m_nx + i)) return;
    }
    void insert(int id, const double* bb) {
        for_cells(bb, [&](size_t c) {
            m_nodes.push_back({id, m_head[c]});
            m_head[c] = static_cast<int>(m_nodes.size()) - 1;
            return true;
        });
    }
    /// Call f(id) for the ids in cell c until f returns false; returns false then.
    template <typename F>
    bool visit(size_t c, F&& f) const {
        for (int n = m_head[c]; n >= 0; n = m_nodes[n].next)
            if (!f(m_nodes[n].id)) return false;
        return true;
    }
    void reserve(size_t n) { m_nodes.reserve(n); }

private:
    int cx(double x) const { return std::clamp(static_cast<int>(std::floor((x - m_x0) * m_inv)), 0, m_nx - 1); }
    int cz(double z) const { return std::clamp(static_cast<int>(std::floor((z - m_z0) * m_inv)), 0, m_nz - 1); }
    struct Node {
        int id, next;
    };
    double m_x0, m_z0, m_inv = 1;
    int m_nx = 1, m_nz = 1;
    std::vector<int> m_head;
    std::vector<Node> m_nodes;
};

/// x0, z0, x1, z1
using Aabb = std::array<double, 4>;

Aabb aabb_of(const GroundBox& b) {
    double ex = std::abs(b.u[0]) * b.hu + std::abs(b.v[0]) * b.hv;
    double ez = std::abs(b.u[1]) * b.hu + std::abs(b.v[1]) * b.hv;
    return {b.center[0] - ex, b.center[1] - ez, b.center[0] + ex, b.center[1] + ez};
}

/// Uniform points in a polygon: triangles chosen by area, then uniform in the triangle.
class PolygonSampler {
public:
    explicit PolygonSampler(const std::vector<Vec2d>& polygon) : m_poly(polygon) {
        m_tris = triangulate_polygon(polygon);
        double acc = 0;
        for (const auto& t : m_tris) {
            acc += std::abs(cross(m_poly[t[0]], m_poly[t[1]], m_poly[t[2]])) * 0.5;
            m_cdf.push_back(acc);
        }
    }
    double area() const { return m_cdf.empty() ? 0.0 : m_cdf.back(); }
    Vec2d sample(SplitMix64& rng) const {
        double u = rng.uniform() * area();
        size_t t = static_cast<size_t>(std::upper_bound(m_cdf.begin(), m_cdf.end(), u) - m_cdf.begin());
        t = std::min(t, m_tris.size() - 1);
        const Vec2d& a = m_poly[m_tris[t][0]];
        const Vec2d& b = m_poly[m_tris[t][1]];
        const Vec2d& c = m_poly[m_tris[t][2]];
        double r1 = rng.uniform(), r2 = rng.uniform();
        if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
        return {a[0] + (b[0] - a[0]) * r1 + (c[0] - a[0]) * r2, a[1] + (b[1] - a[1]) * r1 + (c[1] - a[1]) * r2};
    }

private:
    const std::vector<Vec2d>& m_poly;
    std::vector<std::array<int, 3>> m_tris;
    std::vector<double> m_cdf;
};

}  // namespace

std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec2d>& polygon) {
    std::vector<std::array<int, 3>> tris;
    int n = static_cast<int>(polygon.size());
    if (n < 3) return tris;
    std::vector<int> idx(n);
    for (int i = 0; i < n; ++i) idx[i] = i;
    double area2 = 0;
    for (int i = 0; i < n; ++i) {
        const Vec2d& a = polygon[i];
        const Vec2d& b = polygon[(i + 1) % n];
        area2 += a[0] * b[1] - b[0] * a[1];
    }
    if (area2 < 0) std::reverse(idx.begin(), idx.end());
    // Ear clipping: O(n²) per ear in the worst case, fine for hand-drawn regions.
    while (idx.size() > 3) {
        int m = static_cast<int>(idx.size());
        bool clipped = false;
        for (int i = 0; i < m && !clipped; ++i) {
            int ip = idx[(i + m - 1) % m], ic = idx[i], in = idx[(i + 1) % m];
            const Vec2d &a = polygon[ip], &b = polygon[ic], &c = polygon[in];
            if (cross(a, b, c) <= 0) continue;  // reflex or collinear
            bool empty = true;
            for (int j = 0; j < m && empty; ++j) {
                int q = idx[j];
                if (q == ip || q == ic || q == in) continue;
                if (polygon[q] == a || polygon[q] == b || polygon[q] == c) continue;
                empty = !in_triangle(polygon[q], a, b, c);
            }
            if (!empty) continue;
            tris.push_back({ip, ic, in});
            idx.erase(idx.begin() + i);
            clipped = true;
        }
        if (!clipped) {
            // Only collinear runs (or round-off) remain: drop a vertex with no area
            // if there is one, else fan the rest so that we always terminate.
            bool dropped = false;
            for (int i = 0; i < m && !dropped; ++i) {
                int ip = idx[(i + m - 1) % m], ic = idx[i], in = idx[(i + 1) % m];
                if (cross(polygon[ip], polygon[ic], polygon[in]) == 0) {
                    idx.erase(idx.begin() + i);
                    dropped = true;
                }
            }
            if (!dropped) {
                for (int i = 1; i + 1 < m; ++i) tris.push_back({idx[0], idx[i], idx[i + 1]});
                return tris;
            }
        }
    }
    if (cross(polygon[idx[0]], polygon[idx[1]], polygon[idx[2]]) != 0) tris.push_back({idx[0], idx[1], idx[2]});
    return tris;
}

bool point_in_polygon(const std::vector<Vec2d>& polygon, const Vec2d& p) {
    bool inside = false;
    size_t n = polygon.size();
    for (size_t i = 0, j = n - 1; i < n; j = i++) {
        const Vec2d& a = polygon[i];
        const Vec2d& b = polygon[j];
        if ((a[1] > p[1]) != (b[1] > p[1]) && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0])
            inside = !inside;
    }
    return inside;
}

GroundBox instance_box(const TemplateFootprint& fp, double x, double z, double yaw, double scale, double margin) {
    double c = std::cos(yaw), s = std::sin(yaw);
    // rotate_y(yaw): local (x, z) -> (x c + z s, -x s + z c)
    double lx = 0.5 * (fp.min[0] + fp.max[0]) * scale, lz = 0.5 * (fp.min[1] + fp.max[1]) * scale;
    GroundBox b;
    b.center = {x + lx * c + lz * s, z - lx * s + lz * c};
    b.u = {c, -s};
    b.v = {s, c};
    b.hu = 0.5 * (fp.max[0] - fp.min[0]) * scale + margin;
    b.hv = 0.5 * (fp.max[1] - fp.min[1]) * scale + margin;
    return b;
}

bool boxes_overlap(const GroundBox& a, const GroundBox& b) {
    // Separating axis theorem: two rectangles are disjoint iff one of their four
    // edge normals separates them.
    Vec2d d{b.center[0] - a.center[0], b.center[1] - a.center[1]};
    const Vec2d* axes[4] = {&a.u, &a.v, &b.u, &b.v};
    for (const Vec2d* ax : axes) {
        auto proj = [&](const Vec2d& w) { return std::abs(w[0] * (*ax)[0] + w[1] * (*ax)[1]); };
        double ra = a.hu * proj(a.u) + a.hv * proj(a.v);
        double rb = b.hu * proj(b.u) + b.hv * proj(b.v);
        if (proj(d) >= ra + rb) return false;
    }
    return true;
}

PlacementResult place_scene_instances(const SceneDesc& scene, const std::vector<TemplateFootprint>& footprints,
                                      const PlacementOptions& options) {
    BL_CHECK(footprints.size() == scene.templates.size());
    PlacementResult out;
    out.regions.resize(scene.regions.size());

    // Cell size: the count-weighted mean footprint diagonal, so a typical box
    // touches a few cells and a rare large one many.
    double wsum = 0, dsum = 0, reach = 0;
    Aabb world = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    size_t total = 0;
    for (const auto& r : scene.regions) {
        if (r.template_index < 0 || r.count <= 0) continue;
        const TemplateFootprint& fp = footprints[r.template_index];
        // A box reaches at most this far from its instance's origin.
        double far = std::hypot(std::max(std::abs(fp.min[0]), std::abs(fp.max[0])),
                                std::max(std::abs(fp.min[1]), std::abs(fp.max[1]))) *
                         r.scale.max +
                     2 * r.margin;
        double diag = std::hypot(fp.max[0] - fp.min[0], fp.max[1] - fp.min[1]) * r.scale.max + 2 * r.margin;
        dsum += diag * r.count;
        wsum += r.count;
        reach = std::max(reach, far);
        total += static_cast<size_t>(r.count);
        for (const Vec2d& p : r.polygon) {
            world[0] = std::min(world[0], p[0]), world[1] = std::min(world[1], p[1]);
            world[2] = std::max(world[2], p[0]), world[3] = std::max(world[3], p[1]);
        }
    }
    if (total == 0) world = {0, 0, 1, 1};
    double cell = wsum > 0 && dsum > 0 ? dsum / wsum : 1.0;
    CellGrid grid(world[0] - reach, world[1] - reach, world[2] + reach, world[3] + reach, cell);
    grid.reserve(total * 4);
    std::vector<GroundBox> boxes;
    std::vector<Aabb> bounds;
    boxes.reserve(total);
    bounds.reserve(total);
    out.instances.reserve(total);

    for (size_t ri = 0; ri < scene.regions.size(); ++ri) {
        const RegionDesc& r = scene.regions[ri];
        RegionPlacement& stat = out.regions[ri];
        stat.requested = r.count;
        if (r.count <= 0 || r.template_index < 0) continue;
        const TemplateFootprint& fp = footprints[r.template_index];
        PolygonSampler sampler(r.polygon);
        if (sampler.area() <= 0) continue;
        SplitMix64 rng(derive_seed(scene.seed, ri, 1));
        int64_t budget = static_cast<int64_t>(options.attempts_per_instance) * r.count;
        int failures_in_row = 0;
        for (int64_t attempt = 0; attempt < budget && stat.placed < r.count; ++attempt) {
            // Draw all four numbers every try so that the stream does not depend on
            // which tests fail.
            Vec2d p = sampler.sample(rng);
            double yaw = rng.uniform(r.yaw_deg.min, r.yaw_deg.max) * DEG;
            double scale = rng.uniform(r.scale.min, r.scale.max);
            GroundBox box = instance_box(fp, p[0], p[1], yaw, scale, r.margin);
            Aabb bb = aabb_of(box);
            bool clash = false;
            grid.for_cells(bb.data(), [&](size_t c) {
                return grid.visit(c, [&](int id) {
                    const Aabb& o = bounds[id];
                    if (o[0] >= bb[2] || bb[0] >= o[2] || o[1] >= bb[3] || bb[1] >= o[3]) return true;
                    clash = boxes_overlap(box, boxes[id]);
                    return !clash;
                });
            });
            if (clash) {
                if (++failures_in_row >= options.max_consecutive_failures) break;
                continue;
            }
            failures_in_row = 0;
            int id = static_cast<int>(boxes.size());
            boxes.push_back(box);
            bounds.push_back(bb);
            grid.insert(id, bb.data());
            Instance inst;
            inst.template_index = r.template_index;
            inst.position = {p[0], 0.0, p[1]};
            inst.yaw = yaw;
            inst.scale = scale;
            inst.region_index = static_cast<int>(ri);
            out.instances.push_back(inst);
            ++stat.placed;
        }
        if (stat.placed < stat.requested)
            out.warnings.push_back(str_cat(r.loc.str(), ": region[", ri, "] placed ", stat.placed, " of ",
                                           stat.requested, " instances of \"", scene.templates[r.template_index].name,
                                           "\": the region is too small for that many without overlaps"));
    }

    if (options.include_paths) {
        for (size_t pi = 0; pi < scene.paths.size(); ++pi) {
            const PathDesc& path = scene.paths[pi];
            if (path.template_index < 0 || path.points.size() < 2) continue;
            PathTrack track(path, scene.fps);
            SplitMix64 rng(derive_seed(scene.seed, pi, 2));
            for (int k = 0; k < path.count; ++k) {
                PathPose pose = track.pose(k, 0.0);
                Instance inst;
                inst.template_index = path.template_index;
                inst.position = pose.position;
                inst.yaw = pose.yaw;
                inst.scale = rng.uniform(path.scale.min, path.scale.max);
                inst.path_index = static_cast<int>(pi);
                inst.path_slot = k;
                out.instances.push_back(inst);
            }
        }
    }
    return out;
}

std::vector<Instance> place_instances(const SceneDesc& scene, const std::vector<TemplateFootprint>& footprints) {
    PlacementResult r = place_scene_instances(scene, footprints);
    for (const auto& w : r.warnings) warn(w);
    return std::move(r.instances);
}

}  // namespace synth
