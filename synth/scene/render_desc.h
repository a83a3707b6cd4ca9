// What the scene file says of the picture: [camera] and its keys, the sun,
// and [render] (scene_desc.h gathers the whole description).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "scene/desc_basics.h"

namespace synth {

/// One camera key; fields not written take the [camera] base values.
struct CameraKey {
    FileLoc loc;
    int frame = 0;
    Vec3d position = {0, 0, 0};
    Vec3d look_at = {0, 0, 0};
    double fov_deg = 40.0;
};

struct CameraDesc {
    FileLoc loc;
    Vec3d position = {0, 6, -45};
    Vec3d look_at = {0, 1, 0};
    Vec3d up = {0, 1, 0};
    double fov_deg = 40.0;        ///< vertical field of view, (0, 180)
    double aperture = 0.0;        ///< lens diameter in metres; 0 = pinhole
    double focus_distance = 0.0;  ///< metres; 0 = |look_at - position|
    std::vector<CameraKey> keys;  ///< optional animation, frames strictly increasing
};

struct SunDesc {
    Vec3d direction = {0.3, 1.0, -0.5};  ///< towards the sun (normalised on read)
    double angular_diameter_deg = 0.53;
    double intensity = 3.0;
};

/// What camera rays that escape show: the sky as opaque content, or nothing (alpha 0).
enum class Background { sky, transparent };
/// The ground plane: rendered, a shadow catcher (only its shadowing, as the
/// `shadow` channel; out of RGB and A), or left out of the scene.
enum class GroundMode { visible, shadow_catcher, hidden };

struct RenderDesc {
    FileLoc loc;
    int width = 1280;
    int height = 720;
    int spp = 64;
    int max_depth = 8;
    /// Budget of the renderer's shared-geometry cache in MB (0 = a quarter of memory).
    int64_t geometry_cache_mb = 0;
    bool lod = false;  ///< levels of detail for shared instances (render only)
    SunDesc sun;
    std::filesystem::path environment;  ///< optional lat-long HDR/EXR (resolved), empty = sky colour
    FileLoc environment_loc;            ///< where `environment` is written
    double environment_intensity = 1.0;
    double exposure = 0.0;  ///< EV stops
    double shutter = 0.0;   ///< motion-blur shutter as a fraction of a frame, [0, 1]
    bool dwaa = false;      ///< lossy DWAA for beauty RGB (data channels stay lossless)
    double dwaa_level = 45.0;
    /// Budget caps of run / backlot-render (refused above unless --force):
    /// estimated peak memory (0 = this machine's physical memory) and rays.
    double max_memory_gb = 0.0;
    double max_rays = 1e15;
    Background background = Background::sky;
    GroundMode ground = GroundMode::visible;
};

}  // namespace synth
