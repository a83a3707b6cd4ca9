// compare as a review tool: where the strips sit (the worst pop, the source's
// wrap), the close-up camera, the strips' transition marks, readable cost
// matrices and segmentation legends, and a metrics table that defines itself.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>

#include "analysis/images.h"
#include "analysis/png.h"
#include "compare/compare.h"
#include "compare/figures.h"
#include "compare/report.h"
#include "test_util.h"

namespace {

using namespace synth;

constexpr double PI = 3.14159265358979;

TEST(CompareReview, StripCentresOnTheWorstPop) {
    InstanceTrack t;
    t.accel.assign(600, 1.0f);
    t.transition_frames = {2, 57, 300};
    // A jump into frame 57 shows in a_56 and a_57: the strip's second half starts at it.
    t.accel[56] = 8, t.accel[57] = 9, t.accel[300] = 3;
    EXPECT_EQ(choose_strip_first(t, 600, 8, -1), 53);
    t.accel[57] = 1;
    EXPECT_EQ(choose_strip_first(t, 600, 8, -1), 53) << "the peak one frame before the transition";
    // A pop at no transition is centred as it is.
    t.accel[56] = 1, t.accel[120] = 20;
    EXPECT_EQ(choose_strip_first(t, 600, 8, -1), 117);
    EXPECT_EQ(choose_strip_first(t, 600, 8, 10), 10);
    EXPECT_EQ(choose_strip_first(t, 600, 8, 598), 592) << "clamped so the strip fits";
    t.accel[120] = 1, t.accel[598] = 50;
    EXPECT_EQ(choose_strip_first(t, 600, 8, -1), 592) << "a pop at the end still fits";
    t.accel.assign(600, 0.0f);
    EXPECT_EQ(choose_strip_first(t, 600, 8, -1), 296) << "no acceleration: the middle";
    EXPECT_EQ(choose_strip_first(t, 5, 8, -1), 0);
}

TEST(CompareReview, WrapRowCentresOnTheFirstJump) {
    InstanceTrack t;
    t.walks.resize(1);
    for (int k = 0; k < 120; ++k) t.walks[0].push_back((250 + k) % 300);
    EXPECT_EQ(choose_wrap_first(t, 120, 8), 46) << "299 at output frame 49, 0 at 50";
    EXPECT_EQ(choose_wrap_first(t, 120, 200), -1) << "longer than the output";
    t.walks[0].resize(40);
    EXPECT_EQ(choose_wrap_first(t, 40, 8), -1) << "no wrap in the output";
}

TEST(CompareReview, CloseupFramesTheBoxAlongTheView) {
    const Vec3d lo{-1.0, 0.0, -0.1}, hi{1.0, 2.0, 0.1};
    for (const Vec3d& view : {Vec3d{0, 0, 1}, Vec3d{1, -0.5, 1}, Vec3d{-0.2, -3, 0.1}}) {
        for (double aspect : {16.0 / 9.0, 0.5}) {
            const double fov = 30;
            const CloseupCamera cam = frame_box(lo, hi, view, {0, 1, 0}, fov, aspect);
            const Vec3d f = unit(sub(cam.look_at, cam.position));
            EXPECT_NEAR(dot(f, unit(view)), 1.0, 1e-9) << "looks along the scene camera's view";
            // Pinhole projection with the renderer's conventions (right = forward x up).
            const Vec3d right = unit(cross(f, cam.up)), up = cross(right, f);
            const double ty = std::tan(fov * 0.5 * PI / 180.0), tx = ty * aspect;
            double fill = 0;
            for (int k = 0; k < 8; ++k) {
                const Vec3d d =
                    sub({k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]}, cam.position);
                const double z = dot(d, f);
                ASSERT_GT(z, 0) << "corner behind the camera";
                const double u = dot(d, right) / z / tx, v = dot(d, up) / z / ty;
                EXPECT_LE(std::abs(u), 1.0) << "corner " << k << " outside the image";
                EXPECT_LE(std::abs(v), 1.0) << "corner " << k << " outside the image";
                fill = std::max({fill, std::abs(u), std::abs(v)});
            }
            EXPECT_GT(fill, 0.8) << "the box fills the image (a close-up)";
        }
    }
}

TEST(CompareReview, StripsMarkTheFramesThatJump) {
    std::vector<StripRow> rows;
    const char* names[] = {"source\nlooped", "traditional", "layered"};
    auto pixel = [](int r, int c, int x, int y) {
        return std::array<uint8_t, 3>{uint8_t(20 + r * 40), uint8_t(c * 60 + 1), uint8_t(x + y)};
    };
    for (int r = 0; r < 3; ++r) {
        StripRow row{names[r], {}};
        for (int c = 0; c < 4; ++c) {
            StripCell cell;
            cell.image = RgbImage(60, 40);
            for (int y = 0; y < 40; ++y)
                for (int x = 0; x < 60; ++x) {
                    const auto p = pixel(r, c, x, y);
                    std::copy(p.begin(), p.end(), cell.image.at(x, y));
                }
            cell.lines = {"FRAME " + std::to_string(10 + c)};
            if (r == 1 && c == 2) cell.lines.push_back("ALL: 120->45"), cell.marked = true;
            row.cells.push_back(cell);
        }
        rows.push_back(row);
    }
    const RgbImage s = compose_strips(rows);
    // Each thumbnail's centre pixel is unique: find where it went.
    auto locate = [&](int r, int c, int& x0, int& y0) {
        const auto want = pixel(r, c, 30, 20);
        for (int y = 21; y + 20 <= s.height; ++y)
            for (int x = 31; x + 30 <= s.width; ++x) {
                const uint8_t* p = s.at(x, y);
                // The pixels left of and above the thumbnail are the white gap.
                const uint8_t *left = s.at(x - 31, y), *above = s.at(x, y - 21);
                if (p[0] == want[0] && p[1] == want[1] && p[2] == want[2] && left[0] == 255 && left[1] == 255 &&
                    above[0] == 255 && above[1] == 255) {
                    x0 = x - 30, y0 = y - 20;
                    return true;
                }
            }
        return false;
    };
    int prev_row_y = -1;
    for (int r = 0; r < 3; ++r) {
        int prev_x = -1, row_y = -1;
        for (int c = 0; c < 4; ++c) {
            int x0 = 0, y0 = 0;
            ASSERT_TRUE(locate(r, c, x0, y0)) << r << "," << c;
            EXPECT_GT(x0, prev_x);
            if (row_y >= 0) {
                EXPECT_EQ(y0, row_y) << "a row is level";
            }
            row_y = y0, prev_x = x0;
            const bool marked = r == 1 && c == 2;
            // Inside the border the thumbnail is copied exactly.
            for (int y = 4; y < 36; y += 5)
                for (int x = 4; x < 56; x += 7) {
                    const auto p = pixel(r, c, x, y);
                    ASSERT_TRUE(std::equal(p.begin(), p.end(), s.at(x0 + x, y0 + y)));
                }
            const uint8_t* corner = s.at(x0, y0);
            EXPECT_EQ(corner[0] == 220 && corner[1] == 30 && corner[2] == 30, marked)
                << "red frame at " << r << "," << c;
            int black = 0, red = 0;
            // Caption lines are 11 pixels apart (scale 1): the frame, then the jump.
            const int lines = r == 1 ? 2 : 1;
            for (int y = y0 + 40; y < std::min(s.height, y0 + 44 + lines * 11); ++y)
                for (int x = x0; x < x0 + 60; ++x) {
                    const uint8_t* p = s.at(x, y);
                    black += p[0] == 0 && p[1] == 0 && p[2] == 0;
                    red += p[0] == 220 && p[1] == 30 && p[2] == 30;
                }
            EXPECT_GT(black, 20) << "frame number under " << r << "," << c;
            EXPECT_EQ(red > 20, marked) << "jump caption under " << r << "," << c;
        }
        EXPECT_GT(row_y, prev_row_y);
        prev_row_y = row_y;
        int dark = 0;
        for (int y = row_y; y < row_y + 40; ++y)
            for (int x = 0; x < 40; ++x) dark += s.at(x, y)[0] < 64;
        EXPECT_GT(dark, 20) << "label of " << names[r];
    }
}

// F frames on a circle: D grows with the distance around it.
MotionGraph circle_graph(int F, float step_cost) {
    MotionGraph g;
    g.num_frames = F;
    g.window = 2;
    g.frame_step_cost = step_cost;
    g.cost.resize(size_t(F) * size_t(F));
    for (int p = 0; p < F; ++p)
        for (int q = 0; q < F; ++q) {
            const int d = std::min(std::abs(p - q), F - std::abs(p - q));
            g.cost[size_t(p) * size_t(F) + size_t(q)] = step_cost * float(d * d);
        }
    return g;
}

TEST(CompareReview, CostMatrixFigureMarksTransitionsVisibly) {
    MotionGraph g = circle_graph(300, 2.0f);
    Transition t;
    t.from = 40, t.to = 200, t.cost = 1;
    g.transitions.push_back(t);
    const std::vector<std::array<int32_t, 2>> taken = {{40, 200}};
    const RgbImage img = cost_matrix_figure(g, taken, "flag: layer 0", "LAYERED", 360);
    EXPECT_GE(img.width, 360 + 40) << "axes and colour bar beside the matrix";
    EXPECT_GE(img.height, 360 + 40);
    int red = 0, yellow = 0, yx0 = img.width, yx1 = -1;
    std::vector<bool> grey(256, false);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const uint8_t* p = img.at(x, y);
            red += p[0] == 220 && p[1] == 30 && p[2] == 30;
            if (p[0] == 255 && p[1] == 215 && p[2] == 0) ++yellow, yx0 = std::min(yx0, x), yx1 = std::max(yx1, x);
            if (p[0] == p[1] && p[1] == p[2]) grey[p[0]] = true;
        }
    EXPECT_GT(red, 2 * 12) << "a red dot several pixels wide, and the legend's";
    EXPECT_GT(yellow, 2 * 20) << "a yellow ring, and the legend's";
    EXPECT_GE(yx1 - yx0, 8) << "rings wider than a pixel";
    EXPECT_GT(std::count(grey.begin(), grey.end(), true), 200) << "a grey ramp, black to white: the colour bar";
}

TEST(CompareReview, UniformAndStillLayersAreRecognised) {
    const MotionGraph whole = circle_graph(100, 2.0f);
    CostSummary s = summarize_costs(whole, &whole);
    EXPECT_FALSE(s.uniform) << "frames far apart in time are far apart in pose";
    EXPECT_FALSE(s.still);
    EXPECT_GT(s.median_ratio, 100.0);
    MotionGraph flat = whole;
    for (size_t k = 0; k < flat.cost.size(); ++k) flat.cost[k] = 8.0f + 0.1f * float(k % 7);
    s = summarize_costs(flat, &whole);
    EXPECT_TRUE(s.uniform);
    EXPECT_FALSE(s.still);
    EXPECT_NEAR(s.median_ratio, 4.15, 0.2);
    s = summarize_costs(circle_graph(100, 0.0f), &whole);
    EXPECT_TRUE(s.still);
    EXPECT_TRUE(s.uniform);
}

TEST(CompareReview, SegmentationLegendCountsAndMotion) {
    MeshAnimation a;
    a.num_vertices = 3;
    a.num_frames = 3;
    a.fps = 10;
    a.triangles.push_back({0, 1, 2});
    // Vertex 0 still; vertices 1 and 2 move 0.5 then 1.5 per frame.
    for (int f = 0; f < 3; ++f) {
        const float x = f == 0 ? 0.0f : (f == 1 ? 0.5f : 2.0f);
        a.positions.insert(a.positions.end(), {0, 0, 0, 1 + x, 0, 0, 1 + x, 1, 0});
    }
    const std::vector<GroupStats> g = group_stats(a, {0, 1, 1}, 2);
    ASSERT_EQ(g.size(), 2u);
    EXPECT_EQ(g[0].vertices, 1);
    EXPECT_EQ(g[1].vertices, 2);
    EXPECT_DOUBLE_EQ(g[0].mean_motion, 0.0);
    EXPECT_NEAR(g[1].mean_motion, 1.0, 1e-6);
    const RgbImage fig = segmentation_figure(RgbImage(100, 60, 40), g, a.fps);
    EXPECT_GE(fig.height, 60 + 2 * 12) << "a legend line per group";
    EXPECT_GT(fig.width, 100) << "wide enough for its legend";
    for (int k = 0; k < 2; ++k) {
        const auto c = group_color(k);
        int n = 0;
        for (int y = 60; y < fig.height; ++y)
            for (int x = 0; x < fig.width; ++x) {
                const uint8_t* p = fig.at(x, y);
                n += p[0] == c[0] && p[1] == c[1] && p[2] == c[2];
            }
        EXPECT_GT(n, 50) << "swatch of group " << k;
    }
}

TEST(CompareReview, MetricsTableDefinesEveryRowAndShowsEveryKey) {
    const nlohmann::ordered_json j = nlohmann::ordered_json::parse(R"({
      "naive": {"pop_ratio": {"median": 200.0, "max": 201.0}, "constraint_error": 0.29, "coverage": 1.0,
                "new_measure": 3},
      "traditional": {"pop_ratio": {"median": 2.0, "max": 2.5}, "constraint_error": 0.28, "coverage": 0.5,
                      "optimality_gap": 0.05},
      "layered": {"pop_ratio": {"median": 1.5, "max": 1.6}, "constraint_error": 0.27, "coverage": 0.66,
                  "optimality_gap": 0.01},
      "oracle": {"constraint_error": 0.2}
    })");
    const std::string html = metrics_table_html(j);
    EXPECT_EQ(html.find("DESIGN.md"), std::string::npos);
    for (const char* col : {">naive<", ">traditional<", ">layered<", ">oracle<"})
        EXPECT_NE(html.find(col), std::string::npos) << col;
    size_t rows = 0, defs = 0;
    for (size_t at = 0; (at = html.find("<tr><td>", at)) != std::string::npos; ++at) ++rows;
    for (size_t at = 0; (at = html.find("<td class='def'>", at)) != std::string::npos; ++at) ++defs;
    EXPECT_EQ(rows, 6u) << "pop ratio median and max, constraint error, coverage, new_measure, optimality gap";
    EXPECT_EQ(defs, rows) << "every row defined inline";
    EXPECT_NE(html.find("99th percentile"), std::string::npos) << "pop ratio defined";
    EXPECT_NE(html.find("E<sub>opt</sub>"), std::string::npos) << "optimality gap defined";
    EXPECT_NE(html.find("new_measure"), std::string::npos) << "an unknown key still shows";
    // The oracle's constraint error sits in the constraint-error row; the best
    // method, not the oracle, is the one in bold.
    const size_t row = html.find("<tr><td>constraint error</td>");
    ASSERT_NE(row, std::string::npos);
    const std::string line = html.substr(row, html.find("</tr>", row) - row);
    EXPECT_NE(line.find("<td class='best'>0.27</td>"), std::string::npos) << line;
    EXPECT_NE(line.find("<td>0.2</td>"), std::string::npos) << line;
}

TEST(CompareReview, RenderCameraOverrideNeedsBothPoints) {
    // compare's close-ups reach backlot-render as --vp/--vi: half of it is a usage error.
    const std::filesystem::path scene = bltest::test_data().parent_path().parent_path() / "scenes" / "fig8.toml";
    bltest::RunResult r = bltest::run_command((bltest::bin_dir() / "backlot-render").string() + " " + scene.string() +
                                              " --vp 0 1 -5 --out /tmp/bl_review_vp");
    EXPECT_EQ(r.exit_code, 64) << r.err;
    EXPECT_NE(r.err.find("--vp and --vi"), std::string::npos) << r.err;
}

}  // namespace
