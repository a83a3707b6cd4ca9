// glTF 2.0 reader: bakes a morph-target (and node TRS) animation into a
// MeshAnimation. tinygltf parses the JSON and buffers; everything it does not
// check (accessor bounds, versions, URIs that leave the asset's folder,
// unsupported features) is checked here before any byte is read.
//
// Decisions:
// - Every mesh node of the default scene (or scene 0, or every root node) is
//   baked; each primitive becomes one MeshAnimation::Part.
// - One animation is baked: the first that animates any of those nodes (others
//   are named in a warning). A file without one gives a single frame + warning.
// - Frames are the union of the animation's key times, or a regular grid at
//   LoadOptions::fps from the first to the last key. Key-time baking reports
//   fps = 1 / median key interval.
// - Texture coordinates are flipped to the OBJ convention (v up): v' = 1 - v.
// - Sparse accessors are expanded (not for indices). Skins, extensionsRequired,
//   non-triangle modes: errors.

#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <system_error>
#include <vector>

#include "base/error.h"
#include "base/file_util.h"
#include "base/log.h"
#include "base/parallel.h"
#include "io/mesh_anim.h"

namespace synth {
namespace {

namespace tg = tinygltf;

using Mat4 = std::array<double, 16>;  // column-major, as glTF stores it

/// Accessors without a bufferView are implicit zeros: cap what they may claim.
constexpr size_t MAX_ZERO_ELEMENTS = size_t(1) << 24;
/// Baked positions (floats) beyond this are refused rather than allocated.
constexpr size_t MAX_BAKED_FLOATS = size_t(1) << 28;
/// Numbers decoded from accessors, in all, per byte the file holds (JSON and
/// buffers) plus a floor: accessors may share bufferViews and implicit-zero
/// accessors hold no bytes, so without this a 2 KB file expanded to gigabytes.
/// Real assets decode a few numbers per byte (each morph target at most once
/// per base position).
constexpr size_t DECODED_PER_FILE_BYTE = 64;
constexpr size_t DECODED_FLOOR = size_t(1) << 20;

constexpr Mat4 IDENTITY{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

Mat4 mul(const Mat4& a, const Mat4& b) {
    Mat4 r{};
    for (int c = 0; c < 4; ++c)
        for (int row = 0; row < 4; ++row) {
            double s = 0;
            for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[c * 4 + k];
            r[c * 4 + row] = s;
        }
    return r;
}

/// T * R * S with rotation quaternion (x, y, z, w).
Mat4 compose_trs(const double* t, const double* q, const double* s) {
    double x = q[0], y = q[1], z = q[2], w = q[3];
    Mat4 m{};
    m[0] = (1 - 2 * (y * y + z * z)) * s[0];
    m[1] = (2 * (x * y + z * w)) * s[0];
    m[2] = (2 * (x * z - y * w)) * s[0];
    m[4] = (2 * (x * y - z * w)) * s[1];
    m[5] = (1 - 2 * (x * x + z * z)) * s[1];
    m[6] = (2 * (y * z + x * w)) * s[1];
    m[8] = (2 * (x * z + y * w)) * s[2];
    m[9] = (2 * (y * z - x * w)) * s[2];
    m[10] = (1 - 2 * (x * x + y * y)) * s[2];
    m[12] = t[0];
    m[13] = t[1];
    m[14] = t[2];
    m[15] = 1;
    return m;
}

// glTF's numeric codes by the names its specification gives them, with the
// size the reader decodes: bytes per component, components per element (0: a
// code it does not read, e.g. DOUBLE or the matrices).
struct GltfCode {
    int code;
    const char* name;
    int size;
};
constexpr GltfCode COMPONENT_TYPES[] = {
    {TINYGLTF_COMPONENT_TYPE_BYTE, "BYTE", 1},   {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, "UNSIGNED_BYTE", 1},
    {TINYGLTF_COMPONENT_TYPE_SHORT, "SHORT", 2}, {TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, "UNSIGNED_SHORT", 2},
    {TINYGLTF_COMPONENT_TYPE_INT, "INT", 4},     {TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, "UNSIGNED_INT", 4},
    {TINYGLTF_COMPONENT_TYPE_FLOAT, "FLOAT", 4}, {TINYGLTF_COMPONENT_TYPE_DOUBLE, "DOUBLE", 0}};
constexpr GltfCode TYPES[] = {{TINYGLTF_TYPE_SCALAR, "SCALAR", 1}, {TINYGLTF_TYPE_VEC2, "VEC2", 2},
                              {TINYGLTF_TYPE_VEC3, "VEC3", 3},     {TINYGLTF_TYPE_VEC4, "VEC4", 4},
                              {TINYGLTF_TYPE_MAT2, "MAT2", 0},     {TINYGLTF_TYPE_MAT3, "MAT3", 0},
                              {TINYGLTF_TYPE_MAT4, "MAT4", 0}};
constexpr GltfCode MODES[] = {{TINYGLTF_MODE_POINTS, "POINTS", 0},
                              {TINYGLTF_MODE_LINE, "LINES", 0},
                              {TINYGLTF_MODE_LINE_LOOP, "LINE_LOOP", 0},
                              {TINYGLTF_MODE_LINE_STRIP, "LINE_STRIP", 0},
                              {TINYGLTF_MODE_TRIANGLES, "TRIANGLES", 0},
                              {TINYGLTF_MODE_TRIANGLE_STRIP, "TRIANGLE_STRIP", 0},
                              {TINYGLTF_MODE_TRIANGLE_FAN, "TRIANGLE_FAN", 0}};

/// The entry of `code` in `table`; none for a code glTF does not define.
template <size_t N>
const GltfCode* find_code(const GltfCode (&table)[N], int code) {
    for (const GltfCode& c : table)
        if (c.code == code) return &c;
    return nullptr;
}
template <size_t N>
const char* code_name(const GltfCode (&table)[N], int code) {
    const GltfCode* c = find_code(table, code);
    return c ? c->name : "unknown";
}
template <size_t N>
int code_size(const GltfCode (&table)[N], int code) {
    const GltfCode* c = find_code(table, code);
    return c ? c->size : 0;
}

const char* component_name(int c) { return code_name(COMPONENT_TYPES, c); }
const char* type_name(int t) { return code_name(TYPES, t); }
const char* mode_name(int m) { return code_name(MODES, m); }
int component_size(int c) { return code_size(COMPONENT_TYPES, c); }
int type_width(int t) { return code_size(TYPES, t); }

/// One line from tinygltf's multi-line err/warn text.
std::string one_line(const std::string& text) {
    std::string out;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        std::string line = text.substr(start, end - start);
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
        if (!line.empty()) out += (out.empty() ? "" : "; ") + line;
        start = end + 1;
    }
    return out;
}

/// Messages quote names and URIs from the file: keep them one printable line
/// of bounded length.
std::string printable(const std::string& text, size_t max_chars = 400) {
    std::string out;
    for (unsigned char c : text) {
        if (out.size() >= max_chars) {
            out += "...";
            break;
        }
        out.push_back(c < 0x20 || c == 0x7f ? '?' : char(c));
    }
    return out;
}

// ---- file access restricted to the asset's folder ---------------------------

struct FsGuard {
    std::string base;       ///< absolute folder of the asset, no trailing '/'
    std::string violation;  ///< first refused URI, as a message
};

/// Whether tinygltf may open `joined` (= base + "/" + decoded URI). Refusals of
/// URIs that point outside the folder are recorded so that the load fails.
bool guard_allows(FsGuard& g, const std::string& joined) {
    std::string prefix = g.base + "/";
    // tinygltf also tries "./" + uri, relative to the working directory: never.
    if (joined.compare(0, prefix.size(), prefix) != 0) return false;
    std::string uri = joined.substr(prefix.size());
    auto refuse = [&](const std::string& why) {
        if (g.violation.empty()) g.violation = "URI \"" + uri + "\" " + why;
        return false;
    };
    const char* allowed = "; only data: URIs and relative file names inside the asset's folder are allowed";
    if (uri.empty()) return false;
    if (uri[0] == '/' || uri[0] == '\\') return refuse(std::string("is an absolute path") + allowed);
    if (uri.find(':') != std::string::npos)
        return refuse("uses a URI scheme other than data: (\"" + uri.substr(0, uri.find(':') + 1) + "\")" + allowed);
    size_t start = 0;
    while (start <= uri.size()) {
        size_t end = uri.find_first_of("/\\", start);
        if (end == std::string::npos) end = uri.size();
        if (uri.compare(start, end - start, "..") == 0 && end - start == 2)
            return refuse(std::string("leaves the asset's folder (\"..\")") + allowed);
        start = end + 1;
    }
    // A symbolic link inside the folder must not lead outside it either.
    std::error_code ec;
    fs::path real = fs::canonical(fs::path(joined), ec);
    if (ec) return false;  // missing: tinygltf reports "File not found"
    fs::path real_base = fs::canonical(fs::path(g.base), ec);
    if (ec) return false;
    std::string rs = real.string(), rb = real_base.string() + "/";
    if (rs.compare(0, rb.size(), rb) != 0) return refuse(std::string("resolves outside the asset's folder") + allowed);
    return fs::is_regular_file(real, ec);
}

bool fs_file_exists(const std::string& path, void* user) { return guard_allows(*static_cast<FsGuard*>(user), path); }

std::string fs_expand(const std::string& path, void*) { return path; }  // no "~" or $VAR expansion

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
    if (!guard_allows(*static_cast<FsGuard*>(user), path)) {
        if (err) *err = "access refused";
        return false;
    }
    std::ifstream f(path, std::ios::binary);
    if (!f) {
        if (err) *err = "cannot open";
        return false;
    }
    out->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    return true;
}

bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err = "writing is disabled";
    return false;
}

/// Keeps an image's encoded bytes instead of decoding it. Images stored in a
/// bufferView are copied later, after their bufferView passed the bounds check.
bool keep_encoded_image(tg::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                        int size, void*) {
    if (image->bufferView < 0 && bytes && size > 0) image->image.assign(bytes, bytes + size);
    image->as_is = true;
    return true;
}

// ---- the model, checked ------------------------------------------------------

enum class Path { translation, rotation, scale, weights };
enum class Interp { step, linear, cubic };

/// One animation channel, its keys read and checked.
struct Track {
    int node = -1;
    Path path = Path::weights;
    Interp interp = Interp::linear;
    int width = 0;  ///< values per key (3, 4, or the morph target count)
    std::vector<double> times;
    std::vector<double> values;  ///< keys x width (x3 for cubic: in-tangent, value, out-tangent)

    /// Value at time t (clamped to the key range) into out[0..width).
    void sample(double t, double* out) const;
};

void Track::sample(double t, double* out) const {
    const size_t n = times.size();
    const int stride = interp == Interp::cubic ? 3 * width : width;
    const int voff = interp == Interp::cubic ? width : 0;  // value within a key's triple
    auto value = [&](size_t k) { return values.data() + k * stride + voff; };
    if (n == 1 || t <= times[0]) {
        std::copy_n(value(0), width, out);
        return;
    }
    if (t >= times[n - 1]) {
        std::copy_n(value(n - 1), width, out);
        return;
    }
    size_t k = size_t(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
    const double dt = times[k + 1] - times[k];
    const double u = (t - times[k]) / dt;
    const double* a = value(k);
    const double* b = value(k + 1);
    if (interp == Interp::step || u == 0.0) {
        std::copy_n(a, width, out);
        return;
    }
    if (interp == Interp::cubic) {
        // Hermite spline with the out-tangent of key k and the in-tangent of k+1.
        const double* out_tan = values.data() + k * stride + 2 * width;
        const double* in_tan = values.data() + (k + 1) * stride;
        double u2 = u * u, u3 = u2 * u;
        double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
        for (int i = 0; i < width; ++i) out[i] = h00 * a[i] + h10 * dt * out_tan[i] + h01 * b[i] + h11 * dt * in_tan[i];
    } else if (path == Path::rotation) {
        // Spherical interpolation along the shorter arc.
        double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
        double sign = d < 0 ? -1.0 : 1.0;
        d *= sign;
        double wa, wb;
        if (d > 0.9995) {
            wa = 1 - u;
            wb = u;
        } else {
            double theta = std::acos(std::min(1.0, d));
            wa = std::sin((1 - u) * theta) / std::sin(theta);
            wb = std::sin(u * theta) / std::sin(theta);
        }
        for (int i = 0; i < 4; ++i) out[i] = wa * a[i] + wb * sign * b[i];
    } else {
        for (int i = 0; i < width; ++i) out[i] = a[i] * (1 - u) + b[i] * u;
    }
    if (path == Path::rotation) {
        double len = std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]);
        if (len > 0)
            for (int i = 0; i < 4; ++i) out[i] /= len;
    }
}

/// A primitive of a mesh node, read: its stored vertices become one Part.
struct Segment {
    int node = -1;
    std::string name;
    int32_t first_vertex = 0;
    int num_vertices = 0;
    std::vector<float> base;                 ///< N x 3 POSITION
    std::vector<std::vector<float>> deltas;  ///< per morph target: N x 3, or empty
};

class GltfReader {
public:
    /// `parse_errors`: what tinygltf put in its err text while still succeeding.
    GltfReader(const fs::path& path, const tg::Model& model, std::string parse_errors, uint64_t file_bytes)
        : m_path(path), m(model), m_loc{path.string()}, m_parse_errors(std::move(parse_errors)) {
        uint64_t held = file_bytes;
        for (const auto& b : model.buffers) held += b.data.size();
        m_decode_budget = DECODED_FLOOR + DECODED_PER_FILE_BYTE * held;
    }

    MeshAnimation read(const LoadOptions& options);

private:
    template <typename... Args>
    [[noreturn]] void bad(Args&&... args) const {
        fail(Exit::data, m_loc, std::forward<Args>(args)...);
    }

    template <typename T>
    const T& at(const std::vector<T>& list, int index, const std::string& what) const {
        if (index < 0 || size_t(index) >= list.size())
            bad(what, " refers to index ", index, ", but the file has ", list.size(), " entries");
        return list[size_t(index)];
    }

    void check_header();
    void collect_nodes();
    /// Reads accessor `index` as count x width numbers (normalized integers
    /// scaled to [0,1] / [-1,1]), checking its type, components, bounds, values.
    template <typename T = double>
    std::vector<T> read_numbers(int index, int expect_type, bool allow_normalized, const std::string& what,
                                size_t* count_out) const;
    std::vector<float> read_floats(int index, int expect_type, const std::string& what, size_t expect_count) const;
    std::vector<uint32_t> read_indices(int index, const std::string& what) const;
    /// Bounds of a bufferView within its buffer.
    const uint8_t* view_bytes(int view_index, const std::string& what, size_t* length) const;
    void read_tracks(const tg::Animation& anim, int anim_index);
    std::vector<double> sample_times(const LoadOptions& options, float* fps) const;
    Mat4 static_local(int node) const;
    void read_texture(MeshAnimation& out, const std::vector<int>& materials);

    /// What read_geometry gathers over the primitives.
    struct Geometry {
        std::vector<Segment> segments;
        std::vector<float> uvs;  ///< T x 3 x 2, filled per triangle when any primitive has them
        bool any_uvs = false;
        std::vector<int> materials;
        size_t degenerate = 0;
        int32_t total = 0;
    };
    std::vector<Segment> read_geometry(MeshAnimation& out);
    void read_primitive(int ni, size_t pi, const std::string& base_name, int targets, MeshAnimation& out, Geometry& g);
    std::vector<std::array<uint32_t, 3>> primitive_triangles(const tg::Primitive& prim, const std::string& what,
                                                             size_t n) const;
    std::vector<double> primitive_uvs(const tg::Primitive& prim, const std::string& what, size_t n, bool* found);
    std::vector<double> animation_times(const LoadOptions& options, float* fps);
    /// Per frame and mesh node (slot j of m_mesh_nodes): morph weights and world matrix.
    void node_poses(const std::vector<double>& times, std::vector<std::vector<double>>& frame_weights,
                    std::vector<Mat4>& frame_world) const;
    void bake(MeshAnimation& out, const std::vector<Segment>& segments, const std::vector<double>& times) const;
    void weld(MeshAnimation& out) const;

    fs::path m_path;
    const tg::Model& m;
    FileLoc m_loc;
    std::string m_parse_errors;
    std::vector<int> m_parent;      ///< per node
    std::vector<int> m_order;       ///< scene nodes, parents before children
    std::vector<int> m_mesh_nodes;  ///< nodes of m_order that use a mesh
    std::vector<char> m_relevant;   ///< node is a mesh node or an ancestor of one
    std::vector<Track> m_tracks;
    mutable size_t m_decoded = 0;  ///< numbers decoded so far, against m_decode_budget
    size_t m_decode_budget = 0;

    /// Count `numbers` more decoded numbers of accessor `name` against the budget.
    void charge(size_t numbers, const std::string& name) const {
        m_decoded += numbers;
        if (numbers > m_decode_budget || m_decoded > m_decode_budget)
            bad(name, " makes the file decode ", m_decoded, " numbers in all, more than ", m_decode_budget,
                " for a file of this size (counts too large for the data it holds)");
    }
};

void GltfReader::check_header() {
    const std::string& v = m.asset.version;
    if (!(v == "2" || v.rfind("2.", 0) == 0))
        bad("asset.version is \"", v, "\", expected a glTF 2.x asset (glTF 1.0 is not supported)");
    if (!m.asset.minVersion.empty() && m.asset.minVersion != "2.0")
        bad("asset.minVersion is \"", m.asset.minVersion, "\", this reader supports glTF 2.0");
    for (const auto& ext : m.extensionsRequired) {
        if (ext == "KHR_draco_mesh_compression")
            bad("extension KHR_draco_mesh_compression is required: Draco-compressed meshes are not supported; "
                "export without compression");
        bad("extension ", ext, " is required but not supported (extensionsRequired)");
    }
    if (!m.skins.empty())
        bad("skinning is not supported; bake it to a point cache (the file has ", m.skins.size(), " skins)");
    // tinygltf reports some problems in err even on success (e.g. a buffer
    // without uri); named features above get their own message first.
    if (!m_parse_errors.empty()) bad("invalid glTF: ", m_parse_errors);
    if (m.meshes.empty()) bad("the file holds no mesh, expected a glTF with a morph-target animated mesh");
}

void GltfReader::collect_nodes() {
    const int n = int(m.nodes.size());
    m_parent.assign(n, -1);
    for (int i = 0; i < n; ++i)
        for (int c : m.nodes[i].children) {
            at(m.nodes, c, str_cat("node ", i, " child"));
            if (m_parent[c] >= 0 || c == i)
                bad("node ", c, " has more than one parent (the node tree is not a forest)");
            m_parent[c] = i;
        }
    std::vector<int> roots;
    if (!m.scenes.empty()) {
        int s = m.defaultScene >= 0 ? m.defaultScene : 0;
        const auto& scene = at(m.scenes, s, "scene");
        for (int r : scene.nodes) {
            at(m.nodes, r, str_cat("scene ", s, " node"));
            roots.push_back(r);
        }
    } else {
        for (int i = 0; i < n; ++i)
            if (m_parent[i] < 0) roots.push_back(i);
    }
    // Depth-first, parents first; a visited mark catches cycles.
    std::vector<char> seen(n, 0);
    std::vector<int> stack(roots.rbegin(), roots.rend());
    for (int r : roots)
        if (m_parent[r] >= 0) bad("scene root node ", r, " is the child of node ", m_parent[r]);
    while (!stack.empty()) {
        int i = stack.back();
        stack.pop_back();
        if (seen[i]) bad("node ", i, " appears twice in the scene (a cycle in the node tree)");
        seen[i] = 1;
        m_order.push_back(i);
        const auto& kids = m.nodes[i].children;
        for (auto it = kids.rbegin(); it != kids.rend(); ++it) stack.push_back(*it);
    }
    m_relevant.assign(n, 0);
    for (int i : m_order) {
        const auto& node = m.nodes[i];
        if (node.skin >= 0) bad("node ", i, " is skinned: skinning is not supported; bake it to a point cache");
        if (node.mesh < 0) continue;
        at(m.meshes, node.mesh, str_cat("node ", i, " mesh"));
        m_mesh_nodes.push_back(i);
        for (int a = i; a >= 0; a = m_parent[a]) m_relevant[a] = 1;
    }
    if (m_mesh_nodes.empty()) bad("no node of the scene uses a mesh, expected a mesh node");
}

const uint8_t* GltfReader::view_bytes(int view_index, const std::string& what, size_t* length) const {
    const auto& view = at(m.bufferViews, view_index, what + " bufferView");
    const auto& buffer = at(m.buffers, view.buffer, str_cat("bufferView ", view_index, " buffer"));
    const size_t size = buffer.data.size();
    if (view.byteLength == 0) bad("bufferView ", view_index, " has byteLength 0");
    if (view.byteOffset > size || view.byteLength > size - view.byteOffset)
        bad("bufferView ", view_index, ", used by ", what, ", spans bytes ", view.byteOffset, "..",
            view.byteOffset + view.byteLength, " but buffer ", view.buffer, " holds ", size, " bytes");
    *length = view.byteLength;
    return buffer.data.data() + view.byteOffset;
}

/// One component of type `ct` at p, normalized integers scaled to [0,1] / [-1,1].
double decode_component(const uint8_t* p, int ct) {
    switch (ct) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, p, 4);
            return f;
        }
        case TINYGLTF_COMPONENT_TYPE_BYTE:
            return std::max(int8_t(p[0]) / 127.0, -1.0);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return p[0] / 255.0;
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t s;
            std::memcpy(&s, p, 2);
            return std::max(s / 32767.0, -1.0);
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t s;
            std::memcpy(&s, p, 2);
            return s / 65535.0;
        }
        default:
            return 0.0;
    }
}

/// An unsigned index of `size` bytes (1, 2 or 4) at p.
uint32_t decode_index(const uint8_t* p, size_t size) {
    if (size == 1) return p[0];
    if (size == 2) {
        uint16_t s;
        std::memcpy(&s, p, 2);
        return s;
    }
    uint32_t u;
    std::memcpy(&u, p, 4);
    return u;
}

bool is_index_component(int ct) {
    return ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
           ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
}

template <typename T>
std::vector<T> GltfReader::read_numbers(int index, int expect_type, bool allow_normalized, const std::string& what,
                                        size_t* count_out) const {
    const auto& acc = at(m.accessors, index, what + " accessor");
    const std::string name = str_cat("accessor ", index, " (", what, ")");
    if (acc.type != expect_type) bad(name, " has type ", type_name(acc.type), ", expected ", type_name(expect_type));
    const int ct = acc.componentType;
    const bool is_float = ct == TINYGLTF_COMPONENT_TYPE_FLOAT;
    const bool int_ok = allow_normalized && acc.normalized &&
                        (ct == TINYGLTF_COMPONENT_TYPE_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                         ct == TINYGLTF_COMPONENT_TYPE_SHORT || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
    if (!is_float && !int_ok)
        bad(name, " has component type ", component_name(ct), acc.normalized ? " (normalized)" : "", ", expected FLOAT",
            allow_normalized ? " or normalized BYTE/UNSIGNED_BYTE/SHORT/UNSIGNED_SHORT" : "");
    const int width = type_width(expect_type);
    const size_t csize = size_t(component_size(ct));
    const size_t elem = csize * width;
    const size_t count = acc.count;
    if (count == 0) bad(name, " has count 0");
    *count_out = count;
    auto decode = [&](const uint8_t* p, size_t i, T* dst) {
        for (int c = 0; c < width; ++c) {
            double v = decode_component(p + c * csize, ct);
            if (!std::isfinite(v)) bad(name, " element ", i, " component ", c, " is not finite (", v, ")");
            dst[c] = T(v);
        }
    };
    // No bufferView: all zeros (spec), e.g. a morph target that moves nothing.
    // Then nothing bounds the count but this limit.
    if (acc.bufferView < 0 && count > MAX_ZERO_ELEMENTS)
        bad(name, " has no bufferView and count ", count, "; more than ", MAX_ZERO_ELEMENTS,
            " implicit zero elements are refused");
    const uint8_t* bytes = nullptr;
    size_t stride = elem;
    if (acc.bufferView >= 0) {
        size_t length = 0;
        bytes = view_bytes(acc.bufferView, name, &length);
        const size_t view_stride = m.bufferViews[acc.bufferView].byteStride;
        if (view_stride != 0 && view_stride < elem)
            bad(name, " lies in bufferView ", acc.bufferView, " with byteStride ", view_stride,
                ", less than its element size ", elem);
        stride = view_stride ? view_stride : elem;
        // byteOffset + stride*(count-1) + elem <= byteLength, without overflow.
        if (acc.byteOffset > length || elem > length - acc.byteOffset ||
            count - 1 > (length - acc.byteOffset - elem) / stride)
            bad(name, " runs past its bufferView ", acc.bufferView, ": ", count, " elements of ", elem,
                " bytes with stride ", stride, " from byte ", acc.byteOffset, " need more than the view's ", length,
                " bytes");
    }
    charge(count * width, name);
    std::vector<T> out(count * width, T(0));
    if (bytes)
        for (size_t i = 0; i < count; ++i) decode(bytes + acc.byteOffset + i * stride, i, &out[i * width]);
    if (!acc.sparse.isSparse) return out;

    // Sparse: `n` (index, value) pairs replace elements of the dense data.
    const auto& sp = acc.sparse;
    const std::string sname = name + " sparse";
    if (sp.count < 1 || size_t(sp.count) > count) bad(sname, " count is ", sp.count, ", expected 1..", count);
    const size_t n = size_t(sp.count);
    if (!is_index_component(sp.indices.componentType))
        bad(sname, " indices have component type ", component_name(sp.indices.componentType),
            ", expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
    if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0) bad(sname, " has a negative byteOffset");
    const size_t isize = size_t(component_size(sp.indices.componentType));
    size_t ilen = 0, vlen = 0;
    const uint8_t* ibytes = view_bytes(sp.indices.bufferView, sname + " indices", &ilen);
    const uint8_t* vbytes = view_bytes(sp.values.bufferView, sname + " values", &vlen);
    const size_t ioff = size_t(sp.indices.byteOffset), voff = size_t(sp.values.byteOffset);
    if (ioff > ilen || n > (ilen - ioff) / isize)
        bad(sname, " indices run past bufferView ", sp.indices.bufferView, ": ", n, " indices of ", isize,
            " bytes from byte ", ioff, " need more than the view's ", ilen, " bytes");
    if (voff > vlen || n > (vlen - voff) / elem)
        bad(sname, " values run past bufferView ", sp.values.bufferView, ": ", n, " elements of ", elem,
            " bytes from byte ", voff, " need more than the view's ", vlen, " bytes");
    uint32_t previous = 0;
    for (size_t j = 0; j < n; ++j) {
        uint32_t i = decode_index(ibytes + ioff + j * isize, isize);
        if (i >= count) bad(sname, " index ", j, " is ", i, ", but the accessor has ", count, " elements");
        if (j > 0 && i <= previous) bad(sname, " indices must increase: index ", j, " is ", i, " after ", previous);
        previous = i;
        decode(vbytes + voff + j * elem, i, &out[size_t(i) * width]);
    }
    return out;
}

std::vector<float> GltfReader::read_floats(int index, int expect_type, const std::string& what,
                                           size_t expect_count) const {
    size_t count = 0;
    auto v = read_numbers<float>(index, expect_type, false, what, &count);
    if (count != expect_count)
        bad("accessor ", index, " (", what, ") has ", count, " elements, expected ", expect_count);
    return v;
}

std::vector<uint32_t> GltfReader::read_indices(int index, const std::string& what) const {
    const auto& acc = at(m.accessors, index, what + " accessor");
    const std::string name = str_cat("accessor ", index, " (", what, ")");
    if (acc.sparse.isSparse) bad(name, " is sparse: sparse index accessors are not supported");
    if (acc.type != TINYGLTF_TYPE_SCALAR) bad(name, " has type ", type_name(acc.type), ", expected SCALAR");
    const int ct = acc.componentType;
    if (!is_index_component(ct))
        bad(name, " has component type ", component_name(ct),
            ", expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
    if (acc.bufferView < 0) bad(name, " has no bufferView");
    if (acc.count == 0) bad(name, " has count 0");
    size_t length = 0;
    const uint8_t* bytes = view_bytes(acc.bufferView, name, &length);
    const size_t elem = size_t(component_size(ct));
    if (m.bufferViews[acc.bufferView].byteStride != 0 && m.bufferViews[acc.bufferView].byteStride != elem)
        bad(name, " lies in bufferView ", acc.bufferView, " with a byteStride, which index data must not have");
    if (acc.byteOffset > length || elem > length - acc.byteOffset ||
        acc.count - 1 > (length - acc.byteOffset - elem) / elem)
        bad(name, " runs past its bufferView ", acc.bufferView, ": ", acc.count, " indices of ", elem,
            " bytes from byte ", acc.byteOffset, " need more than the view's ", length, " bytes");
    charge(acc.count, name);
    std::vector<uint32_t> out(acc.count);
    for (size_t i = 0; i < acc.count; ++i) out[i] = decode_index(bytes + acc.byteOffset + i * elem, elem);
    return out;
}

int morph_target_count(const tg::Mesh& mesh) {
    return mesh.primitives.empty() ? 0 : int(mesh.primitives[0].targets.size());
}

void GltfReader::read_tracks(const tg::Animation& anim, int ai) {
    for (size_t ci = 0; ci < anim.channels.size(); ++ci) {
        const auto& ch = anim.channels[ci];
        const std::string what = str_cat("animation ", ai, " channel ", ci);
        Track track;
        if (ch.target_path == "translation")
            track.path = Path::translation, track.width = 3;
        else if (ch.target_path == "rotation")
            track.path = Path::rotation, track.width = 4;
        else if (ch.target_path == "scale")
            track.path = Path::scale, track.width = 3;
        else if (ch.target_path == "weights")
            track.path = Path::weights;
        else {
            warn(m_loc.str(), ": ", what, " animates \"", ch.target_path, "\", which is not supported; ignored");
            continue;
        }
        if (ch.target_node < 0) continue;  // targets something through an extension
        at(m.nodes, ch.target_node, what + " target node");
        if (!m_relevant[ch.target_node]) continue;  // moves nothing we bake
        const auto& node = m.nodes[ch.target_node];
        if (track.path == Path::weights) {
            if (node.mesh < 0) bad(what, " animates morph weights of node ", ch.target_node, ", which has no mesh");
            track.width = morph_target_count(m.meshes[node.mesh]);
            if (track.width == 0)
                bad(what, " animates morph weights of node ", ch.target_node, ", but its mesh has no morph targets");
        } else if (node.matrix.size() == 16) {
            bad(what, " animates ", ch.target_path, " of node ", ch.target_node, ", which has a matrix (must be TRS)");
        }
        track.node = ch.target_node;
        const auto& sampler = at(anim.samplers, ch.sampler, what + " sampler");
        const std::string swhat = str_cat("animation ", ai, " sampler ", ch.sampler);
        if (sampler.interpolation == "LINEAR")
            track.interp = Interp::linear;
        else if (sampler.interpolation == "STEP")
            track.interp = Interp::step;
        else if (sampler.interpolation == "CUBICSPLINE")
            track.interp = Interp::cubic;
        else
            bad(swhat, " has interpolation \"", sampler.interpolation, "\", expected LINEAR, STEP or CUBICSPLINE");
        size_t keys = 0;
        track.times = read_numbers(sampler.input, TINYGLTF_TYPE_SCALAR, false, swhat + " input", &keys);
        for (size_t k = 1; k < keys; ++k)
            if (!(track.times[k] > track.times[k - 1]))
                bad(swhat, " input times must increase: key ", k, " at ", track.times[k], " s follows ",
                    track.times[k - 1], " s");
        const size_t per_key = track.interp == Interp::cubic ? 3 : 1;
        size_t count = 0;
        if (track.path == Path::weights) {
            track.values = read_numbers(sampler.output, TINYGLTF_TYPE_SCALAR, true, swhat + " output", &count);
            if (count != keys * per_key * track.width)
                bad(swhat, " output has ", count, " weights, expected ", keys * per_key * track.width, " (", keys,
                    " keys x ", track.width, " morph targets", per_key == 3 ? " x 3 for CUBICSPLINE" : "", ")");
        } else {
            int type = track.width == 4 ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3;
            track.values = read_numbers(sampler.output, type, track.path == Path::rotation, swhat + " output", &count);
            if (count != keys * per_key)
                bad(swhat, " output has ", count, " values, expected ", keys * per_key, " (", keys, " keys",
                    per_key == 3 ? " x 3 for CUBICSPLINE" : "", ")");
        }
        m_tracks.push_back(std::move(track));
    }
}

std::vector<double> GltfReader::sample_times(const LoadOptions& options, float* fps) const {
    std::vector<double> keys;
    for (const auto& t : m_tracks) keys.insert(keys.end(), t.times.begin(), t.times.end());
    std::sort(keys.begin(), keys.end());
    // Channels keyed on the same frames may differ by float noise: merge those.
    std::vector<double> times;
    for (double t : keys)
        if (times.empty() || t - times.back() > 1e-6) times.push_back(t);
    if (options.fps > 0) {
        *fps = options.fps;
        const double span = times.back() - times.front();
        if (!(span * options.fps < 1e6))
            fail(Exit::usage, m_loc, "baking ", span, " s at ", options.fps, " fps gives more than a million frames");
        size_t n = size_t(std::floor(span * options.fps + 1e-6)) + 1;
        std::vector<double> grid(n);
        for (size_t i = 0; i < n; ++i) grid[i] = times.front() + double(i) / options.fps;
        return grid;
    }
    if (times.size() < 2) {
        *fps = 24.0f;
        return times;
    }
    std::vector<double> steps(times.size() - 1);
    for (size_t i = 0; i + 1 < times.size(); ++i) steps[i] = times[i + 1] - times[i];
    auto [lo, hi] = std::minmax_element(steps.begin(), steps.end());
    const double lo_step = *lo, hi_step = *hi;
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    double median = steps[steps.size() / 2];
    double rate = 1.0 / median;
    // Key times stored as float: 0.1 s steps read as 9.99999 fps otherwise.
    if (std::abs(rate - std::round(rate)) < 1e-3 * rate) rate = std::round(rate);
    *fps = float(rate);
    if (hi_step > lo_step * 1.01)
        warn(m_loc.str(), ": key times are unevenly spaced (", lo_step, " to ", hi_step,
             " s); frames are taken at the keys as if ", *fps, " fps; use --fps to resample evenly");
    return times;
}

Mat4 GltfReader::static_local(int i) const {
    const auto& node = m.nodes[i];
    auto check = [&](const std::vector<double>& v, size_t n, const char* what) {
        if (!v.empty() && v.size() != n) bad("node ", i, " ", what, " has ", v.size(), " numbers, expected ", n);
        for (double x : v)
            if (!std::isfinite(x)) bad("node ", i, " ", what, " holds a non-finite number");
    };
    check(node.matrix, 16, "matrix");
    check(node.translation, 3, "translation");
    check(node.rotation, 4, "rotation");
    check(node.scale, 3, "scale");
    if (node.matrix.size() == 16) {
        Mat4 r;
        std::copy_n(node.matrix.begin(), 16, r.begin());
        return r;
    }
    double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
    if (!node.translation.empty()) std::copy_n(node.translation.begin(), 3, t);
    if (!node.rotation.empty()) std::copy_n(node.rotation.begin(), 4, q);
    if (!node.scale.empty()) std::copy_n(node.scale.begin(), 3, s);
    return compose_trs(t, q, s);
}

/// The texture's file type from its first bytes ("" when neither PNG nor JPEG).
std::string sniff_image_mime(const std::vector<uint8_t>& b) {
    if (b.size() >= 8 && std::memcmp(b.data(), "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
    if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
    return "";
}

void GltfReader::read_texture(MeshAnimation& out, const std::vector<int>& materials) {
    int chosen = -1;
    for (int mi : materials) {
        if (mi < 0) continue;
        int ti = m.materials[mi].pbrMetallicRoughness.baseColorTexture.index;
        if (ti < 0) continue;
        const auto& tex = at(m.textures, ti, str_cat("material ", mi, " base colour texture"));
        if (tex.source < 0) continue;  // only an extension's image source
        at(m.images, tex.source, str_cat("texture ", ti, " source"));
        if (chosen < 0)
            chosen = tex.source;
        else if (chosen != tex.source)
            warn(m_loc.str(), ": primitives use different base-colour images; only image ", chosen, " is kept");
    }
    if (chosen < 0) return;
    const auto& image = m.images[chosen];
    std::vector<uint8_t> bytes;
    if (image.bufferView >= 0) {
        size_t length = 0;
        const uint8_t* p = view_bytes(image.bufferView, str_cat("image ", chosen), &length);
        bytes.assign(p, p + length);
    } else {
        bytes = image.image;
    }
    if (bytes.empty()) {
        warn(m_loc.str(), ": base-colour image ", chosen, " (\"", image.uri, "\") could not be read; no texture");
        return;
    }
    std::string mime = sniff_image_mime(bytes);
    if (mime.empty()) {
        warn(m_loc.str(), ": base-colour image ", chosen, " is neither PNG nor JPEG; no texture");
        return;
    }
    out.texture_bytes = std::move(bytes);
    out.texture_mime = mime;
}

// ---- geometry: one segment per primitive of every mesh node ----------------
std::vector<Segment> GltfReader::read_geometry(MeshAnimation& out) {
    Geometry g;
    for (int ni : m_mesh_nodes) {
        const auto& node = m.nodes[ni];
        const auto& mesh = m.meshes[node.mesh];
        const int targets = morph_target_count(mesh);
        const std::string base_name = !node.name.empty()   ? node.name
                                      : !mesh.name.empty() ? mesh.name
                                                           : str_cat("mesh", node.mesh);
        if (mesh.primitives.empty()) bad("mesh ", node.mesh, " has no primitives");
        for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) read_primitive(ni, pi, base_name, targets, out, g);
    }
    if (g.degenerate) warn(m_loc.str(), ": dropped ", g.degenerate, " triangles that repeat a vertex index");
    if (out.triangles.empty()) bad("the meshes hold no triangles");
    if (g.any_uvs) out.corner_uvs = std::move(g.uvs);
    read_texture(out, g.materials);
    out.num_vertices = g.total;
    return std::move(g.segments);
}

void GltfReader::read_primitive(int ni, size_t pi, const std::string& base_name, int targets, MeshAnimation& out,
                                Geometry& g) {
    const auto& node = m.nodes[ni];
    const auto& mesh = m.meshes[node.mesh];
    const auto& prim = mesh.primitives[pi];
    const std::string what = str_cat("mesh ", node.mesh, " primitive ", pi);
    if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
        prim.mode != TINYGLTF_MODE_TRIANGLE_FAN)
        bad(what, " has mode ", mode_name(prim.mode), " (", prim.mode,
            "), expected TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN");
    if (int(prim.targets.size()) != targets)
        bad(what, " has ", prim.targets.size(), " morph targets, primitive 0 has ", targets);
    auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) bad(what, " has no POSITION attribute");
    const int32_t total = g.total;
    Segment seg;
    seg.node = ni;
    seg.name = mesh.primitives.size() > 1 ? str_cat(base_name, "/", pi) : base_name;
    seg.first_vertex = total;
    size_t n = 0;
    seg.base = read_numbers<float>(pos_it->second, TINYGLTF_TYPE_VEC3, false, what + " POSITION", &n);
    if (n > size_t(INT32_MAX / 2) - size_t(total)) bad(what, " has too many vertices (", n, ")");
    seg.num_vertices = int(n);
    seg.deltas.resize(targets);
    for (int k = 0; k < targets; ++k) {
        auto it = prim.targets[k].find("POSITION");
        if (it == prim.targets[k].end()) continue;  // moves normals only
        seg.deltas[k] = read_floats(it->second, TINYGLTF_TYPE_VEC3, str_cat(what, " morph target ", k, " POSITION"), n);
    }
    const std::vector<std::array<uint32_t, 3>> tris = primitive_triangles(prim, what, n);
    g.materials.push_back(prim.material);
    bool has_uvs = false;
    const std::vector<double> tc = primitive_uvs(prim, what, n, &has_uvs);
    if (has_uvs) {
        if (!g.any_uvs) g.uvs.assign(out.triangles.size() * 6, 0.0f);
        g.any_uvs = true;
    }
    for (const auto& t : tris) {
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
            ++g.degenerate;
            continue;
        }
        out.triangles.push_back({total + int32_t(t[0]), total + int32_t(t[1]), total + int32_t(t[2])});
        if (!g.any_uvs) continue;
        for (int c = 0; c < 3; ++c) {
            // glTF puts v = 0 at the image top, OBJ at the bottom.
            g.uvs.push_back(tc.empty() ? 0.0f : float(tc[t[c] * 2]));
            g.uvs.push_back(tc.empty() ? 0.0f : float(1.0 - tc[t[c] * 2 + 1]));
        }
    }
    out.parts.push_back({seg.name, total, total + seg.num_vertices});
    g.total += seg.num_vertices;
    g.segments.push_back(std::move(seg));
}

// Corners (indexed or not), then triangulation of strips and fans.
std::vector<std::array<uint32_t, 3>> GltfReader::primitive_triangles(const tg::Primitive& prim, const std::string& what,
                                                                     size_t n) const {
    std::vector<uint32_t> corners;
    if (prim.indices >= 0) {
        corners = read_indices(prim.indices, what + " indices");
        for (size_t i = 0; i < corners.size(); ++i)
            if (corners[i] >= n)
                bad("accessor ", prim.indices, " (", what, " indices) index ", i, " is ", corners[i],
                    ", but the primitive has ", n, " vertices");
    } else {
        corners.resize(n);
        for (size_t i = 0; i < n; ++i) corners[i] = uint32_t(i);
    }
    std::vector<std::array<uint32_t, 3>> tris;
    if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
        if (corners.size() % 3 != 0) bad(what, " has ", corners.size(), " corners, not a multiple of 3 for TRIANGLES");
        for (size_t i = 0; i + 2 < corners.size(); i += 3) tris.push_back({corners[i], corners[i + 1], corners[i + 2]});
    } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        // Every other triangle is flipped to keep one winding.
        for (size_t i = 0; i + 2 < corners.size(); ++i)
            tris.push_back(i % 2 == 0 ? std::array<uint32_t, 3>{corners[i], corners[i + 1], corners[i + 2]}
                                      : std::array<uint32_t, 3>{corners[i + 1], corners[i], corners[i + 2]});
    } else {
        for (size_t i = 1; i + 1 < corners.size(); ++i) tris.push_back({corners[0], corners[i], corners[i + 1]});
    }
    return tris;
}

// Texture coordinates of the set the base-colour texture samples (n x 2); *found: the primitive has them.
std::vector<double> GltfReader::primitive_uvs(const tg::Primitive& prim, const std::string& what, size_t n,
                                              bool* found) {
    int uv_set = 0;
    if (prim.material >= 0) {
        const auto& mat = at(m.materials, prim.material, what + " material");
        if (mat.pbrMetallicRoughness.baseColorTexture.index >= 0)
            uv_set = mat.pbrMetallicRoughness.baseColorTexture.texCoord;
    }
    std::vector<double> tc;
    auto uv_it = prim.attributes.find(str_cat("TEXCOORD_", uv_set));
    if (uv_it != prim.attributes.end()) {
        size_t uv_count = 0;
        tc = read_numbers(uv_it->second, TINYGLTF_TYPE_VEC2, true, str_cat(what, " TEXCOORD_", uv_set), &uv_count);
        if (uv_count != n)
            bad("accessor ", uv_it->second, " (", what, " TEXCOORD_", uv_set, ") has ", uv_count,
                " elements, expected ", n, " like POSITION");
        *found = true;
    }
    return tc;
}

// ---- the animation: the first that moves the mesh, sampled at the frame times
std::vector<double> GltfReader::animation_times(const LoadOptions& options, float* fps) {
    int chosen = -1;
    std::vector<std::string> ignored;
    for (size_t ai = 0; ai < m.animations.size(); ++ai) {
        if (chosen >= 0) {
            ignored.push_back(m.animations[ai].name.empty() ? str_cat("#", ai) : "\"" + m.animations[ai].name + "\"");
            continue;
        }
        read_tracks(m.animations[ai], int(ai));
        if (!m_tracks.empty()) chosen = int(ai);
    }
    if (!ignored.empty()) {
        std::string names;
        for (const auto& s : ignored) names += (names.empty() ? "" : ", ") + s;
        warn(m_loc.str(), ": baking animation ", chosen, "; ignoring the other animations (", names, ")");
    }
    if (chosen < 0) {
        warn(m_loc.str(), ": no animation moves the mesh; read as a single frame");
        *fps = options.fps > 0 ? options.fps : 24.0f;
        return {0.0};
    }
    return sample_times(options, fps);
}

void GltfReader::node_poses(const std::vector<double>& times, std::vector<std::vector<double>>& frame_weights,
                            std::vector<Mat4>& frame_world) const {
    const int nf = int(times.size());
    // Static node state; tracks overwrite their part of it per frame.
    const size_t num_nodes = m.nodes.size();
    std::vector<std::array<double, 3>> trans(num_nodes), scale(num_nodes);
    std::vector<std::array<double, 4>> rot(num_nodes);
    std::vector<Mat4> local(num_nodes, IDENTITY), world(num_nodes, IDENTITY);
    std::vector<std::vector<double>> weights(num_nodes);
    std::vector<char> animated(num_nodes, 0);
    for (int i : m_order) {
        if (!m_relevant[i]) continue;
        local[i] = static_local(i);
        const auto& node = m.nodes[i];
        trans[i] = {0, 0, 0};
        rot[i] = {0, 0, 0, 1};
        scale[i] = {1, 1, 1};
        if (!node.translation.empty()) std::copy_n(node.translation.begin(), 3, trans[i].begin());
        if (!node.rotation.empty()) std::copy_n(node.rotation.begin(), 4, rot[i].begin());
        if (!node.scale.empty()) std::copy_n(node.scale.begin(), 3, scale[i].begin());
        if (node.mesh >= 0) {
            const auto& mesh = m.meshes[node.mesh];
            const size_t k = size_t(morph_target_count(mesh));
            const auto& w = !node.weights.empty() ? node.weights : mesh.weights;
            if (!w.empty() && w.size() != k)
                bad(node.weights.empty() ? str_cat("mesh ", node.mesh) : str_cat("node ", i), " has ", w.size(),
                    " default weights for ", k, " morph targets");
            for (double x : w)
                if (!std::isfinite(x)) bad("node ", i, " default morph weights hold a non-finite number");
            weights[i] = w.empty() ? std::vector<double>(k, 0.0) : w;
        }
    }
    for (const auto& t : m_tracks)
        if (t.path != Path::weights) animated[t.node] = 1;
    const std::vector<std::vector<double>> default_weights = weights;

    // Per frame and mesh node: its morph weights and world matrix (cheap, serial).
    const size_t num_mesh_nodes = m_mesh_nodes.size();
    frame_weights.assign(size_t(nf) * num_mesh_nodes, {});
    frame_world.assign(size_t(nf) * num_mesh_nodes, Mat4{});
    for (int f = 0; f < nf; ++f) {
        weights = default_weights;
        for (const auto& track : m_tracks) {
            double* dst = track.path == Path::translation ? trans[track.node].data()
                          : track.path == Path::rotation  ? rot[track.node].data()
                          : track.path == Path::scale     ? scale[track.node].data()
                                                          : weights[track.node].data();
            track.sample(times[f], dst);
        }
        for (int i : m_order) {
            if (!m_relevant[i]) continue;
            Mat4 l = animated[i] ? compose_trs(trans[i].data(), rot[i].data(), scale[i].data()) : local[i];
            world[i] = m_parent[i] >= 0 ? mul(world[m_parent[i]], l) : l;
        }
        for (size_t j = 0; j < num_mesh_nodes; ++j) {
            frame_weights[size_t(f) * num_mesh_nodes + j] = weights[m_mesh_nodes[j]];
            frame_world[size_t(f) * num_mesh_nodes + j] = world[m_mesh_nodes[j]];
        }
    }
}

// ---- bake ---------------------------------------------------------------
void GltfReader::bake(MeshAnimation& out, const std::vector<Segment>& segments,
                      const std::vector<double>& times) const {
    const int32_t total = out.num_vertices;
    if (times.size() > MAX_BAKED_FLOATS / 3 / size_t(total))
        bad("baking ", times.size(), " frames of ", total, " vertices is more than this reader holds (",
            MAX_BAKED_FLOATS, " coordinates)");
    const int nf = int(times.size());
    out.num_frames = nf;
    out.positions.assign(size_t(nf) * total * 3, 0.0f);
    std::vector<std::vector<double>> frame_weights;
    std::vector<Mat4> frame_world;
    node_poses(times, frame_weights, frame_world);
    const size_t num_mesh_nodes = m_mesh_nodes.size();
    std::vector<int> mesh_slot(m.nodes.size(), -1);
    for (size_t j = 0; j < num_mesh_nodes; ++j) mesh_slot[m_mesh_nodes[j]] = int(j);
    // Vertices: frames are independent, each writes only its own slice.
    parallel_for(0, nf, 1, [&](int64_t f_begin, int64_t f_end) {
        std::vector<std::pair<const float*, double>> active;
        for (int64_t f = f_begin; f < f_end; ++f) {
            float* frame = out.frame(int(f));
            for (const auto& seg : segments) {
                const size_t slot = size_t(f) * num_mesh_nodes + size_t(mesh_slot[seg.node]);
                const Mat4& world_from_mesh = frame_world[slot];
                const bool identity = world_from_mesh == IDENTITY;
                const auto& w = frame_weights[slot];
                active.clear();
                for (size_t k = 0; k < seg.deltas.size(); ++k)
                    if (w[k] != 0 && !seg.deltas[k].empty()) active.push_back({seg.deltas[k].data(), w[k]});
                for (int v = 0; v < seg.num_vertices; ++v) {
                    double p[3];
                    for (int a = 0; a < 3; ++a) {
                        // Sum the deltas first (target order), then add the base.
                        double d = 0;
                        for (const auto& [delta, wk] : active) d += wk * delta[size_t(v) * 3 + a];
                        p[a] = double(seg.base[size_t(v) * 3 + a]) + d;
                    }
                    float* dst = frame + size_t(seg.first_vertex + v) * 3;
                    const Mat4& M = world_from_mesh;
                    for (int a = 0; a < 3; ++a)
                        dst[a] =
                            identity ? float(p[a]) : float(M[a] * p[0] + M[4 + a] * p[1] + M[8 + a] * p[2] + M[12 + a]);
                }
            }
        }
    });

    for (size_t i = 0; i < out.positions.size(); ++i)
        if (!std::isfinite(out.positions[i]))
            bad("baked position of vertex ", (i / 3) % total, " at frame ", i / 3 / total,
                " is not finite (weights or transforms overflow)");
}

// ---- weld seams ---------------------------------------------------------
void GltfReader::weld(MeshAnimation& out) const {
    weld_by_position(out);
    // Welding can collapse a zero-area triangle whose corners were split.
    size_t kept = 0, dropped = 0;
    for (size_t t = 0; t < out.triangles.size(); ++t) {
        const auto& tri = out.triangles[t];
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
            ++dropped;
            continue;
        }
        out.triangles[kept] = tri;
        if (!out.corner_uvs.empty()) std::copy_n(&out.corner_uvs[t * 6], 6, &out.corner_uvs[kept * 6]);
        ++kept;
    }
    if (dropped) {
        warn(m_loc.str(), ": dropped ", dropped, " zero-area triangles collapsed by welding");
        out.triangles.resize(kept);
        if (!out.corner_uvs.empty()) out.corner_uvs.resize(kept * 6);
    }
}

MeshAnimation GltfReader::read(const LoadOptions& options) {
    check_header();
    collect_nodes();
    MeshAnimation out;
    out.source_name = m_path.string();
    const std::vector<Segment> segments = read_geometry(out);
    const std::vector<double> times = animation_times(options, &out.fps);
    bake(out, segments, times);
    if (options.weld) weld(out);
    out.validate();
    return out;
}

MeshAnimation read_gltf_checked(const std::filesystem::path& path, const LoadOptions& options) {
    const FileLoc loc{path.string()};
    const uint64_t size = file_size_checked(path);
    // tinygltf takes 32-bit lengths; real assets of ours are far smaller.
    const uint64_t max_bytes = uint64_t(1) << 31;
    auto bytes = read_file_bytes(path, max_bytes);
    reject_export_junk(path, std::vector<uint8_t>(bytes.begin(), bytes.begin() + std::min<size_t>(bytes.size(), 64)),
                       "a glTF file");
    const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (size < 12) fail(Exit::data, loc, "file is ", size, size == 1 ? " byte" : " bytes", ", too short to be glTF");
    if (binary) {
        uint32_t version, length;
        std::memcpy(&version, bytes.data() + 4, 4);
        std::memcpy(&length, bytes.data() + 8, 4);
        if (version != 2) fail(Exit::data, loc, "GLB container version ", version, ", expected 2 (glTF 2.0)");
        if (length > size)
            fail(Exit::data, loc, "truncated GLB: its header declares ", length, " bytes but the file has ", size);
        if (length < 20) fail(Exit::data, loc, "GLB header declares ", length, " bytes, too short for a JSON chunk");
    } else {
        if (ext == ".glb")
            fail(Exit::data, loc, "not a GLB file: it does not start with the \"glTF\" magic (", size, " bytes)");
    }

    tg::TinyGLTF loader;
    FsGuard guard;
    std::error_code ec;
    guard.base = fs::absolute(path, ec).parent_path().lexically_normal().string();
    while (guard.base.size() > 1 && guard.base.back() == '/') guard.base.pop_back();
    loader.SetFsCallbacks(tg::FsCallbacks{&fs_file_exists, &fs_expand, &fs_read, &fs_write, &guard});
    loader.SetImageLoader(&keep_encoded_image, nullptr);
    tg::Model model;
    std::string err, warn_text;
    bool ok = false;
    try {
        ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn_text, bytes.data(), unsigned(bytes.size()),
                                                  guard.base)
                    : loader.LoadASCIIFromString(&model, &err, &warn_text, reinterpret_cast<const char*>(bytes.data()),
                                                 unsigned(bytes.size()), guard.base);
    } catch (const std::exception& e) {
        // tinygltf indexes some fields unchecked with .at() (a buffer of
        // byteLength 0, an empty image): its exception means a malformed file.
        fail(Exit::data, loc, "not a valid glTF", binary ? " binary" : "", " file: tinygltf failed (", e.what(),
             "); a buffer, bufferView or image is empty or out of range");
    }
    if (!guard.violation.empty()) fail(Exit::data, loc, guard.violation);
    if (!ok) {
        std::string msg = one_line(err);
        fail(Exit::data, loc, "not a valid glTF", binary ? " binary" : "",
             " file: ", msg.empty() ? "tinygltf failed" : msg);
    }
    // Warnings of tinygltf stay warnings, with the file named.
    if (!one_line(warn_text).empty()) warn(loc.str(), ": ", printable(one_line(warn_text)));
    bytes = {};
    return GltfReader(path, model, one_line(err), size).read(options);
}

}  // namespace

MeshAnimation read_gltf(const std::filesystem::path& path, const LoadOptions& options) {
    try {
        return read_gltf_checked(path, options);
    } catch (const Error& e) {
        throw Error(e.code(), e.loc(), printable(e.what()));
    }
}

}  // namespace synth
