#include "bridge/scene_bridge.h"

#include <cmath>

#include "base/log.h"

namespace render {
namespace {

Vec3 vec3(const synth::Vec3d& v) { return {float(v[0]), float(v[1]), float(v[2])}; }

Material material_for(const synth::TemplateDesc& t) {
    Material m;
    m.name = t.name;
    // Two-sided thin sheets (flags, leaves) scatter light through as well.
    m.type = t.material.two_sided ? MaterialType::thin : (t.material.roughness < 0.35 ? MaterialType::glossy : MaterialType::diffuse);
    m.base = Color{float(t.material.color[0]), float(t.material.color[1]), float(t.material.color[2])};
    m.transmission = float(t.material.two_sided && t.material.transmission == 0 ? 0.25 : t.material.transmission);
    m.roughness = float(t.material.roughness);
    return m;
}

}  // namespace

SceneForRender build_render_scene(const synth::PreparedScene& ps, synth::Plan plan) {
    SceneForRender out;
    out.plan = std::make_shared<const synth::Plan>(std::move(plan));
    out.evaluator = std::make_shared<const synth::PlanEvaluator>(ps.motions, *out.plan);
    const synth::SceneDesc& d = ps.desc;
    RenderScene& rs = out.scene;
    rs.name = d.name;
    rs.seed = d.seed;

    // ---- materials: one per template, plus the ground
    // A texture (the scene's material.texture, else the image a glTF source
    // embeds) needs UVs from the source; its instances share one UV array.
    rs.materials.clear();
    std::vector<std::shared_ptr<const std::vector<float>>> template_uvs(d.templates.size());
    for (size_t ti = 0; ti < d.templates.size(); ++ti) {
        const auto& t = d.templates[ti];
        Material m = material_for(t);
        const synth::MeshAnimation& src = ps.templates[ti].anim;
        const bool wants = !t.material.texture.empty() || !src.texture_bytes.empty();
        if (wants && !src.has_uvs()) {
            synth::warn(t.loc.str(), ": template \"", t.name, "\": its source has no UVs, so its texture ",
                        "cannot be mapped; using its colour");
        } else if (wants) {
            if (!t.material.texture.empty()) {
                rs.textures.push_back(load_texture(t.material.texture));
            } else {
                rs.textures.push_back(decode_texture(src.texture_bytes.data(), src.texture_bytes.size(),
                                                     src.source_name + " (base-colour image)"));
            }
            m.texture = int(rs.textures.size()) - 1;
            template_uvs[ti] = std::make_shared<const std::vector<float>>(src.corner_uvs);
        }
        rs.materials.push_back(std::move(m));
        rs.template_names.push_back(t.name);
    }
    Material ground;
    ground.name = "ground";
    ground.base = Color{0.28f, 0.33f, 0.18f};  // meadow green-brown
    rs.materials.push_back(ground);
    rs.ground.enabled = d.render.ground != synth::GroundMode::hidden;
    rs.ground.shadow_catcher = d.render.ground == synth::GroundMode::shadow_catcher;
    rs.ground.material = int(rs.materials.size()) - 1;

    // ---- one mesh per instance, evaluated from the plan
    for (size_t i = 0; i < ps.instances.size(); ++i) {
        const int ti = ps.instances[i].template_index;
        const synth::MeshAnimation& src = ps.templates[size_t(ti)].anim;
        Mesh m;
        m.name = synth::instance_name(ps, int(i));
        m.material = ti;
        m.instance = int(rs.instance_names.size());
        rs.instance_names.push_back(m.name);
        m.template_id = ti;
        m.num_vertices = src.num_vertices;
        m.triangles = src.triangles;
        m.corner_uvs = template_uvs[size_t(ti)];
        const synth::PreparedScene* prepared = &ps;
        std::shared_ptr<const synth::Plan> p = out.plan;
        std::shared_ptr<const synth::PlanEvaluator> e = out.evaluator;
        const int instance = int(i);
        m.evaluate = [prepared, p, e, instance](double time, float* xyz) {
            synth::instance_world_positions(*prepared, *p, *e, instance, float(time), xyz);
        };
        rs.meshes.push_back(std::move(m));
    }

    // ---- camera keys from [camera]
    CameraKey base;
    base.position = vec3(d.camera.position);
    base.look_at = vec3(d.camera.look_at);
    base.up = vec3(d.camera.up);
    base.fov_deg = float(d.camera.fov_deg);
    base.aperture_radius = float(d.camera.aperture * 0.5);
    base.focus_distance = float(d.camera.focus_distance);
    if (d.camera.keys.empty()) {
        rs.camera.keys = {base};
    } else {
        for (const auto& k : d.camera.keys) {
            CameraKey ck = base;
            ck.time = k.frame;
            ck.position = vec3(k.position);
            ck.look_at = vec3(k.look_at);
            ck.fov_deg = float(k.fov_deg);
            rs.camera.keys.push_back(ck);
        }
    }
    // The shutter is centred on the frame: [t - s/2, t + s/2].
    rs.camera.shutter_open = float(-0.5 * d.render.shutter);
    rs.camera.shutter_close = float(0.5 * d.render.shutter);

    // ---- sun and sky (or an environment map)
    rs.sun.enabled = d.render.sun.intensity > 0;
    rs.sun.direction = normalize(vec3(d.render.sun.direction));
    rs.sun.angular_diameter_deg = float(d.render.sun.angular_diameter_deg);
    // Exposure (EV stops) scales every light: the scene has no emitters but sun and sky.
    const float exposure = float(std::exp2(d.render.exposure));
    rs.sun.irradiance = Color{float(d.render.sun.intensity) * exposure};
    if (!d.render.environment.empty()) {
        rs.environment.kind = EnvironmentDesc::Kind::map;
        rs.environment.map_path = d.render.environment.string();
        rs.environment.map_scale = float(d.render.environment_intensity) * exposure;
    } else {
        rs.environment.kind = EnvironmentDesc::Kind::sky;
        rs.environment.sky_scale *= float(d.render.environment_intensity) * exposure;
    }
    rs.validate();
    return out;
}

}  // namespace render
