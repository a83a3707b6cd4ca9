// Seed streams for scene placement (the generator is base/random.h).
#pragma once

#include <cstdint>

#include "base/random.h"

namespace synth {

/// A seed for stream `stream` of `seed` (e.g. scene seed + region index), so
/// that neighbouring streams are uncorrelated.
inline uint64_t derive_seed(uint64_t seed, uint64_t stream, uint64_t salt = 0) {
    return mix64(mix64(seed ^ (salt * 0xD1B54A32D192ED03ull)) + stream * 0x9E3779B97F4A7C15ull);
}

}  // namespace synth
