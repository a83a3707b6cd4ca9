#include "lod/lod.h"

// QuadricT.hh uses vector_traits without including it: the mesh and traits
// headers come first, in their own block (clang-format sorts within a block).
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/Utils/vector_traits.hh>

#include <OpenMesh/Core/Geometry/QuadricT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModBaseT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "base/parallel.h"

namespace synth {
namespace {

using Tri = std::array<int32_t, 3>;

struct LodTraits : OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
    VertexAttributes(OpenMesh::Attributes::Status);
    EdgeAttributes(OpenMesh::Attributes::Status);
    FaceAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::Normal);
    HalfedgeAttributes(OpenMesh::Attributes::PrevHalfedge);
};
using LodMesh = OpenMesh::TriMesh_ArrayKernelT<LodTraits>;
using Quadric = OpenMesh::Geometry::Quadricd;

/// Per vertex, one quadric per pose; a collapse v0 -> v1 costs the sum over
/// poses of (Q0 + Q1) at v1's position in that pose (v1 stays where it is).
struct PoseQuadrics {
    int poses = 0;
    std::vector<int> frame;     ///< source frame of each pose
    std::vector<Quadric> q;     ///< vertex-major: q[v * poses + k]
    std::vector<int32_t> into;  ///< the vertex each removed vertex collapsed into (-1: alive)
    const float* frames = nullptr;
    size_t stride = 0;  ///< floats per frame
};

template <class MeshT>
class ModPoseQuadricT : public OpenMesh::Decimater::ModBaseT<MeshT> {
public:
    DECIMATING_MODULE(ModPoseQuadricT, MeshT, PoseQuadric);
    explicit ModPoseQuadricT(MeshT& mesh) : Base(mesh, false) {}
    PoseQuadrics* data = nullptr;
    double max_error = INFINITY;  ///< summed over poses: collapses costing more are illegal

    float collapse_priority(const CollapseInfo& ci) override {
        const size_t v0 = size_t(ci.v0.idx()), v1 = size_t(ci.v1.idx());
        double err = 0;
        for (int k = 0; k < data->poses; ++k) {
            Quadric q = data->q[v0 * size_t(data->poses) + size_t(k)];
            q += data->q[v1 * size_t(data->poses) + size_t(k)];
            const float* p = data->frames + size_t(data->frame[size_t(k)]) * data->stride + v1 * 3;
            err += std::max(0.0, q(OpenMesh::Vec3d(p[0], p[1], p[2])));
        }
        if (err > max_error) return float(Base::ILLEGAL_COLLAPSE);
        return float(err);
    }
    void postprocess_collapse(const CollapseInfo& ci) override {
        const size_t v0 = size_t(ci.v0.idx()), v1 = size_t(ci.v1.idx());
        for (int k = 0; k < data->poses; ++k)
            data->q[v1 * size_t(data->poses) + size_t(k)] += data->q[v0 * size_t(data->poses) + size_t(k)];
        data->into[v0] = int32_t(v1);
    }
};

void load(const float* p, double out[3]) { out[0] = p[0], out[1] = p[1], out[2] = p[2]; }
void sub(const double a[3], const double b[3], double o[3]) {
    o[0] = a[0] - b[0], o[1] = a[1] - b[1], o[2] = a[2] - b[2];
}
double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
void cross3(const double a[3], const double b[3], double o[3]) {
    o[0] = a[1] * b[2] - a[2] * b[1], o[1] = a[2] * b[0] - a[0] * b[2], o[2] = a[0] * b[1] - a[1] * b[0];
}

double point_segment_distance(const double p[3], const double a[3], const double b[3]) {
    double ab[3], ap[3];
    sub(b, a, ab), sub(p, a, ap);
    const double l2 = dot3(ab, ab);
    const double t = l2 > 0 ? std::clamp(dot3(ap, ab) / l2, 0.0, 1.0) : 0.0;
    const double d[3] = {ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]};
    return std::sqrt(dot3(d, d));
}

// The plane quadrics of a triangle at one pose, added to its three vertices,
// plus, for each boundary edge, a plane through the edge perpendicular to the
// face, so an open sheet (a leaf, a flag) keeps its outline.
void add_face_quadrics(const double p[3][3], const bool boundary[3], Quadric* q0, Quadric* q1, Quadric* q2) {
    double e1[3], e2[3], n[3];
    sub(p[1], p[0], e1), sub(p[2], p[0], e2);
    cross3(e1, e2, n);
    const double len = std::sqrt(dot3(n, n));
    if (!(len > 0)) return;
    for (double& x : n) x /= len;
    Quadric* qs[3] = {q0, q1, q2};
    const Quadric face(n[0], n[1], n[2], -dot3(n, p[0]));
    for (Quadric* q : qs) *q += face;
    for (int k = 0; k < 3; ++k) {
        if (!boundary[k]) continue;
        const double* a = p[k];
        const double* b = p[(k + 1) % 3];
        double e[3], m[3];
        sub(b, a, e);
        cross3(e, n, m);
        const double ml = std::sqrt(dot3(m, m));
        if (!(ml > 0)) continue;
        for (double& x : m) x /= ml;
        const Quadric side(m[0], m[1], m[2], -dot3(m, a));
        *qs[k] += side;
        *qs[(k + 1) % 3] += side;
    }
}

}  // namespace

double point_triangle_distance(const double p[3], const double a[3], const double b[3], const double c[3]) {
    double ab[3], ac[3], n[3];
    sub(b, a, ab), sub(c, a, ac);
    cross3(ab, ac, n);
    const double n2 = dot3(n, n);
    const double edges =
        std::min({point_segment_distance(p, a, b), point_segment_distance(p, b, c), point_segment_distance(p, c, a)});
    if (!(n2 > 0)) return edges;
    // Inside the prism over the triangle: the distance to its plane.
    double ap[3], bp[3], cp[3], bc[3], ca[3], t[3];
    sub(p, a, ap), sub(p, b, bp), sub(p, c, cp), sub(c, b, bc), sub(a, c, ca);
    cross3(ab, ap, t);
    const double s0 = dot3(t, n);
    cross3(bc, bp, t);
    const double s1 = dot3(t, n);
    cross3(ca, cp, t);
    const double s2 = dot3(t, n);
    if (s0 >= 0 && s1 >= 0 && s2 >= 0) return std::abs(dot3(ap, n)) / std::sqrt(n2);
    return edges;
}

namespace {

// Pose quadrics of every face at each of pq's poses (boundary edges get side planes).
void add_pose_quadrics(LodMesh& mesh, PoseQuadrics& pq) {
    const float* frames = pq.frames;
    const size_t stride = pq.stride;
    for (const auto& f : mesh.faces()) {
        int32_t v[3];
        bool boundary[3];
        int k = 0;
        for (const auto& h : mesh.fh_range(f)) {
            v[k] = mesh.from_vertex_handle(h).idx();
            boundary[k] = mesh.is_boundary(mesh.opposite_halfedge_handle(h));
            ++k;
        }
        for (int pose = 0; pose < pq.poses; ++pose) {
            double p[3][3];
            for (int j = 0; j < 3; ++j) load(frames + size_t(pq.frame[size_t(pose)]) * stride + size_t(v[j]) * 3, p[j]);
            const size_t P = size_t(pq.poses);
            add_face_quadrics(p, boundary, &pq.q[size_t(v[0]) * P + size_t(pose)],
                              &pq.q[size_t(v[1]) * P + size_t(pose)], &pq.q[size_t(v[2]) * P + size_t(pose)]);
        }
    }
}

// The decimated mesh's faces (plus the kept ones) as a level, sorted; in_level: its vertices.
void level_triangles(LodMesh& mesh, const std::vector<Tri>& kept, int N, LodLevel& out,
                     std::vector<uint8_t>& in_level) {
    for (const auto& f : mesh.faces()) {
        Tri t;
        int k = 0;
        for (const auto& v : mesh.fv_range(f)) t[size_t(k++)] = v.idx();
        out.triangles.push_back(t);
    }
    out.triangles.insert(out.triangles.end(), kept.begin(), kept.end());
    // Faces of OpenMesh's order are deterministic; sort for a canonical bank.
    std::sort(out.triangles.begin(), out.triangles.end());
    in_level.assign(size_t(N), 0);
    for (const Tri& t : out.triangles)
        for (int32_t v : t) in_level[size_t(v)] = 1;
    for (uint8_t b : in_level) out.vertices += b;
}

// The level's geometric error: over every removed vertex and frame, the
// distance to the faces around its representative (see build_lods).
double level_error(const LodLevel& out, const std::vector<uint8_t>& used, const std::vector<uint8_t>& in_level,
                   const PoseQuadrics& pq, int N, const float* frames, int num_frames) {
    const size_t stride = size_t(N) * 3;
    // Faces around each surviving vertex (CSR).
    std::vector<int32_t> start(size_t(N) + 1, 0), around;
    for (const Tri& t : out.triangles)
        for (int32_t v : t) start[size_t(v) + 1]++;
    for (int v = 0; v < N; ++v) start[size_t(v) + 1] += start[size_t(v)];
    around.resize(size_t(start[size_t(N)]));
    {
        std::vector<int32_t> fill(start.begin(), start.end() - 1);
        for (size_t i = 0; i < out.triangles.size(); ++i)
            for (int32_t v : out.triangles[i]) around[size_t(fill[size_t(v)]++)] = int32_t(i);
    }
    // Each removed vertex's representative: the surviving vertex its collapses led to.
    std::vector<int32_t> rep(static_cast<size_t>(N));
    for (int v = 0; v < N; ++v) {
        int32_t r = v;
        while (pq.into[size_t(r)] >= 0) r = pq.into[size_t(r)];
        rep[size_t(v)] = r;
    }
    // Error: per template vertex and frame, the distance to the faces
    // around its representative. The distance to the representative
    // itself bounds it, so a frame is skipped when that is already within
    // the running maximum (the maximum is exact whatever the chunking).
    const int chunks = 64;
    std::vector<double> chunk_max(size_t(chunks), 0.0);
    synth::parallel_for(0, chunks, 1, [&](int64_t b, int64_t e) {
        for (int64_t c = b; c < e; ++c) {
            double m = 0;
            for (int64_t v = c * N / chunks; v < (c + 1) * N / chunks; ++v) {
                const int32_t r = rep[size_t(v)];
                if (!used[size_t(v)] || in_level[size_t(v)]) continue;
                for (int f = 0; f < num_frames; ++f) {
                    const float* X = frames + size_t(f) * stride;
                    double p[3], q[3], d[3];
                    load(X + size_t(v) * 3, p), load(X + size_t(r) * 3, q);
                    sub(p, q, d);
                    const double bound = std::sqrt(dot3(d, d));
                    if (bound <= m) continue;
                    double best = bound;
                    auto to_face = [&](const Tri& t) {
                        double a[3], bb[3], cc[3];
                        load(X + size_t(t[0]) * 3, a), load(X + size_t(t[1]) * 3, bb), load(X + size_t(t[2]) * 3, cc);
                        return point_triangle_distance(p, a, bb, cc);
                    };
                    // Faces around the representative, then (only when those are
                    // farther than the running maximum) around its neighbours too.
                    for (int32_t j = start[size_t(r)]; j < start[size_t(r) + 1]; ++j)
                        best = std::min(best, to_face(out.triangles[size_t(around[size_t(j)])]));
                    if (best <= m) continue;
                    for (int32_t j = start[size_t(r)]; j < start[size_t(r) + 1] && best > m; ++j) {
                        const Tri& rt = out.triangles[size_t(around[size_t(j)])];
                        for (int32_t n : rt)
                            for (int32_t i = start[size_t(n)]; i < start[size_t(n) + 1]; ++i)
                                best = std::min(best, to_face(out.triangles[size_t(around[size_t(i)])]));
                    }
                    m = std::max(m, best);
                }
            }
            chunk_max[size_t(c)] = m;
        }
    });
    return *std::max_element(chunk_max.begin(), chunk_max.end());
}

}  // namespace

std::vector<LodLevel> build_lods(int num_vertices, const std::vector<Tri>& triangles, const float* frames,
                                 int num_frames, const LodOptions& opt) {
    std::vector<LodLevel> levels;
    const int N = num_vertices;
    if (N <= opt.min_vertices || triangles.empty() || num_frames < 1 || opt.max_levels < 1) return levels;
    const size_t stride = size_t(N) * 3;

    LodMesh mesh;
    mesh.request_vertex_status();
    mesh.request_edge_status();
    mesh.request_face_status();
    mesh.request_face_normals();
    std::vector<LodMesh::VertexHandle> vh(static_cast<size_t>(N));
    for (int v = 0; v < N; ++v)
        vh[size_t(v)] = mesh.add_vertex(
            LodMesh::Point(frames[size_t(v) * 3], frames[size_t(v) * 3 + 1], frames[size_t(v) * 3 + 2]));
    // Faces OpenMesh refuses (non-manifold, repeated) stay in every level as
    // they are, their vertices locked so nothing collapses them away.
    std::vector<Tri> kept;
    std::vector<uint8_t> used(size_t(N), 0);
    for (const Tri& t : triangles) {
        for (int32_t v : t) used[size_t(v)] = 1;
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // no area: dropped
        const auto f = mesh.add_face(vh[size_t(t[0])], vh[size_t(t[1])], vh[size_t(t[2])]);
        if (!f.is_valid()) kept.push_back(t);
    }
    for (const Tri& t : kept)
        for (int32_t v : t) mesh.status(vh[size_t(v)]).set_locked(true);
    mesh.update_face_normals();

    // Pose quadrics over evenly spaced source frames.
    PoseQuadrics pq;
    pq.poses = std::clamp(opt.pose_frames, 1, num_frames);
    for (int k = 0; k < pq.poses; ++k)
        pq.frame.push_back(pq.poses == 1 ? 0 : int(int64_t(k) * (num_frames - 1) / (pq.poses - 1)));
    pq.q.assign(size_t(N) * size_t(pq.poses), Quadric());
    pq.into.assign(size_t(N), -1);
    pq.frames = frames;
    pq.stride = stride;
    add_pose_quadrics(mesh, pq);

    OpenMesh::Decimater::DecimaterT<LodMesh> decimater(mesh);
    typename ModPoseQuadricT<LodMesh>::Handle quadric;
    OpenMesh::Decimater::ModNormalFlippingT<LodMesh>::Handle flipping;
    decimater.add(quadric);
    decimater.add(flipping);
    decimater.module(quadric).data = &pq;
    // At the rest pose: no face may turn more than this in one collapse.
    decimater.module(flipping).set_max_normal_deviation(60.0);
    if (!decimater.initialize()) return levels;

    int64_t alive = 0;
    for (int v = 0; v < N; ++v) alive += used[size_t(v)];
    // The size the tolerances are relative to: the diagonal of the rest pose's box.
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int v = 0; v < N; ++v)
        for (int k = 0; k < 3; ++k)
            lo[k] = std::min(lo[k], double(frames[size_t(v) * 3 + size_t(k)])),
            hi[k] = std::max(hi[k], double(frames[size_t(v) * 3 + size_t(k)]));
    const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                      (hi[2] - lo[2]) * (hi[2] - lo[2]));
    if (!(diagonal > 0) || !std::isfinite(diagonal)) return levels;
    float previous_error = 0;
    int64_t previous_triangles = int64_t(triangles.size());
    for (double tolerance : opt.relative_tolerances) {
        if (int(levels.size()) >= opt.max_levels || alive <= opt.min_vertices) break;
        // A collapse may move the surface about `tolerance` from its planes at each pose.
        const double t = tolerance * diagonal;
        decimater.module(quadric).max_error = t * t * double(pq.poses);
        const size_t done = decimater.decimate(size_t(alive - opt.min_vertices));
        if (done == 0) continue;
        alive -= int64_t(done);
        mesh.update_face_normals();
        LodLevel out;
        std::vector<uint8_t> in_level;
        level_triangles(mesh, kept, N, out, in_level);
        const double err = level_error(out, used, in_level, pq, N, frames, num_frames);
        // Rounded up to a float so the stored bound never understates; a
        // coarser level claims no less than a finer one (both stay bounds).
        float e = float(err);
        if (double(e) < err) e = std::nextafter(e, INFINITY);
        out.error = std::max(e, previous_error);
        // A level that saves little is not worth a bottom-level scene of its own.
        if (double(out.triangles.size()) > 0.8 * double(previous_triangles)) continue;
        previous_error = out.error;
        previous_triangles = int64_t(out.triangles.size());
        levels.push_back(std::move(out));
    }
    return levels;
}

float brute_force_lod_error(int num_vertices, const std::vector<Tri>& triangles, const float* frames, int num_frames,
                            const std::vector<Tri>& level) {
    std::vector<uint8_t> used(size_t(num_vertices), 0);
    for (const Tri& t : triangles)
        for (int32_t v : t) used[size_t(v)] = 1;
    const size_t stride = size_t(num_vertices) * 3;
    double worst = 0;
    for (int f = 0; f < num_frames; ++f) {
        const float* X = frames + size_t(f) * stride;
        for (int v = 0; v < num_vertices; ++v) {
            if (!used[size_t(v)]) continue;
            double p[3];
            load(X + size_t(v) * 3, p);
            double best = INFINITY;
            for (const Tri& t : level) {
                double a[3], b[3], c[3];
                load(X + size_t(t[0]) * 3, a), load(X + size_t(t[1]) * 3, b), load(X + size_t(t[2]) * 3, c);
                best = std::min(best, point_triangle_distance(p, a, b, c));
            }
            worst = std::max(worst, best);
        }
    }
    return float(worst);
}

std::vector<float> lod_corner_uvs(int num_vertices, const std::vector<Tri>& triangles,
                                  const std::vector<float>& corner_uvs, const std::vector<Tri>& level) {
    std::vector<float> uv(size_t(num_vertices) * 2, 0.0f);
    std::vector<uint8_t> seen(size_t(num_vertices), 0);
    for (size_t i = 0; i < triangles.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            const size_t v = size_t(triangles[i][size_t(k)]);
            const float* c = &corner_uvs[i * 6 + size_t(k) * 2];
            if (!seen[v]) {
                seen[v] = 1;
                uv[v * 2] = c[0], uv[v * 2 + 1] = c[1];
            } else if (uv[v * 2] != c[0] || uv[v * 2 + 1] != c[1]) {
                return {};
            }
        }
    std::vector<float> out;
    out.reserve(level.size() * 6);
    for (const Tri& t : level)
        for (int32_t v : t) out.push_back(uv[size_t(v) * 2]), out.push_back(uv[size_t(v) * 2 + 1]);
    return out;
}

}  // namespace synth
