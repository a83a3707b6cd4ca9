#include "base/file_util.h"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <system_error>
#include <unistd.h>

#include "base/error.h"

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
        fail(Exit::data, {path.string()}, "file is ", size, " bytes, more than the limit of ",
             max_bytes);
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
        fail(Exit::data, {path.string()}, "not ", what,
             ": the file is a placeholder left by a failed export (\"",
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
}

fs::path temp_path_for(const fs::path& target) {
    fs::path dir = target.parent_path();
    std::string name = target.stem().string() + ".tmp." + std::to_string(::getpid()) +
                       target.extension().string();
    return dir / name;
}

AtomicFile::AtomicFile(fs::path target) : m_target(std::move(target)) {
    std::error_code ec;
    if (!m_target.parent_path().empty()) fs::create_directories(m_target.parent_path(), ec);
    if (ec)
        fail(Exit::cant_create, {m_target.parent_path().string()}, "cannot create folder: ",
             ec.message());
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

void write_file_atomic(const fs::path& path, std::string_view bytes) {
    AtomicFile out(path);
    {
        std::ofstream f(out.temp_path(), std::ios::binary);
        if (!f) fail(Exit::cant_create, {path.string()}, "cannot create file");
        f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        f.flush();
        if (!f) fail(Exit::io, {path.string()}, "write failed");
    }
    out.commit();
}

}  // namespace synth
