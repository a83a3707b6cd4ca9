#include "analysis/analysis.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "base/enum_names.h"
#include "base/file_util.h"
#include "base/hash.h"
#include "base/log.h"

namespace synth {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void resolve_metadata(const MeshAnimation& anim, const AnalysisOptions& opt, bool loops, Analysis& a) {
    const std::string& name = anim.source_name;
    if (!opt.metadata_keys.empty()) {
        a.metadata = interpolate_metadata_keys(opt.metadata_keys, anim.num_frames);
        a.metadata_origin = MetadataOrigin::keys;
        if (anim.has_metadata()) info(name, ": annotation keys replace the source's metadata");
        return;
    }
    if (anim.has_metadata()) {
        a.metadata = anim.metadata;
        a.metadata_origin = MetadataOrigin::source;
        return;
    }
    if (opt.kind == ObjectKind::dynamic) {
        // A travelling root does not come back at the loop seam: no wrap there.
        a.metadata = estimate_root_metadata(anim, loops && !a.root_motion_removed);
        if (!a.metadata.empty()) {
            a.metadata_origin = MetadataOrigin::estimated;
            info(name, ": metadata estimated from the root's ground-plane velocity");
            return;
        }
        warn(name, ": no metadata and the root never moves; metadata left empty");
        return;
    }
    warn(name, ": no metadata (no sidecar, no annotation keys", opt.kind == ObjectKind::unknown ? ", kind unknown" : "",
         "); metadata left empty, constraints will not steer this template");
}

void report_empty_layers(const MeshAnimation& anim, const Analysis& a) {
    for (size_t g = 0; g < a.layers.size(); ++g)
        if (a.layers[g].empty())
            warn(anim.source_name, ": layer ", g, " (", a.group_sizes()[g],
                 " vertices) is empty: no frame can be played forever (the clip does not loop and no "
                 "transition under the threshold leads back); raise --threshold");
    if (a.whole.empty())
        warn(anim.source_name,
             ": the whole-mesh graph is empty: the clip does not loop and no transition "
             "under the threshold leads back");
    // A moving layer that keeps a sliver of the clip will loop those few frames.
    for (size_t g = 0; g < a.layers.size(); ++g) {
        const MotionGraph& l = a.layers[g];
        if (!l.empty() && l.frame_step_cost > 0 && l.stats.nodes < l.num_frames / 4)
            warn(anim.source_name, ": layer ", g, " keeps only ", l.stats.nodes, " of ", l.num_frames,
                 " frames (threshold ", l.threshold_used,
                 "x the frame step): the clip has few frames that "
                 "look alike; output will repeat them. A longer or looping source helps.");
    }
}

Analysis compute(const MeshAnimation& anim, const AnalysisOptions& opt) {
    Analysis a;
    a.source_hash = anim.content_hash();
    a.num_vertices = anim.num_vertices;
    a.num_frames = anim.num_frames;

    // Graph rules first: the segmentation prices its groupings with them.
    auto t1 = Clock::now();
    GraphOptions gopt = opt.graph;
    if (!gopt.remove_root_motion)
        gopt.remove_root_motion = opt.kind == ObjectKind::dynamic || (opt.kind == ObjectKind::unknown && travels(anim));
    if (gopt.remove_root_motion && opt.kind == ObjectKind::unknown)
        info(anim.source_name,
             ": the centroid travels; motion graphs compare frames in place (root path and turn out)");
    a.root_motion_removed = gopt.remove_root_motion;
    if (a.root_motion_removed) {
        a.root = compute_root_motion(anim);
        gopt.in_place = &a.root.in_place;
    }
    a.loops = gopt.loop == LoopMode::detect ? detect_loop(anim, 4.0f, gopt.remove_root_motion, gopt.in_place)
                                            : gopt.loop == LoopMode::loop;
    gopt.loop = a.loops ? LoopMode::loop : LoopMode::clamp;
    double graph_setup = since(t1);

    auto t0 = Clock::now();
    SegmentOptions sopt = opt.segment;
    sopt.graph = gopt;
    a.seg = segment_animation(anim, sopt);
    a.seconds.segmentation = since(t0);
    if (a.seg.group_of_vertex.size() != size_t(anim.num_vertices) || a.seg.num_groups < 1)
        fail(Exit::internal, FileLoc{anim.source_name}, "segmentation returned ", a.seg.group_of_vertex.size(),
             " group ids and ", a.seg.num_groups, " groups for ", anim.num_vertices, " vertices");

    t1 = Clock::now();
    resolve_metadata(anim, opt, a.loops, a);
    a.seconds.metadata = since(t1) + graph_setup;

    auto t2 = Clock::now();
    a.layers = build_layers(anim, a.seg.group_of_vertex, a.seg.num_groups, gopt, &a.whole);
    a.seconds.graphs = since(t2);
    return a;
}

}  // namespace

bool travels(const MeshAnimation& anim) {
    const int nf = anim.num_frames, nv = anim.num_vertices;
    if (nf < 2 || nv == 0) return false;
    auto centroid = [&](int f) {
        double x = 0, z = 0;
        const float* p = anim.frame(f);
        for (int v = 0; v < nv; ++v) x += p[size_t(v) * 3], z += p[size_t(v) * 3 + 2];
        return std::array<double, 2>{x / nv, z / nv};
    };
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    const float* p0 = anim.frame(0);
    for (int v = 0; v < nv; ++v)
        for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], p0[v * 3 + c]), hi[c] = std::max(hi[c], p0[v * 3 + c]);
    double diag = std::sqrt(double(hi[0] - lo[0]) * (hi[0] - lo[0]) + double(hi[1] - lo[1]) * (hi[1] - lo[1]) +
                            double(hi[2] - lo[2]) * (hi[2] - lo[2]));
    auto c0 = centroid(0);
    double far = 0;
    for (int f = 1; f < nf; ++f) {
        auto c = centroid(f);
        far = std::max(far, std::hypot(c[0] - c0[0], c[1] - c0[1]));
    }
    return far > 0.25 * diag;
}

std::vector<int> Analysis::group_sizes() const {
    std::vector<int> n(std::max(0, seg.num_groups), 0);
    for (int32_t g : seg.group_of_vertex)
        if (g >= 0 && g < seg.num_groups) ++n[g];
    return n;
}

std::string analysis_key(const MeshAnimation& anim, const AnalysisOptions& o) {
    Hasher h;
    h.add("backlot-analysis-v4");
    h.add(anim.content_hash());
    const SegmentOptions& s = o.segment;
    h.add_pod(s.concave_exponent).add_pod(s.samples_per_frame).add_pod(s.max_frames).add_pod(s.alpha);
    h.add_pod(s.groups).add_pod(s.seed);
    h.add_pod(s.levels_per_sample).add_pod(s.max_sample_segments).add_pod(s.cut_threshold);
    h.add_pod(s.max_segments).add_pod(s.max_motion_frames);
    h.add_pod(int(s.rule)).add_pod(s.min_group_fraction).add_pod(s.min_group_vertices).add_pod(s.max_groups);
    h.add_pod(s.min_split_distance).add_pod(s.motion_split_fraction);
    const GraphOptions& g = o.graph;
    h.add_pod(g.window).add_pod(g.position_weight).add_pod(g.velocity_weight).add_pod(g.threshold);
    h.add_pod(g.min_coverage).add_pod(g.max_threshold);
    h.add_pod(g.blend_max_fraction).add_pod(int(g.loop)).add_pod(g.remove_root_motion);
    h.add_pod(int(o.kind));
    // Rules that change the result for the same inputs: 1 = clips swaying in place keep one fixed root.
    h.add_pod(uint32_t(1));
    h.add_pod(uint64_t(o.metadata_keys.size()));
    for (const auto& k : o.metadata_keys) h.add_pod(k.frame).add_pod(k.arrow);
    return h.hex();
}

Analysis analyze(const MeshAnimation& anim, const AnalysisOptions& options, const std::filesystem::path& cache_file) {
    auto t0 = Clock::now();
    check_graph_frames(anim);  // before any work: the graphs are frames² in memory
    check_graph_memory(anim, options.segment.groups > 0 ? options.segment.groups : options.segment.max_groups);
    std::string key;
    CacheStatus status = CacheStatus::off;
    if (!cache_file.empty()) {
        key = analysis_key(anim, options);
        status = CacheStatus::miss;
        std::error_code ec;
        if (std::filesystem::exists(cache_file, ec)) {
            Analysis cached;
            std::string why;
            bool stale = false;
            bool ok = false;
            try {
                ok = decode_analysis(read_file_text(cache_file), key, cached, why, stale);
            } catch (const Error& e) {
                why = e.what();
            }
            if (ok) {
                if (!cached.root.empty()) cached.root = root_motion_from_track(anim, std::move(cached.root.track));
                cached.cache = CacheStatus::hit;
                cached.seconds = {};
                cached.seconds.cache = cached.seconds.total = since(t0);
                report_empty_layers(anim, cached);
                return cached;
            }
            warn(cache_file.string(), ": ", stale ? "stale" : "corrupt", " analysis cache (", why, "); rebuilding");
            status = CacheStatus::rebuilt;
        }
    }
    Analysis a = compute(anim, options);
    a.cache = status;
    if (!cache_file.empty()) {
        auto tc = Clock::now();
        // A cache that cannot be written costs time later, not correctness now.
        try {
            write_file_atomic(cache_file, encode_analysis(a, key));
        } catch (const Error& e) {
            warn("cannot write the analysis cache: ", e.describe());
        }
        a.seconds.cache = since(tc);
    }
    report_empty_layers(anim, a);
    a.seconds.total = since(t0);
    return a;
}

// The names analyze --json and the cache report, in enumerator order.
constexpr std::array CACHE_STATUS_NAMES = {"off", "miss", "hit", "rebuilt"};
static_assert(CACHE_STATUS_NAMES.size() == enum_count(CacheStatus::rebuilt));
constexpr std::array METADATA_ORIGIN_NAMES = {"none", "source", "keys", "estimated"};
static_assert(METADATA_ORIGIN_NAMES.size() == enum_count(MetadataOrigin::estimated));
constexpr std::array OBJECT_KIND_NAMES = {"unknown", "stationary", "dynamic"};
static_assert(OBJECT_KIND_NAMES.size() == enum_count(ObjectKind::dynamic));

const char* to_string(CacheStatus s) { return enum_entry(CACHE_STATUS_NAMES, s); }
const char* to_string(MetadataOrigin m) { return enum_entry(METADATA_ORIGIN_NAMES, m); }
const char* to_string(ObjectKind k) { return enum_entry(OBJECT_KIND_NAMES, k); }

}  // namespace synth
