#include "film/exr_output.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/file_util.h"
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
        for (int c = 0; c < 3; ++c)
            ch.push_back({std::string("albedo.") + rgb[c], &img.albedo, 3, c, false});
        for (int c = 0; c < 3; ++c) ch.push_back({std::string("P.") + xyz[c], &img.position, 3, c, false});
        ch.push_back({"motion.X", &img.motion, 2, 0, false});
        ch.push_back({"motion.Y", &img.motion, 2, 1, false});
    }
    if (o.cryptomatte && img.crypto_ranks > 0) {
        const int stride = img.crypto_ranks * 2;
        const char* rgba_l[4] = {"r", "g", "b", "a"};
        for (const auto& [layer, data] :
             {std::pair{CRYPTO_INSTANCE_LAYER, &img.crypto_instance},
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

void write_with_oiio(const synth::AtomicFile& file, const char* format, const OIIO::ImageSpec& spec,
                     const void* pixels, OIIO::TypeDesc type) {
    auto out = OIIO::ImageOutput::create(format);
    if (!out) fail(Exit::internal, FileLoc{file.target().string()}, "OIIO has no ", format, " writer");
    if (!out->open(file.temp_path().string(), spec))
        fail(Exit::cant_create, FileLoc{file.target().string()}, "cannot create: ", out->geterror());
    bool ok = out->write_image(type, pixels);
    ok = out->close() && ok;
    if (!ok) fail(Exit::io, FileLoc{file.target().string()}, "write failed: ", out->geterror());
}

void ensure_parent(const std::filesystem::path& path) {
    std::error_code ec;
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
}

}  // namespace

std::vector<std::string> exr_channel_names(const FrameImage& img, const ExrOptions& options) {
    std::vector<std::string> names;
    for (const auto& c : channels_of(img, options)) names.push_back(c.name);
    return names;
}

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
    const int nc = static_cast<int>(ch.size());

    OIIO::ImageSpec spec(img.width, img.height, nc, OIIO::TypeDesc::FLOAT);
    spec.channelnames.clear();
    spec.channelformats.clear();
    for (const auto& c : ch) {
        spec.channelnames.push_back(c.name);
        spec.channelformats.push_back(c.half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
    }
    spec.alpha_channel = 3;
    spec.z_channel = options.data_passes ? 4 : -1;
    spec.attribute("compression", options.compression == "dwaa"
                                      ? "dwaa:" + std::to_string(options.dwa_level)
                                      : std::string("zip"));
    auto w2c = exr_matrix(img.world_to_camera), w2n = exr_matrix(img.world_to_ndc);
    spec.attribute("worldtocamera", OIIO::TypeMatrix, w2c.data());
    spec.attribute("worldtoNDC", OIIO::TypeMatrix, w2n.data());
    spec.attribute("backlot/frame", img.frame);
    spec.attribute("backlot/scene", img.scene_name);
    spec.attribute("backlot/seed", std::to_string(img.seed));
    spec.attribute("backlot/spp", img.spp);
    spec.attribute("backlot/render_seconds", static_cast<float>(img.render_seconds));
    spec.attribute("backlot/build_seconds", static_cast<float>(img.build_seconds));
    if (options.cryptomatte && img.crypto_ranks > 0) {
        for (const auto& [layer, names] : {std::pair{CRYPTO_INSTANCE_LAYER, &img.instance_names},
                                           std::pair{CRYPTO_TEMPLATE_LAYER, &img.template_names}}) {
            std::string prefix = "cryptomatte/" + cryptomatte_key(layer) + "/";
            spec.attribute(prefix + "name", layer);
            spec.attribute(prefix + "hash", "MurmurHash3_32");
            spec.attribute(prefix + "conversion", "uint32_to_float32");
            spec.attribute(prefix + "manifest", cryptomatte_manifest(*names));
        }
    }

    // Interleave into one float buffer; OIIO converts R,G,B,A to half.
    std::vector<float> buf(img.pixels() * nc);
    for (int c = 0; c < nc; ++c) {
        const Channel& k = ch[size_t(c)];
        const float* src = k.data->data();
        for (size_t i = 0; i < img.pixels(); ++i)
            buf[i * nc + c] = src[i * k.stride + k.offset];
    }
    ensure_parent(path);
    synth::AtomicFile file(path);
    write_with_oiio(file, "openexr", spec, buf.data(), OIIO::TypeDesc::FLOAT);
    file.commit();
}

float linear_to_srgb(float x) {
    if (!(x > 0)) return 0;
    if (x >= 1) return 1;
    return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

void write_preview_png(const std::filesystem::path& path, const FrameImage& img) {
    FileLoc loc{path.string()};
    if (img.rgba.size() != img.pixels() * 4) fail(Exit::internal, loc, "frame image is empty");
    std::vector<uint8_t> px(img.pixels() * 3);
    for (size_t i = 0; i < img.pixels(); ++i)
        for (int c = 0; c < 3; ++c)
            px[i * 3 + c] = static_cast<uint8_t>(std::lround(linear_to_srgb(img.rgba[i * 4 + c]) * 255.0f));
    OIIO::ImageSpec spec(img.width, img.height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    ensure_parent(path);
    synth::AtomicFile file(path);
    write_with_oiio(file, "png", spec, px.data(), OIIO::TypeDesc::UINT8);
    file.commit();
}

void write_contact_sheet(const std::filesystem::path& path,
                         const std::vector<std::filesystem::path>& images, int columns, int thumb_width) {
    FileLoc loc{path.string()};
    if (images.empty()) fail(Exit::usage, loc, "contact sheet: no images");
    if (columns < 1 || thumb_width < 8) fail(Exit::usage, loc, "contact sheet: bad layout");
    std::vector<OIIO::ImageBuf> thumbs;
    int thumb_h = 0;
    for (const auto& p : images) {
        if (!std::filesystem::exists(p)) fail(Exit::no_input, FileLoc{p.string()}, "image not found");
        OIIO::ImageBuf src(p.string());
        if (!src.read(0, 0, true, OIIO::TypeDesc::FLOAT))
            fail(Exit::data, FileLoc{p.string()}, "cannot read image: ", src.geterror());
        const auto& s = src.spec();
        if (s.width <= 0 || s.height <= 0 || int64_t(s.width) * s.height > (int64_t(1) << 28))
            fail(Exit::data, FileLoc{p.string()}, "image size out of range");
        int th = std::max(1, static_cast<int>(std::lround(double(thumb_width) * s.height / s.width)));
        thumb_h = std::max(thumb_h, th);
        OIIO::ImageBuf rgb = OIIO::ImageBufAlgo::channels(src, 3, {0, s.nchannels > 1 ? 1 : 0, s.nchannels > 2 ? 2 : 0});
        OIIO::ROI roi(0, thumb_width, 0, th, 0, 1, 0, 3);
        OIIO::ImageBuf small = OIIO::ImageBufAlgo::resize(rgb, "", 0, roi);
        // EXR thumbnails are linear: encode them like the PNG previews.
        if (std::string(src.file_format_name()) == "openexr")
            small = OIIO::ImageBufAlgo::colorconvert(small, "linear", "sRGB");
        thumbs.push_back(std::move(small));
    }
    const int n = static_cast<int>(thumbs.size());
    const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
    OIIO::ImageSpec spec(cols * thumb_width, rows * thumb_h, 3, OIIO::TypeDesc::FLOAT);
    OIIO::ImageBuf sheet(spec);
    OIIO::ImageBufAlgo::zero(sheet);
    for (int k = 0; k < n; ++k)
        OIIO::ImageBufAlgo::paste(sheet, (k % cols) * thumb_width, (k / cols) * thumb_h, 0, 0, thumbs[size_t(k)]);
    std::vector<uint8_t> px(size_t(spec.width) * spec.height * 3);
    sheet.get_pixels(OIIO::ROI::All(), OIIO::TypeDesc::UINT8, px.data());
    OIIO::ImageSpec out_spec(spec.width, spec.height, 3, OIIO::TypeDesc::UINT8);
    ensure_parent(path);
    synth::AtomicFile file(path);
    write_with_oiio(file, "png", out_spec, px.data(), OIIO::TypeDesc::UINT8);
    file.commit();
}

}  // namespace render
