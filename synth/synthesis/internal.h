// Shared between the synthesis translation units (not installed API).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "base/random.h"
#include "synthesis/plan.h"

namespace synth::detail {

/// The project generator (base/random.h).
using Rng = SplitMix64;

inline uint64_t mix_seed(uint64_t a, uint64_t b) {
    Rng r(a ^ (b * 0xD1B54A32D192ED03ull));
    r.next();
    return r.next();
}

inline float arrow_distance(const Vec3f& a, const Vec3f& b) {
    float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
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

}  // namespace synth::detail
