#include "embree/accel.h"

#include <embree3/rtcore.h>

#include <atomic>
#include <chrono>
#include <cmath>

#include "base/error.h"
#include "base/parallel.h"

namespace render {
namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}
// Embree drops triangles with non-finite or huge coordinates without a word.
constexpr float MAX_COORD = 1e18f;

// Area-weighted vertex normals (sum of unnormalized face normals).
void vertex_normals(const AccelObject& obj, const float* P, float* out) {
    const size_t n3 = size_t(obj.num_vertices) * 3;
    std::fill(out, out + n3, 0.0f);
    for (const auto& t : obj.mesh->triangles) {
        const float* a = P + size_t(t[0]) * 3;
        const float* b = P + size_t(t[1]) * 3;
        const float* c = P + size_t(t[2]) * 3;
        const float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        const float e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                            e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; ++k)
            for (int a3 = 0; a3 < 3; ++a3) out[size_t(t[k]) * 3 + a3] += n[a3];
    }
    for (size_t v = 0; v < n3; v += 3) {
        float l = std::sqrt(out[v] * out[v] + out[v + 1] * out[v + 1] + out[v + 2] * out[v + 2]);
        // Isolated or degenerate vertices keep a zero normal: shading falls back to flat.
        if (l > 0) out[v] /= l, out[v + 1] /= l, out[v + 2] /= l;
    }
}
}  // namespace

/// Owned buffers of one geometry; vertex buffers carry one float of padding
/// because Embree reads vertices with 16-byte loads.
struct SceneAccel::Storage {
    std::vector<float> open, close, next, normals;
    std::vector<std::array<int32_t, 3>> ground_tris;
    RTCGeometry geom = nullptr;
    int time_steps = 1;
};

SceneAccel::SceneAccel(Device& device, const RenderScene& scene, const AccelOptions& options)
    : m_device(device), m_render_scene(scene), m_options(options) {
    scene.validate();
    RTCDevice dev = device.handle();
    m_rtc = rtcNewScene(dev);
    int64_t moving_triangles = 0;
    for (const Mesh& mesh : scene.meshes)
        if (!mesh.is_static()) moving_triangles += int64_t(mesh.triangles.size());
    m_refit = options.preview ||
              (options.refit_final_triangles > 0 && moving_triangles >= options.refit_final_triangles);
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

    auto add = [&](AccelObject obj, std::unique_ptr<Storage> st, const float* static_pos) {
        const size_t n3 = size_t(obj.num_vertices) * 3;
        st->open.assign(n3 + 1, 0.0f);
        if (static_pos) std::copy(static_pos, static_pos + n3, st->open.begin());
        if (obj.mesh && obj.mesh->smooth_normals) st->normals.assign(n3, 0.0f);
        if (obj.moving) {
            if (m_blurred) st->close.assign(n3 + 1, 0.0f);
            if (options.motion_vectors) st->next.assign(n3 + 1, 0.0f);
        }
        st->time_steps = (obj.moving && m_blurred) ? 2 : 1;
        RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
        rtcSetGeometryTimeStepCount(g, static_cast<unsigned>(st->time_steps));
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, st->open.data(), 0,
                                   3 * sizeof(float), static_cast<size_t>(obj.num_vertices));
        if (st->time_steps == 2)
            rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 1, RTC_FORMAT_FLOAT3,
                                       st->close.data(), 0, 3 * sizeof(float),
                                       static_cast<size_t>(obj.num_vertices));
        size_t tri_count = obj.mesh ? obj.mesh->triangles.size() : st->ground_tris.size();
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, obj.triangles, 0,
                                   3 * sizeof(int32_t), tri_count);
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
    };

    for (const Mesh& mesh : scene.meshes) {
        AccelObject obj;
        obj.mesh = &mesh;
        obj.material = mesh.material;
        obj.instance = mesh.instance;
        obj.template_id = mesh.template_id;
        obj.num_vertices = mesh.num_vertices;
        obj.triangles = mesh.triangles.data();
        obj.corner_uvs = mesh.corner_uvs ? mesh.corner_uvs->data() : nullptr;
        obj.moving = !mesh.is_static();
        add(obj, std::make_unique<Storage>(), nullptr);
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
        m_ground_id = static_cast<int>(m_objects.size());
        add(obj, std::move(st), quad);
    }
    device.check("building the Embree scene");
}

SceneAccel::~SceneAccel() {
    for (auto& st : m_storage)
        if (st->geom) rtcReleaseGeometry(st->geom);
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
            if (!st.normals.empty() && !bad[i]) vertex_normals(obj, st.open.data(), st.normals.data());
        }
    });
    // Report the lowest-numbered bad mesh so the message is thread-independent.
    for (int i = 0; i < n; ++i)
        if (bad[i]) {
            const int64_t k = bad[i] - 1;
            synth::fail(synth::Exit::data, synth::FileLoc{m_render_scene.name}, "mesh '",
                        m_objects[i].mesh->name, "': vertex ", k / 3, " has a non-finite or huge ",
                        "xyz"[k % 3], " coordinate at frame ", bad_time[i]);
        }
    m_eval_s = seconds_since(t0);

    const auto t1 = Clock::now();
    for (int i = 0; i < n; ++i) {
        const AccelObject& obj = m_objects[size_t(i)];
        Storage& st = *m_storage[size_t(i)];
        if (!obj.moving && m_committed) continue;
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
