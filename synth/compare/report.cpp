#include "compare/report.h"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <sstream>

#include "analysis/images.h"
#include "base/enum_names.h"
#include "base/error.h"
#include "base/file_util.h"
#include "base/log.h"
#include "compare/figures.h"
#include "compare/font.h"

extern char** environ;

namespace synth {

namespace fs = std::filesystem;

namespace {

// One colour per method (layered, traditional, naive), the same in every plot and the table.
constexpr std::array METHOD_COLORS = {"#1f77b4", "#d62728", "#8c8c8c"};
static_assert(METHOD_COLORS.size() == enum_count(SynthMethod::naive));

const char* method_color(SynthMethod m) { return enum_entry(METHOD_COLORS, m, "#000"); }

std::string hex_color(std::array<uint8_t, 3> c) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c[0], c[1], c[2]);
    return buf;
}

std::string fmt(double v, int digits = 3) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

std::string html_escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        switch (c) {
            case '&':
                o += "&amp;";
                break;
            case '<':
                o += "&lt;";
                break;
            case '>':
                o += "&gt;";
                break;
            case '"':
                o += "&quot;";
                break;
            default:
                o += c;
        }
    }
    return o;
}

std::string base64(const std::string& in) {
    static const char* T = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((in.size() + 2) / 3 * 4);
    size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
        uint32_t v = uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8 | uint8_t(in[i + 2]);
        for (int s = 18; s >= 0; s -= 6) out += T[(v >> s) & 63];
    }
    if (i < in.size()) {
        uint32_t v = uint32_t(uint8_t(in[i])) << 16 | (i + 1 < in.size() ? uint32_t(uint8_t(in[i + 1])) << 8 : 0);
        out += T[(v >> 18) & 63];
        out += T[(v >> 12) & 63];
        out += i + 1 < in.size() ? T[(v >> 6) & 63] : '=';
        out += '=';
    }
    return out;
}

// A minimal line-plot builder: axes with ticks, polylines, reference lines, a legend.
class SvgPlot {
public:
    /// With `log_y` the y axis is logarithmic (y0 > 0): pops hundreds of times the
    /// natural level and the natural level itself stay readable in one plot.
    SvgPlot(std::string title, std::string xlabel, std::string ylabel, double x0, double x1, double y0, double y1,
            bool log_y = false)
        : m_x0(x0), m_x1(x1 > x0 ? x1 : x0 + 1), m_y0(y0), m_y1(y1 > y0 ? y1 : y0 + 1), m_log(log_y && y0 > 0) {
        m_body << "<text x='" << W / 2 << "' y='18' text-anchor='middle' font-size='14' font-weight='bold'>"
               << html_escape(title) << "</text>";
        m_body << "<text x='" << (L + (W - R)) / 2 << "' y='" << H - 6 << "' text-anchor='middle' font-size='12'>"
               << html_escape(xlabel) << "</text>";
        m_body << "<text transform='translate(14," << (T + (H - B)) / 2 << ") rotate(-90)' text-anchor='middle' "
               << "font-size='12'>" << html_escape(ylabel) << "</text>";
        m_body << "<rect x='" << L << "' y='" << T << "' width='" << W - L - R << "' height='" << H - T - B
               << "' fill='none' stroke='#444'/>";
        ticks();
    }

    double px(double x) const { return L + (x - m_x0) / (m_x1 - m_x0) * (W - L - R); }
    double py(double y) const {
        double u = m_log ? std::log(std::clamp(y, m_y0, m_y1) / m_y0) / std::log(m_y1 / m_y0)
                         : (std::clamp(y, m_y0, m_y1) - m_y0) / (m_y1 - m_y0);
        return H - B - u * (H - T - B);
    }

    /// Points with NaN y break the line.
    void line(const std::vector<std::array<double, 2>>& pts, const std::string& color, double width = 1.5,
              const std::string& dash = "") {
        std::string cur;
        auto flush = [&] {
            if (cur.empty()) return;
            m_body << "<polyline fill='none' stroke='" << color << "' stroke-width='" << width << "'"
                   << (dash.empty() ? "" : " stroke-dasharray='" + dash + "'") << " points='" << cur << "'/>";
            cur.clear();
        };
        for (const auto& p : pts) {
            if (std::isnan(p[1])) {
                flush();
                continue;
            }
            cur += fmt(px(p[0]), 6) + "," + fmt(py(p[1]), 6) + " ";
        }
        flush();
    }
    void dots(const std::vector<std::array<double, 2>>& pts, const std::string& color, double r = 2.5) {
        for (const auto& p : pts)
            m_body << "<circle cx='" << fmt(px(p[0]), 6) << "' cy='" << fmt(py(p[1]), 6) << "' r='" << r << "' fill='"
                   << color << "'/>";
    }
    void hline(double y, const std::string& color, const std::string& label) {
        m_body << "<line x1='" << L << "' x2='" << W - R << "' y1='" << fmt(py(y), 6) << "' y2='" << fmt(py(y), 6)
               << "' stroke='" << color << "' stroke-dasharray='4 3'/>";
        m_body << "<text x='" << W - R - 4 << "' y='" << fmt(py(y) - 3, 6)
               << "' text-anchor='end' font-size='11' fill='" << color << "'>" << html_escape(label) << "</text>";
    }
    void vband(double xa, double xb, const std::string& color) {
        m_body << "<rect x='" << fmt(px(xa), 6) << "' y='" << T << "' width='" << fmt(px(xb) - px(xa), 6)
               << "' height='" << H - T - B << "' fill='" << color << "' opacity='0.15'/>";
    }
    void legend(const std::vector<std::pair<std::string, std::string>>& entries) {
        double x = L + 8;
        for (const auto& [label, color] : entries) {
            m_body << "<rect x='" << x << "' y='" << T + 6 << "' width='14' height='4' fill='" << color << "'/>";
            m_body << "<text x='" << x + 18 << "' y='" << T + 12 << "' font-size='11'>" << html_escape(label)
                   << "</text>";
            x += 26 + 6.5 * double(label.size());
        }
    }
    /// Markup added as is (the flipbook's cursor).
    void raw(const std::string& markup) { m_body << markup; }
    static constexpr int top() { return T; }
    static constexpr int bottom() { return H - B; }
    std::string str(const std::string& id = "") const {
        std::ostringstream o;
        o << "<svg xmlns='http://www.w3.org/2000/svg'" << (id.empty() ? "" : " id='" + id + "'") << " viewBox='0 0 "
          << W << " " << H << "' width='" << W << "' height='" << H
          << "' font-family='sans-serif'><rect width='100%' height='100%' fill='white'/>" << m_body.str() << "</svg>\n";
        return o.str();
    }

private:
    static constexpr int W = 900, H = 320, L = 60, R = 16, T = 28, B = 40;

    static double nice_step(double range) {
        double raw = range / 6, mag = std::pow(10.0, std::floor(std::log10(raw)));
        for (double m : {1.0, 2.0, 5.0, 10.0})
            if (raw <= m * mag) return m * mag;
        return 10 * mag;
    }
    void ticks() {
        double sx = nice_step(m_x1 - m_x0), sy = nice_step(m_y1 - m_y0);
        for (double x = std::ceil(m_x0 / sx) * sx; x <= m_x1 + 1e-9; x += sx)
            m_body << "<line x1='" << fmt(px(x), 6) << "' x2='" << fmt(px(x), 6) << "' y1='" << H - B << "' y2='"
                   << H - B + 4 << "' stroke='#444'/><text x='" << fmt(px(x), 6) << "' y='" << H - B + 16
                   << "' text-anchor='middle' font-size='11'>" << fmt(x, 6) << "</text>";
        std::vector<double> ys;
        if (m_log) {
            for (double mag = std::pow(10.0, std::floor(std::log10(m_y0))); mag <= m_y1; mag *= 10)
                for (double m : {1.0, 2.0, 5.0})
                    if (m * mag >= m_y0 * (1 - 1e-9) && m * mag <= m_y1 * (1 + 1e-9)) ys.push_back(m * mag);
        } else {
            for (double y = std::ceil(m_y0 / sy) * sy; y <= m_y1 + 1e-9; y += sy) ys.push_back(y);
        }
        for (double y : ys)
            m_body << "<line x1='" << L - 4 << "' x2='" << L << "' y1='" << fmt(py(y), 6) << "' y2='" << fmt(py(y), 6)
                   << "' stroke='#444'/><text x='" << L - 6 << "' y='" << fmt(py(y) + 4, 6)
                   << "' text-anchor='end' font-size='11'>" << fmt(y, 6) << "</text>";
    }

    double m_x0, m_x1, m_y0, m_y1;
    bool m_log;
    std::ostringstream m_body;
};

const MethodResult* find_method(const CompareResult& r, SynthMethod m) {
    for (const MethodResult& mr : r.methods)
        if (mr.method == m) return &mr;
    return nullptr;
}

std::string file_stem_safe(const std::string& s) {
    std::string o;
    for (char c : s) o += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
    return o;
}

int run_process(const std::vector<std::string>& args) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

}  // namespace

std::string timeline_svg(const CompareResult& r) {
    int src_frames = 1;
    for (const MethodResult& m : r.methods)
        for (const auto& w : m.track.walks)
            for (int32_t f : w) src_frames = std::max(src_frames, f + 1);
    SvgPlot plot("Instance " + std::to_string(r.strip_instance) + ": output frame -> source frame", "output frame",
                 "source frame", 0, std::max(1, r.frames - 1), 0, src_frames - 1);
    plot.vband(r.strip_first - 0.5, r.strip_first + r.strip_frames - 0.5, "#ffbf00");
    std::vector<std::pair<std::string, std::string>> legend;
    for (const MethodResult& m : r.methods) {
        const bool layered = m.method == SynthMethod::layered;
        for (size_t g = 0; g < m.track.walks.size(); ++g) {
            const auto& w = m.track.walks[g];
            std::string color =
                layered && m.track.walks.size() > 1 ? hex_color(group_color(int(g))) : method_color(m.method);
            std::vector<std::array<double, 2>> pts, jumps;
            for (size_t t = 0; t < w.size(); ++t) {
                if (t > 0 && w[t] != w[t - 1] + 1) {
                    pts.push_back({double(t), NAN});  // a jump breaks the line
                    jumps.push_back({double(t), double(w[t])});
                }
                pts.push_back({double(t), double(w[t])});
            }
            plot.line(pts, color, layered ? 1.6 : 1.2, m.method == SynthMethod::naive ? "5 3" : "");
            plot.dots(jumps, color, 2.2);
            std::string label = std::string(to_string(m.method)) +
                                (layered && m.track.walks.size() > 1 ? " group " + std::to_string(g) : "");
            legend.push_back({label, color});
        }
    }
    plot.legend(legend);
    return plot.str();
}

std::string acceleration_svg(const CompareResult& r) {
    double ymax = 3;
    for (const MethodResult& m : r.methods)
        for (float a : m.track.accel) ymax = std::max(ymax, double(a) * 1.2);
    SvgPlot plot("Instance " + std::to_string(r.strip_instance) + ": acceleration a_t / a_src (log scale)",
                 "output frame", "a_t / a_src", 0, std::max(1, r.frames - 1), 0.05, ymax, true);
    plot.vband(r.strip_first - 0.5, r.strip_first + r.strip_frames - 0.5, "#ffbf00");
    plot.hline(1, "#2ca02c", "source's natural level (99th percentile)");
    plot.hline(2, "#ff7f0e", "pop threshold 2 a_src");
    std::vector<std::pair<std::string, std::string>> legend;
    for (const MethodResult& m : r.methods) {
        std::vector<std::array<double, 2>> pts, marks;
        for (size_t t = 1; t + 1 < m.track.accel.size(); ++t) pts.push_back({double(t), double(m.track.accel[t])});
        for (int t : m.track.transition_frames)
            if (t >= 1 && size_t(t) + 1 < m.track.accel.size())
                marks.push_back({double(t), double(m.track.accel[size_t(t)])});
        plot.line(pts, method_color(m.method), 1.2);
        plot.dots(marks, method_color(m.method), 2.5);
        legend.push_back({std::string(to_string(m.method)) + " (dots: transitions)", method_color(m.method)});
    }
    plot.legend(legend);
    return plot.str();
}

std::string transition_profile_svg(const CompareResult& r) {
    double ymax = 2.5;
    int radius = 0;
    for (const MethodResult& m : r.methods) {
        radius = std::max(radius, int(m.measures.profile.size()) / 2);
        for (float a : m.measures.profile) ymax = std::max(ymax, double(a) * 1.1);
    }
    SvgPlot plot("Mean acceleration around transitions, sampled instances (log scale)",
                 "output frames from the transition", "mean a_t / a_src", -radius, radius, 0.05, ymax, true);
    plot.hline(1, "#2ca02c", "natural level");
    std::vector<std::pair<std::string, std::string>> legend;
    for (const MethodResult& m : r.methods) {
        std::vector<std::array<double, 2>> pts;
        int R = int(m.measures.profile.size()) / 2;
        for (int d = -R; d <= R; ++d) pts.push_back({double(d), double(m.measures.profile[size_t(d + R)])});
        plot.line(pts, method_color(m.method), 1.8);
        plot.dots(pts, method_color(m.method), 2.0);
        legend.push_back(
            {std::string(to_string(m.method)) + " (" + std::to_string(m.measures.profile_transitions) + " transitions)",
             method_color(m.method)});
    }
    plot.legend(legend);
    return plot.str();
}

namespace {

// What a reader needs to read one layer's matrix.
std::string cost_caption(const MotionGraph& g, const MotionGraph& whole, size_t taken, const char* taken_by,
                         const std::string& what) {
    const CostSummary cs = summarize_costs(g, &whole);
    std::ostringstream c;
    c << what << ": D(p, q), the cost of showing source frame q's successor after frame p (row p, column q), "
      << "grey from 0 (black) to the largest (white) on a square-root scale; the colour bar reads it in this "
      << "layer's natural step (the mean D of playing on, p &rarr; p + 1). " << g.transitions.size()
      << " graph transitions (red dots: local minima of D under " << fmt(g.threshold_used, 3) << " natural steps), "
      << taken << " of them taken by " << taken_by << " (yellow rings).";
    if (cs.still) {
        const double share = whole.frame_step_cost > 0 ? g.frame_step_cost / whole.frame_step_cost : 0.0;
        c << " <b>Uniform layer:</b> this group "
          << (share > 0 ? "barely moves (its natural step costs " + fmt(share, 2) + " of the whole mesh's)"
                        : std::string("does not move at all"))
          << ", so every frame looks like every other: the matrix is flat (its graph keeps only what it needs, "
             "the rest tinted blue) and any jump it takes is invisible.";
    } else if (cs.uniform)
        c << " <b>Uniform layer:</b> away from the diagonal every frame is about as far from every other (the middle "
             "80% of D lies within "
          << fmt(100 * cs.spread, 2) << "% of its median, " << fmt(cs.median_ratio, 3)
          << " natural steps): the group's motion does not repeat, so the graph finds few distinctly cheap jumps "
             "and those it has cost about as much as any other.";
    else
        c << " Median D off the diagonal: " << fmt(cs.median_ratio, 3) << " natural steps.";
    return c.str();
}

}  // namespace

std::vector<ReportPicture> write_compare_pictures(const PreparedScene& scene, const CompareResult& r) {
    std::vector<ReportPicture> pics;
    const MethodResult* layered = find_method(r, SynthMethod::layered);
    const MethodResult* traditional = find_method(r, SynthMethod::traditional);
    for (size_t t = 0; t < scene.templates.size(); ++t) {
        const SceneTemplate& st = scene.templates[t];
        const std::string name = scene.desc.templates[t].name, stem = file_stem_safe(name);
        const int groups = st.analysis.num_groups();
        fs::path seg = r.dir / ("segmentation_" + stem + ".png");
        write_png(seg, segmentation_figure(render_segmentation(st.anim, st.analysis.seg.group_of_vertex),
                                           group_stats(st.anim, st.analysis.seg.group_of_vertex, groups), st.anim.fps));
        pics.push_back(
            {seg, name + ": segmentation",
             std::to_string(groups) +
                 " vertex groups (colours) on source frame 0, seen along its thinnest "
                 "axis. Legend: vertices per group and their mean motion, the mean distance a vertex moves "
                 "from one source frame to the next (in the clip's units; per second at its frame rate). Each "
                 "group is one layer below.",
             "segmentation"});
        for (int g = 0; g < groups; ++g) {
            const MotionGraph& graph = st.analysis.layers[size_t(g)];
            std::vector<std::array<int32_t, 2>> taken;
            if (layered && t < layered->measures.taken.size() && size_t(g) < layered->measures.taken[t].size())
                taken = layered->measures.taken[t][size_t(g)];
            fs::path p = r.dir / ("cost_" + stem + "_group" + std::to_string(g) + ".png");
            write_png(p, cost_matrix_figure(graph, taken, name + ": layer " + std::to_string(g), "LAYERED"));
            pics.push_back({p, name + ": layer " + std::to_string(g),
                            cost_caption(graph, st.analysis.whole, taken.size(), "layered",
                                         "Group " + std::to_string(g) + " (" +
                                             std::to_string(st.analysis.group_sizes()[size_t(g)]) + " vertices)"),
                            "cost"});
        }
        std::vector<std::array<int32_t, 2>> taken;
        if (traditional && t < traditional->measures.taken.size() && !traditional->measures.taken[t].empty())
            taken = traditional->measures.taken[t][0];
        fs::path p = r.dir / ("cost_" + stem + "_whole.png");
        write_png(p, cost_matrix_figure(st.analysis.whole, taken, name + ": whole mesh", "TRADITIONAL"));
        pics.push_back({p, name + ": whole mesh",
                        cost_caption(st.analysis.whole, st.analysis.whole, taken.size(), "traditional",
                                     "All " + std::to_string(st.anim.num_vertices) + " vertices"),
                        "cost"});
    }
    auto svg = [&](const std::string& file, const std::string& body, const std::string& title,
                   const std::string& caption, const std::string& section) {
        write_file_atomic(r.dir / file, body);
        pics.push_back({r.dir / file, title, caption, section});
    };
    svg("timeline.svg", timeline_svg(r), "Timelines",
        "The source frame each group shows at each output frame; dots mark transitions, the band the strip frames.",
        "timeline");
    svg("acceleration.svg", acceleration_svg(r), "Acceleration",
        "Per-frame acceleration of one instance against the source's natural level.", "acceleration");
    svg("transitions.svg", transition_profile_svg(r), "Around transitions",
        "Acceleration averaged over every transition of the sampled instances, aligned at the transition.",
        "acceleration");
    return pics;
}

namespace {

// A caption line per jump of `track` at output frame t: "G1: 120->45" (the
// whole mesh: "ALL: ...").
std::vector<std::string> jump_lines(const InstanceTrack& track, int t, bool by_group) {
    std::vector<std::string> lines;
    for (const TrackJump& j : track.jumps)
        if (j.frame == t)
            lines.push_back((by_group ? "G" + std::to_string(j.group) : std::string("ALL")) + ": " +
                            std::to_string(j.from) + "->" + std::to_string(j.to));
    return lines;
}

std::string frame_range(int first, int count) {
    return std::to_string(first) + "-" + std::to_string(first + count - 1);
}

}  // namespace

RenderedFrames render_strips(const fs::path& scene_file, const CompareResult& r, const CompareOptions& opt) {
    fs::path exe = opt.render_exe;
    if (exe.empty()) {
        std::error_code ec;
        exe = fs::read_symlink("/proc/self/exe", ec).parent_path() / "backlot-render";
    }
    if (!fs::exists(exe))
        fail(Exit::no_input, FileLoc{exe.string()}, "--render needs backlot-render beside backlot-synth");
    // One contiguous range holds the strips and the flipbook; naive adds the wrap.
    int first = r.strip_first, last = r.strip_first + r.strip_frames - 1;
    if (r.flipbook_frames > 0)
        first = std::min(first, r.flipbook_first), last = std::max(last, r.flipbook_first + r.flipbook_frames - 1);
    std::vector<std::string> camera;
    if (r.camera) {
        auto num = [](double v) { return fmt(v, 9); };
        const CloseupCamera& c = *r.camera;
        camera = {"--vp",  num(c.position[0]), num(c.position[1]), num(c.position[2]),
                  "--vi",  num(c.look_at[0]),  num(c.look_at[1]),  num(c.look_at[2]),
                  "--vu",  num(c.up[0]),       num(c.up[1]),       num(c.up[2]),
                  "--fov", num(c.fov_deg)};
    }
    std::vector<std::map<int, RgbImage>> shots(r.methods.size());
    for (size_t k = 0; k < r.methods.size(); ++k) {
        const MethodResult& m = r.methods[k];
        const fs::path dir = m.plan_path.parent_path();
        std::vector<int> frames;
        for (int f = first; f <= last; ++f) frames.push_back(f);
        std::string range = frame_range(first, last - first + 1);
        if (m.method == SynthMethod::naive && r.wrap_first >= 0) {
            range += "," + frame_range(r.wrap_first, r.strip_frames);
            for (int f = r.wrap_first; f < r.wrap_first + r.strip_frames; ++f) frames.push_back(f);
        }
        info("rendering frames ", range, " for ", to_string(m.method));
        // No --skip-existing: frames left by an earlier run may show an older plan.
        std::vector<std::string> args = {exe.string(), scene_file.string(),
                                         "--method",   to_string(m.method),
                                         "--out",      dir.string(),
                                         "--frames",   range,
                                         "--width",    std::to_string(opt.render_width),
                                         "--height",   std::to_string(opt.render_height),
                                         "--spp",      std::to_string(opt.render_spp),
                                         "-q"};
        args.insert(args.end(), camera.begin(), camera.end());
        int rc = run_process(args);
        if (rc != 0)
            fail(Exit::internal, FileLoc{exe.string()}, "rendering the ", to_string(m.method), " frames failed (exit ",
                 rc, ")");
        for (int f : frames) {
            if (shots[k].count(f)) continue;
            char buf[32];
            std::snprintf(buf, sizeof buf, ".%04d.png", f);
            shots[k][f] = read_png(dir / "preview" / (r.scene_name + buf));
        }
    }

    // ---- strips: the source around its wrap, then one row per method
    std::vector<StripRow> rows;
    const MethodResult* naive = find_method(r, SynthMethod::naive);
    if (naive && r.wrap_first >= 0) {
        const size_t k = size_t(naive - r.methods.data());
        StripRow row{"source\nlooped", {}};
        for (int t = r.wrap_first; t < r.wrap_first + r.strip_frames; ++t) {
            StripCell c;
            c.image = shots[k].at(t);
            const auto& w = naive->track.walks.empty() ? std::vector<int32_t>{} : naive->track.walks[0];
            c.lines = {"SRC " + (size_t(t) < w.size() ? std::to_string(w[size_t(t)]) : std::string("?"))};
            for (const std::string& l : jump_lines(naive->track, t, false)) c.lines.push_back("WRAP " + l.substr(5));
            c.marked = c.lines.size() > 1;
            row.cells.push_back(std::move(c));
        }
        rows.push_back(std::move(row));
    }
    for (size_t k = 0; k < r.methods.size(); ++k) {
        const MethodResult& m = r.methods[k];
        StripRow row{to_string(m.method), {}};
        for (int t = r.strip_first; t < r.strip_first + r.strip_frames; ++t) {
            StripCell c;
            c.image = shots[k].at(t);
            c.lines = {"FRAME " + std::to_string(t)};
            for (const std::string& l : jump_lines(m.track, t, m.method == SynthMethod::layered)) c.lines.push_back(l);
            c.marked = c.lines.size() > 1;
            row.cells.push_back(std::move(c));
        }
        rows.push_back(std::move(row));
    }
    RenderedFrames out;
    out.strips = r.dir / "strips.png";
    write_png(out.strips, compose_strips(rows));

    // ---- flipbook sprite sheets: small frames, one sheet per method
    if (r.flipbook_frames > 0) {
        const int factor = opt.render_width > 256 ? 2 : 1;
        out.columns = 8;
        out.display_scale = factor;
        for (size_t k = 0; k < r.methods.size(); ++k) {
            std::vector<RgbImage> frames;
            for (int t = r.flipbook_first; t < r.flipbook_first + r.flipbook_frames; ++t)
                frames.push_back(downscale(shots[k].at(t), factor));
            out.frame_width = frames[0].width, out.frame_height = frames[0].height;
            fs::path p = r.dir / ("flipbook_" + std::string(to_string(r.methods[k].method)) + ".png");
            write_png(p, sprite_sheet(frames, out.columns));
            out.sprites.push_back(p);
        }
    }
    return out;
}

namespace {

struct MetricInfo {
    const char* key;  // dotted path in a method's object of metrics.json
    const char* label;
    int better;              // -1 lower, +1 higher, 0 neither
    const char* definition;  // HTML
};

// Every metric compare writes, and those its neighbours add (oracle,
// optimality_gap); a key not listed still gets a row.
const MetricInfo METRICS[] = {
    {"pop_ratio", "pop ratio", -1,
     "max<sub>t</sub> a<sub>t</sub> / a<sub>src</sub> per instance: a<sub>t</sub> is the RMS over vertices of "
     "&#8214;x<sub>t+1</sub> &minus; 2x<sub>t</sub> + x<sub>t&minus;1</sub>&#8214; (template space), a<sub>src</sub> "
     "the "
     "99th percentile of a<sub>t</sub> over the source clip. Natural playback is about 1; a visible pop is many times "
     "it."},
    {"pop_ratio.median", "pop ratio, median", -1, "median over the sampled instances of the pop ratio."},
    {"pop_ratio.mean", "pop ratio, mean", -1, "mean over the sampled instances of the pop ratio."},
    {"pop_ratio.max", "pop ratio, max", -1,
     "the largest pop ratio of any sampled instance: the worst pop of the scene."},
    {"pop_ratio.fraction_over_2x", "popped fraction", -1,
     "fraction of the sampled instances' frames with a<sub>t</sub> &gt; 2 a<sub>src</sub>."},
    {"pop_ratio.sampled_instances", "sampled instances", 0,
     "instances whose vertices were evaluated for the per-vertex metrics (at most <code>--sampled</code>, evenly "
     "spaced); the other metrics use every instance."},
    {"pop_frames", "pop frames", -1,
     "frames of the sampled instances with a<sub>t</sub> &gt; 2 a<sub>src</sub>, counted."},
    {"seam_stretch", "seam stretch", -1,
     "over mesh edges whose two vertices lie in different groups: how far the edge's length leaves the range it takes "
     "in the source, over its rest length. 0 by construction for one-group methods."},
    {"seam_stretch.mean", "seam stretch, mean", -1, "mean over seam edges and frames (see seam stretch)."},
    {"seam_stretch.max", "seam stretch, max", -1, "largest over seam edges and frames (see seam stretch)."},
    {"constraint_error", "constraint error", -1,
     "mean over instances and output frames of &#8214;c &minus; &#265;&#8214;: the arrow (strength &times; direction) "
     "the shown source frame was recorded under against the arrow the scene asks for there. 0 where the scene sets no "
     "force or the source carries no metadata."},
    {"transitions_per_instance", "transitions per instance", 0,
     "jumps per instance, summed over its groups: a piece that does not continue with the source's next frame (a "
     "looping clip's wrap is none)."},
    {"transitions", "transitions", 0, "the same count as transitions per instance, under compare's older name."},
    {"mean_cost_ratio", "cost of the jumps taken", -1,
     "mean over the transitions taken of their cost D over the layer's natural step (the mean D of playing on); a jump "
     "no graph holds (naive's wrap) is costed by the pose distance it makes over the mean step."},
    {"graph_transitions_per_layer", "graph transitions per layer", 0,
     "transitions (non-natural edges between kept frames) in each graph the method walks, averaged over layers; naive "
     "walks no graph."},
    {"graph_cost_ratio", "cost of the graph's transitions", 0,
     "mean D of those graph transitions over the natural step."},
    {"max_overlap_run", "longest overlap with the nearest neighbour", -1,
     "longest run of consecutive output frames in which an instance and its nearest neighbour show the same source "
     "frames (frames); the paper wants none of 100 or more."},
    {"max_overlap_run_checked", "longest overlap, as checked", -1,
     "the same run counted only inside pieces of at least <code>overlap_piece</code> frames, as synthesis's neighbour "
     "check counts it."},
    {"overlap_pairs_over_limit", "instances over the overlap limit", -1,
     "instances whose run with their nearest neighbour reaches the scene's <code>overlap_run</code> limit."},
    {"coverage", "coverage", +1, "fraction of the source frames shown at least once, over all instances and groups."},
    {"foot_sliding_mps", "foot sliding (m/s)", -1,
     "mean ground speed of feet in contact, dynamic templates; empty where no ground contact was measured."},
    {"foot_contacts", "foot contacts", 0, "foot-contact frames measured for foot sliding."},
    {"energy", "energy E", -1,
     "mean per instance of the objective synthesis minimises, E = &Sigma;D + &alpha; &Sigma;&#8214;c &minus; "
     "&#265;&#8214; + &beta; T (T transitions); comparable between methods of one scene."},
    {"optimality_gap", "optimality gap", -1,
     "how far the plan's E lies above the exact optimum from the same starts where one is known: "
     "(E<sub>plan</sub> &minus; E<sub>opt</sub>) / E<sub>opt</sub>; 0 is optimal. Naive (no search) has none. "
     "A walk whose E is already under 0.02 per frame is kept unsearched, so where there is little to steer (no "
     "wind) the gap can be large while E itself is a few thousandths per frame."},
    {"optimality_gap.gap", "optimality gap", -1,
     "(E<sub>plan</sub> &minus; E<sub>opt</sub>) / E<sub>opt</sub> over the instances checked: how far the plan's "
     "energy lies above the exact optimum from the same starts; 0 is optimal."},
    {"optimality_gap.plan_energy", "E of the plan (checked instances)", -1,
     "the energy E of the checked instances' walks in this plan."},
    {"optimality_gap.optimal_energy", "E of the exact optimum", 0,
     "the exact minimum of E over all walks from the same starts (dynamic programming), smoothness as in E."},
    {"optimality_gap.instances", "instances checked for optimality", 0,
     "instances whose walks were compared with the exact optimum."},
    {"oracle", "oracle", 0,
     "the best-matching source frame at every output frame, smoothness ignored: a bound no method can beat."},
    {"oracle.constraint_error", "constraint error of the oracle", -1,
     "constraint error when every output frame shows the source frame whose arrow best matches the target, ignoring "
     "smoothness: the lowest any playback of this source reaches."},
    {"seconds", "synthesis seconds", 0, "wall time of the method's synthesis on this machine."},
    {"plan_bytes", "plan size (bytes)", 0, "size of the method's plan.bin."},
};

const MetricInfo* metric_info(const std::string& path) {
    for (const MetricInfo& m : METRICS)
        if (path == m.key) return &m;
    return nullptr;
}

// The numeric leaves of `j` by dotted path; `order` gets each path once, in
// the order first met over every column.
void flatten(const nlohmann::ordered_json& j, const std::string& prefix, std::vector<std::string>& order,
             std::map<std::string, const nlohmann::ordered_json*>& leaves) {
    for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string path = prefix.empty() ? it.key() : prefix + "." + it.key();
        if (it->is_object()) {
            flatten(*it, path, order, leaves);
            continue;
        }
        if (!it->is_number() && !it->is_null() && !it->is_boolean()) continue;
        if (std::find(order.begin(), order.end(), path) == order.end()) order.push_back(path);
        leaves[path] = &*it;
    }
}

}  // namespace

std::string metrics_table_html(const nlohmann::ordered_json& metrics) {
    std::vector<std::string> columns;
    std::vector<std::map<std::string, const nlohmann::ordered_json*>> cells;
    std::vector<std::string> order;
    for (auto it = metrics.begin(); it != metrics.end(); ++it) {
        if (!it->is_object()) continue;
        columns.push_back(it.key());
        cells.emplace_back();
        flatten(*it, "", order, cells.back());
    }
    // A column flattens to the same paths as the methods' where it measures the
    // same thing: the oracle's constraint_error lands in the methods' row.
    auto is_method = [](const std::string& c) { return method_named(c).has_value(); };
    std::ostringstream h;
    h << "<table class='metrics'><tr><th>metric</th>";
    for (const std::string& c : columns) {
        std::string style;
        if (auto m = method_named(c)) style = std::string(" style='color:") + method_color(*m) + "'";
        h << "<th" << style << ">" << html_escape(c) << "</th>";
    }
    h << "<th class='def'>definition</th></tr>\n";
    std::string last_parent;
    for (const std::string& path : order) {
        const MetricInfo* info = metric_info(path);
        std::vector<std::string> values(columns.size());
        std::vector<double> nums(columns.size(), NAN);
        for (size_t c = 0; c < columns.size(); ++c) {
            auto at = cells[c].find(path);
            if (at == cells[c].end()) continue;
            const nlohmann::ordered_json& v = *at->second;
            if (v.is_number()) {
                nums[c] = v.get<double>();
                values[c] = fmt(nums[c], v.is_number_integer() ? 12 : 4);
            } else if (v.is_boolean()) {
                values[c] = v.get<bool>() ? "yes" : "no";
            } else {
                values[c] = "&mdash;";
            }
        }
        double best = NAN;
        if (info && info->better != 0)
            for (size_t c = 0; c < columns.size(); ++c)
                if (is_method(columns[c]) && std::isfinite(nums[c]))
                    best = std::isnan(best) ? nums[c]
                                            : (info->better < 0 ? std::min(best, nums[c]) : std::max(best, nums[c]));
        int present = 0;
        for (size_t c = 0; c < columns.size(); ++c) present += is_method(columns[c]) && !values[c].empty();
        h << "<tr><td>" << (info ? html_escape(info->label) : html_escape(path)) << "</td>";
        for (size_t c = 0; c < columns.size(); ++c)
            h << "<td"
              << (present > 1 && std::isfinite(best) && nums[c] == best && is_method(columns[c]) ? " class='best'" : "")
              << ">" << values[c] << "</td>";
        h << "<td class='def'>";
        // The first row of a group ("pop_ratio.median") defines the group too.
        const size_t dot = path.rfind('.');
        const std::string parent = dot == std::string::npos ? std::string() : path.substr(0, dot);
        const MetricInfo* group = parent.empty() ? nullptr : metric_info(parent);
        if (group && parent != last_parent)
            h << "<i>" << html_escape(group->label) << "</i>: " << group->definition << "<br>";
        last_parent = parent;
        if (info)
            h << info->definition << " <code class='key'>" << html_escape(path) << "</code>";
        else
            h << "<code>" << html_escape(path)
              << "</code> as metrics.json gives it (no definition is recorded for this key).";
        h << "</td></tr>\n";
    }
    h << "</table>\n";
    return h.str();
}

namespace {

// The flipbook's acceleration trace: the instance's a_t / a_src over the
// flipbook frames, a cursor at the frame shown; dragging on it scrubs.
std::string flipbook_accel_svg(const CompareResult& r) {
    const int f0 = r.flipbook_first, f1 = r.flipbook_first + r.flipbook_frames - 1;
    double ymax = 3;
    for (const MethodResult& m : r.methods)
        for (int t = f0; t <= f1 && size_t(t) < m.track.accel.size(); ++t)
            ymax = std::max(ymax, double(m.track.accel[size_t(t)]) * 1.2);
    SvgPlot plot("Instance " + std::to_string(r.strip_instance) + ": a_t / a_src over the flipbook (drag to scrub)",
                 "output frame", "a_t / a_src", f0, std::max(f1, f0 + 1), 0.05, ymax, true);
    plot.vband(r.strip_first - 0.5, r.strip_first + r.strip_frames - 0.5, "#ffbf00");
    plot.hline(1, "#2ca02c", "natural level");
    plot.hline(2, "#ff7f0e", "pop threshold");
    std::vector<std::pair<std::string, std::string>> legend;
    for (const MethodResult& m : r.methods) {
        std::vector<std::array<double, 2>> pts, marks;
        for (int t = std::max(1, f0); t <= f1 && size_t(t) + 1 < m.track.accel.size(); ++t)
            pts.push_back({double(t), double(m.track.accel[size_t(t)])});
        for (int t : m.track.transition_frames)
            if (t >= f0 && t <= f1 && t >= 1 && size_t(t) + 1 < m.track.accel.size())
                marks.push_back({double(t), double(m.track.accel[size_t(t)])});
        plot.line(pts, method_color(m.method), 1.4);
        plot.dots(marks, method_color(m.method), 3);
        legend.push_back({std::string(to_string(m.method)) + " (dots: transitions)", method_color(m.method)});
    }
    plot.legend(legend);
    plot.raw("<line id='fb-cursor' data-f0='" + std::to_string(f0) + "' data-f1='" +
             std::to_string(std::max(f1, f0 + 1)) + "' data-x0='" + fmt(plot.px(f0), 6) + "' data-x1='" +
             fmt(plot.px(std::max(f1, f0 + 1)), 6) + "' x1='" + fmt(plot.px(f0), 6) + "' x2='" + fmt(plot.px(f0), 6) +
             "' y1='" + std::to_string(SvgPlot::top()) + "' y2='" + std::to_string(SvgPlot::bottom()) +
             "' stroke='#000' stroke-width='2'/>");
    return plot.str("fb-accel");
}

// Plays the sprite sheets frame-synchronised; the cursor and the slider follow.
const char* FLIPBOOK_JS = R"JS(
(function(){
var fb=document.getElementById('flipbook');if(!fb)return;
var first=+fb.dataset.first,n=+fb.dataset.count,cols=+fb.dataset.cols,w=+fb.dataset.w,h=+fb.dataset.h,fps=+fb.dataset.fps;
var notes=JSON.parse(document.getElementById('fb-notes').textContent);
var views=[];for(var k=0;document.getElementById('fb-canvas-'+k);++k)views.push({c:document.getElementById('fb-canvas-'+k).getContext('2d'),s:document.getElementById('fb-sprite-'+k),t:document.getElementById('fb-note-'+k)});
var label=document.getElementById('fb-frame'),slider=document.getElementById('fb-slider'),play=document.getElementById('fb-play'),cursor=document.getElementById('fb-cursor');
var cur=0,timer=null;
function show(i){cur=((i%n)+n)%n;var sx=(cur%cols)*w,sy=Math.floor(cur/cols)*h;
for(var k=0;k<views.length;++k){var v=views[k];if(v.s.complete&&v.s.naturalWidth>0)v.c.drawImage(v.s,sx,sy,w,h,0,0,w,h);v.t.textContent=(notes[k]&&notes[k][cur])||'\u00a0';}
label.textContent='frame '+(first+cur)+'  ('+(cur+1)+' / '+n+')';slider.value=cur;fb.setAttribute('data-frame',first+cur);
if(cursor){var d=cursor.dataset,x=+d.x0+(first+cur-d.f0)*(d.x1-d.x0)/(d.f1-d.f0);cursor.setAttribute('x1',x);cursor.setAttribute('x2',x);}}
function pause(){if(timer){clearInterval(timer);timer=null;}play.textContent='play';}
play.addEventListener('click',function(){if(timer){pause();return;}timer=setInterval(function(){show(cur+1);},1000/Math.max(1,fps));play.textContent='pause';});
document.getElementById('fb-step').addEventListener('click',function(){pause();show(cur+1);});
document.getElementById('fb-back').addEventListener('click',function(){pause();show(cur-1);});
slider.addEventListener('input',function(){pause();show(+slider.value);});
var svg=document.getElementById('fb-accel');
function scrub(e){if(!cursor)return;var p=svg.createSVGPoint();p.x=e.clientX;p.y=e.clientY;var q=p.matrixTransform(svg.getScreenCTM().inverse()),d=cursor.dataset;
var f=Math.round(+d.f0+(q.x-d.x0)*(d.f1-d.f0)/(d.x1-d.x0));pause();show(Math.min(n-1,Math.max(0,f-first)));}
if(svg){svg.addEventListener('pointerdown',function(e){scrub(e);svg.setPointerCapture(e.pointerId);});svg.addEventListener('pointermove',function(e){if(e.buttons)scrub(e);});}
document.addEventListener('keydown',function(e){if(e.target&&e.target.tagName==='INPUT')return;if(e.key==='ArrowRight'){pause();show(cur+1);}else if(e.key==='ArrowLeft'){pause();show(cur-1);}else if(e.key===' '){e.preventDefault();play.click();}});
show(0);window.addEventListener('load',function(){show(cur);});
})();
)JS";

}  // namespace

namespace {

// A PNG file as a data: URI, so the page stands alone.
std::string png_data_uri(const fs::path& p) {
    std::vector<uint8_t> bytes = read_file_bytes(p, uint64_t(1) << 28);
    return "data:image/png;base64," + base64(std::string(bytes.begin(), bytes.end()));
}

// The flipbook: the methods' renders of the same frames in step, with their jumps and the acceleration trace.
void write_flipbook(std::ostream& h, const CompareResult& r, const ReportInputs& in) {
    const RenderedFrames& rf = in.rendered;
    h << "<h2>Flipbook: frames " << r.flipbook_first << "&ndash;" << r.flipbook_first + r.flipbook_frames - 1
      << "</h2>\n<div id='flipbook' data-first='" << r.flipbook_first << "' data-count='" << r.flipbook_frames
      << "' data-cols='" << rf.columns << "' data-w='" << rf.frame_width << "' data-h='" << rf.frame_height
      << "' data-fps='" << fmt(in.scene ? in.scene->desc.fps : 24.0, 6) << "'>\n<div class='fb-views'>";
    nlohmann::json notes = nlohmann::json::array();
    for (size_t k = 0; k < r.methods.size() && k < rf.sprites.size(); ++k) {
        const MethodResult& m = r.methods[k];
        h << "<div class='fb-view'><div class='fb-title' style='color:" << method_color(m.method) << "'>"
          << to_string(m.method) << "</div><canvas id='fb-canvas-" << k << "' width='" << rf.frame_width << "' height='"
          << rf.frame_height << "' style='width:" << rf.frame_width * rf.display_scale
          << "px;height:" << rf.frame_height * rf.display_scale << "px'></canvas><div class='fb-note' id='fb-note-" << k
          << "'></div></div>";
        nlohmann::json per = nlohmann::json::array();
        for (int t = r.flipbook_first; t < r.flipbook_first + r.flipbook_frames; ++t) {
            std::string s;
            for (const std::string& l : jump_lines(m.track, t, m.method == SynthMethod::layered))
                s += (s.empty() ? "" : "  ") + l;
            per.push_back(s);
        }
        notes.push_back(per);
    }
    h << "</div>\n<div class='fb-controls'><button id='fb-back'>&#9664; back</button><button id='fb-play'>play"
         "</button><button id='fb-step'>step &#9654;</button><input type='range' id='fb-slider' min='0' max='"
      << r.flipbook_frames - 1 << "' value='0'><span id='fb-frame'></span></div>\n";
    h << flipbook_accel_svg(r);
    for (size_t k = 0; k < rf.sprites.size(); ++k) {
        h << "<img class='sprite' id='fb-sprite-" << k << "' alt='flipbook frames of " << to_string(r.methods[k].method)
          << "' src='" << png_data_uri(rf.sprites[k]) << "'>";
    }
    // JSON inside a script element: "</" could end it early.
    std::string notes_text = notes.dump();
    for (size_t at = 0; (at = notes_text.find("</", at)) != std::string::npos;) notes_text.replace(at, 2, "<\\/");
    h << "<script type='application/json' id='fb-notes'>" << notes_text << "</script>\n";
    h << "<p class='note'>The three methods' renders of the same output frames, in step (the same camera as the "
         "strips; stored at "
      << (rf.display_scale > 1 ? "half size" : "full size")
      << "). Play/pause, step back and forward (or the arrow keys and space), or drag on the trace. Under each view, "
         "in red, the jumps of that frame (group: p&rarr;q). The trace is the instance's "
         "acceleration a<sub>t</sub> / a<sub>src</sub> (log scale); the black line is the frame shown, the band "
         "the strips' frames.</p></div>\n";
}

}  // namespace

void write_report_html(const fs::path& path, const CompareResult& r, const ReportInputs& in) {
    std::ostringstream h;
    auto image = [&](const fs::path& p, const std::string& alt, const std::string& cls) {
        h << "<img class='" << cls << "' alt='" << html_escape(alt) << "' src='" << png_data_uri(p) << "'>";
    };
    auto svg_inline = [&](const fs::path& p) {
        std::vector<uint8_t> bytes = read_file_bytes(p, uint64_t(1) << 28);
        h << std::string(bytes.begin(), bytes.end());
    };
    h << "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'><title>Backlot compare: "
      << html_escape(r.scene_name) << "</title>\n<style>"
      << "body{font-family:sans-serif;margin:24px;max-width:1400px;color:#222}"
      << "table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:4px 10px;text-align:right}"
      << "th:first-child,td:first-child{text-align:left}td.best{font-weight:bold;background:#e8f4e8}"
      << "td.def,th.def{text-align:left;font-size:12px;color:#444;max-width:560px}code.key{color:#888}"
      << "figure{display:inline-block;margin:8px;vertical-align:top}figcaption{font-size:12px;max-width:520px}"
      << "img.matrix{border:1px solid #999}"
      << "img.seg{max-width:520px;border:1px solid #999}img.strip{max-width:100%;border:1px solid #999}"
      << "#flipbook{border:1px solid #bbb;padding:10px;display:inline-block}.fb-view{display:inline-block;"
         "margin:0 8px 8px 0;vertical-align:top}.fb-view canvas{border:1px solid #999;display:block}"
      << ".fb-title{font-weight:bold}.fb-note{font-family:monospace;font-size:13px;color:#c00;min-height:1.3em}"
      << ".fb-controls{margin:6px 0}.fb-controls button{margin-right:6px}#fb-frame{font-family:monospace;"
         "margin-left:10px}#fb-slider{width:360px;vertical-align:middle}img.sprite{display:none}"
      << "p.note{font-size:13px;color:#555}</style></head>\n<body>\n";
    h << "<h1>Traditional vs layered motion graphs: " << html_escape(r.scene_name) << "</h1>\n";
    h << "<p>" << r.instances << " instances &times; " << r.frames << " output frames, seed " << r.seed
      << ". The three methods run on the same instances, constraints and seed: <b>naive</b> loops the source clip, "
         "<b>traditional</b> walks one motion graph of the whole mesh, <b>layered</b> walks one graph per vertex group "
         "(the paper's method).</p>\n";

    h << "<h2>Metrics</h2>\n"
      << metrics_table_html(nlohmann::ordered_json::parse(compare_json(r)))
      << "<p class='note'>Bold: the best of the methods where lower or higher is better. The same numbers are in "
         "metrics.json beside this page.</p>\n";

    const MethodResult* traditional = find_method(r, SynthMethod::traditional);
    if (!in.rendered.strips.empty()) {
        h << "<h2>Frames " << r.strip_first << "&ndash;" << r.strip_first + r.strip_frames - 1 << " of instance "
          << r.strip_instance << "</h2>\n<figure>";
        image(in.rendered.strips, "rendered strips", "strip");
        h << "<figcaption>The same output frames rendered from each method's plan (rows), ";
        if (traditional && size_t(r.strip_first) < traditional->track.accel.size()) {
            float worst = 0;
            int at = r.strip_first;
            for (int t = r.strip_first; t < r.strip_first + r.strip_frames; ++t)
                if (traditional->track.accel[size_t(t)] > worst) worst = traditional->track.accel[size_t(t)], at = t;
            h << "around traditional's largest acceleration for this instance (" << fmt(worst, 3)
              << " &times; the source's natural level at frame " << at << "), ";
        }
        h << (r.camera ? "seen close up (a camera along the scene camera's view that frames the instance over every "
                         "rendered frame; <code>--scene-camera</code> keeps the scene's view). "
                       : "seen through the scene's camera. ")
          << "A red frame marks a frame where a group of the instance jumps; its caption names the group and the jump "
             "in source frames, p&rarr;q: the group shows q where playing on would have shown p + 1 (ALL: the whole "
             "mesh). ";
        if (r.wrap_first >= 0)
            h << "The top row is the source played naively (looped) around its wrap, as in the paper's Fig. 8: "
                 "output frames "
              << r.wrap_first << "&ndash;" << r.wrap_first + r.strip_frames - 1
              << " of the naive plan, captioned with the source frame shown.";
        h << "</figcaption></figure>\n";
    }
    if (!in.rendered.sprites.empty()) write_flipbook(h, r, in);
    auto section = [&](const std::string& key, const std::string& title) {
        bool any = false;
        for (const ReportPicture& p : in.pictures) {
            if (p.section != key) continue;
            if (!any) h << "<h2>" << html_escape(title) << "</h2>\n";
            any = true;
            h << "<figure>";
            if (p.path.extension() == ".svg")
                svg_inline(p.path);
            else
                image(p.path, p.title, key == "cost" ? "matrix" : "seg");
            h << "<figcaption><b>" << html_escape(p.title) << "</b>: " << p.caption << "</figcaption></figure>\n";
        }
    };
    section("timeline", "Timelines");
    section("acceleration", "Acceleration");
    section("segmentation", "Segmentation");
    section("cost", "Cost matrices");
    // Counts the images that decoded, for headless checks; a broken one is a console error.
    h << "<script>window.addEventListener('load',function(){var im=document.images,ok=0;"
         "for(var i=0;i<im.length;++i){if(im[i].complete&&im[i].naturalWidth>0)++ok;"
         "else console.error('image failed to load: '+im[i].alt);}"
         "document.body.setAttribute('data-images-loaded',ok+'/'+im.length);});</script>\n";
    if (!in.rendered.sprites.empty()) h << "<script>" << FLIPBOOK_JS << "</script>\n";
    h << "</body></html>\n";
    write_file_atomic(path, h.str());
}

}  // namespace synth
