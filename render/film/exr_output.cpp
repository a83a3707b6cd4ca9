#include "film/exr_output.h"

#include <ImfChannelList.h>
#include <ImfCompressionAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfMatrixAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStdIO.h>
#include <ImfStringAttribute.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/file_safety.h"
#include "base/file_util.h"
#include "base/version.h"
#include "image/image_io.h"
#include "util/murmur3.h"

namespace render {

using synth::Exit;
using synth::fail;
using synth::FileLoc;

namespace {

struct Channel {
    std::string name;
    const std::vector<float>* data;
    int stride, offset;
    bool half;
    float scale = 1;  ///< written value = scale * stored value (axis flips of the motion passes)
};

std::vector<Channel> channels_of(const FrameImage& img, const ExrOptions& o) {
    std::vector<Channel> ch;
    const char* rgba[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) ch.push_back({rgba[c], &img.rgba, 4, c, true});
    if (o.data_passes) {
        ch.push_back({"Z", &img.depth, 1, 0, false});
        const char* xyz[3] = {"X", "Y", "Z"};
        const char* rgb[3] = {"R", "G", "B"};
        for (int c = 0; c < 3; ++c) ch.push_back({std::string("N.") + xyz[c], &img.normal, 3, c, false});
        for (int c = 0; c < 3; ++c) ch.push_back({std::string("albedo.") + rgb[c], &img.albedo, 3, c, false});
        for (int c = 0; c < 3; ++c) ch.push_back({std::string("P.") + xyz[c], &img.position, 3, c, false});
        // img.motion holds (prev - now, next - now) in image axes (y down); the
        // compositors want y up. Blender's Vector pass: X,Y = now - previous,
        // Z,W = next - now. Nuke: forward = next - now, backward = previous - now.
        if (img.motion.size() == img.pixels() * 4) {
            ch.push_back({"Vector.X", &img.motion, 4, 0, false, -1});
            ch.push_back({"Vector.Y", &img.motion, 4, 1, false, 1});
            ch.push_back({"Vector.Z", &img.motion, 4, 2, false, 1});
            ch.push_back({"Vector.W", &img.motion, 4, 3, false, -1});
            ch.push_back({"forward.u", &img.motion, 4, 2, false, 1});
            ch.push_back({"forward.v", &img.motion, 4, 3, false, -1});
            ch.push_back({"backward.u", &img.motion, 4, 0, false, 1});
            ch.push_back({"backward.v", &img.motion, 4, 1, false, -1});
        }
    }
    if (img.shadow.size() == img.pixels())
        ch.push_back({"shadow.A", &img.shadow, 1, 0, false});  // a matte: Blender and Nuke read layer "shadow"
    if (o.cryptomatte && img.crypto_ranks > 0) {
        const int stride = img.crypto_ranks * 2;
        const char* rgba_l[4] = {"r", "g", "b", "a"};
        for (const auto& [layer, data] : {std::pair{CRYPTO_INSTANCE_LAYER, &img.crypto_instance},
                                          std::pair{CRYPTO_TEMPLATE_LAYER, &img.crypto_template}}) {
            for (int l = 0; l < img.crypto_ranks / 2; ++l) {
                char idx[16];
                std::snprintf(idx, sizeof idx, "%02d", l);
                for (int c = 0; c < 4; ++c)
                    ch.push_back({std::string(layer) + idx + "." + rgba_l[c], data, stride, l * 4 + c, false});
            }
        }
    }
    return ch;
}

// OpenEXR matrices act on row vectors (p' = p M): transpose ours.
std::array<float, 16> exr_matrix(const Mat4& m) {
    std::array<float, 16> r;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) r[size_t(j * 4 + i)] = m.m[i * 4 + j];
    return r;
}

void ensure_parent(const std::filesystem::path& path) {
    std::error_code ec;
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
}

}  // namespace

std::string cryptomatte_manifest(const std::vector<std::string>& names) {
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    for (const auto& n : names) j[n] = hex8(cryptomatte_id(n));
    return j.dump();
}

void write_frame_exr(const std::filesystem::path& path, const FrameImage& img, const ExrOptions& options) {
    FileLoc loc{path.string()};
    if (img.width <= 0 || img.height <= 0 || img.rgba.size() != img.pixels() * 4)
        fail(Exit::internal, loc, "frame image is empty or inconsistent");
    if (options.compression != "zip" && options.compression != "dwaa")
        fail(Exit::usage, loc, "unknown EXR compression '", options.compression, "' (zip or dwaa)");
    const std::vector<Channel> ch = channels_of(img, options);

    Imf::Header header(img.width, img.height);
    header.compression() = options.compression == "dwaa" ? Imf::DWAA_COMPRESSION : Imf::ZIP_COMPRESSION;
    if (options.compression == "dwaa") header.dwaCompressionLevel() = float(options.dwa_level);
    for (const auto& c : ch) header.channels().insert(c.name, Imf::Channel(c.half ? Imf::HALF : Imf::FLOAT));
    auto m44 = [](const Mat4& m) {
        const std::array<float, 16> r = exr_matrix(m);
        return Imath::M44f(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], r[12], r[13],
                           r[14], r[15]);
    };
    Imf::addWorldToCamera(header, m44(img.world_to_camera));
    Imf::addWorldToNDC(header, m44(img.world_to_ndc));
    Imf::addChromaticities(header, Imf::Chromaticities());  // Rec.709 primaries, D65 white
    const auto [fps_num, fps_den] = fps_rational(options.fps);
    Imf::addFramesPerSecond(header, Imf::Rational(fps_num, unsigned(fps_den)));
    header.insert("software", Imf::StringAttribute(std::string("Backlot ") + synth::BACKLOT_VERSION));
    header.insert("backlot/frame", Imf::IntAttribute(img.frame + options.frame_offset));
    header.insert("backlot/scene", Imf::StringAttribute(img.scene_name));
    header.insert("backlot/seed", Imf::StringAttribute(std::to_string(img.seed)));
    header.insert("backlot/spp", Imf::IntAttribute(img.spp));
    header.insert("backlot/render_seconds", Imf::FloatAttribute(static_cast<float>(img.render_seconds)));
    header.insert("backlot/build_seconds", Imf::FloatAttribute(static_cast<float>(img.build_seconds)));
    header.insert(EXR_IDENTITY_ATTRIBUTE, Imf::StringAttribute(options.identity));
    header.insert(EXR_CHECKSUM_ATTRIBUTE, Imf::StringAttribute(std::string(EXR_CHECKSUM_DIGITS, '0')));
    if (options.cryptomatte && img.crypto_ranks > 0) {
        for (const auto& [layer, names] : {std::pair{CRYPTO_INSTANCE_LAYER, &img.instance_names},
                                           std::pair{CRYPTO_TEMPLATE_LAYER, &img.template_names}}) {
            std::string prefix = "cryptomatte/" + cryptomatte_key(layer) + "/";
            header.insert(prefix + "name", Imf::StringAttribute(layer));
            header.insert(prefix + "hash", Imf::StringAttribute("MurmurHash3_32"));
            header.insert(prefix + "conversion", Imf::StringAttribute("uint32_to_float32"));
            header.insert(prefix + "manifest", Imf::StringAttribute(cryptomatte_manifest(*names)));
        }
    }
    // Float slices read the frame's own arrays in place; half channels (R,G,B,A)
    // are converted here, since OpenEXR converts types only when reading.
    Imf::FrameBuffer fb;
    std::vector<std::vector<Imath::half>> halves;
    std::vector<std::vector<float>> scaled;
    halves.reserve(ch.size());  // slices point into these: no reallocation
    scaled.reserve(ch.size());
    for (const auto& c : ch) {
        const float* base = c.data->data() + c.offset;
        if (c.scale != 1) {
            std::vector<float> v(img.pixels());
            for (size_t i = 0; i < v.size(); ++i) v[i] = c.scale * base[i * size_t(c.stride)] + 0.0f;  // no -0
            scaled.push_back(std::move(v));
            fb.insert(c.name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(scaled.back().data()), sizeof(float),
                                         sizeof(float) * img.width));
        } else if (c.half) {
            std::vector<Imath::half> h(img.pixels());
            for (size_t i = 0; i < h.size(); ++i) h[i] = Imath::half(base[i * size_t(c.stride)]);
            halves.push_back(std::move(h));
            fb.insert(c.name, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.back().data()), sizeof(Imath::half),
                                         sizeof(Imath::half) * img.width));
        } else {
            fb.insert(c.name,
                      Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(base)),
                                 size_t(c.stride) * sizeof(float), size_t(c.stride) * img.width * sizeof(float)));
        }
    }
    // Encoded in memory, so the checksum of the finished bytes can go into the
    // header before anything reaches the disk (see exr_frame_problem).
    std::string bytes;
    try {
        Imf::StdOSStream stream;
        {
            Imf::OutputFile out(stream, header);
            out.setFrameBuffer(fb);
            out.writePixels(img.height);
        }
        bytes = stream.str();
    } catch (const std::bad_alloc&) {
        throw;
    } catch (const std::exception& e) {
        fail(Exit::internal, loc, "EXR encoding failed: ", e.what());
    }
    seal_exr_checksum(bytes);
    ensure_parent(path);
    synth::write_file_durable(path, bytes);
}

std::pair<int, int> fps_rational(double fps) {
    if (!(fps > 0) || fps > 1e6) return {24, 1};
    const double whole = std::round(fps);
    if (std::abs(fps - whole) < 1e-6) return {int(whole), 1};
    const double ntsc = std::round(fps * 1.001);
    if (std::abs(fps - ntsc * 1000 / 1001) < 1e-3 * fps / 24) return {int(ntsc) * 1000, 1001};
    return {int(std::lround(fps * 1000)), 1000};
}

float linear_to_srgb(float x) {
    if (!(x > 0)) return 0;
    if (x >= 1) return 1;
    return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

void write_preview_png(const std::filesystem::path& path, const FrameImage& img) {
    FileLoc loc{path.string()};
    if (img.rgba.size() != img.pixels() * 4) fail(Exit::internal, loc, "frame image is empty");
    bool transparent = false;
    for (size_t i = 0; i < img.pixels() && !transparent; ++i) transparent = img.rgba[i * 4 + 3] < 1.0f;
    ensure_parent(path);
    if (transparent) {
        // PNG stores straight alpha: un-premultiply before the sRGB transfer.
        std::vector<uint8_t> px(img.pixels() * 4);
        for (size_t i = 0; i < img.pixels(); ++i) {
            const float a = std::clamp(img.rgba[i * 4 + 3], 0.0f, 1.0f);
            for (int c = 0; c < 3; ++c)
                px[i * 4 + c] =
                    a > 0 ? static_cast<uint8_t>(std::lround(linear_to_srgb(img.rgba[i * 4 + c] / a) * 255.0f)) : 0;
            px[i * 4 + 3] = static_cast<uint8_t>(std::lround(a * 255.0f));
        }
        write_png_rgba_file(path, img.width, img.height, px);
        return;
    }
    Rgb8Image px;
    px.width = img.width, px.height = img.height;
    px.rgb.resize(img.pixels() * 3);
    for (size_t i = 0; i < img.pixels(); ++i)
        for (int c = 0; c < 3; ++c)
            px.rgb[i * 3 + c] = static_cast<uint8_t>(std::lround(linear_to_srgb(img.rgba[i * 4 + c]) * 255.0f));
    write_png_file(path, px);
}

namespace {

// Box-filtered downscale (bilinear when enlarging) of linear or sRGB floats.
std::vector<float> resize_rgb(const std::vector<float>& src, int sw, int sh, int dw, int dh) {
    std::vector<float> out(size_t(dw) * dh * 3, 0.0f);
    const double fx = double(sw) / dw, fy = double(sh) / dh;
    for (int y = 0; y < dh; ++y)
        for (int x = 0; x < dw; ++x) {
            const int x0 = std::min(sw - 1, int(x * fx)), x1 = std::max(x0 + 1, std::min(sw, int((x + 1) * fx)));
            const int y0 = std::min(sh - 1, int(y * fy)), y1 = std::max(y0 + 1, std::min(sh, int((y + 1) * fy)));
            double acc[3] = {0, 0, 0};
            for (int j = y0; j < y1; ++j)
                for (int i = x0; i < x1; ++i)
                    for (int c = 0; c < 3; ++c) acc[c] += src[(size_t(j) * sw + i) * 3 + c];
            const double n = double(x1 - x0) * (y1 - y0);
            for (int c = 0; c < 3; ++c) out[(size_t(y) * dw + x) * 3 + c] = float(acc[c] / n);
        }
    return out;
}

}  // namespace

void write_contact_sheet(const std::filesystem::path& path, const std::vector<std::filesystem::path>& images,
                         int columns, int thumb_width) {
    FileLoc loc{path.string()};
    if (images.empty()) fail(Exit::usage, loc, "contact sheet: no images");
    if (columns < 1 || thumb_width < 8) fail(Exit::usage, loc, "contact sheet: bad layout");
    struct Thumb {
        int h;
        std::vector<float> srgb;  // thumb_width by h by 3, in [0, 1]
    };
    std::vector<Thumb> thumbs;
    int thumb_h = 0;
    for (const auto& p : images) {
        if (!std::filesystem::exists(p)) fail(Exit::no_input, FileLoc{p.string()}, "image not found");
        std::vector<float> px;
        int w = 0, h = 0;
        std::string ext = p.extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
        if (ext == ".exr") {
            // EXR thumbnails are linear: encode them like the PNG previews.
            RgbfImage im = read_exr_rgb(p, int64_t(1) << 28);
            w = im.width, h = im.height;
            px.resize(im.rgb.size());
            for (size_t i = 0; i < px.size(); ++i) px[i] = linear_to_srgb(im.rgb[i]);
        } else {
            const std::vector<uint8_t> bytes = synth::read_file_bytes(p, uint64_t(1) << 30);
            Rgb8Image im = decode_png_or_jpeg(bytes.data(), bytes.size(), p.string());
            w = im.width, h = im.height;
            px.resize(im.rgb.size());
            for (size_t i = 0; i < px.size(); ++i) px[i] = im.rgb[i] / 255.0f;
        }
        if (w <= 0 || h <= 0 || int64_t(w) * h > (int64_t(1) << 28))
            fail(Exit::data, FileLoc{p.string()}, "image size out of range");
        const int th = std::max(1, static_cast<int>(std::lround(double(thumb_width) * h / w)));
        thumb_h = std::max(thumb_h, th);
        thumbs.push_back({th, resize_rgb(px, w, h, thumb_width, th)});
    }
    const int n = static_cast<int>(thumbs.size());
    const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
    Rgb8Image sheet;
    sheet.width = cols * thumb_width, sheet.height = rows * thumb_h;
    sheet.rgb.assign(size_t(sheet.width) * sheet.height * 3, 0);
    for (int k = 0; k < n; ++k) {
        const Thumb& t = thumbs[size_t(k)];
        const int ox = (k % cols) * thumb_width, oy = (k / cols) * thumb_h;
        for (int y = 0; y < t.h; ++y)
            for (int x = 0; x < thumb_width; ++x)
                for (int c = 0; c < 3; ++c)
                    sheet.rgb[(size_t(oy + y) * sheet.width + ox + x) * 3 + c] = static_cast<uint8_t>(
                        std::lround(std::clamp(t.srgb[(size_t(y) * thumb_width + x) * 3 + c], 0.0f, 1.0f) * 255.0f));
    }
    ensure_parent(path);
    write_png_file(path, sheet);
}

}  // namespace render
