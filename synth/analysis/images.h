// Diagnostic pictures of an analysis: the segmentation (vertices coloured by
// group) and the cost matrix of each layer with its transitions (paper Fig. 5).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "analysis/analysis.h"
#include "analysis/png.h"
#include "graph/motion_graph.h"
#include "io/mesh_anim.h"

namespace synth {

/// Distinct colour for group g (golden-ratio hue steps).
std::array<uint8_t, 3> group_color(int g);

/// Orthographic raster of the triangles of `frame`, looking along the axis in
/// which the mesh is thinnest (y stays up when it is kept), z-buffered, flat
/// shaded; each pixel takes the group colour of the nearest triangle corner.
/// @param[in] group_of_vertex  N group ids
/// @param[in] size             pixels along the longer image side
RgbImage render_segmentation(const MeshAnimation& anim, const std::vector<int32_t>& group_of_vertex, int frame = 0,
                             int size = 512);

/// Longest side of a cost-matrix picture: longer clips show blocks of frames.
inline constexpr int MAX_COST_PICTURE_SIDE = 2048;

/// The F by F cost matrix as grey levels (black = D 0, white = the largest D,
/// square-root scale), each cell `scale` pixels wide (automatic: at least 256
/// pixels overall); kept transitions red, frames outside the kept component
/// tinted blue, the excluded band |p − q| ≤ n tinted green. Over
/// MAX_COST_PICTURE_SIDE frames, each pixel is a square block of frames
/// showing its lowest cost, red when it holds a transition.
RgbImage render_cost_matrix(const MotionGraph& graph, int scale = 0);

/// Write DIR/segmentation.png, DIR/cost_group<g>.png per layer and
/// DIR/cost_whole.png (atomically); returns their paths. With `keep_if_newer`
/// (the cache file an analysis was just read from), pictures at least as new as
/// it are kept: they were drawn from that same analysis.
std::vector<std::filesystem::path> write_analysis_pictures(const MeshAnimation& anim, const Analysis& analysis,
                                                           const std::filesystem::path& dir,
                                                           const std::filesystem::path& keep_if_newer = {});

}  // namespace synth
