// The result of rendering one frame: beauty and every compositing pass, as flat
// row-major arrays (row 0 at the top), ready for the EXR writer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "util/vec.h"

namespace render {

struct FrameImage {
    int width = 0, height = 0;
    int frame = 0;  ///< 0-based scene frame (file and header numbers add start_frame)
    int spp = 0;
    uint64_t seed = 0;
    std::string scene_name;

    /// H by W by 4, linear, premultiplied: RGB sums every sample's radiance / spp,
    /// A = fraction of samples that hit opaque content (geometry, or the sky
    /// unless the background is transparent; never a shadow-catcher ground).
    std::vector<float> rgba;
    std::vector<float> depth;     ///< H by W, nearest view depth (FLT_MAX where nothing was hit)
    std::vector<float> normal;    ///< H by W by 3, world shading normal facing the camera (mean)
    std::vector<float> albedo;    ///< H by W by 3 (mean over hits)
    std::vector<float> position;  ///< H by W by 3, world position (mean over hits)
    /// H by W by 4 screen offsets in pixels, image axes (x right, y down), of the
    /// first-hit surface point: (prev.x, prev.y, next.x, next.y) = where that
    /// point is one frame earlier / later minus where it is now (mean over hits).
    std::vector<float> motion;
    /// H by W, shadow-catcher ground only: 1 = fully shadowed, 0 = lit,
    /// weighted by the ground's coverage (empty when there is no shadow catcher).
    std::vector<float> shadow;

    /// Cryptomatte ranks per pixel: H by W by ranks by {id bits as float, coverage},
    /// ranks sorted by coverage. Layer k holds ranks 2k, 2k+1 as r,g,b,a.
    int crypto_ranks = 0;
    std::vector<float> crypto_instance, crypto_template;
    std::vector<std::string> instance_names, template_names;  ///< manifests

    Mat4 world_to_camera, world_to_ndc;  ///< at the frame time (column-vector convention)

    double render_seconds = 0;     ///< tracing time
    double build_seconds = 0;      ///< mesh evaluation + BVH
    uint64_t rays = 0;             ///< camera, bounce and shadow rays traced
    uint64_t dropped_samples = 0;  ///< non-finite path results discarded

    size_t pixels() const { return size_t(width) * height; }
};

}  // namespace render
