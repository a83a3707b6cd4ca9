// A fast 64-bit content hash for cache keys (not cryptographic).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace synth {

/// Streaming hasher: feed bytes in any split, get the same digest.
class Hasher {
public:
    Hasher& add(const void* data, size_t bytes);
    Hasher& add(std::string_view s) { return add(s.data(), s.size()); }
    template <typename T>
    Hasher& add_pod(const T& v) {
        return add(&v, sizeof(T));
    }
    uint64_t digest() const;
    /// 16 lowercase hex digits.
    std::string hex() const;

private:
    uint64_t m_lanes[4] = {0x9E3779B97F4A7C15ull, 0xC2B2AE3D27D4EB4Full, 0x165667B19E3779F9ull, 0x27D4EB2F165667C5ull};
    uint8_t m_tail[32] = {};
    size_t m_tail_len = 0;
    uint64_t m_total = 0;
};

uint64_t hash_bytes(const void* data, size_t bytes);

}  // namespace synth
