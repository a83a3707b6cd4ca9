// A [[template]] of the scene file: where its animation comes from, its
// material, its instances' default scale and yaw, and the overrides of its
// motion analysis (scene_desc.h gathers the whole description).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "scene/desc_basics.h"

namespace synth {

enum class TemplateKind { stationary, dynamic };

/// Where a template's animation comes from: a built-in sample or a SOURCE path.
struct SourceRef {
    /// Empty for a path source; "flag", "bamboo" or "dove" for "sample:NAME".
    std::string sample;
    /// Optional sample parameters ("sample:bamboo?vertices=8188&frames=300"); 0 = sample default.
    int vertices = 0;
    int frames = 0;
    uint64_t seed = 0;
    bool has_seed = false;
    int parts = 0;  ///< "parts=K": bamboo stalks, composite strips (0 = sample default)
    /// Path source, resolved against the scene file's folder (lexically normal).
    std::filesystem::path path;
    /// The string as written.
    std::string text;

    bool is_sample() const { return !sample.empty(); }
};

struct Material {
    std::array<double, 3> color = {0.7, 0.7, 0.7};  ///< linear base colour, each in [0, 1]
    bool two_sided = false;
    double transmission = 0.0;      ///< [0, 1]: light passing through thin sheets (leaves, cloth)
    double roughness = 0.5;         ///< [0, 1]
    std::filesystem::path texture;  ///< optional base-colour image (resolved), empty = none
    FileLoc texture_loc;            ///< where `texture` is written
};

/// A template's `analysis` table: overrides of its motion analysis (keys in scene/options.cpp).
struct AnalysisDesc {
    int groups = 0;               ///< vertex group count S (0 = automatic)
    std::optional<double> alpha;  ///< grouping threshold α; empty = the analysis default
    int rule = 0;                 ///< how an automatic S is chosen: 0 "transitions", 1 "alpha"
};

struct TemplateDesc {
    FileLoc loc;
    std::string name;
    SourceRef source;
    FileLoc source_loc;
    TemplateKind kind = TemplateKind::stationary;
    Material material;
    Range scale = {1.0, 1.0};      ///< default uniform scale range of its instances
    Range yaw_deg = {0.0, 360.0};  ///< default yaw range (degrees about +y)
    /// yaw_deg was written: path instances turn by it from their path (else they face it).
    bool yaw_deg_given = false;
    /// Dynamic: the source's forward axis (template-local) and walking speed
    /// (source units per second) instead of the estimates (rootmotion/gait.h).
    std::optional<Vec3d> forward;
    std::optional<double> natural_speed;
    /// Dynamic: 0 "detect" (ground contact read from the motion), 1 "walk", 2 "fly" (rootmotion/gait.h GaitMode).
    int locomotion = 0;
    AnalysisDesc analysis;
    /// The source's per-frame arrow as keys (template-local; replaces a sidecar), or empty.
    std::vector<ForceKey> metadata_keys;
};

}  // namespace synth
