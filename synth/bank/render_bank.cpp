#include "bank/render_bank.h"

#include <sys/stat.h>

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstring>

#include "base/binary_io.h"
#include "base/error.h"
#include "base/file_util.h"
#include "base/hash.h"
#include "base/log.h"
#include "lod/lod.h"
#include "scene/scene_parser.h"
#include "synthesis/internal.h"

namespace synth {

static_assert(std::endian::native == std::endian::little, "render files are little-endian");

namespace {

constexpr char BANK_MAGIC[8] = {'B', 'L', 'B', 'A', 'N', 'K', '\0', '\0'};
constexpr char SCENE_MAGIC[8] = {'B', 'L', 'R', 'S', 'C', 'N', '\0', '\0'};
// 2: levels of detail per template.
constexpr uint32_t BANK_VERSION = 2;

using Reader = CheckedReader;  // errors name the file and the byte (base/binary_io.h)

// Each record's fields in file order, for the writer and the reader alike
// (BinaryWriter::put_fields, CheckedReader::get_fields); a reader checks
// them once read.
constexpr auto stamp_fields = [](auto& s, auto&& f) { f(s.path, s.size, s.mtime_ns); };
constexpr auto template_fields = [](auto& t, auto&& f) {
    f(t.name, t.num_vertices, t.num_frames, t.num_groups, t.triangles, t.corner_uvs, t.frames, t.loops, t.seam_offsets,
      t.seam_groups, t.seam_weights);
};
constexpr auto lod_fields = [](auto& l, auto&& f) { f(l.triangles, l.corner_uvs, l.error); };
constexpr auto look_fields = [](auto& l, auto&& f) {
    f(l.name, l.where, l.material.color, l.material.two_sided, l.material.transmission, l.material.roughness,
      l.texture_bytes, l.texture_name);
};
constexpr auto camera_fields = [](auto& c, auto&& f) {
    f(c.position, c.look_at, c.up, c.fov_deg, c.aperture, c.focus_distance);
};
// An Instance field by field in its in-memory layout (the format's), with
// zeros for the padding: written whole, the padding's bytes were whatever the
// stack held, and two runs wrote different files.
static_assert(sizeof(Instance) == 64 && offsetof(Instance, position) == 8 && offsetof(Instance, path_slot) == 56,
              "Instance's layout is the render scene's: update instance_fields and RenderSceneFile::VERSION");
constexpr auto instance_fields = [](auto& i, auto&& f) {
    uint32_t padding = 0;
    f(i.template_index, padding, i.position, i.yaw, i.scale, i.region_index, i.path_index, i.path_slot, padding);
};
constexpr auto key_fields = [](auto& k, auto&& f) { f(k.frame, k.position, k.look_at, k.fov_deg); };
// RenderDesc up to its environment path, and from there to its enums.
constexpr auto render_fields = [](auto& d, auto&& f) {
    f(d.width, d.height, d.spp, d.max_depth, d.geometry_cache_mb, d.sun.direction, d.sun.angular_diameter_deg,
      d.sun.intensity);
};
constexpr auto render_light_fields = [](auto& d, auto&& f) {
    f(d.environment_intensity, d.exposure, d.shutter, d.dwaa, d.dwaa_level);
};

}  // namespace

FileStamp stamp_file(const std::filesystem::path& path) {
    FileStamp s;
    s.path = path.string();
    struct stat st;
    if (::stat(s.path.c_str(), &st) == 0) {
        s.size = uint64_t(st.st_size);
        s.mtime_ns = int64_t(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
    }
    return s;
}

// ---- building -------------------------------------------------------------------

namespace {

// Decimated once here, so no render decimates. A template whose UVs differ
// between the corners of one vertex (a UV seam) has no per-vertex UV for the
// levels to keep: it gets none.
void add_lods(BankTemplate& t) {
    std::vector<LodLevel> levels = build_lods(t.num_vertices, t.triangles, t.frames.data(), t.num_frames);
    for (LodLevel& l : levels) {
        BankLod lod;
        if (!t.corner_uvs.empty()) {
            lod.corner_uvs = lod_corner_uvs(t.num_vertices, t.triangles, t.corner_uvs, l.triangles);
            if (lod.corner_uvs.empty()) return;
        }
        lod.triangles = std::move(l.triangles);
        lod.error = l.error;
        t.lods.push_back(std::move(lod));
    }
}

}  // namespace

TemplateBank make_template_bank(const PreparedScene& ps, const PlanEvaluator& eval) {
    TemplateBank bank;
    const SynthesisOptions::Method plan_method = ps.options.method;
    for (size_t ti = 0; ti < ps.templates.size(); ++ti) {
        const MeshAnimation& src = ps.templates[ti].anim;
        BankTemplate t;
        t.name = ps.desc.templates[ti].name;
        t.num_vertices = src.num_vertices;
        t.num_frames = eval.num_frames(int(ti));
        t.num_groups = eval.num_groups(int(ti));
        t.triangles = src.triangles;
        t.corner_uvs = src.corner_uvs;
        const float* X = eval.local_frames(int(ti));
        t.frames.assign(X, X + size_t(t.num_frames) * size_t(t.num_vertices) * 3);
        for (int g = 0; g < t.num_groups; ++g)
            t.loops.push_back(detail::layer_for(ps.motions[ti], plan_method, g).loops);
        const auto& sw = eval.seam_weights(int(ti));
        t.seam_offsets = sw.offsets;
        t.seam_groups = sw.groups;
        t.seam_weights = sw.weights;
        add_lods(t);
        bank.templates.push_back(std::move(t));
    }
    return bank;
}

RenderSceneFile make_render_scene_file(const PreparedScene& ps, const Plan& plan, const TemplateBank& bank) {
    const SceneDesc& d = ps.desc;
    RenderSceneFile rs;
    rs.plan_key = plan.scene_hash;
    rs.bank_checksum = bank.checksum;
    rs.method = int32_t(d.method);
    rs.scene_file = stamp_file(d.file);
    for (const TemplateDesc& t : d.templates) {
        if (t.source.is_sample()) continue;
        rs.sources.push_back(stamp_file(t.source.path));
        // A rest mesh loads its cache and wind metadata from beside it.
        for (const char* ext : {".pc2", ".mdd", ".meta.csv"}) {
            std::filesystem::path side = t.source.path;
            side.replace_extension(ext);
            std::error_code ec;
            if (side != t.source.path && std::filesystem::exists(side, ec)) rs.sources.push_back(stamp_file(side));
        }
    }
    rs.name = d.name;
    rs.seed = d.seed;
    rs.frames = d.frames;
    rs.start_frame = d.start_frame;
    rs.fps = d.fps;
    for (size_t ti = 0; ti < d.templates.size(); ++ti) {
        const TemplateDesc& t = d.templates[ti];
        TemplateLook look;
        look.name = t.name;
        look.where = t.loc.str();
        look.material = t.material;
        if (!t.material.texture.empty()) {
            look.texture_bytes = read_file_bytes(t.material.texture, uint64_t(1) << 30);
            look.texture_name = t.material.texture.string();
            rs.sources.push_back(stamp_file(t.material.texture));
        } else if (!ps.templates[ti].anim.texture_bytes.empty()) {
            look.texture_bytes = ps.templates[ti].anim.texture_bytes;
            look.texture_name = ps.templates[ti].anim.source_name + " (base-colour image)";
        }
        look.material.texture.clear();
        rs.looks.push_back(std::move(look));
    }
    rs.instances = ps.instances;
    for (size_t i = 0; i < ps.instances.size(); ++i) rs.instance_names.push_back(instance_name(ps, int(i)));
    rs.camera = d.camera;
    rs.render = d.render;
    if (!d.render.environment.empty()) {
        rs.sources.push_back(stamp_file(d.render.environment));
        rs.render.environment = "environment" + d.render.environment.extension().string();
    }
    return rs;
}

void write_render_files(const PreparedScene& ps, const Plan& plan) {
    PlanEvaluator eval(ps.motions, plan);
    TemplateBank bank = make_template_bank(ps, eval);
    const std::string bank_bytes = encode_template_bank(bank);
    std::memcpy(&bank.checksum, bank_bytes.data() + bank_bytes.size() - 8, 8);
    RenderSceneFile rs = make_render_scene_file(ps, plan, bank);
    std::filesystem::create_directories(ps.out_dir);
    if (!rs.render.environment.empty()) {
        const auto bytes = read_file_bytes(ps.desc.render.environment, uint64_t(8) << 30);
        write_file_atomic(ps.out_dir / rs.render.environment,
                          std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    }
    // The bank first: a render scene on disk always has its bank.
    write_file_atomic(template_bank_path(ps.out_dir), bank_bytes);
    write_file_atomic(render_scene_path(ps.out_dir), encode_render_scene(rs));
}

std::vector<EvaluatorTemplate> evaluator_templates(const TemplateBank& bank) {
    std::vector<EvaluatorTemplate> out;
    for (const BankTemplate& t : bank.templates) {
        EvaluatorTemplate e;
        e.num_vertices = t.num_vertices, e.num_frames = t.num_frames, e.num_groups = t.num_groups;
        e.frames = t.frames.data();
        e.loops = t.loops;
        e.seams.offsets = t.seam_offsets;
        e.seams.groups = t.seam_groups;
        e.seams.weights = t.seam_weights;
        out.push_back(std::move(e));
    }
    return out;
}

// ---- template bank --------------------------------------------------------------

std::string encode_template_bank(const TemplateBank& bank) {
    BinaryWriter w;
    w.header(BANK_MAGIC, BANK_VERSION);
    w.list(bank.templates, [&](const BankTemplate& t) {
        w.put_fields(t, template_fields);
        w.list(t.lods, [&](const BankLod& l) { w.put_fields(l, lod_fields); });
    });
    return w.finish_checked();
}

namespace {

// Everything the evaluator and the accel index read must be in range.
void check_template(const Reader& r, const BankTemplate& t) {
    const int64_t N = t.num_vertices, F = t.num_frames, S = t.num_groups;
    if (N < 1 || F < 1 || S < 1 || t.frames.size() != size_t(N * F * 3))
        r.bad("frames do not match the template's size");
    if (t.loops.size() != size_t(S)) r.bad("group loops");
    if (!t.corner_uvs.empty() && t.corner_uvs.size() != t.triangles.size() * 6) r.bad("corner UVs");
    if (t.triangles.empty()) r.bad("no triangles");
    for (const auto& tr : t.triangles)
        for (int32_t v : tr)
            if (v < 0 || v >= N) r.bad("triangle vertex out of range");
    if (t.seam_offsets.size() != size_t(N) + 1 || t.seam_offsets[0] != 0 ||
        t.seam_groups.size() != t.seam_weights.size() || size_t(t.seam_offsets.back()) != t.seam_groups.size())
        r.bad("seam weights");
    for (int64_t v = 0; v < N; ++v)
        if (t.seam_offsets[size_t(v) + 1] - t.seam_offsets[size_t(v)] < 1 ||
            t.seam_offsets[size_t(v) + 1] - t.seam_offsets[size_t(v)] > 4)
            r.bad("seam weights per vertex");
    for (int32_t g : t.seam_groups)
        if (g < 0 || g >= S) r.bad("seam group out of range");
}

// A level of detail of t, whose predecessor's error was `previous`.
void check_lod(const Reader& r, const BankTemplate& t, const BankLod& lod, float previous) {
    if (lod.triangles.empty()) r.bad("level of detail without triangles");
    for (const auto& tr : lod.triangles)
        for (int32_t v : tr)
            if (v < 0 || v >= t.num_vertices) r.bad("level-of-detail vertex out of range");
    if (lod.corner_uvs.size() != (t.corner_uvs.empty() ? 0 : lod.triangles.size() * 6))
        r.bad("level-of-detail corner UVs");
    if (!(lod.error >= previous) || !std::isfinite(lod.error)) r.bad("level-of-detail errors");
}

}  // namespace

TemplateBank decode_template_bank(const std::string& bytes, const std::string& name) {
    Reader r = Reader::open(bytes, name, "template bank", BANK_MAGIC, BANK_VERSION);
    TemplateBank bank;
    std::memcpy(&bank.checksum, bytes.data() + bytes.size() - 8, 8);
    r.list(bank.templates, bytes.size(), "template count", [&](BankTemplate& t) {
        r.get_fields(t, template_fields);
        check_template(r, t);
        float previous = 0;
        r.list(t.lods, 64, "level-of-detail count", [&](BankLod& lod) {
            r.get_fields(lod, lod_fields);
            check_lod(r, t, lod, previous);
            previous = lod.error;
        });
    });
    r.finish();
    return bank;
}

// ---- render scene ---------------------------------------------------------------

std::string encode_render_scene(const RenderSceneFile& rs) {
    BinaryWriter w;
    w.header(SCENE_MAGIC, RenderSceneFile::VERSION);
    w.put(rs.plan_key, rs.bank_checksum, rs.method);
    w.put_fields(rs.scene_file, stamp_fields);
    w.list(rs.sources, [&](const FileStamp& s) { w.put_fields(s, stamp_fields); });
    w.put(rs.name, rs.seed, rs.frames);
    w.list(rs.looks, [&](const TemplateLook& l) { w.put_fields(l, look_fields); });
    w.list(rs.instances, [&](const Instance& i) { w.put_fields(i, instance_fields); });
    w.put(rs.instance_names);
    w.put_fields(rs.camera, camera_fields);
    w.list(rs.camera.keys, [&](const CameraKey& k) { w.put_fields(k, key_fields); });
    const RenderDesc& d = rs.render;
    w.put_fields(d, render_fields);
    w.str(d.environment.string());
    w.put_fields(d, render_light_fields);
    w.put(uint8_t(d.background), uint8_t(d.ground), d.max_memory_gb, d.max_rays, rs.start_frame, rs.fps, d.lod);
    return w.finish_checked();
}

RenderSceneFile decode_render_scene(const std::string& bytes, const std::string& name) {
    Reader r = Reader::open(bytes, name, "render scene", SCENE_MAGIC, RenderSceneFile::VERSION);
    RenderSceneFile rs;
    r.get(rs.plan_key, rs.bank_checksum, rs.method);
    r.get_fields(rs.scene_file, stamp_fields);
    r.list(rs.sources, bytes.size(), "source count", [&](FileStamp& s) { r.get_fields(s, stamp_fields); });
    r.get(rs.name, rs.seed, rs.frames);
    r.list(rs.looks, bytes.size(), "template count", [&](TemplateLook& l) { r.get_fields(l, look_fields); });
    r.list(rs.instances, bytes.size(), "instance count", [&](Instance& i) { r.get_fields(i, instance_fields); });
    r.get(rs.instance_names);
    if (rs.instance_names.size() != rs.instances.size()) r.bad("instance names");
    for (const Instance& inst : rs.instances)
        if (inst.template_index < 0 || size_t(inst.template_index) >= rs.looks.size()) r.bad("instance template");
    CameraDesc& c = rs.camera;
    r.get_fields(c, camera_fields);
    r.list(c.keys, bytes.size(), "camera keys", [&](CameraKey& k) { r.get_fields(k, key_fields); });
    RenderDesc& d = rs.render;
    r.get_fields(d, render_fields);
    d.environment = r.str();
    r.get_fields(d, render_light_fields);
    uint8_t background, ground, lod;
    r.get(background, ground);
    if (background > uint8_t(Background::transparent)) r.bad("background");
    if (ground > uint8_t(GroundMode::hidden)) r.bad("ground");
    d.background = Background(background), d.ground = GroundMode(ground);
    r.get(d.max_memory_gb, d.max_rays, rs.start_frame, rs.fps, lod);
    if (lod > 1) r.bad("lod");
    d.lod = lod != 0;
    r.finish();
    return rs;
}

TemplateBank read_template_bank(const std::filesystem::path& path) {
    std::vector<uint8_t> b = read_file_bytes(path);
    return decode_template_bank(std::string(b.begin(), b.end()), path.string());
}

RenderSceneFile read_render_scene(const std::filesystem::path& path) {
    std::vector<uint8_t> b = read_file_bytes(path, uint64_t(8) << 30);
    return decode_render_scene(std::string(b.begin(), b.end()), path.string());
}

std::optional<RenderFiles> fresh_render_files(const std::filesystem::path& scene_file, const std::filesystem::path& out,
                                              SynthMethod method, std::string* why_not) {
    auto no = [&](const std::string& why) -> std::optional<RenderFiles> {
        if (why_not) *why_not = why;
        return std::nullopt;
    };
    std::error_code ec;
    if (!std::filesystem::exists(render_scene_path(out), ec) || !std::filesystem::exists(template_bank_path(out), ec))
        return no("no render files in " + out.string());
    RenderFiles f;
    try {
        f.scene = read_render_scene(render_scene_path(out));
    } catch (const Error& e) {
        return no(e.what());
    }
    if (f.scene.method != int32_t(method)) return no("they were written for another method");
    FileStamp now = stamp_file(scene_file);
    if (now.size != f.scene.scene_file.size || now.mtime_ns != f.scene.scene_file.mtime_ns)
        return no("the scene file changed");
    for (const FileStamp& s : f.scene.sources) {
        FileStamp cur = stamp_file(s.path);
        // A source that is gone is fine (a farm node needs OUT alone); one that changed is not.
        if (cur.size == 0 && cur.mtime_ns == 0) continue;
        if (cur != s) return no("source " + s.path + " changed");
    }
    try {
        f.bank = read_template_bank(template_bank_path(out));
        f.plan = read_plan(out / "plan.bin");
    } catch (const Error& e) {
        return no(e.what());
    }
    if (f.bank.checksum != f.scene.bank_checksum) return no("the template bank belongs to another render scene");
    if (f.plan.scene_hash != f.scene.plan_key) return no("the plan changed since they were written");
    if (f.plan.instances.size() != f.scene.instances.size() || f.bank.templates.size() != f.scene.looks.size())
        return no("they do not match the plan");
    for (size_t i = 0; i < f.plan.instances.size(); ++i) {
        const auto& ip = f.plan.instances[i];
        const BankTemplate& t = f.bank.templates[size_t(f.scene.instances[i].template_index)];
        if (ip.template_index != f.scene.instances[i].template_index || int(ip.groups.size()) != t.num_groups)
            return no("they do not match the plan");
        // The evaluator indexes source frames straight from the pieces.
        for (const auto& g : ip.groups)
            for (const auto& p : g.pieces)
                if (p.src_start + p.length > t.num_frames) return no("the plan plays frames the bank does not hold");
    }
    return f;
}

}  // namespace synth
