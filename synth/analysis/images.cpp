#include "analysis/images.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace synth {

std::array<uint8_t, 3> group_color(int g) {
    // HSV with hue stepping by the golden ratio, alternating value for contrast.
    double h = std::fmod(0.03 + g * 0.618033988749895, 1.0) * 6.0;
    double s = 0.75, v = (g % 2) ? 0.8 : 0.97;
    int i = int(h);
    double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    // The hue's sextant picks which of v, q, p, t each of red, green, blue takes.
    const double level[4] = {v, q, p, t};
    static constexpr uint8_t PICK[6][3] = {{0, 3, 2}, {1, 0, 2}, {2, 0, 3}, {2, 1, 0}, {3, 2, 0}, {0, 2, 1}};
    const uint8_t* k = PICK[i % 6];
    return {uint8_t(level[k[0]] * 255 + 0.5), uint8_t(level[k[1]] * 255 + 0.5), uint8_t(level[k[2]] * 255 + 0.5)};
}

RgbImage render_segmentation(const MeshAnimation& anim, const std::vector<int32_t>& group_of_vertex, int frame,
                             int size) {
    const float* P = anim.frame(std::clamp(frame, 0, anim.num_frames - 1));
    const int nv = anim.num_vertices;
    // ---- view: drop the thinnest axis; keep y vertical when possible -------
    float lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = std::numeric_limits<float>::max(), hi[a] = -lo[a];
    for (int v = 0; v < nv; ++v)
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], P[v * 3 + a]), hi[a] = std::max(hi[a], P[v * 3 + a]);
    int depth = 0;
    for (int a = 1; a < 3; ++a)
        if (hi[a] - lo[a] < hi[depth] - lo[depth]) depth = a;
    int ax_u, ax_v;
    if (depth == 1)
        ax_u = 0, ax_v = 2;
    else
        ax_u = depth == 0 ? 2 : 0, ax_v = 1;
    float eu = std::max(hi[ax_u] - lo[ax_u], 1e-12f), ev = std::max(hi[ax_v] - lo[ax_v], 1e-12f);
    const int margin = 8;
    float scale = float(size - 2 * margin) / std::max(eu, ev);
    int w = std::max(1, int(eu * scale) + 2 * margin), h = std::max(1, int(ev * scale) + 2 * margin);
    RgbImage img(w, h, 40);
    std::vector<float> zbuf(size_t(w) * h, std::numeric_limits<float>::infinity());
    int groups = 0;
    for (int32_t g : group_of_vertex) groups = std::max(groups, g + 1);
    std::vector<std::array<uint8_t, 3>> palette(groups);
    for (int g = 0; g < groups; ++g) palette[g] = group_color(g);
    auto sx = [&](int v) { return margin + (P[v * 3 + ax_u] - lo[ax_u]) * scale; };
    auto sy = [&](int v) { return float(h) - margin - (P[v * 3 + ax_v] - lo[ax_v]) * scale; };

    // ---- raster every triangle ----------------------------------------------
    for (const auto& t : anim.triangles) {
        float x[3], y[3], z[3];
        for (int c = 0; c < 3; ++c) x[c] = sx(t[c]), y[c] = sy(t[c]), z[c] = P[t[c] * 3 + depth];
        float area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
        if (std::abs(area) < 1e-12f) continue;
        // Flat shading from the normal's component along the view axis.
        float e1[3], e2[3];
        for (int a = 0; a < 3; ++a)
            e1[a] = P[t[1] * 3 + a] - P[t[0] * 3 + a], e2[a] = P[t[2] * 3 + a] - P[t[0] * 3 + a];
        float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        float nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        float shade = 0.35f + 0.65f * (nl > 0 ? std::abs(n[depth]) / nl : 0.0f);
        int x0 = std::max(0, int(std::floor(std::min({x[0], x[1], x[2]})))),
            x1 = std::min(w - 1, int(std::ceil(std::max({x[0], x[1], x[2]}))));
        int y0 = std::max(0, int(std::floor(std::min({y[0], y[1], y[2]})))),
            y1 = std::min(h - 1, int(std::ceil(std::max({y[0], y[1], y[2]}))));
        for (int py = y0; py <= y1; ++py)
            for (int px = x0; px <= x1; ++px) {
                float cx = px + 0.5f, cy = py + 0.5f;
                float b0 = ((x[1] - cx) * (y[2] - cy) - (x[2] - cx) * (y[1] - cy)) / area;
                float b1 = ((x[2] - cx) * (y[0] - cy) - (x[0] - cx) * (y[2] - cy)) / area;
                float b2 = 1 - b0 - b1;
                if (b0 < 0 || b1 < 0 || b2 < 0) continue;
                float zz = b0 * z[0] + b1 * z[1] + b2 * z[2];
                float& zb = zbuf[size_t(py) * w + px];
                if (zz >= zb) continue;
                zb = zz;
                int corner = b0 >= b1 && b0 >= b2 ? 0 : (b1 >= b2 ? 1 : 2);
                const auto& col = palette[group_of_vertex[t[corner]]];
                uint8_t* o = img.at(px, py);
                for (int c = 0; c < 3; ++c) o[c] = uint8_t(std::min(255.0f, col[c] * shade));
            }
    }
    return img;
}

RgbImage render_cost_matrix(const MotionGraph& g, int scale) {
    const int nf = g.num_frames;
    if (scale <= 0) scale = std::clamp((256 + nf - 1) / std::max(nf, 1), 1, 16);
    // A long clip gets one pixel per block of `bin` x `bin` cells (a 10,000-frame
    // clip made 10,000² pictures: 300 MB each and minutes of PNG encoding).
    const int bin = nf > MAX_COST_PICTURE_SIDE ? (nf + MAX_COST_PICTURE_SIDE - 1) / MAX_COST_PICTURE_SIDE : 1;
    if (bin > 1) scale = 1;
    const int cells = (nf + bin - 1) / bin;
    RgbImage img(cells * scale, cells * scale);
    float dmax = 0;
    for (float d : g.cost) dmax = std::max(dmax, d);
    // Per block: its lowest cost (valleys are what transitions come from) and flags.
    const size_t nb = size_t(cells) * cells;
    std::vector<float> low(nb, std::numeric_limits<float>::infinity());
    enum : uint8_t { TRANSITION = 1, WINDOW = 2, DEAD = 4 };
    std::vector<uint8_t> flags(nb, 0);
    for (const auto& t : g.transitions) flags[size_t(t.from / bin) * cells + t.to / bin] |= TRANSITION;
    for (int p = 0; p < nf; ++p)
        for (int q = 0; q < nf; ++q) {
            const size_t b = size_t(p / bin) * cells + q / bin;
            low[b] = std::min(low[b], g.at(p, q));
            int gap = std::abs(p - q);
            if (g.loops) gap = std::min(gap, nf - gap);
            if (gap <= g.window) flags[b] |= WINDOW;
            if (!g.alive.empty() && (!g.alive[p] || !g.alive[q])) flags[b] |= DEAD;
        }
    for (int bp = 0; bp < cells; ++bp)
        for (int bq = 0; bq < cells; ++bq) {
            const size_t b = size_t(bp) * cells + bq;
            float v = dmax > 0 ? std::sqrt(low[b] / dmax) : 0.0f;
            float rgb[3] = {v, v, v};
            if (flags[b] & WINDOW) rgb[1] = 0.25f + 0.75f * rgb[1], rgb[0] *= 0.7f, rgb[2] *= 0.7f;
            if (flags[b] & DEAD) rgb[2] = 0.3f + 0.7f * rgb[2];
            if (flags[b] & TRANSITION) rgb[0] = 1, rgb[1] = 0.1f, rgb[2] = 0.1f;
            // Row p from the top, column q from the left.
            for (int yy = 0; yy < scale; ++yy)
                for (int xx = 0; xx < scale; ++xx) {
                    uint8_t* o = img.at(bq * scale + xx, bp * scale + yy);
                    for (int c = 0; c < 3; ++c) o[c] = uint8_t(std::clamp(rgb[c], 0.0f, 1.0f) * 255 + 0.5f);
                }
        }
    return img;
}

std::vector<std::filesystem::path> write_analysis_pictures(const MeshAnimation& anim, const Analysis& a,
                                                           const std::filesystem::path& dir,
                                                           const std::filesystem::path& keep_if_newer) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::file_time_type since{};
    bool reuse = !keep_if_newer.empty() && fs::exists(keep_if_newer, ec);
    if (reuse) since = fs::last_write_time(keep_if_newer, ec);
    reuse = reuse && !ec;
    std::vector<fs::path> paths;
    auto put = [&](const std::string& name, auto&& draw) {
        fs::path p = dir / name;
        paths.push_back(p);
        std::error_code e;
        if (reuse && fs::exists(p, e) && fs::last_write_time(p, e) >= since && !e) return;
        write_png(p, draw());
    };
    put("segmentation.png", [&] { return render_segmentation(anim, a.seg.group_of_vertex); });
    for (size_t g = 0; g < a.layers.size(); ++g)
        put("cost_group" + std::to_string(g) + ".png", [&] { return render_cost_matrix(a.layers[g]); });
    put("cost_whole.png", [&] { return render_cost_matrix(a.whole); });
    return paths;
}

}  // namespace synth
