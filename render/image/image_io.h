// Pipeline role: the renderer's image files: reads textures and environment maps
// (render stage 1) and checks and seals the frame EXRs (stage 4).
// Reading and writing the image files the renderer needs, with libpng,
// libjpeg and OpenEXR directly (see CMakeLists.txt for why not OIIO).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace render {

/// 8-bit RGB, row 0 at the top.
struct Rgb8Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;  ///< height by width by 3
};

/// Linear float RGB, row 0 at the top.
struct RgbfImage {
    int width = 0, height = 0;
    std::vector<float> rgb;  ///< height by width by 3
};

/// PNG file bytes of an 8-bit RGB image (zlib-compressed).
std::vector<uint8_t> encode_png(const Rgb8Image& image);
/// encode_png written atomically. Throws synth::Error (Exit::cant_create / io).
void write_png_file(const std::filesystem::path& path, const Rgb8Image& image);

/// An 8-bit RGBA PNG (straight alpha, 4 bytes per pixel, row 0 at the top),
/// written atomically. Throws synth::Error (Exit::internal / cant_create / io).
void write_png_rgba_file(const std::filesystem::path& path, int width, int height, const std::vector<uint8_t>& rgba);

/// Decode PNG or JPEG bytes (type from the first bytes) to 8-bit RGB: grey
/// is expanded, alpha dropped, 16-bit reduced. Images with a side over
/// `max_side` are refused. Throws synth::Error (Exit::data) naming `what`.
Rgb8Image decode_png_or_jpeg(const uint8_t* bytes, size_t size, const std::string& what, int max_side = 16384);
/// "png", "jpeg" or "" from the first bytes.
const char* sniff_image_type(const uint8_t* bytes, size_t size);

/// R, G, B (or Y) of a scanline or tiled EXR as float; deep and multi-part
/// files and images over `max_pixels` are refused. Missing channels read 0
/// (a Y-only file fills all three). Throws synth::Error (no_input / data).
RgbfImage read_exr_rgb(const std::filesystem::path& path, int64_t max_pixels);

/// Frame files carry a checksum of their own bytes (the 16 hex digits of
/// synth::Hasher over the whole file, this value read as "000...0") and the
/// identity of what they show (plan and render settings, see render/batch).
constexpr const char* EXR_CHECKSUM_ATTRIBUTE = "backlot/checksum";
constexpr const char* EXR_IDENTITY_ATTRIBUTE = "backlot/identity";
constexpr size_t EXR_CHECKSUM_DIGITS = 16;

/// EXR file bytes written with EXR_CHECKSUM_ATTRIBUTE = 16 '0's: writes their
/// checksum into that value. Throws Exit::internal when there is no placeholder.
void seal_exr_checksum(std::string& bytes);

/// "" when `path` is a complete frame: a flat EXR of that size whose every byte
/// matches its checksum and, unless `identity` is "", whose identity attribute
/// is `identity`. Else why not ("missing", "truncated", "corrupt (checksum
/// mismatch)", "stale (...)", ...), for messages.
std::string exr_frame_problem(const std::filesystem::path& path, int width, int height,
                              const std::string& identity = "");
/// exr_frame_problem(...) is "".
bool exr_is_complete(const std::filesystem::path& path, int width, int height, const std::string& identity = "");

}  // namespace render
