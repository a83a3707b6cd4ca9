#include "camera/camera.h"

#include <algorithm>
#include <cmath>

namespace render {

CameraState evaluate_camera(const CameraDesc& desc, double time) {
    CameraKey k;
    if (!desc.keys.empty()) {
        const auto& keys = desc.keys;
        if (time <= keys.front().time) {
            k = keys.front();
        } else if (time >= keys.back().time) {
            k = keys.back();
        } else {
            auto it = std::upper_bound(keys.begin(), keys.end(), time,
                                       [](double t, const CameraKey& key) { return t < key.time; });
            const CameraKey& b = *it;
            const CameraKey& a = *(it - 1);
            float s = static_cast<float>((time - a.time) / std::max(1e-12, b.time - a.time));
            k.position = lerp(a.position, b.position, s);
            k.look_at = lerp(a.look_at, b.look_at, s);
            k.up = lerp(a.up, b.up, s);
            k.fov_deg = a.fov_deg + (b.fov_deg - a.fov_deg) * s;
            k.aperture_radius = a.aperture_radius + (b.aperture_radius - a.aperture_radius) * s;
            k.focus_distance = a.focus_distance + (b.focus_distance - a.focus_distance) * s;
        }
    }
    CameraState c;
    c.position = k.position;
    c.forward = normalize(k.look_at - k.position);
    c.right = normalize(cross(c.forward, k.up));
    c.up = cross(c.right, c.forward);
    c.tan_half_fov = std::tan(0.5f * k.fov_deg * PI / 180.0f);
    c.aperture_radius = k.aperture_radius;
    c.focus_distance = k.focus_distance > 0 ? k.focus_distance : length(k.look_at - k.position);
    if (!(c.focus_distance > 0)) c.focus_distance = 1;
    return c;
}

void camera_ray(const CameraState& cam, int width, int height, float fx, float fy, float lu,
                float lv, Vec3& origin, Vec3& dir) {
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
