// Helpers shared by the test executables: fixture paths, running our CLI.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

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

/// Run build/bin/backlot-synth with arguments (shell-quoted by the caller).
inline RunResult run_synth(const std::string& args) {
    return run_command((bin_dir() / "backlot-synth").string() + " " + args);
}

}  // namespace bltest
