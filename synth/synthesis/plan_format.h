// The playback plan: for every instance and group, the pieces of source frames
// with the transitions and blends between them. Its size grows with instances
// × transitions (dynamic instances add their root path), never with vertices.
// This header: the format and its IO (plan.h gathers the evaluator and metrics).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "synthesis/synthesis.h"

namespace synth {

/// Piece::past_end: how a blend's outgoing motion goes on past the clip's
/// end (detail::continuation): with its last step, the clip played backwards,
/// or a looping layer's wrap.
inline constexpr int32_t PAST_END_CARRY_ON = 0, PAST_END_BACKWARDS = 1, PAST_END_LOOP_ON = 2;

/// Output frames [out_start, out_start + length) show source frames
/// src_start, src_start + 1, ... . A piece after the first is entered by a
/// transition from the previous piece's last frame p, blended over `blend`
/// frames: frame i < blend shows α(i)·X[p+1+i] + (1 − α(i))·X[src_start+i]
/// (X[p+1+i] past the clip's end as `past_end` says).
struct Piece {
    int32_t out_start = 0;
    int32_t src_start = 0;
    int32_t length = 0;
    /// <= length (the last piece: <= 65536, as the output's end may cut it
    /// short of its blend, whose weights still run over all `blend` frames);
    /// 0 for the first piece.
    int32_t blend = 0;
    int32_t past_end = PAST_END_CARRY_ON;
    bool operator==(const Piece&) const = default;
};

struct GroupTrack {
    std::vector<Piece> pieces;  ///< cover 0..frames-1 (or the clock's walk frames) in order, without gaps
    bool operator==(const GroupTrack&) const = default;
};

struct InstancePlan {
    int32_t template_index = 0;
    std::array<float, 2> ground_xz = {0.0f, 0.0f};
    uint64_t seed = 0;
    std::vector<GroupTrack> groups;   ///< S (layered) or 1 (traditional, naive)
    std::vector<RootPose> root_path;  ///< dynamic: one per output frame (else empty)
    /// Stride-matched path instances (Locomotion): the walk frame per output
    /// frame, the root's arclength on `curve` per output frame and the heading
    /// of the in-place motion taken as forward. Empty clock: pieces are output frames.
    std::vector<float> clock;
    std::vector<float> arclength;
    PathCurve curve;
    float facing = 0.0f;
    /// Hash of the target per block of TARGET_BLOCK output frames (incremental edits).
    std::vector<uint64_t> target_hash;
    float energy_initial = 0.0f;  ///< E of the greedy initial walks (before beam search and hill climbing)
    float energy = 0.0f;          ///< E after it
    int32_t resyntheses = 0;      ///< neighbour-check re-syntheses it took
    bool operator==(const InstancePlan&) const = default;
};

inline constexpr int TARGET_BLOCK = 64;

struct Plan {
    /// 4: blend weights over k + 1 intervals (no blend frame is a cut) and blends
    /// fitted to the pop bound. 5: instances carry clock, arclength, curve, facing.
    /// 6: pieces carry past_end. 7: pieces as varints (plan.cpp, write_pieces).
    static constexpr uint32_t VERSION = 7;
    std::string scene_hash;  ///< caller-given (stale-plan detection)
    SynthesisOptions options;
    std::vector<InstancePlan> instances;
    bool operator==(const Plan&) const = default;

    int frames() const { return options.frames; }
    /// Total pieces over all instances and groups.
    size_t num_pieces() const;
};

/// Source frame group `group` of `instance` shows at each output frame (the
/// blend target during blends): F̂ entries.
std::vector<int32_t> plan_walk(const Plan& plan, int instance, int group);

/// The options exactly as a plan stores them: what decides a plan's freshness
/// is hashed from this, so no option can be left out of the hash.
std::string encode_options(const SynthesisOptions& options);

/// Versioned little-endian binary ("BLPLAN", version, options, instances),
/// written atomically. Round trip is byte-identical.
std::string encode_plan(const Plan& plan);
Plan decode_plan(const std::string& bytes, const std::string& name = "plan");
void write_plan(const std::filesystem::path& path, const Plan& plan);
/// Throws Exit::no_input (missing), Exit::data (corrupt, wrong version).
Plan read_plan(const std::filesystem::path& path);

}  // namespace synth
