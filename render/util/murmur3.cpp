#include "util/murmur3.h"

#include <cstdio>
#include <cstring>

namespace render {
namespace {
inline uint32_t rotl(uint32_t x, int r) { return (x << r) | (x >> (32 - r)); }
}  // namespace

uint32_t murmur3_32(std::string_view bytes, uint32_t seed) {
    const uint32_t c1 = 0xcc9e2d51u, c2 = 0x1b873593u;
    const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
    const size_t len = bytes.size();
    const size_t blocks = len / 4;
    uint32_t h = seed;
    for (size_t i = 0; i < blocks; ++i) {
        // Blocks are read little-endian, as the reference does on x86.
        uint32_t k = uint32_t(data[i * 4]) | uint32_t(data[i * 4 + 1]) << 8 |
                     uint32_t(data[i * 4 + 2]) << 16 | uint32_t(data[i * 4 + 3]) << 24;
        k *= c1;
        k = rotl(k, 15);
        k *= c2;
        h ^= k;
        h = rotl(h, 13);
        h = h * 5 + 0xe6546b64u;
    }
    const uint8_t* tail = data + blocks * 4;
    uint32_t k = 0;
    switch (len & 3) {
        case 3: k ^= uint32_t(tail[2]) << 16; [[fallthrough]];
        case 2: k ^= uint32_t(tail[1]) << 8; [[fallthrough]];
        case 1:
            k ^= tail[0];
            k *= c1;
            k = rotl(k, 15);
            k *= c2;
            h ^= k;
    }
    h ^= static_cast<uint32_t>(len);
    h ^= h >> 16;
    h *= 0x85ebca6bu;
    h ^= h >> 13;
    h *= 0xc2b2ae35u;
    h ^= h >> 16;
    return h;
}

uint32_t cryptomatte_id(std::string_view name) {
    uint32_t h = murmur3_32(name, 0);
    uint32_t exponent = (h >> 23) & 255u;
    if (exponent == 0 || exponent == 255) h ^= 1u << 23;
    return h;
}

float cryptomatte_id_float(uint32_t id) {
    float f;
    std::memcpy(&f, &id, 4);
    return f;
}

std::string hex8(uint32_t id) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%08x", id);
    return buf;
}

std::string cryptomatte_key(std::string_view layer_name) {
    return hex8(murmur3_32(layer_name, 0)).substr(0, 7);
}

}  // namespace render
