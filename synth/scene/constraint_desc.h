// The constraints of the scene file: [[region]]s that scatter instances,
// [[force]] arrows that drive stationary ones and [[path]]s that dynamic ones
// follow (scene_desc.h gathers the whole description).
#pragma once

#include <vector>

#include "scene/desc_basics.h"

namespace synth {

struct RegionDesc {
    FileLoc loc;
    int template_index = -1;     ///< into SceneDesc::templates
    std::vector<Vec2d> polygon;  ///< simple polygon on the ground, >= 3 points, either winding
    int count = 0;
    Range yaw_deg;        ///< defaults to the template's
    Range scale;          ///< defaults to the template's
    double margin = 0.0;  ///< extra clearance around each footprint (metres)
};

/// A physical-force arrow: one sample of the flow field, keyed in time.
struct ForceDesc {
    FileLoc loc;
    Vec3d position = {0, 0, 0};
    std::vector<ForceKey> keys;  ///< >= 1, frames strictly increasing
};

/// A speed key of a path: metres per second from `frame` on (linear in between).
struct SpeedKey {
    FileLoc loc;
    int frame = 0;
    double speed = 0.0;
};

/// A self-movement constraint: `count` instances of a dynamic template follow a
/// polyline on the ground.
struct PathDesc {
    FileLoc loc;
    int template_index = -1;
    int count = 1;
    std::vector<Vec2d> points;    ///< >= 2, consecutive points distinct
    std::vector<double> heights;  ///< per point y (points written [x, y, z]), or empty = on the ground
    std::vector<SpeedKey> speed;  ///< >= 1 (a constant `speed` becomes one key at frame 0)
    double spacing = 0.0;         ///< arclength between instances; 0 = length / count
    bool loop = false;            ///< closed loop (last point joins the first) vs stop at the end
    Range scale;                  ///< defaults to the template's
};

}  // namespace synth
