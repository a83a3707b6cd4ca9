// Pipeline role: the render driver: decides which frames a process renders and runs
// render stages 2 to 4 for each.
// Frame-batch driver: which frames a process renders (ranges, farm chunks,
// resume), and the per-frame loop writing EXR + PNG preview + contact sheet.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "film/exr_output.h"
#include "integrator/path_tracer.h"

namespace render {

/// "12", "1-100", "1-100x2" (step), or a comma list of those: "1-10,20,30-40x5".
/// Sorted, duplicates removed. Throws synth::Error (Exit::usage) on bad syntax.
std::vector<int> parse_frame_range(const std::string& text);

/// Chunk k of n (1-based) of `frames`: contiguous, sizes differing by at most one,
/// so the chunks of 1..n cover every frame exactly once. Throws Exit::usage.
std::vector<int> chunk_frames(const std::vector<int>& frames, int k, int n);
/// Parse "K/N".
std::pair<int, int> parse_chunk(const std::string& text);

struct BatchOutput {
    /// <prefix>.####.exr, numbered frame + exr.frame_offset (the scene's start_frame)
    std::filesystem::path frames_dir = "frames";
    std::filesystem::path preview_dir = "preview";  ///< <prefix>.####.png ("" = none)
    std::string prefix = "scene";
    int pad = 4;
    ExrOptions exr;
    bool skip_existing = false;           ///< keep complete, current frames (resume)
    std::filesystem::path contact_sheet;  ///< PNG of this batch's previews ("" = none)
    /// What the meshes' evaluate callbacks show (the plan), for frame_identity.
    std::string plan_identity;
    /// Frame claims (flock files); "" = <frames_dir>/../.locks.
    std::filesystem::path lock_dir;
};

std::filesystem::path frame_exr_path(const BatchOutput& out, int frame);
std::filesystem::path frame_png_path(const BatchOutput& out, int frame);

/// A frame counts as done when its EXR exists, has the expected size, every
/// byte matches the checksum in its header and, unless `identity` is "", its
/// identity attribute is `identity` (else it is stale). A 0-byte, truncated,
/// damaged, foreign or unreadable file is missing.
bool frame_is_complete(const std::filesystem::path& exr, int width, int height, const std::string& identity = "");

/// Hex digest of everything a frame's pixels and channels depend on: the plan
/// (`plan_identity`, which must cover meshes driven by callbacks), the render
/// scene's materials, textures, camera, lights and static meshes, and the
/// settings and EXR options that change output (not threads or tiles).
std::string frame_identity(const RenderScene& scene, const RenderSettings& settings, const ExrOptions& exr,
                           const std::string& plan_identity);

/// The lock file that claims `frame` while a process renders it.
std::filesystem::path frame_lock_path(const BatchOutput& out, int frame);

struct BatchResult {
    std::vector<int> rendered, skipped;
    double seconds = 0;
};

/// Render `frames` in order with one FrameRenderer (BVH buffers reused), writing
/// each frame atomically before the next starts. Processes sharing an output
/// folder (farm chunks, a repeated command) claim each frame with a lock: a
/// frame another process is rendering is waited for at the end and kept when it
/// comes out complete and current. Temp files of dead processes are removed.
BatchResult render_batch(const RenderScene& scene, const std::vector<int>& frames, const RenderSettings& settings,
                         const BatchOutput& out);

}  // namespace render
