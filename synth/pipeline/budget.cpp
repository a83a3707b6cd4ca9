#include "pipeline/budget.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "base/error.h"
#include "base/log.h"
#include "base/parallel.h"
#include "sample/samples.h"
#include "scene/placement.h"
#include "synthesis/synthesis.h"

namespace synth {
namespace {

// Bytes of the structures the estimate models (measured on this code base's
// containers; approximate by design).
constexpr double FILM_BYTES_PER_PIXEL = 192;     // 28 float channels + Cryptomatte ranks + EXR encode buffers
constexpr double BYTES_PER_VERTEX = 48;          // open, close and next positions + normals (float3 each)
constexpr double BYTES_PER_TRIANGLE = 76;        // indices + BVH nodes and primitive references
constexpr double BYTES_PER_INSTANCE_FRAME = 16;  // target arrow (float3) + walk entry per output frame
constexpr double BYTES_PER_ROOT_POSE = 12;       // dynamic instances: RootPose per frame (request and plan)
constexpr double BYTES_PER_FORCE_FRAME = 24;     // the field's arrows per frame (double3)

std::string gb(double bytes) { return str_cat(std::round(bytes / 1e8) / 10, " GB"); }
std::string sci(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
}

/// Size of a template from its parameters alone (samples), or nothing (files).
TemplateSize unloaded_size(const TemplateDesc& t) {
    TemplateSize s;
    if (!t.source.is_sample()) return s;
    try {
        auto [v, f] = sample_default_size(t.source.sample);
        s.vertices = t.source.vertices > 0 ? t.source.vertices : v;
        s.frames = t.source.frames > 0 ? t.source.frames : f;
        s.triangles = 2 * s.vertices;  // closed and grid meshes have about two triangles per vertex
    } catch (const Error&) {
        // an unknown sample is reported when it is loaded
    }
    return s;
}

}  // namespace

double memory_cap_bytes(const SceneDesc& scene) {
    if (scene.render.max_memory_gb > 0) return scene.render.max_memory_gb * 1e9;
    long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? double(pages) * double(page) : 16e9;
}

BudgetEstimate estimate_budget(const SceneDesc& d, const std::vector<TemplateSize>& loaded, const RenderOverrides& o) {
    BudgetEstimate e;
    e.templates_known = loaded.size() == d.templates.size();
    std::vector<TemplateSize> sizes(d.templates.size());
    for (size_t i = 0; i < d.templates.size(); ++i)
        sizes[i] = e.templates_known ? loaded[i] : unloaded_size(d.templates[i]);

    const double frames = d.frames;
    double stationary = 0, dynamic = 0;
    auto add_instances = [&](int template_index, double count) {
        e.instances += int64_t(count);
        if (template_index < 0 || size_t(template_index) >= sizes.size()) return;
        const TemplateSize& s = sizes[size_t(template_index)];
        e.geometry_bytes += count * (double(s.vertices) * BYTES_PER_VERTEX + double(s.triangles) * BYTES_PER_TRIANGLE);
    };
    for (const auto& r : d.regions) {
        add_instances(r.template_index, r.count);
        stationary += r.count;
    }
    for (const auto& p : d.paths) {
        add_instances(p.template_index, p.count);
        dynamic += p.count;
    }
    e.synthesis_bytes = (stationary + dynamic) * frames * BYTES_PER_INSTANCE_FRAME +
                        dynamic * frames * 2 * BYTES_PER_ROOT_POSE +
                        double(d.forces.size()) * frames * BYTES_PER_FORCE_FRAME;
    // Each worker's exact search of the longest clip.
    int64_t longest = 0;
    for (const auto& s : sizes) longest = std::max(longest, s.frames);
    e.synthesis_bytes +=
        double(thread_count()) * search_scratch_bytes(int(std::min<int64_t>(longest, INT32_MAX)), d.frames);
    for (const auto& s : sizes) {
        const double f = double(s.frames);
        // Two copies of the clip (source and root-free frames) and three frames² matrices.
        e.analysis_bytes += 2 * f * double(s.vertices) * 12 + 3 * f * f * 8;
    }
    const double width = o.width ? o.width : d.render.width, height = o.height ? o.height : d.render.height;
    const double spp = o.spp ? o.spp : d.render.spp;
    e.frames = o.frames ? o.frames : d.frames;
    e.film_bytes = width * height * FILM_BYTES_PER_PIXEL;
    e.paths = width * height * spp * double(e.frames);
    e.rays = e.paths * 2 * d.render.max_depth;
    return e;
}

void enforce_budget(const SceneDesc& d, const BudgetEstimate& e, bool force, bool check_rays) {
    const double cap = memory_cap_bytes(d);
    const std::string cap_source =
        d.render.max_memory_gb > 0 ? "[render] max_memory_gb" : "this machine's memory; set [render] max_memory_gb";
    std::string problem;
    if (e.bytes() > cap) {
        problem = str_cat("needs an estimated ", gb(e.bytes()), " of memory (synthesis ", gb(e.synthesis_bytes),
                          ", analysis ", gb(e.analysis_bytes), ", geometry of ", e.instances, " instances ",
                          gb(e.geometry_bytes), ", film ", gb(e.film_bytes), "), over the cap of ", gb(cap), " (",
                          cap_source, ")");
    }
    if (check_rays && e.rays > d.render.max_rays) {
        if (!problem.empty()) problem += "; it also ";
        problem +=
            str_cat("needs up to ", sci(e.rays), " rays (", sci(e.paths), " camera paths over ", e.frames, " frames x ",
                    2 * d.render.max_depth, "), over the cap of ", sci(d.render.max_rays), " ([render] max_rays)");
    }
    if (problem.empty()) return;
    FileLoc loc = d.render.loc.file.empty() ? FileLoc{d.file.string()} : d.render.loc;
    if (force) {
        warn(loc.str(), ": scene ", problem, "; going on (--force)");
        return;
    }
    fail(Exit::data, loc, "scene ", problem, "; raise the cap or pass --force");
}

void check_world_extent(const SceneDesc& d, const std::vector<float>& radius, const std::vector<Instance>& instances) {
    std::vector<double> path_reach(d.paths.size(), 0.0);
    for (size_t p = 0; p < d.paths.size(); ++p)
        for (const auto& q : d.paths[p].points) path_reach[p] = std::max(path_reach[p], std::hypot(q[0], q[1]));
    for (const Instance& inst : instances) {
        if (inst.template_index < 0 || size_t(inst.template_index) >= radius.size()) continue;
        double centre = std::hypot(inst.position[0], inst.position[2]);
        if (inst.path_index >= 0 && size_t(inst.path_index) < path_reach.size())
            centre = std::max(centre, path_reach[size_t(inst.path_index)]);
        const double reach = centre + inst.scale * double(radius[size_t(inst.template_index)]);
        if (std::isfinite(reach) && reach <= MAX_WORLD_COORD) continue;
        const TemplateDesc& t = d.templates[size_t(inst.template_index)];
        std::string owner = inst.region_index >= 0 ? str_cat("region[", inst.region_index, "]")
                                                   : str_cat("path[", inst.path_index, "]");
        FileLoc loc = inst.region_index >= 0 && size_t(inst.region_index) < d.regions.size()
                          ? d.regions[size_t(inst.region_index)].loc
                      : inst.path_index >= 0 && size_t(inst.path_index) < d.paths.size()
                          ? d.paths[size_t(inst.path_index)].loc
                          : t.source_loc;
        fail(Exit::data, loc, owner, ": an instance of template \"", t.name, "\" at scale ", sci(inst.scale),
             " reaches ", sci(reach), " m from the origin (its source \"", t.source.text, "\" extends ",
             sci(radius[size_t(inst.template_index)]), " m), beyond the ", sci(MAX_WORLD_COORD),
             " m the renderer traces exactly; lower \"", owner, ".scale\" or the source's size");
    }
}

}  // namespace synth
