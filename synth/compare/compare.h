// Pipeline role: a side branch after stage 3: runs the three synthesis methods on one
// scene and measures them for metrics.json and the HTML report.
// Traditional vs layered (vs naive looping) on one scene: the three methods
// synthesized with the same seed and instances, every DESIGN.md metric for
// each, and the material of the report (report.h): per-instance tracks,
// acceleration around transitions, the transitions taken in each graph.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/pipeline.h"
#include "synthesis/plan.h"

namespace synth {

/// One group's jump in an instance's playback: at output frame `frame` the
/// group shows source frame `to` where natural playback would have followed
/// source frame `from` (shown at frame − 1) with its successor.
struct TrackJump {
    int frame = 0, group = 0, from = 0, to = 0;
};

/// What one method's output looks like for one instance.
struct InstanceTrack {
    int instance = 0;
    /// a_t / a_src per output frame (0 at the first and last frame).
    std::vector<float> accel;
    /// Per group: the source frame shown at each output frame (plan_walk).
    std::vector<std::vector<int32_t>> walks;
    /// Output frames at which some group enters a new piece (sorted, unique).
    std::vector<int> transition_frames;
    /// Every group's jump, by frame then group (a looping clip's wrap is none).
    std::vector<TrackJump> jumps;
};

/// Measures of one plan beyond PlanMetrics (DESIGN.md "Metrics").
struct PlanMeasures {
    PlanMetrics metrics;
    /// Transitions the instances take: their count, and their mean cost D over
    /// the layer's mean natural-step cost. A jump the graph does not hold
    /// (naive's wrap from the last frame to the first) is costed as the pose
    /// distance it makes over the mean natural step.
    int transitions_taken = 0;
    float mean_cost_ratio = 0.0f;
    /// The graphs the method walks: transitions (non-natural edges between
    /// alive frames) per layer and their mean D over d_step (naive: none).
    float graph_transitions = 0.0f;
    float graph_cost_ratio = 0.0f;
    /// Mean a_t / a_src at offsets −R..R output frames from every transition of
    /// the sampled instances (2R + 1 values), and the transitions averaged.
    std::vector<float> profile;
    int profile_transitions = 0;
    /// [template][group]: the (from, to) source-frame pairs taken, deduplicated.
    std::vector<std::vector<std::vector<std::array<int32_t, 2>>>> taken;
};

/// Measure `plan` (made by synthesize() for `templates` and `requests`).
/// @param[in] max_sampled     instances whose vertices are evaluated (as compute_metrics)
/// @param[in] profile_radius  R of PlanMeasures::profile
PlanMeasures measure_plan(const std::vector<TemplateMotion>& templates, const std::vector<InstanceRequest>& requests,
                          const Plan& plan, int max_sampled = 64, int profile_radius = 12);

/// The track of one instance of `plan`.
InstanceTrack instance_track(const std::vector<TemplateMotion>& templates, const Plan& plan, int instance);

struct CompareOptions {
    std::filesystem::path out_dir;  ///< the scene's output folder (default out/<scene>); compare/ goes inside
    int max_sampled = 64;
    int optimality_sampled = 8;  ///< instances whose walks are checked against the exact optimum of E
    int strip_instance = 0;      ///< instance of the strips, timelines and acceleration plots
    int strip_first = -1;        ///< first strip frame (−1: around the instance's worst traditional pop)
    int strip_frames = 8;
    bool render = false;               ///< render the strips with backlot-render
    bool scene_camera = false;         ///< render through the scene's camera, not a close-up of the instance
    int flipbook_frames = 48;          ///< frames of the report's flipbook around the strips (0: none)
    std::filesystem::path render_exe;  ///< backlot-render (default: beside this executable)
    int render_width = 320, render_height = 180, render_spp = 16;
};

/// A fixed pinhole camera (compare's close-up of one instance).
struct CloseupCamera {
    Vec3d position{}, look_at{}, up{0, 1, 0};
    double fov_deg = 40;
};

/// A camera that looks along `view` (the scene camera's direction) at the box
/// [lo, hi] from as close as lets the whole box fit in a `aspect` (width /
/// height) image with `fov_deg` vertical field of view, with `margin` (≥ 1)
/// times the tight fit.
CloseupCamera frame_box(const Vec3d& lo, const Vec3d& hi, const Vec3d& view, const Vec3d& up, double fov_deg,
                        double aspect, double margin = 1.12);

struct MethodResult {
    SynthMethod method = SynthMethod::layered;
    PlanMeasures measures;
    InstanceTrack track;  ///< of CompareOptions::strip_instance
    /// Constraint error of the per-frame oracle under this method's metadata
    /// (oracle_constraint_error) and the plan's gap to the exact optimum of E
    /// from the same starts on a sample of instances (naive: none).
    float oracle_error = 0.0f;
    OptimalityGap optimality;
    double seconds = 0;  ///< synthesis wall time
    size_t plan_bytes = 0;
    std::filesystem::path plan_path;
};

struct CompareResult {
    std::string scene_name;
    std::filesystem::path dir;  ///< .../compare
    int frames = 0, instances = 0;
    uint64_t seed = 0;
    std::vector<MethodResult> methods;  ///< naive, traditional, layered
    int strip_instance = 0, strip_first = 0, strip_frames = 0;
    /// The source looped around its wrap: naive's output frames
    /// [wrap_first, wrap_first + strip_frames) hold its first jump (−1: none).
    int wrap_first = -1;
    /// The flipbook's output frames [flipbook_first, + flipbook_frames); they
    /// hold the strip frames (flipbook_frames 0: no flipbook).
    int flipbook_first = 0, flipbook_frames = 0;
    /// The close-up camera of the renders (unset: the scene's camera).
    std::optional<CloseupCamera> camera;
};

/// Run the comparison: synthesize the scene with each method (plans under
/// compare/<method>/), measure, draw the pictures, optionally render the
/// strips, and write compare/metrics.json and compare/report.html.
CompareResult run_compare(const std::filesystem::path& scene_file, const CompareOptions& options);

/// The DESIGN.md metrics of one plan as `run --json` and metrics.json give them
/// (foot_sliding_mps is null where no ground contact was measured).
nlohmann::ordered_json plan_metrics_json(const PlanMetrics& metrics);

/// metrics.json: an object keyed by method (see DESIGN.md for the metrics).
std::string compare_json(const CompareResult& result);

/// The first strip frame: `requested` when >= 0 (clamped so the strip fits),
/// else the strip centred on the track's largest acceleration (the worst pop),
/// a transition there starting the strip's second half; the middle of the
/// output when the track has no acceleration.
int choose_strip_first(const InstanceTrack& track, int frames, int strip_frames, int requested);

/// First frame of `strip_frames` frames of naive `track` centred on its first
/// jump (the source's wrap), or −1 when the output holds none that fits.
int choose_wrap_first(const InstanceTrack& track, int frames, int strip_frames);

}  // namespace synth
