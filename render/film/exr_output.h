// Pipeline role: render stage 4: a FrameImage written to disk (multi-channel EXR, PNG
// preview, contact sheet).
// Frame output: one multi-channel EXR per frame for compositing (beauty, data
// passes, Cryptomatte), an sRGB PNG preview, and a contact sheet for a batch.
// Every file is written atomically (temp file in the same folder + rename).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "integrator/frame_image.h"

namespace render {

struct ExrOptions {
    /// "zip" (lossless, default) or "dwaa" (lossy for R,G,B only; data passes and
    /// Cryptomatte keep exact values because DWA only compresses those names lossily).
    std::string compression = "zip";
    int dwa_level = 45;
    bool data_passes = true;  ///< Z, N, albedo, P, motion
    bool cryptomatte = true;
    int frame_offset = 0;  ///< the scene's start_frame: header frame = image frame + this
    double fps = 24;       ///< framesPerSecond (as a rational: 24000/1001 for 23.976)
    /// Written as the backlot/identity attribute: what the frame shows (plan and
    /// render settings), so a resume can tell a stale frame from a current one.
    std::string identity;
};

/// Layer names of the Cryptomatte passes.
constexpr const char* CRYPTO_INSTANCE_LAYER = "CryptoInstance";
constexpr const char* CRYPTO_TEMPLATE_LAYER = "CryptoTemplate";

/// Write `img` to `path` (.exr). Channels: R,G,B,A half; everything else float.
/// Header: worldToCamera/worldToNDC (OpenEXR's conventions), chromaticities
/// (Rec.709, D65), framesPerSecond, software ("Backlot VERSION"),
/// backlot/{frame,scene,seed,spp,render_seconds,identity,checksum},
/// cryptomatte/<key>/{name,hash,conversion,manifest}.
/// Motion is written twice: Blender's 4-channel `Vector` pass (X,Y = now − previous,
/// Z,W = next − now) and Nuke's forward.u/v (next − now), backward.u/v (previous − now),
/// all in pixels with y up.
/// Written atomically and durably (fsync before the rename). Throws synth::Error
/// Exit::cant_create / Exit::io naming `path` on failure (no file left behind).
void write_frame_exr(const std::filesystem::path& path, const FrameImage& img, const ExrOptions& options = {});

/// Cryptomatte manifest JSON {"name": "hex id", ...} for names.
std::string cryptomatte_manifest(const std::vector<std::string>& names);

/// sRGB 8-bit PNG of the beauty (clamped); RGBA when the frame has any
/// transparency (straight alpha, as PNG stores it), else RGB.
void write_preview_png(const std::filesystem::path& path, const FrameImage& img);

/// Grid of previews (PNG, JPEG or EXR files) scaled to `thumb_width`
/// pixels wide, `columns` per row, into one PNG. Missing inputs are errors.
void write_contact_sheet(const std::filesystem::path& path, const std::vector<std::filesystem::path>& images,
                         int columns = 4, int thumb_width = 320);

/// framesPerSecond as a rational: whole rates exactly, NTSC rates (23.976,
/// 29.97, 59.94) as N*1000/1001, others to 1/1000.
std::pair<int, int> fps_rational(double fps);

/// Linear to sRGB transfer in [0,1].
float linear_to_srgb(float x);

}  // namespace render
