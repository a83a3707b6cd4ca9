// Pipeline role: stage 2 input: the parsed scene file, which the pipeline places,
// constrains and synthesizes and the renderer frames and lights.
// SceneDesc: the scene file (v1) as plain structs. Every entry keeps the FileLoc
// of its table so that later stages (synthesis, render) can point errors at the
// source. The reference of every key is synth/scene/SCENE_FILE.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "base/error.h"
#include "base/synth_method.h"
#include "scene/constraint_desc.h"
#include "scene/desc_basics.h"
#include "scene/render_desc.h"
#include "scene/template_desc.h"

namespace synth {

struct SynthesisDesc {
    FileLoc loc;
    double alpha = 2.0;            ///< weight of the constraint cost (Eq. 2; SynthesisOptions::alpha says why 2)
    double beta = 0.1;             ///< cost per transition (Eq. 2)
    int iterations = 16;           ///< replacement windows per group per 1,000 output frames
    int cost_window = 2;           ///< key `window`: k of the transition cost D (GraphOptions::window)
    int blend_frames = 0;          ///< B_max, longest transition blend (frames); 0 = 0.1 F
    double initial_section = 0.1;  ///< fraction of F scanned for the initial piece
    int overlap_run = 100;         ///< overlap (frames) with a neighbour that triggers a redo
    int overlap_piece = 1;         ///< only pieces at least this long are compared (1: every frame)
    int min_piece = 8;             ///< frames a piece plays before the next transition
    double seam_band = 0.15;       ///< seam blend band, fraction of the bounding-box diagonal
    int beam = 16;                 ///< states kept per frame by the walk search
};

struct SceneDesc {
    std::filesystem::path file;    ///< the scene file as given
    std::filesystem::path folder;  ///< its folder, base for relative paths

    int version = 1;
    std::string name;
    int frames = 240;
    double fps = 24.0;
    uint64_t seed = 0;
    /// Number of the first frame in file names, --frames, scene keys and EXR
    /// headers (1001 in productions); internally frames still count from 0.
    int start_frame = 0;
    SynthMethod method = SynthMethod::layered;

    SynthesisDesc synthesis;
    std::vector<TemplateDesc> templates;
    std::vector<RegionDesc> regions;
    std::vector<ForceDesc> forces;
    std::vector<PathDesc> paths;
    CameraDesc camera;
    RenderDesc render;
    std::optional<std::filesystem::path> output_folder;  ///< [output] folder (resolved)

    /// Index of the template called `name`, or -1.
    int find_template(const std::string& name) const;
};

const char* to_string(TemplateKind k);

}  // namespace synth
