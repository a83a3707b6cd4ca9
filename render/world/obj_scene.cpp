#include "world/obj_scene.h"

#include <algorithm>

#include "base/error.h"
#include "io/mesh_anim.h"

namespace render {

RenderScene scene_from_obj(const std::filesystem::path& path, const ObjSceneOptions& options) {
    synth::ObjMesh obj = synth::read_obj(path);
    RenderScene scene;
    scene.name = path.stem().string();
    scene.materials = {options.material};
    const int n = static_cast<int>(obj.positions.size() / 3);
    if (n == 0 || obj.triangles.empty())
        synth::fail(synth::Exit::data, synth::FileLoc{path.string()}, "OBJ has no triangles");

    // Part of each vertex (-1 = none); a triangle spanning parts disables splitting.
    std::vector<int> part_of(size_t(n), -1);
    bool split = options.split_parts && !obj.parts.empty();
    for (size_t p = 0; p < obj.parts.size() && split; ++p)
        for (int v = obj.parts[p].vertex_begin; v < obj.parts[p].vertex_end; ++v)
            if (v >= 0 && v < n) part_of[size_t(v)] = static_cast<int>(p);
    if (split)
        for (const auto& t : obj.triangles)
            if (part_of[size_t(t[0])] < 0 || part_of[size_t(t[0])] != part_of[size_t(t[1])] ||
                part_of[size_t(t[0])] != part_of[size_t(t[2])]) {
                split = false;
                break;
            }

    auto make_mesh = [&](const std::string& name, int vb, int ve) {
        Mesh m;
        m.name = name;
        m.num_vertices = ve - vb;
        m.positions.assign(obj.positions.begin() + size_t(vb) * 3, obj.positions.begin() + size_t(ve) * 3);
        m.instance = static_cast<int>(scene.instance_names.size());
        scene.instance_names.push_back(name);
        return m;
    };
    if (!split) {
        Mesh m = make_mesh(scene.name, 0, n);
        m.triangles = obj.triangles;
        scene.meshes.push_back(std::move(m));
    } else {
        for (const auto& part : obj.parts)
            scene.meshes.push_back(make_mesh(part.name, part.vertex_begin, part.vertex_end));
        for (const auto& t : obj.triangles) {
            int p = part_of[size_t(t[0])];
            int vb = obj.parts[size_t(p)].vertex_begin;
            scene.meshes[size_t(p)].triangles.push_back({t[0] - vb, t[1] - vb, t[2] - vb});
        }
        scene.meshes.erase(
            std::remove_if(scene.meshes.begin(), scene.meshes.end(), [](const Mesh& m) { return m.triangles.empty(); }),
            scene.meshes.end());
    }
    return scene;
}

Mesh mesh_from_animation(const synth::MeshAnimation& anim, const std::string& name, double start_frame) {
    anim.validate();
    Mesh m;
    m.name = name;
    m.num_vertices = anim.num_vertices;
    m.triangles = anim.triangles;
    // MeshAnimation is frame-major F by N by 3, the layout of Mesh keys.
    m.positions = anim.positions;
    m.key_start = start_frame;
    m.key_step = 1;
    return m;
}

}  // namespace render
