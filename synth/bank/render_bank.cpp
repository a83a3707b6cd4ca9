#include "bank/render_bank.h"

#include <sys/stat.h>

#include <bit>
#include <cmath>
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

// Magic, version; returns the reader past them after checking the trailing checksum.
Reader open_checked(const std::string& bytes, const std::string& name, const char magic[8], uint32_t version,
                    const char* what) {
    if (bytes.size() < 8 + 4 + 8 || std::memcmp(bytes.data(), magic, 8) != 0)
        fail(Exit::data, FileLoc{name}, "not a Backlot ", what);
    uint64_t sum;
    std::memcpy(&sum, bytes.data() + bytes.size() - 8, 8);
    if (sum != hash_bytes(bytes.data(), bytes.size() - 8))
        fail(Exit::data, FileLoc{name}, "corrupt ", what, ": checksum mismatch");
    Reader r{BinaryReader(bytes.data(), bytes.size() - 8), name, "render file"};
    r.in.skip(8);
    const uint32_t v = r.pod<uint32_t>();
    if (v != version)
        fail(Exit::data, FileLoc{name}, what, " version ", v, " (this build reads ", version,
             "): rerun backlot-synth run");
    return r;
}

std::string finish(BinaryWriter& w) {
    w.pod(hash_bytes(w.bytes().data(), w.bytes().size()));
    return std::move(w.bytes());
}

void put_stamp(BinaryWriter& w, const FileStamp& s) {
    w.str(s.path);
    w.pod(s.size);
    w.pod(s.mtime_ns);
}
FileStamp get_stamp(Reader& r) {
    FileStamp s;
    s.path = r.str();
    s.size = r.pod<uint64_t>();
    s.mtime_ns = r.pod<int64_t>();
    return s;
}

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
    w.raw(BANK_MAGIC, 8);
    w.pod(BANK_VERSION);
    w.pod(uint64_t(bank.templates.size()));
    for (const BankTemplate& t : bank.templates) {
        w.str(t.name);
        w.pod(t.num_vertices), w.pod(t.num_frames), w.pod(t.num_groups);
        w.vec(t.triangles);
        w.vec(t.corner_uvs);
        w.vec(t.frames);
        w.vec(t.loops);
        w.vec(t.seam_offsets);
        w.vec(t.seam_groups);
        w.vec(t.seam_weights);
        w.pod(uint64_t(t.lods.size()));
        for (const BankLod& l : t.lods) {
            w.vec(l.triangles);
            w.vec(l.corner_uvs);
            w.pod(l.error);
        }
    }
    return finish(w);
}

TemplateBank decode_template_bank(const std::string& bytes, const std::string& name) {
    Reader r = open_checked(bytes, name, BANK_MAGIC, BANK_VERSION, "template bank");
    TemplateBank bank;
    std::memcpy(&bank.checksum, bytes.data() + bytes.size() - 8, 8);
    const uint64_t n = r.pod<uint64_t>();
    if (n > bytes.size()) r.bad("template count");
    for (uint64_t i = 0; i < n; ++i) {
        BankTemplate t;
        t.name = r.str();
        t.num_vertices = r.pod<int32_t>(), t.num_frames = r.pod<int32_t>(), t.num_groups = r.pod<int32_t>();
        t.triangles = r.vec<std::array<int32_t, 3>>();
        t.corner_uvs = r.vec<float>();
        t.frames = r.vec<float>();
        t.loops = r.vec<uint8_t>();
        t.seam_offsets = r.vec<int32_t>();
        t.seam_groups = r.vec<int32_t>();
        t.seam_weights = r.vec<float>();
        // Everything the evaluator and the accel index must be in range.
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
        const uint64_t levels = r.pod<uint64_t>();
        if (levels > 64) r.bad("level-of-detail count");
        float previous = 0;
        for (uint64_t l = 0; l < levels; ++l) {
            BankLod lod;
            lod.triangles = r.vec<std::array<int32_t, 3>>();
            lod.corner_uvs = r.vec<float>();
            lod.error = r.pod<float>();
            if (lod.triangles.empty()) r.bad("level of detail without triangles");
            for (const auto& tr : lod.triangles)
                for (int32_t v : tr)
                    if (v < 0 || v >= N) r.bad("level-of-detail vertex out of range");
            if (lod.corner_uvs.size() != (t.corner_uvs.empty() ? 0 : lod.triangles.size() * 6))
                r.bad("level-of-detail corner UVs");
            if (!(lod.error >= previous) || !std::isfinite(lod.error)) r.bad("level-of-detail errors");
            previous = lod.error;
            t.lods.push_back(std::move(lod));
        }
        bank.templates.push_back(std::move(t));
    }
    if (!r.in.done()) r.bad("trailing bytes");
    return bank;
}

// ---- render scene ---------------------------------------------------------------

std::string encode_render_scene(const RenderSceneFile& rs) {
    BinaryWriter w;
    w.raw(SCENE_MAGIC, 8);
    w.pod(RenderSceneFile::VERSION);
    w.str(rs.plan_key);
    w.pod(rs.bank_checksum);
    w.pod(rs.method);
    put_stamp(w, rs.scene_file);
    w.pod(uint64_t(rs.sources.size()));
    for (const FileStamp& s : rs.sources) put_stamp(w, s);
    w.str(rs.name);
    w.pod(rs.seed);
    w.pod(rs.frames);
    w.pod(uint64_t(rs.looks.size()));
    for (const TemplateLook& l : rs.looks) {
        w.str(l.name);
        w.str(l.where);
        w.pod(l.material.color), w.pod(uint8_t(l.material.two_sided)), w.pod(l.material.transmission);
        w.pod(l.material.roughness);
        w.vec(l.texture_bytes);
        w.str(l.texture_name);
    }
    w.vec(rs.instances);
    w.pod(uint64_t(rs.instance_names.size()));
    for (const std::string& n : rs.instance_names) w.str(n);
    const CameraDesc& c = rs.camera;
    w.pod(c.position), w.pod(c.look_at), w.pod(c.up), w.pod(c.fov_deg), w.pod(c.aperture), w.pod(c.focus_distance);
    w.pod(uint64_t(c.keys.size()));
    for (const CameraKey& k : c.keys) w.pod(k.frame), w.pod(k.position), w.pod(k.look_at), w.pod(k.fov_deg);
    const RenderDesc& d = rs.render;
    w.pod(int32_t(d.width)), w.pod(int32_t(d.height)), w.pod(int32_t(d.spp)), w.pod(int32_t(d.max_depth));
    w.pod(d.geometry_cache_mb);
    w.pod(d.sun.direction), w.pod(d.sun.angular_diameter_deg), w.pod(d.sun.intensity);
    w.str(d.environment.string());
    w.pod(d.environment_intensity), w.pod(d.exposure), w.pod(d.shutter), w.pod(uint8_t(d.dwaa)), w.pod(d.dwaa_level);
    w.pod(uint8_t(d.background)), w.pod(uint8_t(d.ground)), w.pod(d.max_memory_gb), w.pod(d.max_rays);
    w.pod(int32_t(rs.start_frame)), w.pod(rs.fps);
    w.pod(uint8_t(d.lod));
    return finish(w);
}

RenderSceneFile decode_render_scene(const std::string& bytes, const std::string& name) {
    Reader r = open_checked(bytes, name, SCENE_MAGIC, RenderSceneFile::VERSION, "render scene");
    RenderSceneFile rs;
    rs.plan_key = r.str();
    rs.bank_checksum = r.pod<uint64_t>();
    rs.method = r.pod<int32_t>();
    rs.scene_file = get_stamp(r);
    uint64_t n = r.pod<uint64_t>();
    if (n > bytes.size()) r.bad("source count");
    for (uint64_t i = 0; i < n; ++i) rs.sources.push_back(get_stamp(r));
    rs.name = r.str();
    rs.seed = r.pod<uint64_t>();
    rs.frames = r.pod<int32_t>();
    n = r.pod<uint64_t>();
    if (n > bytes.size()) r.bad("template count");
    for (uint64_t i = 0; i < n; ++i) {
        TemplateLook l;
        l.name = r.str();
        l.where = r.str();
        l.material.color = r.pod<std::array<double, 3>>();
        l.material.two_sided = r.pod<uint8_t>() != 0;
        l.material.transmission = r.pod<double>();
        l.material.roughness = r.pod<double>();
        l.texture_bytes = r.vec<uint8_t>();
        l.texture_name = r.str();
        rs.looks.push_back(std::move(l));
    }
    rs.instances = r.vec<Instance>();
    n = r.pod<uint64_t>();
    if (n != rs.instances.size()) r.bad("instance names");
    for (uint64_t i = 0; i < n; ++i) rs.instance_names.push_back(r.str());
    for (const Instance& inst : rs.instances)
        if (inst.template_index < 0 || size_t(inst.template_index) >= rs.looks.size()) r.bad("instance template");
    CameraDesc& c = rs.camera;
    c.position = r.pod<Vec3d>(), c.look_at = r.pod<Vec3d>(), c.up = r.pod<Vec3d>();
    c.fov_deg = r.pod<double>(), c.aperture = r.pod<double>(), c.focus_distance = r.pod<double>();
    n = r.pod<uint64_t>();
    if (n > bytes.size()) r.bad("camera keys");
    for (uint64_t i = 0; i < n; ++i) {
        CameraKey k;
        k.frame = r.pod<int>(), k.position = r.pod<Vec3d>(), k.look_at = r.pod<Vec3d>(), k.fov_deg = r.pod<double>();
        c.keys.push_back(k);
    }
    RenderDesc& d = rs.render;
    d.width = r.pod<int32_t>(), d.height = r.pod<int32_t>(), d.spp = r.pod<int32_t>(), d.max_depth = r.pod<int32_t>();
    d.geometry_cache_mb = r.pod<int64_t>();
    d.sun.direction = r.pod<Vec3d>(), d.sun.angular_diameter_deg = r.pod<double>(), d.sun.intensity = r.pod<double>();
    d.environment = r.str();
    d.environment_intensity = r.pod<double>(), d.exposure = r.pod<double>(), d.shutter = r.pod<double>();
    d.dwaa = r.pod<uint8_t>() != 0;
    d.dwaa_level = r.pod<double>();
    const uint8_t background = r.pod<uint8_t>(), ground = r.pod<uint8_t>();
    if (background > uint8_t(Background::transparent)) r.bad("background");
    if (ground > uint8_t(GroundMode::hidden)) r.bad("ground");
    d.background = Background(background), d.ground = GroundMode(ground);
    d.max_memory_gb = r.pod<double>(), d.max_rays = r.pod<double>();
    rs.start_frame = r.pod<int32_t>();
    rs.fps = r.pod<double>();
    const uint8_t lod = r.pod<uint8_t>();
    if (lod > 1) r.bad("lod");
    d.lod = lod != 0;
    if (!r.in.done()) r.bad("trailing bytes");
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
