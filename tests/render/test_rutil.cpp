// Sampler and hash: the properties the renderer relies on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "util/murmur3.h"
#include "util/sampler.h"
#include "util/vec.h"

using namespace render;

TEST(Murmur3, ReferenceVectors) {
    // Published MurmurHash3_x86_32 test values (seed 0), through OpenEXR's IDManifest.
    EXPECT_EQ(murmur3_32(""), 0u);
    EXPECT_EQ(murmur3_32("hello"), 0x248bfa47u);
    EXPECT_EQ(murmur3_32("The quick brown fox jumps over the lazy dog"), 0x2e4ff723u);
}

TEST(Murmur3, CryptomatteSpecificationExamples) {
    // Cryptomatte specification 1.1.0: the manifest ids of its examples.
    EXPECT_EQ(hex8(cryptomatte_id("bunny")), "13851a76");
    EXPECT_EQ(hex8(cryptomatte_id("default")), "42c9679f");
    EXPECT_EQ(hex8(cryptomatte_id("bunny_porcelain_mat")), "b24b26d4");
    // (The spec's metadata keys, "adb0a84" and the like, are examples, not hashes.)
}

TEST(Murmur3, CryptomatteIdsAreFiniteFloats) {
    for (int i = 0; i < 2000; ++i) {
        uint32_t id = cryptomatte_id("object" + std::to_string(i));
        float f = cryptomatte_id_float(id);
        EXPECT_TRUE(std::isnormal(f)) << i;
        EXPECT_EQ(hex8(id).size(), 8u);
    }
    EXPECT_EQ(cryptomatte_key("CryptoInstance").size(), 7u);
    EXPECT_EQ(cryptomatte_key("CryptoInstance"), hex8(murmur3_32("CryptoInstance")).substr(0, 7));
}

TEST(Sobol, Dimension1IsTheKnownSequence) {
    // Second Sobol dimension in natural order (v = 1/2, 3/4, 5/8, ...):
    // x_i = xor of v_k over the set bits of i.
    const double expect[8] = {0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875};
    for (uint32_t i = 0; i < 8; ++i) EXPECT_DOUBLE_EQ(sobol_dim1(i) * 0x1p-32, expect[i]) << i;
}

// Every power-of-two prefix of one 2D request is a (0,m,2)-net: each elementary
// box of area 1/2^m holds exactly one point.
TEST(PixelSampler, TwoDimensionalRequestsAreStratified) {
    for (int pixel = 0; pixel < 6; ++pixel) {
        PixelSampler s(42, 3, pixel, 2 * pixel + 1);
        const int m = 6, n = 1 << m;
        for (int request = 0; request < 5; ++request) {
            std::vector<std::array<float, 2>> pts;
            for (int i = 0; i < n; ++i) {
                s.start_sample(uint32_t(i));
                std::array<float, 2> p{};
                for (int r = 0; r <= request; ++r) p = s.get_2d();
                pts.push_back(p);
            }
            for (int a = 0; a <= m; ++a) {
                const int nx = 1 << a, ny = 1 << (m - a);
                std::vector<int> count(size_t(nx) * ny, 0);
                for (auto& p : pts) {
                    ASSERT_GE(p[0], 0.0f);
                    ASSERT_LT(p[0], 1.0f);
                    ++count[size_t(int(p[1] * ny)) * nx + int(p[0] * nx)];
                }
                for (int c : count) ASSERT_EQ(c, 1) << "pixel " << pixel << " request " << request << " a " << a;
            }
        }
    }
}

TEST(PixelSampler, StreamsDependOnSeedFramePixel) {
    auto first = [](uint64_t seed, int frame, int x, int y) {
        PixelSampler s(seed, frame, x, y);
        s.start_sample(0);
        return s.get_2d();
    };
    std::set<std::array<float, 2>> seen;
    seen.insert(first(1, 0, 0, 0));
    seen.insert(first(2, 0, 0, 0));
    seen.insert(first(1, 1, 0, 0));
    seen.insert(first(1, 0, 1, 0));
    seen.insert(first(1, 0, 0, 1));
    EXPECT_EQ(seen.size(), 5u);
    EXPECT_EQ(first(9, 4, 3, 2), first(9, 4, 3, 2));
}

// The sampler leaves out bit reversals that cancel; it must still compute the
// defining formulas exactly, for any index (high bits included) and request.
TEST(PixelSampler, FastPathEqualsTheDefiningFormulas) {
    PixelSampler s(5, 17, 311, 97);
    const uint32_t indices[] = {0, 1, 2, 3, 7, 255, 256, 65535, 65536, 0x12345678u, 0xFFFFFFFFu};
    for (uint32_t index : indices) {
        s.start_sample(index);
        for (uint32_t request = 0; request < 12; ++request) {
            if (request % 3 == 2) {
                EXPECT_EQ(s.get_1d(), PixelSampler::reference_1d(s.pixel_seed(), request, index));
            } else {
                EXPECT_EQ(s.get_2d(), PixelSampler::reference_2d(s.pixel_seed(), request, index));
            }
        }
    }
}

TEST(Vec, SincosTurnsMatchesTheLibraryEverywhere) {
    double worst = 0;
    for (int k = 0; k <= 1 << 16; ++k) {
        const float u = float(k) / float(1 << 16);
        float s, c;
        sincos_turns(u, s, c);
        const double a = 2 * M_PI * double(u);
        worst = std::max({worst, std::abs(s - std::sin(a)), std::abs(c - std::cos(a))});
    }
    EXPECT_LT(worst, 1e-6);
    float s, c;
    sincos_turns(0.25f, s, c);  // quadrant boundaries land on the axes
    EXPECT_NEAR(s, 1.0f, 1e-6f);
    EXPECT_NEAR(c, 0.0f, 1e-6f);
}
