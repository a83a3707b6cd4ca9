// Area-weighted vertex normals: the flat accel and the shared parts must shade
// alike (SharedGeometry tests compare their pixels), so both sum them here.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace render {

/// Sum of the unnormalised normals of the faces around each vertex, normalised.
/// @param[in]  tris  #T triangles indexing P
/// @param[in]  P     #V by 3 positions
/// @param[out] out   #V by 3 unit normals; isolated or degenerate vertices get
///                   zero (shading then falls back to flat)
inline void area_weighted_normals(const std::array<int32_t, 3>* tris, size_t num_triangles, const float* P,
                                  size_t num_vertices, float* out) {
    const size_t n3 = num_vertices * 3;
    std::fill(out, out + n3, 0.0f);
    for (size_t i = 0; i < num_triangles; ++i) {
        const auto& t = tris[i];
        const float* a = P + size_t(t[0]) * 3;
        const float* b = P + size_t(t[1]) * 3;
        const float* c = P + size_t(t[2]) * 3;
        const float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        const float e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                            e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; ++k)
            for (int a3 = 0; a3 < 3; ++a3) out[size_t(t[k]) * 3 + a3] += n[a3];
    }
    for (size_t v = 0; v < n3; v += 3) {
        float l = std::sqrt(out[v] * out[v] + out[v + 1] * out[v + 1] + out[v + 2] * out[v + 2]);
        if (l > 0) out[v] /= l, out[v + 1] /= l, out[v + 2] /= l;
    }
}

}  // namespace render
