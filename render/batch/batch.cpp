#include "batch/batch.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>

#include "base/error.h"
#include "base/file_safety.h"
#include "base/hash.h"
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

bool frame_is_complete(const std::filesystem::path& exr, int width, int height, const std::string& identity) {
    return exr_is_complete(exr, width, height, identity);
}

std::filesystem::path frame_lock_path(const BatchOutput& out, int frame) {
    const std::filesystem::path dir = out.lock_dir.empty() ? out.frames_dir.parent_path() / ".locks" : out.lock_dir;
    return dir / numbered(out.prefix, frame, out.pad, ".lock");
}

namespace {

template <typename T>
void add_vec(synth::Hasher& h, const std::vector<T>& v) {
    h.add_pod(v.size());
    h.add(v.data(), v.size() * sizeof(T));
}

void add_string(synth::Hasher& h, const std::string& s) {
    h.add_pod(s.size());
    h.add(s);
}

}  // namespace

std::string frame_identity(const RenderScene& scene, const RenderSettings& rs, const ExrOptions& exr,
                           const std::string& plan_identity) {
    synth::Hasher h;
    add_string(h, "backlot frame v1");
    add_string(h, plan_identity);
    // Everything that changes pixels, channels or metadata; not threads or tile
    // sizes, which never do.
    h.add_pod(rs.width).add_pod(rs.height).add_pod(rs.spp).add_pod(rs.max_path_length).add_pod(rs.rr_start);
    h.add_pod(rs.preview).add_pod(rs.motion_blur).add_pod(rs.motion_vectors).add_pod(rs.transparent_background);
    h.add_pod(rs.crypto_ranks).add_pod(rs.clamp).add_pod(rs.sweep_samples_per_triangle);
    add_string(h, exr.compression);
    h.add_pod(exr.dwa_level).add_pod(exr.data_passes).add_pod(exr.cryptomatte);
    add_string(h, scene.name);
    h.add_pod(scene.seed);
    for (const Material& m : scene.materials) {
        add_string(h, m.name);
        h.add_pod(m.type).add_pod(m.base).add_pod(m.transmission).add_pod(m.roughness).add_pod(m.specular);
        h.add_pod(m.texture);
    }
    for (const Texture& t : scene.textures) {
        h.add_pod(t.width).add_pod(t.height);
        add_vec(h, t.texels);
    }
    for (const auto& n : scene.instance_names) add_string(h, n);
    h.add_pod(scene.instance_names.size());
    for (const auto& n : scene.template_names) add_string(h, n);
    h.add_pod(scene.template_names.size());
    add_vec(h, scene.template_colors);
    h.add_pod(scene.ground.enabled).add_pod(scene.ground.height).add_pod(scene.ground.half_size);
    h.add_pod(scene.ground.material);
    add_string(h, scene.ground.name);
    h.add_pod(scene.camera.shutter_open).add_pod(scene.camera.shutter_close);
    for (const CameraKey& k : scene.camera.keys)
        h.add_pod(k.time)
            .add_pod(k.position)
            .add_pod(k.look_at)
            .add_pod(k.up)
            .add_pod(k.fov_deg)
            .add_pod(k.aperture_radius)
            .add_pod(k.focus_distance);
    h.add_pod(scene.camera.keys.size());
    h.add_pod(scene.sun.enabled).add_pod(scene.sun.direction).add_pod(scene.sun.angular_diameter_deg);
    h.add_pod(scene.sun.irradiance);
    const EnvironmentDesc& e = scene.environment;
    h.add_pod(e.kind).add_pod(e.constant).add_pod(e.turbidity).add_pod(e.sky_scale).add_pod(e.map_scale);
    h.add_pod(e.map_rotation_deg);
    add_string(h, e.map_path);
    if (!e.map_path.empty()) {
        // The map's size and time stand for its content (hashing a large map per run would cost more).
        std::error_code ec;
        h.add_pod(uint64_t(std::filesystem::file_size(e.map_path, ec)));
        h.add_pod(int64_t(std::filesystem::last_write_time(e.map_path, ec).time_since_epoch().count()));
    }
    // Meshes: topology and keyed positions; callback-driven meshes are covered by plan_identity.
    for (const Mesh& m : scene.meshes) {
        add_string(h, m.name);
        h.add_pod(m.material).add_pod(m.instance).add_pod(m.template_id).add_pod(m.num_vertices);
        h.add_pod(m.smooth_normals).add_pod(bool(m.evaluate)).add_pod(m.key_start).add_pod(m.key_step);
        add_vec(h, m.triangles);
        add_vec(h, m.positions);
        if (m.corner_uvs) add_vec(h, *m.corner_uvs);
    }
    h.add_pod(scene.meshes.size());
    return h.hex();
}

namespace {

// Progress on stderr: one updating line on a terminal; elsewhere (logs, farm
// jobs) a line every 5 % or 30 s, so logs stay short but show life.
class Progress {
public:
    explicit Progress(size_t total)
        : m_total(total),
          m_tty(isatty(2)),
          m_start(Clock::now()),
          m_last(m_start),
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
        std::snprintf(line, sizeof line, "render: %zu/%zu frames (%d%%), frame %d took %.2f s, ETA %dm%02ds", finished,
                      m_total, percent, frame, frame_seconds, int(eta) / 60, int(eta) % 60);
        if (m_tty)
            std::fprintf(stderr, "\r%-100s", line);
        else
            std::fprintf(stderr, "%s\n", line);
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

namespace {

// One frame's claim: an flock on <lock_dir>/<prefix>.<frame>.lock. The kernel
// drops it when its process dies, even of SIGKILL, so a claim is never stale.
class FrameLock {
public:
    explicit FrameLock(std::filesystem::path path) : m_path(std::move(path)) {}
    ~FrameLock() { release(); }
    FrameLock(const FrameLock&) = delete;
    FrameLock& operator=(const FrameLock&) = delete;

    /// Take the claim; false (wait = false) when another live process holds it.
    bool acquire(bool wait) {
        for (int attempt = 0;; ++attempt) {
            std::error_code ec;
            std::filesystem::create_directories(m_path.parent_path(), ec);
            const int fd = ::open(m_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
            if (fd < 0) {
                // The folder may vanish between the two calls (another process's cleanup).
                if (errno == ENOENT && attempt < 100) continue;
                fail(Exit::cant_create, FileLoc{m_path.string()},
                     "cannot create the frame lock: ", std::strerror(errno));
            }
            int rc;
            while ((rc = ::flock(fd, LOCK_EX | (wait ? 0 : LOCK_NB))) != 0 && errno == EINTR) {}
            if (rc != 0) {
                const int err = errno;
                ::close(fd);
                if (err == EWOULDBLOCK) return false;
                if (err == ENOLCK || err == EOPNOTSUPP || err == ENOSYS || err == EINVAL) {
                    // A file system without locks (some NFS set-ups): render unclaimed, as before claims.
                    static bool warned = false;
                    if (!warned)
                        synth::warn("frame locks unsupported on ", m_path.parent_path().string(), ": ",
                                    std::strerror(err), "; concurrent renders may repeat work");
                    warned = true;
                    ::unlink(m_path.c_str());
                    return true;
                }
                fail(Exit::io, FileLoc{m_path.string()}, "cannot lock: ", std::strerror(err));
            }
            // The holder before us unlinks the file as it lets go: a lock on that
            // old file claims nothing, so try again on the current one.
            struct stat held, now;
            if (::fstat(fd, &held) == 0 && ::stat(m_path.c_str(), &now) == 0 && held.st_ino == now.st_ino &&
                held.st_dev == now.st_dev) {
                m_fd = fd;
                return true;
            }
            ::close(fd);
        }
    }
    void release() {
        if (m_fd < 0) return;
        ::unlink(m_path.c_str());
        ::close(m_fd);
        m_fd = -1;
        std::error_code ec;
        std::filesystem::remove(m_path.parent_path(), ec);  // only when empty
    }

private:
    std::filesystem::path m_path;
    int m_fd = -1;
};

// Temp files of `target` whatever their process: called with the frame's lock
// held, when no other process can be writing them.
void remove_frame_temps(const std::filesystem::path& target) {
    const std::string stem = target.stem().string() + ".tmp.";
    std::error_code ec;
    std::filesystem::directory_iterator it(target.parent_path(), ec), end;
    std::vector<std::filesystem::path> stale;
    for (; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.compare(0, stem.size(), stem) == 0 && synth::temp_file_owner(it->path()) >= 0 &&
            synth::temp_file_owner(it->path()) != long(::getpid()))
            stale.push_back(it->path());
    }
    for (const auto& p : stale) std::filesystem::remove(p, ec);
}

}  // namespace

BatchResult render_batch(const RenderScene& scene, const std::vector<int>& frames, const RenderSettings& settings,
                         const BatchOutput& out) {
    const auto t0 = std::chrono::steady_clock::now();
    BatchResult result;
    ExrOptions exr_options = out.exr;
    exr_options.identity = frame_identity(scene, settings, out.exr, out.plan_identity);
    const std::string& identity = exr_options.identity;
    // Temp files of processes that died (SIGKILL, a crash, a lost node) go first.
    for (const auto& dir : {out.frames_dir, out.preview_dir, out.contact_sheet.parent_path()})
        if (!dir.empty()) synth::remove_stale_temp_files(dir);

    std::map<int, std::filesystem::path> previews;  // by frame: the sheet's order never depends on timing
    Progress progress(frames.size());
    std::unique_ptr<FrameRenderer> renderer;
    auto keep = [&](int f) {
        result.skipped.push_back(f);
        progress.skipped();
        if (!out.preview_dir.empty() && std::filesystem::exists(frame_png_path(out, f)))
            previews[f] = frame_png_path(out, f);
    };
    auto render_claimed = [&](int f) {
        const auto exr = frame_exr_path(out, f);
        remove_frame_temps(exr);
        if (!out.preview_dir.empty()) remove_frame_temps(frame_png_path(out, f));
        if (!renderer) renderer = std::make_unique<FrameRenderer>(scene, settings);
        FrameImage img = renderer->render(f);
        write_frame_exr(exr, img, exr_options);
        if (!out.preview_dir.empty()) {
            write_preview_png(frame_png_path(out, f), img);
            previews[f] = frame_png_path(out, f);
        }
        result.rendered.push_back(f);
        progress.frame_done(f + out.exr.frame_offset, img.build_seconds + img.render_seconds);
    };
    // Frames another process is rendering right now: taken up again at the end.
    std::vector<int> busy;
    for (int f : frames) {
        const auto exr = frame_exr_path(out, f);
        if (out.skip_existing) {
            const std::string problem = exr_frame_problem(exr, settings.width, settings.height, identity);
            if (problem.empty()) {
                keep(f);
                continue;
            }
            if (problem != "missing") synth::info("frame ", f, ": re-rendering ", exr.string(), ", which is ", problem);
        }
        FrameLock lock(frame_lock_path(out, f));
        if (!lock.acquire(false)) {
            busy.push_back(f);
            continue;
        }
        render_claimed(f);
    }
    for (int f : busy) {
        FrameLock lock(frame_lock_path(out, f));
        synth::info("frame ", f, " is being rendered by another process: waiting for it");
        lock.acquire(true);
        // Finished by the other process for the same plan and settings: the very
        // frame this one would render (frames are deterministic).
        if (exr_is_complete(frame_exr_path(out, f), settings.width, settings.height, identity)) {
            keep(f);
            continue;
        }
        render_claimed(f);
    }
    std::sort(result.rendered.begin(), result.rendered.end());
    std::sort(result.skipped.begin(), result.skipped.end());
    if (!out.contact_sheet.empty() && !previews.empty()) {
        std::vector<std::filesystem::path> sheet;
        for (const auto& [f, p] : previews) sheet.push_back(p);
        write_contact_sheet(out.contact_sheet, sheet);
    }
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

}  // namespace render
