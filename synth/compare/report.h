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
    std::string caption;
    std::string section;  ///< "segmentation", "cost", "timeline", "acceleration"
};

struct ReportInputs {
    const PreparedScene* scene = nullptr;
    std::vector<ReportPicture> pictures;
    std::filesystem::path strips;  ///< strips.png, or empty
};

/// Draw every picture of the report into result.dir (atomically).
std::vector<ReportPicture> write_compare_pictures(const PreparedScene& scene, const CompareResult& result);

/// Render the strip frames with backlot-render for each method into
/// compare/<method>/, then compose compare/strips.png: one labelled row per
/// method, one column per frame. Returns its path.
std::filesystem::path render_strips(const std::filesystem::path& scene_file, const CompareResult& result,
                                    const CompareOptions& options);

/// Compose labelled strips from `rows` (method label, one image per frame).
RgbImage compose_strips(const std::vector<std::pair<std::string, std::vector<RgbImage>>>& rows,
                        const std::vector<int>& frame_numbers);

/// report.html with every image inline (PNG as data URIs, SVG as markup): it
/// opens from anywhere, alone.
void write_report_html(const std::filesystem::path& path, const CompareResult& result, const ReportInputs& inputs);

/// SVG plots (exposed for tests).
std::string timeline_svg(const CompareResult& result);
std::string acceleration_svg(const CompareResult& result);
std::string transition_profile_svg(const CompareResult& result);

}  // namespace synth
