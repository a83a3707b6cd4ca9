// `backlot-synth export` read back by Blender's Mesh Cache modifier: the OBJ
// rebuilt vertex for vertex in Blender, a MESH_CACHE modifier on our PC2,
// positions evaluated by Blender's depsgraph compared with what the PC2 holds.
// Skips when `blender` is not on PATH (scripts/setup --peers installs it).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "io/mesh_anim.h"
#include "test_util.h"

using bltest::run_command;
using bltest::run_synth;
namespace fs = std::filesystem;

namespace {

// Builds the mesh from the OBJ's own v/f lines (so Blender keeps our vertex
// order; every `o` part goes into one mesh, OBJ indices being global), adds a
// Mesh Cache modifier with Blender's own axes (forward +Y, up +Z: no
// conversion), and prints the evaluated positions at each requested frame.
// argv after "--": frames (comma list, fractional allowed), then OBJ PC2 pairs.
constexpr const char* BLENDER_SCRIPT = R"PY(
import bpy, sys
argv = sys.argv[sys.argv.index("--") + 1:]
frames = [float(x) for x in argv[0].split(",")]
sc = bpy.context.scene
objects = []
for k in range(1, len(argv), 2):
    verts, faces = [], []
    for line in open(argv[k]):
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            verts.append((float(t[1]), float(t[2]), float(t[3])))
        elif t[0] == "f":
            faces.append([int(s.split("/")[0]) - 1 for s in t[1:]])
    me = bpy.data.meshes.new("m%d" % k)
    me.from_pydata(verts, [], faces)
    ob = bpy.data.objects.new("o%d" % k, me)
    sc.collection.objects.link(ob)
    mod = ob.modifiers.new("cache", "MESH_CACHE")
    mod.cache_format = "PC2"
    mod.filepath = argv[k + 1]
    mod.forward_axis = "POS_Y"
    mod.up_axis = "POS_Z"
    mod.time_mode = "FRAME"
    mod.play_mode = "SCENE"
    mod.frame_start = 0
    mod.frame_scale = 1
    mod.interpolation = "LINEAR"
    mod.deform_mode = "OVERWRITE"
    objects.append(ob)
for f in frames:
    whole = int(f // 1)
    sc.frame_set(whole, subframe=f - whole)
    dg = bpy.context.evaluated_depsgraph_get()
    for i, ob in enumerate(objects):
        ev = ob.evaluated_get(dg)
        m = ev.to_mesh()
        print("BLFRAME %d %r %d %s" % (i, f, len(m.vertices), " ".join("%.9g %.9g %.9g" % tuple(v.co) for v in m.vertices)))
        ev.to_mesh_clear()
)PY";

// A flag in the wind and a dove walking a bent path.
constexpr const char* SCENE = R"(version = 1
[scene]
name = "blender_export"
frames = 48
seed = 3
[[template]]
name = "flag"
source = "sample:flag"
[[template]]
name = "dove"
source = "sample:dove"
kind = "dynamic"
[[region]]
template = "flag"
polygon = [[-4, -4], [4, -4], [4, 4], [-4, 4]]
count = 3
[[force]]
position = [0, 0, 0]
arrow = [0.8, 0.0, 0.2]
[[path]]
template = "dove"
points = [[-2, -6], [2, -6], [3, -3]]
speed = 0.15
)";

struct BlenderFrame {
    int vertices = 0;
    std::vector<float> xyz;
};

}  // namespace

TEST(ExportBlender, MeshCacheModifierReadsTheExportedPc2) {
    if (run_command("command -v blender").exit_code != 0) GTEST_SKIP() << "blender is not on PATH";
    const bltest::SceneDir scene("blender_export", SCENE);
    const fs::path check = scene.write("check.py", BLENDER_SCRIPT);
    // Instance 3 is the dove (regions are placed before paths).
    const std::vector<int> instances = {1, 3};
    std::vector<synth::MeshAnimation> ours;
    std::string pairs;
    for (int i : instances) {
        std::string prefix = (scene.dir / ("inst" + std::to_string(i))).string();
        auto r = scene.synth("export", "--instance " + std::to_string(i) + " -o " + prefix);
        ASSERT_EQ(r.exit_code, 0) << r.err;
        ours.push_back(synth::load_source(prefix + ".obj"));
        pairs += " " + prefix + ".obj " + prefix + ".pc2";
    }
    ASSERT_EQ(ours[0].num_frames, 48);
    ASSERT_EQ(ours[1].num_vertices, 215) << "the sample dove";

    // Integer frames, one fractional (Blender interpolates linearly), the last,
    // and one past the end (held at the last frame: Blender saw exactly 48 samples).
    const std::vector<double> frames = {0, 1, 10.5, 29, 47, 48};
    std::string list;
    for (double f : frames) {
        if (!list.empty()) list += ',';
        list += std::to_string(f);
    }
    auto b = run_command("blender -b --factory-startup --python " + check.string() + " -- " + list + pairs);
    ASSERT_EQ(b.exit_code, 0) << b.out << b.err;

    std::map<std::pair<int, int>, BlenderFrame> seen;  // (object, index into frames)
    std::istringstream lines(b.out);
    for (std::string line; std::getline(lines, line);) {
        if (line.rfind("BLFRAME ", 0) != 0) continue;
        std::istringstream in(line.substr(8));
        int obj;
        double f;
        BlenderFrame bf;
        in >> obj >> f >> bf.vertices;
        bf.xyz.resize(size_t(bf.vertices) * 3);
        for (float& x : bf.xyz) in >> x;
        ASSERT_FALSE(in.fail()) << line.substr(0, 200);
        auto k = std::find(frames.begin(), frames.end(), f) - frames.begin();
        ASSERT_LT(size_t(k), frames.size()) << "unexpected frame " << f;
        seen[{obj, int(k)}] = std::move(bf);
    }
    ASSERT_EQ(seen.size(), instances.size() * frames.size()) << b.out.substr(0, 2000) << b.err;

    for (size_t o = 0; o < instances.size(); ++o) {
        const synth::MeshAnimation& a = ours[o];
        for (size_t k = 0; k < frames.size(); ++k) {
            const BlenderFrame& bf = seen[{int(o), int(k)}];
            ASSERT_EQ(bf.vertices, a.num_vertices);
            double f = std::min(frames[k], double(a.num_frames - 1));
            int f0 = int(std::floor(f)), f1 = std::min(f0 + 1, a.num_frames - 1);
            float s = float(f - f0);
            float worst = 0;
            int worst_v = 0;
            for (int v = 0; v < a.num_vertices; ++v)
                for (int c = 0; c < 3; ++c) {
                    float expect = (1 - s) * a.frame(f0)[v * 3 + c] + s * a.frame(f1)[v * 3 + c];
                    float d = std::abs(bf.xyz[size_t(v) * 3 + c] - expect);
                    if (d > worst) worst = d, worst_v = v;
                }
            EXPECT_LT(worst, 1e-4f) << "instance " << instances[o] << " frame " << frames[k] << " vertex " << worst_v;
        }
    }
    // The export really moves: frames differ, so the comparison above is not trivially true.
    const BlenderFrame& first = seen[{1, 0}];
    const BlenderFrame& last = seen[{1, 4}];
    float moved = 0;
    for (size_t i = 0; i < first.xyz.size(); ++i) moved = std::max(moved, std::abs(first.xyz[i] - last.xyz[i]));
    EXPECT_GT(moved, 0.05f) << "the dove walks";
}
