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
}  // namespace

/// Owned buffers of one geometry; vertex buffers carry one float of padding
/// because Embree reads vertices with 16-byte loads.
struct SceneAccel::Storage {
    std::vector<float> open, close, next;
    std::vector<std::array<int32_t, 3>> ground_tris;
    RTCGeometry geom = nullptr;
    int time_steps = 1;
};

SceneAccel::SceneAccel(Device& device, const RenderScene& scene, const AccelOptions& options)
    : m_device(device), m_render_scene(scene), m_options(options) {
    scene.validate();
    RTCDevice dev = device.handle();
    m_rtc = rtcNewScene(dev);
    if (options.preview) {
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
        if (options.preview && obj.moving) rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_REFIT);
        rtcCommitGeometry(g);
        unsigned id = rtcAttachGeometry(m_rtc, g);
        BL_CHECK(id == m_objects.size());
        st->geom = g;
        obj.open = st->open.data();
        obj.close = st->close.empty() ? obj.open : st->close.data();
        obj.next = st->next.empty() ? obj.open : st->next.data();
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
