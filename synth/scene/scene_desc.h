// SceneDesc: the scene file (v1) as plain structs. Every entry keeps the FileLoc
// of its table so that later stages (synthesis, render) can point errors at the
// source. The reference of every key is synth/scene/SCENE_FILE.md.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "base/error.h"
#include "base/synth_method.h"

namespace synth {

using Vec2d = std::array<double, 2>;  ///< a point on the ground plane: (x, z), metres
using Vec3d = std::array<double, 3>;  ///< a point or arrow in space: (x, y, z), y up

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

/// One key of a force arrow: from `frame` on, the arrow (|arrow| <= 1) in world space.
struct ForceKey {
    FileLoc loc;
    int frame = 0;
    Vec3d arrow = {0, 0, 0};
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
    AnalysisDesc analysis;
    /// The source's per-frame arrow as keys (template-local; replaces a sidecar), or empty.
    std::vector<ForceKey> metadata_keys;
};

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

/// One camera key; fields not written take the [camera] base values.
struct CameraKey {
    FileLoc loc;
    int frame = 0;
    Vec3d position = {0, 0, 0};
    Vec3d look_at = {0, 0, 0};
    double fov_deg = 40.0;
};

struct CameraDesc {
    FileLoc loc;
    Vec3d position = {0, 6, -45};
    Vec3d look_at = {0, 1, 0};
    Vec3d up = {0, 1, 0};
    double fov_deg = 40.0;        ///< vertical field of view, (0, 180)
    double aperture = 0.0;        ///< lens diameter in metres; 0 = pinhole
    double focus_distance = 0.0;  ///< metres; 0 = |look_at - position|
    std::vector<CameraKey> keys;  ///< optional animation, frames strictly increasing
};

struct SunDesc {
    Vec3d direction = {0.3, 1.0, -0.5};  ///< towards the sun (normalised on read)
    double angular_diameter_deg = 0.53;
    double intensity = 3.0;
};

/// What camera rays that escape show: the sky as opaque content, or nothing (alpha 0).
enum class Background { sky, transparent };
/// The ground plane: rendered, a shadow catcher (only its shadowing, as the
/// `shadow` channel; out of RGB and A), or left out of the scene.
enum class GroundMode { visible, shadow_catcher, hidden };

struct RenderDesc {
    FileLoc loc;
    int width = 1280;
    int height = 720;
    int spp = 64;
    int max_depth = 8;
    /// Budget of the renderer's shared-geometry cache in MB (0 = a quarter of memory).
    int64_t geometry_cache_mb = 0;
    bool lod = false;  ///< levels of detail for shared instances (render only)
    SunDesc sun;
    std::filesystem::path environment;  ///< optional lat-long HDR/EXR (resolved), empty = sky colour
    FileLoc environment_loc;            ///< where `environment` is written
    double environment_intensity = 1.0;
    double exposure = 0.0;  ///< EV stops
    double shutter = 0.0;   ///< motion-blur shutter as a fraction of a frame, [0, 1]
    bool dwaa = false;      ///< lossy DWAA for beauty RGB (data channels stay lossless)
    double dwaa_level = 45.0;
    /// Budget caps of run / backlot-render (refused above unless --force):
    /// estimated peak memory (0 = this machine's physical memory) and rays.
    double max_memory_gb = 0.0;
    double max_rays = 1e15;
    Background background = Background::sky;
    GroundMode ground = GroundMode::visible;
};

struct SynthesisDesc {
    FileLoc loc;
    double alpha = 1.0;            ///< weight of the constraint cost (Eq. 2)
    double beta = 0.1;             ///< cost per transition (Eq. 2)
    int iterations = 16;           ///< replacement windows per group per 1,000 output frames
    int cost_window = 2;           ///< key `window`: k of the transition cost D (GraphOptions::window)
    int blend_frames = 0;          ///< B_max, longest transition blend (frames); 0 = 0.1 F
    double initial_section = 0.1;  ///< fraction of F scanned for the initial piece
    int overlap_run = 100;         ///< overlap (frames) with a neighbour that triggers a redo
    int overlap_piece = 100;       ///< only pieces at least this long are compared
    int min_piece = 8;             ///< frames a piece plays before the next transition
    double seam_band = 0.15;       ///< seam blend band, fraction of the bounding-box diagonal
    int beam = 16;                 ///< states kept per frame by the walk search
};

struct SceneDesc {
    std::filesystem::path file;    ///< the scene file as given
    std::filesystem::path folder;  ///< its folder, base for relative paths

    int version = 1;
    std::string name;
    int frames = 240;
    double fps = 24.0;
    uint64_t seed = 0;
    /// Number of the first frame in file names, --frames, scene keys and EXR
    /// headers (1001 in productions); internally frames still count from 0.
    int start_frame = 0;
    SynthMethod method = SynthMethod::layered;

    SynthesisDesc synthesis;
    std::vector<TemplateDesc> templates;
    std::vector<RegionDesc> regions;
    std::vector<ForceDesc> forces;
    std::vector<PathDesc> paths;
    CameraDesc camera;
    RenderDesc render;
    std::optional<std::filesystem::path> output_folder;  ///< [output] folder (resolved)

    /// Index of the template called `name`, or -1.
    int find_template(const std::string& name) const;
};

const char* to_string(SynthMethod m);
const char* to_string(TemplateKind k);

}  // namespace synth
