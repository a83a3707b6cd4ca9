#include "embree/accel.h"
#include "embree/vertex_normals.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <chrono>
#include <cmath>

#include "base/error.h"
#include "base/parallel.h"

namespace render {
namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
// Embree drops triangles with non-finite or huge coordinates without a word.
constexpr float MAX_COORD = 1e18f;

}  // namespace

/// Owned buffers of one geometry; vertex buffers carry one float of padding
/// because Embree reads vertices with 16-byte loads.
struct SceneAccel::Storage {
    std::vector<float> open, close, next, normals;
    std::vector<std::array<int32_t, 3>> ground_tris;
    RTCGeometry geom = nullptr;
    int time_steps = 1;
    /// Blurred moving mesh of a refitting scene: a user geometry (see swept_*).
    bool swept = false;
    const std::array<int32_t, 3>* tris = nullptr;
};

namespace {
// Embree 3.13 has no refit for two-time-step geometry: its motion-blur builder
// rebuilds every mesh each frame (1,000 bamboo clumps: 3-4 s on 2 cores), with
// or without REFIT, instancing or LOW quality. Refitting scenes therefore give
// each blurred moving mesh a one-time-step user geometry whose primitives are
// its triangles bounded over the whole shutter (the box around the triangle at
// open and at close holds every interpolated position), so it refits like an
// unblurred mesh; the callbacks intersect the triangle with its vertices
// interpolated at the ray's time, the same linear deformation blur Embree's
// motion-blur triangles give.
using Tri = std::array<int32_t, 3>;

void swept_bounds(const RTCBoundsFunctionArguments* args) {
    const auto& st = *static_cast<const SceneAccel::Storage*>(args->geometryUserPtr);
    const Tri& t = st.tris[args->primID];
    float lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = hi[a] = st.open[size_t(t[0]) * 3 + a];
    for (const float* buf : {st.open.data(), st.close.data()})
        for (int k = 0; k < 3; ++k)
            for (int a = 0; a < 3; ++a) {
                const float x = buf[size_t(t[k]) * 3 + a];
                lo[a] = std::min(lo[a], x), hi[a] = std::max(hi[a], x);
            }
    // Interpolated vertices may round an ulp or so outside the box.
    for (int a = 0; a < 3; ++a) {
        const float pad = 4 * FLT_EPSILON * std::max(std::abs(lo[a]), std::abs(hi[a]));
        lo[a] -= pad, hi[a] += pad;
    }
    RTCBounds* b = args->bounds_o;
    b->lower_x = lo[0], b->lower_y = lo[1], b->lower_z = lo[2];
    b->upper_x = hi[0], b->upper_y = hi[1], b->upper_z = hi[2];
}

// Moeller-Trumbore against the triangle at `time`, with Embree's conventions:
// u, v weight vertices 1 and 2, Ng = (v1 - v0) x (v2 - v0) unnormalized.
// Returns false on a miss; else t, u, v and Ng.
bool swept_hit(const SceneAccel::Storage& st, unsigned prim, const float org[3], const float dir[3], float time,
               float tnear, float tfar, float& t_out, float& u_out, float& v_out, float ng[3]) {
    const Tri& tri = st.tris[prim];
    float p[3][3];
    for (int k = 0; k < 3; ++k) {
        const float* a = st.open.data() + size_t(tri[k]) * 3;
        const float* c = st.close.data() + size_t(tri[k]) * 3;
        for (int d = 0; d < 3; ++d) p[k][d] = a[d] + (c[d] - a[d]) * time;
    }
    const float e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const float e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const float pv[3] = {dir[1] * e2[2] - dir[2] * e2[1], dir[2] * e2[0] - dir[0] * e2[2],
                         dir[0] * e2[1] - dir[1] * e2[0]};
    const float det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
    if (det == 0 || !std::isfinite(det)) return false;
    const float inv = 1.0f / det;
    const float s[3] = {org[0] - p[0][0], org[1] - p[0][1], org[2] - p[0][2]};
    const float u = (s[0] * pv[0] + s[1] * pv[1] + s[2] * pv[2]) * inv;
    if (!(u >= 0 && u <= 1)) return false;
    const float q[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2], s[0] * e1[1] - s[1] * e1[0]};
    const float v = (dir[0] * q[0] + dir[1] * q[1] + dir[2] * q[2]) * inv;
    if (!(v >= 0 && u + v <= 1)) return false;
    const float t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) * inv;
    if (!(t >= tnear && t <= tfar)) return false;
    t_out = t, u_out = u, v_out = v;
    ng[0] = e1[1] * e2[2] - e1[2] * e2[1];
    ng[1] = e1[2] * e2[0] - e1[0] * e2[2];
    ng[2] = e1[0] * e2[1] - e1[1] * e2[0];
    return true;
}

void swept_intersect(const RTCIntersectFunctionNArguments* args) {
    const auto& st = *static_cast<const SceneAccel::Storage*>(args->geometryUserPtr);
    const unsigned N = args->N;
    RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, N);
    RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, N);
    for (unsigned i = 0; i < N; ++i) {
        if (args->valid[i] != -1) continue;
        const float org[3] = {RTCRayN_org_x(ray, N, i), RTCRayN_org_y(ray, N, i), RTCRayN_org_z(ray, N, i)};
        const float dir[3] = {RTCRayN_dir_x(ray, N, i), RTCRayN_dir_y(ray, N, i), RTCRayN_dir_z(ray, N, i)};
        float t, u, v, ng[3];
        if (!swept_hit(st, args->primID, org, dir, RTCRayN_time(ray, N, i), RTCRayN_tnear(ray, N, i),
                       RTCRayN_tfar(ray, N, i), t, u, v, ng))
            continue;
        RTCRayN_tfar(ray, N, i) = t;
        RTCHitN_Ng_x(hit, N, i) = ng[0], RTCHitN_Ng_y(hit, N, i) = ng[1], RTCHitN_Ng_z(hit, N, i) = ng[2];
        RTCHitN_u(hit, N, i) = u, RTCHitN_v(hit, N, i) = v;
        RTCHitN_primID(hit, N, i) = args->primID;
        RTCHitN_geomID(hit, N, i) = args->geomID;
        RTCHitN_instID(hit, N, i, 0) = args->context->instID[0];
    }
}

void swept_occluded(const RTCOccludedFunctionNArguments* args) {
    const auto& st = *static_cast<const SceneAccel::Storage*>(args->geometryUserPtr);
    const unsigned N = args->N;
    RTCRayN* ray = args->ray;
    for (unsigned i = 0; i < N; ++i) {
        if (args->valid[i] != -1) continue;
        const float org[3] = {RTCRayN_org_x(ray, N, i), RTCRayN_org_y(ray, N, i), RTCRayN_org_z(ray, N, i)};
        const float dir[3] = {RTCRayN_dir_x(ray, N, i), RTCRayN_dir_y(ray, N, i), RTCRayN_dir_z(ray, N, i)};
        float t, u, v, ng[3];
        if (swept_hit(st, args->primID, org, dir, RTCRayN_time(ray, N, i), RTCRayN_tnear(ray, N, i),
                      RTCRayN_tfar(ray, N, i), t, u, v, ng))
            RTCRayN_tfar(ray, N, i) = -INFINITY;
    }
}
}  // namespace

void SceneAccel::add_object(AccelObject obj, std::unique_ptr<Storage> st, const float* static_pos, bool sweep) {
    RTCDevice dev = m_device.handle();
    const size_t n3 = size_t(obj.num_vertices) * 3;
    st->open.assign(n3 + 1, 0.0f);
    if (static_pos) std::copy(static_pos, static_pos + n3, st->open.begin());
    if (obj.mesh && obj.mesh->smooth_normals) st->normals.assign(n3, 0.0f);
    if (obj.moving) {
        if (m_blurred) st->close.assign(n3 + 1, 0.0f);
        if (m_options.motion_vectors) st->next.assign(n3 + 1, 0.0f);
    }
    st->time_steps = (obj.moving && m_blurred) ? 2 : 1;
    size_t tri_count = size_t(obj.num_triangles);
    if (sweep && st->time_steps == 2) {
        st->swept = true;
        st->tris = obj.triangles;
        RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
        rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(tri_count));
        rtcSetGeometryUserData(g, st.get());
        rtcSetGeometryBoundsFunction(g, swept_bounds, nullptr);
        rtcSetGeometryIntersectFunction(g, swept_intersect);
        rtcSetGeometryOccludedFunction(g, swept_occluded);
        rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_REFIT);
        rtcCommitGeometry(g);
        unsigned id = rtcAttachGeometry(m_rtc, g);
        BL_CHECK(id == m_objects.size());
        st->geom = g;
        obj.open = st->open.data();
        obj.close = st->close.data();
        obj.next = st->next.empty() ? obj.open : st->next.data();
        obj.normals = st->normals.empty() ? nullptr : st->normals.data();
        m_objects.push_back(obj);
        m_storage.push_back(std::move(st));
        return;
    }
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryTimeStepCount(g, static_cast<unsigned>(st->time_steps));
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, st->open.data(), 0, 3 * sizeof(float),
                               static_cast<size_t>(obj.num_vertices));
    if (st->time_steps == 2)
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 1, RTC_FORMAT_FLOAT3, st->close.data(), 0,
                                   3 * sizeof(float), static_cast<size_t>(obj.num_vertices));
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, obj.triangles, 0, 3 * sizeof(int32_t),
                               tri_count);
    if (m_refit && obj.moving) rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_REFIT);
    rtcCommitGeometry(g);
    unsigned id = rtcAttachGeometry(m_rtc, g);
    BL_CHECK(id == m_objects.size());
    st->geom = g;
    obj.open = st->open.data();
    obj.close = st->close.empty() ? obj.open : st->close.data();
    obj.next = st->next.empty() ? obj.open : st->next.data();
    obj.normals = st->normals.empty() ? nullptr : st->normals.data();
    m_objects.push_back(obj);
    m_storage.push_back(std::move(st));
}

SceneAccel::SceneAccel(Device& device, const RenderScene& scene, const AccelOptions& options)
    : m_device(device), m_render_scene(scene), m_options(options) {
    scene.validate();
    RTCDevice dev = device.handle();
    m_rtc = rtcNewScene(dev);
    // Which templates are shared (split once each; see AccelOptions::max_seam_fraction).
    std::vector<std::pair<const AnimatedTemplate*, bool>> shared_templates;
    auto shares = [&](const Mesh& mesh) {
        if (!options.instancing || !mesh.animated || !mesh.state) return false;
        for (auto& [t, yes] : shared_templates)
            if (t == mesh.animated.get()) return yes;
        const bool yes = SharedGeometry::worth_sharing(split_template(*mesh.animated), options.max_seam_fraction);
        shared_templates.push_back({mesh.animated.get(), yes});
        return yes;
    };
    bool any_shared = false;
    for (const Mesh& mesh : scene.meshes) any_shared = shares(mesh) || any_shared;
    const bool instancing = any_shared;
    auto flat = [&](const Mesh& mesh) { return !shares(mesh); };
    int64_t moving_triangles = 0;
    for (const Mesh& mesh : scene.meshes)
        if (!mesh.is_static() && flat(mesh)) moving_triangles += int64_t(mesh.tris().size());
    m_refit =
        options.preview || (options.refit_final_triangles > 0 && moving_triangles >= options.refit_final_triangles);
    if (m_refit) {
        // Embree 3 keeps one BVH per geometry under a SAH top level only for LOW
        // scenes; moving geometries are marked REFIT below, static ones keep MEDIUM.
        rtcSetSceneFlags(m_rtc, RTC_SCENE_FLAG_DYNAMIC);
        rtcSetSceneBuildQuality(m_rtc, RTC_BUILD_QUALITY_LOW);
    } else {
        rtcSetSceneBuildQuality(m_rtc, RTC_BUILD_QUALITY_MEDIUM);
    }
    const bool shutter = scene.camera.shutter_close > scene.camera.shutter_open;
    m_blurred = options.motion_blur && shutter;
    const bool sweep =
        m_refit && (options.preview ||
                    double(options.samples_per_frame) <= options.sweep_samples_per_triangle * double(moving_triangles));

    for (const Mesh& mesh : scene.meshes) {
        if (!flat(mesh)) continue;
        AccelObject obj;
        obj.mesh = &mesh;
        obj.material = mesh.material;
        obj.instance = mesh.instance;
        obj.template_id = mesh.template_id;
        obj.num_vertices = mesh.num_vertices;
        obj.triangles = mesh.tris().data();
        obj.num_triangles = int(mesh.tris().size());
        obj.corner_uvs = mesh.corner_uvs ? mesh.corner_uvs->data() : nullptr;
        obj.moving = !mesh.is_static();
        add_object(obj, std::make_unique<Storage>(), nullptr, sweep);
    }
    if (instancing) {
        std::vector<int> mesh_of_object;
        m_shared = std::make_unique<SharedGeometry>(device, scene, m_rtc, m_blurred, options.motion_vectors,
                                                    options.geometry_cache_bytes, options.max_seam_fraction,
                                                    options.lod, m_objects, mesh_of_object);
        for (size_t i = m_storage.size(); i < m_objects.size(); ++i) m_objects[i].shared = true;
        m_storage.resize(m_objects.size());
    }
    if (scene.ground.enabled) {
        auto st = std::make_unique<Storage>();
        st->ground_tris = {{0, 1, 2}, {0, 2, 3}};
        const float s = scene.ground.half_size, y = scene.ground.height;
        const float quad[12] = {-s, y, -s, -s, y, s, s, y, s, s, y, -s};
        AccelObject obj;
        obj.material = scene.ground.material;
        obj.num_vertices = 4;
        obj.triangles = st->ground_tris.data();
        obj.num_triangles = 2;
        m_ground_id = static_cast<int>(m_objects.size());
        add_object(obj, std::move(st), quad, sweep);
    }
    device.check("building the Embree scene");
}

SceneAccel::~SceneAccel() {
    m_shared.reset();
    for (auto& st : m_storage)
        if (st && st->geom) rtcReleaseGeometry(st->geom);
    if (m_rtc) rtcReleaseScene(m_rtc);
}

void SceneAccel::update(double frame) {
    if (m_refit && !m_committed && frame != 0.0) update_at(0.0);
    update_at(frame);
}

void SceneAccel::update_at(double frame) {
    const auto t0 = Clock::now();
    const double t_open = frame + m_render_scene.camera.shutter_open;
    const double t_close = frame + m_render_scene.camera.shutter_close;
    const int n = num_objects();
    // Per object: index of the first non-finite value + 1 (0 = fine).
    std::vector<int64_t> bad(n, 0);
    std::vector<double> bad_time(n, 0.0);
    const bool first = !m_committed;
    synth::parallel_for(0, n, 1, [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) {
            AccelObject& obj = m_objects[size_t(i)];
            if (!m_storage[size_t(i)]) continue;  // shared: see below
            Storage& st = *m_storage[size_t(i)];
            if (!obj.mesh || (!obj.moving && !first)) continue;
            const size_t n3 = size_t(obj.num_vertices) * 3;
            auto fill = [&](std::vector<float>& buf, double t) {
                if (buf.empty() || bad[i]) return;
                obj.mesh->positions_at(t, buf.data());
                buf[n3] = 0.0f;
                for (size_t k = 0; k < n3; ++k)
                    if (!(std::abs(buf[k]) <= MAX_COORD)) {
                        bad[i] = int64_t(k) + 1;
                        bad_time[i] = t;
                        return;
                    }
            };
            fill(st.open, t_open);
            fill(st.close, t_close);
            fill(st.next, t_open + 1.0);
            if (!st.normals.empty() && !bad[i])
                area_weighted_normals(obj.triangles, size_t(obj.num_triangles), st.open.data(),
                                      size_t(obj.num_vertices), st.normals.data());
        }
    });
    // Report the lowest-numbered bad mesh so the message is thread-independent.
    for (int i = 0; i < n; ++i)
        if (bad[i]) {
            const int64_t k = bad[i] - 1;
            synth::fail(synth::Exit::data, synth::FileLoc{m_render_scene.name}, "mesh '", m_objects[i].mesh->name,
                        "': vertex ", k / 3, " has a non-finite or huge ", "xyz"[k % 3], " coordinate at frame ",
                        bad_time[i]);
        }
    if (m_shared) m_shared->update(t_open, m_blurred ? t_close : t_open, m_objects);
    m_eval_s = seconds_since(t0);

    const auto t1 = Clock::now();
    for (int i = 0; i < n; ++i) {
        const AccelObject& obj = m_objects[size_t(i)];
        if (!m_storage[size_t(i)]) continue;
        Storage& st = *m_storage[size_t(i)];
        if (!obj.moving && m_committed) continue;
        if (st.swept) {
            rtcCommitGeometry(st.geom);  // refits: the bounds callback reads the new buffers
            continue;
        }
        rtcUpdateGeometryBuffer(st.geom, RTC_BUFFER_TYPE_VERTEX, 0);
        if (st.time_steps == 2) rtcUpdateGeometryBuffer(st.geom, RTC_BUFFER_TYPE_VERTEX, 1);
        rtcCommitGeometry(st.geom);
    }
    rtcCommitScene(m_rtc);
    m_committed = true;
    m_device.check("committing the Embree scene");
    m_build_s = seconds_since(t1);
}

}  // namespace render
