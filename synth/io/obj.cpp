// OBJ reader (our own: NOTES.md lists what tinyobjloader lets through) and writer.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <string_view>

#include "base/error.h"
#include "base/file_util.h"
#include "base/log.h"
#include "io/mesh_anim.h"

namespace synth {
namespace {

struct LineCursor {
    std::string_view line;
    size_t pos = 0;
    void skip_space() {
        while (pos < line.size() && (line[pos] == ' ' || line[pos] == '\t')) ++pos;
    }
    bool at_end() {
        skip_space();
        return pos >= line.size() || line[pos] == '#';
    }
    std::string_view token() {
        skip_space();
        size_t start = pos;
        while (pos < line.size() && line[pos] != ' ' && line[pos] != '\t') ++pos;
        return line.substr(start, pos - start);
    }
    int col() const { return static_cast<int>(pos) + 1; }
};

class ObjParser {
public:
    explicit ObjParser(const std::filesystem::path& path) : m_path(path) {}

    ObjMesh parse() {
        std::vector<uint8_t> bytes = read_file_bytes(m_path);
        reject_export_junk(m_path,
                           std::vector<uint8_t>(bytes.begin(), bytes.begin() + std::min<size_t>(bytes.size(), 64)),
                           "an OBJ file");
        std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
        // A UTF-8 byte-order mark is legal and must not swallow the first vertex.
        if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
        if (text.find('\0') != std::string_view::npos)
            fail(Exit::data, {m_path.string()}, "not an OBJ file: it contains binary data");
        size_t start = 0;
        while (start < text.size()) {
            size_t end = text.find('\n', start);
            if (end == std::string_view::npos) end = text.size();
            std::string_view line = text.substr(start, end - start);
            if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
            ++m_line;
            parse_line(line);
            start = end + 1;
        }
        finish();
        return std::move(m_mesh);
    }

private:
    [[noreturn]] void error(int col, const std::string& msg) {
        fail(Exit::data, FileLoc{m_path.string(), m_line, col}, msg);
    }

    void note(const std::string& msg) { m_mesh.warnings.push_back(str_cat(m_path.string(), ":", m_line, ": ", msg)); }

    float parse_float(LineCursor& c, const char* what) {
        c.skip_space();
        int col = c.col();
        std::string_view tok = c.token();
        if (tok.empty()) error(col, str_cat("expected ", what, ", found end of line"));
        float value = 0;
        auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), value);
        if (ec == std::errc::result_out_of_range)
            error(col, str_cat(what, " \"", tok, "\" is out of range for a 32-bit float"));
        if (ec != std::errc() || ptr != tok.data() + tok.size())
            error(col, str_cat("expected ", what, ", found \"", tok, "\""));
        if (!std::isfinite(value)) error(col, str_cat(what, " is not finite (\"", tok, "\")"));
        return value;
    }

    // Resolve a 1-based or negative (relative) OBJ index against `count` items.
    int32_t resolve_index(std::string_view tok, int col, size_t count, const char* kind) {
        long long idx = 0;
        auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), idx);
        if (ec != std::errc() || ptr != tok.data() + tok.size())
            error(col, str_cat("expected a ", kind, " index, found \"", tok, "\""));
        if (idx == 0) error(col, str_cat(kind, " index 0 is invalid (OBJ indices start at 1)"));
        long long resolved = idx > 0 ? idx - 1 : static_cast<long long>(count) + idx;
        if (idx < 0 && resolved < 0)
            error(col, str_cat("relative ", kind, " index ", idx, " reaches before the first ", kind, " (only ", count,
                               " defined so far)"));
        if (resolved >= static_cast<long long>(count))
            error(col, str_cat(kind, " index ", idx, " is out of range (", count, " defined so far)"));
        return static_cast<int32_t>(resolved);
    }

    void start_part(std::string name) {
        close_part();
        m_part_name = std::move(name);
        m_part_begin = static_cast<int32_t>(m_mesh.positions.size() / 3);
        m_part_open = true;
    }
    void close_part() {
        int32_t end = static_cast<int32_t>(m_mesh.positions.size() / 3);
        if (m_part_open && end > m_part_begin) m_mesh.parts.push_back({m_part_name, m_part_begin, end});
        m_part_open = false;
    }

    void parse_line(std::string_view line) {
        LineCursor c{line};
        if (c.at_end()) return;
        std::string_view key = c.token();
        if (key == "v") {
            for (int a = 0; a < 3; ++a) m_mesh.positions.push_back(parse_float(c, "a vertex coordinate"));
            if (!c.at_end()) parse_float(c, "a vertex weight");  // optional w (or colour) ignored
        } else if (key == "vt") {
            m_uvs.push_back(parse_float(c, "a texture coordinate"));
            m_uvs.push_back(c.at_end() ? 0.0f : parse_float(c, "a texture coordinate"));
        } else if (key == "f") {
            parse_face(c);
        } else if (key == "o" || key == "g") {
            c.skip_space();
            std::string name(c.line.substr(c.pos));
            start_part(name.empty() ? std::string(key) : name);
        } else if (key == "mtllib") {
            c.skip_space();
            std::string name(c.line.substr(c.pos));
            auto mtl = m_path.parent_path() / name;
            std::error_code ec;
            if (name.find("..") != std::string::npos || std::filesystem::path(name).is_absolute())
                note(str_cat("mtllib \"", name, "\" points outside the folder; ignored"));
            else if (!std::filesystem::exists(mtl, ec))
                note(str_cat("material library \"", name, "\" not found; using default materials"));
        } else if (key == "vn" || key == "vp" || key == "s" || key == "usemtl" || key == "l" || key == "p" ||
                   key == "cstype" || key == "deg" || key == "curv" || key == "surf") {
            if ((key == "l" || key == "p") && !m_warned_lines) {
                note("line/point elements are ignored");
                m_warned_lines = true;
            }
        } else if (m_unknown.insert(std::string(key)).second) {
            // Other statements (free-form surfaces, render hints) are legal OBJ we do not use.
            note(str_cat("statement \"", key, "\" is not used; ignored"));
        }
    }

    void parse_face(LineCursor& c) {
        m_corner_v.clear();
        m_corner_t.clear();
        size_t nverts = m_mesh.positions.size() / 3, nuvs = m_uvs.size() / 2;
        while (!c.at_end()) {
            int col = c.col();
            std::string_view tok = c.token();
            size_t s1 = tok.find('/');
            std::string_view vtok = tok.substr(0, s1);
            m_corner_v.push_back(resolve_index(vtok, col, nverts, "vertex"));
            int32_t t = -1;
            if (s1 != std::string_view::npos) {
                size_t s2 = tok.find('/', s1 + 1);
                std::string_view ttok =
                    tok.substr(s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
                if (!ttok.empty()) t = resolve_index(ttok, col, nuvs, "texture coordinate");
            }
            m_corner_t.push_back(t);
        }
        if (m_corner_v.size() < 3) error(1, str_cat("a face needs at least 3 vertices, found ", m_corner_v.size()));
        bool has_t = m_corner_t[0] >= 0;
        for (int32_t t : m_corner_t)
            if ((t >= 0) != has_t) error(1, "a face mixes corners with and without texture coordinates");
        if (m_mesh.polygons == 0)
            m_faces_have_uvs = has_t;
        else if (has_t != m_faces_have_uvs)
            m_uvs_consistent = false;
        ++m_mesh.polygons;
        // Fan triangulation: deterministic, so every frame of a sequence triangulates alike.
        for (size_t k = 1; k + 1 < m_corner_v.size(); ++k) {
            std::array<int32_t, 3> tri{m_corner_v[0], m_corner_v[k], m_corner_v[k + 1]};
            if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
                ++m_degenerate;
                continue;
            }
            m_mesh.triangles.push_back(tri);
            std::array<int32_t, 3> uv{m_corner_t[0], m_corner_t[k], m_corner_t[k + 1]};
            for (int32_t t : uv) {
                m_tri_uv.push_back(t < 0 ? 0.0f : m_uvs[size_t(t) * 2]);
                m_tri_uv.push_back(t < 0 ? 0.0f : m_uvs[size_t(t) * 2 + 1]);
            }
        }
    }

    void finish() {
        close_part();
        if (m_mesh.positions.empty()) fail(Exit::data, {m_path.string()}, "OBJ file has no vertices");
        if (m_degenerate)
            m_mesh.warnings.push_back(
                str_cat(m_path.string(), ": dropped ", m_degenerate, " degenerate triangle(s) that repeat a vertex"));
        if (m_faces_have_uvs && m_uvs_consistent) m_mesh.corner_uvs = std::move(m_tri_uv);
        // A single part spanning everything says nothing.
        if (m_mesh.parts.size() == 1 && m_mesh.parts[0].vertex_begin == 0 &&
            size_t(m_mesh.parts[0].vertex_end) == m_mesh.positions.size() / 3)
            m_mesh.parts.clear();
    }

    std::filesystem::path m_path;
    int m_line = 0;
    ObjMesh m_mesh;
    std::vector<float> m_uvs, m_tri_uv;
    std::vector<int32_t> m_corner_v, m_corner_t;
    std::string m_part_name;
    int32_t m_part_begin = 0;
    bool m_part_open = false;
    bool m_faces_have_uvs = false, m_uvs_consistent = true, m_warned_lines = false;
    int m_degenerate = 0;
    std::set<std::string> m_unknown;
};

}  // namespace

ObjMesh read_obj(const std::filesystem::path& path) { return ObjParser(path).parse(); }

void write_obj(const std::filesystem::path& path, const MeshAnimation& anim, int rest_frame) {
    BL_CHECK(rest_frame >= 0 && rest_frame < anim.num_frames);
    std::string out;
    out.reserve(size_t(anim.num_vertices) * 40 + anim.triangles.size() * 40);
    char buf[160];
    out += "# written by Backlot\n";
    const float* p = anim.frame(rest_frame);
    const int N = anim.num_vertices;
    // Segments of consecutive vertices: each part's range, and the vertices of no
    // part between them. Each segment is written as "o name", its vertices, then
    // the faces whose last vertex lies in it, so that importers (Blender's among
    // them) give every part its own object and name. Vertex order is kept, so
    // a PC2 of the same mesh still applies; face order follows the segments.
    struct Segment {
        int begin, end;
        std::string name;
    };
    std::vector<const MeshAnimation::Part*> parts;
    for (const auto& part : anim.parts)
        if (part.vertex_begin < part.vertex_end && part.vertex_begin >= 0 && part.vertex_end <= N)
            parts.push_back(&part);
    std::stable_sort(parts.begin(), parts.end(), [](auto* a, auto* b) { return a->vertex_begin < b->vertex_begin; });
    std::vector<Segment> segments;
    int at = 0;
    for (const auto* part : parts) {
        if (part->vertex_begin < at) continue;  // overlapping ranges: the first wins
        if (part->vertex_begin > at) segments.push_back({at, part->vertex_begin, ""});
        segments.push_back({part->vertex_begin, part->vertex_end, part->name});
        at = part->vertex_end;
    }
    if (at < N || segments.empty()) segments.push_back({at, N, ""});
    std::vector<int> segment_of(size_t(N), 0);
    for (size_t k = 0; k < segments.size(); ++k)
        for (int v = segments[k].begin; v < segments[k].end; ++v) segment_of[size_t(v)] = int(k);
    std::vector<std::vector<size_t>> faces(segments.size());
    for (size_t t = 0; t < anim.triangles.size(); ++t) {
        const auto& tri = anim.triangles[t];
        faces[size_t(segment_of[size_t(std::max({tri[0], tri[1], tri[2]}))])].push_back(t);
    }
    const bool uvs = anim.has_uvs();
    size_t next_vt = 1;
    for (size_t k = 0; k < segments.size(); ++k) {
        const Segment& seg = segments[k];
        // A nameless stretch after a named part would join that part's object.
        if (!seg.name.empty())
            out += "o " + seg.name + "\n";
        else if (k > 0)
            out += "o unnamed_" + std::to_string(seg.begin) + "\n";
        for (int v = seg.begin; v < seg.end; ++v) {
            // %.9g round-trips every float exactly.
            int n = std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", p[v * 3], p[v * 3 + 1], p[v * 3 + 2]);
            out.append(buf, size_t(n));
        }
        if (uvs)
            for (size_t t : faces[k])
                for (int c = 0; c < 3; ++c) {
                    int n = std::snprintf(buf, sizeof buf, "vt %.9g %.9g\n", anim.corner_uvs[t * 6 + c * 2],
                                          anim.corner_uvs[t * 6 + c * 2 + 1]);
                    out.append(buf, size_t(n));
                }
        for (size_t t : faces[k]) {
            const auto& tri = anim.triangles[t];
            int n = uvs ? std::snprintf(buf, sizeof buf, "f %d/%zu %d/%zu %d/%zu\n", tri[0] + 1, next_vt, tri[1] + 1,
                                        next_vt + 1, tri[2] + 1, next_vt + 2)
                        : std::snprintf(buf, sizeof buf, "f %d %d %d\n", tri[0] + 1, tri[1] + 1, tri[2] + 1);
            out.append(buf, size_t(n));
            if (uvs) next_vt += 3;
        }
    }
    write_file_atomic(path, out);
}

}  // namespace synth
