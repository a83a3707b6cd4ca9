// Pipeline role: the front door of rendering: backlot-render reads a scene (or its
// render bank) and runs the render stages on its frames.
// backlot-render: thin driver.
//   backlot-render SCENE.toml [--frames RANGE] [--chunk K/N] [--spp N] [--width W --height H]
//                  [--threads N] [--skip-existing] [--out DIR] [--preview] [--method M]
//                  [--vp x y z --vi x y z [--vu x y z] [--fov F]] [--no-instancing] [--lod|--no-lod] [-v]
// renders the scene's frames from OUT's render files alone (render_scene.bin,
// template_bank.bin, plan.bin; backlot-synth run writes them), preparing the
// scene (and synthesizing) first only when they are missing or stale. A
// benchmark/debug mode mirrors Embree's pathtracer options, so
// scripts can render one OBJ with both:
//   backlot-render --obj scene.obj --size W H --spp N --max-path-length L
//                  --vp x y z --vi x y z [--vu x y z] --fov F
//                  [--sun dx dy dz | --directionallight dx dy dz r g b] [--ambientlight r g b]
//                  -o out.exr|out.png [--threads N] [--repeat K] [--json]
// Directions given with --sun/--directionallight are the direction the light travels.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <new>

#include "bank/render_bank.h"
#include "base/error.h"
#include "base/file_util.h"
#include "base/hash.h"
#include "base/log.h"
#include "base/parallel.h"
#include "base/version.h"
#include "batch/batch.h"
#include "bridge/scene_bridge.h"
#include "film/exr_output.h"
#include "integrator/path_tracer.h"
#include "pipeline/pipeline.h"
#include "scene/scene_parser.h"
#include "world/obj_scene.h"

using namespace render;
using synth::Exit;

namespace {

double cpu_seconds() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

Vec3 vec_of(const std::vector<float>& v, size_t at = 0) { return {v[at], v[at + 1], v[at + 2]}; }

int run_obj(const std::string& obj_path, RenderSettings settings, const std::vector<float>& vp,
            const std::vector<float>& vi, const std::vector<float>& vu, float fov, const std::vector<float>& sun,
            const std::vector<float>& dirlight, const std::vector<float>& ambient, const std::string& out,
            const std::string& compression, int repeat, bool json) {
    using Clock = std::chrono::steady_clock;
    const std::filesystem::path out_path(out);
    std::string ext = out_path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext != ".exr" && ext != ".png")
        synth::fail(Exit::usage, synth::FileLoc{out}, "output must end in .exr or .png");
    const auto t0 = Clock::now();
    RenderScene scene = scene_from_obj(obj_path);
    CameraKey key;
    if (!vp.empty()) key.position = key_point(vec_of(vp));
    if (!vi.empty()) key.look_at = key_point(vec_of(vi));
    if (!vu.empty()) key.up = key_point(vec_of(vu));
    key.fov_deg = fov;
    scene.camera.keys = {key};
    scene.environment.kind = EnvironmentDesc::Kind::constant;
    scene.environment.constant = ambient.empty() ? Color{0.3f} : vec_of(ambient);
    if (!dirlight.empty()) {
        scene.sun.enabled = true;
        scene.sun.direction = -normalize(vec_of(dirlight));
        scene.sun.irradiance = vec_of(dirlight, 3);
    } else if (!sun.empty()) {
        scene.sun.enabled = true;
        scene.sun.direction = -normalize(vec_of(sun));
        scene.sun.irradiance = Color{3.0f};
    }
    const double load_s = std::chrono::duration<double>(Clock::now() - t0).count();

    FrameRenderer renderer(scene, settings);
    FrameImage img;
    double best = 1e30, total = 0, best_cpu = 1e30;
    for (int r = 0; r < repeat; ++r) {
        const double c0 = cpu_seconds();
        img = renderer.render(0);
        best_cpu = std::min(best_cpu, cpu_seconds() - c0);
        best = std::min(best, img.render_seconds);
        total += img.render_seconds;
    }
    if (ext == ".exr") {
        ExrOptions eo;
        eo.compression = compression;
        write_frame_exr(out_path, img, eo);
    } else {
        write_preview_png(out_path, img);
    }
    size_t tris = 0;
    for (const auto& m : scene.meshes) tris += m.triangles.size();
    const double mrays = img.rays / best * 1e-6;
    if (json) {
        std::printf(
            "{\"triangles\": %zu, \"width\": %d, \"height\": %d, \"spp\": %d, \"threads\": %d, "
            "\"load_s\": %.4f, \"build_s\": %.4f, \"render_s\": %.4f, \"render_mean_s\": %.4f, "
            "\"render_cpu_s\": %.4f, \"rays\": %llu, \"mrays_per_s\": %.3f, \"mpaths_per_cpu_s\": %.3f}\n",
            tris, settings.width, settings.height, settings.spp, synth::thread_count(), load_s, img.build_seconds, best,
            total / repeat, best_cpu, static_cast<unsigned long long>(img.rays), mrays,
            double(img.pixels()) * settings.spp / best_cpu * 1e-6);
    } else {
        synth::info(tris, " triangles, ", settings.width, "x", settings.height, " at ", settings.spp, " spp on ",
                    synth::thread_count(), " threads: build ", img.build_seconds, " s, render ", best, " s, ", mrays,
                    " Mrays/s");
    }
    return 0;
}

struct SceneArgs {
    std::string scene, frames, chunk, out, method, compression = "zip";
    int spp = 0, width = 0, height = 0;
    bool skip_existing = false, preview = false, json = false, force = false;
    bool lod_override = false;  ///< --lod / --no-lod given: settings.lod holds it, not the scene's
    // --vp/--vi/--vu/--fov in scene mode: one fixed pinhole camera instead of
    // the scene's (compare's close-ups of one instance).
    std::vector<float> vp, vi, vu;
    float fov = 0;  ///< 0: the scene camera's
};

int run_scene(const SceneArgs& a, RenderSettings settings) {
    if (a.vp.empty() != a.vi.empty()) synth::fail(Exit::usage, {}, "--vp and --vi go together in scene mode");
    synth::PipelineOptions po;
    po.out_dir = a.out;
    po.force = a.force;
    po.render = {a.width, a.height, a.spp, 0};
    po.check_rays = false;  // checked below, for the frames this process renders
    po.method = synth::method_option(a.method);
    // The scene file alone (parsing reads no source) says where OUT is; the
    // render files there stand for the scene unless it or a source changed.
    synth::SceneDesc desc = synth::load_scene(a.scene);
    if (po.method) desc.method = *po.method;
    const std::filesystem::path out_dir = !po.out_dir.empty()              ? po.out_dir
                                          : desc.output_folder.has_value() ? *desc.output_folder
                                                                           : std::filesystem::path("out") / desc.name;
    std::string why;
    std::optional<synth::RenderFiles> files = synth::fresh_render_files(a.scene, out_dir, desc.method, &why);
    if (!files) {
        synth::info("render files missing or stale (", why, "): preparing ", desc.name);
        auto prepared = synth::prepare_scene(a.scene, po);
        // Synthesis runs here only when the plan is missing or stale; a farm runs it once first.
        std::optional<synth::Plan> plan = synth::fresh_plan(*prepared);
        if (!plan) {
            synth::info("plan missing or stale: synthesizing ", desc.name);
            plan = synth::synthesize_scene(*prepared, true).plan;
        }
        synth::write_render_files(*prepared, *plan);
        files = synth::fresh_render_files(a.scene, out_dir, desc.method, &why);
        if (!files)
            synth::fail(Exit::internal, synth::FileLoc{out_dir.string()},
                        "render files just written are unusable: ", why);
    }
    const synth::RenderDesc& rd = files->scene.render;
    const int scene_frames = files->scene.frames;
    const std::string scene_name = files->scene.name;
    settings.width = a.width ? a.width : rd.width;
    settings.height = a.height ? a.height : rd.height;
    settings.spp = a.spp ? a.spp : rd.spp;
    settings.max_path_length = rd.max_depth;
    settings.preview = a.preview;
    settings.motion_blur = rd.shutter > 0;
    settings.geometry_cache_mb = rd.geometry_cache_mb;
    if (!a.lod_override) settings.lod = rd.lod;
    settings.transparent_background = rd.background == synth::Background::transparent;
    settings.validate();
    const bool dwaa = rd.dwaa;
    const int dwaa_level = int(rd.dwaa_level);

    // --frames counts in the scene's numbers (start_frame on); the renderer from 0.
    const int first = files->scene.start_frame, last = files->scene.start_frame + scene_frames - 1;
    std::vector<int> frames = a.frames.empty() ? parse_frame_range(std::to_string(first) + "-" + std::to_string(last))
                                               : parse_frame_range(a.frames);
    for (int& f : frames) {
        if (f < first || f > last)
            synth::fail(Exit::usage, {}, "frame ", f, " is outside the scene's frames ", first, "..", last);
        f -= first;
    }
    int k = 1, n = 1;
    if (!a.chunk.empty()) std::tie(k, n) = parse_chunk(a.chunk);
    frames = chunk_frames(frames, k, n);
    synth::RenderOverrides ro = po.render;
    ro.frames = int64_t(frames.size());
    std::vector<synth::TemplateSize> sizes;
    for (const synth::BankTemplate& t : files->bank.templates)
        sizes.push_back({t.num_vertices, int64_t(t.triangles.size()), t.num_frames});
    synth::enforce_budget(desc, synth::estimate_budget(desc, sizes, ro), a.force);

    // A frame shows the plan: a re-synthesized or edited scene makes old frames stale.
    const std::string plan_identity =
        synth::Hasher().add(files->plan.scene_hash).add(synth::encode_plan(files->plan)).hex();
    SceneForRender sfr = build_render_scene(std::move(*files), out_dir);
    if (!a.vp.empty() || !a.vi.empty()) {
        CameraKey key = sfr.scene.camera.keys.empty() ? CameraKey{} : sfr.scene.camera.keys.front();
        key.time = 0;
        key.position = key_point(vec_of(a.vp));
        key.look_at = key_point(vec_of(a.vi));
        if (!a.vu.empty()) key.up = key_point(vec_of(a.vu));
        if (a.fov > 0) key.fov_deg = a.fov;
        key.aperture_radius = 0;
        key.focus_distance = 0;
        sfr.scene.camera.keys = {key};
    }
    BatchOutput out;
    out.frames_dir = out_dir / "frames";
    out.preview_dir = out_dir / "preview";
    out.prefix = scene_name;
    out.skip_existing = a.skip_existing;
    out.plan_identity = plan_identity;
    out.exr.compression = dwaa ? "dwaa" : a.compression;
    out.exr.dwa_level = dwaa_level;
    out.exr.frame_offset = files->scene.start_frame;
    out.exr.fps = files->scene.fps;
    // One contact sheet per chunk, so farm tasks never write the same file.
    out.contact_sheet = out_dir / (n > 1 ? "contact_sheet." + std::to_string(k) + "of" + std::to_string(n) + ".png"
                                         : std::string("contact_sheet.png"));
    BatchResult r = render_batch(sfr.scene, frames, settings, out);
    if (a.json) {
        std::printf(
            "{\"scene\": \"%s\", \"frames\": %zu, \"rendered\": %zu, \"skipped\": %zu, \"seconds\": %.3f, "
            "\"out\": \"%s\"}\n",
            scene_name.c_str(), frames.size(), r.rendered.size(), r.skipped.size(), r.seconds,
            out_dir.string().c_str());
    }
    synth::info("rendered ", r.rendered.size(), " frame(s), skipped ", r.skipped.size(), " complete one(s) in ",
                r.seconds, " s -> ", out.frames_dir.string());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"backlot-render: Embree path tracer writing multi-channel EXR frames"};
    std::string obj, out, compression = "zip";
    std::vector<int> size{640, 360};
    std::vector<float> vp, vi, vu, sun, dirlight, ambient;
    float fov = 40;
    int threads = 0, repeat = 1;
    bool json = false, quiet = false, preview = false, no_instancing = false, verbose = false;
    app.set_version_flag("--version", std::string("backlot-render ") + synth::BACKLOT_VERSION);
    RenderSettings settings;
    SceneArgs sa;
    app.add_option("SCENE", sa.scene, "scene file (TOML)");
    app.add_option("--frames", sa.frames, "frames: N, A-B, A-BxS, comma lists (default: all)");
    app.add_option("--chunk", sa.chunk, "K/N: render the K-th of N equal chunks of the frames");
    app.add_option("--width", sa.width, "image width (default: the scene's)")->check(CLI::PositiveNumber);
    app.add_option("--height", sa.height, "image height (default: the scene's)")->check(CLI::PositiveNumber);
    app.add_flag("--force", sa.force,
                 "render although the scene's estimate is over its budget ([render] max_memory_gb, max_rays)");
    app.add_flag("--skip-existing", sa.skip_existing,
                 "keep complete, current frames; re-render missing, damaged or stale ones");
    app.add_option("--out", sa.out, "output folder (default out/<scene name>)");
    app.add_option("--method", sa.method, "synthesis method when synthesizing: layered, traditional, naive");
    app.add_option("--obj", obj, "static OBJ scene (benchmark/debug mode)");
    app.add_option("--size", size, "image width and height")->expected(2);
    app.add_option("--spp", sa.spp, "samples per pixel (scene mode default: the scene's)")->check(CLI::PositiveNumber);
    app.add_option("--max-path-length", settings.max_path_length, "surface interactions per path")
        ->check(CLI::PositiveNumber);
    app.add_option("--vp", vp, "camera position")->expected(3);
    app.add_option("--vi", vi, "camera look-at point")->expected(3);
    app.add_option("--vu", vu, "camera up vector")->expected(3);
    app.add_option("--fov", fov, "vertical field of view (degrees)")->check(CLI::Range(0.5f, 179.0f));
    app.add_option("--sun", sun, "sun: direction the light travels (irradiance 3)")->expected(3);
    app.add_option("--directionallight", dirlight, "dx dy dz r g b, as Embree's pathtracer")->expected(6);
    app.add_option("--ambientlight", ambient, "constant environment radiance r g b (default 0.3)")->expected(3);
    app.add_option("-o,--output", out, "output image of --obj mode (.exr or .png)");
    app.add_option("--compression", compression, "EXR compression: zip or dwaa");
    app.add_option("--threads", threads, "worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
    app.add_option("--repeat", repeat, "render K times, report the fastest")->check(CLI::PositiveNumber);
    app.add_flag("--preview", preview, "LOW-quality BVH (refit mode)");
    app.add_flag("--no-instancing", no_instancing,
                 "one flat scene of every instance's mesh instead of shared instanced geometry");
    bool lod = false, no_lod = false;
    app.add_flag("--lod", lod, "levels of detail for shared instances (error <= 0.5 px), whatever [render] lod says");
    app.add_flag("--no-lod", no_lod, "every instance at full detail, whatever [render] lod says");
    app.add_flag("--json", json, "print timings as JSON on stdout");
    app.add_flag("-v,--verbose", verbose, "per-frame details (shared geometry) on stderr");
    app.add_flag("-q,--quiet", quiet, "only errors on stderr");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        int rc = app.exit(e);
        return rc == 0 ? 0 : static_cast<int>(Exit::usage);
    }
    synth::set_log_level(quiet ? synth::LogLevel::quiet : verbose ? synth::LogLevel::debug : synth::LogLevel::info);
    synth::set_thread_count(threads);
    synth::install_signal_cleanup();
    settings.width = size[0];
    settings.height = size[1];
    settings.preview = preview;
    settings.instancing = !no_instancing;
    settings.lod = lod;
    sa.lod_override = lod || no_lod;
    return synth::run_reporting_errors([&] {
        if (sa.scene.empty() == obj.empty())
            synth::fail(Exit::usage, {}, "give a scene file, or --obj FILE -o OUT for the benchmark mode");
        if (!sa.scene.empty()) {
            sa.preview = preview;
            sa.json = json;
            sa.compression = compression;
            sa.vp = vp, sa.vi = vi, sa.vu = vu;
            if (app.count("--fov")) sa.fov = fov;
            return run_scene(sa, settings);
        }
        if (out.empty()) synth::fail(Exit::usage, {}, "--obj needs -o OUT (.exr or .png)");
        if (sa.spp) settings.spp = sa.spp;
        return run_obj(obj, settings, vp, vi, vu, fov, sun, dirlight, ambient, out, compression, repeat, json);
    });
}
