#include "util/murmur3.h"

#include <ImfIDManifest.h>

#include <cstdio>
#include <cstring>

namespace render {
uint32_t murmur3_32(std::string_view bytes) { return Imf::IDManifest::MurmurHash32(std::string(bytes)); }

uint32_t cryptomatte_id(std::string_view name) {
    uint32_t h = murmur3_32(name);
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

std::string cryptomatte_key(std::string_view layer_name) { return hex8(murmur3_32(layer_name)).substr(0, 7); }

}  // namespace render
