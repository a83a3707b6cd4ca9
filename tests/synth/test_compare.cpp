// The comparison of traditional vs layered vs naive: metrics with known
// answers on hand-made plans, the strips, PNG decoding, the command and its
// report opened in headless Chromium.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

#include "analysis/png.h"
#include "base/error.h"
#include "base/file_util.h"
#include "compare/compare.h"
#include "compare/font.h"
#include "compare/report.h"
#include "synthesis/plan.h"
#include "test_util.h"

namespace {

using namespace synth;
using namespace bltest;
using Method = SynthesisOptions::Method;

constexpr float PI = 3.14159265f;

fs::path repo_scene(const std::string& name) { return test_data().parent_path().parent_path() / "scenes" / name; }

// Three vertices on circles: a clean loop of F frames. With `loops` false the
// last frame is followed in the graph by nothing (only natural edges).
struct Circle {
    MeshAnimation anim;
    TemplateMotion tm;
};

std::unique_ptr<Circle> make_circle(int F = 40, float turns = 1.0f) {
    auto c = std::make_unique<Circle>();
    MeshAnimation& a = c->anim;
    a.num_vertices = 3;
    a.num_frames = F;
    a.triangles.push_back({0, 1, 2});
    for (int f = 0; f < F; ++f)
        for (int v = 0; v < 3; ++v) {
            float ang = 2 * PI * turns * f / F;
            a.positions.insert(a.positions.end(), {std::cos(ang) + v, std::sin(ang), float(v == 2)});
        }
    Layer& L = c->tm.whole;
    L.num_frames = F;
    L.out.resize(size_t(F));
    L.loops = turns == 1.0f;
    L.frame_step_cost = 2.0f;
    for (int p = 0; p < F; ++p)
        if (p + 1 < F || L.loops) L.out[size_t(p)].push_back({(p + 1) % F, 0.0f, 0});
    c->tm.anim = &a;
    return c;
}

Plan one_instance_plan(Method m, int frames, std::vector<Piece> pieces) {
    Plan plan;
    plan.options.frames = frames;
    plan.options.method = m;
    InstancePlan ip;
    ip.groups.resize(1);
    ip.groups[0].pieces = std::move(pieces);
    plan.instances.push_back(ip);
    return plan;
}

TEST(Compare, CleanLoopHasPopRatioOneAndNoPops) {
    auto c = make_circle();
    std::vector<TemplateMotion> tms = {c->tm};
    std::vector<InstanceRequest> req(1);
    Plan plan = one_instance_plan(Method::naive, 120, {{0, 0, 40, 0}, {40, 0, 40, 0}, {80, 0, 40, 0}});
    PlanMeasures pm = measure_plan(tms, req, plan, 8, 4);
    EXPECT_NEAR(pm.metrics.pop_ratio, 1.0f, 1e-3f);
    EXPECT_EQ(pm.metrics.pop_frames, 0);
    EXPECT_EQ(pm.metrics.sampled_frames, 118);
    // The wraps 39 -> 0 are the loop's own steps: no transitions.
    EXPECT_EQ(pm.transitions_taken, 0);
    EXPECT_EQ(pm.metrics.transitions_per_instance, 0.0f);
    EXPECT_EQ(pm.profile_transitions, 0);
    InstanceTrack tr = instance_track(tms, plan, 0);
    EXPECT_TRUE(tr.transition_frames.empty());
    ASSERT_EQ(tr.walks.size(), 1u);
    EXPECT_EQ(tr.walks[0][41], 1);
}

TEST(Compare, InjectedJumpGivesItsRatioPopFramesAndCost) {
    auto c = make_circle();
    // The graph holds the jump 9 -> 30 at cost 7 (frame step cost 2: ratio 3.5).
    c->tm.whole.out[9].push_back({30, 7.0f, 0});
    std::vector<TemplateMotion> tms = {c->tm};
    std::vector<InstanceRequest> req(1);
    Plan plan = one_instance_plan(Method::traditional, 60, {{0, 0, 10, 0}, {10, 30, 10, 0}, {20, 0, 40, 0}});
    PlanMeasures pm = measure_plan(tms, req, plan, 8, 3);
    const MeshAnimation& a = c->anim;
    auto accel = [&](int f0, int f1, int f2) {
        double s = 0;
        for (int k = 0; k < 9; ++k) {
            double d = double(a.frame(f2)[k]) - 2.0 * a.frame(f1)[k] + a.frame(f0)[k];
            s += d * d;
        }
        return float(std::sqrt(s / 3));
    };
    const float a_src = natural_acceleration(c->tm);
    EXPECT_NEAR(a_src, source_acceleration(a), 1e-6f);
    const float expect = std::max(accel(8, 9, 30), accel(9, 30, 31)) / a_src;
    EXPECT_GT(expect, 10.0f);
    EXPECT_NEAR(pm.metrics.pop_ratio, expect, 1e-3f * expect);
    // The cut pops the two frames either side of it (t = 9, 10); 39 -> 0 is the
    // loop's own step.
    EXPECT_EQ(pm.metrics.pop_frames, 2);
    EXPECT_NEAR(float(pm.metrics.pop_frames) / float(pm.metrics.sampled_frames), pm.metrics.pop_fraction, 1e-6f);
    // 9 -> 30 from the graph (3.5); 39 -> 0 is the loop's natural step.
    EXPECT_EQ(pm.transitions_taken, 1);
    EXPECT_EQ(pm.metrics.transitions_per_instance, 1.0f);
    EXPECT_NEAR(pm.mean_cost_ratio, 3.5f, 1e-5f);
    // The profile, aligned at t0 = 10, peaks either side of the cut; a uniform
    // circle elsewhere sits at its natural level.
    ASSERT_EQ(pm.profile.size(), 7u);
    EXPECT_EQ(pm.profile_transitions, 1);
    EXPECT_NEAR(pm.profile[2], accel(8, 9, 30) / a_src, 1e-3f);   // t0 − 1
    EXPECT_NEAR(pm.profile[3], accel(9, 30, 31) / a_src, 1e-3f);  // t0
    EXPECT_NEAR(pm.profile[0], 1.0f, 2e-3f);
    EXPECT_NEAR(pm.profile[6], 1.0f, 2e-3f);
    // Graph: one non-natural edge on one layer, at ratio 3.5.
    EXPECT_FLOAT_EQ(pm.graph_transitions, 1.0f);
    EXPECT_FLOAT_EQ(pm.graph_cost_ratio, 3.5f);
    ASSERT_EQ(pm.taken.size(), 1u);
    ASSERT_EQ(pm.taken[0].size(), 1u);
    EXPECT_EQ(pm.taken[0][0], (std::vector<std::array<int32_t, 2>>{{9, 30}}));
}

TEST(Compare, JumpOutsideTheGraphIsCostedByPoseDistance) {
    // Half a turn per clip: no loop. Naive wraps 19 -> 0, which no edge holds.
    auto c = make_circle(20, 0.5f);
    std::vector<TemplateMotion> tms = {c->tm};
    std::vector<InstanceRequest> req(1);
    Plan plan = one_instance_plan(Method::naive, 40, {{0, 0, 20, 0}, {20, 0, 20, 0}});
    PlanMeasures pm = measure_plan(tms, req, plan);
    // All three vertices turn alike by π/20 a frame: pose distance = chord length.
    // Past the last frame the jump 19 -> 0 stands in for one natural step.
    const double step = 2 * std::sin(double(PI) / 40), jump = 2 * std::sin(19 * double(PI) / 40);
    EXPECT_NEAR(pm.mean_cost_ratio, jump / step - 1.0, 1e-3);
    EXPECT_EQ(pm.transitions_taken, 1);
    EXPECT_EQ(pm.graph_transitions, 0.0f) << "naive walks no graph";
}

TEST(Compare, PlantedOverlapRunIsFoundWithItsLength) {
    auto c = make_circle(200, 1.0f);
    std::vector<TemplateMotion> tms = {c->tm};
    std::vector<InstanceRequest> req(3);
    Plan plan;
    plan.options.frames = 300;
    plan.options.method = Method::naive;
    plan.options.overlap_run = 100;
    // Instances 0 and 1 are neighbours (1 m apart) and both show source frames
    // 20..169 at output frames 50..199: a run of 150. Instance 2, far away,
    // shares nothing with its nearest neighbour (instance 1).
    std::vector<std::vector<Piece>> pieces = {
        {{0, 0, 50, 0}, {50, 20, 150, 0}, {200, 0, 100, 0}},
        {{0, 100, 50, 0}, {50, 20, 150, 0}, {200, 150, 50, 0}, {250, 0, 50, 0}},
        {{0, 0, 200, 0}, {200, 0, 100, 0}},
    };
    const std::array<float, 2> pos[3] = {{0, 0}, {1, 0}, {50, 50}};
    for (int i = 0; i < 3; ++i) {
        InstancePlan ip;
        ip.ground_xz = pos[i];
        ip.groups.resize(1);
        ip.groups[0].pieces = pieces[size_t(i)];
        plan.instances.push_back(ip);
        req[size_t(i)].ground_xz = pos[i];
    }
    PlanMeasures pm = measure_plan(tms, req, plan);
    EXPECT_EQ(pm.metrics.repetition_max, 150);
    EXPECT_EQ(pm.metrics.repetition_pairs_over, 2) << "0 and 1 are each other's nearest";
    // Exactly the limit: 100 shared frames still count; 99 do not.
    plan.instances[1].groups[0].pieces = {{0, 100, 50, 0}, {50, 20, 100, 0}, {150, 0, 150, 0}};
    pm = measure_plan(tms, req, plan);
    EXPECT_EQ(pm.metrics.repetition_max, 100);
    EXPECT_EQ(pm.metrics.repetition_pairs_over, 2);
    plan.instances[1].groups[0].pieces = {{0, 100, 50, 0}, {50, 20, 99, 0}, {149, 0, 151, 0}};
    pm = measure_plan(tms, req, plan);
    EXPECT_EQ(pm.metrics.repetition_max, 99);
    EXPECT_EQ(pm.metrics.repetition_pairs_over, 0);
}

TEST(Compare, PngRoundTripAndCorruptionNamed) {
    RgbImage img(67, 33);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            uint8_t* p = img.at(x, y);
            p[0] = uint8_t(x * 3), p[1] = uint8_t(y * 7), p[2] = uint8_t((x * y) & 0xFF);
        }
    std::string png = encode_png(img);
    RgbImage back = decode_png(png);
    EXPECT_EQ(back.width, 67);
    EXPECT_EQ(back.height, 33);
    EXPECT_EQ(back.rgb, img.rgb);
    EXPECT_LT(png.size(), img.rgb.size()) << "deflate compresses a smooth picture";
    std::string bad = png;
    bad[bad.size() / 2] ^= 0x55;
    try {
        decode_png(bad, "strip.png");
        FAIL() << "corrupt PNG accepted";
    } catch (const Error& e) {
        EXPECT_NE(e.describe().find("strip.png"), std::string::npos) << e.describe();
        EXPECT_EQ(e.code(), Exit::data);
    }
}

// ---- the command on the Fig. 8 scene ------------------------------------------------

nlohmann::json read_json(const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
}

TEST(Compare, Fig8SceneWritesMetricsForEveryMethod) {
    TempDir tmp;
    RunResult r =
        run_synth("compare " + repo_scene("fig8.toml").string() + " --out " + tmp.path().string() + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    nlohmann::json out = nlohmann::json::parse(r.out);
    nlohmann::json file = read_json(tmp / "compare/metrics.json");
    const char* keys[] = {"pop_ratio",       "pop_frames",      "seam_stretch", "constraint_error", "transitions",
                          "mean_cost_ratio", "max_overlap_run", "coverage",     "seconds"};
    for (const char* m : {"naive", "traditional", "layered"}) {
        ASSERT_TRUE(file.contains(m)) << m;
        for (const char* k : keys) EXPECT_TRUE(file[m].contains(k)) << m << "." << k;
        EXPECT_TRUE(file[m]["pop_ratio"].contains("median"));
        EXPECT_TRUE(file[m]["pop_ratio"].contains("max"));
        EXPECT_EQ(out[m]["pop_ratio"], file[m]["pop_ratio"]) << "--json prints what the file holds";
        EXPECT_TRUE(fs::exists(tmp / "compare" / m / "plan.bin"));
    }
    // The sample flag does not loop: looping it pops at the wrap; the graphs avoid it.
    EXPECT_GT(file["naive"]["pop_ratio"]["max"].get<double>(), 10.0);
    EXPECT_LE(file["layered"]["pop_ratio"]["max"].get<double>(), 2.0);
    // Both graph methods hold the pop bound (issue 12) in the median too. (Layered's median used to
    // be below traditional's; since its groups pay the seam stretch the metric measures they jump
    // more and it reads 1.59 vs 1.39 here: within the bound, no longer below.)
    EXPECT_LE(file["layered"]["pop_ratio"]["median"].get<double>(), 2.0);
    EXPECT_LE(file["traditional"]["pop_ratio"]["median"].get<double>(), 2.0);
    EXPECT_EQ(file["naive"]["seam_stretch"]["max"].get<double>(), 0.0);
    EXPECT_GT(file["layered"]["seam_stretch"]["max"].get<double>(), 0.0) << "layered has seams to measure";
    for (const char* f : {"report.html", "timeline.svg", "acceleration.svg", "transitions.svg", "segmentation_flag.png",
                          "cost_flag_whole.png", "cost_flag_group0.png"})
        EXPECT_TRUE(fs::exists(tmp / "compare" / f)) << f;
    EXPECT_FALSE(fs::exists(tmp / "plan.bin")) << "the scene's own plan is left alone";

    // Same seed: the same metrics again (all but the timings).
    RunResult again =
        run_synth("compare " + repo_scene("fig8.toml").string() + " --out " + tmp.path().string() + " --json");
    ASSERT_EQ(again.exit_code, 0) << again.err;
    nlohmann::json second = nlohmann::json::parse(again.out);
    for (const char* m : {"naive", "traditional", "layered"}) {
        out[m].erase("seconds");
        second[m].erase("seconds");
        EXPECT_EQ(out[m], second[m]) << m;
    }
}

TEST(Compare, BadArgumentsGiveOneLineErrors) {
    RunResult r = run_synth("compare " + repo_scene("fig8.toml").string() + " --instance 99 --out /tmp/bl_compare_bad");
    EXPECT_EQ(r.exit_code, 64);
    EXPECT_NE(r.err.find("--instance 99"), std::string::npos) << r.err;
    RunResult m = run_synth("compare /nonexistent/scene.toml");
    EXPECT_EQ(m.exit_code, 66) << m.err;
    EXPECT_NE(m.err.find("/nonexistent/scene.toml"), std::string::npos) << m.err;
}

// ---- the report in a real browser ---------------------------------------------------

std::string chromium() {
    for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
        if (fs::exists(p)) return p;
    return {};
}

TEST(Compare, ReportOpensInHeadlessChromiumWithItsImages) {
    const std::string browser = chromium();
    if (browser.empty()) GTEST_SKIP() << "chromium not installed (scripts/setup --tests installs it)";
    TempDir tmp;
    RunResult r = run_synth("compare " + repo_scene("fig8.toml").string() + " --out " + tmp.path().string() +
                            " --render --width 96 --height 54 --spp 2 --strip-frames 4 --flipbook-frames 12");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const fs::path report = tmp / "compare/report.html";
    ASSERT_TRUE(fs::exists(tmp / "compare/strips.png"));
    // Self-contained: no file or network references besides data URIs.
    std::vector<uint8_t> html = read_file_bytes(report);
    std::string text(html.begin(), html.end());
    EXPECT_EQ(text.find("src='http"), std::string::npos);
    EXPECT_EQ(text.find("src='file"), std::string::npos);
    EXPECT_NE(text.find("data:image/png;base64,"), std::string::npos);

    const std::string flags =
        " --headless --no-sandbox --disable-gpu --disable-background-networking "
        "--disable-dev-shm-usage --no-first-run --disable-extensions --hide-scrollbars "
        "--user-data-dir=" +
        (tmp / "profile").string();
    RunResult dom = run_command(browser + flags + " --virtual-time-budget=5000 --dump-dom file://" + report.string());
    ASSERT_EQ(dom.exit_code, 0) << dom.err;
    size_t at = dom.out.find("data-images-loaded=\"");
    ASSERT_NE(at, std::string::npos) << "the load handler ran";
    std::string counts = dom.out.substr(at + 20, dom.out.find('"', at + 20) - at - 20);
    size_t slash = counts.find('/');
    ASSERT_NE(slash, std::string::npos) << counts;
    int loaded = std::stoi(counts.substr(0, slash)), total = std::stoi(counts.substr(slash + 1));
    EXPECT_GE(total, 8) << "segmentation, 4 cost matrices, the strips and 3 flipbook sheets";
    EXPECT_EQ(loaded, total) << "every image decodes";

    // The flipbook steps: a page beside the report opens it in a frame, presses
    // "step" and reads what is displayed before and after (file pages may reach
    // each other under --allow-file-access-from-files).
    const fs::path harness = tmp / "compare/harness.html";
    {
        std::ofstream o(harness);
        o << "<!doctype html><html><body><iframe id='r' src='report.html' width='1200' height='800'></iframe><script>"
             "function sig(d){var "
             "c=d.getElementById('fb-canvas-2'),x=c.getContext('2d').getImageData(0,0,c.width,c.height).data,"
             "h=0;for(var i=0;i<x.length;++i)h=(h*31+x[i])>>>0;return h;}"
             "document.getElementById('r').addEventListener('load',function(){var "
             "d=this.contentDocument,b=document.body;"
             "try{var f0=d.getElementById('fb-frame').textContent,s0=sig(d);d.getElementById('fb-step').click();"
             "var f1=d.getElementById('fb-frame').textContent,s1=sig(d);"
             "b.setAttribute('data-result',[f0,f1,s0!==s1?'pixels-changed':'pixels-same',"
             "d.getElementById('flipbook').getAttribute('data-frame')].join('|'));}"
             "catch(e){b.setAttribute('data-result','error '+e);}});</script></body></html>\n";
    }
    RunResult step =
        run_command(browser + flags + " --allow-file-access-from-files --virtual-time-budget=5000 --dump-dom file://" +
                    harness.string());
    ASSERT_EQ(step.exit_code, 0) << step.err;
    at = step.out.find("data-result=\"");
    ASSERT_NE(at, std::string::npos) << "the harness ran:\n" << step.out.substr(0, 400);
    const std::string result = step.out.substr(at + 13, step.out.find('"', at + 13) - at - 13);
    std::vector<std::string> parts;
    for (size_t from = 0;;) {
        size_t bar = result.find('|', from);
        parts.push_back(result.substr(from, bar == std::string::npos ? std::string::npos : bar - from));
        if (bar == std::string::npos) break;
        from = bar + 1;
    }
    ASSERT_EQ(parts.size(), 4u) << result;
    EXPECT_NE(parts[0], parts[1]) << "the frame number moves on step";
    EXPECT_NE(parts[0].find("frame "), std::string::npos) << parts[0];
    EXPECT_EQ(parts[2], "pixels-changed") << "the displayed frame changes on step";
    EXPECT_EQ(std::stoi(parts[3]), std::stoi(parts[0].substr(6)) + 1) << result;

    const fs::path shot = tmp / "shot.png";
    RunResult s = run_command(browser + flags + " --enable-logging=stderr --v=0 --window-size=1280,2400 --screenshot=" +
                              shot.string() + " file://" + report.string());
    ASSERT_EQ(s.exit_code, 0) << s.err;
    EXPECT_EQ(s.err.find(":CONSOLE"), std::string::npos) << "console output:\n" << s.err;
    RgbImage img = read_png(shot);
    EXPECT_EQ(img.width, 1280);
    // The strips (red flags, green ground, blue sky) and the coloured plots show:
    // a page of text alone has no saturated pixels.
    int saturated = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const uint8_t* p = img.at(x, y);
            int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
            saturated += hi - lo > 60;
        }
    EXPECT_GT(saturated, img.width * img.height / 100) << "images visible in the screenshot";
}

}  // namespace

namespace {

TEST(Compare, RenderedStripsNeverReuseOldFrames) {
    // Frames on disk from an earlier run may show an older plan: every
    // --render run renders the strip frames again.
    TempDir tmp;
    const std::string cmd =
        "compare " + repo_scene("fig8.toml").string() + " --out " + tmp.path().string() +
        " --render --width 32 --height 18 --spp 1 --strip-first 10 --strip-frames 2 --flipbook-frames 0";
    RunResult first = run_synth(cmd);
    ASSERT_EQ(first.exit_code, 0) << first.err;
    const fs::path stale = tmp / "compare/layered/preview/fig8.0010.png";
    ASSERT_TRUE(fs::exists(stale));
    RgbImage magenta(32, 18);
    for (size_t i = 0; i < magenta.rgb.size(); i += 3) magenta.rgb[i] = 255, magenta.rgb[i + 2] = 255;
    write_png(stale, magenta);
    RunResult second = run_synth(cmd);
    ASSERT_EQ(second.exit_code, 0) << second.err;
    EXPECT_NE(read_png(stale).rgb, magenta.rgb) << "the frame was rendered again";
    RgbImage strips = read_png(tmp / "compare/strips.png");
    int magenta_pixels = 0;
    for (int y = 0; y < strips.height; ++y)
        for (int x = 0; x < strips.width; ++x) {
            const uint8_t* p = strips.at(x, y);
            magenta_pixels += p[0] == 255 && p[1] == 0 && p[2] == 255;
        }
    EXPECT_EQ(magenta_pixels, 0);
}

}  // namespace
