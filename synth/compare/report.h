// The pictures and the self-contained HTML report of a comparison
// (compare.h): segmentation, cost matrices with the transitions taken,
// timelines, acceleration plots, rendered strips.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/png.h"
#include "compare/compare.h"

namespace synth {

struct ReportPicture {
    std::filesystem::path path;  ///< PNG or SVG under compare/
    std::string title;
    std::string caption;  ///< HTML
    std::string section;  ///< "segmentation", "cost", "timeline", "acceleration"
};

/// What render_strips made: strips.png and, when the comparison has a
/// flipbook, one sprite sheet of its frames per method (in result.methods'
/// order), `columns` frames a row.
struct RenderedFrames {
    std::filesystem::path strips;
    std::vector<std::filesystem::path> sprites;
    int columns = 0, frame_width = 0, frame_height = 0;
    int display_scale = 1;  ///< the sheets' frames are this many times smaller than the renders
};

struct ReportInputs {
    const PreparedScene* scene = nullptr;
    std::vector<ReportPicture> pictures;
    RenderedFrames rendered;  ///< empty without --render
};

/// Draw every picture of the report into result.dir (atomically).
std::vector<ReportPicture> write_compare_pictures(const PreparedScene& scene, const CompareResult& result);

/// Render the strip and flipbook frames with backlot-render for each method
/// into compare/<method>/ (through result.camera when set), then compose
/// compare/strips.png (the source looped around its wrap, then one row per
/// method; every transition of the instance marked with its group and jump)
/// and the flipbook's sprite sheets compare/flipbook_<method>.png.
RenderedFrames render_strips(const std::filesystem::path& scene_file, const CompareResult& result,
                             const CompareOptions& options);

/// report.html with every image inline (PNG as data URIs, SVG as markup): it
/// opens from anywhere, alone.
void write_report_html(const std::filesystem::path& path, const CompareResult& result, const ReportInputs& inputs);

/// SVG plots (exposed for tests).
std::string timeline_svg(const CompareResult& result);
std::string acceleration_svg(const CompareResult& result);
std::string transition_profile_svg(const CompareResult& result);

/// The metrics table of the report, built from metrics.json (`metrics`: its
/// parsed text): one column per top-level object (the methods, and any other
/// such as the oracle), one row per numeric leaf, each defined inline.
std::string metrics_table_html(const nlohmann::ordered_json& metrics);

}  // namespace synth
