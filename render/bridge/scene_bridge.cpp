#include "bridge/scene_bridge.h"

#include <cmath>
#include <iterator>

#include "base/log.h"
#include "pipeline/instance_xform.h"
#include "scene/constraints.h"

namespace render {
namespace {

Vec3 vec3(const synth::Vec3d& v) { return {float(v[0]), float(v[1]), float(v[2])}; }

Material material_for(const synth::TemplateLook& t) {
    Material m;
    m.name = t.name;
    // Two-sided thin sheets (flags, leaves) scatter light through as well.
    m.type = t.material.two_sided ? MaterialType::thin
                                  : (t.material.roughness < 0.35 ? MaterialType::glossy : MaterialType::diffuse);
    m.base = Color{float(t.material.color[0]), float(t.material.color[1]), float(t.material.color[2])};
    m.transmission = float(t.material.two_sided && t.material.transmission == 0 ? 0.25 : t.material.transmission);
    m.roughness = float(t.material.roughness);
    return m;
}

using TemplateUvs = std::vector<std::shared_ptr<const std::vector<float>>>;

// ---- materials: one per template, plus the ground; per template, the UVs its
// texture needs (null: no texture)
TemplateUvs add_materials(const std::shared_ptr<const synth::RenderFiles>& files, RenderScene& rs) {
    const synth::RenderSceneFile& d = files->scene;
    const synth::TemplateBank& bank = files->bank;
    // A texture (the scene's material.texture, else the image a glTF source
    // embeds) needs UVs from the source; its instances share one UV array.
    rs.materials.clear();
    std::vector<std::shared_ptr<const std::vector<float>>> template_uvs(d.looks.size());
    for (size_t ti = 0; ti < d.looks.size(); ++ti) {
        const synth::TemplateLook& t = d.looks[ti];
        Material m = material_for(t);
        const synth::BankTemplate& src = bank.templates[ti];
        const bool wants = !t.texture_bytes.empty();
        if (wants && src.corner_uvs.empty()) {
            synth::warn(t.where, ": template \"", t.name, "\": its source has no UVs, so its texture ",
                        "cannot be mapped; using its colour");
        } else if (wants) {
            rs.textures.push_back(decode_texture(t.texture_bytes.data(), t.texture_bytes.size(), t.texture_name));
            m.texture = int(rs.textures.size()) - 1;
            template_uvs[ti] = std::shared_ptr<const std::vector<float>>(files, &src.corner_uvs);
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
    return template_uvs;
}

// ---- per template, its local animation as the plan's mixes index it, so
// the accel can share geometry between instances showing the same frames
std::vector<std::shared_ptr<const AnimatedTemplate>> animated_templates(
    const std::shared_ptr<const synth::RenderFiles>& files) {
    const synth::TemplateBank& bank = files->bank;
    std::vector<std::shared_ptr<const AnimatedTemplate>> animated(bank.templates.size());
    for (size_t ti = 0; ti < bank.templates.size(); ++ti) {
        const synth::BankTemplate& src = bank.templates[ti];
        auto at = std::make_shared<AnimatedTemplate>();
        at->name = src.name;
        at->num_vertices = src.num_vertices;
        at->num_frames = src.num_frames;
        at->num_groups = src.num_groups;
        at->frames = src.frames.data();
        at->frames_owner = files;
        at->triangles = src.triangles;
        at->seam_offsets = src.seam_offsets;
        at->seam_groups = src.seam_groups;
        at->seam_weights = src.seam_weights;
        for (const synth::BankLod& l : src.lods) {
            TemplateLevel level;
            level.triangles = l.triangles;
            level.error = l.error;
            if (!l.corner_uvs.empty())
                level.corner_uvs = std::shared_ptr<const std::vector<float>>(files, &l.corner_uvs);
            at->levels.push_back(std::move(level));
        }
        animated[ti] = std::move(at);
    }
    return animated;
}

// ---- one mesh per instance, evaluated from the plan
void add_instance_meshes(SceneForRender& out, const std::shared_ptr<const synth::RenderFiles>& files,
                         const std::vector<std::shared_ptr<const AnimatedTemplate>>& animated,
                         const TemplateUvs& template_uvs) {
    const synth::RenderSceneFile& d = files->scene;
    const synth::TemplateBank& bank = files->bank;
    RenderScene& rs = out.scene;
    for (size_t i = 0; i < d.instances.size(); ++i) {
        const int ti = d.instances[i].template_index;
        Mesh m;
        m.name = d.instance_names[i];
        m.material = ti;
        m.instance = int(rs.instance_names.size());
        rs.instance_names.push_back(m.name);
        m.template_id = ti;
        m.num_vertices = bank.templates[size_t(ti)].num_vertices;
        m.animated = animated[size_t(ti)];  // its triangles too (Mesh::tris)
        m.corner_uvs = template_uvs[size_t(ti)];
        const synth::Instance* placement = &d.instances[i];
        std::shared_ptr<const synth::RenderFiles> keep = files;
        std::shared_ptr<const synth::PlanEvaluator> e = out.evaluator;
        const int instance = int(i);
        m.evaluate = [placement, keep, e, instance](double time, float* xyz) {
            synth::instance_world_positions(*placement, *e, instance, float(time), xyz);
        };
        const int groups = animated[size_t(ti)]->num_groups;
        // A walker bent along its path has no rigid pose: it stays its own mesh.
        if (!out.evaluator->bends(instance))
            m.state = [placement, keep, e, instance, groups](double time, GroupMix* mixes, float xform[12]) {
                synth::PlanEvaluator::Mix local[16];
                std::vector<synth::PlanEvaluator::Mix> heap;
                synth::PlanEvaluator::Mix* mx = local;
                if (groups > 16) {
                    heap.resize(size_t(groups));
                    mx = heap.data();
                }
                static_assert(std::size(synth::PlanEvaluator::Mix{}.frame) <= size_t(GroupMix::CAPACITY),
                              "a group's mix must fit the render side's");
                e->group_mixes(instance, float(time), mx);
                for (int g = 0; g < groups; ++g) {
                    mixes[g].n = mx[g].n;
                    for (int k = 0; k < mx[g].n; ++k)
                        mixes[g].frame[k] = mx[g].frame[k], mixes[g].weight[k] = mx[g].weight[k];
                }
                synth::instance_transform(*placement, *e, instance, float(time), xform);
            };
        rs.meshes.push_back(std::move(m));
    }
}

// ---- camera keys from [camera]: the scene side's keys, evaluated by the same camera_pose_at
CameraDesc camera_keys(const synth::RenderSceneFile& d) {
    CameraDesc camera;
    camera.keys = synth::camera_pose_keys(d.camera);
    // The shutter is centred on the frame: [t - s/2, t + s/2].
    camera.shutter_open = float(-0.5 * d.render.shutter);
    camera.shutter_close = float(0.5 * d.render.shutter);
    return camera;
}

// ---- sun and sky (or an environment map)
void add_lights(const synth::RenderSceneFile& d, const std::filesystem::path& environment, RenderScene& rs) {
    rs.sun.enabled = d.render.sun.intensity > 0;
    rs.sun.direction = normalize(vec3(d.render.sun.direction));
    rs.sun.angular_diameter_deg = float(d.render.sun.angular_diameter_deg);
    // Exposure (EV stops) scales every light: the scene has no emitters but sun and sky.
    const float exposure = float(std::exp2(d.render.exposure));
    rs.sun.irradiance = Color{float(d.render.sun.intensity) * exposure};
    if (!environment.empty()) {
        rs.environment.kind = EnvironmentDesc::Kind::map;
        rs.environment.map_path = environment.string();
        rs.environment.map_scale = float(d.render.environment_intensity) * exposure;
    } else {
        rs.environment.kind = EnvironmentDesc::Kind::sky;
        rs.environment.sky_scale *= float(d.render.environment_intensity) * exposure;
    }
}

// The one builder both entry points share, so a render from OUT alone is the
// render of the prepared scene.
SceneForRender build(std::shared_ptr<const synth::RenderFiles> files, const std::filesystem::path& environment) {
    SceneForRender out;
    out.files = files;
    out.plan = std::shared_ptr<const synth::Plan>(files, &files->plan);
    out.templates =
        std::make_shared<const std::vector<synth::EvaluatorTemplate>>(synth::evaluator_templates(files->bank));
    out.evaluator = std::make_shared<const synth::PlanEvaluator>(*out.templates, *out.plan);
    const synth::RenderSceneFile& d = files->scene;
    RenderScene& rs = out.scene;
    rs.name = d.name;
    rs.seed = d.seed;
    const TemplateUvs template_uvs = add_materials(files, rs);
    add_instance_meshes(out, files, animated_templates(files), template_uvs);
    rs.camera = camera_keys(d);
    add_lights(d, environment, rs);
    rs.validate();
    return out;
}

}  // namespace

SceneForRender build_render_scene(const synth::PreparedScene& ps, synth::Plan plan) {
    auto files = std::make_shared<synth::RenderFiles>();
    {
        synth::PlanEvaluator eval(ps.motions, plan);
        files->bank = synth::make_template_bank(ps, eval);
    }
    files->scene = synth::make_render_scene_file(ps, plan, files->bank);
    files->plan = std::move(plan);
    return build(std::move(files), ps.desc.render.environment);
}

SceneForRender build_render_scene(synth::RenderFiles files, const std::filesystem::path& out_dir) {
    const std::filesystem::path env =
        files.scene.render.environment.empty() ? std::filesystem::path() : out_dir / files.scene.render.environment;
    return build(std::make_shared<const synth::RenderFiles>(std::move(files)), env);
}

}  // namespace render
