// Target of the plan reader (bl_synthesis).
#include <cstring>

#include "base/hash.h"
#include "synthesis/plan.h"
#include "targets.h"

namespace fuzz {

namespace fs = std::filesystem;

// Plans and caches carry a checksum, which nearly every mutation breaks; the
// harness writes the right one so that mutations reach the payload parsers
// (the checksum comparison itself is one line).
void plan(std::string_view in) {
    std::string bytes(in);
    if (bytes.size() >= 20) {
        uint64_t sum = synth::hash_bytes(bytes.data(), bytes.size() - 8);
        std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
    }
    synth::decode_plan(bytes, "fuzz.plan");
}

}  // namespace fuzz
