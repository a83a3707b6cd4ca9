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
    bool skip_existing = false;  ///< keep complete frames (resume)
    std::filesystem::path contact_sheet;  ///< PNG of this batch's previews ("" = none)
};

std::filesystem::path frame_exr_path(const BatchOutput& out, int frame);
std::filesystem::path frame_png_path(const BatchOutput& out, int frame);

/// A frame counts as done when its EXR exists, its header reads with the
/// expected size and every scanline block is present; a 0-byte, truncated or
/// unreadable file is missing.
bool frame_is_complete(const std::filesystem::path& exr, int width, int height);

struct BatchResult {
    std::vector<int> rendered, skipped;
    double seconds = 0;
};

/// Render `frames` in order with one FrameRenderer (BVH buffers reused), writing
/// each frame atomically before the next starts.
BatchResult render_batch(const RenderScene& scene, const std::vector<int>& frames,
                         const RenderSettings& settings, const BatchOutput& out);

}  // namespace render
