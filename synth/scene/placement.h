// Instance placement (paper §5.1): each region scatters `count` instances of
// its template uniformly inside its ground polygon, with random yaw and scale,
// rejecting any whose footprint overlaps one already placed (in any region).
// Deterministic from the scene seed; a spatial hash grid keeps it near O(n).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "scene/scene_desc.h"

namespace synth {

/// A template's extent on the ground in its own space: the xz bounds of its
/// mesh over all frames (supplied by whoever loaded the template).
struct TemplateFootprint {
    Vec2d min = {0, 0};  ///< (x, z)
    Vec2d max = {0, 0};
};

/// One placed object. World from object = translate(position) · rotate_y(yaw) · scale,
/// where rotate_y(θ) maps local (x, z) to (x cosθ + z sinθ, −x sinθ + z cosθ).
struct Instance {
    int template_index = -1;
    Vec3d position = {0, 0, 0};  ///< y = 0 (ground); for path instances: the pose at frame 0
    double yaw = 0.0;            ///< radians about +y
    double scale = 1.0;
    int region_index = -1;  ///< placed by this region, or -1
    int path_index = -1;    ///< follows this path, or -1
    int path_slot = 0;      ///< k of the path's count (0 = the leader)
};

struct PlacementOptions {
    /// Also emit the instances of [[path]] entries (after all region instances).
    bool include_paths = true;
    /// A region gives up after this many failed tries in a row (it is full) ...
    int max_consecutive_failures = 500;
    /// ... or after attempts_per_instance × count tries in all.
    int attempts_per_instance = 30;
};

struct RegionPlacement {
    int requested = 0;
    int placed = 0;
};

struct PlacementResult {
    std::vector<Instance> instances;       ///< region instances in region order, then path instances
    std::vector<RegionPlacement> regions;  ///< per SceneDesc::regions entry
    std::vector<std::string> warnings;     ///< "file:line:col: region 0 placed 12 of 300 ..."
};

/// Place every region's instances (and optionally the paths' instances).
/// @param[in] scene       validated scene
/// @param[in] footprints  #templates footprints, in SceneDesc::templates order
PlacementResult place_scene_instances(const SceneDesc& scene, const std::vector<TemplateFootprint>& footprints,
                                      const PlacementOptions& options = {});

/// place_scene_instances with default options; warnings go to the log.
std::vector<Instance> place_instances(const SceneDesc& scene, const std::vector<TemplateFootprint>& footprints);

/// An oriented rectangle on the ground: centre, unit axes u, v and half extents.
struct GroundBox {
    Vec2d center = {0, 0};
    Vec2d u = {1, 0}, v = {0, 1};
    double hu = 0, hv = 0;
};

/// The footprint of a template placed at (x, z) with yaw and scale, grown by `margin`.
GroundBox instance_box(const TemplateFootprint& fp, double x, double z, double yaw, double scale, double margin = 0);

/// True when the two boxes share interior points (touching edges do not count).
bool boxes_overlap(const GroundBox& a, const GroundBox& b);

/// Even-odd point-in-polygon test (points on the boundary may go either way).
bool point_in_polygon(const std::vector<Vec2d>& polygon, const Vec2d& p);

/// Split a simple polygon (either winding) into triangles by ear clipping.
/// @return #T by 3 indices into polygon
std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec2d>& polygon);

}  // namespace synth
