#include "compare/figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis/images.h"
#include "base/error.h"
#include "compare/font.h"

namespace synth {

namespace {

using Rgb = std::array<uint8_t, 3>;
constexpr Rgb BLACK{0, 0, 0}, RED{220, 30, 30}, YELLOW{255, 215, 0}, GREY{110, 110, 110};

void put(RgbImage& img, int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    uint8_t* o = img.at(x, y);
    o[0] = c[0], o[1] = c[1], o[2] = c[2];
}

void fill_rect(RgbImage& img, int x0, int y0, int w, int h, Rgb c) {
    for (int y = y0; y < y0 + h; ++y)
        for (int x = x0; x < x0 + w; ++x) put(img, x, y, c);
}

void frame_rect(RgbImage& img, int x0, int y0, int w, int h, int thickness, Rgb c) {
    fill_rect(img, x0, y0, w, thickness, c);
    fill_rect(img, x0, y0 + h - thickness, w, thickness, c);
    fill_rect(img, x0, y0, thickness, h, c);
    fill_rect(img, x0 + w - thickness, y0, thickness, h, c);
}

// Pixels whose centre lies within [r_in, r_out] of (cx, cy).
void annulus(RgbImage& img, double cx, double cy, double r_in, double r_out, Rgb c) {
    const int x0 = int(std::floor(cx - r_out)), x1 = int(std::ceil(cx + r_out));
    const int y0 = int(std::floor(cy - r_out)), y1 = int(std::ceil(cy + r_out));
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
            if (d >= r_in && d <= r_out) put(img, x, y, c);
        }
}

// Text clipped to `max_width` pixels (whole glyphs).
void text_clipped(RgbImage& img, int x, int y, std::string s, Rgb c, int scale, int max_width) {
    while (!s.empty() && text_width(s, scale) > max_width) s.pop_back();
    draw_text(img, x, y, s, c, scale);
}

double nice_step(double range, int ticks) {
    const double raw = range / std::max(1, ticks), mag = std::pow(10.0, std::floor(std::log10(std::max(raw, 1e-300))));
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (raw <= m * mag) return m * mag;
    return 10 * mag;
}

// Three significant digits; the font has no '+', so 1.2e+04 reads 1.2E4.
std::string number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", v);
    std::string s = buf;
    const size_t e = s.find('e');
    if (e != std::string::npos) {
        std::string mant = s.substr(0, e), ex = s.substr(e + 1);
        const bool neg = !ex.empty() && ex[0] == '-';
        if (!ex.empty() && (ex[0] == '+' || ex[0] == '-')) ex.erase(0, 1);
        while (ex.size() > 1 && ex[0] == '0') ex.erase(0, 1);
        s = mant + "E" + (neg ? "-" : "") + ex;
    }
    return s;
}

int loop_gap(const MotionGraph& g, int p, int q) {
    int gap = std::abs(p - q);
    if (g.loops) gap = std::min(gap, g.num_frames - gap);
    return gap;
}

}  // namespace

CostSummary summarize_costs(const MotionGraph& g, const MotionGraph* whole) {
    CostSummary s;
    const int nf = g.num_frames;
    std::vector<float> d;
    // A strided sample keeps long clips cheap; the percentiles barely move.
    const int stride = std::max(1, nf / 400);
    for (int p = 0; p < nf; p += stride)
        for (int q = 0; q < nf; q += stride)
            if (loop_gap(g, p, q) > g.window) d.push_back(g.at(p, q));
    const double step = g.frame_step_cost;
    s.still = whole && whole->frame_step_cost > 0 && step <= 1e-4 * whole->frame_step_cost;
    if (d.empty() || !(step > 0)) {
        s.uniform = true;
        s.still = s.still || !(step > 0);
        return s;
    }
    auto pct = [&](double f) {
        const size_t k = std::min(d.size() - 1, size_t(f * double(d.size() - 1)));
        std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(k), d.end());
        return double(d[k]);
    };
    const double median = pct(0.5), lo = pct(0.1), hi = pct(0.9);
    s.median_ratio = median / step;
    s.spread = median > 0 ? (hi - lo) / median : 0.0;
    s.uniform = s.still || s.spread < 0.25;
    return s;
}

RgbImage cost_matrix_figure(const MotionGraph& g, const std::vector<std::array<int32_t, 2>>& taken,
                            const std::string& title, const std::string& taken_by, int matrix_pixels) {
    const int nf = std::max(1, g.num_frames);
    const int cell = std::max(1, matrix_pixels / nf);  // pixels per frame when frames are few
    const int M = nf <= matrix_pixels ? nf * cell : matrix_pixels;
    auto frame_at = [&](int px) { return std::min(nf - 1, int(int64_t(px) * nf / M)); };
    auto pixel_of = [&](int f) { return (double(f) + 0.5) * double(M) / nf; };

    const int tick_w = text_width("0000", 1), left = 14 + tick_w + 8, top = 30, bar_gap = 18, bar_w = 14;
    const int right = bar_gap + bar_w + 6 + text_width("00.0", 1) + 10;
    const int legend_lines = 4, bottom = 16 + 14 + legend_lines * 14 + 8;
    const int W = std::max(left + M + right, 2 * 8 + text_width(title, 2)), H = top + M + bottom;
    RgbImage img(W, H, 255);
    draw_text(img, 8, 8, title, BLACK, 2);

    // ---- the matrix: grey, square root of D over its largest value
    float dmax = 0;
    for (float d : g.cost) dmax = std::max(dmax, d);
    for (int y = 0; y < M; ++y) {
        const int p = frame_at(y);
        for (int x = 0; x < M; ++x) {
            const int q = frame_at(x);
            const float v = dmax > 0 ? std::sqrt(std::max(0.0f, g.at(p, q)) / dmax) : 0.0f;
            float rgb[3] = {v, v, v};
            if (loop_gap(g, p, q) <= g.window) rgb[1] = 0.25f + 0.75f * rgb[1], rgb[0] *= 0.7f, rgb[2] *= 0.7f;
            if (!g.alive.empty() && (!g.alive[size_t(p)] || !g.alive[size_t(q)])) rgb[2] = 0.3f + 0.7f * rgb[2];
            uint8_t* o = img.at(left + x, top + y);
            for (int c = 0; c < 3; ++c) o[c] = uint8_t(std::clamp(rgb[c], 0.0f, 1.0f) * 255 + 0.5f);
        }
    }
    frame_rect(img, left - 1, top - 1, M + 2, M + 2, 1, GREY);

    // ---- marks: big enough to see whatever the clip length
    const double dot_r = std::max(2.2, cell * 0.6), ring_r = dot_r + 3.5;
    for (const Transition& t : g.transitions)
        annulus(img, left + pixel_of(t.to), top + pixel_of(t.from), 0, dot_r, RED);
    for (const auto& t : taken) {
        const double cx = left + pixel_of(t[1]), cy = top + pixel_of(t[0]);
        annulus(img, cx, cy, ring_r - 3.0, ring_r + 1.0, BLACK);
        annulus(img, cx, cy, ring_r - 2.0, ring_r, YELLOW);
    }

    // ---- axes in source frames
    const double fstep = nice_step(nf, 6);
    for (double f = 0; f < nf; f += fstep) {
        const int px = int(pixel_of(int(f)));
        const std::string s = number(f);
        fill_rect(img, left + px, top + M + 1, 1, 4, BLACK);
        draw_text(img, left + px - text_width(s, 1) / 2, top + M + 7, s, BLACK, 1);
        fill_rect(img, left - 5, top + px, 4, 1, BLACK);
        draw_text(img, left - 7 - text_width(s, 1), top + px - 3, s, BLACK, 1);
    }
    const std::string xlabel = "TO SOURCE FRAME Q (COLUMN)";
    draw_text(img, left + (M - text_width(xlabel, 1)) / 2, top + M + 19, xlabel, BLACK, 1);
    const std::string ylabel = "FROM P";  // stacked: the font does not turn
    for (size_t k = 0; k < ylabel.size(); ++k)
        draw_text(img, 3, top + (M - int(ylabel.size()) * 9) / 2 + int(k) * 9, std::string(1, ylabel[k]), BLACK, 1);

    // ---- colour bar: D in natural steps of this layer
    const int bx = left + M + bar_gap;
    for (int y = 0; y < M; ++y) {
        const uint8_t v = uint8_t(std::clamp(1.0 - double(y) / std::max(1, M - 1), 0.0, 1.0) * 255 + 0.5);
        fill_rect(img, bx, top + y, bar_w, 1, {v, v, v});
    }
    frame_rect(img, bx - 1, top - 1, bar_w + 2, M + 2, 1, GREY);
    draw_text(img, bx - 6, top - 11, "D/STEP", BLACK, 1);
    const double step = g.frame_step_cost;
    if (dmax > 0 && step > 0) {
        const double rmax = dmax / step, rs = nice_step(rmax, 5);
        for (double r = 0; r <= rmax + 1e-9; r += rs) {
            const int y = top + M - 1 - int(std::sqrt(r / rmax) * (M - 1) + 0.5);
            fill_rect(img, bx + bar_w, y, 4, 1, BLACK);
            draw_text(img, bx + bar_w + 6, y - 3, number(r), BLACK, 1);
        }
    } else {
        draw_text(img, bx + bar_w + 6, top + M - 8, "0", BLACK, 1);
    }

    // ---- legend
    int ly = top + M + 34;
    const int lx = 8;
    annulus(img, lx + 5, ly + 3.5, 0, 3.2, RED);
    draw_text(img, lx + 16, ly, std::to_string(g.transitions.size()) + " GRAPH TRANSITIONS P>Q", BLACK, 1);
    ly += 14;
    annulus(img, lx + 5, ly + 3.5, 3.0, 6.0, BLACK);
    annulus(img, lx + 5, ly + 3.5, 4.0, 5.5, YELLOW);
    draw_text(img, lx + 16, ly, std::to_string(taken.size()) + " TAKEN BY " + taken_by, BLACK, 1);
    ly += 14;
    fill_rect(img, lx, ly, 10, 8, {60, 190, 60});
    draw_text(img, lx + 16, ly, "EXCLUDED: WITHIN " + std::to_string(g.window) + " FRAMES OF THE DIAGONAL", BLACK, 1);
    ly += 14;
    fill_rect(img, lx, ly, 10, 8, {80, 80, 230});
    draw_text(img, lx + 16, ly, "FRAMES OUTSIDE THE KEPT GRAPH", BLACK, 1);
    return img;
}

std::vector<GroupStats> group_stats(const MeshAnimation& a, const std::vector<int32_t>& group_of_vertex, int groups) {
    std::vector<GroupStats> out(size_t(std::max(groups, 0)));
    std::vector<double> sum(out.size(), 0.0);
    for (size_t v = 0; v < group_of_vertex.size() && int(v) < a.num_vertices; ++v) {
        const int g = group_of_vertex[v];
        if (g < 0 || g >= groups) continue;
        out[size_t(g)].vertices++;
        for (int f = 0; f + 1 < a.num_frames; ++f) {
            const Vec3f p = a.vertex(f, int(v)), q = a.vertex(f + 1, int(v));
            sum[size_t(g)] += std::sqrt(double(q[0] - p[0]) * (q[0] - p[0]) + double(q[1] - p[1]) * (q[1] - p[1]) +
                                        double(q[2] - p[2]) * (q[2] - p[2]));
        }
    }
    for (size_t g = 0; g < out.size(); ++g)
        if (out[g].vertices > 0 && a.num_frames > 1)
            out[g].mean_motion = sum[g] / (double(out[g].vertices) * (a.num_frames - 1));
    return out;
}

RgbImage segmentation_figure(const RgbImage& pic, const std::vector<GroupStats>& groups, float fps) {
    std::vector<std::string> lines;
    for (size_t g = 0; g < groups.size(); ++g)
        lines.push_back("GROUP " + std::to_string(g) + ": " + std::to_string(groups[g].vertices) +
                        " VERTICES, MOTION " + number(groups[g].mean_motion) + "/FRAME" +
                        (fps > 0 ? " (" + number(groups[g].mean_motion * fps) + "/S)" : std::string()));
    int tw = 0;
    for (const auto& l : lines) tw = std::max(tw, text_width(l, 1));
    const int row = 16, W = std::max(pic.width, 8 + 20 + tw + 8), H = pic.height + 8 + int(lines.size()) * row + 4;
    RgbImage img(W, H, 255);
    for (int y = 0; y < pic.height; ++y) std::copy(pic.at(0, y), pic.at(0, y) + size_t(pic.width) * 3, img.at(0, y));
    for (size_t g = 0; g < lines.size(); ++g) {
        const int y = pic.height + 8 + int(g) * row;
        fill_rect(img, 8, y, 14, 10, group_color(int(g)));
        frame_rect(img, 8, y, 14, 10, 1, GREY);
        draw_text(img, 28, y + 2, lines[g], BLACK, 1);
    }
    return img;
}

RgbImage compose_strips(const std::vector<StripRow>& rows) {
    BL_CHECK(!rows.empty() && !rows[0].cells.empty());
    const int tw = rows[0].cells[0].image.width, th = rows[0].cells[0].image.height;
    const int ts = tw >= 200 ? 2 : 1, line_h = text_height(ts) + 4, gap = 6, label_scale = 2;
    int label_w = 0;
    for (const StripRow& r : rows) {
        size_t at = 0;
        while (at <= r.label.size()) {
            size_t nl = r.label.find('\n', at);
            if (nl == std::string::npos) nl = r.label.size();
            label_w = std::max(label_w, text_width(r.label.substr(at, nl - at), label_scale));
            at = nl + 1;
        }
    }
    label_w += 16;
    int cols = 0, height = gap;
    std::vector<int> row_lines;
    for (const StripRow& r : rows) {
        cols = std::max(cols, int(r.cells.size()));
        int lines = 1;
        for (const StripCell& c : r.cells) lines = std::max(lines, int(c.lines.size()));
        row_lines.push_back(lines);
        height += th + 4 + lines * line_h + gap;
    }
    RgbImage img(label_w + cols * (tw + gap), height, 255);
    int y0 = gap;
    for (size_t r = 0; r < rows.size(); ++r) {
        // The label, centred on the thumbnails.
        std::vector<std::string> label;
        size_t at = 0;
        while (at <= rows[r].label.size()) {
            size_t nl = rows[r].label.find('\n', at);
            if (nl == std::string::npos) nl = rows[r].label.size();
            label.push_back(rows[r].label.substr(at, nl - at));
            at = nl + 1;
        }
        const int lh = text_height(label_scale) + 6, ly = y0 + (th - int(label.size()) * lh) / 2;
        for (size_t k = 0; k < label.size(); ++k) draw_text(img, 8, ly + int(k) * lh, label[k], BLACK, label_scale);
        for (size_t c = 0; c < rows[r].cells.size(); ++c) {
            const StripCell& cell = rows[r].cells[c];
            BL_CHECK(cell.image.width == tw && cell.image.height == th);
            const int x0 = label_w + int(c) * (tw + gap);
            for (int y = 0; y < th; ++y)
                std::copy(cell.image.at(0, y), cell.image.at(0, y) + size_t(tw) * 3, img.at(x0, y0 + y));
            if (cell.marked) frame_rect(img, x0, y0, tw, th, ts + 1, RED);
            for (size_t k = 0; k < cell.lines.size(); ++k)
                text_clipped(img, x0 + 2, y0 + th + 4 + int(k) * line_h, cell.lines[k], k == 0 ? BLACK : RED, ts,
                             tw - 2);
        }
        y0 += th + 4 + row_lines[r] * line_h + gap;
    }
    return img;
}

RgbImage downscale(const RgbImage& in, int f) {
    if (f <= 1) return in;
    RgbImage out(std::max(1, in.width / f), std::max(1, in.height / f));
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int c = 0; c < 3; ++c) {
                int s = 0, n = 0;
                for (int dy = 0; dy < f; ++dy)
                    for (int dx = 0; dx < f; ++dx) {
                        const int sx = x * f + dx, sy = y * f + dy;
                        if (sx < in.width && sy < in.height) s += in.at(sx, sy)[c], ++n;
                    }
                out.at(x, y)[c] = uint8_t((s + n / 2) / std::max(1, n));
            }
    return out;
}

RgbImage sprite_sheet(const std::vector<RgbImage>& frames, int columns) {
    BL_CHECK(!frames.empty() && columns > 0);
    const int w = frames[0].width, h = frames[0].height, n = int(frames.size());
    const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
    RgbImage img(cols * w, rows * h, 0);
    for (int k = 0; k < n; ++k) {
        BL_CHECK(frames[size_t(k)].width == w && frames[size_t(k)].height == h);
        const int x0 = (k % cols) * w, y0 = (k / cols) * h;
        for (int y = 0; y < h; ++y)
            std::copy(frames[size_t(k)].at(0, y), frames[size_t(k)].at(0, y) + size_t(w) * 3, img.at(x0, y0 + y));
    }
    return img;
}

}  // namespace synth
