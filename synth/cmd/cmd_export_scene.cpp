// backlot-synth export-scene SCENE.toml --format abc|usd|blend -o FILE
// Every instance of the scene, animated, for a DCC. There is no Alembic or USD
// library in Debian 12, so headless Blender writes the file with its own
// exporters: we bake each instance to OBJ + PC2 (Blender's axes, z up), Blender
// builds one mesh per instance with a Mesh Cache modifier and exports.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "base/error.h"
#include "base/file_util.h"
#include "base/log.h"
#include "cmd/command.h"
#include "io/mesh_anim.h"
#include "pipeline/pipeline.h"

extern char** environ;

namespace synth::cmd {
namespace {
namespace fs = std::filesystem;

// Runs inside Blender: argv after "--" is the job file written below.
constexpr const char* EXPORT_SCRIPT = R"PY(
import bpy, json, os, sys
job = json.load(open(sys.argv[sys.argv.index("--") + 1:][0]))
bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene
sc.frame_start, sc.frame_end = job["frame_start"], job["frame_end"]
fps = job["fps"]
sc.render.fps = max(1, round(fps))
sc.render.fps_base = sc.render.fps / fps
for o in job["objects"]:
    verts, faces, uvs, face_uvs = [], [], [], []
    with open(o["obj"]) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                verts.append((float(t[1]), float(t[2]), float(t[3])))
            elif t[0] == "vt":
                uvs.append((float(t[1]), float(t[2])))
            elif t[0] == "f":
                corners = [s.split("/") for s in t[1:]]
                faces.append([int(c[0]) - 1 for c in corners])
                if len(corners[0]) > 1 and corners[0][1]:
                    face_uvs.append([int(c[1]) - 1 for c in corners])
    me = bpy.data.meshes.new(o["name"])
    me.from_pydata(verts, [], faces)
    if uvs and len(face_uvs) == len(faces):
        layer = me.uv_layers.new(name="UVMap")
        for poly, fu in zip(me.polygons, face_uvs):
            for li, ui in zip(poly.loop_indices, fu):
                layer.data[li].uv = uvs[ui]
    ob = bpy.data.objects.new(o["name"], me)
    if ob.name != o["name"]:
        raise RuntimeError("Blender renamed object %r to %r" % (o["name"], ob.name))
    sc.collection.objects.link(ob)
    mod = ob.modifiers.new("BacklotCache", "MESH_CACHE")
    mod.cache_format = "PC2"
    mod.filepath = o["pc2"]
    mod.forward_axis, mod.up_axis = "POS_Y", "POS_Z"  # the cache is in Blender's axes already
    mod.time_mode, mod.play_mode = "FRAME", "SCENE"
    mod.frame_start, mod.frame_scale = job["frame_start"], 1.0
    mod.interpolation, mod.deform_mode = "LINEAR", "OVERWRITE"
out = job["output"]
if job["format"] == "abc":
    bpy.ops.wm.alembic_export(filepath=out, start=sc.frame_start, end=sc.frame_end, selected=False,
                              visible_objects_only=False, flatten=False, uvs=True, normals=True,
                              export_hair=False, export_particles=False, evaluation_mode="RENDER")
elif job["format"] == "usd":
    bpy.ops.wm.usd_export(filepath=out, selected_objects_only=False, visible_objects_only=False,
                          export_animation=True, export_uvmaps=True, export_normals=True,
                          export_materials=False, evaluation_mode="RENDER")
else:
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 backup beside it
    # Saved once to have a folder, then the caches are referenced relative to it.
    bpy.ops.wm.save_as_mainfile(filepath=out, compress=True)
    bpy.ops.file.make_paths_relative()
    bpy.ops.wm.save_mainfile(filepath=out, compress=True)
if not os.path.isfile(out) or os.path.getsize(out) == 0:
    raise RuntimeError("Blender wrote no " + out)
print("BACKLOT_EXPORTED %d" % len(job["objects"]))
)PY";

struct ExportSceneArgs {
    std::string scene, format, output, method, out, blender;
};

fs::path find_on_path(const std::string& name) {
    if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0 ? fs::path(name) : fs::path();
    const char* path = std::getenv("PATH");
    std::stringstream dirs(path ? path : "/usr/bin:/bin");
    for (std::string dir; std::getline(dirs, dir, ':');) {
        fs::path p = fs::path(dir.empty() ? "." : dir) / name;
        if (access(p.c_str(), X_OK) == 0) return p;
    }
    return {};
}

// Blender with stdout and stderr into `log`; its exit status (-1: could not start).
int run_blender(const fs::path& blender, const std::vector<std::string>& args, const fs::path& log) {
    std::vector<std::string> all = {blender.string()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) return -1;
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

// The last lines of Blender's log that say what went wrong.
std::string log_tail(const fs::path& log) {
    std::ifstream in(log);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);)
        if (!l.empty()) lines.push_back(l);
    std::string out;
    for (size_t i = lines.size() > 4 ? lines.size() - 4 : 0; i < lines.size(); ++i)
        out += (out.empty() ? "" : " | ") + lines[i];
    return out;
}

// Blender is built with or without its Alembic and USD modules (Debian's 3.4.1
// has neither): ask it before any synthesis.
void check_blender_module(const fs::path& blender, const std::string& fmt) {
    const std::string module = fmt == "abc" ? "alembic" : "usd";
    const fs::path probe_log = fs::temp_directory_path() / ("backlot-blender-probe-" + std::to_string(::getpid()));
    const int rc =
        run_blender(blender,
                    {"-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "--python-expr",
                     "import bpy, sys; sys.exit(0 if getattr(bpy.app.build_options, '" + module + "', False) else 3)"},
                    probe_log);
    const std::string tail = log_tail(probe_log);
    std::error_code rm;
    fs::remove(probe_log, rm);
    if (rc == 3)
        fail(Exit::no_input, {}, "this Blender (", blender.string(), ") was built without ",
             fmt == "abc" ? "Alembic" : "USD", " support, so it cannot write ", fmt,
             "; give a Blender that has it with --blender PATH (blender.org builds do), or use --format blend");
    if (rc != 0) fail(Exit::internal, {}, "Blender (", blender.string(), ") did not start (status ", rc, "): ", tail);
}

// One instance baked to world space over F frames: OBJ (topology) in `work`,
// PC2 (the frames) in `cache_dir`; its entry of the job's "objects".
nlohmann::ordered_json bake_instance(const PreparedScene& scene, const PlanEvaluator& eval, int i, int F,
                                     const fs::path& work, const fs::path& cache_dir) {
    const int ti = scene.instances[size_t(i)].template_index;
    const MeshAnimation& src = scene.templates[size_t(ti)].anim;
    MeshAnimation m;
    m.num_vertices = src.num_vertices;
    m.num_frames = F;
    m.fps = float(scene.desc.fps);
    m.triangles = src.triangles;
    m.corner_uvs = src.corner_uvs;
    m.positions.resize(size_t(F) * m.num_vertices * 3);
    std::vector<float> world(size_t(m.num_vertices) * 3);
    for (int f = 0; f < F; ++f) {
        instance_world_positions(scene, eval, i, float(f), world.data());
        // Scene axes (y up) to Blender's (z up): (x, y, z) -> (x, -z, y).
        float* o = m.frame(f);
        for (int v = 0; v < m.num_vertices; ++v) {
            o[v * 3] = world[size_t(v) * 3];
            o[v * 3 + 1] = -world[size_t(v) * 3 + 2] + 0.0f;
            o[v * 3 + 2] = world[size_t(v) * 3 + 1];
        }
    }
    const std::string name = instance_name(scene, i);
    const std::string file = "i" + std::to_string(i);
    write_obj(work / (file + ".obj"), m, 0);
    write_pc2(cache_dir / (file + ".pc2"), m);
    return {{"name", name},
            {"obj", fs::absolute(work / (file + ".obj")).string()},
            {"pc2", fs::absolute(cache_dir / (file + ".pc2")).string()}};
}

int run_export_scene(const ExportSceneArgs& a) {
    const fs::path output(a.output);
    std::string fmt = a.format;
    if (fmt.empty()) {
        fmt = output.extension().string();
        if (!fmt.empty()) fmt = fmt.substr(1);
    }
    if (fmt == "usda" || fmt == "usdc") fmt = "usd";
    if (fmt != "abc" && fmt != "usd" && fmt != "blend")
        fail(Exit::usage, {}, "--format must be abc, usd or blend, got \"", fmt, "\"");
    // Before any synthesis: without Blender nothing can be written.
    const fs::path blender = find_on_path(a.blender.empty() ? "blender" : a.blender);
    if (blender.empty())
        fail(Exit::no_input, {}, "export-scene needs Blender (", a.blender.empty() ? "blender" : a.blender,
             " not found on PATH): it writes ", fmt,
             " through Blender's own exporter; scripts/setup --tests installs it");

    if (fmt != "blend") check_blender_module(blender, fmt);

    PipelineOptions po;
    po.method = method_option(a.method);
    po.out_dir = a.out;
    auto scene = prepare_scene(a.scene, po);
    if (scene->instances.empty()) fail(Exit::data, FileLoc{a.scene}, "the scene has no instances to export");
    SynthesisRun run = synthesize_scene(*scene, true);
    PlanEvaluator eval(scene->motions, run.plan);

    std::error_code ec;
    const fs::path out_dir = output.has_parent_path() ? output.parent_path() : fs::path(".");
    fs::create_directories(out_dir, ec);
    if (!fs::is_directory(out_dir, ec)) fail(Exit::cant_create, FileLoc{output.string()}, "cannot create its folder");
    // Work files: a fresh folder beside the output. A .blend keeps its caches
    // (it references them) in <stem>_cache/ next to it.
    const fs::path work = out_dir / (".backlot-export-" + std::to_string(::getpid()));
    fs::remove_all(work, ec);
    if (!fs::create_directories(work, ec))
        fail(Exit::cant_create, FileLoc{work.string()}, "cannot create a work folder");
    struct Cleanup {
        fs::path p;
        ~Cleanup() {
            std::error_code e;
            fs::remove_all(p, e);
        }
    } cleanup{work};
    const fs::path cache_dir = fmt == "blend" ? out_dir / (output.stem().string() + "_cache") : work;
    if (fmt == "blend") {
        fs::create_directories(cache_dir, ec);
        if (!fs::is_directory(cache_dir, ec))
            fail(Exit::cant_create, FileLoc{cache_dir.string()}, "cannot create the cache folder");
    }

    const int F = run.plan.frames();
    nlohmann::ordered_json job;
    job["format"] = fmt;
    job["frame_start"] = scene->desc.start_frame;
    job["frame_end"] = scene->desc.start_frame + F - 1;
    job["fps"] = scene->desc.fps;
    job["objects"] = nlohmann::json::array();
    for (int i = 0; i < int(scene->instances.size()); ++i)
        job["objects"].push_back(bake_instance(*scene, eval, i, F, work, cache_dir));
    // Blender writes a temp name in the output's folder; the rename publishes it whole.
    const fs::path temp = out_dir / (".tmp-" + std::to_string(::getpid()) + "-" + output.filename().string());
    job["output"] = fs::absolute(temp).string();
    write_file_atomic(work / "job.json", job.dump(1));
    write_file_atomic(work / "export.py", EXPORT_SCRIPT);
    const fs::path log = work / "blender.log";
    info("export-scene: ", scene->instances.size(), " instances x ", F, " frames through ", blender.string());
    const int rc = run_blender(blender,
                               {"-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "--python",
                                (work / "export.py").string(), "--", (work / "job.json").string()},
                               log);
    if (rc != 0) {
        fs::remove(temp, ec);
        fail(Exit::internal, FileLoc{output.string()}, "Blender (", blender.string(), ") failed with status ", rc,
             " writing ", fmt, ": ", log_tail(log));
    }
    fs::rename(temp, output, ec);
    if (ec) {
        fs::remove(temp, ec);
        fail(Exit::cant_create, FileLoc{output.string()}, "cannot write the output");
    }
    std::printf("exported %zu instances x %d frames (%d..%d) -> %s\n", scene->instances.size(), F,
                scene->desc.start_frame, scene->desc.start_frame + F - 1, output.string().c_str());
    return 0;
}

void add_export_scene_options(CLI::App& sub, ExportSceneArgs& a) {
    sub.add_option("SCENE", a.scene, "scene file (TOML)")->required();
    sub.add_option("--format", a.format, "abc, usd or blend (default: from the output's extension)");
    sub.add_option("-o,--output", a.output, "output file (.abc, .usd/.usda/.usdc, .blend)")->required();
    sub.add_option("--method", a.method, "layered, traditional or naive");
    sub.add_option("--out", a.out, "scene output folder (default out/<scene name>)");
    sub.add_option("--blender", a.blender, "Blender executable (default: blender on PATH)");
}

RegisterCommand reg_export_scene{
    command("export-scene", "bake every instance, animated, to Alembic, USD or .blend (through headless Blender)", 41,
            add_export_scene_options, run_export_scene)};

}  // namespace
}  // namespace synth::cmd
