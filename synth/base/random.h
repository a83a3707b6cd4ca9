// The one random-number generator of Backlot. std:: distributions are
// implementation-defined, so results would differ between standard libraries;
// this is bit-exact everywhere, and every seeded result depends on it.
#pragma once

#include <cstdint>

namespace synth {

/// The one 64-bit mixer (SplitMix64's step and finalizer): mix64(x) is the first
/// output of SplitMix64(x). Every seed derivation and per-sample hash is built on it.
inline uint64_t mix64(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

/// An independent seed for stream `stream` of `seed` (synthesis' re-synthesis
/// tries and per-group walks).
inline uint64_t mix_seed(uint64_t seed, uint64_t stream) {
    return mix64((seed ^ (stream * 0xD1B54A32D192ED03ull)) + 0x9E3779B97F4A7C15ull);
}

/// SplitMix64 (Steele, Lea, Flood 2014): a full-period 64-bit generator, also
/// the standard way to derive independent seeds from (seed, stream) pairs.
class SplitMix64 {
public:
    explicit SplitMix64(uint64_t seed) : m_state(seed) {}

    uint64_t next() {
        uint64_t z = m_state;
        m_state += 0x9E3779B97F4A7C15ull;
        return mix64(z);
    }
    /// Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    /// Uniform in [lo, hi) (lo when lo == hi).
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    /// Uniform integer in [lo, hi] (modulo: a bias below 2^-32 for small ranges).
    int range(int lo, int hi) { return lo + static_cast<int>(next() % static_cast<uint64_t>(hi - lo + 1)); }
    /// Uniform in [0, n) for n > 0, by multiply-shift of the high 32 bits.
    uint32_t below(uint32_t n) { return static_cast<uint32_t>((next() >> 32) * n >> 32); }

private:
    uint64_t m_state;
};

}  // namespace synth
