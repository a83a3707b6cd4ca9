// Helpers shared by the test executables: fixture paths, running our CLIs, scene files to run them on.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

namespace bltest {

namespace fs = std::filesystem;

inline fs::path test_data() { return fs::path(BL_TEST_DATA); }
inline fs::path shared_data() { return fs::path(BL_SHARED_DATA); }
inline fs::path bin_dir() { return fs::path(BL_BIN_DIR); }

/// Skip the current test (with a message) when ../shared/data is absent.
#define BL_REQUIRE_SHARED_DATA()                                                      \
    do {                                                                              \
        if (!std::filesystem::exists(::bltest::shared_data()))                        \
            GTEST_SKIP() << "shared data folder absent: " << ::bltest::shared_data(); \
    } while (0)

/// A fresh temporary folder per test, removed afterwards.
class TempDir {
public:
    TempDir() {
        auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string name = std::string("bl_") + (info ? info->test_suite_name() : "t") + "_" +
                           (info ? info->name() : "x") + "_" + std::to_string(::getpid());
        for (auto& c : name)
            if (c == '/') c = '_';
        m_path = fs::temp_directory_path() / name;
        fs::remove_all(m_path);
        fs::create_directories(m_path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(m_path, ec);
    }
    const fs::path& path() const { return m_path; }
    fs::path operator/(const std::string& s) const { return m_path / s; }

private:
    fs::path m_path;
};

struct RunResult {
    int exit_code = -1;
    std::string out;  ///< stdout
    std::string err;  ///< stderr
};

/// Run a shell command line, capturing stdout and stderr separately.
inline RunResult run_command(const std::string& cmdline) {
    static int counter = 0;
    fs::path base =
        fs::temp_directory_path() / ("bl_run_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::string out_file = base.string() + ".out", err_file = base.string() + ".err";
    int status = std::system((cmdline + " >" + out_file + " 2>" + err_file + " </dev/null").c_str());
    RunResult r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    auto slurp = [](const std::string& p) {
        std::string s;
        if (FILE* f = std::fopen(p.c_str(), "rb")) {
            char buf[65536];
            size_t n;
            while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
            std::fclose(f);
        }
        std::remove(p.c_str());
        return s;
    };
    r.out = slurp(out_file);
    r.err = slurp(err_file);
    return r;
}

/// build/bin/TOOL followed by ARGS (shell-quoted by the caller), as one command line.
inline std::string tool_command(const std::string& tool, const std::string& args) {
    return (bin_dir() / tool).string() + " " + args;
}

/// Run build/bin/backlot-synth with arguments (shell-quoted by the caller).
inline RunResult run_synth(const std::string& args) { return run_command(tool_command("backlot-synth", args)); }

/// Run build/bin/backlot-render with arguments (shell-quoted by the caller).
inline RunResult run_render(const std::string& args) { return run_command(tool_command("backlot-render", args)); }

/// Write `text` to `path` as it stands (no newline translation).
inline void write_file(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

/// A scene file NAME.toml in a fresh temporary folder, and the CLIs run on it
/// with their output in a folder beside it: the set-up the render, farm and
/// Blender tests share. Frames are named after the scene (NAME.####.exr), so
/// NAME should be the scene's [scene] name.
class SceneDir {
public:
    SceneDir(std::string name, const std::string& toml) : scene(dir / (name + ".toml")), m_name(std::move(name)) {
        write_file(scene, toml);
    }
    TempDir dir;
    const fs::path scene;

    /// Write another file (a script, a second scene) into the folder; its path.
    fs::path write(const std::string& file, const std::string& text) const {
        write_file(dir / file, text);
        return dir / file;
    }
    /// backlot-render SCENE --out DIR/OUT ARGS: the command line, and its run.
    std::string render_command(const std::string& out, const std::string& args = "") const {
        return tool_command("backlot-render", scene.string() + " --out " + (dir / out).string() + " " + args);
    }
    RunResult render(const std::string& out, const std::string& args = "") const {
        return run_command(render_command(out, args));
    }
    /// backlot-synth COMMAND SCENE ARGS --out DIR/OUT (COMMAND may carry global flags: "-q run").
    RunResult synth(const std::string& command, const std::string& args = "", const std::string& out = "out") const {
        return run_synth(command + " " + scene.string() + " " + args + " --out " + (dir / out).string());
    }
    /// Frame f as backlot-render writes it into DIR/OUT.
    fs::path frame(const std::string& out, int f) const {
        char number[16];
        std::snprintf(number, sizeof number, "%04d", f);
        return dir / out / "frames" / (m_name + "." + number + ".exr");
    }

private:
    std::string m_name;
};

}  // namespace bltest
