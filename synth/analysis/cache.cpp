// Analysis cache file, little-endian:
//   char[8] "BLANLYS1", uint32 version, uint32 0, uint64 key,
//   uint64 payload bytes, uint64 hash_bytes(payload), payload.
// The payload is the Analysis field by field (vectors as uint64 count + items).
// Any mismatch (size, checksum, version, key) makes the file unusable and it is
// rebuilt; a valid file is trusted.
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "analysis/analysis.h"
#include "base/binary_io.h"
#include "base/error.h"
#include "base/hash.h"

namespace synth {
namespace {

constexpr char MAGIC[8] = {'B', 'L', 'A', 'N', 'L', 'Y', 'S', '1'};
// 6: segmentation keeps both S choices and the per-S evidence. 7: the root track (RootMotion).
constexpr uint32_t VERSION = 7;
constexpr size_t HEADER = 8 + 4 + 4 + 8 + 8 + 8;

using Writer = BinaryWriter;
using Reader = BinaryReader;
using Truncated = BinaryTruncated;

// Each record's fields in file order, for the writer and the reader alike
// (put_fields, get_fields); the reader checks them once read.
constexpr auto graph_fields = [](auto& g, auto&& f) {
    f(g.num_frames, g.loops, g.window, g.cost, g.frame_step_cost, g.threshold_used, g.transitions,
      g.candidate_transitions, g.alive);
};
// Segmentation up to its rule, and from there to its evidence.
constexpr auto segmentation_fields = [](auto& s, auto&& f) {
    f(s.segment_of_vertex, s.num_segments, s.group_of_vertex, s.num_groups, s.group_of_segment, s.edges,
      s.edge_partition, s.boundary_edges, s.frames_used, s.num_samples, s.max_motion_difference, s.transitions_groups,
      s.alpha_groups);
};
constexpr auto choice_fields = [](auto& s, auto&& f) { f(s.groups_given, s.min_group_size, s.has_static_group); };
constexpr auto evidence_fields = [](auto& e, auto&& f) {
    f(e.groups, e.sizes, e.transitions, e.new_transitions, e.parent_transitions, e.split_distance, e.closest, e.pays);
};

void put_graph(Writer& w, const MotionGraph& g) {
    w.put_fields(g, graph_fields);
    w.list(g.out_edges, [&](const std::vector<int>& e) { w.vec(e); });
    w.pod(g.stats);
}

MotionGraph get_graph(Reader& r) {
    MotionGraph g;
    r.get_fields(g, graph_fields);
    if (g.num_frames < 0) throw Truncated();
    const uint64_t nf = uint64_t(g.num_frames);
    r.list(g.out_edges, nf, [&](std::vector<int>& e) { e = r.vec<int>(); });
    if (g.out_edges.size() != nf) throw Truncated();
    g.stats = r.pod<GraphStats>();
    // Cheap consistency checks: a valid checksum makes these hold unless a bug wrote the file.
    if (g.cost.size() != nf * nf || g.alive.size() != nf) throw Truncated();
    for (const auto& t : g.transitions)
        if (t.from < 0 || t.to < 0 || uint64_t(t.from) >= nf || uint64_t(t.to) >= nf) throw Truncated();
    for (const auto& e : g.out_edges)
        for (int s : e)
            if (s < 0 || uint64_t(s) >= nf) throw Truncated();
    return g;
}

}  // namespace

std::string encode_analysis(const Analysis& a, const std::string& key) {
    Writer w;
    w.put(a.source_hash, a.num_vertices, a.num_frames);
    const Segmentation& s = a.seg;
    w.put_fields(s, segmentation_fields);
    w.pod(int32_t(s.rule));
    w.put_fields(s, choice_fields);
    w.list(s.evidence, [&](const GroupEvidence& e) { w.put_fields(e, evidence_fields); });
    w.put(s.seconds, a.metadata);
    w.pod(int32_t(a.metadata_origin));
    w.put(a.loops, a.root_motion_removed, a.root.track);
    w.list(a.layers, [&](const MotionGraph& g) { put_graph(w, g); });
    put_graph(w, a.whole);
    const std::string& payload = w.bytes();

    Writer h;
    h.raw(MAGIC, 8);
    h.put(VERSION, uint32_t(0), uint64_t(std::stoull(key, nullptr, 16)), uint64_t(payload.size()),
          hash_bytes(payload.data(), payload.size()));
    return h.bytes() + payload;
}

bool decode_analysis(const std::string& bytes, const std::string& key, Analysis& out, std::string& why, bool& stale) {
    stale = false;
    if (bytes.size() < HEADER || std::memcmp(bytes.data(), MAGIC, 8) != 0) {
        why = "not an analysis cache (bad header)";
        return false;
    }
    Reader h(bytes.data() + 8, HEADER - 8);
    uint32_t version, zero;
    uint64_t file_key, size, sum;
    h.get(version, zero, file_key, size, sum);
    if (version != VERSION) {
        why = str_cat("cache format version ", version, ", expected ", VERSION);
        stale = true;
        return false;
    }
    if (size != bytes.size() - HEADER) {
        why = str_cat("payload is ", bytes.size() - HEADER, " bytes, header says ", size);
        return false;
    }
    if (hash_bytes(bytes.data() + HEADER, size) != sum) {
        why = "checksum mismatch";
        return false;
    }
    if (file_key != std::stoull(key, nullptr, 16)) {
        why = "made for another source or other parameters";
        stale = true;
        return false;
    }
    try {
        Reader r(bytes.data() + HEADER, size);
        Analysis a;
        r.get(a.source_hash, a.num_vertices, a.num_frames);
        Segmentation& s = a.seg;
        r.get_fields(s, segmentation_fields);
        const int32_t rule = r.pod<int32_t>();
        if (rule < 0 || rule > int32_t(GroupRule::alpha)) throw Truncated();
        s.rule = GroupRule(rule);
        r.get_fields(s, choice_fields);
        r.list(s.evidence, 4096, [&](GroupEvidence& e) { r.get_fields(e, evidence_fields); });
        r.get(s.seconds, a.metadata);
        const int32_t origin = r.pod<int32_t>();
        if (origin < 0 || origin > int32_t(MetadataOrigin::estimated)) throw Truncated();
        a.metadata_origin = MetadataOrigin(origin);
        // The rest of RootMotion follows from the track and the clip (analyze() fills it in).
        r.get(a.loops, a.root_motion_removed, a.root.track);
        if (!a.root.track.empty() && a.root.track.size() != size_t(a.num_frames)) throw Truncated();
        const uint64_t layers = uint64_t(std::max(0, s.num_groups));
        r.list(a.layers, layers, [&](MotionGraph& g) { g = get_graph(r); });
        if (a.layers.size() != layers) throw Truncated();
        a.whole = get_graph(r);
        if (!r.done() || s.group_of_vertex.size() != size_t(a.num_vertices)) throw Truncated();
        out = std::move(a);
        return true;
    } catch (const Truncated&) {
        why = "inconsistent payload";
        return false;
    }
}

}  // namespace synth
