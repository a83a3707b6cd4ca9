#include "embree/shared_geometry.h"
#include "embree/vertex_normals.h"

#include <embree3/rtcore.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numeric>

#include "base/error.h"
#include "base/log.h"
#include "base/parallel.h"
#include "embree/accel.h"

namespace render {
namespace {

using Tri = std::array<int32_t, 3>;
constexpr float MAX_COORD = 1e18f;  // as accel.cpp: Embree drops larger coordinates silently

int find_root(std::vector<int32_t>& parent, int32_t v) {
    while (parent[size_t(v)] != v) {
        parent[size_t(v)] = parent[size_t(parent[size_t(v)])];
        v = parent[size_t(v)];
    }
    return v;
}

bool same_mix(const GroupMix& a, const GroupMix& b) {
    if (a.n != b.n) return false;
    for (int k = 0; k < a.n; ++k)
        if (a.frame[k] != b.frame[k] || std::memcmp(&a.weight[k], &b.weight[k], sizeof(float)) != 0) return false;
    return true;
}

void append_mix(std::string& key, const GroupMix& m) {
    key.push_back(char(m.n));
    for (int k = 0; k < m.n; ++k) {
        key.append(reinterpret_cast<const char*>(&m.frame[k]), sizeof(int32_t));
        key.append(reinterpret_cast<const char*>(&m.weight[k]), sizeof(float));
    }
}

// Vertex -> incident triangles (CSR, ascending triangle order).
void incident_triangles(const std::vector<Tri>& tris, int N, std::vector<int32_t>& inc_start,
                        std::vector<int32_t>& inc) {
    inc_start.assign(size_t(N) + 1, 0);
    for (const Tri& tr : tris)
        for (int k = 0; k < 3; ++k) inc_start[size_t(tr[size_t(k)]) + 1]++;
    for (int v = 0; v < N; ++v) inc_start[size_t(v) + 1] += inc_start[size_t(v)];
    inc.resize(size_t(inc_start[size_t(N)]));
    {
        std::vector<int32_t> fill(inc_start.begin(), inc_start.end() - 1);
        for (size_t i = 0; i < tris.size(); ++i)
            for (int k = 0; k < 3; ++k) inc[size_t(fill[size_t(tris[i][size_t(k)])]++)] = int32_t(i);
    }
}

}  // namespace

int64_t default_geometry_cache_bytes() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || page <= 0) return int64_t(2) << 30;
    return int64_t(pages) * page / 4;
}

std::vector<TemplatePart> split_template(const AnimatedTemplate& t) {
    const int N = t.num_vertices;
    const auto& tris = t.triangles;
    // The group that alone moves each vertex (-1: blended across groups).
    std::vector<int32_t> solo(size_t(N), -1);
    for (int v = 0; v < N; ++v)
        if (t.seam_offsets[size_t(v) + 1] - t.seam_offsets[size_t(v)] == 1)
            solo[size_t(v)] = t.seam_groups[size_t(t.seam_offsets[size_t(v)])];
    // Pure: solo, and so is every neighbour, in the same group; a triangle of
    // pure vertices of g has its vertex normals decided by g alone.
    std::vector<uint8_t> pure(size_t(N), 1);
    for (int v = 0; v < N; ++v)
        if (solo[size_t(v)] < 0) pure[size_t(v)] = 0;
    for (const Tri& tr : tris)
        for (int k = 0; k < 3; ++k) {
            const int32_t a = tr[size_t(k)], b = tr[size_t((k + 1) % 3)];
            if (solo[size_t(a)] != solo[size_t(b)]) pure[size_t(a)] = pure[size_t(b)] = 0;
        }
    std::vector<int32_t> part_of(tris.size(), -1);
    // Seam triangles: connected pieces (through shared vertices).
    std::vector<int32_t> parent(static_cast<size_t>(N));
    std::iota(parent.begin(), parent.end(), 0);
    std::vector<uint8_t> seam_tri(tris.size(), 0);
    for (size_t i = 0; i < tris.size(); ++i) {
        const Tri& tr = tris[i];
        if (pure[size_t(tr[0])] && pure[size_t(tr[1])] && pure[size_t(tr[2])]) continue;
        seam_tri[i] = 1;
        const int r0 = find_root(parent, tr[0]);
        for (int k = 1; k < 3; ++k) {
            const int r = find_root(parent, tr[size_t(k)]);
            if (r != r0) parent[size_t(std::max(r, r0))] = std::min(r, r0);
        }
    }
    std::vector<TemplatePart> parts;
    std::vector<int32_t> part_of_group(size_t(t.num_groups), -1);
    std::unordered_map<int32_t, int32_t> part_of_root;
    for (size_t i = 0; i < tris.size(); ++i) {
        int32_t p;
        if (!seam_tri[i]) {
            const int32_t g = solo[size_t(tris[i][0])];
            if (part_of_group[size_t(g)] < 0) {
                part_of_group[size_t(g)] = int32_t(parts.size());
                parts.emplace_back();
                parts.back().groups = {g};
            }
            p = part_of_group[size_t(g)];
        } else {
            const int32_t r = find_root(parent, tris[i][0]);
            auto it = part_of_root.find(r);
            if (it == part_of_root.end()) {
                it = part_of_root.emplace(r, int32_t(parts.size())).first;
                parts.emplace_back();
                parts.back().seam = true;
            }
            p = it->second;
        }
        part_of[i] = p;
        parts[size_t(p)].source_triangles.push_back(int32_t(i));
    }
    // Vertex -> incident triangles (CSR, ascending triangle order).
    std::vector<int32_t> inc_start, inc;
    incident_triangles(tris, N, inc_start, inc);
    std::vector<int32_t> local(size_t(N), -1);
    std::vector<uint8_t> tri_seen(tris.size(), 0);
    const size_t stride = size_t(N) * 3;
    for (TemplatePart& part : parts) {
        auto local_of = [&](int32_t v) {
            if (local[size_t(v)] < 0) {
                local[size_t(v)] = int32_t(part.vertices.size());
                part.vertices.push_back(v);
            }
            return local[size_t(v)];
        };
        for (int32_t i : part.source_triangles) {
            const Tri& tr = tris[size_t(i)];
            part.triangles.push_back({local_of(tr[0]), local_of(tr[1]), local_of(tr[2])});
        }
        std::vector<int32_t> support;
        const size_t own = part.vertices.size();
        for (size_t k = 0; k < own; ++k) {
            const int32_t v = part.vertices[k];
            for (int32_t j = inc_start[size_t(v)]; j < inc_start[size_t(v) + 1]; ++j)
                if (!tri_seen[size_t(inc[size_t(j)])]) {
                    tri_seen[size_t(inc[size_t(j)])] = 1;
                    support.push_back(inc[size_t(j)]);
                }
        }
        std::sort(support.begin(), support.end());
        for (int32_t i : support) {
            tri_seen[size_t(i)] = 0;
            const Tri& tr = tris[size_t(i)];
            part.normal_triangles.push_back({local_of(tr[0]), local_of(tr[1]), local_of(tr[2])});
        }
        if (part.seam) {
            for (int32_t v : part.vertices)
                for (int32_t j = t.seam_offsets[size_t(v)]; j < t.seam_offsets[size_t(v) + 1]; ++j)
                    part.groups.push_back(t.seam_groups[size_t(j)]);
            std::sort(part.groups.begin(), part.groups.end());
            part.groups.erase(std::unique(part.groups.begin(), part.groups.end()), part.groups.end());
        }
        // A part no source frame moves (a flag's pole) needs one geometry for all.
        part.still = true;
        for (int f = 1; f < t.num_frames && part.still; ++f)
            for (int32_t v : part.vertices)
                if (std::memcmp(t.frames + size_t(f) * stride + size_t(v) * 3, t.frames + size_t(v) * 3,
                                3 * sizeof(float)) != 0) {
                    part.still = false;
                    break;
                }
        for (int32_t v : part.vertices) local[size_t(v)] = -1;
    }
    return parts;
}

struct SharedGeometry::TemplateInfo {
    const AnimatedTemplate* tmpl = nullptr;  ///< the template, or level_tmpl for a coarser level
    AnimatedTemplate level_tmpl;             ///< a coarser level: the template with the level's triangles
    std::vector<TemplatePart> parts;
    /// Per distinct corner-UV array its instances carry: per part, T by 3 by 2.
    std::vector<std::pair<const std::vector<float>*, std::vector<std::vector<float>>>> uvs;
    int template_index = 0;
    int level = 0;
    const std::vector<float>* level_uvs = nullptr;  ///< a coarser level's corner UVs
    // The full template's info only:
    std::vector<std::unique_ptr<TemplateInfo>> coarser;  ///< levels 1, 2, ... (when LOD is on)
    std::vector<float> errors;                           ///< their errors
    size_t slots = 0;                                    ///< most parts of any level
    float center[3] = {0, 0, 0}, radius = 0;             ///< local bounds over every frame

    TemplateInfo& at(int l) { return l == 0 ? *this : *coarser[size_t(l) - 1]; }
    /// The corner UVs a mesh's parts at this level take theirs from (null: none).
    const std::vector<float>* uv_source(const Mesh& mesh) const {
        if (!mesh.corner_uvs) return nullptr;
        return level == 0 ? mesh.corner_uvs.get() : level_uvs;
    }

    const std::vector<float>* part_uvs(const std::vector<float>* corner_uvs, size_t part) {
        if (!corner_uvs) return nullptr;
        for (auto& [src, per_part] : uvs)
            if (src == corner_uvs) return &per_part[part];
        std::vector<std::vector<float>> per_part(parts.size());
        for (size_t p = 0; p < parts.size(); ++p)
            for (int32_t i : parts[p].source_triangles)
                per_part[p].insert(per_part[p].end(), corner_uvs->begin() + size_t(i) * 6,
                                   corner_uvs->begin() + size_t(i) * 6 + 6);
        uvs.emplace_back(corner_uvs, std::move(per_part));
        return &uvs.back().second[part];
    }
};

struct SharedGeometry::Ref {
    int mesh = 0;        ///< index into RenderScene::meshes
    int local_mesh = 0;  ///< index into m_meshes
    int part = 0;        ///< part slot: the part of that number at the instance's level, if it has one
};

struct SharedGeometry::Entry {
    const TemplateInfo* info = nullptr;
    int part = 0;
    bool positions_only = false;                ///< blurred motion-vector positions one frame on: no scene
    std::vector<GroupMix> mix_open, mix_close;  ///< per part group (build inputs; cleared once built)
    std::vector<float> open, close, normals;    ///< part vertices by 3 (+1 float of padding)
    RTCScene scene = nullptr;
    int time_steps = 1;
    int64_t bytes = 0;
    uint64_t last_used = 0;  ///< update that last needed it (drawn, or for motion vectors)
    uint64_t drawn_at = 0;   ///< update that last drew it
    int users = 0;           ///< references drawing it in update drawn_at
    int64_t bad = 0;         ///< first non-finite value + 1 (0 = fine)
    /// Mixes more source frames than plain playback (a transition blend): shown
    /// by one instance for one frame, so built fast (LOW) rather than well.
    bool blend = false;
    ~Entry() {
        if (scene) rtcReleaseScene(scene);
    }
};

namespace {

// Local positions of a part's vertices at `mixes` (one per part group), with
// the plan evaluator's arithmetic (synth/synthesis/evaluate.cpp) so the
// shared path reproduces the flat one's local positions bit for bit.
void evaluate_part(const AnimatedTemplate& t, const TemplatePart& part, const GroupMix* mixes, float* out) {
    const size_t stride = size_t(t.num_vertices) * 3;
    auto mix_of = [&](int32_t g) -> const GroupMix& {
        const size_t k = size_t(std::lower_bound(part.groups.begin(), part.groups.end(), g) - part.groups.begin());
        return mixes[k];
    };
    auto at = [&](const GroupMix& m, int32_t v, float* o) {
        float x = 0, y = 0, z = 0;
        for (int k = 0; k < m.n; ++k) {
            const float* p = t.frames + size_t(m.frame[k]) * stride + size_t(v) * 3;
            x += m.weight[k] * p[0];
            y += m.weight[k] * p[1];
            z += m.weight[k] * p[2];
        }
        o[0] = x, o[1] = y, o[2] = z;
    };
    for (size_t i = 0; i < part.vertices.size(); ++i) {
        const int32_t v = part.vertices[i];
        const int32_t b = t.seam_offsets[size_t(v)], e = t.seam_offsets[size_t(v) + 1];
        float* o = out + i * 3;
        if (e - b == 1) {
            at(mix_of(t.seam_groups[size_t(b)]), v, o);
            continue;
        }
        float acc[3] = {0, 0, 0}, tmp[3];
        for (int32_t j = b; j < e; ++j) {
            at(mix_of(t.seam_groups[size_t(j)]), v, tmp);
            const float w = t.seam_weights[size_t(j)];
            acc[0] += w * tmp[0], acc[1] += w * tmp[1], acc[2] += w * tmp[2];
        }
        o[0] = acc[0], o[1] = acc[1], o[2] = acc[2];
    }
}

}  // namespace

bool SharedGeometry::worth_sharing(const std::vector<TemplatePart>& parts, double max_seam_fraction) {
    size_t seam = 0, all = 0;
    for (const TemplatePart& p : parts) {
        all += p.triangles.size();
        if (p.seam) seam += p.triangles.size();
    }
    return double(seam) <= max_seam_fraction * double(all);
}

double projected_pixels(const CameraState& cam, int width, int height, Vec3 center, float radius, double length) {
    const double z_min = double(camera_depth(cam, center)) - double(radius);
    const double tan_y = double(cam.tan_half_fov), tan_x = tan_y * double(width) / double(height);
    if (!(z_min > 1e-6) || !(tan_y > 0)) return INFINITY;
    const double focal = 0.5 * double(height) / tan_y;
    return focal * std::sqrt(1 + tan_x * tan_x + tan_y * tan_y) * length / z_min;
}

float max_stretch(const float xf[12]) {
    // A^T A's largest eigenvalue is at most its largest absolute row sum.
    double ata[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            ata[i][j] = double(xf[i]) * xf[j] + double(xf[4 + i]) * xf[4 + j] + double(xf[8 + i]) * xf[8 + j];
    double worst = 0;
    for (int i = 0; i < 3; ++i)
        worst = std::max(worst, std::abs(ata[i][0]) + std::abs(ata[i][1]) + std::abs(ata[i][2]));
    // Rounded up a hair: the bound must not understate.
    return float(std::sqrt(worst) * (1 + 1e-6));
}

int choose_level(const std::vector<float>& errors, float stretch, const CameraState& cam, int width, int height,
                 Vec3 center, float radius, double max_pixels) {
    int level = 0;
    for (size_t l = 0; l < errors.size(); ++l)
        if (projected_pixels(cam, width, height, center, radius, double(errors[l]) * stretch) <= max_pixels)
            level = int(l) + 1;
        else
            break;
    return level;
}

SharedGeometry::SharedGeometry(Device& device, const RenderScene& scene, RTCSceneTy* top, bool blurred,
                               bool motion_vectors, int64_t cache_bytes, double max_seam_fraction, const LodChoice& lod,
                               std::vector<AccelObject>& objects, std::vector<int>& mesh_of_object)
    : m_device(device),
      m_scene(scene),
      m_blurred(blurred),
      m_motion_vectors(motion_vectors),
      m_lod(lod),
      m_budget(cache_bytes > 0 ? cache_bytes : default_geometry_cache_bytes()) {
    RTCDevice dev = device.handle();
    m_first_object = objects.size();
    std::vector<const AnimatedTemplate*> flat;  // templates not worth sharing
    for (size_t mi = 0; mi < scene.meshes.size(); ++mi) {
        const Mesh& mesh = scene.meshes[mi];
        if (!mesh.animated || !mesh.state) continue;
        if (std::find(flat.begin(), flat.end(), mesh.animated.get()) != flat.end()) continue;
        size_t ti = 0;
        while (ti < m_templates.size() && m_templates[ti]->tmpl != mesh.animated.get()) ++ti;
        if (ti == m_templates.size()) {
            std::vector<TemplatePart> parts = split_template(*mesh.animated);
            if (!worth_sharing(parts, max_seam_fraction)) {
                flat.push_back(mesh.animated.get());
                continue;
            }
            auto info = std::make_unique<TemplateInfo>();
            info->tmpl = mesh.animated.get();
            info->parts = std::move(parts);
            info->template_index = int(ti);
            info->slots = info->parts.size();
            const AnimatedTemplate& t = *mesh.animated;
            if (lod.enabled && !t.levels.empty()) {
                for (size_t l = 0; l < t.levels.size(); ++l) {
                    auto c = std::make_unique<TemplateInfo>();
                    c->level_tmpl.name = t.name;
                    c->level_tmpl.num_vertices = t.num_vertices;
                    c->level_tmpl.num_frames = t.num_frames;
                    c->level_tmpl.num_groups = t.num_groups;
                    c->level_tmpl.frames = t.frames;
                    c->level_tmpl.triangles = t.levels[l].triangles;
                    c->level_tmpl.seam_offsets = t.seam_offsets;
                    c->level_tmpl.seam_groups = t.seam_groups;
                    c->level_tmpl.seam_weights = t.seam_weights;
                    c->tmpl = &c->level_tmpl;
                    c->parts = split_template(c->level_tmpl);
                    c->template_index = int(ti);
                    c->level = int(l) + 1;
                    c->level_uvs = t.levels[l].corner_uvs.get();
                    info->slots = std::max(info->slots, c->parts.size());
                    info->errors.push_back(t.levels[l].error);
                    info->coarser.push_back(std::move(c));
                }
                // A sphere holding the template at every frame.
                float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
                const size_t n = size_t(t.num_frames) * size_t(t.num_vertices);
                for (size_t i = 0; i < n; ++i)
                    for (int k = 0; k < 3; ++k)
                        lo[k] = std::min(lo[k], t.frames[i * 3 + size_t(k)]),
                        hi[k] = std::max(hi[k], t.frames[i * 3 + size_t(k)]);
                double r2 = 0;
                for (int k = 0; k < 3; ++k) info->center[k] = 0.5f * (lo[k] + hi[k]);
                for (size_t i = 0; i < n; ++i) {
                    double d2 = 0;
                    for (int k = 0; k < 3; ++k) {
                        const double d = double(t.frames[i * 3 + size_t(k)]) - info->center[k];
                        d2 += d * d;
                    }
                    r2 = std::max(r2, d2);
                }
                info->radius = float(std::sqrt(r2) * (1 + 1e-6));
                // Non-finite frames: no level choice (the update reports them).
                if (!std::isfinite(info->radius)) info->errors.clear();
            }
            m_templates.push_back(std::move(info));
        }
        TemplateInfo& info = *m_templates[ti];
        const int local_mesh = int(m_meshes.size());
        m_meshes.push_back(int(mi));
        m_mesh_template.push_back(int(ti));
        for (size_t p = 0; p < info.slots; ++p) {
            // Slots past the full template's parts start empty: a coarser level fills them.
            static const TemplatePart none;
            const TemplatePart& part = p < info.parts.size() ? info.parts[p] : none;
            AccelObject obj;
            obj.mesh = &mesh;
            obj.material = mesh.material;
            obj.instance = mesh.instance;
            obj.template_id = mesh.template_id;
            obj.num_vertices = int(part.vertices.size());
            obj.triangles = part.triangles.data();
            obj.num_triangles = int(part.triangles.size());
            const std::vector<float>* uv = p < info.parts.size() ? info.part_uvs(mesh.corner_uvs.get(), p) : nullptr;
            obj.corner_uvs = uv ? uv->data() : nullptr;
            obj.moving = !mesh.is_static();
            RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_INSTANCE);
            const unsigned id = rtcAttachGeometry(top, g);
            BL_CHECK(id == objects.size());
            m_instances.push_back(g);
            m_refs.push_back(Ref{int(mi), local_mesh, int(p)});
            objects.push_back(obj);
            mesh_of_object.push_back(int(mi));
        }
    }
    m_enabled.assign(m_refs.size(), 1);
    m_xform.resize(m_refs.size());
    m_xform_next.resize(m_refs.size());
    device.check("creating the instance geometries");
}

SharedGeometry::~SharedGeometry() {
    for (RTCGeometry g : m_instances) rtcReleaseGeometry(g);
}

/// One update's working state, passed from phase to phase.
struct SharedGeometry::Frame {
    double t_open = 0, t_close = 0;
    size_t n_refs = 0, n_meshes = 0;
    bool blur = false;
    std::vector<size_t> mix_base;                                   ///< per instanced mesh: its first group's mix
    std::vector<GroupMix> mix_open, mix_close, mix_next;            ///< per (mesh, group)
    std::vector<std::array<float, 12>> xf_close, xf_open, xf_next;  ///< per instanced mesh
    std::vector<uint8_t> moving;                                    ///< per instanced mesh
    std::vector<int> level;                                         ///< per instanced mesh: its level of detail
    std::vector<std::string> keys, next_keys;                       ///< per ref
    std::vector<Entry*> entry, next_entry, to_build;                ///< per ref; the entries to build
};

SharedGeometry::TemplateInfo& SharedGeometry::level_info(const Frame& f, size_t local_mesh) {
    return m_templates[size_t(m_mesh_template[local_mesh])]->at(f.level[local_mesh]);
}

void SharedGeometry::update(double t_open, double t_close, std::vector<AccelObject>& objects) {
    ++m_serial;
    Frame f;
    f.t_open = t_open, f.t_close = t_close;
    f.n_refs = m_refs.size();
    f.n_meshes = m_meshes.size();
    f.blur = m_blurred;
    // Phase times for -v (where a frame's update goes).
    auto phase_start = std::chrono::steady_clock::now();
    std::string phases;
    auto phase = [&](const char* name) {
        const auto now = std::chrono::steady_clock::now();
        phases +=
            synth::str_cat(name, " ", std::chrono::duration<double, std::milli>(now - phase_start).count(), " ms, ");
        phase_start = now;
    };
    update_states(f);
    phase("states");
    update_levels(f);
    phase("levels");
    update_keys(f);
    phase("keys");
    update_lookup(f);
    phase("lookup");
    update_build(f);
    phase("build");
    update_instances(f, objects);
    phase("check");
    update_stats(f);
    phase("stats");
    if (synth::log_level() >= synth::LogLevel::debug) synth::log_debug("shared update: " + phases);
}

void SharedGeometry::update_states(Frame& f) {
    // ---- per instance: mixes and transforms at open, close and one frame on
    f.mix_base.assign(f.n_meshes + 1, 0);
    for (size_t i = 0; i < f.n_meshes; ++i)
        f.mix_base[i + 1] = f.mix_base[i] + size_t(m_templates[size_t(m_mesh_template[i])]->tmpl->num_groups);
    f.mix_open.resize(f.mix_base[f.n_meshes]);
    if (f.blur) f.mix_close.resize(f.mix_base[f.n_meshes]);
    if (m_motion_vectors) f.mix_next.resize(f.mix_base[f.n_meshes]);
    f.xf_close.resize(f.blur ? f.n_meshes : 0);
    f.xf_open.resize(f.n_meshes), f.xf_next.resize(f.n_meshes);
    f.moving.assign(f.n_meshes, 0);
    synth::parallel_for(0, int64_t(f.n_meshes), 64, [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) {
            const Mesh& mesh = m_scene.meshes[size_t(m_meshes[size_t(i)])];
            mesh.state(f.t_open, &f.mix_open[f.mix_base[size_t(i)]], f.xf_open[size_t(i)].data());
            if (f.blur) mesh.state(f.t_close, &f.mix_close[f.mix_base[size_t(i)]], f.xf_close[size_t(i)].data());
            f.moving[size_t(i)] = !mesh.is_static();
            if (m_motion_vectors && f.moving[size_t(i)])
                mesh.state(f.t_open + 1.0, &f.mix_next[f.mix_base[size_t(i)]], f.xf_next[size_t(i)].data());
            else
                f.xf_next[size_t(i)] = f.xf_open[size_t(i)];
        }
    });
}

void SharedGeometry::update_levels(Frame& f) {
    // ---- per instance: its level of detail for this shutter (the finer of open and close)
    f.level.assign(f.n_meshes, 0);
    if (m_lod.enabled) {
        const CameraState cam_open = evaluate_camera(m_scene.camera, f.t_open);
        const CameraState cam_close = f.blur ? evaluate_camera(m_scene.camera, f.t_close) : cam_open;
        synth::parallel_for(0, int64_t(f.n_meshes), 256, [&](int64_t b, int64_t e) {
            for (int64_t i = b; i < e; ++i) {
                const TemplateInfo& info = *m_templates[size_t(m_mesh_template[size_t(i)])];
                if (info.errors.empty()) continue;
                auto at = [&](const std::array<float, 12>& xf, const CameraState& cam) {
                    const float s = max_stretch(xf.data());
                    const Vec3 c{xf[0] * info.center[0] + xf[1] * info.center[1] + xf[2] * info.center[2] + xf[3],
                                 xf[4] * info.center[0] + xf[5] * info.center[1] + xf[6] * info.center[2] + xf[7],
                                 xf[8] * info.center[0] + xf[9] * info.center[1] + xf[10] * info.center[2] + xf[11]};
                    return choose_level(info.errors, s, cam, m_lod.width, m_lod.height, c, info.radius * s,
                                        m_lod.max_pixels);
                };
                int l = at(f.xf_open[size_t(i)], cam_open);
                if (f.blur && l > 0) l = std::min(l, at(f.xf_close[size_t(i)], cam_close));
                f.level[size_t(i)] = l;
            }
        });
    }
}

void SharedGeometry::update_keys(Frame& f) {
    // ---- keys, one per reference (and one for its motion-vector positions)
    f.keys.resize(f.n_refs), f.next_keys.resize(m_motion_vectors ? f.n_refs : 0);
    synth::parallel_for(0, int64_t(f.n_refs), 256, [&](int64_t b, int64_t e) {
        for (int64_t r = b; r < e; ++r) {
            const Ref& ref = m_refs[size_t(r)];
            const TemplateInfo& info = level_info(f, size_t(ref.local_mesh));
            if (size_t(ref.part) >= info.parts.size()) continue;  // no such part at this level
            const TemplatePart& part = info.parts[size_t(ref.part)];
            std::string key;
            key.append(reinterpret_cast<const char*>(&info.template_index), sizeof(int));
            key.append(reinterpret_cast<const char*>(&info.level), sizeof(int));
            key.append(reinterpret_cast<const char*>(&ref.part), sizeof(int));
            std::string next = key;
            key.push_back('S');
            // Unblurred, the positions one frame on are the next frame's open
            // geometry: keyed as that scene, so they are built once, a frame
            // ahead, and the next update finds them (the plan's next frames are
            // prebuilt while this one renders from the cache).
            next.push_back(f.blur ? 'P' : 'S');
            if (!part.still) {
                for (int32_t g : part.groups)
                    append_mix(key, f.mix_open[f.mix_base[size_t(ref.local_mesh)] + size_t(g)]);
                if (f.blur) {
                    key.push_back('|');
                    for (int32_t g : part.groups)
                        append_mix(key, f.mix_close[f.mix_base[size_t(ref.local_mesh)] + size_t(g)]);
                }
            }
            f.keys[size_t(r)] = std::move(key);
            if (m_motion_vectors) {
                const std::vector<GroupMix>& src = f.moving[size_t(ref.local_mesh)] ? f.mix_next : f.mix_open;
                if (!part.still)
                    for (int32_t g : part.groups) append_mix(next, src[f.mix_base[size_t(ref.local_mesh)] + size_t(g)]);
                f.next_keys[size_t(r)] = std::move(next);
            }
        }
    });
}

void SharedGeometry::update_lookup(Frame& f) {
    // ---- look up; what is missing is built below
    auto part_mixes = [&](const std::vector<GroupMix>& all, size_t mesh, const TemplatePart& part) {
        std::vector<GroupMix> out;
        for (int32_t g : part.groups) out.push_back(all[f.mix_base[mesh] + size_t(g)]);
        return out;
    };
    f.entry.assign(f.n_refs, nullptr), f.next_entry.assign(f.n_refs, nullptr);
    // Frames plain playback mixes at shutter open: one at a whole frame, two between.
    const int playback_frames = f.t_open == std::floor(f.t_open) ? 1 : 2;
    m_stats = SharingStats{};
    auto lookup = [&](const std::string& key, size_t r, bool drawn, bool positions_only,
                      const std::vector<GroupMix>* open_src, const std::vector<GroupMix>* close_src) {
        auto it = m_cache.find(key);
        if (it == m_cache.end()) {
            const Ref& ref = m_refs[r];
            auto e = std::make_unique<Entry>();
            e->info = &level_info(f, size_t(ref.local_mesh));
            e->part = ref.part;
            e->positions_only = positions_only;
            const TemplatePart& part = e->info->parts[size_t(ref.part)];
            if (!part.still) {
                e->mix_open = part_mixes(*open_src, size_t(ref.local_mesh), part);
                if (close_src) e->mix_close = part_mixes(*close_src, size_t(ref.local_mesh), part);
                for (const GroupMix& m : e->mix_open) e->blend = e->blend || m.n > playback_frames;
            }
            f.to_build.push_back(e.get());
            it = m_cache.emplace(key, std::move(e)).first;
        }
        Entry* e = it->second.get();
        e->last_used = m_serial;
        if (drawn) {
            if (e->drawn_at != m_serial) e->users = 0;
            e->drawn_at = m_serial;
            ++e->users;
        }
        return e;
    };
    for (size_t r = 0; r < f.n_refs; ++r) {
        if (f.keys[r].empty()) continue;
        f.entry[r] = lookup(f.keys[r], r, true, false, &f.mix_open, f.blur ? &f.mix_close : nullptr);
        if (m_motion_vectors)
            f.next_entry[r] = lookup(f.next_keys[r], r, false, f.blur,
                                     f.moving[size_t(m_refs[r].local_mesh)] ? &f.mix_next : &f.mix_open, nullptr);
    }
    m_stats.built = int64_t(f.to_build.size());
}

void SharedGeometry::update_build(Frame& f) {
    // ---- build (parallel: positions, normals, bottom-level BVH)
    RTCDevice dev = m_device.handle();
    synth::parallel_for(0, int64_t(f.to_build.size()), 1, [&](int64_t b, int64_t e) {
        for (int64_t k = b; k < e; ++k) {
            Entry& en = *f.to_build[size_t(k)];
            const AnimatedTemplate& t = *en.info->tmpl;
            const TemplatePart& part = en.info->parts[size_t(en.part)];
            const size_t n3 = part.vertices.size() * 3;
            auto fill = [&](std::vector<float>& buf, const std::vector<GroupMix>& mixes) {
                buf.assign(n3 + 1, 0.0f);
                if (part.still) {
                    for (size_t i = 0; i < part.vertices.size(); ++i)
                        std::memcpy(&buf[i * 3], t.frames + size_t(part.vertices[i]) * 3, 3 * sizeof(float));
                } else {
                    evaluate_part(t, part, mixes.data(), buf.data());
                }
                for (size_t i = 0; i < n3 && !en.bad; ++i)
                    if (!(std::abs(buf[i]) <= MAX_COORD)) en.bad = int64_t(i) + 1;
            };
            fill(en.open, en.mix_open);
            bool two = false;
            if (!en.positions_only && !part.still && !en.mix_close.empty()) {
                for (size_t g = 0; g < en.mix_open.size(); ++g) two = two || !same_mix(en.mix_open[g], en.mix_close[g]);
                if (two) fill(en.close, en.mix_close);
            }
            en.mix_open.clear(), en.mix_close.clear();
            en.mix_open.shrink_to_fit(), en.mix_close.shrink_to_fit();
            en.bytes = int64_t((en.open.size() + en.close.size()) * sizeof(float)) + 256;
            if (en.positions_only || en.bad) continue;
            en.normals.assign(n3, 0.0f);
            area_weighted_normals(part.normal_triangles.data(), part.normal_triangles.size(), en.open.data(),
                                  part.vertices.size(), en.normals.data());
            en.time_steps = two ? 2 : 1;
            en.scene = rtcNewScene(dev);
            // A function of the key alone, so hits never depend on the frames rendered before.
            rtcSetSceneBuildQuality(en.scene, en.blend ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM);
            RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
            rtcSetGeometryTimeStepCount(g, unsigned(en.time_steps));
            rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, en.open.data(), 0,
                                       3 * sizeof(float), part.vertices.size());
            if (two)
                rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 1, RTC_FORMAT_FLOAT3, en.close.data(), 0,
                                           3 * sizeof(float), part.vertices.size());
            rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                       const_cast<Tri*>(part.triangles.data()), 0, 3 * sizeof(int32_t),
                                       part.triangles.size());
            rtcCommitGeometry(g);
            rtcAttachGeometry(en.scene, g);
            rtcReleaseGeometry(g);
            rtcCommitScene(en.scene);
            // Embree reports no per-scene size: about 64 bytes of BVH per triangle and time step.
            en.bytes +=
                int64_t(en.normals.size() * sizeof(float)) + int64_t(part.triangles.size()) * 64 * en.time_steps;
        }
    });
    m_device.check("building shared geometry");
    for (Entry* e : f.to_build) m_bytes += e->bytes;
    // Report the lowest-numbered mesh showing bad positions (thread-independent).
    for (size_t r = 0; r < f.n_refs; ++r)
        for (Entry* e : {f.entry[r], f.next_entry[r]})
            if (e && e->bad) {
                const Mesh& mesh = m_scene.meshes[size_t(m_refs[r].mesh)];
                const TemplatePart& part = e->info->parts[size_t(e->part)];
                const int64_t k = e->bad - 1;
                const int32_t vertex = part.vertices[size_t(k / 3)];
                // Nothing unbuilt may stay in the cache for a later frame.
                for (Entry* b : f.to_build) m_bytes -= b->bytes;
                for (auto it = m_cache.begin(); it != m_cache.end();)
                    it = std::find(f.to_build.begin(), f.to_build.end(), it->second.get()) != f.to_build.end()
                             ? m_cache.erase(it)
                             : std::next(it);
                synth::fail(synth::Exit::data, synth::FileLoc{m_scene.name}, "mesh '", mesh.name, "': vertex ", vertex,
                            " has a non-finite or huge ", "xyz"[k % 3], " coordinate near frame ", f.t_open);
            }
    for (size_t i = 0; i < f.n_meshes; ++i)
        for (const auto* xf : {&f.xf_open[i], &f.xf_next[i], f.blur ? &f.xf_close[i] : &f.xf_open[i]})
            for (float x : *xf)
                if (!(std::abs(x) <= MAX_COORD))
                    synth::fail(synth::Exit::data, synth::FileLoc{m_scene.name}, "mesh '",
                                m_scene.meshes[size_t(m_meshes[i])].name, "': non-finite or huge placement near frame ",
                                f.t_open);
}

void SharedGeometry::update_instances(Frame& f, std::vector<AccelObject>& objects) {
    // ---- the instances: geometry, transforms at open (and close)
    for (size_t r = 0; r < f.n_refs; ++r) {
        const Ref& ref = m_refs[r];
        const size_t mi = size_t(ref.local_mesh);
        RTCGeometry g = m_instances[r];
        AccelObject& obj = objects[m_first_object + r];
        if (!f.entry[r]) {  // a part slot this instance's level does not have
            if (m_enabled[r]) rtcDisableGeometry(g);
            m_enabled[r] = 0;
            obj.num_triangles = 0;
            continue;
        }
        Entry& en = *f.entry[r];
        TemplateInfo& info = level_info(f, mi);
        const TemplatePart& part = info.parts[size_t(ref.part)];
        obj.num_vertices = int(part.vertices.size());
        obj.triangles = part.triangles.data();
        obj.num_triangles = int(part.triangles.size());
        const std::vector<float>* uv = info.part_uvs(info.uv_source(*obj.mesh), size_t(ref.part));
        obj.corner_uvs = uv ? uv->data() : nullptr;
        rtcSetGeometryInstancedScene(g, en.scene);
        const bool moves = f.blur && std::memcmp(f.xf_open[mi].data(), f.xf_close[mi].data(), sizeof(float) * 12) != 0;
        rtcSetGeometryTimeStepCount(g, moves ? 2u : 1u);
        rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, f.xf_open[mi].data());
        if (moves) rtcSetGeometryTransform(g, 1, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, f.xf_close[mi].data());
        rtcCommitGeometry(g);
        if (!m_enabled[r]) rtcEnableGeometry(g);
        m_enabled[r] = 1;
        m_xform[r] = f.xf_open[mi];
        m_xform_next[r] = f.xf_next[mi];
        obj.open = en.open.data();
        obj.close = en.close.empty() ? obj.open : en.close.data();
        obj.next = f.next_entry[r] ? f.next_entry[r]->open.data() : obj.open;
        obj.normals = obj.mesh && obj.mesh->smooth_normals ? en.normals.data() : nullptr;
        obj.xform = m_xform[r].data();
        obj.xform_next = m_xform_next[r].data();
    }
    m_device.check("updating the instances");
}

void SharedGeometry::update_stats(Frame& f) {
    // ---- statistics, then evict the least recently used beyond the budget
    for (size_t i = 0; i < f.n_meshes; ++i) {
        if (f.level[i] > 0) m_stats.coarse++;
        for (const TemplatePart& p : m_templates[size_t(m_mesh_template[i])]->parts)
            m_stats.triangles_full += int64_t(p.triangles.size());
    }
    for (size_t r = 0; r < f.n_refs; ++r) {
        if (!f.entry[r]) continue;
        const Entry& en = *f.entry[r];
        const TemplatePart& part = en.info->parts[size_t(en.part)];
        const int64_t nt = int64_t(part.triangles.size());
        m_stats.references++;
        m_stats.triangles_drawn += nt;
        if (part.seam) m_stats.triangles_seam += nt;
        if (en.blend) m_stats.triangles_blend += nt;
        if (en.users == 1) m_stats.triangles_unique += nt;
    }
    std::vector<Entry*> used;
    for (auto& [key, e] : m_cache)
        if (e->drawn_at == m_serial) used.push_back(e.get());
    m_stats.distinct = int64_t(used.size());
    for (Entry* e : used) m_stats.triangles_stored += int64_t(e->info->parts[size_t(e->part)].triangles.size());
    if (m_bytes > m_budget) {
        std::vector<std::pair<uint64_t, const std::string*>> old;
        for (auto& [key, e] : m_cache)
            if (e->last_used != m_serial) old.push_back({e->last_used, &key});
        std::sort(old.begin(), old.end(),
                  [](auto& a, auto& b) { return a.first != b.first ? a.first < b.first : *a.second < *b.second; });
        std::vector<std::string> drop;
        int64_t bytes = m_bytes;
        for (auto& [used_at, key] : old) {
            if (bytes <= m_budget) break;
            bytes -= m_cache.at(*key)->bytes;
            drop.push_back(*key);
        }
        for (const std::string& k : drop) {
            m_bytes -= m_cache.at(k)->bytes;
            m_cache.erase(k);
        }
        m_stats.evicted = int64_t(drop.size());
        if (m_bytes > m_budget && !m_warned) {
            m_warned = true;
            synth::warn("one frame needs ", m_bytes >> 20, " MB of shared geometry, more than the ", m_budget >> 20,
                        " MB geometry cache ([render] geometry_cache_mb)");
        }
    }
    m_stats.cache_bytes = m_bytes;
}

}  // namespace render
