// Small analytic scenes for the render tests.
#pragma once

#include <cmath>
#include <string>

#include "world/render_scene.h"

namespace bltest {

/// UV sphere of `radius` at `center` (closed, convex).
inline render::Mesh sphere_mesh(const std::string& name, render::Vec3 center, float radius, int rings = 24,
                                int segments = 48) {
    render::Mesh m;
    m.name = name;
    for (int r = 0; r <= rings; ++r) {
        float th = render::PI * r / rings;
        for (int s = 0; s < segments; ++s) {
            float ph = 2 * render::PI * s / segments;
            m.positions.push_back(center.x + radius * std::sin(th) * std::cos(ph));
            m.positions.push_back(center.y + radius * std::cos(th));
            m.positions.push_back(center.z + radius * std::sin(th) * std::sin(ph));
        }
    }
    m.num_vertices = (rings + 1) * segments;
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            int a = r * segments + s, b = r * segments + (s + 1) % segments;
            int c = a + segments, d = b + segments;
            if (r > 0) m.triangles.push_back({a, b, d});
            if (r < rings - 1) m.triangles.push_back({a, d, c});
        }
    return m;
}

/// Axis-aligned quad in the plane y = `y` over [x0,x1] x [z0,z1].
inline render::Mesh quad_mesh(const std::string& name, float x0, float x1, float z0, float z1, float y = 0) {
    render::Mesh m;
    m.name = name;
    m.positions = {x0, y, z0, x1, y, z0, x1, y, z1, x0, y, z1};
    m.num_vertices = 4;
    m.triangles = {{0, 2, 1}, {0, 3, 2}};
    return m;
}

/// Camera at `pos` looking at `at`.
inline render::CameraDesc look(render::Vec3 pos, render::Vec3 at, float fov = 40, render::Vec3 up = {0, 1, 0}) {
    render::CameraDesc c;
    render::CameraKey k;
    k.position = render::key_point(pos);
    k.look_at = render::key_point(at);
    k.up = render::key_point(up);
    k.fov_deg = fov;
    c.keys = {k};
    return c;
}

/// Furnace: a diffuse sphere of albedo `albedo` under a uniform environment of radiance 1.
inline render::RenderScene furnace_scene(float albedo) {
    render::RenderScene s;
    s.name = "furnace";
    s.materials[0].base = render::Color{albedo};
    s.meshes.push_back(sphere_mesh("ball", {0, 0, 0}, 1.0f));
    s.camera = look({0, 0, -4}, {0, 0, 0}, 30);
    s.environment.kind = render::EnvironmentDesc::Kind::constant;
    s.environment.constant = render::Color{1.0f};
    return s;
}

/// A few waving sheets (evaluated per time) over a ground, a sun and sky,
/// shutter open: exercises motion blur, thin/glossy materials and Cryptomatte.
inline render::RenderScene waving_scene() {
    using namespace render;
    RenderScene s;
    s.name = "waving";
    s.seed = 7;
    s.materials = {Material{"ground", MaterialType::diffuse, {0.5f, 0.5f, 0.5f}},
                   Material{"cloth", MaterialType::thin, {0.8f, 0.3f, 0.2f}, 0.4f},
                   Material{"shiny", MaterialType::glossy, {0.2f, 0.4f, 0.8f}, 0, 0.3f, 0.04f}};
    s.template_names = {"flag", "panel"};
    s.template_colors = {Color{1, 1, 1}, Color{0.5f, 1, 0.5f}};
    for (int k = 0; k < 4; ++k) {
        Mesh m = quad_mesh("sheet" + std::to_string(k), 0, 1, 0, 1);
        const int res = 6;
        m.num_vertices = (res + 1) * (res + 1);
        m.triangles.clear();
        m.positions.clear();
        for (int j = 0; j < res; ++j)
            for (int i = 0; i < res; ++i) {
                int a = j * (res + 1) + i;
                m.triangles.push_back({a, a + 1, a + res + 2});
                m.triangles.push_back({a, a + res + 2, a + res + 1});
            }
        const float cx = -1.5f + k * 1.1f;
        m.evaluate = [=](double t, float* out) {
            for (int j = 0; j <= res; ++j)
                for (int i = 0; i <= res; ++i) {
                    float u = float(i) / res, v = float(j) / res;
                    float* p = out + (j * (res + 1) + i) * 3;
                    p[0] = cx + u;
                    p[1] = 0.2f + v;
                    p[2] = 0.3f * u * std::sin(float(t) * 0.5f + 4 * u + k);
                }
        };
        m.material = 1 + k % 2;
        m.template_id = k % 2;
        m.instance = k;
        s.instance_names.push_back("sheet" + std::to_string(k));
        s.meshes.push_back(std::move(m));
    }
    s.ground.enabled = true;
    s.ground.material = 0;
    s.camera = look({0, 1.5f, -5}, {0, 0.6f, 0}, 45);
    s.camera.keys.push_back(s.camera.keys[0]);
    s.camera.keys[1].time = 100;
    s.camera.keys[1].position = {0.5f, 1.5f, -5};
    s.camera.shutter_open = -0.25f;
    s.camera.shutter_close = 0.25f;
    s.sun.enabled = true;
    s.sun.direction = normalize(Vec3{0.4f, 0.8f, -0.3f});
    s.environment.kind = EnvironmentDesc::Kind::sky;
    return s;
}

}  // namespace bltest
