// The composite: a ground truth for segmentation. One connected sheet (a
// banner of K vertical strips of very different widths, welded side by side)
// whose strips move independently: each swings about an axis above it with
// its own period and phase (a fundamental plus its second harmonic, so each
// strip alone repeats exactly), one strip (the second, for K >= 2) stays
// still. Where neighbours swing apart the sheet folds, so geometry shows the
// cuts only in some frames, as on real cloth. SampleDetails::truth holds the
// strip of each vertex; a vertex on a seam between two strips belongs to the
// strip on its left. No metadata: the motion follows no force.
#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "sample/sample_util.h"

namespace synth::sample {
namespace {

constexpr double FPS = 24.0;
constexpr int MAX_PARTS = 6;
// Strip widths (relative), periods (frames) and amplitudes (rad) per part.
constexpr double WIDTH[MAX_PARTS] = {6, 2, 3, 10, 2, 4};
constexpr double PERIOD[MAX_PARTS] = {40, 0, 57, 33, 47, 71};
constexpr double AMPLITUDE[MAX_PARTS] = {0.55, 0, 0.45, 0.35, 0.6, 0.5};
constexpr double HEIGHT = 1.2, CELL = 0.05, PIVOT = 0.3;  // metres

}  // namespace

SampleDetails make_composite(const SampleOptions& o) {
    const int K = o.parts > 0 ? o.parts : 4;
    if (K > MAX_PARTS) fail(Exit::usage, FileLoc{}, "composite has 1 to ", MAX_PARTS, " parts, got ", K);
    const int rows = int(std::lround(HEIGHT / CELL)) + 1;
    // Columns per strip at the default density; the vertex target scales them.
    double width_sum = 0;
    for (int k = 0; k < K; ++k) width_sum += WIDTH[k];
    const int min_vertices = rows * (4 * K + 1);
    if (o.vertices < min_vertices)
        fail(Exit::usage, FileLoc{}, "composite with ", K, " parts needs at least ", min_vertices, " vertices, got ",
             o.vertices);
    const int total_columns = std::max(4 * K, o.vertices / rows - 1);
    std::vector<int> cols(K);
    int used = 0;
    for (int k = 0; k < K; ++k) {
        cols[k] = std::max(4, int(std::lround(total_columns * WIDTH[k] / width_sum)));
        used += cols[k];
    }
    const int nx = used + 1;  // vertex columns
    Rng rng(sample_seed(o.seed, 300));
    double phase[MAX_PARTS], phase2[MAX_PARTS], period[MAX_PARTS], amp[MAX_PARTS];
    for (int k = 0; k < K; ++k) {
        phase[k] = rng.uniform(0, 2 * M_PI);
        phase2[k] = rng.uniform(0, 2 * M_PI);
        // The seed moves periods a little: a new clip, the same kind of truth.
        period[k] = PERIOD[k] * rng.uniform(0.93, 1.07);
        amp[k] = AMPLITUDE[k] * rng.uniform(0.9, 1.1);
    }
    if (K == 1) period[0] = PERIOD[0], amp[0] = AMPLITUDE[0];

    SampleDetails out;
    MeshAnimation& anim = out.anim;
    std::vector<int> part_of_column(nx);
    {
        int c = 0;
        for (int k = 0; k < K; ++k)
            for (int i = 0; i < cols[k]; ++i) part_of_column[c++] = k;
        part_of_column[nx - 1] = K - 1;
    }
    MeshBuilder mb;
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < nx; ++i) mb.add({i * CELL, -j * CELL, 0.0});
    auto id = [nx](int i, int j) { return j * nx + i; };
    for (int j = 0; j + 1 < rows; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
            mb.tri_facing(id(i, j), id(i + 1, j), id(i + 1, j + 1), {0, 0, 1});
            mb.tri_facing(id(i, j), id(i + 1, j + 1), id(i, j + 1), {0, 0, 1});
        }
    anim.num_vertices = int(mb.rest.size());
    anim.num_frames = o.frames;
    anim.fps = float(FPS);
    anim.triangles = mb.tris;
    anim.positions.resize(size_t(o.frames) * anim.num_vertices * 3);
    out.truth.resize(anim.num_vertices);
    for (int v = 0; v < anim.num_vertices; ++v) out.truth[v] = part_of_column[v % nx];
    for (int f = 0; f < o.frames; ++f) {
        float* P = anim.frame(f);
        for (int v = 0; v < anim.num_vertices; ++v) {
            const int k = out.truth[v];
            const V3& r = mb.rest[v];
            double angle = 0;
            if (PERIOD[k] > 0) {
                double w = 2 * M_PI * f / period[k];
                angle = amp[k] * (std::sin(w + phase[k]) + 0.35 * std::sin(2 * w + phase2[k]));
            }
            // Swing about an axis above the strip (y = PIVOT), so every vertex of
            // a moving strip moves: the truth has no still vertex in a moving part.
            double depth = PIVOT - r.y;
            put(P + 3 * size_t(v), {r.x, PIVOT - depth * std::cos(angle), depth * std::sin(angle)});
        }
    }
    // Parts: contiguous column ranges are not contiguous vertex ranges, so the
    // truth lives in SampleDetails::truth; parts name the whole sheet.
    anim.parts.push_back({"sheet", 0, anim.num_vertices});
    return out;
}

}  // namespace synth::sample
