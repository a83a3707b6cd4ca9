// Shared between the synthesis translation units (not installed API).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "base/random.h"
#include "synthesis/plan.h"

namespace synth::detail {

/// The longest blend a plan's last piece may carry (Piece::blend).
inline constexpr int32_t MAX_PIECE_BLEND = 1 << 16;

/// The project generator (base/random.h).
using Rng = SplitMix64;

inline float arrow_distance(const Vec3f& a, const Vec3f& b) {
    float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
}

/// The undirected edges {lo, hi} of `triangles` that `keep(u, v)` accepts,
/// sorted, each once.
template <typename Keep>
std::vector<std::array<int32_t, 2>> mesh_edges(const std::vector<std::array<int32_t, 3>>& triangles, Keep keep) {
    std::vector<std::array<int32_t, 2>> edges;
    for (const auto& t : triangles)
        for (int c = 0; c < 3; ++c) {
            const int32_t u = t[size_t(c)], v = t[size_t((c + 1) % 3)];
            if (keep(u, v)) edges.push_back({std::min(u, v), std::max(u, v)});
        }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    return edges;
}
/// The mesh edges whose ends lie in different groups: a layered template's seams.
inline std::vector<std::array<int32_t, 2>> cross_group_edges(const TemplateMotion& tm) {
    const std::vector<int32_t>& g = tm.group_of_vertex;
    return mesh_edges(tm.anim->triangles, [&](int32_t u, int32_t v) { return g[size_t(u)] != g[size_t(v)]; });
}

/// The layer group g of template `tm` plays under `method`.
inline const Layer& layer_for(const TemplateMotion& tm, SynthesisOptions::Method method, int g) {
    return method == SynthesisOptions::Method::layered ? tm.layers[size_t(g)] : tm.whole;
}
inline int group_count(const TemplateMotion& tm, SynthesisOptions::Method method) {
    return method == SynthesisOptions::Method::layered ? int(tm.layers.size()) : 1;
}

/// Share of the template's vertices that group g moves (1 for S = 1).
/// Shares are taken among the groups that respond; a static group weighs 0.
inline float group_share(const TemplateMotion& tm, SynthesisOptions::Method method, int g) {
    if (method != SynthesisOptions::Method::layered || tm.anim->num_vertices <= 0) return 1.0f;
    auto size_of = [&](int k) {
        size_t n = tm.layers[size_t(k)].vertices.size();
        if (n == 0)
            for (int32_t x : tm.group_of_vertex) n += x == k;
        return n;
    };
    if (!tm.layers[size_t(g)].responds) return 0.0f;
    size_t total = 0;
    for (int k = 0; k < int(tm.layers.size()); ++k)
        if (tm.layers[size_t(k)].responds) total += size_of(k);
    return total ? float(size_of(g)) / float(total) : 0.0f;
}

/// Source frame shown per output frame of one track (blend targets).
std::vector<int32_t> track_walk(const GroupTrack& track, int frames);

/// Per-source-frame arrows used for group g (layer's, template's, derived root
/// velocity for dynamic templates without metadata, or zeros): F entries.
std::vector<Vec3f> group_metadata(const TemplateMotion& tm, const Layer& layer, float speed_ref_mps);

/// ĉ per output frame for a request (padded with the last key, zero if none).
std::vector<Vec3f> request_target(const TemplateMotion& tm, const InstanceRequest& req,
                                  const SynthesisOptions& options);

/// Walk frames a clocked instance needs: enough for its clock and never fewer than the output.
int clocked_walk_length(const Locomotion& loco, int frames);
/// ĉ per walk frame of a clocked instance: the output frame's ĉ where the clock first reaches it.
std::vector<Vec3f> clocked_target(const Locomotion& loco, const std::vector<Vec3f>& target, int walk_frames);
/// Root arclength per output frame when the stance feet stay planted: the
/// planned start plus the stride (`advance` per source frame) of the walk
/// frames the clock has passed.
std::vector<float> walked_arclength(const Locomotion& loco, const std::vector<int32_t>& walk,
                                    const std::vector<float>& advance);
/// Root poses on the curve (position, tangent heading − facing), one per arclength.
std::vector<RootPose> curve_root_path(const PathCurve& curve, const std::vector<float>& arclength, float facing);

/// Reference speed (m/s) of |arrow| = 1 for a dynamic template.
float reference_speed(const TemplateMotion& tm, float speed_ref_mps);

/// The seam weights the evaluator blends a template's groups with (one definition for both).
PlanEvaluator::SeamWeights template_seam_weights(const TemplateMotion& tm, SynthesisOptions::Method method,
                                                 float seam_band);

/// How far the edges across the seam of groups g < h leave the range of
/// lengths they take in the source (relative to rest length; DESIGN.md's seam
/// stretch) when g shows frame q and h frame r, the seam band blended as the
/// evaluator blends it: the largest over a probe of the edges,
/// stretch[q·F + r] (seam_coupling.cpp).
struct SeamCoupling {
    int g = 0, h = 0, F = 0;
    std::vector<float> stretch;       ///< F·F: the worst stretch over the probe with g at frame q and h at r, q·F + r
    std::vector<float> stretch_by_h;  ///< the same, r·F + q: h's side reads contiguous rows too (seam_costs)
    /// The probe: `probes` edges across the seam, each U_q + V_r with U from
    /// g's side at frame q and V from h's at frame r. U and V run [frame][xyz]
    /// [edge], so that one frame's coordinate of every edge is one contiguous
    /// row (the loops over the probe vectorise); lo, hi and rest per edge: the
    /// range of its length in the source and its rest length.
    int probes = 0;
    std::vector<float> U, V, lo, hi, rest;
    const float* u_row(int f, int d) const { return U.data() + (size_t(f) * 3 + size_t(d)) * size_t(probes); }
    const float* v_row(int f, int d) const { return V.data() + (size_t(f) * 3 + size_t(d)) * size_t(probes); }
};
/// The stretch over the probe (as SeamCoupling::stretch) when g shows the
/// frames of `mg` and h those of `mh`, blended with their weights.
float mixed_stretch(const SeamCoupling& c, const PlanEvaluator::Mix& mg, const PlanEvaluator::Mix& mh);
/// The source frames (and weights) `track` shows at integer output frame t,
/// as PlanEvaluator::group_mixes blends them (F frames in the clip).
void track_mix(const GroupTrack& track, int t, int F, PlanEvaluator::Mix& mix);
/// Most edges a seam's probe holds.
constexpr int MAX_PROBE = 64;
/// Every pair of groups that share an edge; X as the evaluator plays it; at
/// most `max_edges` (≤ MAX_PROBE) edges of each seam probed.
std::vector<SeamCoupling> seam_couplings(const TemplateMotion& tm, const float* X, int num_groups,
                                         const PlanEvaluator::SeamWeights& seams, int max_edges = MAX_PROBE);
/// Per output frame t and source frame q of `group`: weight × the stretch
/// against every other group whose walk is given (non-empty), cost[t·F + q];
/// empty when no such group shares a seam with it.
void seam_costs(const std::vector<SeamCoupling>& couplings, int group, const std::vector<std::vector<int32_t>>& walks,
                float weight, int F, int frames, std::vector<float>& cost);

/// The most terms continuation() returns.
inline constexpr int MAX_CONTINUATION = 2;

/// The outgoing motion of a blend at source index j >= 0, which may run past
/// the clip's end: up to MAX_CONTINUATION (frame, weight) terms, returned
/// count. Inside the clip it is frame j. Past the end (a loop's own wrap, a
/// jump from its last frames, an open clip's end) `past_end` (Piece::past_end)
/// says how it goes on:
/// - carry_on: with its last step, X[F−1] + (j − F + 1)·(X[F−1] − X[F−2]):
///   position and velocity stay continuous, but a curved motion (a wing's
///   swing) leaves the shapes the clip has, more the longer the blend;
/// - backwards: the clip played back from its last frame, X[2F − 2 − j]: only
///   poses the clip has (velocity reverses: right where the clip ends at a
///   turning point, as a wing beat's loop may);
/// - loop_on: a looping layer's own next frames, X[j − F] (its wrap as it is).
/// BlendFitter tries each and keeps the one whose fitted blend bends the mesh least.
inline int continuation(int j, int F, int32_t past_end, int32_t* frames, float* weights) {
    if (j < F || F < 2) {
        frames[0] = std::clamp(j, 0, F - 1);
        weights[0] = 1.0f;
        return 1;
    }
    if (past_end == PAST_END_BACKWARDS) {
        frames[0] = std::max(0, 2 * (F - 1) - j);
        weights[0] = 1.0f;
        return 1;
    }
    if (past_end == PAST_END_LOOP_ON) {
        frames[0] = j % F;
        weights[0] = 1.0f;
        return 1;
    }
    float past = float(j - (F - 1));
    frames[0] = F - 1, weights[0] = 1.0f + past;
    frames[1] = F - 2, weights[1] = -past;
    return 2;
}

/// Blend lengths for one group's transitions (blend_fit.cpp): replays the
/// evaluator's crossfade of a jump p → to (the piece after it starts at source
/// frame `to`) on an evenly spaced probe of the group's vertices and measures
/// the acceleration a_t around it (DESIGN.md "Metrics").
class BlendFitter {
public:
    /// @param[in] X         F by N by 3 positions as the evaluator plays them
    /// @param[in] vertices  the group (empty = all N)
    /// @param[in] influence optional: N weights the group's motion has at each
    ///                      vertex (the seam band carries it onto its
    ///                      neighbours). Then the probe spans the whole mesh and
    ///                      a_t is the whole mesh's while the group jumps and
    ///                      the rest plays on (what the metric measures),
    ///                      rather than the group's own.
    /// @param[in] edges     optional: every edge of the mesh, sorted, each once
    ///                      (mesh_edges; computed once per template, not per
    ///                      fitter), for bend() (an edge probe of the group's
    ///                      edges, or of those its motion reaches)
    /// @param[in] probe_from optional: a fitter over the same X whose probe is
    ///                      the same vertices (the whole mesh's: `vertices`
    ///                      empty or `influence` given, and the same
    ///                      max_probe); its gathered positions are shared, not
    ///                      gathered again (a gather reads a scattered probe
    ///                      out of every frame: 0.7 ms on bamboo2)
    BlendFitter(const float* X, int num_vertices, int num_frames, bool loops, const std::vector<int32_t>& vertices,
                int max_probe = 128, const std::vector<float>* influence = nullptr,
                const std::vector<std::array<int32_t, 2>>* edges = nullptr, const BlendFitter* probe_from = nullptr);
    /// 99th percentile of the probe's a_t over the clip.
    float a_src() const { return m_a_src; }
    /// Largest a_t from the frame before p to the first frame after a blend of k frames.
    float peak(int p, int to, int k, int32_t past_end = PAST_END_CARRY_ON) const;
    /// Largest a_t of the source itself at the same frames of both streams.
    float natural_peak(int p, int to, int k) const;
    /// Shortest blend k in [k_min, k_max] whose peak stays within
    /// max(limit·a_src, the source's own peak there); −1 when none does.
    int fit(int p, int to, int k_min, int k_max, float limit, int32_t past_end = PAST_END_CARRY_ON) const;
    /// How far the blend bends the mesh: over the edge probe and the blend's
    /// frames, the most an edge's length leaves the range it takes in the
    /// source, relative to its rest length (DESIGN.md's seam stretch, on every
    /// edge; 0 without triangles).
    float bend(int p, int to, int k, int32_t past_end) const;
    /// RMS distance (probe) between the outgoing motion's next frame after p and frame `to`.
    float distance(int p, int to) const;
    /// Mean RMS distance of a natural step (probe).
    float mean_step() const { return m_mean_step; }
    bool loops() const { return m_loops; }

private:
    struct Mix {
        int n = 0;
        const float* x[MAX_CONTINUATION + 1];
        float w[MAX_CONTINUATION + 1];
        void add(const float* f, float weight) { x[n] = f, w[n++] = weight; }
    };
    Mix pure(int f) const;
    Mix blended(int p, int to, int j, int k, int32_t past_end) const;
    // The rest of the mesh at output frame j of a jump: the outgoing motion played on.
    Mix played_on(int p, int j, int32_t past_end) const;
    float accel(const Mix& a, const Mix& b, const Mix& c) const;
    // Whole-mesh a_t at output frame j of a jump (influence probes): the
    // outgoing motion everywhere, the group's blend where it reaches.
    float accel_whole(int p, int to, int j, int k, int32_t past_end) const;
    float rms_distance(const Mix& a, const Mix& b) const;
    const float* frame(int f) const;
    int wrap(int f) const;
    int m_F = 0, m_P = 0;
    bool m_loops = false;
    bool m_whole_probe = false;                     // the probe is the whole mesh's (probe_from may share it)
    std::shared_ptr<const std::vector<float>> m_X;  // F by P by 3 (shared with probe_from)
    std::vector<float> m_W;                         // P influence weights (empty: the probe is the group's own)
    float m_a_src = 0.0f;
    float m_mean_step = 0.0f;
    // Edge probe (bend): per edge its ends' positions over the clip (F by 2
    // by 3), their influence weights, and the source's range of its length.
    struct ProbeEdge {
        float wu = 1.0f, wv = 1.0f, lo = 0.0f, hi = 0.0f, rest = 1.0f;
    };
    std::vector<ProbeEdge> m_edges;
    std::vector<float> m_EX;  // F by E by 2 by 3
};

}  // namespace synth::detail
