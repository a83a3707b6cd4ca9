#include "batch/batch.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>

#include "base/error.h"
#include "base/log.h"
#include "image/image_io.h"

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
    return out.frames_dir / numbered(out.prefix, frame + out.exr.frame_offset, out.pad, ".exr");
}

std::filesystem::path frame_png_path(const BatchOutput& out, int frame) {
    return out.preview_dir / numbered(out.prefix, frame + out.exr.frame_offset, out.pad, ".png");
}

bool frame_is_complete(const std::filesystem::path& exr, int width, int height) {
    return exr_is_complete(exr, width, height);
}

namespace {

// Progress on stderr: one updating line on a terminal; elsewhere (logs, farm
// jobs) a line every 5 % or 30 s, so logs stay short but show life.
class Progress {
public:
    explicit Progress(size_t total)
        : m_total(total), m_tty(isatty(2)), m_start(Clock::now()), m_last(m_start),
          m_silent(synth::log_level() < synth::LogLevel::info) {}
    ~Progress() {
        if (m_tty && m_printed) std::fputc('\n', stderr);
    }
    void skipped() { ++m_skipped; }
    void frame_done(int frame, double frame_seconds) {
        ++m_done;
        if (m_silent) return;  // -q: only errors on stderr
        const auto now = Clock::now();
        const size_t finished = m_done + m_skipped;
        const double elapsed = std::chrono::duration<double>(now - m_start).count();
        const double per_frame = elapsed / double(m_done);
        const double eta = per_frame * double(m_total - finished);
        const int percent = m_total ? int(100 * finished / m_total) : 100;
        const bool due = m_tty || percent / 5 > m_last_percent / 5 ||
                         std::chrono::duration<double>(now - m_last).count() >= 30 || finished == m_total;
        if (!due) return;
        char line[200];
        std::snprintf(line, sizeof line, "render: %zu/%zu frames (%d%%), frame %d took %.2f s, ETA %dm%02ds",
                      finished, m_total, percent, frame, frame_seconds, int(eta) / 60, int(eta) % 60);
        if (m_tty) std::fprintf(stderr, "\r%-100s", line);
        else std::fprintf(stderr, "%s\n", line);
        std::fflush(stderr);
        m_printed = true;
        m_last = now;
        m_last_percent = percent;
    }

private:
    using Clock = std::chrono::steady_clock;
    size_t m_total, m_done = 0, m_skipped = 0;
    bool m_tty, m_printed = false;
    Clock::time_point m_start, m_last;
    int m_last_percent = 0;
    bool m_silent;
};

}  // namespace

BatchResult render_batch(const RenderScene& scene, const std::vector<int>& frames,
                         const RenderSettings& settings, const BatchOutput& out) {
    const auto t0 = std::chrono::steady_clock::now();
    BatchResult result;
    std::vector<std::filesystem::path> previews;
    Progress progress(frames.size());
    std::unique_ptr<FrameRenderer> renderer;
    for (int f : frames) {
        const auto exr = frame_exr_path(out, f);
        if (out.skip_existing && frame_is_complete(exr, settings.width, settings.height)) {
            result.skipped.push_back(f);
            progress.skipped();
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
        result.rendered.push_back(f);
        progress.frame_done(f + out.exr.frame_offset, img.build_seconds + img.render_seconds);
    }
    if (!out.contact_sheet.empty() && !previews.empty()) write_contact_sheet(out.contact_sheet, previews);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

}  // namespace render
