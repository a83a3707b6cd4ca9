// The report's raster figures, drawn so that a reviewer reads them without
// the source: cost matrices with axes, a colour scale and transitions as
// visible marks; the segmentation with a legend; rendered strips with every
// transition marked.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "analysis/png.h"
#include "graph/motion_graph.h"
#include "io/mesh_anim.h"

namespace synth {

/// A cost matrix D(p, q) (row p = from, column q = to) drawn at about
/// `matrix_pixels` square on a grey square-root scale, with source-frame
/// axes, a colour bar in units of the layer's natural step, graph transitions
/// as red dots and the taken ones as yellow rings, and a legend.
RgbImage cost_matrix_figure(const MotionGraph& graph, const std::vector<std::array<int32_t, 2>>& taken,
                            const std::string& title, const std::string& taken_by, int matrix_pixels = 360);

/// What a caption says about one layer: its cost range in natural steps and
/// whether the layer is uniform (every frame about as far from every other as
/// from its own successor: nothing to choose between, a plain picture).
struct CostSummary {
    double median_ratio = 0;  ///< median D(p, q) / natural step over |p − q| > n
    double spread = 0;        ///< (90th − 10th percentile) / median
    bool uniform = false;     ///< spread < 0.25, or the natural step is ~0
    bool still = false;       ///< the natural step is ~0 against the whole mesh's
};
CostSummary summarize_costs(const MotionGraph& graph, const MotionGraph* whole = nullptr);

/// Per group: vertex count and mean motion (mean distance a vertex moves per
/// frame, scene units).
struct GroupStats {
    int vertices = 0;
    double mean_motion = 0;
};
std::vector<GroupStats> group_stats(const MeshAnimation& anim, const std::vector<int32_t>& group_of_vertex,
                                    int num_groups);

/// `picture` (a render_segmentation) with a legend under it: per group its
/// colour, vertex count and mean motion (per frame and per second at `fps`).
RgbImage segmentation_figure(const RgbImage& picture, const std::vector<GroupStats>& groups, float fps);

/// One thumbnail of a strip: its caption lines (the first in black, the rest
/// in red) and whether a transition lands on it (a red frame around it).
struct StripCell {
    RgbImage image;
    std::vector<std::string> lines;
    bool marked = false;
};
struct StripRow {
    std::string label;  ///< '\n' splits it over lines
    std::vector<StripCell> cells;
};

/// Labelled rows of equally sized thumbnails, each with its caption under it.
RgbImage compose_strips(const std::vector<StripRow>& rows);

/// Box-filtered reduction by an integer factor (flipbook frames).
RgbImage downscale(const RgbImage& image, int factor);

/// Frames side by side in a grid of `columns` (the flipbook's sprite sheets).
RgbImage sprite_sheet(const std::vector<RgbImage>& frames, int columns);

}  // namespace synth
