// Pipeline role: stage 2, before synthesis: [[path]] instances are fitted to their paths and
// each gets the clock, phase and arclength along its path that synthesis follows.
// Crowd rules for [[path]] instances (issue 13): bodies fit their path
// (spacing >= body length + margin, or fewer instances with a warning), each
// instance walks at its own stride-matched rate v / v0 within limits, starts
// at its own phase, and waits (brakes, stands, goes on) rather than step into
// another's footprint — also where paths cross. Priority: scene order of the
// paths, then the path's leader first; a lower one always yields.
#pragma once

#include <string>
#include <vector>

#include "rootmotion/gait.h"
#include "scene/placement.h"
#include "scene/scene_desc.h"
#include "synthesis/synthesis.h"

namespace synth {

struct CrowdOptions {
    /// Playback rate limits (v / v0): outside them the walker keeps the
    /// nearest limit (feet stay planted; it falls behind or leads its path).
    double rate_min = 0.6, rate_max = 1.6;
    double margin = 0.15;            ///< spacing: body length × (1 + margin)
    double footprint_margin = 0.05;  ///< waits keep this fraction of the body around each footprint
    int ramp_frames = 6;             ///< frames from full pace to standing (and back)
    int horizon = 48;                ///< frames a wait must stay clear ahead
};

/// Per template (SceneDesc::templates order): its gait and source clip rate.
struct CrowdTemplate {
    Gait gait;
    float source_fps = 24.0f;
    int source_frames = 1;
    bool dynamic = false;
};

/// Spacing and count of every path against its bodies (world units); returns
/// the warnings ("file:line:col: path[i] ... N fit").
std::vector<std::string> fit_paths(SceneDesc& scene, const std::vector<CrowdTemplate>& templates,
                                   const CrowdOptions& options = {});

/// The yaw offset (radians) of a path instance: the template's yaw_deg where
/// written, else 0 (instances face their path).
double path_yaw_offset(const TemplateDesc& t, uint64_t seed);

struct CrowdPlan {
    std::vector<Locomotion> locomotion;  ///< per instance (clock empty: not on a path)
    std::vector<std::string> warnings;
};

/// Clocks, arclengths and curves of every path instance.
CrowdPlan plan_crowd(const SceneDesc& scene, const std::vector<Instance>& instances,
                     const std::vector<CrowdTemplate>& templates, const CrowdOptions& options = {});

/// A body's ground footprint at arclength s (world units) of a path: for
/// tests and metrics, the oriented box the waits keep apart (margin 0).
GroundBox path_footprint(const CurveSampler& world_curve, const Gait& gait, double scale, double s,
                         double margin_fraction, double yaw_offset = 0.0);

/// The world curve of a path (points at their heights; loops closed).
PathCurve world_curve(const PathDesc& path, double smooth);

}  // namespace synth
