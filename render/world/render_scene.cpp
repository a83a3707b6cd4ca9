#include "world/render_scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "base/error.h"

namespace render {

using synth::Exit;
using synth::fail;
using synth::FileLoc;

void Mesh::positions_at(double time, float* out) const {
    if (evaluate) {
        evaluate(time, out);
        return;
    }
    const size_t n3 = size_t(num_vertices) * 3;
    const size_t keys = n3 ? positions.size() / n3 : 0;
    if (keys <= 1) {
        if (keys == 1) std::memcpy(out, positions.data(), n3 * sizeof(float));
        return;
    }
    double k = (time - key_start) / (key_step != 0 ? key_step : 1.0);
    k = std::clamp(k, 0.0, double(keys - 1));
    size_t k0 = std::min(keys - 2, static_cast<size_t>(std::floor(k)));
    float s = static_cast<float>(k - double(k0));
    const float* a = positions.data() + k0 * n3;
    const float* b = a + n3;
    for (size_t i = 0; i < n3; ++i) out[i] = a[i] + (b[i] - a[i]) * s;
}

void RenderScene::validate() const {
    FileLoc loc{name};
    if (materials.empty()) fail(Exit::data, loc, "scene has no materials");
    for (const auto& m : materials) {
        if (m.transmission < 0 || m.transmission > 1)
            fail(Exit::data, loc, "material '", m.name, "': transmission must be in [0, 1]");
        if (m.roughness < 0 || m.roughness > 1)
            fail(Exit::data, loc, "material '", m.name, "': roughness must be in [0, 1]");
        if (m.texture >= 0 && (size_t(m.texture) >= textures.size() ||
                               textures[size_t(m.texture)].texels.size() !=
                                   size_t(textures[size_t(m.texture)].width) * textures[size_t(m.texture)].height ||
                               textures[size_t(m.texture)].texels.empty()))
            fail(Exit::data, loc, "material '", m.name, "': texture index ", m.texture, " is not a usable texture");
    }
    // Instances share their template's triangles: check those once.
    std::vector<const AnimatedTemplate*> checked;
    for (const auto& mesh : meshes) {
        auto where = [&] { return synth::str_cat("mesh '", mesh.name, "'"); };
        const auto& tris = mesh.tris();
        if (mesh.animated && (mesh.animated->num_vertices != mesh.num_vertices ||
                              mesh.animated->seam_offsets.size() != size_t(mesh.num_vertices) + 1))
            fail(Exit::data, loc, where(), ": its animated template does not match it");
        if (mesh.material < 0 || size_t(mesh.material) >= materials.size())
            fail(Exit::data, loc, where(), ": material index ", mesh.material, " out of range");
        if (mesh.instance >= 0 && size_t(mesh.instance) >= instance_names.size())
            fail(Exit::data, loc, where(), ": instance index ", mesh.instance, " out of range");
        if (mesh.template_id >= 0 && size_t(mesh.template_id) >= template_names.size())
            fail(Exit::data, loc, where(), ": template index ", mesh.template_id, " out of range");
        if (mesh.num_vertices <= 0) fail(Exit::data, loc, where(), ": no vertices");
        if (mesh.corner_uvs && mesh.corner_uvs->size() != tris.size() * 6)
            fail(Exit::data, loc, where(), ": ", mesh.corner_uvs->size(), " corner UV values for ", tris.size(),
                 " triangles (expected 6 per triangle)");
        // Embree rejects empty buffers; a builder should leave empty meshes out.
        if (tris.empty()) fail(Exit::data, loc, where(), ": no triangles");
        const size_t n3 = size_t(mesh.num_vertices) * 3;
        if (!mesh.evaluate && (mesh.positions.empty() || mesh.positions.size() % n3 != 0))
            fail(Exit::data, loc, where(), ": ", mesh.positions.size(), " position values are not a whole number of ",
                 mesh.num_vertices, "-vertex keys");
        if (mesh.animated && mesh.triangles.empty()) {
            if (std::find(checked.begin(), checked.end(), mesh.animated.get()) != checked.end()) continue;
            checked.push_back(mesh.animated.get());
            float previous = 0;
            for (const TemplateLevel& level : mesh.animated->levels) {
                if (level.triangles.empty() || !(level.error >= previous) || !std::isfinite(level.error))
                    fail(Exit::data, loc, where(), ": its template's levels of detail are empty or out of order");
                previous = level.error;
                if (level.corner_uvs && level.corner_uvs->size() != level.triangles.size() * 6)
                    fail(Exit::data, loc, where(), ": a level of detail's corner UVs do not match its triangles");
                for (const auto& tr : level.triangles)
                    for (int32_t v : tr)
                        if (v < 0 || v >= mesh.num_vertices)
                            fail(Exit::data, loc, where(), ": a level of detail has vertex index ", v, " outside [0, ",
                                 mesh.num_vertices, ")");
            }
        }
        for (size_t t = 0; t < tris.size(); ++t)
            for (int c = 0; c < 3; ++c)
                if (tris[t][c] < 0 || tris[t][c] >= mesh.num_vertices)
                    fail(Exit::data, loc, where(), ": triangle ", t, " has vertex index ", tris[t][c], " outside [0, ",
                         mesh.num_vertices, ")");
    }
    if (ground.enabled && (ground.material < 0 || size_t(ground.material) >= materials.size()))
        fail(Exit::data, loc, "ground: material index out of range");
    // Numbers that reach Embree as ray origins or directions (whose asserts abort
    // the process), or every pixel as radiance: checked before any frame.
    constexpr float LIMIT = 1e18f;
    auto bounded = [&](Vec3 v) { return std::abs(v.x) <= LIMIT && std::abs(v.y) <= LIMIT && std::abs(v.z) <= LIMIT; };
    auto radiance_ok = [&](Color c) { return c.x >= 0 && c.y >= 0 && c.z >= 0 && bounded(c); };
    for (const auto& m : materials)
        if (!radiance_ok(m.base) || !std::isfinite(m.specular))
            fail(Exit::data, loc, "material '", m.name, "': colour must be finite and >= 0");
    if (ground.enabled && (!(std::abs(ground.height) <= LIMIT) || !(ground.half_size > 0 && ground.half_size <= LIMIT)))
        fail(Exit::data, loc, "ground: height and size must be finite (|value| <= 1e18, size > 0)");
    if (std::string why = camera_desc_problem(camera); !why.empty()) fail(Exit::data, loc, "camera: ", why);
    if (sun.enabled) {
        if (!bounded(sun.direction) || !(length(sun.direction) > 0) || !is_finite(normalize(sun.direction)))
            fail(Exit::data, loc, "sun: direction must be finite and non-zero");
        if (!radiance_ok(sun.irradiance)) fail(Exit::data, loc, "sun: irradiance must be finite and >= 0");
        if (!(sun.angular_diameter_deg > 0 && sun.angular_diameter_deg < 180))
            fail(Exit::data, loc, "sun: angular diameter must be in (0, 180) degrees");
    }
    if (environment.kind == EnvironmentDesc::Kind::constant && !radiance_ok(environment.constant))
        fail(Exit::data, loc, "environment: radiance must be finite and >= 0");
    if (!std::isfinite(environment.sky_scale) || !std::isfinite(environment.map_scale) ||
        !std::isfinite(environment.map_rotation_deg) || !std::isfinite(environment.turbidity))
        fail(Exit::data, loc, "environment: scale, rotation and turbidity must be finite");
}

}  // namespace render
