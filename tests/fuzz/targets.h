// The fuzz targets: one function per reader of untrusted bytes. Each writes the
// bytes where the reader expects a file, calls the reader and classifies the
// outcome. Shared by the libFuzzer drivers (build-fuzz, clang) and by the
// regression replay that the normal test suite runs on every saved crash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fuzz {

enum class Outcome {
    accepted,  ///< the reader took the input
    rejected,  ///< a synth::Error with a contract exit code other than 70
    bug,       ///< exit 70: an internal error or a foreign exception escaped
};

/// Names of every target ("obj", "pc2", ...), in a stable order.
const std::vector<std::string>& target_names();

/// Run target `name` on the bytes. `what` receives the error text, if any.
/// Unknown names throw std::invalid_argument.
Outcome run_target(const std::string& name, const uint8_t* data, size_t size, std::string* what = nullptr);

}  // namespace fuzz
