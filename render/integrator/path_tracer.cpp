#include "integrator/path_tracer.h"

#include <embree3/rtcore.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstring>
#include <unordered_set>

#include "base/error.h"
#include "base/log.h"
#include "base/parallel.h"
#include "embree/accel.h"
#include "integrator/bsdf.h"
#include "integrator/ray_check.h"
#include "util/murmur3.h"
#include "util/sampler.h"

namespace render {

using synth::Exit;
using synth::fail;
using synth::FileLoc;

void RenderSettings::validate() const {
    FileLoc loc{"render settings"};
    if (width < 1 || height < 1 || width > 32768 || height > 32768)
        fail(Exit::usage, loc, "image size ", width, "x", height, " is out of range");
    if (spp < 1 || spp > (1 << 20)) fail(Exit::usage, loc, "spp must be in [1, 2^20]");
    if (max_path_length < 1 || max_path_length > 1024) fail(Exit::usage, loc, "max path length must be in [1, 1024]");
    if (crypto_ranks < 0 || crypto_ranks > 16 || crypto_ranks % 2)
        fail(Exit::usage, loc, "cryptomatte ranks must be even, 0..16");
    if (tile_size < 1) fail(Exit::usage, loc, "tile size must be positive");
    if (!(clamp >= 0)) fail(Exit::usage, loc, "clamp must be >= 0");
    if (!(lod_max_pixels > 0 && lod_max_pixels <= 1e6)) fail(Exit::usage, loc, "LOD pixel error must be in (0, 1e6]");
}

namespace {

using Clock = std::chrono::steady_clock;

// User + system CPU seconds of the whole process: the work a phase does,
// whatever else the machine is running (wall time on a shared machine is not).
double process_cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

inline float power_heuristic(float a, float b) {
    float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0f;
}

// What the first surface hit contributes to the data passes.
struct FirstHit {
    bool hit = false;
    float coverage = 0;  ///< alpha of this sample: 1 opaque content, 0 transparent sky or catcher ground
    float depth = 0;
    Vec3 normal, albedo, position;
    float motion[4] = {0, 0, 0, 0};  ///< to the previous / next frame's position, pixels, y down
    unsigned object = 0;
    // Shadow catcher: direct light the ground point would get unshadowed, and what it gets.
    bool catcher = false;
    float light_unshadowed = 0, light_received = 0;
};

// Coverage per id within one pixel; small and fixed so the hot loop never allocates.
struct CryptoAccum {
    static constexpr int CAP = 16;
    uint32_t id[CAP];
    float weight[CAP];
    int n = 0;
    void add(uint32_t key, float w) {
        for (int i = 0; i < n; ++i)
            if (id[i] == key) {
                weight[i] += w;
                return;
            }
        if (n < CAP) id[n] = key, weight[n++] = w;
    }
    void write(float* out, int ranks) {
        // Sort by coverage, ties by id, so output is independent of sample order.
        for (int i = 1; i < n; ++i)
            for (int j = i; j > 0; --j) {
                bool swap = weight[j] > weight[j - 1] || (weight[j] == weight[j - 1] && id[j] < id[j - 1]);
                if (!swap) break;
                std::swap(weight[j], weight[j - 1]);
                std::swap(id[j], id[j - 1]);
            }
        for (int r = 0; r < ranks; ++r) {
            out[2 * r] = r < n ? cryptomatte_id_float(id[r]) : 0.0f;
            out[2 * r + 1] = r < n ? weight[r] : 0.0f;
        }
    }
};

inline Vec3 offset_origin(Vec3 p, Vec3 n, Vec3 dir) {
    float scale = 1e-4f * (1.0f + std::max(std::abs(p.x), std::max(std::abs(p.y), std::abs(p.z))));
    return p + n * (dot(dir, n) >= 0 ? scale : -scale);
}

inline Vec3 bary(const float* v, const std::array<int32_t, 3>& t, float u, float w) {
    const float* a = v + size_t(t[0]) * 3;
    const float* b = v + size_t(t[1]) * 3;
    const float* c = v + size_t(t[2]) * 3;
    float s = 1 - u - w;
    return {s * a[0] + u * b[0] + w * c[0], s * a[1] + u * b[1] + w * c[1], s * a[2] + u * b[2] + w * c[2]};
}

// Shared geometry's local buffers to world space (3 by 4 row-major; no-op when null).
Vec3 xform_point(const float* m, Vec3 p) {
    if (!m) return p;
    return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
            m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
}
// Normals too: instance transforms are rotations times a uniform scale.
Vec3 xform_normal(const float* m, Vec3 n) {
    if (!m) return n;
    return {m[0] * n.x + m[1] * n.y + m[2] * n.z, m[4] * n.x + m[5] * n.y + m[6] * n.z,
            m[8] * n.x + m[9] * n.y + m[10] * n.z};
}

}  // namespace

struct FrameRenderer::Impl {
    const RenderScene& scene;
    RenderSettings settings;
    Device device;
    SceneAccel accel;
    Sun sun;
    Environment env;
    float p_sun = 0;  // probability of sampling the sun in next-event estimation
    bool has_lights = false;
    std::vector<uint32_t> instance_id, template_id;  // per geometry
    std::vector<std::string> instance_names, template_names;
    /// Per geometry, positions one frame before shutter open (moving meshes only),
    /// for the motion vectors towards the previous frame.
    std::vector<std::vector<float>> prev;

    void update_previous_positions(double time) {
        prev.resize(size_t(accel.num_objects()));
        synth::parallel_for(0, accel.num_objects(), 1, [&](int64_t b, int64_t e) {
            for (int64_t g = b; g < e; ++g) {
                const AccelObject& o = accel.object(unsigned(g));
                // Shared parts index their own local vertices, not the mesh's.
                if (!o.moving || !o.mesh || o.xform) continue;
                std::vector<float>& buf = prev[size_t(g)];
                buf.resize(size_t(o.num_vertices) * 3);
                o.mesh->positions_at(time, buf.data());
            }
        });
    }

    Impl(const RenderScene& s, const RenderSettings& rs)
        : scene(s),
          settings(rs),
          accel(device, s,
                AccelOptions{rs.preview, rs.motion_blur, rs.motion_vectors, rs.refit_final_triangles,
                             int64_t(rs.width) * rs.height * rs.spp, rs.sweep_samples_per_triangle, rs.instancing,
                             rs.geometry_cache_mb * (int64_t(1) << 20), rs.max_seam_fraction,
                             LodChoice{rs.lod, rs.lod_max_pixels, rs.width, rs.height}}),
          sun(s.sun),
          env(Environment::build(s.environment, s.sun)) {
        float sun_power = sun.enabled() ? luminance(sun.irradiance()) : 0.0f;
        float env_power = env.black() ? 0.0f : PI * env.mean_luminance();
        if (sun.enabled() && env_power <= 0)
            p_sun = 1;
        else if (sun.enabled())
            p_sun = std::clamp(sun_power / (sun_power + env_power), 0.05f, 0.95f);
        has_lights = sun.enabled() || !env.black();
        // Cryptomatte names per geometry: the instance/template, else the mesh name.
        std::unordered_set<std::string> seen_instances, seen_templates;
        for (int g = 0; g < accel.num_objects(); ++g) {
            const AccelObject& o = accel.object(unsigned(g));
            std::string inst, tmpl;
            if (!o.mesh) {
                inst = tmpl = s.ground.name;
            } else {
                inst = o.instance >= 0 ? s.instance_names[size_t(o.instance)] : o.mesh->name;
                tmpl = o.template_id >= 0 ? s.template_names[size_t(o.template_id)] : o.mesh->name;
            }
            instance_id.push_back(cryptomatte_id(inst));
            template_id.push_back(cryptomatte_id(tmpl));
            // A set: scenes have many thousands of instances (and objects per instance).
            auto add_name = [](std::vector<std::string>& v, std::unordered_set<std::string>& seen,
                               const std::string& n) {
                if (seen.insert(n).second) v.push_back(n);
            };
            add_name(instance_names, seen_instances, inst);
            add_name(template_names, seen_templates, tmpl);
        }
    }

    struct FrameContext {
        int frame;
        bool blurred;
        bool camera_moves;   ///< within the shutter (per-sample camera)
        bool camera_static;  ///< one key: no camera motion at all
        bool lens;           ///< some key has an aperture: draw lens samples
        CameraState cam_open, cam_prev, cam_next;
        double t_open, t_close;
    };

    // ---- escaped: environment and sun, MIS-weighted after a bounce
    void add_escaped(Color& L, const Color& beta, Vec3 d, int bounce, float prev_pdf, FirstHit& first) const {
        if (bounce == 0) {
            // The sky is opaque content, or transparent (A = 0, RGB = 0: premultiplied).
            if (!settings.transparent_background) {
                L += env.eval(d) + sun.eval(d);
                first.coverage = 1;
            }
            return;
        }
        if (!env.black()) {
            float w = power_heuristic(prev_pdf, (1 - p_sun) * env.pdf(d));
            L += beta * env.eval(d) * w;
        }
        if (sun.enabled()) {
            float ps = sun.pdf(d);
            if (ps > 0) L += beta * sun.radiance() * power_heuristic(prev_pdf, p_sun * ps);
        }
    }

    /// Shading normal: the interpolated vertex normal on the side of wo; flat
    /// (ng) when it would face away from the viewer.
    Vec3 shading_normal(const AccelObject& obj, const RTCRayHit& rh, Vec3 ng, Vec3 wo) const {
        Vec3 n = ng;
        if (obj.normals) {
            const auto& tri = obj.triangles[rh.hit.primID];
            Vec3 ns = xform_normal(obj.xform, bary(obj.normals, tri, rh.hit.u, rh.hit.v));
            if (dot(ns, ng) < 0) ns = -ns;
            ns = normalize(ns);
            if (dot(ns, ns) > 0.5f && dot(ns, wo) > 1e-3f) n = ns;
        }
        return n;
    }

    /// The surface colour at the hit: the material's base or its texture, times the template's tint.
    Color surface_albedo(const AccelObject& obj, const Material& mat, const RTCRayHit& rh) const {
        Color base = mat.base;
        if (mat.texture >= 0 && obj.corner_uvs) {
            const float* c = obj.corner_uvs + size_t(rh.hit.primID) * 6;
            const float w = 1 - rh.hit.u - rh.hit.v;
            base = scene.textures[size_t(mat.texture)].lookup(w * c[0] + rh.hit.u * c[2] + rh.hit.v * c[4],
                                                              w * c[1] + rh.hit.u * c[3] + rh.hit.v * c[5]);
        }
        return base * scene.template_tint(obj.template_id);
    }

    // ---- AOVs of the first hit: coverage, object, depth, normal, albedo, position, motion
    void record_first_hit(const FrameContext& fc, unsigned object, const RTCRayHit& rh, Vec3 p, Vec3 n,
                          const Color& albedo, bool catcher, FirstHit& first) const {
        const AccelObject& obj = accel.object(object);
        first.hit = true;
        first.coverage = catcher ? 0.0f : 1.0f;
        first.catcher = catcher;
        first.object = object;
        first.depth = camera_depth(fc.cam_open, p);
        first.normal = n;
        first.albedo = albedo;
        first.position = p;
        // Static geometry under a static camera has zero motion exactly.
        if (settings.motion_vectors && (obj.moving || !fc.camera_static)) record_motion(fc, object, rh, first);
    }

    /// Screen-space motion of the first hit to the frames before and after.
    void record_motion(const FrameContext& fc, unsigned object, const RTCRayHit& rh, FirstHit& first) const {
        const AccelObject& obj = accel.object(object);
        const auto& tri = obj.triangles[rh.hit.primID];
        // World positions at open and one frame later; shared geometry
        // goes through its instance transforms.
        Vec3 p0 = xform_point(obj.xform, bary(obj.open, tri, rh.hit.u, rh.hit.v));
        Vec3 pn = xform_point(obj.xform_next, bary(obj.next, tri, rh.hit.u, rh.hit.v));
        // One frame earlier: flat moving meshes were evaluated there; shared
        // parts have no earlier transform kept, so their backward vector is
        // the forward one mirrored (exact for uniform motion).
        Vec3 pp = p0;
        if (obj.moving && !obj.xform && object < prev.size() && !prev[object].empty())
            pp = bary(prev[object].data(), tri, rh.hit.u, rh.hit.v);
        else if (obj.xform)
            pp = p0 * 2.0f - pn;
        float x0, y0, xp, yp, xn, yn;
        const int W = settings.width, H = settings.height;
        if (camera_project(fc.cam_open, W, H, p0, x0, y0)) {
            // A neighbour behind its camera has no screen position: no vector there.
            if (camera_project(fc.cam_prev, W, H, pp, xp, yp)) first.motion[0] = xp - x0, first.motion[1] = yp - y0;
            if (camera_project(fc.cam_next, W, H, pn, xn, yn)) first.motion[2] = xn - x0, first.motion[3] = yn - y0;
        }
    }

    /// Where a path is at one surface interaction.
    struct Vertex {
        Vec3 p, ng, n;
        const Material* mat;
        Color albedo;
        Frame frame;
        Vec3 wo_l;
        bool catcher, last;
    };

    // ---- next-event estimation: one light sample, the sun or the environment;
    // adds beta times its contribution to L.
    void add_light_sample(Color& L, const Color& beta, const Vertex& v, float time, PixelSampler& sampler,
                          FirstHit& first, uint64_t& rays, RTCIntersectContext& ctx) const {
        // Draw the light choice only when there is a choice to make.
        const bool both = p_sun > 0 && p_sun < 1;
        float u_light = both ? sampler.get_1d() : 0.5f;
        auto ul = sampler.get_2d();
        bool pick_sun = both ? u_light < p_sun : p_sun >= 1;
        float pdf_l = 0, p_pick = pick_sun ? p_sun : 1 - p_sun;
        Color le;
        Vec3 wi;
        if (pick_sun) {
            wi = sun.sample(ul[0], ul[1], pdf_l);
            le = sun.radiance();
        } else {
            wi = env.sample(ul[0], ul[1], pdf_l, le);
        }
        // A direction on different sides of the shading and geometric
        // normals would leak light through the surface: skip it.
        if (!(pdf_l > 0 && max_component(le) > 0 && (dot(wi, v.n) > 0) == (dot(wi, v.ng) > 0))) return;
        float pdf_b;
        Color f = bsdf_eval(*v.mat, v.albedo, v.wo_l, v.frame.to_local(wi), pdf_b);
        const float unshadowed = v.catcher ? luminance(f * le) / (p_pick * pdf_l) : 0.0f;
        first.light_unshadowed += unshadowed;
        const Vec3 so = offset_origin(v.p, v.ng, wi);
        BL_DCHECK(ray_is_valid(so, wi, 0, INFINITY, time));
        if (!(max_component(f) > 0 && ray_is_valid(so, wi, 0, INFINITY, time))) return;
        RTCRay sr;
        sr.org_x = so.x, sr.org_y = so.y, sr.org_z = so.z;
        sr.dir_x = wi.x, sr.dir_y = wi.y, sr.dir_z = wi.z;
        sr.tnear = 0, sr.tfar = INFINITY, sr.time = time;
        sr.mask = 0xFFFFFFFFu, sr.id = 0, sr.flags = 0;
        rtcOccluded1(accel.handle(), &ctx, &sr);
        ++rays;
        if (sr.tfar >= 0) {
            first.light_received += unshadowed;
            float pl = p_pick * pdf_l;
            // On the last interaction no BSDF ray follows: the light
            // sample alone carries this path length.
            float w = v.last ? 1.0f : power_heuristic(pl, pdf_b);
            L += beta * f * le * (w / pl);
        }
    }

    /// Continues a path whose camera ray (o, d) was already intersected: `rh`
    /// holds that first hit; bounces are traced one ray at a time.
    Color trace(const FrameContext& fc, Vec3 o, Vec3 d, float time, PixelSampler& sampler, FirstHit& first,
                uint64_t& rays, RTCRayHit& rh) const {
        RTCScene rtc = accel.handle();
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        const int max_len = settings.max_path_length;
        Color L{}, beta{1, 1, 1};
        float prev_pdf = 0;
        for (int bounce = 0;; ++bounce) {
            if (bounce > 0) {
                // Surfaces are bounded (accel's vertex check): an invalid ray is a bug.
                BL_DCHECK(ray_is_valid(o, d, 0, INFINITY, time));
                if (!ray_is_valid(o, d, 0, INFINITY, time)) break;
                rh.ray.org_x = o.x, rh.ray.org_y = o.y, rh.ray.org_z = o.z;
                rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
                rh.ray.tnear = 0, rh.ray.tfar = INFINITY, rh.ray.time = time;
                rh.ray.mask = 0xFFFFFFFFu, rh.ray.id = 0, rh.ray.flags = 0;
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(rtc, &ctx, &rh);
                ++rays;
            }
            if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
                add_escaped(L, beta, d, bounce, prev_pdf, first);
                break;
            }

            // ---- surface
            const unsigned object = accel.object_index(rh.hit.geomID, rh.hit.instID[0]);
            const AccelObject& obj = accel.object(object);
            const Vec3 p = o + d * rh.ray.tfar;
            Vec3 ng = normalize(xform_normal(obj.xform, Vec3{rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z}));
            const Vec3 wo = -d;
            if (dot(ng, wo) < 0) ng = -ng;  // every surface is two-sided
            const Vec3 n = shading_normal(obj, rh, ng, wo);
            const Material& mat = scene.materials[size_t(obj.material)];
            const Color albedo = surface_albedo(obj, mat, rh);
            const bool catcher = bounce == 0 && scene.ground.shadow_catcher && obj.mesh == nullptr;
            if (bounce == 0) record_first_hit(fc, object, rh, p, n, albedo, catcher, first);
            if (!has_lights) break;

            const Frame frame = Frame::from_normal(n);
            const bool last = bounce + 1 >= max_len;
            const Vertex v{p, ng, n, &mat, albedo, frame, frame.to_local(wo), catcher, last};
            add_light_sample(L, beta, v, time, sampler, first, rays, ctx);
            // A shadow catcher's own radiance is not part of the image.
            if (last || catcher) {
                if (catcher) L = Color{};
                break;
            }

            // ---- continue the path by sampling the BSDF
            float u_lobe = mat.type == MaterialType::diffuse ? 0.5f : sampler.get_1d();
            auto ub = sampler.get_2d();
            BsdfSample bs = bsdf_sample(mat, albedo, v.wo_l, u_lobe, ub[0], ub[1]);
            if (bs.pdf <= 0 || max_component(bs.weight) <= 0) break;
            beta *= bs.weight;
            prev_pdf = bs.pdf;
            d = frame.to_world(bs.wi);  // unit: an orthonormal frame turns a unit vector
            if ((dot(d, n) > 0) != (dot(d, ng) > 0)) break;
            o = offset_origin(p, ng, d);

            if (bounce + 1 >= settings.rr_start) {
                float q = std::min(0.95f, max_component(beta));
                if (sampler.get_1d() >= q) break;
                beta *= 1.0f / q;
            }
        }
        return L;
    }

    FrameImage render(int frame) {
        FrameImage img;
        const RenderSettings& rs = settings;
        const int W = rs.width, H = rs.height;
        img.width = W, img.height = H, img.frame = frame, img.spp = rs.spp;
        img.seed = scene.seed;
        img.scene_name = scene.name;
        img.crypto_ranks = rs.crypto_ranks;
        img.instance_names = instance_names;
        img.template_names = template_names;

        const auto t0 = Clock::now();
        const double cpu0 = process_cpu_seconds();
        accel.update(frame);
        if (rs.motion_vectors) update_previous_positions(frame + scene.camera.shutter_open - 1.0);
        img.build_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        const double update_cpu = process_cpu_seconds() - cpu0;

        FrameContext fc;
        fc.frame = frame;
        fc.t_open = frame + scene.camera.shutter_open;
        fc.t_close = frame + scene.camera.shutter_close;
        fc.blurred = accel.blurred();
        fc.cam_open = evaluate_camera(scene.camera, fc.t_open);
        fc.cam_next = evaluate_camera(scene.camera, fc.t_open + 1.0);
        fc.cam_prev = evaluate_camera(scene.camera, fc.t_open - 1.0);
        for (double t : {fc.t_open, fc.t_close, double(frame)})
            if (std::string why = camera_problem_at(scene.camera, t); !why.empty())
                fail(Exit::data, FileLoc{scene.name}, "the camera at frame ", t, ": ", why);
        fc.camera_moves = fc.blurred && scene.camera.keys.size() > 1;
        fc.camera_static = scene.camera.keys.size() <= 1;
        fc.lens = false;
        for (const auto& k : scene.camera.keys) fc.lens = fc.lens || k.aperture_radius > 0;
        const CameraState cam_frame = evaluate_camera(scene.camera, frame);
        img.world_to_camera = world_to_camera(cam_frame);
        img.world_to_ndc = world_to_ndc(cam_frame, W, H);

        const size_t np = img.pixels();
        img.rgba.assign(np * 4, 0.0f);
        img.depth.assign(np, FLT_MAX);
        img.normal.assign(np * 3, 0.0f);
        img.albedo.assign(np * 3, 0.0f);
        img.position.assign(np * 3, 0.0f);
        img.motion.assign(np * 4, 0.0f);
        if (scene.ground.enabled && scene.ground.shadow_catcher) img.shadow.assign(np, 0.0f);
        const int ranks = rs.crypto_ranks;
        img.crypto_instance.assign(np * ranks * 2, 0.0f);
        img.crypto_template.assign(np * ranks * 2, 0.0f);

        // Tiles are whole packet blocks, so a pixel's camera ray always shares its
        // packet with the same neighbours whatever the tile size or thread count.
        const int ts = (rs.tile_size + BLOCK - 1) / BLOCK * BLOCK;
        const int tiles_x = (W + ts - 1) / ts, tiles_y = (H + ts - 1) / ts;
        std::atomic<uint64_t> total_rays{0}, dropped{0}, bad_camera{0};
        const auto t1 = Clock::now();
        synth::parallel_for(0, int64_t(tiles_x) * tiles_y, 1, [&](int64_t tb, int64_t te) {
            uint64_t rays = 0, drop = 0, bad = 0;
            for (int64_t tile = tb; tile < te; ++tile) {
                const int x0 = int(tile % tiles_x) * ts, y0 = int(tile / tiles_x) * ts;
                const int x1 = std::min(W, x0 + ts), y1 = std::min(H, y0 + ts);
                for (int by = y0; by < y1; by += BLOCK)
                    for (int bx = x0; bx < x1; bx += BLOCK) render_block(fc, img, bx, by, rays, drop, bad);
            }
            total_rays += rays;
            dropped += drop;
            bad_camera += bad;
        });
        img.render_seconds = std::chrono::duration<double>(Clock::now() - t1).count();
        img.rays = total_rays.load();
        img.dropped_samples = dropped.load();
        // Rays Embree would abort on are never traced; a camera that makes them is bad scene data.
        if (bad_camera.load())
            fail(Exit::data, FileLoc{scene.name}, "frame ", frame, ": the camera makes ", bad_camera.load(),
                 " non-finite or out-of-range rays (check its position, look_at, up, fov, aperture and "
                 "focus distance)");
        if (img.dropped_samples) synth::warn("frame ", frame, ": ", img.dropped_samples, " non-finite samples dropped");
        if (synth::log_level() >= synth::LogLevel::debug) {
            std::string shared;
            if (const SharingStats* st = accel.sharing())
                shared = synth::str_cat(
                    "shared geometry: ", st->references, " instance parts on ", st->distinct, " scenes (", st->built,
                    " built), ", st->triangles_drawn, " triangles drawn, ", st->triangles_stored, " stored, ",
                    st->triangles_unique, " unique, ", st->triangles_seam, " in seams, ", st->triangles_blend,
                    " in blends; cache ", st->cache_bytes >> 20, " MB, ", st->evicted, " evicted; ",
                    settings.lod ? synth::str_cat("lod: ", st->coarse, " instances coarser, ", st->triangles_drawn,
                                                  " of ", st->triangles_full, " full-detail triangles; ")
                                 : std::string());
            synth::log_debug(synth::str_cat("frame ", frame, ": ", shared, "update ", img.build_seconds, " s, render ",
                                            img.render_seconds, " s, update CPU ", update_cpu, " s"));
        }
        return img;
    }

    static constexpr int BLOCK = 4;  ///< camera rays go to Embree as 4 x 4 packets
    static constexpr int LANES = BLOCK * BLOCK;

    // What one pixel gathers over its samples.
    struct PixelAccum {
        Color sum{};
        int hits = 0;
        float zmin = FLT_MAX;
        Vec3 nsum{}, asum{}, psum{};
        float coverage = 0;
        float msum[4] = {0, 0, 0, 0};
        int catcher_hits = 0;
        double unshadowed = 0, received = 0;
        CryptoAccum ci, ct;
    };

    // One 4 x 4 block of pixels: for each sample index, the 16 camera rays are
    // intersected as one coherent packet, then each path continues alone. Every
    // pixel still sums its samples in index order with its own sampler, so the
    // result is the per-pixel loop's, independent of blocks and threads.
    // One sample's radiance and first-hit AOVs into its pixel's sums.
    void accumulate(const FirstHit& first, const Color& L, float inv_spp, PixelAccum& a) const {
        a.sum += L;
        a.coverage += first.coverage;
        if (first.catcher) {
            ++a.catcher_hits;
            a.unshadowed += first.light_unshadowed;
            a.received += first.light_received;
        }
        if (first.hit) {
            ++a.hits;
            a.zmin = std::min(a.zmin, first.depth);
            a.nsum += first.normal;
            a.asum += first.albedo;
            a.psum += first.position;
            for (int k = 0; k < 4; ++k) a.msum[k] += first.motion[k];
            if (settings.crypto_ranks > 0) {
                a.ci.add(instance_id[first.object], inv_spp);
                a.ct.add(template_id[first.object], inv_spp);
            }
        }
    }

    // A pixel's sums as the frame's channels at pixel index i.
    void write_pixel(PixelAccum& a, size_t i, float inv_spp, FrameImage& img) const {
        const RenderSettings& rs = settings;
        float* c = &img.rgba[i * 4];
        c[0] = a.sum.x * inv_spp, c[1] = a.sum.y * inv_spp, c[2] = a.sum.z * inv_spp;
        c[3] = a.coverage * inv_spp;
        // Ratio of sums over the ground's samples (less noisy than a mean of
        // ratios), weighted by how much of the pixel the ground covers.
        if (!img.shadow.empty() && a.catcher_hits && a.unshadowed > 0)
            img.shadow[i] = float(a.catcher_hits * inv_spp * std::clamp(1.0 - a.received / a.unshadowed, 0.0, 1.0));
        if (a.hits) {
            const float ih = 1.0f / a.hits;
            img.depth[i] = a.zmin;
            for (int k = 0; k < 3; ++k) {
                img.normal[i * 3 + k] = a.nsum[k] * ih;
                img.albedo[i * 3 + k] = a.asum[k] * ih;
                img.position[i * 3 + k] = a.psum[k] * ih;
            }
            for (int k = 0; k < 4; ++k) img.motion[i * 4 + k] = a.msum[k] * ih;
        }
        if (rs.crypto_ranks > 0) {
            a.ci.write(&img.crypto_instance[i * rs.crypto_ranks * 2], rs.crypto_ranks);
            a.ct.write(&img.crypto_template[i * rs.crypto_ranks * 2], rs.crypto_ranks);
        }
    }

    void render_block(const FrameContext& fc, FrameImage& img, int bx, int by, uint64_t& rays, uint64_t& drop,
                      uint64_t& bad_camera) const {
        const RenderSettings& rs = settings;
        PixelSampler samplers[LANES];
        PixelAccum acc[LANES];
        alignas(64) int valid[LANES];
        int n_valid = 0;
        for (int lane = 0; lane < LANES; ++lane) {
            const int px = bx + lane % BLOCK, py = by + lane / BLOCK;
            valid[lane] = px < rs.width && py < rs.height ? -1 : 0;
            if (valid[lane]) {
                samplers[lane] = PixelSampler(scene.seed, fc.frame, px, py);
                ++n_valid;
            }
        }
        RTCScene rtc = accel.handle();
        RTCIntersectContext coherent;
        rtcInitIntersectContext(&coherent);
        coherent.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        const float inv_spp = 1.0f / rs.spp;
        // Lanes outside the image are masked off but still read by Embree's
        // packet checks: start from a defined (empty) ray in every lane.
        alignas(64) RTCRayHit16 packet;
        alignas(64) int active[LANES];
        // Lanes off the image stay inactive for good; a lane whose camera ray is
        // invalid sits out one sample.
        for (int lane = 0; lane < LANES; ++lane) set_lane_inactive(packet, lane);
        Vec3 org[LANES], dir[LANES];
        float times[LANES];
        for (int s = 0; s < rs.spp; ++s) {
            for (int lane = 0; lane < LANES; ++lane) {
                active[lane] = 0;
                if (!valid[lane]) continue;
                PixelSampler& sampler = samplers[lane];
                sampler.start_sample(static_cast<uint32_t>(s));
                // Lens and shutter dimensions are drawn only when they are used.
                const auto uf = sampler.get_2d();
                const auto ul = fc.lens ? sampler.get_2d() : std::array<float, 2>{0.5f, 0.5f};
                const float ut = fc.blurred ? clamp_ray_time(sampler.get_1d()) : 0.0f;
                const CameraState cam = fc.camera_moves
                                            ? evaluate_camera(scene.camera, fc.t_open + (fc.t_close - fc.t_open) * ut)
                                            : fc.cam_open;
                const int px = bx + lane % BLOCK, py = by + lane / BLOCK;
                camera_ray(cam, rs.width, rs.height, px + uf[0], py + uf[1], ul[0], ul[1], org[lane], dir[lane]);
                times[lane] = ut;
                if (!ray_is_valid(org[lane], dir[lane], 0, INFINITY, ut)) {
                    set_lane_inactive(packet, lane);
                    ++bad_camera;
                    continue;
                }
                active[lane] = -1;
                packet.ray.org_x[lane] = org[lane].x, packet.ray.org_y[lane] = org[lane].y;
                packet.ray.org_z[lane] = org[lane].z;
                packet.ray.dir_x[lane] = dir[lane].x, packet.ray.dir_y[lane] = dir[lane].y;
                packet.ray.dir_z[lane] = dir[lane].z;
                packet.ray.tnear[lane] = 0, packet.ray.tfar[lane] = INFINITY;
                packet.ray.time[lane] = ut;
                packet.ray.mask[lane] = 0xFFFFFFFFu, packet.ray.id[lane] = unsigned(lane);
                packet.ray.flags[lane] = 0;
                packet.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
                packet.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect16(active, rtc, &coherent, &packet);
            rays += uint64_t(n_valid);
            for (int lane = 0; lane < LANES; ++lane) {
                if (!active[lane]) continue;
                RTCRayHit rh;
                rh.ray.org_x = org[lane].x, rh.ray.org_y = org[lane].y, rh.ray.org_z = org[lane].z;
                rh.ray.dir_x = dir[lane].x, rh.ray.dir_y = dir[lane].y, rh.ray.dir_z = dir[lane].z;
                rh.ray.tnear = 0, rh.ray.tfar = packet.ray.tfar[lane], rh.ray.time = times[lane];
                rh.hit.geomID = packet.hit.geomID[lane], rh.hit.primID = packet.hit.primID[lane];
                rh.hit.instID[0] = packet.hit.instID[0][lane];
                rh.hit.u = packet.hit.u[lane], rh.hit.v = packet.hit.v[lane];
                rh.hit.Ng_x = packet.hit.Ng_x[lane], rh.hit.Ng_y = packet.hit.Ng_y[lane];
                rh.hit.Ng_z = packet.hit.Ng_z[lane];
                FirstHit first;
                Color L = trace(fc, org[lane], dir[lane], times[lane], samplers[lane], first, rays, rh);
                if (!is_finite(L)) {
                    ++drop;
                    L = Color{};
                }
                if (rs.clamp > 0) {
                    float lum = luminance(L);
                    if (lum > rs.clamp) L *= rs.clamp / lum;
                }
                accumulate(first, L, inv_spp, acc[lane]);
            }
        }
        for (int lane = 0; lane < LANES; ++lane) {
            if (!valid[lane]) continue;
            const int px = bx + lane % BLOCK, py = by + lane / BLOCK;
            write_pixel(acc[lane], size_t(py) * rs.width + px, inv_spp, img);
        }
    }
};

FrameRenderer::FrameRenderer(const RenderScene& scene, const RenderSettings& settings) {
    settings.validate();
    m_impl = std::make_unique<Impl>(scene, settings);
}

FrameRenderer::~FrameRenderer() = default;

FrameImage FrameRenderer::render(int frame) { return m_impl->render(frame); }

FrameImage render_frame(const RenderScene& scene, int frame, const RenderSettings& settings) {
    FrameRenderer r(scene, settings);
    return r.render(frame);
}

}  // namespace render
