#include "base/file_util.h"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <system_error>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/error.h"
#include "base/file_safety.h"

namespace synth {

uint64_t file_size_checked(const fs::path& path) {
    std::error_code ec;
    auto st = fs::status(path, ec);
    if (ec || !fs::exists(st)) fail(Exit::no_input, {path.string()}, "no such file");
    if (!fs::is_regular_file(st)) fail(Exit::data, {path.string()}, "not a regular file");
    uint64_t size = fs::file_size(path, ec);
    if (ec) fail(Exit::io, {path.string()}, "cannot read size: ", ec.message());
    return size;
}

std::vector<uint8_t> read_file_bytes(const fs::path& path, uint64_t max_bytes) {
    uint64_t size = file_size_checked(path);
    if (size > max_bytes)
        fail(Exit::data, {path.string()}, "file is ", size, " bytes, more than the limit of ", max_bytes);
    std::vector<uint8_t> bytes(size);
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) fail(Exit::io, {path.string()}, "cannot open: ", std::strerror(errno));
    size_t got = size ? std::fread(bytes.data(), 1, size, f) : 0;
    std::fclose(f);
    if (got != size) fail(Exit::io, {path.string()}, "short read (", got, " of ", size, " bytes)");
    return bytes;
}

std::string read_file_text(const fs::path& path, uint64_t max_bytes) {
    auto bytes = read_file_bytes(path, max_bytes);
    return std::string(bytes.begin(), bytes.end());
}

void reject_export_junk(const fs::path& path, const std::vector<uint8_t>& head, std::string_view what) {
    std::string_view text(reinterpret_cast<const char*>(head.data()), head.size());
    if (text.substr(0, 9) == "DUMMIFILE" || text.find("export failed") != std::string_view::npos)
        fail(Exit::data, {path.string()}, "not ", what, ": the file is a placeholder left by a failed export (\"",
             std::string(text.substr(0, std::min<size_t>(40, text.find('\n')))), "\")");
}

namespace {

// Temp files a signal handler must remove: fixed storage, so the handler only
// reads memory and calls unlink (both async-signal-safe).
constexpr int CLEANUP_SLOTS = 64;
constexpr size_t CLEANUP_PATH = 4096;
char g_cleanup_paths[CLEANUP_SLOTS][CLEANUP_PATH];
std::atomic<int> g_cleanup_used[CLEANUP_SLOTS];

int register_cleanup(const fs::path& p) {
    const std::string& s = p.native();
    if (s.size() >= CLEANUP_PATH) return -1;
    for (int i = 0; i < CLEANUP_SLOTS; ++i) {
        int expected = 0;
        if (g_cleanup_used[i].compare_exchange_strong(expected, 2)) {
            std::memcpy(g_cleanup_paths[i], s.c_str(), s.size() + 1);
            g_cleanup_used[i].store(1);
            return i;
        }
    }
    return -1;
}

void unregister_cleanup(int slot) {
    if (slot >= 0) g_cleanup_used[slot].store(0);
}

extern "C" void cleanup_and_reraise(int sig) {
    for (int i = 0; i < CLEANUP_SLOTS; ++i)
        if (g_cleanup_used[i].load() == 1) ::unlink(g_cleanup_paths[i]);
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

}  // namespace

void install_signal_cleanup() {
    for (int sig : {SIGTERM, SIGINT, SIGHUP}) std::signal(sig, cleanup_and_reraise);
    // Past a file-size limit (ulimit -f) a write fails with EFBIG instead of the
    // process dying of SIGXFSZ: it is then reported (exit 74, file named) and
    // cleaned up like a full disk.
    std::signal(SIGXFSZ, SIG_IGN);
}

fs::path temp_path_for(const fs::path& target) {
    fs::path dir = target.parent_path();
    std::string name = target.stem().string() + ".tmp." + std::to_string(::getpid()) + target.extension().string();
    return dir / name;
}

AtomicFile::AtomicFile(fs::path target) : m_target(std::move(target)) {
    std::error_code ec;
    if (!m_target.parent_path().empty()) fs::create_directories(m_target.parent_path(), ec);
    if (ec) fail(Exit::cant_create, {m_target.parent_path().string()}, "cannot create folder: ", ec.message());
    m_temp = temp_path_for(m_target);
    m_slot = register_cleanup(m_temp);
}

AtomicFile::~AtomicFile() {
    if (!m_done) {
        std::error_code ec;
        fs::remove(m_temp, ec);
    }
    unregister_cleanup(m_slot);
}

void AtomicFile::commit() {
    std::error_code ec;
    fs::rename(m_temp, m_target, ec);
    if (ec) fail(Exit::cant_create, {m_target.string()}, "cannot write: ", ec.message());
    m_done = true;
}

namespace {

void write_atomically(const fs::path& path, std::string_view bytes, bool durable) {
    AtomicFile out(path);
    const int fd = ::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) fail(Exit::cant_create, {path.string()}, "cannot create file: ", std::strerror(errno));
    size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            // ENOSPC (full disk), EFBIG (file-size limit), EDQUOT, EIO: the temp file goes with `out`.
            const int err = n < 0 ? errno : EIO;
            ::close(fd);
            fail(Exit::io, {path.string()}, "write failed after ", done, " of ", bytes.size(),
                 " bytes: ", std::strerror(err));
        }
        done += size_t(n);
    }
    // fsync before the rename: after a crash the name never points at missing data.
    if (durable && ::fsync(fd) != 0) {
        const int err = errno;
        ::close(fd);
        fail(Exit::io, {path.string()}, "write failed: ", std::strerror(err));
    }
    if (::close(fd) != 0) fail(Exit::io, {path.string()}, "write failed: ", std::strerror(errno));
    out.commit();
}

}  // namespace

void write_file_atomic(const fs::path& path, std::string_view bytes) { write_atomically(path, bytes, false); }

void write_file_durable(const fs::path& path, std::string_view bytes) { write_atomically(path, bytes, true); }

bool process_alive(long pid) {
    if (pid <= 0) return false;
    return ::kill(pid_t(pid), 0) == 0 || errno == EPERM;
}

long temp_file_owner(const fs::path& path) {
    // "<stem>.tmp.<pid>" or "<stem>.tmp.<pid>.<ext>", as temp_path_for names them.
    const std::string name = path.filename().string();
    size_t at = name.rfind(".tmp.");
    if (at == std::string::npos) return -1;
    size_t b = at + 5, e = b;
    while (e < name.size() && name[e] >= '0' && name[e] <= '9') ++e;
    if (e == b || e - b > 9 || (e < name.size() && name[e] != '.')) return -1;
    if (e < name.size() && name.find('.', e + 1) != std::string::npos) return -1;
    return std::stol(name.substr(b, e - b));
}

int remove_stale_temp_files(const fs::path& dir) {
    std::error_code ec;
    int removed = 0;
    fs::directory_iterator it(dir, ec), end;
    for (; !ec && it != end; it.increment(ec)) {
        const long pid = temp_file_owner(it->path());
        if (pid < 0 || pid == long(::getpid()) || process_alive(pid)) continue;
        std::error_code rm;
        if (it->is_regular_file(rm) && fs::remove(it->path(), rm)) ++removed;
    }
    return removed;
}

}  // namespace synth
