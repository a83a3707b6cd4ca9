#include "image/image_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfStringAttribute.h>
#include <ImfTestFile.h>
#include <jpeglib.h>
#include <png.h>

#include <algorithm>
#include <csetjmp>
#include <cstring>
#include <fstream>
#include <memory>

#include "base/error.h"
#include "base/file_util.h"
#include "base/hash.h"
#include "image/exr_header_check.h"

namespace render {

using synth::Exit;
using synth::fail;
using synth::FileLoc;

std::vector<uint8_t> encode_png(const Rgb8Image& image) {
    png_image pi;
    std::memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    pi.width = png_uint_32(image.width);
    pi.height = png_uint_32(image.height);
    pi.format = PNG_FORMAT_RGB;
    png_alloc_size_t size = 0;
    const png_int_32 stride = png_int_32(image.width) * 3;
    if (!png_image_write_to_memory(&pi, nullptr, &size, 0, image.rgb.data(), stride, nullptr))
        fail(Exit::internal, FileLoc{}, "PNG encoding failed: ", pi.message);
    std::vector<uint8_t> out(size);
    if (!png_image_write_to_memory(&pi, out.data(), &size, 0, image.rgb.data(), stride, nullptr))
        fail(Exit::internal, FileLoc{}, "PNG encoding failed: ", pi.message);
    out.resize(size);
    return out;
}

void write_png_file(const std::filesystem::path& path, const Rgb8Image& image) {
    if (image.width <= 0 || image.height <= 0 || image.rgb.size() != size_t(image.width) * image.height * 3)
        fail(Exit::internal, FileLoc{path.string()}, "PNG image is empty or inconsistent");
    const std::vector<uint8_t> bytes = encode_png(image);
    synth::write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void write_png_rgba_file(const std::filesystem::path& path, int width, int height, const std::vector<uint8_t>& rgba) {
    if (width <= 0 || height <= 0 || rgba.size() != size_t(width) * height * 4)
        fail(Exit::internal, FileLoc{path.string()}, "PNG image is empty or inconsistent");
    png_image pi;
    std::memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    pi.width = png_uint_32(width);
    pi.height = png_uint_32(height);
    pi.format = PNG_FORMAT_RGBA;
    png_alloc_size_t size = 0;
    const png_int_32 stride = png_int_32(width) * 4;
    if (!png_image_write_to_memory(&pi, nullptr, &size, 0, rgba.data(), stride, nullptr))
        fail(Exit::internal, FileLoc{path.string()}, "PNG encoding failed: ", pi.message);
    std::vector<uint8_t> out(size);
    if (!png_image_write_to_memory(&pi, out.data(), &size, 0, rgba.data(), stride, nullptr))
        fail(Exit::internal, FileLoc{path.string()}, "PNG encoding failed: ", pi.message);
    synth::write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(out.data()), size));
}

const char* sniff_image_type(const uint8_t* b, size_t n) {
    if (n >= 8 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0) return "png";
    if (n >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "jpeg";
    return "";
}

namespace {

// libpng allocates a chunk's declared length before reading it (fuzz finding: a
// 332-byte PNG whose tEXt chunk claimed 1.7 GB took 1.6 GB and 12 s), so every
// chunk up to IEND must first fit in the bytes there are.
void check_png_chunks(const uint8_t* bytes, size_t size, const FileLoc& loc) {
    size_t at = 8;
    while (at < size) {
        if (size - at < 12) fail(Exit::data, loc, "cannot decode the PNG: truncated chunk at byte ", at);
        const uint32_t length =
            uint32_t(bytes[at]) << 24 | uint32_t(bytes[at + 1]) << 16 | uint32_t(bytes[at + 2]) << 8 | bytes[at + 3];
        const std::string type(reinterpret_cast<const char*>(bytes + at + 4), 4);
        if (length > size - at - 12)
            fail(Exit::data, loc, "cannot decode the PNG: chunk ", type, " at byte ", at, " claims ", length,
                 " bytes, more than the file holds");
        at += size_t(length) + 12;
        if (type == "IEND") return;
    }
    fail(Exit::data, loc, "cannot decode the PNG: no IEND chunk");
}

Rgb8Image decode_png(const uint8_t* bytes, size_t size, const FileLoc& loc, int max_side) {
    check_png_chunks(bytes, size, loc);
    png_image pi;
    std::memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&pi, bytes, size))
        fail(Exit::data, loc, "cannot decode the PNG: ", pi.message);
    if (pi.width == 0 || pi.height == 0 || pi.width > png_uint_32(max_side) || pi.height > png_uint_32(max_side)) {
        png_image_free(&pi);
        fail(Exit::data, loc, "PNG size ", pi.width, "x", pi.height, " is outside the allowed range");
    }
    pi.format = PNG_FORMAT_RGB;
    Rgb8Image img;
    img.width = int(pi.width), img.height = int(pi.height);
    img.rgb.resize(size_t(img.width) * img.height * 3);
    // Alpha is composed on black only if present; textures ignore alpha anyway.
    if (!png_image_finish_read(&pi, nullptr, img.rgb.data(), png_int_32(img.width) * 3, nullptr))
        fail(Exit::data, loc, "cannot decode the PNG: ", pi.message);
    return img;
}

struct JpegError {
    jpeg_error_mgr mgr;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

void jpeg_error_exit(j_common_ptr cinfo) {
    auto* e = reinterpret_cast<JpegError*>(cinfo->err);
    (*cinfo->err->format_message)(cinfo, e->message);
    std::longjmp(e->jump, 1);
}

// No C++ objects with destructors live between setjmp and longjmp here.
bool decode_jpeg_raw(const uint8_t* bytes, size_t size, int max_side, Rgb8Image& img, char* message) {
    jpeg_decompress_struct cinfo;
    JpegError err;
    cinfo.err = jpeg_std_error(&err.mgr);
    err.mgr.error_exit = jpeg_error_exit;
    std::strcpy(err.message, "unknown error");
    if (setjmp(err.jump)) {
        jpeg_destroy_decompress(&cinfo);
        std::strcpy(message, err.message);
        return false;
    }
    jpeg_create_decompress(&cinfo);
    jpeg_mem_src(&cinfo, bytes, static_cast<unsigned long>(size));
    jpeg_read_header(&cinfo, TRUE);
    if (cinfo.image_width == 0 || cinfo.image_height == 0 || cinfo.image_width > JDIMENSION(max_side) ||
        cinfo.image_height > JDIMENSION(max_side)) {
        jpeg_destroy_decompress(&cinfo);
        std::strcpy(message, "image size is outside the allowed range");
        return false;
    }
    cinfo.out_color_space = JCS_RGB;
    jpeg_start_decompress(&cinfo);
    img.width = int(cinfo.output_width), img.height = int(cinfo.output_height);
    img.rgb.resize(size_t(img.width) * img.height * 3);
    while (cinfo.output_scanline < cinfo.output_height) {
        JSAMPROW row = img.rgb.data() + size_t(cinfo.output_scanline) * img.width * 3;
        jpeg_read_scanlines(&cinfo, &row, 1);
    }
    jpeg_finish_decompress(&cinfo);
    jpeg_destroy_decompress(&cinfo);
    return true;
}

}  // namespace

Rgb8Image decode_png_or_jpeg(const uint8_t* bytes, size_t size, const std::string& what, int max_side) {
    FileLoc loc{what};
    const std::string type = sniff_image_type(bytes, size);
    if (type == "png") return decode_png(bytes, size, loc, max_side);
    if (type != "jpeg") fail(Exit::data, loc, "image is neither PNG nor JPEG");
    Rgb8Image img;
    char message[JMSG_LENGTH_MAX + 64];
    if (!decode_jpeg_raw(bytes, size, max_side, img, message))
        fail(Exit::data, loc, "cannot decode the JPEG: ", message);
    return img;
}

RgbfImage read_exr_rgb(const std::filesystem::path& path, int64_t max_pixels) {
    FileLoc loc{path.string()};
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) fail(Exit::no_input, loc, "image not found");
    bool tiled = false, deep = false, multipart = false;
    if (!Imf::isOpenExrFile(path.c_str(), tiled, deep, multipart)) fail(Exit::data, loc, "not an OpenEXR file");
    // Never read deep EXRs (CVE-2023-5841 in Debian's OpenEXR 3.1.5).
    if (deep) fail(Exit::data, loc, "deep EXR images are not accepted");
    if (multipart) fail(Exit::data, loc, "multi-part EXR images are not accepted");
    if (std::string why = exr_header_problem(path, max_pixels); !why.empty()) fail(Exit::data, loc, why);
    try {
        Imf::InputFile in(path.c_str());
        const Imath::Box2i dw = in.header().dataWindow();
        const int64_t w = int64_t(dw.max.x) - dw.min.x + 1, h = int64_t(dw.max.y) - dw.min.y + 1;
        if (w <= 0 || h <= 0 || w * h > max_pixels)
            fail(Exit::data, loc, "EXR size ", w, "x", h, " is outside the allowed range");
        RgbfImage img;
        img.width = int(w), img.height = int(h);
        img.rgb.assign(size_t(w * h) * 3, 0.0f);
        const Imf::ChannelList& ch = in.header().channels();
        const bool grey = !ch.findChannel("R") && ch.findChannel("Y");
        Imf::FrameBuffer fb;
        // The slice base is offset so that data-window pixel (min.x, min.y) lands at index 0.
        // In integers: a far-off window origin (fuzz: min.x near -2^31) overflows pointer arithmetic.
        const uintptr_t base = reinterpret_cast<uintptr_t>(img.rgb.data()) -
                               uintptr_t((int64_t(dw.min.x) + int64_t(dw.min.y) * w) * int64_t(3 * sizeof(float)));
        const char* names[3] = {"R", "G", "B"};
        for (int c = 0; c < 3; ++c)
            fb.insert(grey ? "Y" : names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(base + c * sizeof(float)),
                                                        3 * sizeof(float), size_t(w) * 3 * sizeof(float), 1, 1, 0.0));
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
        return img;
    } catch (const synth::Error&) {
        throw;
    } catch (const std::exception& e) {
        fail(Exit::data, loc, "cannot read the EXR: ", e.what());
    }
}

namespace {

// The checksum attribute as OpenEXR lays it out in the header: name, type
// name, value size (int32, little-endian), then the 16 hex digits.
std::string checksum_attribute_prefix() {
    std::string p = std::string(EXR_CHECKSUM_ATTRIBUTE) + '\0' + "string" + '\0';
    const char size_le[4] = {char(EXR_CHECKSUM_DIGITS), 0, 0, 0};
    return p + std::string(size_le, 4);
}

const std::string PLACEHOLDER(EXR_CHECKSUM_DIGITS, '0');

// Offset of the checksum value in the file, or npos. The header comes first,
// so the first match is the attribute, never pixel data.
size_t find_checksum_value(std::istream& in, const std::string& prefix) {
    std::string window;
    char buf[1 << 16];
    size_t consumed = 0;  // bytes of the file before `window`
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
        window.append(buf, size_t(in.gcount()));
        const size_t at = window.find(prefix);
        if (at != std::string::npos) return consumed + at + prefix.size();
        const size_t keep = std::min(window.size(), prefix.size() - 1);
        consumed += window.size() - keep;
        window.erase(0, window.size() - keep);
        if (consumed > (size_t(1) << 30)) break;  // no header is this large
    }
    return std::string::npos;
}

}  // namespace

void seal_exr_checksum(std::string& bytes) {
    const std::string prefix = checksum_attribute_prefix();
    const size_t at = bytes.find(prefix);
    if (at == std::string::npos || bytes.compare(at + prefix.size(), PLACEHOLDER.size(), PLACEHOLDER) != 0)
        fail(Exit::internal, FileLoc{}, "EXR bytes have no checksum placeholder");
    const std::string digest = synth::Hasher().add(bytes).hex();
    bytes.replace(at + prefix.size(), digest.size(), digest);
}

std::string exr_frame_problem(const std::filesystem::path& path, int width, int height, const std::string& identity) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return "missing";
    const uint64_t size = std::filesystem::file_size(path, ec);
    if (ec || size == 0) return "empty";
    std::string stored;
    try {
        bool tiled = false, deep = false, multipart = false;
        if (!Imf::isOpenExrFile(path.c_str(), tiled, deep, multipart) || deep || multipart)
            return "not a flat OpenEXR file";
        if (!exr_header_problem(path, std::max(int64_t(width) * height, int64_t(1) << 28)).empty()) return "unreadable";
        Imf::InputFile in(path.c_str());
        const Imath::Box2i dw = in.header().dataWindow();
        if (int64_t(dw.max.x) - dw.min.x + 1 != width || int64_t(dw.max.y) - dw.min.y + 1 != height)
            return "of another size";
        const auto* sum = in.header().findTypedAttribute<Imf::StringAttribute>(EXR_CHECKSUM_ATTRIBUTE);
        if (!sum || sum->value().size() != EXR_CHECKSUM_DIGITS) return "without a checksum (an older or foreign file)";
        stored = sum->value();
        const auto* id = in.header().findTypedAttribute<Imf::StringAttribute>(EXR_IDENTITY_ATTRIBUTE);
        if (!identity.empty() && (!id || id->value() != identity))
            return "stale (rendered from another plan or other render settings)";
        if (!in.isComplete()) return "truncated";
    } catch (const std::exception&) {
        return "unreadable";
    }
    // Every byte counts: the hash of the file, its checksum value read as the placeholder.
    std::ifstream in(path, std::ios::binary);
    const std::string prefix = checksum_attribute_prefix();
    const size_t at = find_checksum_value(in, prefix);
    if (at == std::string::npos) return "without a checksum (an older or foreign file)";
    in.clear();
    in.seekg(0);
    synth::Hasher h;
    std::vector<char> buf(1 << 20);
    uint64_t offset = 0;
    while (in.read(buf.data(), std::streamsize(buf.size())) || in.gcount() > 0) {
        const size_t n = size_t(in.gcount());
        // Overwrite the part of the checksum value inside this block with the placeholder.
        for (size_t k = 0; k < EXR_CHECKSUM_DIGITS; ++k) {
            const uint64_t pos = at + k;
            if (pos >= offset && pos < offset + n) buf[size_t(pos - offset)] = '0';
        }
        h.add(buf.data(), n);
        offset += n;
    }
    if (offset != size) return "unreadable";
    if (h.hex() != stored) return "corrupt (checksum mismatch)";
    return "";
}

bool exr_is_complete(const std::filesystem::path& path, int width, int height, const std::string& identity) {
    return exr_frame_problem(path, width, height, identity).empty();
}

}  // namespace render
