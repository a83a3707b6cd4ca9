// Pipeline role: stage 1, per template: a MeshAnimation becomes vertex groups, metadata
// and motion graphs, cached next to the outputs, which synthesis walks.
// Motion analysis of one source animation (paper §4): segmentation into S
// vertex groups, per-frame metadata, one motion graph per group (the layers)
// plus the whole-mesh graph of the traditional baseline. The result is cached
// on disk, keyed by the source's content hash and every parameter.
//
// Synthesis consumes Analysis: layer g drives the vertices with
// seg.group_of_vertex == g; `whole` drives all vertices for the baseline.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/metadata.h"
#include "graph/motion_graph.h"
#include "io/mesh_anim.h"
#include "rootmotion/root_motion.h"
#include "segment/segmentation.h"

namespace synth {

/// What the object is: its metadata means a force (stationary: wind, flow) or
/// its own motion (dynamic: speed and heading, estimable from the root).
enum class ObjectKind { unknown, stationary, dynamic };

/// Where Analysis::metadata came from.
enum class MetadataOrigin { none, source, keys, estimated };

/// What happened with the cache file in this call.
enum class CacheStatus { off, miss, hit, rebuilt };

struct AnalysisOptions {
    SegmentOptions segment;
    GraphOptions graph;
    ObjectKind kind = ObjectKind::unknown;
    /// Annotation keys (e.g. from the scene file); when given they replace the
    /// source's own metadata.
    std::vector<MetadataKey> metadata_keys;
};

struct AnalysisSeconds {
    double segmentation = 0, metadata = 0, graphs = 0;
    double cache = 0;  ///< reading/writing the cache file
    double total = 0;  ///< this call, wall clock
};

struct Analysis {
    std::string source_hash;  ///< MeshAnimation::content_hash()
    int num_vertices = 0, num_frames = 0;
    Segmentation seg;
    /// F arrows (|a| <= 1) or empty; see metadata.h for the (τ, φ, θ) form.
    std::vector<Vec3f> metadata;
    MetadataOrigin metadata_origin = MetadataOrigin::none;
    bool loops = false;  ///< whether the clip loops (resolved once for all graphs)
    /// Whether the graphs compare frames in place, the root's ground-plane path
    /// and heading taken out as synthesis plays them (GraphOptions::remove_root_motion):
    /// set for dynamic objects, and for objects of unknown kind whose centroid
    /// travels (see travels()).
    bool root_motion_removed = false;
    /// With root_motion_removed: the root track, in-place frames, heading and
    /// speeds, computed here once for every later stage (else empty).
    RootMotion root;
    /// seg.num_groups layers; layer g covers the vertices of group g.
    std::vector<MotionGraph> layers;
    MotionGraph whole;
    /// Time spent in this call (a cache hit spends none on segmentation/graphs).
    AnalysisSeconds seconds;
    CacheStatus cache = CacheStatus::off;

    int num_groups() const { return seg.num_groups; }
    /// Vertices per group (S entries).
    std::vector<int> group_sizes() const;
};

/// Whether the centroid's ground-plane (x, z) path leaves frame 0's position by
/// more than a quarter of frame 0's bounding-box diagonal: a travelling character.
bool travels(const MeshAnimation& anim);

/// Cache key: a hash of the source's content hash, the cache format version
/// and every option (16 hex digits).
std::string analysis_key(const MeshAnimation& anim, const AnalysisOptions& options);

/// Analyse `anim`. With a non-empty `cache_file`, a valid cache with the same
/// key is loaded instead of recomputing; a missing one is written, a corrupt or
/// stale one is rebuilt (with a warning) and replaced atomically. Deterministic
/// for the same options at any thread count. Layers that end up empty (no frame
/// can be played forever) are reported with a warning.
Analysis analyze(const MeshAnimation& anim, const AnalysisOptions& options,
                 const std::filesystem::path& cache_file = {});

// ---- cache file (analysis/cache.cpp) ------------------------------------------

/// Serialise an analysis with its key (versioned, checksummed binary).
std::string encode_analysis(const Analysis& a, const std::string& key);
/// Parse a cache file's bytes. Returns false with `why` set when the bytes are
/// corrupt, of another version, or carry another key (`stale` set then).
bool decode_analysis(const std::string& bytes, const std::string& key, Analysis& out, std::string& why, bool& stale);

const char* to_string(CacheStatus s);
const char* to_string(MetadataOrigin m);
const char* to_string(ObjectKind k);

}  // namespace synth
