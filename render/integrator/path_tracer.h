// Pipeline role: render stage 3: traces each pixel's paths through the accel into
// one FrameImage (beauty and the AOVs).
// Unidirectional path tracing with next-event estimation (sun + environment),
// multiple importance sampling (power heuristic) and Russian roulette.
#pragma once

#include <memory>

#include "integrator/frame_image.h"
#include "world/render_scene.h"

namespace render {

struct RenderSettings {
    int width = 640, height = 360;
    int spp = 16;
    int max_path_length = 4;  ///< surface interactions per path (1 = direct light only)
    int rr_start = 3;         ///< Russian roulette from this interaction on
    bool preview = false;     ///< LOW-quality BVH with refit between frames
    bool motion_blur = true;  ///< use the camera shutter (2 Embree time steps)
    bool motion_vectors = true;
    bool transparent_background = false;  ///< camera rays that escape add no radiance
    int crypto_ranks = 4;                 ///< even, 0 = no Cryptomatte
    float clamp = 0;                      ///< max luminance of one sample (0 = off)
    int tile_size = 16;                   ///< rounded up to whole 4 x 4 packet blocks
    /// Final frames refit per-mesh BVHs once this many triangles deform (see AccelOptions).
    int64_t refit_final_triangles = 1'000'000;
    /// Blurred refitting scenes: swept-bounds geometry while pixels × spp <= this
    /// × blurred triangles (see AccelOptions).
    double sweep_samples_per_triangle = 0.5;
    /// Share instances' geometry through Embree instancing (AccelOptions::instancing).
    bool instancing = true;
    int64_t geometry_cache_mb = 0;   ///< shared-geometry cache budget (0 = a quarter of memory)
    double max_seam_fraction = 0.5;  ///< templates more seam than this stay flat (AccelOptions)
    /// Levels of detail for shared templates ([render] lod): each instance at
    /// the coarsest level whose geometric error projects within lod_max_pixels.
    bool lod = false;
    double lod_max_pixels = 0.5;

    /// Throws synth::Error (Exit::usage) on nonsense values.
    void validate() const;
};

/// Renders frames of one scene, reusing the Embree device, BVH buffers and
/// environment tables between frames. Not thread-safe itself (it is parallel inside).
class FrameRenderer {
public:
    /// The scene must outlive the renderer.
    FrameRenderer(const RenderScene& scene, const RenderSettings& settings);
    ~FrameRenderer();
    FrameRenderer(const FrameRenderer&) = delete;
    FrameRenderer& operator=(const FrameRenderer&) = delete;

    /// Evaluate the scene at `frame`, build the BVH and trace every pixel. Pixels
    /// depend only on (scene seed, frame, pixel, sample): not on threads, tiles or
    /// which other frames this renderer has rendered.
    FrameImage render(int frame);

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

/// One frame, without reuse.
FrameImage render_frame(const RenderScene& scene, int frame, const RenderSettings& settings);

}  // namespace render
