// PNG writer and reader for synth's diagnostic pictures and report strips,
// on libpng (the renderer's codec too) and zlib's checksums.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace synth {

/// An 8-bit RGB image, row-major from the top, 3 bytes per pixel.
struct RgbImage {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;  ///< height by width by 3

    RgbImage() = default;
    RgbImage(int w, int h, uint8_t fill = 0) : width(w), height(h), rgb(size_t(w) * h * 3, fill) {}
    uint8_t* at(int x, int y) { return rgb.data() + (size_t(y) * width + x) * 3; }
    const uint8_t* at(int x, int y) const { return rgb.data() + (size_t(y) * width + x) * 3; }
};

/// CRC-32 (ISO 3309, as PNG chunks use) and Adler-32 (zlib) of a byte range.
uint32_t crc32(const uint8_t* data, size_t size, uint32_t crc = 0);
uint32_t adler32(const uint8_t* data, size_t size);

/// The PNG file bytes of an 8-bit RGB image (libpng).
std::string encode_png(const RgbImage& image);

/// Decode any valid PNG (grey, palette, 16-bit, interlaced: libpng converts) to
/// 8-bit RGB; alpha is dropped. Exit::data naming `name` on corruption or over
/// 2^28 pixels.
RgbImage decode_png(const std::string& bytes, const std::string& name = "png");
RgbImage read_png(const std::filesystem::path& path);

/// encode_png, written atomically (Exit::cant_create on failure).
void write_png(const std::filesystem::path& path, const RgbImage& image);

}  // namespace synth
