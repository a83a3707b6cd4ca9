// Pipeline role: between stage 1 and rendering: coarser meshes of a template, written with the
// render bank, that the renderer picks per frame by projected error.
// Levels of detail of an animated template by quadric half-edge collapse
// (OpenMesh's Decimater). A half-edge collapse keeps one of the edge's two
// vertices where it is, so every level's vertices are a subset of the
// template's: each source frame animates each level by indexing its positions.
//
// The quadric is pose-robust: each vertex sums, per pose, the planes of its
// faces (and boundary edges) at several source frames, and a collapse costs
// the sum over those poses, so a region that bends in some frame is kept.
// Each level's error is then measured over every source frame: the largest
// distance of any template vertex, at any frame, from the level's surface
// (the faces around the vertex it collapsed into; so it is an upper bound of
// the one-sided Hausdorff distance from the template's vertices).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace synth {

struct LodLevel {
    std::vector<std::array<int32_t, 3>> triangles;  ///< indices into the template's vertices
    int32_t vertices = 0;                           ///< distinct vertices its triangles use
    float error = 0;                                ///< local units, over every source frame (see above)
};

struct LodOptions {
    int max_levels = 3;  ///< levels besides the full template
    /// Per level, how far (times the rest pose's box diagonal) a collapse may
    /// move the surface from its planes at each pose; a level saving less than
    /// 20 % of the finer one's triangles is left out.
    std::vector<double> relative_tolerances = {0.0005, 0.002, 0.008};
    int min_vertices = 24;  ///< no level below this
    int pose_frames = 8;    ///< source frames (evenly spaced) the quadrics sum
};

/// Coarser and coarser levels (the full template excluded), errors
/// non-decreasing; empty when the template is too small or cannot be
/// decimated. `frames` is F by N by 3. Deterministic.
std::vector<LodLevel> build_lods(int num_vertices, const std::vector<std::array<int32_t, 3>>& triangles,
                                 const float* frames, int num_frames, const LodOptions& options = {});

/// The largest distance of any template vertex, at any frame, from `level`'s
/// triangles (brute force over all of them: for tests and checks only).
float brute_force_lod_error(int num_vertices, const std::vector<std::array<int32_t, 3>>& triangles, const float* frames,
                            int num_frames, const std::vector<std::array<int32_t, 3>>& level);

/// Corner UVs (T by 3 by 2) for `level` from the template's, or empty when a
/// vertex has different UVs on different corners (a UV seam: no per-vertex UV).
std::vector<float> lod_corner_uvs(int num_vertices, const std::vector<std::array<int32_t, 3>>& triangles,
                                  const std::vector<float>& corner_uvs,
                                  const std::vector<std::array<int32_t, 3>>& level);

/// Distance from p to triangle (a, b, c) (exact, degenerate triangles included).
double point_triangle_distance(const double p[3], const double a[3], const double b[3], const double c[3]);

}  // namespace synth
