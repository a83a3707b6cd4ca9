#include "batch/batch.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>

#include "base/error.h"
#include "base/log.h"

namespace render {

using synth::Exit;
using synth::fail;
using synth::FileLoc;

namespace {

int parse_int(std::string_view s, const std::string& whole) {
    int v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || p != s.data() + s.size())
        fail(Exit::usage, FileLoc{}, "bad frame range '", whole, "': '", std::string(s), "' is not an integer");
    return v;
}

}  // namespace

std::vector<int> parse_frame_range(const std::string& text) {
    std::vector<int> frames;
    std::string_view rest(text);
    if (rest.empty()) fail(Exit::usage, FileLoc{}, "empty frame range");
    while (!rest.empty()) {
        size_t comma = rest.find(',');
        std::string_view item = rest.substr(0, comma);
        rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
        if (comma != std::string_view::npos && rest.empty())
            fail(Exit::usage, FileLoc{}, "bad frame range '", text, "': trailing comma");
        int step = 1;
        if (size_t x = item.find('x'); x != std::string_view::npos) {
            step = parse_int(item.substr(x + 1), text);
            item = item.substr(0, x);
        }
        // A '-' after the first character separates first and last (first may be negative).
        size_t dash = item.find('-', 1);
        int first = parse_int(item.substr(0, dash), text);
        int last = dash == std::string_view::npos ? first : parse_int(item.substr(dash + 1), text);
        if (step < 1 || last < first)
            fail(Exit::usage, FileLoc{}, "bad frame range '", text, "': need first <= last and step >= 1");
        if (int64_t(last - first) / step > 10'000'000)
            fail(Exit::usage, FileLoc{}, "frame range '", text, "' is too long");
        for (int64_t f = first; f <= last; f += step) frames.push_back(int(f));
    }
    std::sort(frames.begin(), frames.end());
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    return frames;
}

std::pair<int, int> parse_chunk(const std::string& text) {
    size_t slash = text.find('/');
    if (slash == std::string::npos) fail(Exit::usage, FileLoc{}, "bad chunk '", text, "': expected K/N");
    int k = parse_int(std::string_view(text).substr(0, slash), text);
    int n = parse_int(std::string_view(text).substr(slash + 1), text);
    if (n < 1 || k < 1 || k > n) fail(Exit::usage, FileLoc{}, "bad chunk '", text, "': need 1 <= K <= N");
    return {k, n};
}

std::vector<int> chunk_frames(const std::vector<int>& frames, int k, int n) {
    if (n < 1 || k < 1 || k > n) fail(Exit::usage, FileLoc{}, "chunk ", k, "/", n, ": need 1 <= K <= N");
    const size_t f = frames.size();
    const size_t b = f * size_t(k - 1) / size_t(n), e = f * size_t(k) / size_t(n);
    return std::vector<int>(frames.begin() + long(b), frames.begin() + long(e));
}

static std::string numbered(const std::string& prefix, int frame, int pad, const char* ext) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%0*d", pad, frame);
    return prefix + "." + buf + ext;
}

std::filesystem::path frame_exr_path(const BatchOutput& out, int frame) {
    return out.frames_dir / numbered(out.prefix, frame, out.pad, ".exr");
}

std::filesystem::path frame_png_path(const BatchOutput& out, int frame) {
    return out.preview_dir / numbered(out.prefix, frame, out.pad, ".png");
}

bool frame_is_complete(const std::filesystem::path& exr, int width, int height) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(exr, ec) || std::filesystem::file_size(exr, ec) == 0) return false;
    // Name the format: OIIO would otherwise probe every plugin on a junk file.
    auto in = OIIO::ImageInput::create("openexr");
    OIIO::ImageSpec spec;
    if (!in || !in->open(exr.string(), spec)) {
        (void)OIIO::geterror();  // clear OIIO's per-thread error
        return false;
    }
    bool ok = in->spec().width == width &&
              in->spec().height == height && !in->spec().deep;
    in->close();
    return ok;
}

BatchResult render_batch(const RenderScene& scene, const std::vector<int>& frames,
                         const RenderSettings& settings, const BatchOutput& out) {
    const auto t0 = std::chrono::steady_clock::now();
    BatchResult result;
    std::vector<std::filesystem::path> previews;
    std::unique_ptr<FrameRenderer> renderer;
    for (int f : frames) {
        const auto exr = frame_exr_path(out, f);
        if (out.skip_existing && frame_is_complete(exr, settings.width, settings.height)) {
            result.skipped.push_back(f);
            if (!out.preview_dir.empty() && std::filesystem::exists(frame_png_path(out, f)))
                previews.push_back(frame_png_path(out, f));
            continue;
        }
        if (!renderer) renderer = std::make_unique<FrameRenderer>(scene, settings);
        FrameImage img = renderer->render(f);
        write_frame_exr(exr, img, out.exr);
        if (!out.preview_dir.empty()) {
            write_preview_png(frame_png_path(out, f), img);
            previews.push_back(frame_png_path(out, f));
        }
        synth::info("frame ", f, ": build ", img.build_seconds, " s, render ", img.render_seconds, " s -> ",
                    exr.string());
        result.rendered.push_back(f);
    }
    if (!out.contact_sheet.empty() && !previews.empty()) write_contact_sheet(out.contact_sheet, previews);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

}  // namespace render
