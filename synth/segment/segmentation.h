// Motion-aware segmentation of a deforming mesh (paper §4.1): randomized-cuts
// over-segmentation over all frames, then k-means grouping of the segments by
// their motion vectors P_j.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "io/mesh_anim.h"

namespace synth {

struct SegmentOptions {
    /// Concave weight exponent a in w(θ) = min((θ/π)^a, 1).
    float concave_exponent = 10.0f;
    /// Random segmentations sampled per frame (0 = automatic).
    int samples_per_frame = 0;
    /// Frames used for the partition function; evenly subsampled above this budget.
    int max_frames = 64;
    /// Grouping threshold α of αD (0.7..0.9).
    float alpha = 0.8f;
    /// Manual override of the group count S (0 = automatic).
    int groups = 0;
    uint64_t seed = 1;
};

struct Segmentation {
    /// Over-segments before grouping: segment per vertex (N), and their count.
    std::vector<int32_t> segment_of_vertex;
    int num_segments = 0;
    /// Groups after k-means (S): group per vertex (N), in 0..S-1, every group non-empty.
    std::vector<int32_t> group_of_vertex;
    int num_groups = 0;
    /// Per undirected mesh edge (a < b): the combined partition function in [0, 1].
    std::vector<std::array<int32_t, 2>> edges;
    std::vector<float> edge_partition;
    /// Mesh edges whose two vertices lie in different groups (a < b).
    std::vector<std::array<int32_t, 2>> boundary_edges;
    double seconds = 0.0;
};

/// Segment `anim` into motion groups. Deterministic for options.seed, whatever
/// the thread count.
Segmentation segment_animation(const MeshAnimation& anim, const SegmentOptions& options = {});

}  // namespace synth
