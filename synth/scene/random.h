// Small, portable random numbers for scene placement. std:: distributions are
// implementation-defined, so results would differ between standard libraries;
// these are bit-exact everywhere.
#pragma once

#include <cstdint>

namespace synth {

/// SplitMix64 (Steele, Lea, Flood 2014): a full-period 64-bit generator, also
/// the standard way to derive independent seeds from (seed, stream) pairs.
class SplitMix64 {
public:
    explicit SplitMix64(uint64_t seed) : m_state(seed) {}

    uint64_t next() {
        uint64_t z = (m_state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    /// Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    /// Uniform in [lo, hi) (lo when lo == hi).
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

private:
    uint64_t m_state;
};

/// A seed for stream `stream` of `seed` (e.g. scene seed + region index), so
/// that neighbouring streams are uncorrelated.
inline uint64_t derive_seed(uint64_t seed, uint64_t stream, uint64_t salt = 0) {
    SplitMix64 a(seed ^ (salt * 0xD1B54A32D192ED03ull));
    uint64_t s = a.next();
    SplitMix64 b(s + stream * 0x9E3779B97F4A7C15ull);
    return b.next();
}

}  // namespace synth
