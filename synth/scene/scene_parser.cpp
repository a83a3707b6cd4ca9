// Scene file v1 reader. Each section reader below lists the keys it reads
// (type, unit, default, range) next to the code that reads them; the same
// reference, with examples, is SCENE_FILE.md.
#include "scene/scene_parser.h"

#include "scene/options.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "base/enum_names.h"
#include "base/file_util.h"
#include "base/log.h"
#include "scene/toml_guard.h"

namespace synth {

namespace fs = std::filesystem;

// ---- small helpers ------------------------------------------------------------

int SceneDesc::find_template(const std::string& n) const {
    for (size_t i = 0; i < templates.size(); ++i)
        if (templates[i].name == n) return static_cast<int>(i);
    return -1;
}

// The scene file's names of `kind`, which the parser also reads, in enumerator order.
constexpr std::array TEMPLATE_KIND_NAMES = {"stationary", "dynamic"};
static_assert(TEMPLATE_KIND_NAMES.size() == enum_count(TemplateKind::dynamic));

const char* to_string(TemplateKind k) { return enum_entry(TEMPLATE_KIND_NAMES, k); }

std::string Diagnostic::str() const {
    return loc.str() + (severity == Severity::error ? ": error: " : ": warning: ") + message;
}

bool SceneParseResult::ok() const { return error_count() == 0; }

int SceneParseResult::error_count() const {
    return static_cast<int>(std::count_if(diagnostics.begin(), diagnostics.end(), [](const Diagnostic& d) {
        return d.severity == Diagnostic::Severity::error;
    }));
}

int edit_distance(std::string_view a, std::string_view b) {
    // Optimal string alignment: Levenshtein plus adjacent transpositions ("fsp" -> "fps" is 1).
    const size_t n = a.size(), m = b.size();
    std::vector<int> d((n + 1) * (m + 1));
    auto at = [&](size_t i, size_t j) -> int& { return d[i * (m + 1) + j]; };
    for (size_t i = 0; i <= n; ++i) at(i, 0) = static_cast<int>(i);
    for (size_t j = 0; j <= m; ++j) at(0, j) = static_cast<int>(j);
    for (size_t i = 1; i <= n; ++i)
        for (size_t j = 1; j <= m; ++j) {
            int cost = a[i - 1] == b[j - 1] ? 0 : 1;
            at(i, j) = std::min({at(i - 1, j) + 1, at(i, j - 1) + 1, at(i - 1, j - 1) + cost});
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
                at(i, j) = std::min(at(i, j), at(i - 2, j - 2) + 1);
        }
    return at(n, m);
}

std::string closest_match(std::string_view word, const std::vector<std::string>& candidates) {
    int best = std::numeric_limits<int>::max();
    std::string match;
    for (const auto& c : candidates) {
        int d = edit_distance(word, c);
        if (d < best) best = d, match = c;
    }
    int limit = std::max<int>(1, static_cast<int>(word.size()) / 3);
    return best <= limit ? match : std::string();
}

namespace {

const std::vector<std::string> SAMPLE_NAMES = {"flag", "bamboo",    "bamboo1",  "bamboo2",
                                               "dove", "composite", "quadruped"};

std::string fmt_num(double v) {
    std::ostringstream s;
    s.precision(10);
    s << v;
    return s.str();
}

/// Allowed interval of a number; messages say it the way a user reads it.
struct Limits {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool lo_open = false, hi_open = false;

    bool contains(double v) const {
        if (lo_open ? !(v > lo) : !(v >= lo)) return false;
        if (hi_open ? !(v < hi) : !(v <= hi)) return false;
        return true;
    }
    std::string describe() const {
        bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
        if (has_lo && has_hi)
            return str_cat("in ", lo_open ? "(" : "[", fmt_num(lo), ", ", fmt_num(hi), hi_open ? ")" : "]");
        if (has_lo) return str_cat(lo_open ? "> " : ">= ", fmt_num(lo));
        if (has_hi) return str_cat(hi_open ? "< " : "<= ", fmt_num(hi));
        return "finite";
    }
};
Limits any() { return {}; }
Limits at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }
Limits above(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, false}; }
Limits between(double lo, double hi) { return {lo, hi, false, false}; }
Limits open_closed(double lo, double hi) { return {lo, hi, true, false}; }
Limits open_open(double lo, double hi) { return {lo, hi, true, true}; }
/// Scene-space positions and directions (metres): |x| <= MAX_SCENE_COORD.
Limits coord() { return between(-MAX_SCENE_COORD, MAX_SCENE_COORD); }

// What a value is, as the diagnostics name it ("nothing" for node_type::none).
constexpr std::array TOML_TYPE_NAMES = {
    "nothing",   "a table", "an array", "a string",   "an integer", "a floating-point number",
    "a boolean", "a date",  "a time",   "a date-time"};
static_assert(TOML_TYPE_NAMES.size() == enum_count(toml::node_type::date_time));

const char* type_name(toml::node_type t) { return enum_entry(TOML_TYPE_NAMES, t, "nothing"); }

/// Collects diagnostics for one file.
class Reporter {
public:
    Reporter(std::string file, std::vector<Diagnostic>& out) : m_file(std::move(file)), m_out(out) {}

    FileLoc loc(const toml::source_region& r) const {
        FileLoc l{m_file, static_cast<int>(r.begin.line), static_cast<int>(r.begin.column)};
        if (l.line <= 0) l.line = 1, l.col = 1;
        return l;
    }
    FileLoc loc(const toml::node& n) const { return loc(n.source()); }
    FileLoc loc(const toml::key& k) const { return loc(k.source()); }

    template <typename... Args>
    void error(const FileLoc& l, Args&&... args) {
        m_out.push_back({Diagnostic::Severity::error, l, str_cat(std::forward<Args>(args)...)});
    }
    template <typename... Args>
    void warning(const FileLoc& l, Args&&... args) {
        m_out.push_back({Diagnostic::Severity::warning, l, str_cat(std::forward<Args>(args)...)});
    }
    const std::string& file() const { return m_file; }

private:
    std::string m_file;
    std::vector<Diagnostic>& m_out;
};

/// Reads the keys of one TOML table, remembering which were asked for, so that
/// finish() can report every key nobody read (pbrt's ReportUnused).
class TableReader {
public:
    TableReader(Reporter& rep, const toml::table& t, std::string path, std::string title)
        : m_rep(rep), m_table(t), m_path(std::move(path)), m_title(std::move(title)) {}

    FileLoc loc() const { return m_rep.loc(m_table); }
    const std::string& path() const { return m_path; }
    Reporter& rep() { return m_rep; }
    std::string key_path(std::string_view key) const {
        return m_path.empty() ? std::string(key) : m_path + "." + std::string(key);
    }

    /// The node at `key` (marked as read), or nullptr.
    const toml::node* get(std::string_view key) {
        m_known.emplace_back(key);
        return m_table.get(key);
    }
    bool has(std::string_view key) const { return m_table.contains(key); }

    const toml::node* require(std::string_view key) {
        const toml::node* n = get(key);
        if (!n) m_rep.error(loc(), "missing required key \"", key_path(key), "\"");
        return n;
    }

    void type_error(std::string_view key, const toml::node& n, const char* expected) {
        m_rep.error(m_rep.loc(n), "\"", key_path(key), "\" must be ", expected, ", not ", type_name(n.type()));
    }

    // Each reader leaves `out` unchanged unless the value is present and valid.
    bool read_int(std::string_view key, int64_t& out, Limits lim, bool required = false) {
        const toml::node* n = required ? require(key) : get(key);
        return n && int_value(*n, key_path(key), out, lim);
    }
    bool read_int(std::string_view key, int& out, Limits lim, bool required = false) {
        int64_t v = out;
        if (!read_int(key, v, lim, required)) return false;
        out = static_cast<int>(v);
        return true;
    }
    bool read_number(std::string_view key, double& out, Limits lim, bool required = false) {
        const toml::node* n = required ? require(key) : get(key);
        return n && number_value(*n, key_path(key), out, lim);
    }
    /// A value of TOML's type T (bool, std::string); else a type error that names `expected`.
    template <typename T>
    bool read_typed(std::string_view key, T& out, const char* expected, bool required) {
        const toml::node* n = required ? require(key) : get(key);
        if (!n) return false;
        if (auto v = n->as<T>()) {
            out = v->get();
            return true;
        }
        type_error(key, *n, expected);
        return false;
    }
    bool read_bool(std::string_view key, bool& out) { return read_typed(key, out, "a boolean", false); }
    bool read_string(std::string_view key, std::string& out, bool required = false) {
        return read_typed(key, out, "a string", required);
    }
    /// A string from a fixed set, with a did-you-mean.
    bool read_choice(std::string_view key, const std::vector<std::string>& choices, int& out) {
        std::string s;
        if (!read_string(key, s)) return false;
        for (size_t i = 0; i < choices.size(); ++i)
            if (choices[i] == s) {
                out = static_cast<int>(i);
                return true;
            }
        std::string list;
        for (const auto& c : choices) list += (list.empty() ? "\"" : ", \"") + c + "\"";
        std::string hint = closest_match(s, choices);
        m_rep.error(m_rep.loc(*m_table.get(key)), "\"", key_path(key), "\" = \"", s, "\" is not one of ", list,
                    hint.empty() ? "" : str_cat("; did you mean \"", hint, "\"?"));
        return false;
    }
    /// An array of exactly N numbers.
    template <size_t N>
    bool read_vec(std::string_view key, std::array<double, N>& out, Limits lim, bool required = false) {
        const toml::node* n = required ? require(key) : get(key);
        return n && vec_value<N>(*n, key_path(key), out, lim);
    }
    /// [min, max] with min <= max, each within `lim`.
    bool read_range(std::string_view key, Range& out, Limits lim) {
        std::array<double, 2> v{};
        if (!read_vec<2>(key, v, lim)) return false;
        if (v[0] > v[1]) {
            m_rep.error(m_rep.loc(*m_table.get(key)), "\"", key_path(key), "\" = [", fmt_num(v[0]), ", ", fmt_num(v[1]),
                        "] has min > max");
            return false;
        }
        out = {v[0], v[1]};
        return true;
    }

    // ---- value checks usable on any node (array elements) ----
    bool int_value(const toml::node& n, const std::string& what, int64_t& out, Limits lim) {
        auto i = n.as_integer();
        if (!i) {
            m_rep.error(m_rep.loc(n), "\"", what, "\" must be an integer, not ", type_name(n.type()));
            return false;
        }
        if (!lim.contains(static_cast<double>(i->get()))) {
            m_rep.error(m_rep.loc(n), "\"", what, "\" = ", i->get(), " is out of range: must be ", lim.describe());
            return false;
        }
        out = i->get();
        return true;
    }
    bool number_value(const toml::node& n, const std::string& what, double& out, Limits lim) {
        double v;
        if (auto i = n.as_integer()) {
            v = static_cast<double>(i->get());
        } else if (auto f = n.as_floating_point()) {
            v = f->get();
        } else {
            m_rep.error(m_rep.loc(n), "\"", what, "\" must be a number, not ", type_name(n.type()));
            return false;
        }
        if (!std::isfinite(v)) {
            m_rep.error(m_rep.loc(n), "\"", what, "\" must be finite");
            return false;
        }
        if (!lim.contains(v)) {
            m_rep.error(m_rep.loc(n), "\"", what, "\" = ", fmt_num(v), " is out of range: must be ", lim.describe());
            return false;
        }
        out = v;
        return true;
    }
    template <size_t N>
    bool vec_value(const toml::node& n, const std::string& what, std::array<double, N>& out, Limits lim) {
        auto a = n.as_array();
        if (!a) {
            m_rep.error(m_rep.loc(n), "\"", what, "\" must be an array of ", N, " numbers, not ", type_name(n.type()));
            return false;
        }
        if (a->size() != N) {
            m_rep.error(m_rep.loc(n), "\"", what, "\" must have ", N, " numbers, not ", a->size());
            return false;
        }
        std::array<double, N> v{};
        bool ok = true;
        for (size_t i = 0; i < N; ++i) ok &= number_value(*a->get(i), str_cat(what, "[", i, "]"), v[i], lim);
        if (ok) out = v;
        return ok;
    }

    /// A sub-table (or nullptr, reporting a type error when present but not a table).
    const toml::table* get_table(std::string_view key) {
        const toml::node* n = get(key);
        if (!n) return nullptr;
        if (auto t = n->as_table()) return t;
        type_error(key, *n, "a table");
        return nullptr;
    }
    /// An array (or nullptr with a type error).
    const toml::array* get_array(std::string_view key, bool required = false) {
        const toml::node* n = required ? require(key) : get(key);
        if (!n) return nullptr;
        if (auto a = n->as_array()) return a;
        type_error(key, *n, "an array");
        return nullptr;
    }

    /// Report every key of the table that no reader asked for.
    void finish() {
        for (auto&& [k, v] : m_table) {
            if (std::find(m_known.begin(), m_known.end(), k.str()) != m_known.end()) continue;
            std::string hint = closest_match(k.str(), m_known);
            m_rep.error(m_rep.loc(k), "unknown key \"", k.str(), "\" ",
                        m_title.empty() ? "at the top level" : "in " + m_title,
                        hint.empty() ? "" : str_cat("; did you mean \"", hint, "\"?"));
        }
    }

private:
    Reporter& m_rep;
    const toml::table& m_table;
    std::string m_path;   // "region[2]"
    std::string m_title;  // "[[region]]"
    std::vector<std::string> m_known;
};

double length3(const Vec3d& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// ---- geometry checks for polygons ----------------------------------------------

double cross2(const Vec2d& o, const Vec2d& a, const Vec2d& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

bool on_segment(const Vec2d& p, const Vec2d& q, const Vec2d& r) {
    return std::min(p[0], r[0]) <= q[0] && q[0] <= std::max(p[0], r[0]) && std::min(p[1], r[1]) <= q[1] &&
           q[1] <= std::max(p[1], r[1]);
}

bool segments_intersect(const Vec2d& p1, const Vec2d& p2, const Vec2d& p3, const Vec2d& p4) {
    double d1 = cross2(p3, p4, p1), d2 = cross2(p3, p4, p2), d3 = cross2(p1, p2, p3), d4 = cross2(p1, p2, p4);
    if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
    if (d1 == 0 && on_segment(p3, p1, p4)) return true;
    if (d2 == 0 && on_segment(p3, p2, p4)) return true;
    if (d3 == 0 && on_segment(p1, p3, p2)) return true;
    if (d4 == 0 && on_segment(p1, p4, p2)) return true;
    return false;
}

/// First pair of non-adjacent edges (i, j) that touch, or {-1, -1}. O(n²): polygons are hand-written.
std::pair<int, int> find_self_intersection(const std::vector<Vec2d>& p) {
    int n = static_cast<int>(p.size());
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if (adjacent) continue;
            if (segments_intersect(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])) return {i, j};
        }
    return {-1, -1};
}

double signed_area(const std::vector<Vec2d>& p) {
    double a = 0;
    for (size_t i = 0; i < p.size(); ++i) {
        const Vec2d& u = p[i];
        const Vec2d& v = p[(i + 1) % p.size()];
        a += u[0] * v[1] - v[0] * u[1];
    }
    return 0.5 * a;
}

/// Read `key` as an array of [x, z] points (at least `min_points`).
bool read_points(TableReader& t, std::string_view key, size_t min_points, std::vector<Vec2d>& out) {
    const toml::array* a = t.get_array(key, true);
    if (!a) return false;
    if (a->size() < min_points) {
        t.rep().error(t.rep().loc(*a), "\"", t.key_path(key), "\" needs at least ", min_points, " points, got ",
                      a->size());
        return false;
    }
    std::vector<Vec2d> pts(a->size());
    bool ok = true;
    for (size_t i = 0; i < a->size(); ++i)
        ok &= t.vec_value<2>(*a->get(i), str_cat(t.key_path(key), "[", i, "]"), pts[i], coord());
    if (ok) out = std::move(pts);
    return ok;
}

/// Read a path's points: each [x, z] on the ground or [x, y, z] at height y
/// (a flyer's); heights stay empty when no point has one.
bool read_path_points(TableReader& t, std::string_view key, std::vector<Vec2d>& out, std::vector<double>& heights) {
    const toml::array* a = t.get_array(key, true);
    if (!a) return false;
    if (a->size() < 2) {
        t.rep().error(t.rep().loc(*a), "\"", t.key_path(key), "\" needs at least 2 points, got ", a->size());
        return false;
    }
    std::vector<Vec2d> pts(a->size());
    std::vector<double> ys(a->size(), 0.0);
    bool ok = true, any_height = false;
    for (size_t i = 0; i < a->size(); ++i) {
        const toml::node& n = *a->get(i);
        std::string what = str_cat(t.key_path(key), "[", i, "]");
        if (const toml::array* p = n.as_array(); p && p->size() == 3) {
            std::array<double, 3> v{};
            ok &= t.vec_value<3>(n, what, v, coord());
            pts[i] = {v[0], v[2]};
            ys[i] = v[1];
            any_height = true;
        } else {
            ok &= t.vec_value<2>(n, what, pts[i], coord());
        }
    }
    if (ok) {
        out = std::move(pts);
        if (any_height) heights = std::move(ys);
    }
    return ok;
}

/// The scene parser proper: one instance per file.
template <typename Desc>
void read_specs(TableReader& t, const std::vector<OptionSpec<Desc>>& specs, Desc& d) {
    for (const OptionSpec<Desc>& s : specs) {
        const Limits lim{s.range.lo, s.range.hi, s.range.lo_open, s.range.hi_open};
        std::visit(
            [&](auto field) {
                using F = decltype(field);
                double v = 0;
                if constexpr (std::is_same_v<F, double Desc::*>)
                    t.read_number(s.key, d.*field, lim);
                else if constexpr (std::is_same_v<F, std::optional<double> Desc::*>) {
                    if (t.read_number(s.key, v, lim)) d.*field = v;
                } else if constexpr (std::is_same_v<F, bool Desc::*>)
                    t.read_bool(s.key, d.*field);
                else if constexpr (std::is_same_v<F, int Desc::*>) {
                    if (s.choices.empty())
                        t.read_int(s.key, d.*field, lim);
                    else
                        t.read_choice(s.key, s.choices, d.*field);
                } else if constexpr (!std::is_same_v<F, std::monostate>)
                    t.read_int(s.key, d.*field, lim);
            },
            s.field);
    }
}

class SceneReader {
public:
    SceneReader(Reporter& rep, SceneDesc& scene) : m_rep(rep), m_s(scene) {}

    void read(const toml::table& root) {
        TableReader top(m_rep, root, "", "");
        // version: integer, required, must be 1. Read first: a file of another
        // version is not checked against this schema at all.
        const toml::node* vn = top.get("version");
        if (!vn) {
            m_rep.error(FileLoc{m_rep.file(), 1, 1},
                        "missing required key \"version\" (this reader knows version = 1)");
            return;
        }
        int64_t version = 0;
        if (!top.int_value(*vn, "version", version, any())) return;
        if (version != 1) {
            m_rep.error(m_rep.loc(*vn), "unsupported scene file version ", version, " (this reader knows version = 1)");
            return;
        }
        m_s.version = 1;

        if (auto t = top.get_table("scene"))
            read_scene(TableReader(m_rep, *t, "scene", "[scene]"));
        else if (!top.has("scene"))
            m_s.name = default_name();
        if (auto t = top.get_table("synthesis")) read_synthesis(TableReader(m_rep, *t, "synthesis", "[synthesis]"));
        // Templates first: regions and paths refer to them by name.
        for_each_entry(top, "template", [&](TableReader t, int) { read_template(t); });
        if (m_s.templates.empty() && !top.has("template"))
            m_rep.error(FileLoc{m_rep.file(), 1, 1}, "the scene has no [[template]]");
        for_each_entry(top, "region", [&](TableReader t, int) { read_region(t); });
        for_each_entry(top, "force", [&](TableReader t, int) { read_force(t); });
        for_each_entry(top, "path", [&](TableReader t, int) { read_path(t); });
        if (auto t = top.get_table("camera")) read_camera(TableReader(m_rep, *t, "camera", "[camera]"));
        if (auto t = top.get_table("render")) read_render(TableReader(m_rep, *t, "render", "[render]"));
        if (auto t = top.get_table("output")) read_output(TableReader(m_rep, *t, "output", "[output]"));
        top.finish();
        shift_keys_to_start_frame();
        warn_unused_templates();
        // The default sun direction is written readably, not as a unit vector.
        Vec3d& sun = m_s.render.sun.direction;
        double len = length3(sun);
        if (len > 0) sun = {sun[0] / len, sun[1] / len, sun[2] / len};
    }

private:
    Reporter& m_rep;
    SceneDesc& m_s;
    std::vector<std::string> m_bad_kind;  // templates whose kind was invalid: no follow-up errors

    // Scene-time keys are written in the scene's frame numbers (start_frame on);
    // everything after the parser counts frames from 0.
    void shift_keys_to_start_frame() {
        const int s0 = m_s.start_frame;
        if (s0 == 0) return;
        auto shift = [&](auto& keys, const char* what) {
            // One key is held for all time (a constant `arrow` or `speed` becomes
            // one key at 0): its frame means nothing.
            if (keys.size() == 1) {
                keys[0].frame = 0;
                return;
            }
            for (auto& k : keys) {
                if (k.frame < s0)
                    m_rep.error(k.loc, what, " key frame ", k.frame, " is before scene.start_frame = ", s0);
                k.frame -= s0;
            }
        };
        for (auto& f : m_s.forces) shift(f.keys, "force");
        for (auto& p : m_s.paths) shift(p.speed, "path speed");
        shift(m_s.camera.keys, "camera");
    }

    void warn_unused_templates() {
        std::vector<bool> used(m_s.templates.size(), false);
        for (const auto& r : m_s.regions)
            if (r.template_index >= 0) used[r.template_index] = true;
        for (const auto& p : m_s.paths)
            if (p.template_index >= 0) used[p.template_index] = true;
        for (size_t i = 0; i < used.size(); ++i)
            if (!used[i])
                m_rep.warning(m_s.templates[i].loc, "template \"", m_s.templates[i].name,
                              "\" is used by no [[region]] or [[path]]");
    }

    std::string default_name() const { return fs::path(m_rep.file()).stem().string(); }

    template <typename F>
    void for_each_entry(TableReader& top, std::string_view key, F&& f) {
        const toml::node* n = top.get(key);
        if (!n) return;
        const toml::array* a = n->as_array();
        if (a && a->empty()) return;  // "region = []": no entries
        if (!a || !a->is_array_of_tables()) {
            m_rep.error(m_rep.loc(*n), "\"", key, "\" must be an array of tables ([[", key, "]]), not ",
                        type_name(n->type()));
            return;
        }
        for (size_t i = 0; i < a->size(); ++i)
            f(TableReader(m_rep, *a->get(i)->as_table(), str_cat(key, "[", i, "]"), str_cat("[[", key, "]]")),
              static_cast<int>(i));
    }

    /// A template name that must exist (with a did-you-mean), or -1.
    int resolve_template(TableReader& t) {
        std::string name;
        if (!t.read_string("template", name, true)) return -1;
        int idx = m_s.find_template(name);
        if (idx < 0) {
            std::vector<std::string> names;
            for (const auto& tp : m_s.templates) names.push_back(tp.name);
            std::string hint = closest_match(name, names);
            m_rep.error(m_rep.loc(*t.get("template")), "\"", t.key_path("template"), "\" = \"", name,
                        "\" names no [[template]]", hint.empty() ? "" : str_cat("; did you mean \"", hint, "\"?"));
        }
        return idx;
    }

    // [scene]
    //   name    string   folder name of the outputs (out/NAME/); [A-Za-z0-9_.-], default: file stem
    //   frames  integer  output length F̂ in frames, [1, 10000000], default 240
    //   fps     number   output frame rate, (0, 1000], default 24
    //   seed    integer  seed of every random choice, >= 0, default 0
    //   method  string   "layered" (default) | "traditional" | "naive"
    //   start_frame integer number of the first frame (files, --frames, keys, EXR headers), [0, 1e8], default 0
    void read_scene(TableReader t) {
        m_s.name = default_name();
        std::string name;
        if (t.read_string("name", name)) {
            bool ok = !name.empty() && name.size() <= 128 && name[0] != '.';
            for (char c : name) ok &= std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
            if (ok)
                m_s.name = name;
            else
                m_rep.error(m_rep.loc(*t.get("name")), "\"scene.name\" = \"", name,
                            "\" must be 1-128 characters of A-Z a-z 0-9 _ - . and not start with '.'");
        }
        t.read_int("frames", m_s.frames, between(1, 10'000'000));
        t.read_number("fps", m_s.fps, open_closed(0, 1000));
        int64_t seed = 0;
        if (t.read_int("seed", seed, at_least(0))) m_s.seed = static_cast<uint64_t>(seed);
        int method = 0;
        if (t.read_choice("method", enum_choices(SYNTH_METHOD_NAMES), method))
            m_s.method = static_cast<SynthMethod>(method);
        t.read_int("start_frame", m_s.start_frame, between(0, 1e8));
        t.finish();
    }

    // [synthesis]: every key is described once, in scene/options.cpp.
    void read_synthesis(TableReader t) {
        SynthesisDesc& y = m_s.synthesis;
        y.loc = t.loc();
        read_specs(t, synthesis_option_specs(), y);
        t.finish();
    }

    // [[template]]
    //   name       string   required, unique; regions and paths use it
    //   source     string   required:
    //   "sample:flag|bamboo|bamboo1|bamboo2|dove|composite|quadruped[?vertices=N&frames=F&seed=S&parts=K]"
    //                       or a SOURCE path relative to the scene file's folder
    //   kind       string   "stationary" (default; driven by forces) | "dynamic" (follows paths)
    //   material   table    { color = [r,g,b] each [0,1] (0.7), two_sided = bool (false),
    //                         transmission [0,1] (0), roughness [0,1] (0.5), texture = path }
    //   scale      [min,max] uniform scale of instances, > 0, default [1, 1]
    //   yaw_deg    [min,max] yaw of instances in degrees about +y, [-3600, 3600], default [0, 360]
    //   analysis   table    { groups, rule, alpha }: scene/options.cpp describes them
    //   forward    [x,y,z]  dynamic: the source's forward axis (template-local, horizontal part used);
    //                       default: estimated from the stance feet (analyze --json "forward")
    //   natural_speed number dynamic: walking speed of the source as authored, source units per
    //                       second, > 0; default: estimated (analyze --json "natural_speed")
    //   locomotion string   dynamic: "detect" (default: ground contact read from the stance feet,
    //                       analyze --json "ground_contact") | "walk" | "fly" (no foot lock)
    //   metadata   array    [{ frame, arrow }]: the source's per-frame arrow (wind or velocity) as keys,
    //                       replacing its sidecar; frames strictly increasing, |arrow| <= 1
    void read_template(TableReader t) {
        TemplateDesc d;
        d.loc = t.loc();
        bool ok = true;
        if (t.read_string("name", d.name, true)) {
            if (d.name.empty()) {
                m_rep.error(m_rep.loc(*t.get("name")), "\"", t.key_path("name"), "\" must not be empty");
                ok = false;
            } else if (int prev = m_s.find_template(d.name); prev >= 0) {
                m_rep.error(m_rep.loc(*t.get("name")), "template \"", d.name, "\" is already defined at ",
                            m_s.templates[prev].loc.str());
                ok = false;
            }
        } else {
            ok = false;
        }
        std::string src;
        if (t.read_string("source", src, true)) {
            d.source_loc = m_rep.loc(*t.get("source"));
            std::string err;
            d.source = parse_source_ref(src, m_s.folder, err);
            if (!err.empty()) m_rep.error(d.source_loc, "\"", t.key_path("source"), "\": ", err);
        }
        int kind = 0;
        if (t.read_choice("kind", enum_choices(TEMPLATE_KIND_NAMES), kind))
            d.kind = static_cast<TemplateKind>(kind);
        else if (t.has("kind"))
            m_bad_kind.push_back(d.name);
        if (auto m = t.get_table("material"))
            read_material(TableReader(m_rep, *m, t.key_path("material"), t.key_path("material")), d.material);
        t.read_range("scale", d.scale, open_closed(0, MAX_SCALE));
        d.yaw_deg_given = t.read_range("yaw_deg", d.yaw_deg, between(-3600, 3600));
        {
            std::array<double, 3> fw{};
            if (t.read_vec<3>("forward", fw, between(-1e6, 1e6))) {
                if (std::hypot(fw[0], fw[2]) <= 0)
                    m_rep.error(m_rep.loc(*t.get("forward")), "\"", t.key_path("forward"),
                                "\" must have a horizontal part (x or z non-zero)");
                else
                    d.forward = fw;
            }
            double ns = 0;
            if (t.read_number("natural_speed", ns, above(0))) d.natural_speed = ns;
            t.read_choice("locomotion", {"detect", "walk", "fly"}, d.locomotion);
        }
        if (const toml::node* mk = t.get("metadata")) read_arrow_keys(t, "metadata", *mk, d.metadata_keys);
        if (auto a = t.get_table("analysis")) {
            // Every key is described once, in scene/options.cpp.
            TableReader at(m_rep, *a, t.key_path("analysis"), t.key_path("analysis"));
            read_specs(at, analysis_option_specs(), d.analysis);
            at.finish();
        }
        t.finish();
        // Keep unnamed/duplicate templates out so that references resolve to the first definition.
        if (ok) m_s.templates.push_back(std::move(d));
    }

    void read_material(TableReader t, Material& m) {
        t.read_vec<3>("color", m.color, between(0, 1));
        t.read_bool("two_sided", m.two_sided);
        t.read_number("transmission", m.transmission, between(0, 1));
        t.read_number("roughness", m.roughness, between(0, 1));
        if (auto loc = read_file_path(t, "texture", m.texture)) m.texture_loc = *loc;
        t.finish();
    }

    fs::path resolve(const std::string& p) const {
        fs::path path(p);
        return (path.is_absolute() ? path : m_s.folder / path).lexically_normal();
    }
    /// `key`: a non-empty path, relative to the scene file's folder, into `out`
    /// (resolved); where it is written when given as a string, empty or not.
    std::optional<FileLoc> read_file_path(TableReader& t, std::string_view key, fs::path& out) {
        std::string s;
        if (!t.read_string(key, s)) return std::nullopt;
        const FileLoc loc = m_rep.loc(*t.get(key));
        if (s.empty())
            m_rep.error(loc, "\"", t.key_path(key), "\" must not be empty");
        else
            out = resolve(s);
        return loc;
    }

    // [[region]]
    //   template  string    required, a [[template]] name
    //   polygon   [[x,z],…] required, metres on the ground; >= 3 points, simple (no self-
    //                       intersection), non-zero area, clockwise or counter-clockwise
    //   count     integer   required, instances to place, [0, 10000000]
    //   yaw_deg   [min,max] default: the template's
    //   scale     [min,max] > 0, default: the template's
    //   margin    number    extra clearance around each footprint (metres), >= 0, default 0
    void read_region(TableReader t) {
        RegionDesc r;
        r.loc = t.loc();
        r.template_index = resolve_template(t);
        if (read_points(t, "polygon", 3, r.polygon)) {
            auto [i, j] = find_self_intersection(r.polygon);
            if (i >= 0)
                m_rep.error(m_rep.loc(*t.get("polygon")), "\"", t.key_path("polygon"), "\" intersects itself (edge ", i,
                            " meets edge ", j, ")");
            else if (std::abs(signed_area(r.polygon)) <= 1e-12)
                m_rep.error(m_rep.loc(*t.get("polygon")), "\"", t.key_path("polygon"), "\" has zero area");
        }
        t.read_int("count", r.count, between(0, 10'000'000), true);
        const TemplateDesc* tp = r.template_index >= 0 ? &m_s.templates[r.template_index] : nullptr;
        r.yaw_deg = tp ? tp->yaw_deg : Range{0, 360};
        r.scale = tp ? tp->scale : Range{1, 1};
        t.read_range("yaw_deg", r.yaw_deg, between(-3600, 3600));
        t.read_range("scale", r.scale, open_closed(0, MAX_SCALE));
        t.read_number("margin", r.margin, between(0, MAX_SCENE_COORD));
        t.finish();
        m_s.regions.push_back(std::move(r));
    }

    /// An arrow: 3 numbers with length <= 1 (tiny round-off allowed).
    bool arrow_value(TableReader& t, const toml::node& n, const std::string& what, Vec3d& out) {
        Vec3d a{};
        if (!t.vec_value<3>(n, what, a, coord())) return false;
        double len = length3(a);
        if (len > 1.0 + 1e-9) {
            m_rep.error(m_rep.loc(n), "\"", what, "\" has length ", fmt_num(len),
                        " > 1 (1 = the strongest the source shows)");
            return false;
        }
        out = a;
        return true;
    }

    // [[force]]
    //   position  [x,y,z]  required, metres: where this sample of the flow field sits
    //   keys      array    of inline tables { frame = integer >= 0, arrow = [x,y,z] with |arrow| <= 1 },
    //                      frames strictly increasing; strength is interpolated linearly and direction
    //                      by slerp, held before the first and after the last key
    //   arrow     [x,y,z]  a constant arrow instead of keys (exactly one of keys / arrow)
    /// `key`: an array of { frame = integer >= 0, <value_key> = ... } tables, frames
    /// strictly increasing, into `out` (`shape` shows one table in the error for a
    /// bad array). value(reader, node, key) reads one table's value into its key
    /// and says whether it was valid; force arrows and path speeds share this.
    template <typename Key, typename ReadValue>
    void read_frame_keys(TableReader& t, std::string_view key, const toml::node& keys, const char* value_key,
                         const char* shape, std::vector<Key>& out, ReadValue value) {
        auto a = keys.as_array();
        if (!a || !a->is_array_of_tables() || a->empty()) {
            m_rep.error(m_rep.loc(keys), "\"", t.key_path(key), "\" must be a non-empty array of ", shape);
            return;
        }
        for (size_t i = 0; i < a->size(); ++i) {
            std::string kp = str_cat(t.key_path(key), "[", i, "]");
            TableReader kt(m_rep, *a->get(i)->as_table(), kp, kp);
            Key k;
            k.loc = kt.loc();
            bool ok = kt.read_int("frame", k.frame, between(0, 1e9), true);
            if (const toml::node* n = kt.require(value_key))
                ok &= value(kt, *n, k);
            else
                ok = false;
            kt.finish();
            if (!ok) continue;
            if (!out.empty() && k.frame <= out.back().frame) {
                m_rep.error(k.loc, "\"", kt.key_path("frame"), "\" = ", k.frame,
                            " must be greater than the previous key's frame ", out.back().frame);
                continue;
            }
            out.push_back(k);
        }
    }

    /// Exactly one of `value_key` (one key for every frame) and "keys"
    /// (read_frame_keys), into `out`; `missing` ends the error when neither is given.
    template <typename Key, typename ReadValue>
    void read_constant_or_keys(TableReader& t, const char* value_key, const char* missing, const char* shape,
                               std::vector<Key>& out, ReadValue value) {
        const toml::node* constant = t.get(value_key);
        const toml::node* keys = t.get("keys");
        if (constant && keys) {
            m_rep.error(m_rep.loc(*constant), "\"", t.key_path(value_key), "\" and \"", t.key_path("keys"),
                        "\" exclude each other: give one");
        } else if (constant) {
            Key k;
            k.loc = m_rep.loc(*constant);
            if (value(t, *constant, k)) out.push_back(k);
        } else if (!keys) {
            m_rep.error(t.loc(), "\"", t.path(), "\" needs ", missing);
        } else {
            read_frame_keys(t, "keys", *keys, value_key, shape, out, value);
        }
    }

    static constexpr const char* ARROW_KEY_SHAPE = "{ frame = ..., arrow = [x, y, z] }";
    /// One arrow key's `arrow` (|arrow| <= 1).
    auto arrow_reader() {
        return [this](TableReader& r, const toml::node& n, ForceKey& k) {
            return arrow_value(r, n, r.key_path("arrow"), k.arrow);
        };
    }
    // An array of { frame, arrow } tables, frames strictly increasing, |arrow| <= 1.
    void read_arrow_keys(TableReader& t, const char* key, const toml::node& keys, std::vector<ForceKey>& out) {
        read_frame_keys(t, key, keys, "arrow", ARROW_KEY_SHAPE, out, arrow_reader());
    }

    void read_force(TableReader t) {
        ForceDesc f;
        f.loc = t.loc();
        t.read_vec<3>("position", f.position, coord(), true);
        read_constant_or_keys(t, "arrow", "\"keys\" (or a constant \"arrow\")", ARROW_KEY_SHAPE, f.keys,
                              arrow_reader());
        t.finish();
        m_s.forces.push_back(std::move(f));
    }

    // [[path]]
    //   template  string    required, a [[template]] of kind "dynamic"
    //   points    [[x,z],…] or [[x,y,z],…] required, polyline (metres), >= 2 points, consecutive
    //                       distinct; y = height above the ground (flyers are carried at it), default 0
    //   count     integer   instances following it, [1, 1000000], default 1
    //   speed     number    metres per second, >= 0 (constant), or
    //   keys      array     of { frame = integer >= 0, speed = number >= 0 } (linear, held outside)
    //                       — exactly one of speed / keys
    //   spacing   number    arclength between consecutive instances (metres), >= 0, default length / count
    //   loop      boolean   false (default): stop at the last point; true: the path closes and repeats
    //   scale     [min,max] > 0, default: the template's
    void read_path(TableReader t) {
        PathDesc p;
        p.loc = t.loc();
        p.template_index = resolve_template(t);
        const bool kind_known =
            p.template_index >= 0 &&
            std::find(m_bad_kind.begin(), m_bad_kind.end(), m_s.templates[p.template_index].name) == m_bad_kind.end();
        if (kind_known && m_s.templates[p.template_index].kind != TemplateKind::dynamic)
            m_rep.error(m_rep.loc(*t.get("template")), "\"", t.key_path("template"), "\" = \"",
                        m_s.templates[p.template_index].name,
                        "\" is a stationary template; paths need kind = \"dynamic\"");
        t.read_int("count", p.count, between(1, 1'000'000));
        if (read_path_points(t, "points", p.points, p.heights)) {
            for (size_t i = 1; i < p.points.size(); ++i)
                if (p.points[i] == p.points[i - 1]) {
                    m_rep.error(m_rep.loc(*t.get("points")->as_array()->get(i)), "\"", t.key_path("points"), "[", i,
                                "]\" repeats the previous point");
                    break;
                }
        }
        read_constant_or_keys(t, "speed", "\"speed\" (m/s) or \"keys\"", "{ frame = ..., speed = ... }", p.speed,
                              [](TableReader& r, const toml::node& n, SpeedKey& k) {
                                  return r.number_value(n, r.key_path("speed"), k.speed, between(0, MAX_SCENE_COORD));
                              });
        t.read_number("spacing", p.spacing, between(0, MAX_SCENE_COORD));
        t.read_bool("loop", p.loop);
        const TemplateDesc* tp = p.template_index >= 0 ? &m_s.templates[p.template_index] : nullptr;
        p.scale = tp ? tp->scale : Range{1, 1};
        t.read_range("scale", p.scale, open_closed(0, MAX_SCALE));
        t.finish();
        // A closed loop written with its first point repeated at the end: drop the duplicate.
        if (p.loop && p.points.size() > 2 && p.points.front() == p.points.back()) {
            p.points.pop_back();
            if (!p.heights.empty()) p.heights.pop_back();
        }
        m_s.paths.push_back(std::move(p));
    }

    // [camera]
    //   position        [x,y,z]  metres, default [0, 6, -45]
    //   look_at         [x,y,z]  metres, default [0, 1, 0]; must differ from position
    //   up              [x,y,z]  default [0, 1, 0]; not parallel to the view direction
    //   fov_deg         number   vertical field of view in degrees, (0, 180), default 40
    //   aperture        number   lens diameter in metres, >= 0, default 0 (pinhole)
    //   focus_distance  number   metres, >= 0, default 0 (= distance to look_at)
    //   keys            array    of { frame = integer >= 0, position?, look_at?, fov_deg? }, frames
    //                            strictly increasing; fields left out take the values above;
    //                            linear in between, held outside
    void read_camera(TableReader t) {
        CameraDesc& c = m_s.camera;
        c.loc = t.loc();
        t.read_vec<3>("position", c.position, coord());
        t.read_vec<3>("look_at", c.look_at, coord());
        t.read_vec<3>("up", c.up, coord());
        t.read_number("fov_deg", c.fov_deg, open_open(0, 180));
        t.read_number("aperture", c.aperture, between(0, MAX_APERTURE));
        t.read_number("focus_distance", c.focus_distance, between(0, 2 * MAX_SCENE_COORD));
        check_view(c.position, c.look_at, c.up, c.loc);
        if (const toml::array* a = t.get_array("keys")) {
            if (!a->is_array_of_tables()) {
                m_rep.error(m_rep.loc(*a), "\"camera.keys\" must be an array of { frame = ..., position = ..., ... }");
            } else {
                for (size_t i = 0; i < a->size(); ++i) {
                    std::string kp = str_cat("camera.keys[", i, "]");
                    TableReader kt(m_rep, *a->get(i)->as_table(), kp, kp);
                    CameraKey k{kt.loc(), 0, c.position, c.look_at, c.fov_deg};
                    bool ok = kt.read_int("frame", k.frame, between(0, 1e9), true);
                    kt.read_vec<3>("position", k.position, coord());
                    kt.read_vec<3>("look_at", k.look_at, coord());
                    kt.read_number("fov_deg", k.fov_deg, open_open(0, 180));
                    kt.finish();
                    if (!ok) continue;
                    check_view(k.position, k.look_at, c.up, k.loc);
                    if (!c.keys.empty() && k.frame <= c.keys.back().frame) {
                        m_rep.error(k.loc, "\"", kt.key_path("frame"), "\" = ", k.frame,
                                    " must be greater than the previous key's frame ", c.keys.back().frame);
                        continue;
                    }
                    c.keys.push_back(k);
                }
            }
        }
        t.finish();
    }

    void check_view(const Vec3d& pos, const Vec3d& at, const Vec3d& up, const FileLoc& loc) {
        Vec3d d{at[0] - pos[0], at[1] - pos[1], at[2] - pos[2]};
        double dl = length3(d), ul = length3(up);
        if (dl == 0) {
            m_rep.error(loc, "camera look_at equals its position");
            return;
        }
        Vec3d c{d[1] * up[2] - d[2] * up[1], d[2] * up[0] - d[0] * up[2], d[0] * up[1] - d[1] * up[0]};
        if (ul == 0 || length3(c) <= 1e-9 * dl * ul) m_rep.error(loc, "camera up is parallel to the view direction");
    }

    // [render]: the plain keys are described once, in scene/options.cpp (with sun,
    // environment, background and ground, which are read here by hand).
    void read_render(TableReader t) {
        RenderDesc& r = m_s.render;
        r.loc = t.loc();
        read_specs(t, render_option_specs(), r);  // the plain keys; sun, environment and the choices below
        if (auto s = t.get_table("sun")) {
            TableReader st(m_rep, *s, "render.sun", "render.sun");
            Vec3d dir = r.sun.direction;
            if (st.read_vec<3>("direction", dir, coord())) {
                double len = length3(dir);
                if (len == 0)
                    m_rep.error(m_rep.loc(*st.get("direction")), "\"render.sun.direction\" must not be zero");
                else
                    r.sun.direction = {dir[0] / len, dir[1] / len, dir[2] / len};
            }
            st.read_number("angular_diameter_deg", r.sun.angular_diameter_deg, open_closed(0, 90));
            st.read_number("intensity", r.sun.intensity, between(0, MAX_INTENSITY));
            st.finish();
        }
        if (auto loc = read_file_path(t, "environment", r.environment)) r.environment_loc = *loc;
        int choice = 0;
        if (t.read_choice("background", {"sky", "transparent"}, choice)) r.background = static_cast<Background>(choice);
        if (t.read_choice("ground", {"visible", "shadow_catcher", "hidden"}, choice))
            r.ground = static_cast<GroundMode>(choice);
        t.finish();
    }

    // [output]
    //   folder  string  where outputs go, relative to the scene file's folder;
    //                   default: out/NAME (relative to the working directory); --out overrides both
    void read_output(TableReader t) {
        fs::path folder;
        if (read_file_path(t, "folder", folder) && !folder.empty()) m_s.output_folder = folder;
        t.finish();
    }
};

bool parse_uint(std::string_view s, uint64_t& out) {
    if (s.empty()) return false;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && p == s.data() + s.size();
}

}  // namespace

SourceRef parse_source_ref(const std::string& text, const fs::path& folder, std::string& error) {
    SourceRef ref;
    ref.text = text;
    error.clear();
    if (text.empty()) {
        error = "must not be empty";
        return ref;
    }
    constexpr std::string_view PREFIX = "sample:";
    if (text.rfind(PREFIX, 0) != 0) {
        fs::path p(text);
        ref.path = (p.is_absolute() ? p : folder / p).lexically_normal();
        return ref;
    }
    std::string_view rest = std::string_view(text).substr(PREFIX.size());
    std::string_view name = rest.substr(0, rest.find('?'));
    if (std::find(SAMPLE_NAMES.begin(), SAMPLE_NAMES.end(), name) == SAMPLE_NAMES.end()) {
        std::string hint = closest_match(name, SAMPLE_NAMES);
        error = str_cat("unknown sample \"", name,
                        "\" (samples: flag, bamboo, bamboo1, bamboo2, dove, composite, quadruped)",
                        hint.empty() ? "" : str_cat("; did you mean \"sample:", hint, "\"?"));
        return ref;
    }
    ref.sample = std::string(name);
    if (name.size() == rest.size()) return ref;
    // ?key=value&key=value
    std::string_view query = rest.substr(name.size() + 1);
    while (!query.empty()) {
        std::string_view item = query.substr(0, query.find('&'));
        query = item.size() == query.size() ? std::string_view() : query.substr(item.size() + 1);
        size_t eq = item.find('=');
        std::string_view key = item.substr(0, eq);
        std::string_view val = eq == std::string_view::npos ? std::string_view() : item.substr(eq + 1);
        uint64_t v = 0;
        if (key != "vertices" && key != "frames" && key != "seed" && key != "parts") {
            std::string hint = closest_match(key, {"vertices", "frames", "seed", "parts"});
            error = str_cat("unknown sample parameter \"", key, "\" (vertices, frames, seed, parts)",
                            hint.empty() ? "" : str_cat("; did you mean \"", hint, "\"?"));
            return ref;
        }
        if (!parse_uint(val, v)) {
            error = str_cat("sample parameter \"", key, "\" needs a non-negative integer, got \"", val, "\"");
            return ref;
        }
        if (key == "seed") {
            ref.seed = v, ref.has_seed = true;
        } else if (key == "parts") {
            if (v < 1 || v > 64) {
                error = str_cat("sample parameter parts = ", v, " is out of range: must be in [1, 64]");
                return ref;
            }
            ref.parts = static_cast<int>(v);
        } else if (key == "vertices") {
            if (v < 3 || v > 10'000'000) {
                error = str_cat("sample parameter vertices = ", v, " is out of range: must be in [3, 10000000]");
                return ref;
            }
            ref.vertices = static_cast<int>(v);
        } else {
            if (v < 2 || v > 100'000) {
                error = str_cat("sample parameter frames = ", v, " is out of range: must be in [2, 100000]");
                return ref;
            }
            ref.frames = static_cast<int>(v);
        }
    }
    return ref;
}

namespace {
// toml++ quotes the characters it saw, line breaks included ("expected 'true',
// saw 't\n'"): diagnostics are one line, so control characters are escaped.
std::string one_line(std::string_view text) {
    std::string out;
    for (char c : text) {
        if (c == '\n')
            out += "\\n";
        else if (c == '\r')
            out += "\\r";
        else if (c == '\t')
            out += "\\t";
        else if (static_cast<unsigned char>(c) < 0x20)
            out += '?';
        else
            out += c;
    }
    return out;
}
}  // namespace

SceneParseResult parse_scene_string(std::string_view text, const std::string& file, const fs::path& folder) {
    SceneParseResult result;
    result.scene.file = file;
    result.scene.folder = folder;
    Reporter rep(file, result.diagnostics);
    toml::table root;
    if (TomlScanProblem p = prescan_toml(text); p.line > 0) {
        rep.error(FileLoc{file, p.line, p.col}, "TOML: ", p.message, " (this reader's limit)");
        return result;
    }
    try {
        root = toml::parse(text, file);
    } catch (const toml::parse_error& e) {
        rep.error(rep.loc(e.source()), "TOML syntax: ", one_line(e.description()));
        return result;
    }
    SceneReader(rep, result.scene).read(root);
    // Stable order for users: by position in the file.
    std::stable_sort(result.diagnostics.begin(), result.diagnostics.end(),
                     [](const Diagnostic& a, const Diagnostic& b) {
                         return std::pair(a.loc.line, a.loc.col) < std::pair(b.loc.line, b.loc.col);
                     });
    return result;
}

SceneParseResult parse_scene_file(const fs::path& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) fail(Exit::no_input, FileLoc{path.string()}, "is a folder, not a scene file");
    // Regular files of bounded size only: /dev/zero grew without end, a FIFO blocked forever.
    std::string text = read_file_text(path, MAX_SCENE_FILE_BYTES);
    fs::path folder = path.parent_path();
    return parse_scene_string(text, path.string(), folder.empty() ? fs::path(".") : folder);
}

SceneDesc take_scene_or_throw(SceneParseResult&& result) {
    const Diagnostic* first = nullptr;
    std::string rest;
    for (const auto& d : result.diagnostics) {
        if (d.severity == Diagnostic::Severity::warning) {
            warn(d.loc.str(), ": ", d.message);
        } else if (!first) {
            first = &d;
        } else {
            rest += str_cat("\nerror: ", d.loc.str(), ": ", d.message);
        }
    }
    if (first) {
        int n = result.error_count();
        if (n > 1) rest += str_cat("\nerror: ", result.scene.file.string(), ": ", n, " errors");
        throw Error(Exit::data, first->loc, first->message + rest);
    }
    return std::move(result.scene);
}

SceneDesc load_scene(const fs::path& path) { return take_scene_or_throw(parse_scene_file(path)); }

}  // namespace synth
