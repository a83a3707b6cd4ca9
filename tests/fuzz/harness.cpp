#include <unistd.h>

#include <fstream>
#include <stdexcept>

#include "base/error.h"
#include "base/log.h"
#include "base/parallel.h"
#include "targets.h"

namespace fuzz {

namespace fs = std::filesystem;

const fs::path& work_dir() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("bl_fuzz." + std::to_string(::getpid()));
        fs::create_directories(d);
        synth::set_log_level(synth::LogLevel::quiet);
        synth::set_thread_count(1);
        return d;
    }();
    return dir;
}

fs::path fresh_dir() {
    const fs::path& d = work_dir();
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec)) fs::remove_all(e.path(), ec);
    return d;
}

void write_bytes(const fs::path& path, std::string_view bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
}

Outcome classify(TargetFn fn, const uint8_t* data, size_t size, std::string* what) {
    std::string_view in(reinterpret_cast<const char*>(data), size);
    work_dir();  // quiet logs and one thread, once
    try {
        fn(in);
        return Outcome::accepted;
    } catch (const synth::Error& e) {
        if (what) *what = e.describe();
        return e.code() == synth::Exit::internal ? Outcome::bug : Outcome::rejected;
    } catch (const std::exception& e) {
        if (what) *what = std::string("uncaught exception: ") + e.what();
        return Outcome::bug;
    }
}

}  // namespace fuzz
