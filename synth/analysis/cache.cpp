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

void put_graph(Writer& w, const MotionGraph& g) {
    w.pod(int32_t(g.num_frames));
    w.pod(uint8_t(g.loops));
    w.pod(int32_t(g.window));
    w.vec(g.cost);
    w.pod(g.frame_step_cost);
    w.pod(g.threshold_used);
    w.vec(g.transitions);
    w.pod(int32_t(g.candidate_transitions));
    w.vec(g.alive);
    w.pod(uint64_t(g.out_edges.size()));
    for (const auto& e : g.out_edges) w.vec(e);
    w.pod(g.stats);
}

MotionGraph get_graph(Reader& r) {
    MotionGraph g;
    g.num_frames = r.pod<int32_t>();
    g.loops = r.pod<uint8_t>() != 0;
    g.window = r.pod<int32_t>();
    g.cost = r.vec<float>();
    g.frame_step_cost = r.pod<float>();
    g.threshold_used = r.pod<float>();
    g.transitions = r.vec<Transition>();
    g.candidate_transitions = r.pod<int32_t>();
    g.alive = r.vec<uint8_t>();
    uint64_t n = r.pod<uint64_t>();
    if (n != uint64_t(std::max(0, g.num_frames))) throw Truncated();
    g.out_edges.resize(n);
    for (auto& e : g.out_edges) e = r.vec<int>();
    g.stats = r.pod<GraphStats>();
    // Cheap consistency checks: a valid checksum makes these hold unless a bug wrote the file.
    const size_t nf = size_t(g.num_frames);
    if (g.cost.size() != nf * nf || g.alive.size() != nf) throw Truncated();
    for (const auto& t : g.transitions)
        if (t.from < 0 || t.to < 0 || size_t(t.from) >= nf || size_t(t.to) >= nf) throw Truncated();
    for (const auto& e : g.out_edges)
        for (int s : e)
            if (s < 0 || size_t(s) >= nf) throw Truncated();
    return g;
}

}  // namespace

std::string encode_analysis(const Analysis& a, const std::string& key) {
    Writer w;
    w.str(a.source_hash);
    w.pod(int32_t(a.num_vertices));
    w.pod(int32_t(a.num_frames));
    const Segmentation& s = a.seg;
    w.vec(s.segment_of_vertex);
    w.pod(int32_t(s.num_segments));
    w.vec(s.group_of_vertex);
    w.pod(int32_t(s.num_groups));
    w.vec(s.group_of_segment);
    w.vec(s.edges);
    w.vec(s.edge_partition);
    w.vec(s.boundary_edges);
    w.pod(int32_t(s.frames_used));
    w.pod(int32_t(s.num_samples));
    w.pod(s.max_motion_difference);
    w.pod(int32_t(s.transitions_groups));
    w.pod(int32_t(s.alpha_groups));
    w.pod(int32_t(s.rule));
    w.pod(uint8_t(s.groups_given));
    w.pod(int32_t(s.min_group_size));
    w.pod(uint8_t(s.has_static_group));
    w.pod(uint64_t(s.evidence.size()));
    for (const auto& e : s.evidence) {
        w.pod(int32_t(e.groups));
        w.vec(e.sizes);
        w.pod(int32_t(e.transitions));
        w.pod(int32_t(e.new_transitions));
        w.pod(int32_t(e.parent_transitions));
        w.pod(e.split_distance);
        w.pod(e.closest);
        w.pod(uint8_t(e.pays));
    }
    w.pod(s.seconds);
    w.vec(a.metadata);
    w.pod(int32_t(a.metadata_origin));
    w.pod(uint8_t(a.loops));
    w.pod(uint8_t(a.root_motion_removed));
    w.vec(a.root.track);
    w.pod(uint64_t(a.layers.size()));
    for (const auto& g : a.layers) put_graph(w, g);
    put_graph(w, a.whole);
    const std::string& payload = w.bytes();

    Writer h;
    h.bytes().append(MAGIC, 8);
    h.pod(VERSION);
    h.pod(uint32_t(0));
    h.pod(uint64_t(std::stoull(key, nullptr, 16)));
    h.pod(uint64_t(payload.size()));
    h.pod(hash_bytes(payload.data(), payload.size()));
    return h.bytes() + payload;
}

bool decode_analysis(const std::string& bytes, const std::string& key, Analysis& out, std::string& why, bool& stale) {
    stale = false;
    if (bytes.size() < HEADER || std::memcmp(bytes.data(), MAGIC, 8) != 0) {
        why = "not an analysis cache (bad header)";
        return false;
    }
    Reader h(bytes.data() + 8, HEADER - 8);
    uint32_t version = h.pod<uint32_t>();
    h.pod<uint32_t>();
    uint64_t file_key = h.pod<uint64_t>(), size = h.pod<uint64_t>(), sum = h.pod<uint64_t>();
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
        a.source_hash = r.str();
        a.num_vertices = r.pod<int32_t>();
        a.num_frames = r.pod<int32_t>();
        Segmentation& s = a.seg;
        s.segment_of_vertex = r.vec<int32_t>();
        s.num_segments = r.pod<int32_t>();
        s.group_of_vertex = r.vec<int32_t>();
        s.num_groups = r.pod<int32_t>();
        s.group_of_segment = r.vec<int32_t>();
        s.edges = r.vec<std::array<int32_t, 2>>();
        s.edge_partition = r.vec<float>();
        s.boundary_edges = r.vec<std::array<int32_t, 2>>();
        s.frames_used = r.pod<int32_t>();
        s.num_samples = r.pod<int32_t>();
        s.max_motion_difference = r.pod<double>();
        s.transitions_groups = r.pod<int32_t>();
        s.alpha_groups = r.pod<int32_t>();
        int32_t rule = r.pod<int32_t>();
        if (rule < 0 || rule > int32_t(GroupRule::alpha)) throw Truncated();
        s.rule = GroupRule(rule);
        s.groups_given = r.pod<uint8_t>() != 0;
        s.min_group_size = r.pod<int32_t>();
        s.has_static_group = r.pod<uint8_t>() != 0;
        uint64_t nev = r.pod<uint64_t>();
        if (nev > 4096) throw Truncated();
        for (uint64_t i = 0; i < nev; ++i) {
            GroupEvidence e;
            e.groups = r.pod<int32_t>();
            e.sizes = r.vec<int>();
            e.transitions = r.pod<int32_t>();
            e.new_transitions = r.pod<int32_t>();
            e.parent_transitions = r.pod<int32_t>();
            e.split_distance = r.pod<float>();
            e.closest = r.pod<float>();
            e.pays = r.pod<uint8_t>() != 0;
            s.evidence.push_back(std::move(e));
        }
        s.seconds = r.pod<double>();
        a.metadata = r.vec<Vec3f>();
        int32_t origin = r.pod<int32_t>();
        if (origin < 0 || origin > int32_t(MetadataOrigin::estimated)) throw Truncated();
        a.metadata_origin = MetadataOrigin(origin);
        a.loops = r.pod<uint8_t>() != 0;
        a.root_motion_removed = r.pod<uint8_t>() != 0;
        // The rest of RootMotion follows from the track and the clip (analyze() fills it in).
        a.root.track = r.vec<RootPose>();
        if (!a.root.track.empty() && a.root.track.size() != size_t(a.num_frames)) throw Truncated();
        uint64_t layers = r.pod<uint64_t>();
        if (layers != uint64_t(std::max(0, s.num_groups))) throw Truncated();
        for (uint64_t i = 0; i < layers; ++i) a.layers.push_back(get_graph(r));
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
