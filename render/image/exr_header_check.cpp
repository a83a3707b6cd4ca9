#include "image/exr_header_check.h"

#include <fstream>
#include <string_view>

namespace render {

namespace {

// The file, read forward, never past its end.
struct HeaderReader {
    std::ifstream in;
    uint64_t pos = 0, size = 0;

    uint64_t left() const { return size - pos; }
    bool bytes(void* out, uint64_t n) {
        if (n > left() || !in.read(static_cast<char*>(out), std::streamsize(n))) return false;
        pos += n;
        return true;
    }
    bool skip(uint64_t n) {
        if (n > left() || !in.seekg(std::streamoff(n), std::ios::cur)) return false;
        pos += n;
        return true;
    }
    bool u32(uint32_t& v) {
        uint8_t b[4];
        if (!bytes(b, 4)) return false;
        v = uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
        return true;
    }
    bool i32(int32_t& v) {
        uint32_t u;
        if (!u32(u)) return false;
        v = int32_t(u);
        return true;
    }
    /// A NUL-terminated name of at most 255 characters (OpenEXR's longest).
    bool name(std::string& s) {
        s.clear();
        for (char c; left() > 0 && in.get(c);) {
            ++pos;
            if (c == '\0') return true;
            if (s.size() == 255) return false;
            s += c;
        }
        return false;
    }
};

// Types whose values OpenEXR 3.1 reads with a fixed size, whatever the header
// declares: a declared size that differs puts its reading out of step.
int fixed_size(std::string_view type) {
    static constexpr std::pair<std::string_view, int> SIZES[] = {
        {"box2i", 16},
        {"box2f", 16},
        {"chromaticities", 32},
        {"compression", 1},
        {"deepImageState", 1},
        {"double", 8},
        {"envmap", 1},
        {"float", 4},
        {"int", 4},
        {"keycode", 28},
        {"lineOrder", 1},
        {"m33f", 36},
        {"m33d", 72},
        {"m44f", 64},
        {"m44d", 128},
        {"rational", 8},
        {"tiledesc", 9},
        {"timecode", 8},
        {"v2i", 8},
        {"v2f", 8},
        {"v2d", 16},
        {"v3i", 12},
        {"v3f", 12},
        {"v3d", 24},
    };
    for (const auto& [t, n] : SIZES)
        if (t == type) return n;
    return -1;
}

std::string size_text(int64_t w, int64_t h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

std::string exr_header_problem(const std::filesystem::path& path, int64_t max_pixels) {
    HeaderReader r;
    std::error_code ec;
    r.size = std::filesystem::file_size(path, ec);
    if (ec) return "cannot read its size";
    r.in.open(path, std::ios::binary);
    uint32_t magic = 0, version = 0;
    if (!r.u32(magic) || !r.u32(version)) return "the header is truncated";
    const std::string truncated = "the header is truncated";
    std::string attr, type;
    for (int count = 0;; ++count) {
        if (count > 10000) return "the header has over 10,000 attributes";
        if (!r.name(attr)) return "the header is truncated or has an attribute name over 255 characters";
        if (attr.empty()) return "";  // end of the header
        if (!r.name(type)) return "the header is truncated or has a type name over 255 characters";
        int32_t size = 0;
        if (!r.i32(size)) return truncated;
        const std::string what = "header attribute \"" + attr + "\" (" + type + ")";
        if (size < 0 || uint64_t(size) > r.left())
            return what + " claims " + std::to_string(size) + " bytes, more than the file holds";
        const uint64_t end = r.pos + uint64_t(size);
        if (const int fixed = fixed_size(type); fixed >= 0) {
            if (size != fixed)
                return what + " has " + std::to_string(size) + " bytes, its type has " + std::to_string(fixed);
            if (type == "box2i" && attr == "dataWindow") {
                int32_t b[4];
                for (int32_t& v : b)
                    if (!r.i32(v)) return truncated;
                const int64_t w = int64_t(b[2]) - b[0] + 1, h = int64_t(b[3]) - b[1] + 1;
                if (w <= 0 || h <= 0 || w > max_pixels || h > max_pixels || w * h > max_pixels)
                    return "EXR size " + size_text(w, h) + " is outside the allowed range";
            } else if (type == "tiledesc") {
                uint32_t tw = 0, th = 0;
                if (!r.u32(tw) || !r.u32(th)) return truncated;
                if (tw == 0 || th == 0 || tw > uint64_t(max_pixels) || th > uint64_t(max_pixels) ||
                    uint64_t(tw) * th > uint64_t(max_pixels))
                    return "EXR tile size " + size_text(tw, th) + " is outside the allowed range";
            }
        } else if (type == "chlist") {
            // OpenEXR reads channels up to an empty name, whatever the size says.
            std::string channel;
            for (;;) {
                if (r.pos >= end || !r.name(channel))
                    return what + " does not end within its " + std::to_string(size) + " bytes";
                if (channel.empty()) break;
                if (end - r.pos < 16 || !r.skip(16))
                    return what + " does not end within its " + std::to_string(size) + " bytes";
            }
            if (r.pos != end) return what + " ends before its " + std::to_string(size) + " bytes";
        } else if (type == "stringvector") {
            while (r.pos < end) {
                int32_t n = 0;
                if (end - r.pos < 4 || !r.i32(n) || n < 0 || uint64_t(n) > end - r.pos || !r.skip(uint64_t(n)))
                    return what + " holds a string that does not fit in it";
            }
        } else if (type == "floatvector") {
            if (size % 4 != 0) return what + " has " + std::to_string(size) + " bytes, not a whole number of floats";
        } else if (type == "preview") {
            uint32_t w = 0, h = 0;
            if (size < 8 || !r.u32(w) || !r.u32(h) || uint64_t(w) * h * 4 + 8 != uint64_t(size))
                return what + " does not hold its " + size_text(w, h) + " pixels";
        } else if (type == "idmanifest") {
            // OpenEXR 3.1 reads an ID manifest's value past its declared size (fuzz: the next
            // attribute then claimed 1.7 GB), so this walk can't follow it; an image used as a
            // texture has no use for one.
            return what + ": ID manifests are not accepted in images read by the renderer";
        }
        // Strings and unknown (opaque) types: the declared size, which fits.
        if (r.pos > end || !r.skip(end - r.pos)) return truncated;
    }
}

}  // namespace render
