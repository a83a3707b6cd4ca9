// Shared geometry through Embree two-level instancing (one level: Debian's
// Embree 3.13 instances scenes of geometry, not scenes of instances).
//
// Every instance of a template shows, per vertex group, a mix of source frames
// (GroupMix). A template is split once into parts: per group, the triangles
// whose vertices (and their one-rings, so vertex normals are exact) only that
// group moves; and the connected pieces of the rest, the seam bands, each
// depending on the few groups blended there. A part's local geometry is then a
// pure function of the mixes of its groups, so it is keyed by them: one
// bottom-level scene per distinct key (template, part, mixes at shutter open
// and close), built lazily in parallel, kept across frames and LRU-evicted
// under a byte budget. Per frame only the top-level scene of instances is
// rebuilt. With motion vectors, the positions one frame on are the next
// frame's geometry, so unblurred they are built as its scenes a frame ahead.
// Geometry is unique per frame only where mixes are: blends of transitions
// and, unless whole instances play in step, seam bands.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "camera/camera.h"
#include "embree/device.h"
#include "world/render_scene.h"

struct RTCSceneTy;
struct RTCGeometryTy;

namespace render {

struct AccelObject;

/// One part of a template (see above), in part-local vertex numbering.
struct TemplatePart {
    std::vector<int32_t> groups;    ///< the groups whose mixes decide it (ascending)
    std::vector<int32_t> vertices;  ///< template vertices evaluated: those of its triangles, then normal support
    std::vector<std::array<int32_t, 3>> triangles;  ///< part-local
    std::vector<int32_t> source_triangles;          ///< template triangle of each part triangle
    /// Triangles incident to the part's vertices (part-local, template order):
    /// what its area-weighted vertex normals sum, as the flat path sums them.
    std::vector<std::array<int32_t, 3>> normal_triangles;
    bool seam = false;   ///< a seam band (several groups), not one group's own
    bool still = false;  ///< every source frame has the same positions here
};

/// Split a template into parts. Every triangle is in exactly one part.
std::vector<TemplatePart> split_template(const AnimatedTemplate& tmpl);

/// Level-of-detail choice: per instance and frame, the coarsest level of its
/// template whose geometric error (TemplateLevel::error, scaled by the
/// instance's transform) projects to at most `max_pixels` on the film.
struct LodChoice {
    bool enabled = false;
    double max_pixels = 0.5;
    int width = 0, height = 0;  ///< film size in pixels
};

/// Upper bound, in pixels of a width by height film, of how far a
/// displacement of `length` world units at any point of the sphere (center,
/// radius) in view moves that point's image: f * sqrt(1 + tx^2 + ty^2) *
/// length / z_min, with f the focal length in pixels, tx, ty the tangents of
/// the half field of view and z_min the sphere's nearest depth; +inf when the
/// sphere reaches the camera plane.
double projected_pixels(const CameraState& cam, int width, int height, Vec3 center, float radius, double length);

/// Upper bound of how much the 3 by 4 row-major transform `xf` stretches a
/// length (its largest singular value, bounded by Gershgorin on A^T A).
float max_stretch(const float xf[12]);

/// The coarsest level (1-based into `errors`, 0 = the full template) whose
/// error times `stretch` projects within `max_pixels` for the sphere; errors
/// are non-decreasing.
int choose_level(const std::vector<float>& errors, float stretch, const CameraState& cam, int width, int height,
                 Vec3 center, float radius, double max_pixels);

/// What sharing achieved in one update (the accel's last frame).
struct SharingStats {
    int64_t references = 0;        ///< (instance, part) pairs drawn
    int64_t distinct = 0;          ///< distinct bottom-level scenes they use
    int64_t built = 0;             ///< scenes built in this update: for this frame, and with motion vectors
                                   ///< the next one's (or, blurred, its positions), needed for them
    int64_t triangles_drawn = 0;   ///< triangles of all references (= the flat scene's)
    int64_t triangles_stored = 0;  ///< triangles of the distinct scenes
    int64_t triangles_unique = 0;  ///< triangles of scenes only one reference uses
    int64_t triangles_seam = 0;    ///< triangles drawn from seam parts
    int64_t triangles_blend = 0;   ///< triangles drawn from transition blends (more frames than playback)
    int64_t cache_bytes = 0;       ///< estimated bytes held by the cache after the update
    int64_t evicted = 0;           ///< entries evicted in this update
    int64_t coarse = 0;            ///< instances drawn at a coarser level of detail
    int64_t triangles_full = 0;    ///< triangles drawn had every instance been at full detail
};

/// The shared-geometry half of a SceneAccel: owns the bottom-level scenes and
/// the top-level instance geometries of the scene's animated meshes.
class SharedGeometry {
public:
    /// Appends one instance geometry per (mesh, part) of every mesh with
    /// `animated` and `state` to `top` (geomIDs from objects.size() on) and one
    /// AccelObject each to `objects`. `mesh_of_object` gets the mesh index per object.
    /// Only meshes whose template has at most max_seam_fraction of its
    /// triangles in seam parts are instanced (shares() tells which).
    SharedGeometry(Device& device, const RenderScene& scene, RTCSceneTy* top, bool blurred, bool motion_vectors,
                   int64_t cache_bytes, double max_seam_fraction, const LodChoice& lod,
                   std::vector<AccelObject>& objects, std::vector<int>& mesh_of_object);
    /// Whether a template is shared under a seam limit (splits it: cache the answer).
    static bool worth_sharing(const std::vector<TemplatePart>& parts, double max_seam_fraction);
    ~SharedGeometry();
    SharedGeometry(const SharedGeometry&) = delete;
    SharedGeometry& operator=(const SharedGeometry&) = delete;

    /// Points every object at its geometry for the shutter [t_open, t_close]
    /// (building what is missing), sets and commits the instance geometries;
    /// the caller commits the top-level scene. Throws synth::Error (Exit::data)
    /// on non-finite positions, naming the lowest-numbered mesh showing them.
    void update(double t_open, double t_close, std::vector<AccelObject>& objects);

    const SharingStats& stats() const { return m_stats; }
    int64_t num_instanced_meshes() const { return int64_t(m_meshes.size()); }

    struct Entry;

private:
    struct TemplateInfo;
    struct Ref;
    struct Frame;
    TemplateInfo& level_info(const Frame& f, size_t local_mesh);
    // update()'s phases, in order.
    void update_states(Frame& f);
    void update_levels(Frame& f);
    void update_keys(Frame& f);
    void update_lookup(Frame& f);
    void update_build(Frame& f);
    void update_instances(Frame& f, std::vector<AccelObject>& objects);
    void update_stats(Frame& f);
    Device& m_device;
    const RenderScene& m_scene;
    bool m_blurred, m_motion_vectors;
    LodChoice m_lod;
    int64_t m_budget;
    std::vector<std::unique_ptr<TemplateInfo>> m_templates;
    std::vector<int> m_meshes;                                 ///< instanced mesh indices
    std::vector<int> m_mesh_template;                          ///< per instanced mesh: index into m_templates
    std::vector<Ref> m_refs;                                   ///< per (instanced mesh, part slot), object order
    std::vector<uint8_t> m_enabled;                            ///< per ref: its instance geometry is enabled
    std::vector<RTCGeometryTy*> m_instances;                   ///< per ref
    std::vector<std::array<float, 12>> m_xform, m_xform_next;  ///< per ref
    std::unordered_map<std::string, std::unique_ptr<Entry>> m_cache;
    size_t m_first_object = 0;  ///< object (and top-level geomID) of the first ref
    int64_t m_bytes = 0;
    bool m_warned = false;
    uint64_t m_serial = 0;
    SharingStats m_stats;
};

/// Default geometry cache budget: a quarter of the machine's memory.
int64_t default_geometry_cache_bytes();

}  // namespace render
