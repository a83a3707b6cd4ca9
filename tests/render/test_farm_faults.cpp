// Farm faults: a resume trusts only frames whose every byte checks out and
// that show the current plan and settings; temp files of dead processes are
// removed; SIGKILL, a full disk or a file-size limit leave no partial frame
// counted as done; renders sharing an output folder split the frames, never
// corrupt them.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <fstream>
#include <thread>

#include "base/error.h"
#include "batch/batch.h"
#include "image/image_io.h"
#include "render_fixtures.h"
#include "test_util.h"

using namespace render;
using bltest::run_command;
using bltest::TempDir;
namespace fs = std::filesystem;

namespace {

RenderSettings tiny_settings() {
    RenderSettings rs;
    rs.width = 16, rs.height = 12, rs.spp = 2, rs.max_path_length = 2;
    return rs;
}

BatchOutput output_in(const TempDir& tmp) {
    BatchOutput out;
    out.frames_dir = tmp / "frames";
    out.preview_dir = tmp / "preview";
    out.prefix = "waving";
    out.contact_sheet = tmp / "sheet.png";
    return out;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

void spit(const fs::path& p, const std::string& bytes) {
    std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

// A process id that is certainly not running: a child that has exited and been reaped.
long dead_pid() {
    const pid_t child = fork();
    if (child == 0) _exit(0);
    int status = 0;
    waitpid(child, &status, 0);
    return long(child);
}

std::vector<std::string> temp_files_under(const fs::path& dir) {
    std::vector<std::string> found;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
         it.increment(ec))
        if (it->path().filename().string().find(".tmp.") != std::string::npos) found.push_back(it->path().string());
    return found;
}

const char* FARM_SCENE = R"(version = 1
[scene]
name = "farm"
frames = 6
fps = 24
seed = 3

[[template]]
name = "flag"
source = "sample:flag"
kind = "stationary"
material = { color = [0.8, 0.1, 0.1], two_sided = true }
yaw_deg = [0, 0]

[[region]]
template = "flag"
polygon = [[-2, 0], [2, 0], [2, 2], [-2, 2]]
count = 2

[camera]
position = [0, 2.5, -7]
look_at = [0, 1, 1]
fov_deg = FOV

[render]
width = 48
height = 32
spp = 2
max_depth = 3
)";

std::string farm_scene(const std::string& fov) {
    std::string s = FARM_SCENE;
    s.replace(s.find("FOV"), 3, fov);
    return s;
}

struct FarmScene : bltest::SceneDir {
    explicit FarmScene(const std::string& fov = "50") : SceneDir("farm", farm_scene(fov)) {}
    void write(const std::string& fov) const { bltest::write_file(scene, farm_scene(fov)); }
};

}  // namespace

// The damage the issue found kept as complete: truncated to 60 %, 64 flipped
// bytes, the last 10 bytes lost; and a frame of another plan. Each is
// re-rendered; the intact frame is kept.
TEST(FrameCheck, ResumeRerendersTruncatedFlippedShortAndStaleFrames) {
    TempDir tmp;
    const RenderScene s = bltest::waving_scene();
    const RenderSettings rs = tiny_settings();
    BatchOutput out = output_in(tmp);
    out.plan_identity = "plan A";
    ASSERT_EQ(render_batch(s, {0, 1, 2, 4}, rs, out).rendered, (std::vector<int>{0, 1, 2, 4}));
    out.plan_identity = "plan B";  // frame 3 shows another plan
    render_batch(s, {3}, rs, out);
    out.plan_identity = "plan A";
    const std::string id = frame_identity(s, rs, out.exr, out.plan_identity);
    for (int f : {0, 1, 2, 4}) EXPECT_EQ(exr_frame_problem(frame_exr_path(out, f), 16, 12, id), "") << f;

    const std::string whole = slurp(frame_exr_path(out, 0));
    spit(frame_exr_path(out, 0), whole.substr(0, whole.size() * 6 / 10));
    std::string flipped = slurp(frame_exr_path(out, 1));
    for (size_t k = 0; k < 64; ++k) flipped[flipped.size() / 2 + k] ^= 0x5a;
    spit(frame_exr_path(out, 1), flipped);
    const std::string shortened = slurp(frame_exr_path(out, 2));
    spit(frame_exr_path(out, 2), shortened.substr(0, shortened.size() - 10));

    EXPECT_NE(exr_frame_problem(frame_exr_path(out, 0), 16, 12, id), "");
    EXPECT_EQ(exr_frame_problem(frame_exr_path(out, 1), 16, 12, id), "corrupt (checksum mismatch)");
    EXPECT_NE(exr_frame_problem(frame_exr_path(out, 2), 16, 12, id), "");
    EXPECT_EQ(exr_frame_problem(frame_exr_path(out, 3), 16, 12), "");  // intact, of another plan
    EXPECT_NE(exr_frame_problem(frame_exr_path(out, 3), 16, 12, id).find("stale"), std::string::npos);

    out.skip_existing = true;
    BatchResult r = render_batch(s, {0, 1, 2, 3, 4}, rs, out);
    EXPECT_EQ(r.rendered, (std::vector<int>{0, 1, 2, 3}));
    EXPECT_EQ(r.skipped, (std::vector<int>{4}));
    for (int f : {0, 1, 2, 3, 4}) EXPECT_EQ(exr_frame_problem(frame_exr_path(out, f), 16, 12, id), "") << f;
    // The re-rendered frame is byte for byte the one first written (timings aside, which sit in the header).
    EXPECT_EQ(slurp(frame_exr_path(out, 0)).size(), whole.size());
}

// Every setting that changes the pixels changes the identity; threads and tiles do not.
TEST(FrameCheck, IdentityFollowsPlanSceneAndSettingsOnly) {
    const RenderScene s = bltest::waving_scene();
    const RenderSettings rs = tiny_settings();
    const ExrOptions exr;
    const std::string base = frame_identity(s, rs, exr, "p");
    EXPECT_EQ(frame_identity(s, rs, exr, "p"), base);
    RenderSettings tiles = rs;
    tiles.tile_size = 4;
    EXPECT_EQ(frame_identity(s, tiles, exr, "p"), base);
    EXPECT_NE(frame_identity(s, rs, exr, "q"), base);
    RenderSettings spp = rs;
    spp.spp = 3;
    EXPECT_NE(frame_identity(s, spp, exr, "p"), base);
    ExrOptions dwaa;
    dwaa.compression = "dwaa";
    EXPECT_NE(frame_identity(s, rs, dwaa, "p"), base);
    RenderScene moved = s;
    moved.camera.keys[0].fov_deg += 1;
    EXPECT_NE(frame_identity(moved, rs, exr, "p"), base);
    RenderScene lit = s;
    lit.sun.irradiance = Color{4.0f};
    EXPECT_NE(frame_identity(lit, rs, exr, "p"), base);
}

// Temp files whose process is dead go at the next run; a live process's stay.
TEST(FrameCheck, TempFilesOfDeadProcessesAreRemovedAtTheNextRun) {
    TempDir tmp;
    BatchOutput out = output_in(tmp);
    fs::create_directories(out.frames_dir);
    fs::create_directories(out.preview_dir);
    const std::string dead = std::to_string(dead_pid()), live = std::to_string(long(getppid()));
    const fs::path stale_exr = out.frames_dir / ("waving.0009.tmp." + dead + ".exr");
    const fs::path stale_png = out.preview_dir / ("waving.0009.tmp." + dead + ".png");
    const fs::path stale_sheet = tmp / ("sheet.tmp." + dead + ".png");
    const fs::path busy = out.frames_dir / ("waving.0008.tmp." + live + ".exr");
    const fs::path own_frame = out.frames_dir / ("waving.0001.tmp." + live + ".exr");  // frame 1's lock is ours
    for (const auto& p : {stale_exr, stale_png, stale_sheet, busy, own_frame}) spit(p, "partial");
    render_batch(bltest::waving_scene(), {1}, tiny_settings(), out);
    EXPECT_FALSE(fs::exists(stale_exr));
    EXPECT_FALSE(fs::exists(stale_png));
    EXPECT_FALSE(fs::exists(stale_sheet));
    EXPECT_TRUE(fs::exists(busy)) << "a live process's temp file was removed";
    EXPECT_FALSE(fs::exists(own_frame)) << "under the frame's lock no one else can be writing it";
    EXPECT_FALSE(fs::exists(tmp / ".locks")) << "lock files are removed after use";
}

// A frame claimed by another process is not rendered twice: the batch renders
// the others, waits, and keeps the frame the other process wrote; when that
// process goes away without writing it, the batch renders it itself.
TEST(FrameCheck, FrameClaimedElsewhereIsWaitedForThenKeptOrRendered) {
    for (bool other_writes : {true, false}) {
        TempDir tmp;
        const RenderScene s = bltest::waving_scene();
        const RenderSettings rs = tiny_settings();
        BatchOutput out = output_in(tmp);
        const fs::path lock = frame_lock_path(out, 2);
        fs::create_directories(lock.parent_path());
        const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
        ASSERT_GE(fd, 0);
        ASSERT_EQ(::flock(fd, LOCK_EX), 0);  // another open file: conflicts like another process
        BatchResult r;
        std::thread batch([&] { r = render_batch(s, {1, 2, 3}, rs, out); });
        for (int i = 0; i < 2000 && !(fs::exists(frame_exr_path(out, 1)) && fs::exists(frame_exr_path(out, 3))); ++i)
            usleep(5000);
        EXPECT_FALSE(fs::exists(frame_exr_path(out, 2)));
        if (other_writes) {
            ExrOptions exr = out.exr;
            exr.identity = frame_identity(s, rs, out.exr, out.plan_identity);
            write_frame_exr(frame_exr_path(out, 2), render_frame(s, 2, rs), exr);
        }
        ::unlink(lock.c_str());
        ::close(fd);
        batch.join();
        const std::vector<int> rendered = other_writes ? std::vector<int>{1, 3} : std::vector<int>{1, 2, 3};
        const std::vector<int> kept = other_writes ? std::vector<int>{2} : std::vector<int>{};
        EXPECT_EQ(r.rendered, rendered);
        EXPECT_EQ(r.skipped, kept);
        EXPECT_TRUE(frame_is_complete(frame_exr_path(out, 2), 16, 12));
    }
}

// SIGKILL at some point of a batch (perhaps mid-write), then a frame left
// truncated (as an interrupted copy would) and a temp file of the dead process:
// the resume re-renders what is not whole, counts nothing broken as done, and
// leaves no temp file.
TEST(FarmFaults, SigkillMidBatchThenResumeCountsNoBrokenFrame) {
    FarmScene t;
    const std::string cmd = t.render_command("k", "--spp 12 --width 96 --height 64");
    const fs::path pidfile = t.dir / "pid";
    ASSERT_EQ(std::system((cmd + " >/dev/null 2>&1 & echo $! > " + pidfile.string()).c_str()), 0);
    pid_t pid = 0;
    for (int i = 0; i < 100 && pid == 0; ++i) {
        std::ifstream(pidfile) >> pid;
        if (!pid) usleep(20000);
    }
    ASSERT_GT(pid, 0);
    for (int i = 0; i < 3000 && !fs::exists(t.frame("k", 1)); ++i) usleep(5000);
    ASSERT_TRUE(fs::exists(t.frame("k", 1)));
    kill(pid, SIGKILL);
    for (int i = 0; i < 500 && kill(pid, 0) == 0; ++i) usleep(10000);
    ASSERT_NE(kill(pid, 0), 0);
    int kept = 0;
    for (int f = 0; f < 6; ++f) kept += fs::exists(t.frame("k", f));
    ASSERT_LT(kept, 6) << "the batch finished before the kill; nothing was tested";
    const std::string whole = slurp(t.frame("k", 0));
    spit(t.frame("k", 0), whole.substr(0, whole.size() * 6 / 10));
    const fs::path stale = t.dir / "k" / "frames" / ("farm.0005.tmp." + std::to_string(dead_pid()) + ".exr");
    spit(stale, whole.substr(0, 100));
    auto r = run_command(cmd + " --skip-existing --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["skipped"], kept - 1);  // all but the truncated one
    EXPECT_EQ(j["rendered"], 6 - kept + 1);
    EXPECT_NE(r.err.find("farm.0000.exr"), std::string::npos) << "the resume should say why frame 0 is redone";
    for (int f = 0; f < 6; ++f) EXPECT_EQ(exr_frame_problem(t.frame("k", f), 96, 64), "") << f;
    EXPECT_EQ(temp_files_under(t.dir / "k"), std::vector<std::string>{});
}

// A scene edited after a render: its frames are stale and a resume redoes them.
TEST(FarmFaults, ResumeRerendersFramesOfAnEditedScene) {
    FarmScene t;
    ASSERT_EQ(t.render("e", "--frames 0-1").exit_code, 0);
    auto r = t.render("e", "--frames 0-1 --skip-existing --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["skipped"], 2);
    t.write("45");  // another field of view: same plan, other pixels
    r = t.render("e", "--frames 0-1 --skip-existing --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["rendered"], 2) << r.err;
    r = t.render("e", "--frames 0-1 --skip-existing --spp 3 --json");  // other settings
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["rendered"], 2) << r.err;
}

// A write past `ulimit -f` (SIGXFSZ) fails like one on a full disk: exit 74,
// the file named, no partial file.
TEST(FarmFaults, FileSizeLimitIsExit74NamingTheFileWithNoPartialFile) {
    FarmScene t;
    ASSERT_EQ(t.render("u", "--frames 0").exit_code, 0);  // plan and caches first, without a limit
    auto r = run_command("bash -c 'ulimit -f 8; exec " + t.render_command("u", "--frames 1-3") + "'");
    EXPECT_EQ(r.exit_code, 74) << r.err;
    EXPECT_NE(r.err.find("farm.0001.exr"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("too large"), std::string::npos) << r.err;  // strerror(EFBIG)
    EXPECT_EQ(temp_files_under(t.dir / "u"), std::vector<std::string>{});
    EXPECT_FALSE(fs::exists(t.frame("u", 1)));
    EXPECT_TRUE(frame_is_complete(t.frame("u", 0), 48, 32));
}

// A full disk (a small tmpfs, where this user may mount one in a private mount
// namespace): exit 74 naming the frame, no partial file, earlier frames whole.
TEST(FarmFaults, FullDiskIsExit74NamingTheFileWithNoPartialFile) {
    FarmScene t;
    if (geteuid() != 0 || run_command("unshare -m true").exit_code != 0)
        GTEST_SKIP() << "cannot mount a tmpfs here (needs root and unshare); the ulimit -f test covers the write path";
    ASSERT_EQ(t.render("d", "--frames 0").exit_code, 0);
    // Room for two frames (tmpfs counts whole pages), not three.
    const uintmax_t page = 4096, frame_bytes = (fs::file_size(t.frame("d", 0)) + page - 1) / page * page;
    const std::string size = std::to_string(2 * frame_bytes + frame_bytes / 2 / page * page);
    const fs::path frames = t.dir / "d" / "frames", copy = t.dir / "copy";
    fs::remove_all(frames);
    fs::create_directories(frames);
    fs::create_directories(copy);
    // The frames folder becomes a small tmpfs, seen only by this command.
    auto r = run_command("unshare -m bash -c 'mount -t tmpfs -o size=" + size + " tmpfs " + frames.string() +
                         " || exit 99; " + t.render_command("d", "--frames 0-5") + "; rc=$?; ls -a " + frames.string() +
                         " > " + (t.dir / "listing").string() + "; cp " + frames.string() + "/*.exr " + copy.string() +
                         "/ 2>/dev/null; exit $rc'");
    if (r.exit_code == 99) GTEST_SKIP() << "tmpfs mount refused: " << r.err;
    EXPECT_EQ(r.exit_code, 74) << r.err;
    EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("frames/farm.000"), std::string::npos) << r.err;
    const std::string listing = slurp(t.dir / "listing");
    EXPECT_EQ(listing.find(".tmp."), std::string::npos) << listing;
    int whole = 0;
    for (auto& e : fs::directory_iterator(copy)) {
        EXPECT_TRUE(frame_is_complete(e.path(), 48, 32)) << e.path();
        ++whole;
    }
    EXPECT_GE(whole, 1);  // about two fit; sizes vary a little per frame
    EXPECT_LT(whole, 6);
}

// Two renders of one scene into one folder at once (a repeated farm job, two
// artists): both succeed, the frames are those of a render alone, and no temp
// or lock file is left.
TEST(FarmFaults, TwoRendersIntoOneFolderAtOnceMatchOneAlone) {
    FarmScene t;
    ASSERT_EQ(t.render("alone", "").exit_code, 0);
    const std::string a = t.render_command("both", "--json"), ja = (t.dir / "a.json").string(),
                      jb = (t.dir / "b.json").string();
    auto r = run_command("(" + a + " > " + ja + " 2>/dev/null & pa=$!; " + a + " > " + jb +
                         " 2>/dev/null & pb=$!; wait $pa; ra=$?; wait $pb; rb=$?; exit $((ra + rb)))");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const auto& j : {ja, jb}) {
        auto json = nlohmann::json::parse(slurp(j));
        EXPECT_EQ(int(json["rendered"]) + int(json["skipped"]), 6) << json;
    }
    for (int f = 0; f < 6; ++f) {
        EXPECT_TRUE(frame_is_complete(t.frame("both", f), 48, 32)) << f;
        RgbfImage x = read_exr_rgb(t.frame("both", f), 1 << 20), y = read_exr_rgb(t.frame("alone", f), 1 << 20);
        EXPECT_EQ(x.rgb, y.rgb) << f;
    }
    EXPECT_EQ(temp_files_under(t.dir / "both"), std::vector<std::string>{});
    EXPECT_FALSE(fs::exists(t.dir / "both" / ".locks"));
}
