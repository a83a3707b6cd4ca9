// Pipeline role: stage 0, input: procedural animations that stand in for artist sources
// (backlot-synth sample writes them; a scene's "sample:NAME" reads them).
// Built-in sample sources at the sizes of the paper's Table 1: a simulated flag
// (wind metadata), a wind-driven bamboo clump (wind metadata) and a walking dove
// (velocity metadata), and a ground truth for segmentation: a composite sheet
// of K strips moving independently (no metadata). Scene files name them as
// `source = "sample:flag"`, `"sample:composite?parts=5&seed=2"`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/mesh_anim.h"

namespace synth {

/// Size and seed of a generated sample; 0 means the sample's paper size.
struct SampleOptions {
    /// Target vertex count. Flag: cloth grid (nearest grid, 22..1000); bamboo:
    /// stalks and leaves (exact, >= 681); dove: body tessellation (nearest, >= 161).
    int vertices = 0;
    int frames = 0;     ///< clip length at 24 fps
    uint64_t seed = 1;  ///< same seed => byte-identical animation
    /// Independent parts: bamboo stalks (default 4, 5 from 20,000 vertices,
    /// fewer where the vertices cannot hold them), composite strips (1..6,
    /// default 4); 0 = the default. Other samples ignore it.
    int parts = 0;
};

/// A sample plus what the generator knew, for tests and reports.
struct SampleDetails {
    MeshAnimation anim;  ///< positions [F][N][3], triangles, metadata (F arrows, |arrow| <= 1), parts
    /// What an arrow of length 1 stands for: the run's top wind speed (flag,
    /// bamboo) or top walking speed (dove), in metres per second.
    float arrow_scale_mps = 0.0f;
    /// Flag and bamboo: N by 3 positions of the unloaded pose (no wind: the flat
    /// cloth, the culms at rest), the reference for deflections and rest lengths;
    /// same layout as one frame of anim. Empty for the dove.
    std::vector<float> unloaded;
    /// Dove only: F by 3 root positions on the ground (the point the velocity arrow moves).
    std::vector<float> root_track;
    /// Ground-truth motion part of each vertex (N entries) where the generator
    /// knows one: the stalk (bamboo), the strip (composite); empty otherwise.
    std::vector<int32_t> truth;
};

/// Names make_sample accepts: "flag", "bamboo" (= "bamboo1"), "bamboo1", "bamboo2", "dove", "composite",
/// "quadruped" (an in-place walk cycle, 24 frames; its vertex count is fixed: `vertices` is ignored).
std::vector<std::string> sample_names();

/// Paper sizes of a sample: {vertices, frames} (flag 115 x 300, bamboo1 8188 x 300,
/// bamboo2 24732 x 400, dove 215 x 20, composite 2000 x 240). Throws Exit::usage for an unknown name.
std::pair<int, int> sample_default_size(const std::string& name);

/// Generate a sample (validated, NaN-free, deterministic for options.seed).
/// @param[in] name     one of sample_names()
/// @param[in] options  vertices/frames 0 = the paper size
/// Throws Error Exit::usage for an unknown name (listing the valid ones) or a
/// size the sample cannot be built at.
MeshAnimation make_sample(const std::string& name, const SampleOptions& options = {});

/// Write ground-truth labels (one part per vertex) as a CSV sidecar:
/// "# backlot ground truth: part of each vertex", then "vertex,part", then N
/// rows "v,p" (v = 0..N-1 in the order of the written OBJ). Atomic.
void write_truth_csv(const std::string& path, const std::vector<int32_t>& truth);

/// Read such a sidecar for a mesh of N vertices; throws Exit::data with
/// file:line on a malformed row, a vertex out of range or a missing one.
std::vector<int32_t> read_truth_csv(const std::string& path, int num_vertices);

/// make_sample plus the generator's reference data.
SampleDetails make_sample_details(const std::string& name, const SampleOptions& options = {});

}  // namespace synth
