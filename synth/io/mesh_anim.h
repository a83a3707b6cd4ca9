// Pipeline role: stage 0, input: every SOURCE form is read into a MeshAnimation here,
// and every later stage (analysis, synthesis, render bank) starts from one.
// MeshAnimation: a deforming triangle mesh with fixed connectivity, the source
// of everything Backlot does, plus the readers and writers for every SOURCE
// form of the command-line contract.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace synth {

using Vec3f = std::array<float, 3>;

/// A deforming mesh: N vertices, T triangles, F frames.
struct MeshAnimation {
    int num_vertices = 0;  ///< N
    int num_frames = 0;    ///< F
    float fps = 24.0f;

    /// T by 3 vertex indices (counter-clockwise), identical in every frame.
    std::vector<std::array<int32_t, 3>> triangles;
    /// F by N by 3 positions, frame-major: positions[(f*N + v)*3 + axis].
    std::vector<float> positions;
    /// Optional T by 3 by 2 texture coordinates per triangle corner (empty = none);
    /// per corner so that UV seams survive welding.
    std::vector<float> corner_uvs;
    /// Optional per-frame metadata arrow (F entries, |arrow| <= 1; empty = none).
    std::vector<Vec3f> metadata;

    /// Named objects of the source (OBJ "o"/"g", glTF primitives), as vertex ranges
    /// [begin, end) in this mesh; may be empty. Connected components are computed,
    /// not taken from here.
    struct Part {
        std::string name;
        int32_t vertex_begin = 0, vertex_end = 0;
    };
    std::vector<Part> parts;

    /// When vertices were welded by position: for each vertex as stored in the
    /// file, its index here. Empty when no welding happened.
    std::vector<int32_t> vertex_of_stored;

    /// Optional base-colour image (encoded PNG/JPEG bytes, from glTF) for the renderer.
    std::vector<uint8_t> texture_bytes;
    std::string texture_mime;

    /// Where it came from (for messages) and its content hash (for caches).
    std::string source_name;

    int num_triangles() const { return static_cast<int>(triangles.size()); }
    bool has_metadata() const { return !metadata.empty(); }
    bool has_uvs() const { return !corner_uvs.empty(); }
    const float* frame(int f) const { return positions.data() + size_t(f) * num_vertices * 3; }
    float* frame(int f) { return positions.data() + size_t(f) * num_vertices * 3; }
    Vec3f vertex(int f, int v) const {
        const float* p = frame(f) + size_t(v) * 3;
        return {p[0], p[1], p[2]};
    }
    /// Axis-aligned bounds over all frames: {min, max}.
    std::array<Vec3f, 2> bounds() const;
    /// Content hash of topology, positions, uvs, metadata and fps (16 hex digits).
    std::string content_hash() const;
    /// Throws Exit::data (naming source_name) unless sizes agree, indices are in
    /// range, triangles are non-degenerate in index, and every value is finite.
    void validate() const;
};

/// How to read a SOURCE.
struct LoadOptions {
    /// Explicit cache file for a rest OBJ (--cache x.mdd / x.pc2); empty = look beside it.
    std::filesystem::path cache;
    /// Bake glTF animations at this rate instead of the key times (0 = key times).
    float fps = 0.0f;
    /// Weld vertices split at UV seams (same position in every frame) into one.
    bool weld = true;
    /// Read the "<stem>.meta.csv" sidecar when present.
    bool read_metadata = true;
};

/// Load any SOURCE form of the contract (see DESIGN.md): rest OBJ + PC2 beside
/// it or LoadOptions::cache (PC2/MDD), numbered OBJ sequence (x.####.obj,
/// printf pattern, or folder), .gltf/.glb morph-target animation. Throws Error
/// with Exit::no_input / Exit::data and the file (and line for text) named.
MeshAnimation load_source(const std::string& source, const LoadOptions& options = {});

// ---- individual formats -----------------------------------------------------

/// Parse one OBJ file: positions, triangulated faces (fan), optional corner UVs,
/// "o"/"g" parts. Lines are reported 1-based in errors.
struct ObjMesh {
    std::vector<float> positions;  ///< N by 3
    std::vector<std::array<int32_t, 3>> triangles;
    std::vector<float> corner_uvs;  ///< T by 3 by 2, or empty
    std::vector<MeshAnimation::Part> parts;
    int polygons = 0;  ///< faces as written, before triangulation
    /// Non-fatal findings ("file:line: material library ... not found"), for the caller to print.
    std::vector<std::string> warnings;
};
ObjMesh read_obj(const std::filesystem::path& path);

/// PC2 point cache: F by N by 3 floats, plus its header's start frame and rate.
struct PointCache {
    int num_points = 0;
    int num_frames = 0;
    float start_frame = 0.0f;
    float sample_rate = 1.0f;  ///< frames between samples (PC2) — fps is derived by callers
    std::vector<float> positions;
};
PointCache read_pc2(const std::filesystem::path& path);
/// MDD (big-endian). `expected_points` (if > 0) resolves the extra-rest-frame variant.
PointCache read_mdd(const std::filesystem::path& path, int expected_points = 0);

/// glTF 2.0 (.gltf/.glb) with a morph-target weights animation.
MeshAnimation read_gltf(const std::filesystem::path& path, const LoadOptions& options);

/// Metadata sidecar "frame,x,y,z" (header line optional). Frames not listed are
/// interpolated (strength linearly, direction by slerp); returns F arrows.
std::vector<Vec3f> read_metadata_csv(const std::filesystem::path& path, int num_frames);
void write_metadata_csv(const std::filesystem::path& path, const std::vector<Vec3f>& arrows);

/// Interpolate two arrows: strength linearly, direction by slerp (t in [0,1]).
Vec3f interpolate_arrow(const Vec3f& a, const Vec3f& b, float t);
/// Arrows for frames 0..num_frames-1 from (frame, arrow) keys sorted by frame;
/// held constant before the first and after the last key.
std::vector<Vec3f> interpolate_arrow_keys(const std::vector<std::pair<int, Vec3f>>& keys, int num_frames);

/// Sidecar path for a source: "<dir>/<stem>.meta.csv".
std::filesystem::path metadata_path_for(const std::filesystem::path& source);

/// Numbered OBJ sequence: `pattern` is a printf pattern ("x_%03d.obj"), a hash
/// pattern ("x.####.obj"), or a folder of numbered .obj files. Frames must be
/// contiguous and share vertex count and faces.
MeshAnimation read_obj_sequence(const std::string& pattern);

/// Weld vertices that coincide in every frame (exact positions); fills vertex_of_stored.
void weld_by_position(MeshAnimation& anim);

// ---- writers (all atomic: temp file + rename) -------------------------------

/// Rest OBJ of frame `rest_frame` (with corner UVs if present).
void write_obj(const std::filesystem::path& path, const MeshAnimation& anim, int rest_frame = 0);
void write_pc2(const std::filesystem::path& path, const MeshAnimation& anim);
/// PREFIX.obj + PREFIX.pc2 (+ PREFIX.meta.csv when metadata is present).
void write_obj_pc2(const std::string& prefix, const MeshAnimation& anim);
/// One OBJ per frame: printf `pattern` such as "out/x.%04d.obj".
void write_obj_sequence(const std::string& pattern, const MeshAnimation& anim);

}  // namespace synth
