// Motion-aware segmentation of a deforming mesh (paper §4.1): randomized-cuts
// over-segmentation over all frames, then k-means grouping of the segments by
// their motion vectors P_j.
//
// Pass 1, randomized cuts (Golovinskiy & Funkhouser 2008), on the dual graph
// (triangles as nodes, shared edges as links):
//   - per frame, capacity of an edge = length × w(θ), w(θ) = min((θ/π)^a, 1),
//     θ the exterior dihedral angle (π flat, < π concave, > π convex);
//   - per frame, `samples_per_frame` randomized hierarchical clusterings: every
//     triangle starts alone, neighbours merge by the area-normalised cut cost
//     cut(A,B)·(1/area A + 1/area B), largest first, each candidate's cost
//     scaled by a random factor in [0.6, 1.4]. The bottom levels run as bulk
//     passes of randomized heavy-link matching (as multilevel partitioners do)
//     until about C + max(8K, T/16) clusters remain, the rest greedily through a
//     heap. Each run is read at `levels_per_sample` random segment counts k
//     (C+1 .. C+K, C = connected components of the triangle graph,
//     K = min(max_sample_segments, triangles/8)); per-run seeds come from
//     (seed, frame, run), so results do not depend on the thread count;
//   - the partition function of an edge = the fraction of all sampled
//     segmentations (all frames) whose boundary contains it;
//   - over-segments: agglomerate triangles by the length-weighted mean partition
//     value of the shared boundary (lowest first) until every remaining boundary
//     has mean >= cut_threshold and at most max_segments remain; separate
//     connected components are never merged.
// A vertex joins the segment of most of its triangles (ties: the segment of the
// lowest triangle id); a vertex without triangles is a segment of its own.
//
// Pass 2, grouping by motion: P_j(i) = |p_j^i - mean_i p_j^i| (p_j^i = centroid
// of segment j's vertices in frame i; the mean over all F frames, P_j at up to
// max_motion_frames evenly spread frames). The difference of two
// segments, or of two clusters, is the Euclidean distance between their
// (centroid) motion vectors; D = the largest difference between two segments.
// k-means (k-means++ seeded, restarts, best inertia) for k from
// min(S, max_group_scan) down to 1; the first k whose clusters pairwise differ
// by more than αD wins. Above 128 segments, they are first pooled into 128
// weighted points (farthest-point leaders, each segment joining its nearest),
// and above 512 segments D is taken over the leaders (themselves segments). D <= 1e-5 · bbox diagonal ·
// sqrt(frames of P) (a static or rigidly translating mesh) gives one group.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "io/mesh_anim.h"

namespace synth {

struct SegmentOptions {
    /// Concave weight exponent a in w(θ) = min((θ/π)^a, 1).
    float concave_exponent = 10.0f;
    /// Randomized hierarchical clusterings per frame (0 = automatic: enough that
    /// all frames together hold at least 64 runs).
    int samples_per_frame = 0;
    /// Frames used for the partition function; evenly subsampled above this budget.
    int max_frames = 64;
    /// Grouping threshold α of αD (0.7..0.9).
    float alpha = 0.8f;
    /// Manual override of the group count S (0 = automatic); clamped to the
    /// number of over-segments.
    int groups = 0;
    uint64_t seed = 1;

    /// Segment counts read from each hierarchical run (one segmentation each).
    int levels_per_sample = 8;
    /// Largest number of segments (beyond the component count) a sample cuts into.
    int max_sample_segments = 20;
    /// Over-segments keep a boundary whose mean partition value reaches this.
    float cut_threshold = 0.5f;
    /// Upper bound on over-segments (connected components always stay apart).
    int max_segments = 64;
    /// The automatic k scan starts at min(segments, this).
    int max_group_scan = 64;
    /// Frames of the motion vectors P_j: all, or this many evenly spread (the αD
    /// test compares distances with each other, so it barely depends on the count).
    int max_motion_frames = 128;
};

struct Segmentation {
    /// Over-segments before grouping: segment per vertex (N), and their count.
    std::vector<int32_t> segment_of_vertex;
    int num_segments = 0;
    /// Groups after k-means (S): group per vertex (N), in 0..S-1, every group non-empty.
    std::vector<int32_t> group_of_vertex;
    int num_groups = 0;
    /// Group of each over-segment (num_segments entries).
    std::vector<int32_t> group_of_segment;
    /// Per undirected mesh edge (a < b): the combined partition function in [0, 1].
    std::vector<std::array<int32_t, 2>> edges;
    std::vector<float> edge_partition;
    /// Mesh edges whose two vertices lie in different groups (a < b).
    std::vector<std::array<int32_t, 2>> boundary_edges;
    /// Frames used for the partition function and sampled segmentations in all.
    int frames_used = 0;
    int num_samples = 0;
    /// D (largest motion difference between two segments).
    double max_motion_difference = 0.0;
    double seconds = 0.0;
};

/// Segment `anim` into motion groups. Deterministic for options.seed, whatever
/// the thread count.
/// @param[in] anim     a valid MeshAnimation (N vertices, T triangles, F frames)
/// @param[in] options  see SegmentOptions
Segmentation segment_animation(const MeshAnimation& anim, const SegmentOptions& options = {});

}  // namespace synth
