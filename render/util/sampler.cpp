#include "util/sampler.h"

namespace render {

PixelSampler::PixelSampler(uint64_t scene_seed, int frame, int px, int py) {
    uint64_t h = mix64(scene_seed ^ 0x5bd1e995ull);
    h = mix64(h ^ static_cast<uint32_t>(frame));
    h = mix64(h ^ (uint64_t(static_cast<uint32_t>(py)) << 32 | static_cast<uint32_t>(px)));
    m_seed = h;
}

}  // namespace render
