// The fuzz targets: one function per reader of untrusted bytes. Each writes the
// bytes where the reader expects a file, calls the reader; classify() sorts the
// outcome. Shared by the libFuzzer drivers (build-fuzz, clang; each links only
// the modules its reader needs) and by the regression replay that the normal
// test suite runs on every saved finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace fuzz {

enum class Outcome {
    accepted,  ///< the reader took the input
    rejected,  ///< a synth::Error with a contract exit code other than 70
    bug,       ///< exit 70: an internal error or a foreign exception escaped
};

using TargetFn = void (*)(std::string_view);

/// Run `fn` on the bytes; `what` receives the error text, if any.
Outcome classify(TargetFn fn, const uint8_t* data, size_t size, std::string* what = nullptr);

// ---- the targets (tests/fuzz/README.md) ------------------------------------
void obj(std::string_view in);
void pc2(std::string_view in);
void mdd(std::string_view in);
void obj_sequence(std::string_view in);
void gltf(std::string_view in);
void metadata(std::string_view in);
void scene(std::string_view in);
void plan(std::string_view in);
void analysis_cache(std::string_view in);
void texture(std::string_view in);

// ---- helpers (harness.cpp) -----------------------------------------------------
/// A private folder per process, emptied by fresh_dir() before every input.
const std::filesystem::path& work_dir();
std::filesystem::path fresh_dir();
void write_bytes(const std::filesystem::path& path, std::string_view bytes);

}  // namespace fuzz
