// Pipeline role: inside stage 1 (analysis): cuts a template's vertices into the groups
// that get one motion graph (layer) each.
// Motion-aware segmentation of a deforming mesh (paper §4.1): randomized-cuts
// over-segmentation over all frames (split further by motion where geometry
// has no boundaries), then grouping of the segments by their motion.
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
// Over-segments that geometry leaves large (a banner, a featureless flag: no
// crease, so no cut) are split by motion: region growing on the mesh graph
// from seeds spread in trajectory space, each vertex joining the seed nearest
// along mesh edges weighted by the difference of their displacement
// trajectories (motion_split.cpp). Boundaries then follow where the motion
// changes, and the grouping below merges the pieces that move alike.
//
// Pass 2, grouping by motion (grouping.cpp). Feature of a segment: the centred
// trajectory of its centroid, u_j(t) = p_j^t - mean_t p_j^t at up to
// max_motion_frames frames (root motion taken out for travelling bodies),
// normalised to unit length: the distance of two segments is |û_i - û_j| =
// sqrt(2 (1 - correlation)), so stalks that sway out of step are far apart
// while the base and the tip of one stalk, in step at different amplitudes,
// are close. Segments that barely move (< 1 % of the liveliest RMS) form a
// static group of their own. The moving ones are clustered by weighted
// average linkage (pooled into at most 128 points by farthest-point leaders
// first); cutting the dendrogram gives a grouping for every S, and a group
// under the floor (min_group_fraction of the vertices, at least
// min_group_vertices) joins its nearest neighbour, so every S reachable has
// groups of at least the floor. S itself:
//   - rule transitions (default, the paper's future work "determine these
//     parameters automatically"): the largest S whose new groups buy layer
//     transitions: each group of S that is not in S-1 gets a motion graph at a
//     fixed cost bound (GraphOptions::threshold, no adaptive doubling; on at
//     most 512 vertices of the group); the S pays when those graphs hold at
//     least max(3, 25 %) transitions more than the group they came from had
//     within a frame, and its split separates motions at least
//     min_split_distance apart;
//   - rule alpha (the paper's): from the top S down, the first whose group
//     centroids all differ by more than αD (D: the largest difference between
//     two segments).
// Both S are reported, with the per-S evidence.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "graph/motion_graph.h"
#include "io/mesh_anim.h"

namespace synth {

/// How the group count S is chosen when it is not given.
enum class GroupRule { transitions, alpha };

struct SegmentOptions {
    /// Concave weight exponent a in w(θ) = min((θ/π)^a, 1).
    float concave_exponent = 10.0f;
    /// Randomized hierarchical clusterings per frame (0 = automatic: enough that
    /// all frames together hold at least 64 runs).
    int samples_per_frame = 0;
    /// Frames used for the partition function; evenly subsampled above this budget.
    int max_frames = 64;
    /// Threshold α of rule alpha (the paper's αD; it uses 0.7..0.9 on its own
    /// features). On ours (softly normalised trajectories) 0.6 gives S = K on
    /// every composite ground truth, 2 groups on the sample flag and 2-3 on the
    /// real animals.
    float alpha = 0.6f;
    /// Group count S (0 = automatic). A count that cannot be met with every
    /// group at or above the floor fails with Exit::data and says how many can.
    int groups = 0;
    GroupRule rule = GroupRule::transitions;
    /// Floor on group sizes: max(min_group_fraction × N, min_group_vertices),
    /// capped at N.
    float min_group_fraction = 0.03f;
    int min_group_vertices = 8;
    /// Largest S the automatic choice considers.
    int max_groups = 8;
    /// A split must separate motions at least this far apart (|û_i - û_j|,
    /// 0..2; 0.35 is a correlation of 0.94) to count under rule transitions:
    /// parts of one body in step (a stalk's leaves and culm) stay together
    /// even where a split would buy a few transitions.
    float min_split_distance = 0.35f;
    /// Graph rules used to price a grouping (rule transitions): window,
    /// weights, threshold, loop (resolved), root motion. min_coverage is ignored.
    GraphOptions graph;
    uint64_t seed = 1;

    /// Segment counts read from each hierarchical run (one segmentation each).
    int levels_per_sample = 8;
    /// Largest number of segments (beyond the component count) a sample cuts into.
    int max_sample_segments = 20;
    /// Over-segments keep a boundary whose mean partition value reaches this.
    float cut_threshold = 0.5f;
    /// Upper bound on over-segments (connected components always stay apart).
    int max_segments = 64;
    /// Over-segments of at least twice this fraction of the vertices are split
    /// by motion into pieces of about this fraction.
    float motion_split_fraction = 1.0f / 40;
    /// Frames of the motion features: all, or this many evenly spread.
    int max_motion_frames = 128;
};

/// What one candidate S gave (Segmentation::evidence).
struct GroupEvidence {
    int groups = 0;
    std::vector<int> sizes;      ///< vertices per group
    int transitions = 0;         ///< layer transitions at the cost bound, all groups
    int new_transitions = 0;     ///< in the groups new at this S, not in their parent
    int parent_transitions = 0;  ///< the parent group's, that the new ones are measured against
    float split_distance = 0;    ///< motion distance between the two sides of the new split
    float closest = 0;           ///< closest pair of group centroids ÷ D (rule alpha)
    bool pays = false;           ///< rule transitions accepts this S
};

struct Segmentation {
    /// Over-segments before grouping: segment per vertex (N), and their count.
    std::vector<int32_t> segment_of_vertex;
    int num_segments = 0;
    /// Groups (S): group per vertex (N), in 0..S-1, every group non-empty.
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
    /// S by each rule (0 where not evaluated: a given S, or a clip with one
    /// segment), the rule used, the floor, and the evidence per S (1..).
    int transitions_groups = 0, alpha_groups = 0;
    GroupRule rule = GroupRule::transitions;
    bool groups_given = false;
    int min_group_size = 0;
    bool has_static_group = false;
    std::vector<GroupEvidence> evidence;
    double seconds = 0.0;
};

/// Segment `anim` into motion groups. Deterministic for options.seed, whatever
/// the thread count.
/// @param[in] anim     a valid MeshAnimation (N vertices, T triangles, F frames)
/// @param[in] options  see SegmentOptions
Segmentation segment_animation(const MeshAnimation& anim, const SegmentOptions& options = {});

/// Adjusted Rand index of two labelings of the same items (1 = identical up
/// to renaming, about 0 for chance). Labels are any non-negative ints.
double adjusted_rand_index(const std::vector<int32_t>& a, const std::vector<int32_t>& b);

const char* to_string(GroupRule r);

}  // namespace synth
