// Blender as the compositor and the DCC: frames loaded in its compositor
// (Vector Blur and Cryptomatte nodes on our passes), and `export-scene`
// re-imported from Alembic, USD and .blend, compared with `export`.
// Skips when `blender` is not on PATH (scripts/setup --tests installs it).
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

constexpr const char* BLENDER = "blender -b --factory-startup -noaudio --python-exit-code 1 --python ";

// Waving flags and a walking dove, numbered from 1001, sky transparent, the
// ground a shadow catcher.
constexpr const char* SCENE = R"(version = 1
[scene]
name = "comp"
frames = 12
start_frame = 1001
seed = 5
[[template]]
name = "flag"
source = "sample:flag"
[[template]]
name = "dove"
source = "sample:dove"
kind = "dynamic"
scale = [3, 3]
[[region]]
template = "flag"
polygon = [[-2, -2], [2, -2], [2, 2], [-2, 2]]
count = 2
[[force]]
position = [0, 0, 0]
arrow = [0.9, 0.0, 0.3]
[[path]]
template = "dove"
points = [[-3, -4], [3, -4]]
speed = 4
[camera]
position = [0, 1.5, -9]
look_at = [0, 0.6, -2]
[render]
width = 128
height = 72
spp = 4
max_depth = 2
background = "transparent"
ground = "shadow_catcher"
)";

// Loads one EXR in the compositor: Vector Blur on Combined/Depth/Vector, a
// Cryptomatte matte of one instance, and the plain image, each to a File Output;
// then prints what they hold.
constexpr const char* COMPOSITOR = R"PY(
import bpy, sys
exr, out, name = sys.argv[sys.argv.index("--") + 1:]
img = bpy.data.images.load(exr)
sc = bpy.context.scene
sc.render.engine = "CYCLES"
sc.cycles.samples = 1
sc.cycles.use_denoising = False
sc.render.resolution_x, sc.render.resolution_y = img.size[0], img.size[1]
sc.render.resolution_percentage = 100
sc.use_nodes = True
nt = sc.node_tree
for n in list(nt.nodes):
    nt.nodes.remove(n)
src = nt.nodes.new("CompositorNodeImage")
src.image = img
outs = {o.name: o for o in src.outputs}
print("SOCKETS", " ".join(sorted(outs)))
blur = nt.nodes.new("CompositorNodeVecBlur")
blur.samples = 16
blur.factor = 1.0
nt.links.new(outs["Combined"], blur.inputs["Image"])
nt.links.new(outs["Depth"], blur.inputs["Z"])
nt.links.new(outs["Vector"], blur.inputs["Speed"])
crypto = nt.nodes.new("CompositorNodeCryptomatteV2")
crypto.source = "IMAGE"
crypto.image = img
# The layer enum is filled from the image's cryptomatte metadata.
layers = []
try:
    crypto.layer_name = "?"
except TypeError as e:
    layers = [t.strip("'()") for t in str(e).split("(", 1)[-1].split(", ")]
print("CRYPTO_LAYERS", " ".join(layers))
crypto.layer_name = next(l for l in layers if "Instance" in l)
crypto.matte_id = name
nt.links.new(outs["Combined"], crypto.inputs["Image"])
fo = nt.nodes.new("CompositorNodeOutputFile")
fo.base_path = out
fo.format.file_format = "OPEN_EXR"
fo.format.color_depth = "32"
fo.file_slots.clear()
for slot, sock in (("orig", outs["Combined"]), ("blur", blur.outputs["Image"]), ("matte", crypto.outputs["Matte"])):
    fo.file_slots.new(slot)
    nt.links.new(sock, fo.inputs[slot])
comp = nt.nodes.new("CompositorNodeComposite")
nt.links.new(outs["Combined"], comp.inputs["Image"])
sc.frame_set(1)
bpy.ops.render.render(write_still=False)
import glob, os
def pixels(slot):
    f = sorted(glob.glob(os.path.join(out, slot + "*.exr")))[0]
    im = bpy.data.images.load(f)
    return list(im.pixels)
o, b, m = pixels("orig"), pixels("blur"), pixels("matte")
n = len(o) // 4
changed = sum(1 for i in range(n) if abs(o[i * 4 + 3] - b[i * 4 + 3]) > 0.02 or abs(o[i * 4] - b[i * 4]) > 0.02)
matte = sum(1 for i in range(n) if m[i * 4] > 0.5)
print("RESULT pixels %d blur_changed %d matte %d orig_alpha %d" % (n, changed, matte, sum(1 for i in range(n) if o[i * 4 + 3] > 0.5)))
)PY";

// Imports each exported file into an empty scene and prints, for a few frames,
// every mesh object's name and world-space vertices.
constexpr const char* REIMPORT = R"PY(
import bpy, sys
args = sys.argv[sys.argv.index("--") + 1:]
frames = [int(x) for x in args[0].split(",")]
for path in args[1:]:
    if path.endswith(".blend"):
        bpy.ops.wm.open_mainfile(filepath=path)
    else:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        if path.endswith(".abc"):
            bpy.ops.wm.alembic_import(filepath=path, as_background_job=False)
        else:
            bpy.ops.wm.usd_import(filepath=path)
    sc = bpy.context.scene
    meshes = [o for o in sc.objects if o.type == "MESH"]
    print("FILE %s %d" % (path.rsplit(".", 1)[1], len(meshes)))
    for f in frames:
        sc.frame_set(f)
        dg = bpy.context.evaluated_depsgraph_get()
        for o in meshes:
            ev = o.evaluated_get(dg)
            me = ev.to_mesh()
            mw = ev.matrix_world
            co = [mw @ v.co for v in me.vertices]
            print("MESH %s %s %d %d %s" % (path.rsplit(".", 1)[1], o.name, f, len(co),
                                            " ".join("%.7g %.7g %.7g" % (c.x, c.y, c.z) for c in co)))
            ev.to_mesh_clear()
)PY";

bool have_blender() { return run_command("command -v blender").exit_code == 0; }

}  // namespace

TEST(BlenderCompositor, VectorBlurAndCryptomatteWorkOnOurFrames) {
    if (!have_blender()) GTEST_SKIP() << "blender is not on PATH";
    const bltest::SceneDir comp("comp", SCENE);
    const fs::path compositor = comp.write("comp.py", COMPOSITOR);
    auto r = comp.render("out", "-q --frames 1006");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const fs::path exr = comp.frame("out", 1006);
    ASSERT_TRUE(fs::exists(exr));
    // The dove (instance 2, after the region's two flags) walks fast: Vector Blur smears it.
    auto b = run_command(BLENDER + compositor.string() + " -- " + exr.string() + " " +
                         (comp.dir / "comp_out").string() + " dove.0002");
    ASSERT_EQ(b.exit_code, 0) << b.out.substr(b.out.size() > 3000 ? b.out.size() - 3000 : 0) << b.err;
    EXPECT_NE(b.out.find("SOCKETS"), std::string::npos);
    for (const char* socket : {"Combined", "Depth", "Vector", "shadow"})
        EXPECT_NE(b.out.find(std::string(" ") + socket), std::string::npos) << socket << ": " << b.out;
    const size_t at = b.out.find("RESULT ");
    ASSERT_NE(at, std::string::npos) << b.out;
    std::istringstream in(b.out.substr(at + 7));
    std::string k1, k2, k3, k4;
    int pixels = 0, changed = 0, matte = 0, opaque = 0;
    in >> k1 >> pixels >> k2 >> changed >> k3 >> matte >> k4 >> opaque;
    ASSERT_EQ(pixels, 128 * 72);
    EXPECT_GT(changed, 20) << "Vector Blur moves pixels along our vectors";
    EXPECT_GT(matte, 10) << "Cryptomatte isolates the dove";
    EXPECT_LT(matte, opaque) << "and only the dove";
}

TEST(BlenderExport, ExportSceneReimportsInEveryFormatLikeExport) {
    if (!have_blender()) GTEST_SKIP() << "blender is not on PATH";
    const bltest::SceneDir comp("comp", SCENE);
    const fs::path reimport = comp.write("reimport.py", REIMPORT);
    std::string files;
    std::vector<std::string> formats;
    for (const char* fmt : {"abc", "usd", "blend"}) {
        const fs::path file = comp.dir / "exp" / (std::string("comp.") + fmt);
        auto r = comp.synth("-q export-scene", std::string("--format ") + fmt + " -o " + file.string());
        // Blender builds without Alembic / USD (Debian's) are refused up front, clearly.
        const bool has_module =
            std::string(fmt) == "blend" ||
            run_command(
                std::string("blender -b --factory-startup -noaudio --python-expr \"import bpy, sys; sys.exit(0 if "
                            "bpy.app.build_options.") +
                (std::string(fmt) == "abc" ? "alembic" : "usd") + " else 3)\"")
                    .exit_code == 0;
        if (std::string(fmt) != "blend" && !has_module) {
            EXPECT_EQ(r.exit_code, 66) << fmt << ": " << r.err;
            EXPECT_NE(r.err.find("was built without"), std::string::npos) << r.err;
            EXPECT_FALSE(fs::exists(file)) << fmt;
            std::printf("note: this Blender has no %s module; %s export checked only for its refusal\n", fmt, fmt);
            continue;
        }
        ASSERT_EQ(r.exit_code, 0) << fmt << ": " << r.err;
        ASSERT_TRUE(fs::exists(file)) << fmt;
        files += " " + file.string();
        formats.push_back(fmt);
    }
    // No work files or temp files left beside the outputs (the .blend keeps its caches).
    ASSERT_FALSE(formats.empty());
    for (auto& e : fs::directory_iterator(comp.dir / "exp")) {
        const std::string n = e.path().filename().string();
        EXPECT_TRUE(n == "comp.abc" || n == "comp.usd" || n == "comp.blend" || n == "comp_cache") << n;
    }
    // The reference: `export` of each instance (scene axes, y up, frames from 0).
    const std::vector<std::string> names = {"flag.0000", "flag.0001", "dove.0002"};
    std::vector<synth::MeshAnimation> ref;
    for (int i = 0; i < 3; ++i) {
        const std::string prefix = (comp.dir / ("i" + std::to_string(i))).string();
        auto r = comp.synth("-q export", "--instance " + std::to_string(i) + " -o " + prefix);
        ASSERT_EQ(r.exit_code, 0) << r.err;
        ref.push_back(synth::load_source(prefix + ".obj"));
    }
    const std::vector<int> frames = {1001, 1006, 1012};
    auto b = run_command(BLENDER + reimport.string() + " -- 1001,1006,1012" + files);
    ASSERT_EQ(b.exit_code, 0) << b.err.substr(0, 3000);
    std::map<std::string, int> counts;
    std::map<std::tuple<std::string, std::string, int>, std::vector<float>> seen;
    std::istringstream lines(b.out);
    for (std::string line; std::getline(lines, line);) {
        std::istringstream in(line);
        std::string tag, fmt, name;
        in >> tag;
        if (tag == "FILE") {
            int n = 0;
            in >> fmt >> n;
            counts[fmt] = n;
        } else if (tag == "MESH") {
            int f = 0, n = 0;
            in >> fmt >> name >> f >> n;
            std::vector<float> xyz(size_t(n) * 3);
            for (float& x : xyz) in >> x;
            ASSERT_FALSE(in.fail()) << line.substr(0, 200);
            seen[{fmt, name, f}] = std::move(xyz);
        }
    }
    for (const std::string& fmt : formats) {
        EXPECT_EQ(counts[fmt], 3) << fmt << " objects";
        for (size_t i = 0; i < names.size(); ++i) {
            // USD prim names cannot hold '.': Blender's exporter writes '_'.
            std::string name = names[i];
            if (fmt == "usd") name[name.find('.')] = '_';
            for (int f : frames) {
                auto it = seen.find({fmt, name, f});
                ASSERT_NE(it, seen.end()) << fmt << " " << name << " frame " << f << "\n" << b.out.substr(0, 400);
                const std::vector<float>& got = it->second;
                const synth::MeshAnimation& a = ref[i];
                ASSERT_EQ(got.size(), size_t(a.num_vertices) * 3) << fmt << " " << name;
                const float* p = a.frame(f - 1001);
                float worst = 0;
                // Scene axes (y up) are Blender's (x, -z, y).
                for (int v = 0; v < a.num_vertices; ++v) {
                    worst = std::max(worst, std::abs(got[size_t(v) * 3] - p[v * 3]));
                    worst = std::max(worst, std::abs(got[size_t(v) * 3 + 1] + p[v * 3 + 2]));
                    worst = std::max(worst, std::abs(got[size_t(v) * 3 + 2] - p[v * 3 + 1]));
                }
                EXPECT_LT(worst, 1e-4f) << fmt << " " << name << " frame " << f;
            }
        }
        // Animated: the dove is elsewhere at the last frame.
        const auto& a0 = seen[{fmt, fmt == "usd" ? "dove_0002" : "dove.0002", 1001}];
        const auto& a1 = seen[{fmt, fmt == "usd" ? "dove_0002" : "dove.0002", 1012}];
        ASSERT_EQ(a0.size(), a1.size());
        float moved = 0;
        for (size_t k = 0; k < a0.size(); ++k) moved = std::max(moved, std::abs(a0[k] - a1[k]));
        // Stride-matched walks may start slow (spacing, braking): well above rounding.
        EXPECT_GT(moved, 0.2f) << fmt << ": the dove walks";
    }
}
