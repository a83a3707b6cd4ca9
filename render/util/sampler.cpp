#include "util/sampler.h"

namespace render {
namespace {

// Sobol dimension 1 from the primitive polynomial x + 1: m_k = 2 m_{k-1} xor m_{k-1}
// (m = 1, 3, 5, 15, 17, 51, ...), v_k = m_k << (32 - k).
struct Dim1Matrix {
    uint32_t v[32];
    constexpr Dim1Matrix() : v() {
        uint32_t m = 1;
        for (int k = 1; k <= 32; ++k) {
            if (k > 1) m = (m << 1) ^ m;
            v[k - 1] = m << (32 - k);
        }
    }
};
constexpr Dim1Matrix DIM1;

inline uint32_t reverse_bits(uint32_t x) {
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
    x = ((x >> 8) & 0x00FF00FFu) | ((x & 0x00FF00FFu) << 8);
    return (x >> 16) | (x << 16);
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

}  // namespace

uint64_t mix64(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

uint32_t sobol_dim0(uint32_t i) { return reverse_bits(i); }

uint32_t sobol_dim1(uint32_t i) {
    uint32_t r = 0;
    for (int k = 0; i; i >>= 1, ++k)
        if (i & 1u) r ^= DIM1.v[k];
    return r;
}

uint32_t owen_scramble(uint32_t x, uint32_t seed) {
    return reverse_bits(laine_karras(reverse_bits(x), seed));
}

PixelSampler::PixelSampler(uint64_t scene_seed, int frame, int px, int py) {
    uint64_t h = mix64(scene_seed ^ 0x5bd1e995ull);
    h = mix64(h ^ static_cast<uint32_t>(frame));
    h = mix64(h ^ (uint64_t(static_cast<uint32_t>(py)) << 32 | static_cast<uint32_t>(px)));
    m_seed = h;
}

std::array<float, 2> PixelSampler::get_2d() {
    uint64_t h = mix64(m_seed + m_request++);
    // Shuffle the index: the first 2^k samples map onto one aligned block of 2^k
    // Sobol points, which is itself a (0,k,2)-net.
    uint32_t i = owen_scramble(m_index, static_cast<uint32_t>(h));
    uint64_t h2 = mix64(h);
    uint32_t x = owen_scramble(sobol_dim0(i), static_cast<uint32_t>(h2));
    uint32_t y = owen_scramble(sobol_dim1(i), static_cast<uint32_t>(h2 >> 32));
    return {to_unit(x), to_unit(y)};
}

float PixelSampler::get_1d() {
    uint64_t h = mix64(m_seed + m_request++);
    uint32_t i = owen_scramble(m_index, static_cast<uint32_t>(h));
    return to_unit(owen_scramble(sobol_dim0(i), static_cast<uint32_t>(h >> 32)));
}

}  // namespace render
