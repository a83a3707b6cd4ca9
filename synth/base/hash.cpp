#include "base/hash.h"

#include <cstdio>
#include <cstring>

namespace synth {
namespace {
inline uint64_t rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
inline uint64_t mix_lane(uint64_t acc, uint64_t v) {
    acc += v * 0xC2B2AE3D27D4EB4Full;
    acc = rotl(acc, 31);
    return acc * 0x9E3779B97F4A7C15ull;
}
inline uint64_t load64(const uint8_t* p) {
    uint64_t v;
    std::memcpy(&v, p, 8);
    return v;
}
inline uint64_t finalize(uint64_t h) {
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 33;
    h *= 0xC4CEB9FE1A85EC53ull;
    h ^= h >> 33;
    return h;
}
}  // namespace

Hasher& Hasher::add(const void* data, size_t bytes) {
    if (bytes == 0) return *this;  // data may be null for empty buffers
    const uint8_t* p = static_cast<const uint8_t*>(data);
    m_total += bytes;
    // Fill the pending 32-byte block first so block boundaries never depend on the split.
    if (m_tail_len) {
        size_t take = std::min(bytes, 32 - m_tail_len);
        std::memcpy(m_tail + m_tail_len, p, take);
        m_tail_len += take;
        p += take;
        bytes -= take;
        if (m_tail_len < 32) return *this;
        for (int i = 0; i < 4; ++i) m_lanes[i] = mix_lane(m_lanes[i], load64(m_tail + 8 * i));
        m_tail_len = 0;
    }
    while (bytes >= 32) {
        for (int i = 0; i < 4; ++i) m_lanes[i] = mix_lane(m_lanes[i], load64(p + 8 * i));
        p += 32;
        bytes -= 32;
    }
    std::memcpy(m_tail, p, bytes);
    m_tail_len = bytes;
    return *this;
}

uint64_t Hasher::digest() const {
    uint64_t h = rotl(m_lanes[0], 1) + rotl(m_lanes[1], 7) + rotl(m_lanes[2], 12) + rotl(m_lanes[3], 18);
    h ^= m_total * 0x9E3779B97F4A7C15ull;
    for (size_t i = 0; i < m_tail_len; ++i) h = mix_lane(h, m_tail[i] + (uint64_t(i) << 8));
    return finalize(h);
}

std::string Hasher::hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(digest()));
    return buf;
}

uint64_t hash_bytes(const void* data, size_t bytes) { return Hasher().add(data, bytes).digest(); }

}  // namespace synth
