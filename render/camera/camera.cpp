#include "camera/camera.h"

#include <cmath>

#include "base/error.h"
#include "base/vec3d.h"

namespace render {

namespace {

using synth::Vec3d;

Vec3 to_float(const Vec3d& v) { return {float(v[0]), float(v[1]), float(v[2])}; }

}  // namespace

CameraState camera_state(const CameraKey& k) {
    // The pose rounded to float first, then the basis in float: a still camera
    // gives the same rays, bit for bit, as when keys were kept in float.
    const Vec3 position = to_float(k.position), look_at = to_float(k.look_at);
    CameraState c;
    c.position = position;
    c.forward = normalize(look_at - position);
    c.right = normalize(cross(c.forward, to_float(k.up)));
    c.up = cross(c.right, c.forward);
    c.tan_half_fov = std::tan(0.5f * float(k.fov_deg) * PI / 180.0f);
    c.aperture_radius = float(k.aperture_radius);
    c.focus_distance = k.focus_distance > 0 ? float(k.focus_distance) : length(look_at - position);
    if (!(c.focus_distance > 0)) c.focus_distance = 1;
    return c;
}

CameraState evaluate_camera(const CameraDesc& desc, double time) {
    return camera_state(synth::camera_pose_at(desc.keys, time));
}

namespace {

// Embree's limit on ray origins (see integrator/ray_check.h), with room for lens offsets.
constexpr double CAMERA_COORD_LIMIT = 1e18;

bool bounded(const Vec3d& v, double limit) {
    return std::abs(v[0]) <= limit && std::abs(v[1]) <= limit && std::abs(v[2]) <= limit;
}

// What is wrong with one key's geometry and lens ("" = nothing).
std::string key_problem(const CameraKey& k) {
    if (!bounded(k.position, CAMERA_COORD_LIMIT)) return "position is non-finite or huge";
    if (!bounded(k.look_at, CAMERA_COORD_LIMIT)) return "look_at is non-finite or huge";
    if (!bounded(k.up, CAMERA_COORD_LIMIT) || !(synth::dot(k.up, k.up) > 0)) return "up is zero, non-finite or huge";
    const Vec3d view = synth::sub(k.look_at, k.position);
    if (!(synth::dot(view, view) > 0)) return "look_at equals position";
    const Vec3d side = synth::cross(synth::unit(view), synth::unit(k.up));
    if (!(synth::norm(side) > 1e-6)) return "up is parallel to the view direction";
    if (!(k.fov_deg > 0 && k.fov_deg < 180)) return "fov_deg must be in (0, 180)";
    if (!(k.aperture_radius >= 0 && k.aperture_radius <= CAMERA_COORD_LIMIT)) return "aperture must be finite and >= 0";
    if (!(k.focus_distance >= 0 && k.focus_distance <= CAMERA_COORD_LIMIT))
        return "focus distance must be finite and >= 0";
    return "";
}

}  // namespace

std::string camera_problem_at(const CameraDesc& desc, double time) {
    return key_problem(synth::camera_pose_at(desc.keys, time));
}

std::string camera_desc_problem(const CameraDesc& desc) {
    if (!std::isfinite(desc.shutter_open) || !std::isfinite(desc.shutter_close) ||
        desc.shutter_open > desc.shutter_close || desc.shutter_close - desc.shutter_open > 1e6f)
        return synth::str_cat("shutter [", desc.shutter_open, ", ", desc.shutter_close,
                              "] is not a finite interval with open <= close");
    for (size_t i = 0; i < desc.keys.size(); ++i) {
        const CameraKey& k = desc.keys[i];
        auto key = [&](const char* what) { return synth::str_cat("key ", i, " (time ", k.time, "): ", what); };
        if (!std::isfinite(k.time)) return key("time is not finite");
        if (i > 0 && k.time < desc.keys[i - 1].time) return key("keys are not sorted by time");
        if (std::string why = key_problem(k); !why.empty()) return key(why.c_str());
    }
    return "";
}

void camera_ray(const CameraState& cam, int width, int height, float fx, float fy, float lu, float lv, Vec3& origin,
                Vec3& dir) {
    // Film coordinates without divisions: this runs once per camera sample.
    const float ty = cam.tan_half_fov, tx = ty * static_cast<float>(width) / static_cast<float>(height);
    const float sx = (fx * (2.0f / float(width)) - 1.0f) * tx;
    const float sy = (1.0f - fy * (2.0f / float(height))) * ty;
    Vec3 d = cam.forward + cam.right * sx + cam.up * sy;
    if (cam.aperture_radius <= 0) {
        origin = cam.position;
        dir = d * (1.0f / std::sqrt(dot(d, d)));
        return;
    }
    // Thin lens: concentric disk sample, rays converge on the focus plane.
    float a = 2 * lu - 1, b = 2 * lv - 1, r, phi;
    if (a == 0 && b == 0) {
        r = 0, phi = 0;
    } else if (std::abs(a) > std::abs(b)) {
        r = a, phi = (PI / 4) * (b / a);
    } else {
        r = b, phi = PI / 2 - (PI / 4) * (a / b);
    }
    Vec3 lens = (cam.right * std::cos(phi) + cam.up * std::sin(phi)) * (r * cam.aperture_radius);
    Vec3 focus = cam.position + d * cam.focus_distance;
    origin = cam.position + lens;
    dir = normalize(focus - origin);
}

bool camera_project(const CameraState& cam, int width, int height, Vec3 p, float& fx, float& fy) {
    Vec3 v = p - cam.position;
    float z = dot(v, cam.forward);
    if (z <= 1e-8f) return false;
    float aspect = static_cast<float>(width) / static_cast<float>(height);
    float sx = dot(v, cam.right) / (z * cam.tan_half_fov * aspect);
    float sy = dot(v, cam.up) / (z * cam.tan_half_fov);
    fx = (sx + 1.0f) * 0.5f * width;
    fy = (1.0f - sy) * 0.5f * height;
    return true;
}

Mat4 world_to_camera(const CameraState& cam) {
    // OpenEXR's (and RenderMan's) camera space is left-handed: x right, y up,
    // +z the viewing direction, so points in front have z > 0.
    Vec3 rows[3] = {cam.right, cam.up, cam.forward};
    Mat4 m;
    for (int i = 0; i < 3; ++i) {
        m.m[i * 4 + 0] = rows[i].x;
        m.m[i * 4 + 1] = rows[i].y;
        m.m[i * 4 + 2] = rows[i].z;
        m.m[i * 4 + 3] = -dot(rows[i], cam.position);
    }
    return m;
}

Mat4 world_to_ndc(const CameraState& cam, int width, int height) {
    const float ty = cam.tan_half_fov, tx = ty * static_cast<float>(width) / static_cast<float>(height);
    // With camera depth d = z: x_ndc = (0.5 x / tx + 0.5 d) / d, y_ndc = (-0.5 y / ty + 0.5 d) / d,
    // so NDC (0,0) is the image's upper-left corner and (1,1) its lower right, y down,
    // matching camera_ray's pixels (fx / width, fy / height). The third row keeps
    // 1 / d, so the matrix is invertible (z is discarded for NDC, as OpenEXR says).
    Mat4 proj;
    proj.m[0] = 0.5f / tx;
    proj.m[2] = 0.5f;
    proj.m[5] = -0.5f / ty;
    proj.m[6] = 0.5f;
    proj.m[10] = 0;
    proj.m[11] = 1;
    proj.m[14] = 1;
    proj.m[15] = 0;
    return proj * world_to_camera(cam);
}

}  // namespace render
