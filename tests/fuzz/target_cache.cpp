// Target of the analysis-cache reader (bl_analysis).
#include <cstdio>
#include <cstring>

#include "analysis/analysis.h"
#include "base/error.h"
#include "base/hash.h"
#include "targets.h"

namespace fuzz {

namespace fs = std::filesystem;

/// Also the key is taken from the header.
void analysis_cache(std::string_view in) {
    constexpr size_t HEADER = 40;  // magic, version, reserved, key, payload size, payload hash
    std::string bytes(in);
    std::string key = "0000000000000000";
    if (bytes.size() >= HEADER) {
        uint64_t k, size = bytes.size() - HEADER, sum = synth::hash_bytes(bytes.data() + HEADER, size);
        std::memcpy(&k, bytes.data() + 16, 8);
        std::memcpy(bytes.data() + 24, &size, 8);
        std::memcpy(bytes.data() + 32, &sum, 8);
        char hex[17];
        std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(k));
        key = hex;
    }
    synth::Analysis a;
    std::string why;
    bool stale = false;
    if (!synth::decode_analysis(bytes, key, a, why, stale)) synth::fail(synth::Exit::data, {"fuzz.analysis"}, why);
}

}  // namespace fuzz
