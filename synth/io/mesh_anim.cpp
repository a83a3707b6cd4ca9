#include "io/mesh_anim.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "base/error.h"
#include "base/hash.h"

namespace synth {

std::array<Vec3f, 2> MeshAnimation::bounds() const {
    constexpr float inf = std::numeric_limits<float>::infinity();
    std::array<Vec3f, 2> b{Vec3f{inf, inf, inf}, Vec3f{-inf, -inf, -inf}};
    size_t n = positions.size() / 3;
    for (size_t i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a) {
            float x = positions[i * 3 + a];
            b[0][a] = std::min(b[0][a], x);
            b[1][a] = std::max(b[1][a], x);
        }
    if (n == 0) b = {Vec3f{0, 0, 0}, Vec3f{0, 0, 0}};
    return b;
}

std::string MeshAnimation::content_hash() const {
    Hasher h;
    h.add("backlot-mesh-v1");
    h.add_pod(num_vertices).add_pod(num_frames).add_pod(fps);
    h.add(triangles.data(), triangles.size() * sizeof(triangles[0]));
    h.add(positions.data(), positions.size() * sizeof(float));
    h.add(corner_uvs.data(), corner_uvs.size() * sizeof(float));
    h.add(metadata.data(), metadata.size() * sizeof(Vec3f));
    return h.hex();
}

void MeshAnimation::validate() const {
    FileLoc loc{source_name};
    if (num_vertices <= 0) fail(Exit::data, loc, "mesh has no vertices");
    if (num_frames <= 0) fail(Exit::data, loc, "animation has no frames");
    if (!(fps > 0) || !std::isfinite(fps)) fail(Exit::data, loc, "frame rate must be positive, got ", fps);
    if (positions.size() != size_t(num_frames) * size_t(num_vertices) * 3)
        fail(Exit::internal, loc, "positions hold ", positions.size(), " floats, expected ",
             size_t(num_frames) * num_vertices * 3);
    for (size_t t = 0; t < triangles.size(); ++t)
        for (int c = 0; c < 3; ++c)
            if (triangles[t][c] < 0 || triangles[t][c] >= num_vertices)
                fail(Exit::data, loc, "triangle ", t, " uses vertex ", triangles[t][c], ", outside 0..",
                     num_vertices - 1);
    for (size_t i = 0; i < positions.size(); ++i)
        if (!std::isfinite(positions[i])) {
            size_t v = (i / 3) % num_vertices, f = i / 3 / num_vertices;
            fail(Exit::data, loc, "non-finite coordinate at frame ", f, ", vertex ", v);
        }
    if (!corner_uvs.empty() && corner_uvs.size() != triangles.size() * 6)
        fail(Exit::internal, loc, "corner uvs hold ", corner_uvs.size(), " floats, expected ", triangles.size() * 6);
    if (!metadata.empty()) {
        if (metadata.size() != size_t(num_frames))
            fail(Exit::data, loc, "metadata has ", metadata.size(), " arrows for ", num_frames, " frames");
        for (size_t f = 0; f < metadata.size(); ++f) {
            const auto& m = metadata[f];
            float len = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
            if (!std::isfinite(len) || len > 1.0f + 1e-4f)
                fail(Exit::data, loc, "metadata arrow of frame ", f, " has length ", len, ", expected <= 1");
        }
    }
}

void weld_by_position(MeshAnimation& anim) {
    const int n = anim.num_vertices, nf = anim.num_frames;
    // Key a vertex by its whole trajectory: vertices split at a UV seam move
    // together in every frame, distinct vertices that touch once do not.
    std::vector<uint64_t> key(n);
    for (int v = 0; v < n; ++v) {
        Hasher h;
        for (int f = 0; f < nf; ++f) h.add(anim.frame(f) + size_t(v) * 3, 3 * sizeof(float));
        key[v] = h.digest();
    }
    auto same = [&](int a, int b) {
        for (int f = 0; f < nf; ++f) {
            const float* pa = anim.frame(f) + size_t(a) * 3;
            const float* pb = anim.frame(f) + size_t(b) * 3;
            if (pa[0] != pb[0] || pa[1] != pb[1] || pa[2] != pb[2]) return false;
        }
        return true;
    };
    std::unordered_map<uint64_t, std::vector<int>> buckets;
    buckets.reserve(n);
    std::vector<int32_t> remap(n);
    int welded = 0;
    std::vector<int> first_of;  // welded index -> stored vertex
    for (int v = 0; v < n; ++v) {
        auto& bucket = buckets[key[v]];
        int found = -1;
        for (int w : bucket)
            if (same(w, v)) {
                found = remap[w];
                break;
            }
        if (found < 0) {
            found = welded++;
            first_of.push_back(v);
            bucket.push_back(v);
        }
        remap[v] = found;
    }
    if (welded == n) return;
    std::vector<float> pos(size_t(nf) * welded * 3);
    for (int f = 0; f < nf; ++f)
        for (int w = 0; w < welded; ++w)
            std::copy_n(anim.frame(f) + size_t(first_of[w]) * 3, 3, pos.data() + (size_t(f) * welded + w) * 3);
    for (auto& t : anim.triangles)
        for (auto& i : t) i = remap[i];
    for (auto& part : anim.parts) {
        // Parts become the welded range spanned by their stored vertices.
        int32_t lo = welded, hi = 0;
        for (int32_t v = part.vertex_begin; v < part.vertex_end; ++v) {
            lo = std::min(lo, remap[v]);
            hi = std::max(hi, remap[v] + 1);
        }
        part.vertex_begin = lo;
        part.vertex_end = std::max(lo, hi);
    }
    anim.positions = std::move(pos);
    anim.num_vertices = welded;
    anim.vertex_of_stored = std::move(remap);
}

}  // namespace synth
