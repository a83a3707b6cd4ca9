#include "analysis/png.h"

#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>

#include "base/error.h"
#include "base/file_util.h"

namespace synth {

// The checksums are zlib's: the same CRC-32 PNG chunks carry, and deflate's Adler-32.
uint32_t crc32(const uint8_t* data, size_t size, uint32_t crc) {
    uLong c = crc;
    while (size > 0) {  // zlib takes uInt lengths
        const uInt n = uInt(std::min<size_t>(size, 1u << 30));
        c = ::crc32(c, data, n);
        data += n, size -= n;
    }
    return uint32_t(c);
}

uint32_t adler32(const uint8_t* data, size_t size) {
    uLong a = ::adler32(0L, Z_NULL, 0);
    while (size > 0) {
        const uInt n = uInt(std::min<size_t>(size, 1u << 30));
        a = ::adler32(a, data, n);
        data += n, size -= n;
    }
    return uint32_t(a);
}

std::string encode_png(const RgbImage& img) {
    BL_CHECK(img.width > 0 && img.height > 0 && img.rgb.size() == size_t(img.width) * img.height * 3);
    png_image pi;
    std::memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    pi.width = png_uint_32(img.width);
    pi.height = png_uint_32(img.height);
    pi.format = PNG_FORMAT_RGB;
    const png_int_32 stride = png_int_32(img.width) * 3;
    png_alloc_size_t size = 0;
    // First call sizes the buffer, second fills it.
    if (!png_image_write_to_memory(&pi, nullptr, &size, 0, img.rgb.data(), stride, nullptr))
        fail(Exit::internal, FileLoc{}, "PNG encoding failed: ", pi.message);
    std::string out(size, '\0');
    if (!png_image_write_to_memory(&pi, out.data(), &size, 0, img.rgb.data(), stride, nullptr))
        fail(Exit::internal, FileLoc{}, "PNG encoding failed: ", pi.message);
    out.resize(size);
    return out;
}

RgbImage decode_png(const std::string& bytes, const std::string& name) {
    const FileLoc loc{name};
    png_image pi;
    std::memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&pi, bytes.data(), bytes.size()))
        fail(Exit::data, loc, "not a readable PNG: ", pi.message);
    if (pi.width == 0 || pi.height == 0 || uint64_t(pi.width) * pi.height > (uint64_t(1) << 28)) {
        png_image_free(&pi);
        fail(Exit::data, loc, "not a readable PNG: image size ", pi.width, "x", pi.height, " out of range");
    }
    // RGBA, then alpha dropped: colour values stay as stored, not composited.
    pi.format = PNG_FORMAT_RGBA;
    std::vector<uint8_t> rgba(size_t(pi.width) * pi.height * 4);
    if (!png_image_finish_read(&pi, nullptr, rgba.data(), png_int_32(pi.width) * 4, nullptr))
        fail(Exit::data, loc, "not a readable PNG: ", pi.message);
    RgbImage img{int(pi.width), int(pi.height)};
    for (size_t i = 0, n = size_t(img.width) * img.height; i < n; ++i)
        for (int c = 0; c < 3; ++c) img.rgb[i * 3 + c] = rgba[i * 4 + c];
    return img;
}

RgbImage read_png(const std::filesystem::path& path) {
    std::vector<uint8_t> b = read_file_bytes(path, uint64_t(1) << 30);
    return decode_png(std::string(b.begin(), b.end()), path.string());
}

void write_png(const std::filesystem::path& path, const RgbImage& image) { write_file_atomic(path, encode_png(image)); }

}  // namespace synth
