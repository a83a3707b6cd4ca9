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

namespace render {

/// 64-bit mix (SplitMix64 finalizer).
uint64_t mix64(uint64_t x);

/// Sobol dimension 0 (van der Corput) and 1 of index i, as 32-bit fractions.
uint32_t sobol_dim0(uint32_t i);
uint32_t sobol_dim1(uint32_t i);

/// Nested uniform (Owen) scramble of a 32-bit fraction, keyed by seed.
uint32_t owen_scramble(uint32_t x, uint32_t seed);

class PixelSampler {
public:
    /// @param[in] scene_seed  scene-wide seed
    /// @param[in] frame       frame number
    /// @param[in] px,py       pixel coordinates
    PixelSampler(uint64_t scene_seed, int frame, int px, int py);

    /// Begin sample `index` of this pixel: request numbering restarts.
    void start_sample(uint32_t index) {
        m_index = index;
        m_request = 0;
    }
    float get_1d();
    std::array<float, 2> get_2d();

private:
    uint64_t m_seed;
    uint32_t m_index = 0;
    uint32_t m_request = 0;
};

}  // namespace render
