// Owen-scrambled Sobol sampling, one independent stream per pixel.
//
// Every 2D request uses Sobol dimensions 0 and 1 (a (0,2)-sequence in base 2)
// with the index shuffled and both coordinates Owen-scrambled by hashes of
// (pixel seed, request number) — Burley 2020, "Practical Hash-based Owen
// Scrambling". So each request is a stratified (0,m,2)-net over any power-of-two
// prefix of samples, and requests are decorrelated from each other.
// The stream depends only on (scene seed, frame, pixel, sample index): never on
// threads, tiles or which frames a process renders.
#pragma once

#include <array>
#include <cstdint>

#include "base/random.h"

namespace render {

namespace sobol_detail {
constexpr uint32_t reverse_bits_ce(uint32_t x) {
    uint32_t r = 0;
    for (int k = 0; k < 32; ++k) r |= ((x >> k) & 1u) << (31 - k);
    return r;
}
// Sobol dimension 1 from the primitive polynomial x + 1: m_k = 2 m_{k-1} xor m_{k-1}
// (m = 1, 3, 5, 15, 17, 51, ...), v_k = m_k << (32 - k); the GF(2) matrix-vector
// product is tabulated one index byte at a time. `r` tabulates the same linear map
// seen through bit reversal on both sides, rev(dim1(rev(z))), which lets the
// sampler skip two reversals per request.
struct Dim1Tables {
    uint32_t t[4][256];
    uint32_t r[4][256];
    constexpr Dim1Tables() : t(), r() {
        uint32_t v[32] = {};
        uint32_t m = 1;
        for (int k = 1; k <= 32; ++k) {
            if (k > 1) m = (m << 1) ^ m;
            v[k - 1] = m << (32 - k);
        }
        for (int b = 0; b < 4; ++b)
            for (int x = 0; x < 256; ++x) {
                uint32_t a = 0, c = 0;
                for (int k = 0; k < 8; ++k)
                    if (x & (1 << k)) {
                        a ^= v[b * 8 + k];
                        c ^= reverse_bits_ce(v[31 - (b * 8 + k)]);
                    }
                t[b][x] = a;
                r[b][x] = c;
            }
    }
};
inline constexpr Dim1Tables DIM1_TABLES{};

inline uint32_t reverse_bits(uint32_t x) {
    x = __builtin_bswap32(x);
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    return ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
}
// Laine-Karras style permutation: each bit only depends on bits below it, so in
// the bit-reversed domain it is a nested uniform scramble.
inline uint32_t laine_karras(uint32_t x, uint32_t seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}
inline float to_unit(uint32_t x) { return static_cast<float>(x >> 8) * 0x1p-24f; }
}  // namespace sobol_detail

using synth::mix64;  // base/random.h: the one 64-bit mixer

/// Sobol dimension 0 (van der Corput) and 1 of index i, as 32-bit fractions.
inline uint32_t sobol_dim0(uint32_t i) { return sobol_detail::reverse_bits(i); }
inline uint32_t sobol_dim1(uint32_t i) {
    using sobol_detail::DIM1_TABLES;
    return DIM1_TABLES.t[0][i & 255u] ^ DIM1_TABLES.t[1][(i >> 8) & 255u] ^ DIM1_TABLES.t[2][(i >> 16) & 255u] ^
           DIM1_TABLES.t[3][i >> 24];
}
/// reverse_bits(sobol_dim1(reverse_bits(z))), by table.
inline uint32_t sobol_dim1_reversed(uint32_t z) {
    using sobol_detail::DIM1_TABLES;
    return DIM1_TABLES.r[0][z & 255u] ^ DIM1_TABLES.r[1][(z >> 8) & 255u] ^ DIM1_TABLES.r[2][(z >> 16) & 255u] ^
           DIM1_TABLES.r[3][z >> 24];
}

/// Nested uniform (Owen) scramble of a 32-bit fraction, keyed by seed.
inline uint32_t owen_scramble(uint32_t x, uint32_t seed) {
    using namespace sobol_detail;
    return reverse_bits(laine_karras(reverse_bits(x), seed));
}

class PixelSampler {
public:
    /// @param[in] scene_seed  scene-wide seed
    /// @param[in] frame       frame number
    /// @param[in] px,py       pixel coordinates
    PixelSampler(uint64_t scene_seed, int frame, int px, int py);
    PixelSampler() : m_seed(0) {}

    /// Begin sample `index` of this pixel: request numbering restarts.
    void start_sample(uint32_t index) {
        m_index_reversed = sobol_detail::reverse_bits(index);
        m_request = 0;
    }

    // Both requests compute exactly what the comments say, with the bit
    // reversals that cancel left out (see reference_2d / reference_1d).
    std::array<float, 2> get_2d() {
        using namespace sobol_detail;
        // One 64-bit hash per request keys the index shuffle and both scrambles.
        const uint64_t h = mix64(m_seed + m_request++);
        const uint32_t lo = static_cast<uint32_t>(h), hi = static_cast<uint32_t>(h >> 32);
        // Shuffled index i = owen_scramble(index, lo) = reverse_bits(z): the first
        // 2^k samples map onto one aligned block of 2^k Sobol points, which is
        // itself a (0,k,2)-net.
        const uint32_t z = laine_karras(m_index_reversed, lo);
        // x = owen_scramble(sobol_dim0(i), hi): the two reversals in between cancel.
        const uint32_t x = reverse_bits(laine_karras(reverse_bits(z), hi));
        // y = owen_scramble(sobol_dim1(i), ...) = reverse_bits(laine_karras(rev(dim1(rev(z)))).
        const uint32_t y = reverse_bits(laine_karras(sobol_dim1_reversed(z), (lo ^ hi) * 0x9E3779B9u + 0x7F4A7C15u));
        return {to_unit(x), to_unit(y)};
    }

    float get_1d() {
        using namespace sobol_detail;
        const uint64_t h = mix64(m_seed + m_request++);
        const uint32_t i = reverse_bits(laine_karras(m_index_reversed, static_cast<uint32_t>(h)));
        return to_unit(reverse_bits(laine_karras(i, static_cast<uint32_t>(h >> 32))));
    }

    /// The defining formulas of get_2d / get_1d, unoptimized (for tests).
    static std::array<float, 2> reference_2d(uint64_t pixel_seed, uint32_t request, uint32_t index) {
        using namespace sobol_detail;
        const uint64_t h = mix64(pixel_seed + request);
        const uint32_t lo = static_cast<uint32_t>(h), hi = static_cast<uint32_t>(h >> 32);
        const uint32_t i = owen_scramble(index, lo);
        const uint32_t x = owen_scramble(sobol_dim0(i), hi);
        const uint32_t y = owen_scramble(sobol_dim1(i), (lo ^ hi) * 0x9E3779B9u + 0x7F4A7C15u);
        return {to_unit(x), to_unit(y)};
    }
    static float reference_1d(uint64_t pixel_seed, uint32_t request, uint32_t index) {
        using namespace sobol_detail;
        const uint64_t h = mix64(pixel_seed + request);
        const uint32_t i = owen_scramble(index, static_cast<uint32_t>(h));
        return to_unit(owen_scramble(sobol_dim0(i), static_cast<uint32_t>(h >> 32)));
    }
    uint64_t pixel_seed() const { return m_seed; }

private:
    uint64_t m_seed;
    uint32_t m_index_reversed = 0;
    uint32_t m_request = 0;
};

}  // namespace render
