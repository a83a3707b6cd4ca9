// Pipeline role: inside stage 1 (analysis): the graphs of frames and transitions that
// synthesis walks, per vertex group and for the whole mesh.
// Motion graphs of a deforming mesh (paper §4.3): one per vertex group (the
// "layers") plus the whole-mesh graph of the traditional baseline, built with
// the same rules.
//
// Frames are nodes. Frame distance over a vertex set G, with positions x and
// velocities x̂ (central differences, units per frame):
//   d(p, q) = α·Σ_{v∈G} |x_p(v) − x_q(v)|² + β·Σ_{v∈G} |x̂_p(v) − x̂_q(v)|²
// Transition cost (windowed, dynamics-preserving):
//   D(p, q) = Σ_{k=−n..n} d(p+k, q+k)
// where frame indices wrap for a looping clip and clamp to [0, F−1] otherwise.
// d comes from one position Gram matrix G = XᵀX per group (an Eigen rank
// update, X the 3|G| by F matrix of centred positions): |x_p − x_q|² =
// g_pp + g_qq − 2 g_pq, and since velocities are fixed combinations of
// positions (x̂_f = (x_b − x_a)/span), their Gram matrix is a combination of
// four entries of G. Never a per-pair loop over vertices; the whole-mesh G is
// the sum of the groups'.
//
// A transition (p, q) says frame p looks like frame q: playback that reaches p
// may continue with q's successor instead of p's (blended over blend_frames).
// The graph's out-edges are "frames that may be shown right after p": p's own
// successor and succ(q) for every transition (p, q).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/mesh_anim.h"

namespace synth {

enum class LoopMode { detect, loop, clamp };

/// Longest source clip a motion graph is built for: the graph holds frames x
/// frames cost matrices (doubles), so memory and time grow as frames²
/// (10,000 frames: 0.8 GB per matrix). Longer clips are refused (exit 65).
inline constexpr int MAX_GRAPH_FRAMES = 10000;
/// Throws Exit::data (naming the source) when it has more than MAX_GRAPH_FRAMES frames.
void check_graph_frames(const MeshAnimation& anim);

/// Bytes build_layers holds at once for F frames of N vertices in S groups: two
/// F² double Gram matrices, the chunk partials and the distance matrix (F²
/// floats each) and S + 1 cost matrices (F² floats each). 10,000 frames, 20
/// vertices, S = 2: 3.6 GB (measured peak RSS of `analyze`: 3.64 GB).
uint64_t graph_memory_bytes(int frames, int vertices, int groups);
/// Throws Exit::data (naming the source, the need and the cap) when
/// graph_memory_bytes exceeds `cap_bytes` (0: this machine's physical memory).
void check_graph_memory(const MeshAnimation& anim, int groups, uint64_t cap_bytes = 0);

struct GraphOptions {
    /// Window half-width n of D; transitions with |p − q| ≤ n are dropped
    /// (|p − q| measured around the loop for a looping clip).
    int window = 2;
    /// Weights α (positions) and β (velocities) of the frame distance.
    float position_weight = 1.0f;
    float velocity_weight = 1.0f;
    /// A local minimum of D (8-neighbourhood, among entries with |p − q| > n)
    /// becomes a transition when D(p, q) ≤ threshold × frame_step_cost, the
    /// group's mean cost of a natural step D(p, succ(p)). Costs are squared, so
    /// the default 4 is a jump no worse than two natural frame steps (RMS).
    float threshold = 4.0f;
    /// Short, lively clips (a turbulent flag) may find almost no pair of frames
    /// that close: while the pruned graph keeps fewer than min_coverage × F
    /// frames, the threshold doubles, up to max_threshold (MotionGraph::threshold_used
    /// says where it stopped). 0 = keep `threshold` as given.
    float min_coverage = 0.5f;
    float max_threshold = 16.0f;  ///< squared: jumps of at most 4 frame steps (RMS)
    /// B_max = blend_max_fraction × F (paper: 0.1 F).
    float blend_max_fraction = 0.1f;
    /// Whether frame F−1 is followed by frame 0; `detect` uses detect_loop().
    LoopMode loop = LoopMode::detect;
    /// Compare frames in the body's frame, the in-place space synthesis plays a
    /// dynamic source in: each frame less its root's ground-plane translation
    /// and turned to face the authored heading (in_place_positions,
    /// rootmotion/root_motion.h). For characters that travel or turn (a dove
    /// walking a curve): their frames repeat only once the root's path and turn
    /// are taken out, and synthesis puts a path back in.
    bool remove_root_motion = false;
    /// With remove_root_motion: the in-place frames (F by N by 3) the analysis
    /// already computed (RootMotion::in_place), so no stage extracts them again;
    /// nullptr = computed here. Not part of any cache key: it is a function of the clip.
    const std::vector<float>* in_place = nullptr;
};

struct Transition {
    int from = 0, to = 0;  ///< frames p, q (the playback continues at succ(q))
    float cost = 0;        ///< D(p, q): window k = −n..n
    float cost_pre = 0;    ///< D_pre: same sum over k = −n..0 (frames p−n..p)
    float cost_post = 0;   ///< D_post: same sum over k = 0..n (frames q..q+n)
    /// Eq. 1 on per-term means: B_max·|D̄_pre − D̄| / max(D̄_pre, D̄), rounded.
    int blend_frames = 0;
};

struct GraphStats {
    int nodes = 0;        ///< frames in the kept strongly connected component
    int edges = 0;        ///< out-edges among them (natural + transitions)
    int transitions = 0;  ///< transitions among them
    /// Mean transition cost ÷ frame_step_cost (0 when there is no transition).
    float mean_cost_ratio = 0;
};

struct MotionGraph {
    int num_frames = 0;  ///< F
    bool loops = false;  ///< frame F−1 is followed by frame 0
    int window = 0;      ///< n used
    /// F by F row-major transition costs D(p, q) (symmetric).
    std::vector<float> cost;
    /// Mean natural-step cost D(p, succ(p)): the scale of every threshold.
    float frame_step_cost = 0;
    /// The threshold (× frame_step_cost) the transitions were picked under.
    float threshold_used = 0;
    /// Transitions inside the kept component, sorted by (from, to).
    std::vector<Transition> transitions;
    /// Local minima under the threshold before pruning (for pictures/diagnostics).
    int candidate_transitions = 0;
    /// F flags: frame belongs to the largest strongly connected component.
    std::vector<uint8_t> alive;
    /// F lists of frames that may follow frame p (empty for dead frames),
    /// sorted; the natural successor is among them when it is alive.
    std::vector<std::vector<int>> out_edges;
    GraphStats stats;

    float at(int p, int q) const { return cost[size_t(p) * num_frames + q]; }
    /// Successor of frame p in the source, or −1 past the end of a non-looping clip.
    int successor(int p) const { return p + 1 < num_frames ? p + 1 : (loops ? 0 : -1); }
    /// No frame can be played forever: every strongly connected component was trivial.
    bool empty() const { return stats.nodes == 0; }
};

/// Whether the clip loops: the step from the last frame to the first is no
/// larger than `factor` × the median natural step (squared position distance
/// over all vertices, root motion (translation and heading) removed on
/// request), i.e. the last frame is about "one step away" from the first. In
/// place, the seam may also measure against the mean of the two steps beside
/// it (a travelling body's in-place steps are uneven).
bool detect_loop(const MeshAnimation& anim, float factor = 4.0f, bool remove_root_motion = false,
                 const std::vector<float>* in_place = nullptr);

/// Build one motion graph over a vertex subset (empty = all vertices).
/// @param[in] anim      F frames of N vertices
/// @param[in] vertices  #G vertex indices in [0, N)
/// Throws Exit::data when F < 2.
MotionGraph build_motion_graph(const MeshAnimation& anim, const std::vector<int32_t>& vertices,
                               const GraphOptions& options = {});

/// Build the layers of a grouping and the whole-mesh graph in one pass (the
/// whole-mesh Gram matrix is the sum of the groups'). Deterministic for any
/// thread count.
/// @param[in] group_of_vertex  N group ids in [0, num_groups)
/// @param[out] whole           the graph over all vertices (S = 1)
/// @return num_groups layers, layer g over the vertices of group g
std::vector<MotionGraph> build_layers(const MeshAnimation& anim, const std::vector<int32_t>& group_of_vertex,
                                      int num_groups, const GraphOptions& options, MotionGraph* whole);

/// The brute-force D(p, q), straight from the definition (tests, small clips).
double brute_force_cost(const MeshAnimation& anim, const std::vector<int32_t>& vertices, const GraphOptions& options,
                        bool loops, int p, int q);

}  // namespace synth
