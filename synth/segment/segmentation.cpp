#include "segment/segmentation.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "base/error.h"
#include "base/log.h"
#include "base/parallel.h"
#include "rootmotion/root_motion.h"
#include "segment/segment_internal.h"

namespace synth {
namespace {

/// Vertex segments from face segments: the majority of a vertex's triangles,
/// ties to the segment of its lowest triangle; a vertex without triangles is a
/// segment of its own. Segments are renumbered by first vertex.
std::vector<int32_t> vertices_from_faces(const MeshAnimation& anim, const std::vector<int32_t>& face_seg,
                                         int& num_segments) {
    const int N = anim.num_vertices;
    const int T = anim.num_triangles();
    std::vector<int32_t> begin(N + 1, 0), faces(size_t(T) * 3);
    for (const auto& tri : anim.triangles)
        for (int32_t v : tri) ++begin[v + 1];
    for (int v = 0; v < N; ++v) begin[v + 1] += begin[v];
    std::vector<int32_t> fill(begin.begin(), begin.end() - 1);
    // Faces in increasing id per vertex, so the first of a tied segment is its lowest face.
    for (int f = 0; f < T; ++f)
        for (int32_t v : anim.triangles[f])
            if (fill[v] == begin[v] || faces[fill[v] - 1] != f) faces[fill[v]++] = f;

    std::vector<int32_t> raw(N, -1);
    int face_segments = 0;
    for (int32_t s : face_seg) face_segments = std::max(face_segments, s + 1);
    std::vector<int32_t> tally(face_segments, 0);
    int next_loose = face_segments;
    for (int v = 0; v < N; ++v) {
        if (fill[v] == begin[v]) {
            raw[v] = next_loose++;
            continue;
        }
        int32_t best = -1, best_n = 0;
        for (int32_t i = begin[v]; i < fill[v]; ++i) ++tally[face_seg[faces[i]]];
        // Scan in face order: a strictly larger count wins, so ties keep the lowest face's segment.
        for (int32_t i = begin[v]; i < fill[v]; ++i) {
            int32_t s = face_seg[faces[i]];
            if (tally[s] > best_n) best_n = tally[s], best = s;
        }
        for (int32_t i = begin[v]; i < fill[v]; ++i) tally[face_seg[faces[i]]] = 0;
        raw[v] = best;
    }
    std::vector<int32_t> remap(next_loose, -1), out(N);
    num_segments = 0;
    for (int v = 0; v < N; ++v) {
        if (remap[raw[v]] < 0) remap[raw[v]] = num_segments++;
        out[v] = remap[raw[v]];
    }
    return out;
}

}  // namespace

Segmentation segment_animation(const MeshAnimation& anim, const SegmentOptions& options) {
    auto t0 = std::chrono::steady_clock::now();
    anim.validate();
    if (!(options.alpha > 0) || !(options.alpha <= 1))
        fail(Exit::usage, FileLoc{}, "segmentation alpha must lie in (0, 1], got ", options.alpha);
    if (options.groups < 0) fail(Exit::usage, FileLoc{}, "group count must be >= 0, got ", options.groups);

    Segmentation out;
    auto lap = [t = t0](const char* what) mutable {
        auto now = std::chrono::steady_clock::now();
        if (log_level() >= LogLevel::debug)
            log_debug(str_cat("segment: ", what, " ", std::chrono::duration<double>(now - t).count(), " s"));
        t = now;
    };
    seg::Topology topo = seg::build_topology(anim);
    std::vector<int> frames = seg::select_frames(anim.num_frames, options.max_frames);
    out.frames_used = static_cast<int>(frames.size());
    out.edges = topo.edges;
    lap("validate + topology");
    out.edge_partition = seg::partition_function(anim, topo, options, frames, out.num_samples);
    lap("partition function");

    std::vector<int32_t> face_seg = seg::segment_faces(anim, topo, out.edge_partition, options);
    out.segment_of_vertex = vertices_from_faces(anim, face_seg, out.num_segments);
    lap("over-segments");

    // Motion features read positions in place for a travelling body.
    std::vector<float> in_place;
    seg::MotionFrames x{anim.positions.data(), anim.num_vertices, anim.num_frames};
    if (options.graph.remove_root_motion && options.graph.in_place) {
        x.data = options.graph.in_place->data();
    } else if (options.graph.remove_root_motion) {
        in_place = in_place_positions(anim);
        x.data = in_place.data();
    }
    out.segment_of_vertex = seg::split_by_motion(topo, x, out.segment_of_vertex, out.num_segments, options);
    lap("motion split");
    seg::group_by_motion(anim, x, options, out);
    lap("grouping");

    out.group_of_vertex.resize(anim.num_vertices);
    for (int v = 0; v < anim.num_vertices; ++v) out.group_of_vertex[v] = out.group_of_segment[out.segment_of_vertex[v]];
    for (const auto& e : out.edges)
        if (out.group_of_vertex[e[0]] != out.group_of_vertex[e[1]]) out.boundary_edges.push_back(e);

    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

}  // namespace synth
