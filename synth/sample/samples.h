// Built-in sample sources at the sizes of the paper's Table 1: a simulated flag
// (wind metadata), a wind-driven bamboo clump (wind metadata) and a walking dove
// (velocity metadata). Scene files name them as `source = "sample:flag"`.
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
    int frames = 0;    ///< clip length at 24 fps
    uint64_t seed = 1; ///< same seed => byte-identical animation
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
};

/// Names make_sample accepts: "flag", "bamboo" (= "bamboo1"), "bamboo1", "bamboo2", "dove".
std::vector<std::string> sample_names();

/// Paper sizes of a sample: {vertices, frames} (flag 115 x 300, bamboo1 8188 x 300,
/// bamboo2 24732 x 400, dove 215 x 20). Throws Exit::usage for an unknown name.
std::pair<int, int> sample_default_size(const std::string& name);

/// Generate a sample (validated, NaN-free, deterministic for options.seed).
/// @param[in] name     one of sample_names()
/// @param[in] options  vertices/frames 0 = the paper size
/// Throws Error Exit::usage for an unknown name (listing the valid ones) or a
/// size the sample cannot be built at.
MeshAnimation make_sample(const std::string& name, const SampleOptions& options = {});

/// make_sample plus the generator's reference data.
SampleDetails make_sample_details(const std::string& name, const SampleOptions& options = {});

}  // namespace synth
