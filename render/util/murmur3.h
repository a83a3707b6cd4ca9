// Cryptomatte ids: MurmurHash3 (x86, 32-bit, seed 0), the hash Cryptomatte
// names in its metadata, as OpenEXR's IDManifest computes it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace render {

/// MurmurHash3_x86_32 of `bytes` with seed 0 (Imf::IDManifest::MurmurHash32).
uint32_t murmur3_32(std::string_view bytes);

/// Cryptomatte id of a name: the hash with exponent 0 or 255 avoided, so that
/// reading its bits as float32 gives a finite, normal number.
uint32_t cryptomatte_id(std::string_view name);
float cryptomatte_id_float(uint32_t id);

/// 8 lowercase hex digits of an id (manifest values).
std::string hex8(uint32_t id);

/// Metadata key of a Cryptomatte layer: first 7 hex digits of murmur3_32(layer name).
std::string cryptomatte_key(std::string_view layer_name);

}  // namespace render
