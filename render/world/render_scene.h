// Pipeline role: the renderer's input, filled by render stage 1: keyed meshes,
// materials, textures, camera and lights, as the path tracer sees them.
// The renderer's own scene description: what one frame needs, independent of
// the scene-file parser and of motion synthesis (which fill it in).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "light/lights.h"
#include "util/vec.h"
#include "world/texture.h"

namespace render {

enum class MaterialType {
    diffuse,  ///< Lambertian, two-sided
    thin,     ///< thin two-sided sheet (flags, leaves): diffuse reflection + diffuse transmission
    glossy,   ///< diffuse base under a GGX specular layer (Schlick Fresnel)
};

struct Material {
    std::string name = "default";
    MaterialType type = MaterialType::diffuse;
    Color base{0.8f, 0.8f, 0.8f};  ///< albedo (times the template colour)
    float transmission = 0;        ///< thin: fraction of scattered light sent through
    float roughness = 0.3f;        ///< glossy: perceptual roughness (alpha = r^2)
    float specular = 0.04f;        ///< glossy: normal-incidence reflectance F0
    /// Base-colour texture (index into RenderScene::textures, -1 = none); it
    /// replaces `base` on meshes with corner UVs. The template colour still multiplies.
    int texture = -1;
};

/// Source frames one vertex group shows at some time, and their weights:
/// a vertex of the group is at sum_k weight[k] * frames[frame[k]].
/// As many terms as synthesis can blend (PlanEvaluator::Mix: two clips of a
/// blend, each interpolated or carried on past its end, at a fractional time).
struct GroupMix {
    static constexpr int CAPACITY = 12;
    int n = 0;
    int32_t frame[CAPACITY] = {};
    float weight[CAPACITY] = {};
};

/// A template's animation in its own local space, shared by all its instances
/// so the accel can share their geometry (one bottom-level BVH per distinct
/// frame mix, world/render_scene.h Mesh::state). Vertex v at mixes m is
///   sum_j seam_weights[j] * (sum_k m[seam_groups[j]].weight[k] * frames[m[..].frame[k]][v])
/// for j in [seam_offsets[v], seam_offsets[v+1]): one entry of weight 1 for a
/// vertex its group alone moves.
/// A coarser level of an AnimatedTemplate: triangles over the template's own
/// vertices (so its frames animate the level by indexing) and the largest
/// distance, in local units at any frame, of a template vertex from it.
struct TemplateLevel {
    std::vector<std::array<int32_t, 3>> triangles;
    std::shared_ptr<const std::vector<float>> corner_uvs;  ///< T by 3 by 2, or null (no UVs)
    float error = 0;
};

struct AnimatedTemplate {
    std::string name;
    int num_vertices = 0, num_frames = 0, num_groups = 1;
    const float* frames = nullptr;             ///< F by N by 3 local positions
    std::shared_ptr<const void> frames_owner;  ///< keeps `frames` alive
    std::vector<std::array<int32_t, 3>> triangles;
    std::vector<int32_t> seam_offsets, seam_groups;  ///< N + 1 offsets; group per entry
    std::vector<float> seam_weights;                 ///< weight per entry
    std::vector<TemplateLevel> levels;               ///< coarser and coarser, errors non-decreasing
};

/// One instance's state at a (fractional) frame: a mix per group of its
/// template (num_groups entries) and its local-to-world transform, 3 by 4
/// row-major (x' = m[0..2]·p + m[3], ...). Must be thread-safe.
using InstanceStateFn = std::function<void(double time, GroupMix* mixes, float xform[12])>;

/// A triangle mesh whose vertices may move over time.
struct Mesh {
    std::string name;      ///< for messages
    int material = 0;      ///< index into RenderScene::materials
    int instance = -1;     ///< index into RenderScene::instance_names (-1 = none)
    int template_id = -1;  ///< index into RenderScene::template_names (-1 = none)
    int num_vertices = 0;
    std::vector<std::array<int32_t, 3>> triangles;  ///< T by 3, counter-clockwise
    /// Shade with area-weighted vertex normals recomputed each frame (cloth,
    /// leaves); false = flat facets.
    bool smooth_normals = true;
    /// Optional T by 3 by 2 texture coordinates per triangle corner (v up), shared
    /// by the instances of one template; null = no UVs.
    std::shared_ptr<const std::vector<float>> corner_uvs;

    /// K by N by 3 keyed positions at times key_start + k * key_step (frames),
    /// interpolated linearly and clamped at the ends. One key = static mesh.
    std::vector<float> positions;
    double key_start = 0, key_step = 1;

    /// When set, overrides `positions`: writes N by 3 positions at `time` (frames)
    /// into out. Called concurrently for different meshes; must be thread-safe.
    std::function<void(double time, float* out)> evaluate;

    /// Optional: the mesh is an instance of `animated` in the state `state`
    /// gives, so the accel may instance shared geometry (positions at any time
    /// equal evaluate's up to float rounding). Its triangles are then the
    /// template's when `triangles` is empty (see tris()).
    std::shared_ptr<const AnimatedTemplate> animated;
    InstanceStateFn state;

    const std::vector<std::array<int32_t, 3>>& tris() const {
        return triangles.empty() && animated ? animated->triangles : triangles;
    }
    bool is_static() const { return !evaluate && positions.size() <= size_t(num_vertices) * 3; }
    /// Positions at `time` into out (N by 3).
    void positions_at(double time, float* out) const;
};

struct GroundPlane {
    bool enabled = false;
    float height = 0;        ///< y of the plane
    float half_size = 1000;  ///< square extent around the origin
    int material = 0;
    std::string name = "ground";  ///< Cryptomatte name (instance and template)
    /// Seen by camera rays only as the `shadow` channel (no RGB, A = 0); it still
    /// bounces light and shows in reflections.
    bool shadow_catcher = false;
};

struct RenderScene {
    std::string name = "scene";
    uint64_t seed = 0;
    std::vector<Mesh> meshes;
    std::vector<Material> materials{Material{}};
    std::vector<Texture> textures;
    std::vector<std::string> instance_names;  ///< Cryptomatte instance layer names
    std::vector<std::string> template_names;  ///< Cryptomatte template layer names
    std::vector<Color> template_colors;       ///< per-template albedo tint (empty = white)
    GroundPlane ground;
    CameraDesc camera;
    SunDesc sun;
    EnvironmentDesc environment;

    /// Throws synth::Error (Exit::data) on out-of-range indices or sizes.
    void validate() const;
    Color template_tint(int template_id) const {
        if (template_id < 0 || size_t(template_id) >= template_colors.size()) return Color{1, 1, 1};
        return template_colors[size_t(template_id)];
    }
};

}  // namespace render
