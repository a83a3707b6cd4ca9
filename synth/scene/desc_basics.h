// The scene description's shared vocabulary: points on the ground and in
// space, the bounds every scene-file number is checked against, ranges and
// the keys of force arrows (scene_desc.h gathers the whole description).
#pragma once

#include <array>

#include "base/error.h"
#include "base/vec3d.h"

namespace synth {

using Vec2d = std::array<double, 2>;  ///< a point on the ground plane: (x, z), metres

// Bounds of scene-file numbers (SCENE_FILE.md, "Limits"): far beyond any real
// scene, small enough that every derived position, area and ray stays finite
// and within what Embree traces exactly.
inline constexpr double MAX_SCENE_COORD = 1e6;  ///< |x| of positions, points, directions (metres)
inline constexpr double MAX_SCALE = 1e6;        ///< instance scale
inline constexpr double MAX_APERTURE = 100;     ///< lens diameter (metres)
inline constexpr double MAX_INTENSITY = 1e6;    ///< sun and environment multipliers
/// World-space vertex positions after placement and synthesis must stay within this.
inline constexpr double MAX_WORLD_COORD = 1e7;

/// [min, max] closed range.
struct Range {
    double min = 0, max = 0;
};

/// One key of a force arrow: from `frame` on, the arrow (|arrow| <= 1) in world space.
struct ForceKey {
    FileLoc loc;
    int frame = 0;
    Vec3d arrow = {0, 0, 0};
};

}  // namespace synth
