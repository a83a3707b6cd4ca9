#include "compare/report.h"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <cctype>
#include <cerrno>
#include <functional>

#include "analysis/images.h"
#include "base/error.h"
#include "base/file_util.h"
#include "base/log.h"
#include "compare/font.h"

extern char** environ;

namespace synth {

namespace fs = std::filesystem;

namespace {

// One colour per method, the same in every plot and the table.
const char* method_color(SynthMethod m) {
    switch (m) {
        case SynthMethod::naive: return "#8c8c8c";
        case SynthMethod::traditional: return "#d62728";
        case SynthMethod::layered: return "#1f77b4";
    }
    return "#000";
}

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
            case '&': o += "&amp;"; break;
            case '<': o += "&lt;"; break;
            case '>': o += "&gt;"; break;
            case '"': o += "&quot;"; break;
            default: o += c;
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
            m_body << "<circle cx='" << fmt(px(p[0]), 6) << "' cy='" << fmt(py(p[1]), 6) << "' r='" << r
                   << "' fill='" << color << "'/>";
    }
    void hline(double y, const std::string& color, const std::string& label) {
        m_body << "<line x1='" << L << "' x2='" << W - R << "' y1='" << fmt(py(y), 6) << "' y2='" << fmt(py(y), 6)
               << "' stroke='" << color << "' stroke-dasharray='4 3'/>";
        m_body << "<text x='" << W - R - 4 << "' y='" << fmt(py(y) - 3, 6) << "' text-anchor='end' font-size='11' fill='"
               << color << "'>" << html_escape(label) << "</text>";
    }
    void vband(double xa, double xb, const std::string& color) {
        m_body << "<rect x='" << fmt(px(xa), 6) << "' y='" << T << "' width='" << fmt(px(xb) - px(xa), 6)
               << "' height='" << H - T - B << "' fill='" << color << "' opacity='0.15'/>";
    }
    void legend(const std::vector<std::pair<std::string, std::string>>& entries) {
        double x = L + 8;
        for (const auto& [label, color] : entries) {
            m_body << "<rect x='" << x << "' y='" << T + 6 << "' width='14' height='4' fill='" << color << "'/>";
            m_body << "<text x='" << x + 18 << "' y='" << T + 12 << "' font-size='11'>" << html_escape(label) << "</text>";
            x += 26 + 6.5 * double(label.size());
        }
    }
    std::string str() const {
        std::ostringstream o;
        o << "<svg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 " << W << " " << H << "' width='" << W
          << "' height='" << H << "' font-family='sans-serif'><rect width='100%' height='100%' fill='white'/>"
          << m_body.str() << "</svg>\n";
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

// Mark taken transitions (p → q: row p, column q) on a cost-matrix picture.
void mark_taken(RgbImage& img, int num_frames, const std::vector<std::array<int32_t, 2>>& taken) {
    const int scale = std::max(1, img.width / std::max(1, num_frames));
    const int r = std::max(2, scale);
    for (const auto& t : taken) {
        int cx = t[1] * scale + scale / 2, cy = t[0] * scale + scale / 2;
        for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx) {
                if (std::max(std::abs(dx), std::abs(dy)) != r) continue;  // a square ring
                int x = cx + dx, y = cy + dy;
                if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
                uint8_t* o = img.at(x, y);
                o[0] = 255, o[1] = 215, o[2] = 0;
            }
    }
}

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
            std::string color = layered && m.track.walks.size() > 1 ? hex_color(group_color(int(g))) : method_color(m.method);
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
            if (t >= 1 && size_t(t) + 1 < m.track.accel.size()) marks.push_back({double(t), double(m.track.accel[size_t(t)])});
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
        legend.push_back({std::string(to_string(m.method)) + " (" + std::to_string(m.measures.profile_transitions) +
                              " transitions)",
                          method_color(m.method)});
    }
    plot.legend(legend);
    return plot.str();
}

std::vector<ReportPicture> write_compare_pictures(const PreparedScene& scene, const CompareResult& r) {
    std::vector<ReportPicture> pics;
    const MethodResult* layered = find_method(r, SynthMethod::layered);
    const MethodResult* traditional = find_method(r, SynthMethod::traditional);
    for (size_t t = 0; t < scene.templates.size(); ++t) {
        const SceneTemplate& st = scene.templates[t];
        const std::string name = scene.desc.templates[t].name, stem = file_stem_safe(name);
        fs::path seg = r.dir / ("segmentation_" + stem + ".png");
        write_png(seg, render_segmentation(st.anim, st.analysis.seg.group_of_vertex));
        pics.push_back({seg, name + ": segmentation",
                        std::to_string(st.analysis.num_groups()) + " vertex groups (colours), frame 0", "segmentation"});
        for (int g = 0; g < st.analysis.num_groups(); ++g) {
            RgbImage img = render_cost_matrix(st.analysis.layers[size_t(g)]);
            size_t taken = 0;
            if (layered && t < layered->measures.taken.size() && size_t(g) < layered->measures.taken[t].size()) {
                mark_taken(img, st.analysis.layers[size_t(g)].num_frames, layered->measures.taken[t][size_t(g)]);
                taken = layered->measures.taken[t][size_t(g)].size();
            }
            fs::path p = r.dir / ("cost_" + stem + "_group" + std::to_string(g) + ".png");
            write_png(p, img);
            pics.push_back({p, name + ": layer " + std::to_string(g),
                            std::to_string(st.analysis.layers[size_t(g)].transitions.size()) +
                                " graph transitions (red), " + std::to_string(taken) + " taken by layered (yellow)",
                            "cost"});
        }
        RgbImage whole = render_cost_matrix(st.analysis.whole);
        size_t taken = 0;
        if (traditional && t < traditional->measures.taken.size() && !traditional->measures.taken[t].empty()) {
            mark_taken(whole, st.analysis.whole.num_frames, traditional->measures.taken[t][0]);
            taken = traditional->measures.taken[t][0].size();
        }
        fs::path p = r.dir / ("cost_" + stem + "_whole.png");
        write_png(p, whole);
        pics.push_back({p, name + ": whole mesh",
                        std::to_string(st.analysis.whole.transitions.size()) + " graph transitions (red), " +
                            std::to_string(taken) + " taken by traditional (yellow)",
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

RgbImage compose_strips(const std::vector<std::pair<std::string, std::vector<RgbImage>>>& rows,
                        const std::vector<int>& frame_numbers) {
    BL_CHECK(!rows.empty() && !rows[0].second.empty());
    const int tw = rows[0].second[0].width, th = rows[0].second[0].height, cols = int(rows[0].second.size());
    const int scale = 2, gap = 4, label_w = 12 + text_width("traditional", scale), head_h = text_height(scale) + 12;
    RgbImage img(label_w + cols * (tw + gap), head_h + int(rows.size()) * (th + gap), 255);
    for (int c = 0; c < cols && c < int(frame_numbers.size()); ++c) {
        std::string s = "frame " + std::to_string(frame_numbers[size_t(c)]);
        draw_text(img, label_w + c * (tw + gap) + (tw - text_width(s, scale)) / 2, 6, s, {0, 0, 0}, scale);
    }
    for (size_t r = 0; r < rows.size(); ++r) {
        const int y0 = head_h + int(r) * (th + gap);
        draw_text(img, 6, y0 + (th - text_height(scale)) / 2, rows[r].first, {0, 0, 0}, scale);
        for (int c = 0; c < cols && c < int(rows[r].second.size()); ++c) {
            const RgbImage& t = rows[r].second[size_t(c)];
            BL_CHECK(t.width == tw && t.height == th);
            for (int y = 0; y < th; ++y)
                std::copy(t.at(0, y), t.at(0, y) + size_t(tw) * 3, img.at(label_w + c * (tw + gap), y0 + y));
        }
    }
    return img;
}

fs::path render_strips(const fs::path& scene_file, const CompareResult& r, const CompareOptions& opt) {
    fs::path exe = opt.render_exe;
    if (exe.empty()) {
        std::error_code ec;
        exe = fs::read_symlink("/proc/self/exe", ec).parent_path() / "backlot-render";
    }
    if (!fs::exists(exe)) fail(Exit::no_input, FileLoc{exe.string()}, "--render needs backlot-render beside backlot-synth");
    const std::string range = std::to_string(r.strip_first) + "-" + std::to_string(r.strip_first + r.strip_frames - 1);
    std::vector<std::pair<std::string, std::vector<RgbImage>>> rows;
    std::vector<int> numbers;
    for (int f = r.strip_first; f < r.strip_first + r.strip_frames; ++f) numbers.push_back(f);
    for (const MethodResult& m : r.methods) {
        const fs::path dir = m.plan_path.parent_path();
        info("rendering strip frames ", range, " for ", to_string(m.method));
        // No --skip-existing: frames left by an earlier run may show an older plan.
        std::vector<std::string> args = {exe.string(), scene_file.string(), "--method", to_string(m.method), "--out",
                                         dir.string(), "--frames", range, "--width", std::to_string(opt.render_width),
                                         "--height", std::to_string(opt.render_height), "--spp",
                                         std::to_string(opt.render_spp), "-q"};
        int rc = run_process(args);
        if (rc != 0) fail(Exit::internal, FileLoc{exe.string()}, "rendering the ", to_string(m.method), " strip failed (exit ", rc, ")");
        std::vector<RgbImage> frames;
        for (int f : numbers) {
            char buf[32];
            std::snprintf(buf, sizeof buf, ".%04d.png", f);
            frames.push_back(read_png(dir / "preview" / (r.scene_name + buf)));
        }
        rows.push_back({to_string(m.method), std::move(frames)});
    }
    fs::path out = r.dir / "strips.png";
    write_png(out, compose_strips(rows, numbers));
    return out;
}

void write_report_html(const fs::path& path, const CompareResult& r, const ReportInputs& in) {
    std::ostringstream h;
    auto image = [&](const fs::path& p, const std::string& alt, const std::string& cls) {
        std::vector<uint8_t> bytes = read_file_bytes(p, uint64_t(1) << 28);
        h << "<img class='" << cls << "' alt='" << html_escape(alt) << "' src='data:image/png;base64,"
          << base64(std::string(bytes.begin(), bytes.end())) << "'>";
    };
    auto svg_inline = [&](const fs::path& p) {
        std::vector<uint8_t> bytes = read_file_bytes(p, uint64_t(1) << 28);
        h << std::string(bytes.begin(), bytes.end());
    };
    h << "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'><title>Backlot compare: "
      << html_escape(r.scene_name) << "</title>\n<style>"
      << "body{font-family:sans-serif;margin:24px;max-width:1280px;color:#222}"
      << "table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:4px 10px;text-align:right}"
      << "th:first-child,td:first-child{text-align:left}td.best{font-weight:bold;background:#e8f4e8}"
      << "figure{display:inline-block;margin:8px;vertical-align:top}figcaption{font-size:12px;max-width:420px}"
      << "img.matrix{width:300px;height:300px;image-rendering:pixelated;border:1px solid #999}"
      << "img.seg{max-width:360px;border:1px solid #999}img.strip{max-width:100%;border:1px solid #999}"
      << "p.note{font-size:13px;color:#555}</style></head>\n<body>\n";
    h << "<h1>Traditional vs layered motion graphs: " << html_escape(r.scene_name) << "</h1>\n";
    h << "<p>" << r.instances << " instances &times; " << r.frames << " output frames, seed " << r.seed
      << ". The three methods run on the same instances, constraints and seed.</p>\n";

    // ---- metrics table: best value per row highlighted where lower/higher is better
    struct Row {
        std::string name;
        int better;  // -1 lower, +1 higher, 0 neither
        std::function<double(const MethodResult&)> value;
        int digits = 3;
    };
    bool dynamic = false;
    if (in.scene)
        for (const auto& tm : in.scene->motions) dynamic = dynamic || tm.dynamic;
    std::vector<Row> rows = {
        {"pop ratio (median over instances)", -1, [](const MethodResult& m) { return m.measures.metrics.pop_ratio_median; }},
        {"pop ratio (max)", -1, [](const MethodResult& m) { return m.measures.metrics.pop_ratio; }},
        {"pop frames (a_t > 2 a_src, sampled instances)", -1, [](const MethodResult& m) { return double(m.measures.metrics.pop_frames); }, 6},
        {"seam stretch (mean)", -1, [](const MethodResult& m) { return m.measures.metrics.seam_stretch_mean; }},
        {"seam stretch (max)", -1, [](const MethodResult& m) { return m.measures.metrics.seam_stretch_max; }},
        {"constraint error", -1, [](const MethodResult& m) { return m.measures.metrics.constraint_error; }},
        {"transitions per instance", 0, [](const MethodResult& m) { return m.measures.metrics.transitions_per_instance; }},
        {"mean cost ratio of transitions taken", -1, [](const MethodResult& m) { return m.measures.mean_cost_ratio; }},
        {"graph transitions per layer", 0, [](const MethodResult& m) { return m.measures.graph_transitions; }, 4},
        {"longest overlap with the nearest neighbour (frames)", -1,
         [](const MethodResult& m) { return m.measures.metrics.repetition_max; }, 6},
        {"coverage of the source frames", +1, [](const MethodResult& m) { return m.measures.metrics.coverage; }},
        {"synthesis seconds", 0, [](const MethodResult& m) { return m.seconds; }},
    };
    if (dynamic)
        rows.insert(rows.end() - 1, Row{"foot sliding (m/s)", -1, [](const MethodResult& m) {
                                            return m.measures.metrics.foot_sliding_mps;
                                        }});
    h << "<h2>Metrics</h2>\n<table><tr><th>metric</th>";
    for (const MethodResult& m : r.methods)
        h << "<th style='color:" << method_color(m.method) << "'>" << to_string(m.method) << "</th>";
    h << "</tr>\n";
    for (const Row& row : rows) {
        std::vector<double> v;
        for (const MethodResult& m : r.methods) v.push_back(row.value(m));
        double best = row.better < 0 ? *std::min_element(v.begin(), v.end()) : *std::max_element(v.begin(), v.end());
        h << "<tr><td>" << html_escape(row.name) << "</td>";
        for (double x : v) h << "<td" << (row.better != 0 && x == best ? " class='best'" : "") << ">" << fmt(x, row.digits) << "</td>";
        h << "</tr>\n";
    }
    h << "</table>\n<p class='note'>Definitions: DESIGN.md &ldquo;Metrics&rdquo;. Seam stretch is 0 for one-group "
         "methods by construction. The same numbers are in metrics.json.</p>\n";

    if (!in.strips.empty()) {
        h << "<h2>Frames " << r.strip_first << "&ndash;" << r.strip_first + r.strip_frames - 1 << "</h2>\n<figure>";
        image(in.strips, "rendered strips", "strip");
        h << "<figcaption>The same frames rendered from each method's plan (rows), around a transition of the "
             "traditional plan.</figcaption></figure>\n";
    }
    auto section = [&](const std::string& key, const std::string& title) {
        bool any = false;
        for (const ReportPicture& p : in.pictures) {
            if (p.section != key) continue;
            if (!any) h << "<h2>" << html_escape(title) << "</h2>\n";
            any = true;
            h << "<figure>";
            if (p.path.extension() == ".svg") svg_inline(p.path);
            else image(p.path, p.title, key == "cost" ? "matrix" : "seg");
            h << "<figcaption><b>" << html_escape(p.title) << "</b>: " << html_escape(p.caption) << "</figcaption></figure>\n";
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
    h << "</body></html>\n";
    write_file_atomic(path, h.str());
}

}  // namespace synth
