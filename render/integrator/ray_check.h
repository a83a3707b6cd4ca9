// What every ray handed to Embree must satisfy. Debian's Embree keeps its
// assertions: a ray they reject (a huge or NaN origin or direction, tnear > tfar
// on a lane it traces, a time outside [0, 1] in a motion-blur BVH) aborts the
// whole process. The integrator checks its rays here first, and packets start
// with every lane inactive, because Embree's AVX2 / SSE fallback for 16-wide
// packets ignores the valid mask and traces each lane whose tnear <= tfar.
#pragma once

#include <embree3/rtcore.h>

#include <cmath>

#include "util/vec.h"

namespace render {

/// Largest origin or direction component Embree accepts, just below its
/// FLT_LARGE (1.844e18) so an offset from a surface at the vertex limit fits.
constexpr float RAY_COORD_LIMIT = 1.8e18f;

inline bool ray_vector_ok(Vec3 v) {
    // Written so that NaN fails.
    return std::abs(v.x) <= RAY_COORD_LIMIT && std::abs(v.y) <= RAY_COORD_LIMIT && std::abs(v.z) <= RAY_COORD_LIMIT;
}

/// Finite, bounded origin and a non-zero bounded direction, 0 <= tnear <= tfar
/// and time in [0, 1].
inline bool ray_is_valid(Vec3 org, Vec3 dir, float tnear, float tfar, float time) {
    return ray_vector_ok(org) && ray_vector_ok(dir) && dot(dir, dir) > 0 && tnear >= 0 && tnear <= tfar && time >= 0 &&
           time <= 1;
}

/// A shutter time in [0, 1] (NaN reads 0), as motion-blur BVHs require.
inline float clamp_ray_time(float t) { return t > 0 ? (t < 1 ? t : 1.0f) : 0.0f; }

/// A lane no kernel traces, whatever it does with the valid mask: tnear = 0,
/// tfar = -inf, and every other field defined.
template <typename RayHitN>
inline void set_lane_inactive(RayHitN& packet, int lane) {
    packet.ray.org_x[lane] = packet.ray.org_y[lane] = packet.ray.org_z[lane] = 0.0f;
    packet.ray.dir_x[lane] = packet.ray.dir_y[lane] = 0.0f;
    packet.ray.dir_z[lane] = 1.0f;
    packet.ray.tnear[lane] = 0.0f;
    packet.ray.tfar[lane] = -INFINITY;
    packet.ray.time[lane] = 0.0f;
    packet.ray.mask[lane] = 0;
    packet.ray.id[lane] = unsigned(lane);
    packet.ray.flags[lane] = 0;
    packet.hit.Ng_x[lane] = packet.hit.Ng_y[lane] = packet.hit.Ng_z[lane] = 0.0f;
    packet.hit.u[lane] = packet.hit.v[lane] = 0.0f;
    packet.hit.primID[lane] = RTC_INVALID_GEOMETRY_ID;
    packet.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
    for (int level = 0; level < RTC_MAX_INSTANCE_LEVEL_COUNT; ++level)
        packet.hit.instID[level][lane] = RTC_INVALID_GEOMETRY_ID;
}

}  // namespace render
