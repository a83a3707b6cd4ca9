// Walker quality table (issue 13): every self-moving clip of a data folder,
// turned by a seeded arbitrary angle, walks three path shapes (straight,
// curved, loop; flyers at a height). Per row: the facing error against the
// clip's known forward turned by the same angle, foot sliding over body speed
// (scene units per second both), the longest run two neighbours show the same
// source frame, pair-frames whose world footprints overlap, and the pop ratio.
//
// Usage: backlot-quality-walkers DATA_DIR WORK_DIR [--frames N] [--only NAME]
//   The clips' known forward axis is +z (the "3 Dreams of Black" models and the
//   wolf and horse face +z in their files); --reference-forward X,Z changes it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "base/error.h"
#include "base/hash.h"
#include "crowd/crowd.h"
#include "io/mesh_anim.h"
#include "pipeline/pipeline.h"
#include "rootmotion/gait.h"
#include "synthesis/plan.h"

namespace fs = std::filesystem;
using namespace synth;

namespace {

struct Clip {
    std::string name, source;
};

std::vector<Clip> find_clips(const fs::path& data) {
    std::vector<Clip> out;
    std::error_code ec;
    if (fs::is_directory(data / "pc2", ec))
        for (const auto& e : fs::directory_iterator(data / "pc2")) {
            if (e.path().extension() != ".pc2") continue;
            std::string stem = e.path().stem().string();
            if (stem.find("flag") != std::string::npos) continue;  // cloth, not a creature
            out.push_back({stem, (data / "pc2" / (stem + ".obj")).string()});
        }
    if (fs::is_directory(data / "objseq", ec))
        for (const auto& e : fs::directory_iterator(data / "objseq"))
            if (e.is_directory()) out.push_back({e.path().filename().string(), e.path().string()});
    if (fs::is_directory(data / "gltf", ec))
        for (const auto& e : fs::directory_iterator(data / "gltf"))
            if (e.path().extension() == ".glb") out.push_back({e.path().stem().string(), e.path().string()});
    std::sort(out.begin(), out.end(), [](const Clip& a, const Clip& b) { return a.name < b.name; });
    return out;
}

void turn(MeshAnimation& a, double angle) {
    // R_y(angle): (x, z) -> (x cos + z sin, −x sin + z cos)
    double c = std::cos(angle), s = std::sin(angle);
    for (size_t i = 0; i + 2 < a.positions.size(); i += 3) {
        double x = a.positions[i], z = a.positions[i + 2];
        a.positions[i] = float(c * x + s * z);
        a.positions[i + 2] = float(-s * x + c * z);
    }
}

double wrap_deg(double r) { return std::abs(std::remainder(r, 2 * M_PI)) * 180.0 / M_PI; }

struct Row {
    std::string clip, shape;
    bool flyer = false;
    double heading_err = 0, slide = -1, speed = 0, slide_ratio = -1, pop = 0;
    int overlap_run = 0, overlaps = 0, instances = 0;
    std::string note;
};

std::string fmt(double v, int prec = 2) {
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", prec, v);
    return b;
}

// The path's points for one shape (a TOML array body); `count` and `loop` set for the loop.
std::string path_points(const std::string& sh, double B, bool flyer, int& count, bool& loop) {
    double y = flyer ? 2.0 * B + 1.0 : 0.0;
    std::string pts;
    auto pt = [&](double x, double z) {
        // Appended piece by piece: gcc 12 warns (-Wrestrict, a false
        // positive) on "[" + std::string&&.
        if (!pts.empty()) pts += ", ";
        pts += "[";
        pts += fmt(x, 3);
        if (flyer) {
            pts += ", ";
            pts += fmt(y, 3);
        }
        pts += ", ";
        pts += fmt(z, 3);
        pts += "]";
    };
    if (sh == "straight") {
        pt(-12 * B, 0.3 * B);
        pt(12 * B, -0.3 * B);
    } else if (sh == "curved") {
        double R = 6 * B;
        for (int k = 0; k <= 16; ++k) {
            double t = -1.1 + 2.2 * k / 16.0;
            pt(R * std::sin(t), R * (1 - std::cos(t)));
        }
    } else {
        double R = 5 * B;
        for (int k = 0; k < 24; ++k) pt(R * std::cos(2 * M_PI * k / 24), R * std::sin(2 * M_PI * k / 24));
        loop = true;
        count = 5;
    }
    return pts;
}

void write_scene(const fs::path& scene, const std::string& name, const std::string& sh, int frames, double scale,
                 int count, const std::string& pts, double speed, bool loop) {
    std::ofstream f(scene);
    f << "version = 1\n[scene]\nname = \"" << name << "_" << sh << "\"\nframes = " << frames
      << "\nfps = 24\nseed = 5\n\n[[template]]\nname = \"" << name
      << "\"\nsource = \"turned.obj\"\nkind = \"dynamic\"\nscale = [" << scale << ", " << scale
      << "]\n\n[[path]]\ntemplate = \"" << name << "\"\ncount = " << count << "\npoints = [" << pts
      << "]\nspeed = " << speed << "\nloop = " << (loop ? "true" : "false") << "\n";
    f.close();
}

// BL_QUALITY_DEBUG: the frames that pop, with the clock and arclength around them.
void debug_pops(const Plan& plan, const std::vector<std::vector<float>>& pop_tracks, int frames) {
    if (std::getenv("BL_QUALITY_DEBUG"))
        for (size_t i = 0; i < pop_tracks.size(); ++i)
            for (int t = 0; t < frames; ++t)
                if (pop_tracks[i][size_t(t)] > 1.8f)
                    std::fprintf(stderr, "pop instance %zu t %d ratio %.2f clock %.2f %.2f %.2f s %.3f %.3f %.3f\n", i,
                                 t, pop_tracks[i][size_t(t)], plan.instances[i].clock[size_t(std::max(0, t - 1))],
                                 plan.instances[i].clock[size_t(t)],
                                 plan.instances[i].clock[size_t(std::min(frames - 1, t + 1))],
                                 plan.instances[i].arclength[size_t(std::max(0, t - 1))],
                                 plan.instances[i].arclength[size_t(t)],
                                 plan.instances[i].arclength[size_t(std::min(frames - 1, t + 1))]);
}

// BL_QUALITY_DEBUG: each instance's arclength and pieces.
void debug_walks(const Plan& plan, int frames, double scale) {
    if (std::getenv("BL_QUALITY_DEBUG"))
        for (size_t i = 0; i < plan.instances.size(); ++i) {
            std::fprintf(stderr, "instance %zu s:", i);
            for (int t = 0; t < frames; t += 8)
                std::fprintf(stderr, " %.1f", plan.instances[i].arclength[size_t(t)] * scale);
            std::fprintf(stderr, "\n");
        }
    if (std::getenv("BL_QUALITY_DEBUG"))
        for (size_t i = 0; i < plan.instances.size(); ++i)
            for (size_t gi = 0; gi < plan.instances[i].groups.size(); ++gi) {
                std::fprintf(stderr, "pieces %zu g%zu:", i, gi);
                for (const Piece& p : plan.instances[i].groups[gi].pieces)
                    std::fprintf(stderr, " [%d+%d @%d b%d]", p.src_start, p.length, p.out_start, p.blend);
                std::fprintf(stderr, "\n");
            }
}

// Longest run of output frames two instances show the same source frame (group 0).
int lockstep_run(const Plan& plan, int frames) {
    int overlap_run = 0;
    std::vector<std::vector<int>> shown(plan.instances.size(), std::vector<int>(size_t(frames), -1));
    for (size_t i = 0; i < plan.instances.size(); ++i) {
        const InstancePlan& ip = plan.instances[i];
        int wf = 0;
        for (const Piece& p : ip.groups[0].pieces) wf = std::max(wf, p.out_start + p.length);
        std::vector<int32_t> walk(size_t(wf), 0);
        for (const Piece& p : ip.groups[0].pieces)
            for (int k = 0; k < p.length; ++k) walk[size_t(p.out_start + k)] = p.src_start + k;
        for (int t = 0; t < frames; ++t) {
            float u = ip.clock.empty() ? float(t) : ip.clock[size_t(t)];
            shown[i][size_t(t)] = walk[size_t(std::clamp(int(std::lround(u)), 0, wf - 1))];
        }
    }
    for (size_t i = 0; i < shown.size(); ++i)
        for (size_t j = i + 1; j < shown.size(); ++j) {
            int run_len = 0;
            for (int t = 0; t < frames; ++t) {
                run_len = shown[i][size_t(t)] == shown[j][size_t(t)] ? run_len + 1 : 0;
                overlap_run = std::max(overlap_run, run_len);
            }
        }
    return overlap_run;
}

// Prints a cross-check of the sliding metric from the world positions; returns
// the pair-frames whose footprints (world vertices boxed in the heading frame) overlap.
int world_checks(const PreparedScene& ps, const PlanEvaluator& eval, const Plan& plan, const MeshAnimation& a,
                 int frames, bool flyer, double scale, const std::string& name, const std::string& sh) {
    const auto b = a.bounds();
    int overlaps = 0;
    // Footprints: each instance's world vertices boxed in its heading frame.
    int N = a.num_vertices;
    std::vector<float> xyz(size_t(N) * 3);
    // Cross-check of the sliding metric straight from the world positions.
    double wsum = 0, wn = 0;
    std::vector<float> prev_xyz(size_t(N) * 3);
    for (size_t i = 0; i < plan.instances.size() && !flyer; ++i) {
        const double s = ps.instances[i].scale;
        const double top = (ps.motions[0].gait.ground + 0.02 * (b[1][1] - b[0][1])) * s;
        for (int t = 0; t < frames; ++t) {
            instance_world_positions(ps, eval, int(i), float(t), xyz.data());
            if (t > 0)
                for (int v = 0; v < N; ++v)
                    if (xyz[size_t(v) * 3 + 1] <= top && prev_xyz[size_t(v) * 3 + 1] <= top) {
                        wsum += std::hypot(xyz[size_t(v) * 3] - prev_xyz[size_t(v) * 3],
                                           xyz[size_t(v) * 3 + 2] - prev_xyz[size_t(v) * 3 + 2]) *
                                24.0;
                        wn += 1;
                    }
            prev_xyz = xyz;
        }
    }
    if (wn > 0)
        std::fprintf(stderr, "%s %s world check: %.0f contacts, sliding %.3f m/s\n", name.c_str(), sh.c_str(), wn,
                     wsum / wn);
    for (int t = 0; t < frames; ++t) {
        std::vector<GroundBox> boxes;
        for (size_t i = 0; i < plan.instances.size(); ++i) {
            instance_world_positions(ps, eval, int(i), float(t), xyz.data());
            const RootPose& rp = plan.instances[i].root_path[size_t(t)];
            double h = rp.heading + (ps.motions[0].gait.heading);
            GroundBox bx;
            bx.u = {std::cos(h), -std::sin(h)};
            bx.v = {-bx.u[1], bx.u[0]};
            double lo_u = 1e30, hi_u = -1e30, lo_v = 1e30, hi_v = -1e30;
            for (int v = 0; v < N; ++v) {
                double x = xyz[size_t(v) * 3], z = xyz[size_t(v) * 3 + 2];
                double pu = x * bx.u[0] + z * bx.u[1], pv = x * bx.v[0] + z * bx.v[1];
                lo_u = std::min(lo_u, pu);
                hi_u = std::max(hi_u, pu);
                lo_v = std::min(lo_v, pv);
                hi_v = std::max(hi_v, pv);
            }
            double cu = 0.5 * (lo_u + hi_u), cv = 0.5 * (lo_v + hi_v);
            bx.center = {cu * bx.u[0] + cv * bx.v[0], cu * bx.u[1] + cv * bx.v[1]};
            bx.hu = 0.5 * (hi_u - lo_u);
            bx.hv = 0.5 * (hi_v - lo_v);
            boxes.push_back(bx);
        }
        for (size_t i = 0; i < boxes.size(); ++i)
            for (size_t j = i + 1; j < boxes.size(); ++j) {
                bool o = boxes_overlap(boxes[i], boxes[j]);
                overlaps += o;
                if (o && std::getenv("BL_QUALITY_DEBUG"))
                    std::fprintf(stderr, "overlap t %d: %zu (%.2f %.2f) %zu (%.2f %.2f) s %.2f %.2f\n", t, i,
                                 boxes[i].center[0], boxes[i].center[1], j, boxes[j].center[0], boxes[j].center[1],
                                 plan.instances[i].arclength[size_t(t)] * scale,
                                 plan.instances[j].arclength[size_t(t)] * scale);
            }
    }
    return overlaps;
}

// The table on stdout; whether every row meets the targets.
bool print_table(const std::vector<Row>& rows) {
    std::printf(
        "| clip | path | kind | instances | heading error (deg) | foot sliding (m/s) | body speed (m/s) | "
        "sliding / speed | max_overlap_run | footprint overlaps | pop ratio |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    bool all_ok = true;
    for (const Row& r : rows) {
        if (!r.note.empty()) {
            std::printf("| %s | — | error | | | | | | | | %s |\n", r.clip.c_str(), r.note.c_str());
            all_ok = false;
            continue;
        }
        bool ok = r.heading_err <= 10 && (r.flyer || (r.slide_ratio >= 0 && r.slide_ratio <= 0.2)) &&
                  r.overlap_run < 100 && r.overlaps == 0 && r.pop <= 2.0;
        all_ok &= ok;
        std::printf("| %s | %s | %s | %d | %.1f | %s | %s | %s | %d | %d | %.2f |\n", r.clip.c_str(), r.shape.c_str(),
                    r.flyer ? "flyer (no contact)" : "walker", r.instances, r.heading_err,
                    r.slide >= 0 ? fmt(r.slide, 3).c_str() : "null", r.slide >= 0 ? fmt(r.speed, 3).c_str() : "—",
                    r.slide_ratio >= 0 ? fmt(r.slide_ratio, 3).c_str() : "null", r.overlap_run, r.overlaps, r.pop);
    }
    std::printf(
        "\nTargets: heading error <= 10 deg; walkers' sliding / speed <= 0.2; max_overlap_run < 100; no "
        "footprint overlaps; pop ratio <= 2.0. %s\n",
        all_ok ? "Every row meets them." : "NOT every row meets them.");
    return all_ok;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: backlot-quality-walkers DATA_DIR WORK_DIR [--frames N] [--only NAME]\n");
        return 64;
    }
    fs::path data = argv[1], work = argv[2];
    int frames = 120;
    std::string only;
    double ref_x = 0, ref_z = 1;
    for (int i = 3; i + 1 < argc; i += 2) {
        std::string k = argv[i];
        if (k == "--frames")
            frames = std::max(24, std::atoi(argv[i + 1]));
        else if (k == "--only")
            only = argv[i + 1];
        else if (k == "--reference-forward")
            std::sscanf(argv[i + 1], "%lf,%lf", &ref_x, &ref_z);
        else {
            std::fprintf(stderr, "backlot-quality-walkers: unknown option %s\n", k.c_str());
            return 64;
        }
    }
    std::vector<Clip> clips = find_clips(data);
    if (clips.empty()) {
        std::fprintf(stderr, "backlot-quality-walkers: %s: no clips\n", data.string().c_str());
        return 66;
    }
    fs::create_directories(work);
    std::vector<Row> rows;
    for (const Clip& clip : clips) {
        if (!only.empty() && clip.name != only) continue;
        try {
            MeshAnimation a = load_source(clip.source);
            // A seeded arbitrary turn per clip: facing any direction.
            double angle = double(Hasher().add(clip.name).digest() % 3600) / 10.0 * M_PI / 180.0;
            turn(a, angle);
            fs::path dir = work / clip.name;
            fs::create_directories(dir);
            write_obj_pc2((dir / "turned").string(), a);
            Gait g = estimate_gait(a);
            // Truth: the reference forward, turned with the clip.
            double tx = std::cos(angle) * ref_x + std::sin(angle) * ref_z;
            double tz = -std::sin(angle) * ref_x + std::cos(angle) * ref_z;
            double true_h = std::atan2(-tz, tx);
            double herr = wrap_deg(g.heading - true_h);
            auto b = a.bounds();
            double diag = std::hypot(b[1][0] - b[0][0], b[1][2] - b[0][2]);
            double scale = 1.5 / std::max(1e-9, diag);  // a body about 1.5 m across
            double B = std::max(g.length(), g.width()) * scale;
            bool flyer = !g.contact;
            double v0 = g.natural_speed * scale;
            for (const char* shape : {"straight", "curved", "loop"}) {
                std::string sh = shape;
                int count = 4;
                bool loop = false;
                const std::string pts = path_points(sh, B, flyer, count, loop);
                double speed = flyer ? 1.5 * B : v0 * (sh == "straight" ? 1.25 : sh == "curved" ? 0.8 : 1.0);
                fs::path scene = dir / (sh + ".toml");
                write_scene(scene, clip.name, sh, frames, scale, count, pts, speed, loop);
                PipelineOptions po;
                po.out_dir = dir / ("out_" + sh);
                auto ps = prepare_scene(scene, po);
                SynthesisRun run = synthesize_scene(*ps, false);
                const Plan& plan = run.plan;
                std::vector<std::vector<float>> pop_tracks;
                PlanMetrics m = compute_metrics(ps->motions, ps->requests, plan, 64, &pop_tracks);
                debug_pops(plan, pop_tracks, frames);
                Row r;
                r.clip = clip.name;
                r.shape = sh;
                r.flyer = flyer;
                r.heading_err = herr;
                r.instances = int(plan.instances.size());
                r.pop = m.pop_ratio;
                if (m.foot_contacts > 0) {
                    r.slide = m.foot_sliding_mps;
                    r.speed = m.body_speed_mps;
                    r.slide_ratio = m.foot_sliding_ratio;
                }
                debug_walks(plan, frames, scale);
                // Lock-step: longest run of output frames two instances show the same source frame (group 0).
                PlanEvaluator eval(ps->motions, plan);
                r.overlap_run = lockstep_run(plan, frames);
                r.overlaps = world_checks(*ps, eval, plan, a, frames, flyer, scale, clip.name, sh);
                rows.push_back(r);
                std::fprintf(stderr, "%s %s done: contacts %lld speed %.3f\n", clip.name.c_str(), sh.c_str(),
                             (long long)m.foot_contacts, m.body_speed_mps);
            }
        } catch (const Error& e) {
            std::fprintf(stderr, "%s: %s\n", clip.name.c_str(), e.what());
            Row r;
            r.clip = clip.name;
            r.note = e.what();
            rows.push_back(r);
        }
    }
    return print_table(rows) ? 0 : 1;
}
