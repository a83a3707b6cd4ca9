// Pipeline role: stage 4, the hand-off to rendering: what a farm node reads instead of
// the scene's sources (templates, and each frame's playback of the plan).
// What the renderer needs of a synthesized scene, written next to its plan so
// that a farm node renders from OUT alone, never reading the scene's sources:
//   OUT/template_bank.bin  per template: rest topology, corner UVs, the local
//                          frames the plan's pieces index (the in-place motion
//                          of dynamic templates), group loops and seam weights
//   OUT/render_scene.bin   instances (placement, names), looks (materials and
//                          encoded textures), camera, lights and settings, the
//                          plan key and bank checksum it belongs to, and stamps
//                          of the scene file and sources (staleness)
// Both are versioned little-endian binaries ending in a checksum, written
// atomically (temp + rename). The environment map, when any, is copied beside them.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/pipeline.h"

namespace synth {

/// A coarser level of a template (synth/lod): triangles over the template's
/// own vertices, so its frames animate it by indexing.
struct BankLod {
    std::vector<std::array<int32_t, 3>> triangles;
    std::vector<float> corner_uvs;  ///< T by 3 by 2 when the template has UVs
    float error = 0;                ///< local units, over every frame (lod/lod.h)
};

struct BankTemplate {
    std::string name;
    int32_t num_vertices = 0, num_frames = 0, num_groups = 1;
    std::vector<std::array<int32_t, 3>> triangles;
    std::vector<float> corner_uvs;  ///< T by 3 by 2, or empty
    std::vector<float> frames;      ///< F by N by 3 local positions
    std::vector<uint8_t> loops;     ///< per group
    std::vector<int32_t> seam_offsets, seam_groups;
    std::vector<float> seam_weights;
    std::vector<BankLod> lods;  ///< coarser and coarser, errors non-decreasing (may be empty)
};

struct TemplateBank {
    std::vector<BankTemplate> templates;
    uint64_t checksum = 0;  ///< of the encoded bank (set by encode/read)
};

/// A template's look: what the bridge turns into a material (and texture).
struct TemplateLook {
    std::string name;
    std::string where;                   ///< its scene-file location, for warnings
    Material material;                   ///< material.texture is not read: see texture_bytes
    std::vector<uint8_t> texture_bytes;  ///< encoded PNG/JPEG (scene texture, else the source's), or empty
    std::string texture_name;
};

/// A file the scene was prepared from, as it was then.
struct FileStamp {
    std::string path;
    uint64_t size = 0;
    int64_t mtime_ns = 0;
    bool operator==(const FileStamp&) const = default;
};

struct RenderSceneFile {
    /// 2: background, ground, budget caps, start_frame and fps. 3: [render] lod.
    static constexpr uint32_t VERSION = 3;
    std::string plan_key;        ///< Plan::scene_hash of the plan it was written with
    uint64_t bank_checksum = 0;  ///< TemplateBank::checksum it goes with
    int32_t method = 0;          ///< SynthMethod
    FileStamp scene_file;
    std::vector<FileStamp> sources;  ///< path sources (samples have none)
    std::string name;
    uint64_t seed = 0;
    int32_t frames = 0;
    int32_t start_frame = 0;  ///< [scene] start_frame: file and header numbers
    double fps = 24.0;
    std::vector<TemplateLook> looks;  ///< per template
    std::vector<Instance> instances;
    std::vector<std::string> instance_names;
    CameraDesc camera;
    RenderDesc render;  ///< render.environment: a file beside render_scene.bin (name only), or empty
};

inline std::filesystem::path render_scene_path(const std::filesystem::path& out) { return out / "render_scene.bin"; }
inline std::filesystem::path template_bank_path(const std::filesystem::path& out) { return out / "template_bank.bin"; }

/// Everything rendering needs of a prepared scene and its plan's evaluator.
TemplateBank make_template_bank(const PreparedScene& scene, const PlanEvaluator& eval);
RenderSceneFile make_render_scene_file(const PreparedScene& scene, const Plan& plan, const TemplateBank& bank);

/// Write both into scene.out_dir (atomically; the environment map copied beside).
void write_render_files(const PreparedScene& scene, const Plan& plan);

std::string encode_template_bank(const TemplateBank& bank);
TemplateBank decode_template_bank(const std::string& bytes, const std::string& name);
std::string encode_render_scene(const RenderSceneFile& rs);
RenderSceneFile decode_render_scene(const std::string& bytes, const std::string& name);
/// Throw Exit::no_input (missing), Exit::data (corrupt, wrong version).
TemplateBank read_template_bank(const std::filesystem::path& path);
RenderSceneFile read_render_scene(const std::filesystem::path& path);

/// The stamp of a file now (size 0, mtime 0 when it cannot be read).
FileStamp stamp_file(const std::filesystem::path& path);

/// The evaluator's view of the bank's templates (pointing into `bank`).
std::vector<EvaluatorTemplate> evaluator_templates(const TemplateBank& bank);

/// Why the render files in `out` cannot stand for `scene_file` (with the
/// method given), or nullopt when they can: both readable, matching each
/// other and the plan on disk, the scene file unchanged, and every source that
/// is still there unchanged (a missing source is fine: a farm node has none).
struct RenderFiles {
    RenderSceneFile scene;
    TemplateBank bank;
    Plan plan;
};
std::optional<RenderFiles> fresh_render_files(const std::filesystem::path& scene_file, const std::filesystem::path& out,
                                              SynthMethod method, std::string* why_not = nullptr);

}  // namespace synth
