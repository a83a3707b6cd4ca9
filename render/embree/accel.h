// Pipeline role: render stage 2, per frame: Embree's geometry refilled from the RenderScene
// at the frame's times, for the integrator's rays.
// One flat Embree scene per render: every mesh is a triangle geometry over
// shared, padded vertex buffers that are refilled each frame (in parallel) and
// rebuilt (final frames: MEDIUM quality) or refitted (previews: LOW + dynamic).
// Refitting scenes give blurred moving meshes a swept-bounds user geometry
// instead, since Embree 3 cannot refit two-time-step triangles (accel.cpp).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "embree/device.h"
#include "embree/shared_geometry.h"
#include "world/render_scene.h"

struct RTCSceneTy;

namespace render {

struct AccelOptions {
    bool preview = false;        ///< LOW quality + refit instead of a MEDIUM rebuild
    bool motion_blur = true;     ///< 2 time steps (shutter open/close) for moving meshes
    bool motion_vectors = true;  ///< keep positions one frame later for motion vectors
    /// Final frames of scenes with at least this many deforming triangles refit
    /// per-mesh BVHs under a MEDIUM top level instead of rebuilding one flat
    /// MEDIUM BVH: ~10x cheaper per frame (1,000 bamboo clumps, 8.7 M triangles:
    /// under 0.4 s instead of 3.4 s on 2 cores) for somewhat slower rays. With
    /// motion blur such scenes refit shutter-swept bounds (0.3-0.6 s instead of
    /// 3-4 s) and intersect the triangles at the ray's time in a callback
    /// (single rays ~25-40 % slower than Embree's motion-blur triangles).
    int64_t refit_final_triangles = 1'000'000;
    /// Camera samples a final frame traces (pixels × spp; 0 = unknown). The
    /// swept geometry saves ~0.35 µs of BVH work per blurred triangle but costs
    /// ~0.7 µs more per sample traced through it (1,000 bamboo clumps: faster at
    /// 320×180×8, slower at 640×360×32), so final frames use it only while
    /// samples <= sweep_samples_per_triangle × blurred triangles; previews always do.
    int64_t samples_per_frame = 0;
    double sweep_samples_per_triangle = 0.5;
    /// Meshes that are instances of an AnimatedTemplate share bottom-level
    /// scenes by (template, part, source-frame mix) under a top level of
    /// instances (shared_geometry.h); false = one flat scene, as before.
    bool instancing = true;
    /// Budget of the shared-geometry cache (0 = a quarter of the machine's memory).
    int64_t geometry_cache_bytes = 0;
    /// Templates with more of their triangles in seam bands than this fraction
    /// stay flat: seams depend on several groups' frames, so they are almost
    /// never shared, and thousands of tiny per-instance scenes cost more than
    /// refitting one flat scene (20,000 flags: 4-5 s instead of 3.2 s a frame).
    double max_seam_fraction = 0.5;
    /// Shared templates with levels of detail draw each instance at the
    /// coarsest level whose error projects within lod.max_pixels (shared_geometry.h).
    LodChoice lod;
};

/// What the integrator needs per Embree geometry (geomID = index).
struct AccelObject {
    const Mesh* mesh = nullptr;  ///< null for the ground plane
    int material = 0, instance = -1, template_id = -1;
    int num_vertices = 0;
    const std::array<int32_t, 3>* triangles = nullptr;
    bool moving = false;                ///< has distinct open/close/next buffers
    const float* open = nullptr;        ///< N by 3 at shutter open
    const float* close = nullptr;       ///< N by 3 at shutter close (== open when not blurred)
    const float* next = nullptr;        ///< N by 3 one frame after open (== open when static)
    const float* normals = nullptr;     ///< N by 3 unit vertex normals at open (null = flat)
    const float* corner_uvs = nullptr;  ///< T by 3 by 2 (null = no UVs)
    int num_triangles = 0;
    /// Shared (instanced) geometry: the buffers above are local; these 3 by 4
    /// row-major transforms take them to world space at shutter open and one
    /// frame later. Null: the buffers are in world space. Embree reports the
    /// hit's Ng in this local space too.
    const float* xform = nullptr;
    const float* xform_next = nullptr;
    bool shared = false;
};

class SceneAccel {
public:
    SceneAccel(Device& device, const RenderScene& scene, const AccelOptions& options);
    ~SceneAccel();
    SceneAccel(const SceneAccel&) = delete;
    SceneAccel& operator=(const SceneAccel&) = delete;

    /// Evaluate every moving mesh for `frame` (parallel), validate every value
    /// finite (throws synth::Error Exit::data naming the mesh), then commit.
    /// When refitting, the BVHs are first built with the meshes at frame 0 and
    /// then only refitted, so their topology, and every hit, is the same whatever
    /// frames this accel rendered before.
    void update(double frame);

    RTCSceneTy* handle() const { return m_rtc; }
    int num_objects() const { return static_cast<int>(m_objects.size()); }
    const AccelObject& object(unsigned geom_id) const { return m_objects[geom_id]; }
    /// The object a hit is on: its top-level instance, else its geometry.
    unsigned object_index(unsigned geom_id, unsigned inst_id) const {
        return inst_id != 0xFFFFFFFFu ? inst_id : geom_id;  // RTC_INVALID_GEOMETRY_ID
    }
    /// Sharing achieved by the last update (null: no shared geometry).
    const SharingStats* sharing() const { return m_shared ? &m_shared->stats() : nullptr; }
    /// Ground plane geometry id (-1 = none); its name is scene.ground.name.
    int ground_id() const { return m_ground_id; }
    bool blurred() const { return m_blurred; }
    /// Whether moving meshes are refitted (preview, or a large final scene).
    bool refits() const { return m_refit; }
    /// Seconds spent in the last update: evaluation and BVH commit.
    double last_eval_seconds() const { return m_eval_s; }
    double last_build_seconds() const { return m_build_s; }

    struct Storage;  ///< per-geometry buffers (public for accel.cpp's Embree callbacks)

private:
    /// Attaches one flat geometry (swept: a user geometry over the shutter) and its buffers.
    void add_object(AccelObject obj, std::unique_ptr<Storage> st, const float* static_pos, bool sweep);
    Device& m_device;
    const RenderScene& m_render_scene;
    AccelOptions m_options;
    RTCSceneTy* m_rtc = nullptr;
    std::vector<AccelObject> m_objects;
    std::vector<std::unique_ptr<Storage>> m_storage;  ///< per object (null for shared objects)
    std::unique_ptr<SharedGeometry> m_shared;
    int m_ground_id = -1;
    bool m_blurred = false;
    bool m_committed = false;
    bool m_refit = false;
    void update_at(double frame);
    double m_eval_s = 0, m_build_s = 0;
};

}  // namespace render
