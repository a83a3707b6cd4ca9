// Per-frame metadata sidecar: "frame,x,y,z" (the arrow, |arrow| <= 1). Listed
// frames are keys; the others are interpolated (strength linearly, direction by slerp).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>

#include "base/error.h"
#include "base/file_util.h"
#include "io/mesh_anim.h"

namespace synth {
namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

float norm3(const Vec3f& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

}  // namespace

Vec3f interpolate_arrow(const Vec3f& a, const Vec3f& b, float t) {
    float la = norm3(a), lb = norm3(b);
    float len = la + (lb - la) * t;
    if (la < 1e-8f || lb < 1e-8f) {
        // One end has no direction: keep the other's and scale.
        const Vec3f& d = la < 1e-8f ? b : a;
        float ld = std::max(la, lb);
        if (ld < 1e-8f) return {0, 0, 0};
        return {d[0] / ld * len, d[1] / ld * len, d[2] / ld * len};
    }
    Vec3f ua{a[0] / la, a[1] / la, a[2] / la}, ub{b[0] / lb, b[1] / lb, b[2] / lb};
    float c = std::clamp(ua[0] * ub[0] + ua[1] * ub[1] + ua[2] * ub[2], -1.0f, 1.0f);
    float omega = std::acos(c);
    Vec3f d;
    if (omega < 1e-4f) {
        for (int i = 0; i < 3; ++i) d[i] = ua[i] + (ub[i] - ua[i]) * t;
    } else if (omega > 3.14159f - 1e-3f) {
        // Opposite arrows: any great circle will do; go through a perpendicular axis.
        Vec3f axis = std::fabs(ua[1]) < 0.9f ? Vec3f{0, 1, 0} : Vec3f{1, 0, 0};
        Vec3f perp{ua[1] * axis[2] - ua[2] * axis[1], ua[2] * axis[0] - ua[0] * axis[2],
                   ua[0] * axis[1] - ua[1] * axis[0]};
        float lp = norm3(perp);
        float ang = omega * t;
        for (int i = 0; i < 3; ++i) d[i] = ua[i] * std::cos(ang) + perp[i] / lp * std::sin(ang);
    } else {
        float s = std::sin(omega);
        float wa = std::sin((1 - t) * omega) / s, wb = std::sin(t * omega) / s;
        for (int i = 0; i < 3; ++i) d[i] = wa * ua[i] + wb * ub[i];
    }
    float ld = norm3(d);
    return {d[0] / ld * len, d[1] / ld * len, d[2] / ld * len};
}

std::vector<Vec3f> interpolate_arrow_keys(const std::vector<std::pair<int, Vec3f>>& keys, int num_frames) {
    std::vector<Vec3f> out(num_frames, Vec3f{0, 0, 0});
    if (keys.empty()) return out;
    for (int f = 0; f < num_frames; ++f) {
        auto it =
            std::lower_bound(keys.begin(), keys.end(), f, [](const auto& k, int frame) { return k.first < frame; });
        if (it == keys.begin())
            out[f] = keys.front().second;
        else if (it == keys.end())
            out[f] = keys.back().second;
        else if (it->first == f)
            out[f] = it->second;
        else {
            auto prev = std::prev(it);
            float t = float(f - prev->first) / float(it->first - prev->first);
            out[f] = interpolate_arrow(prev->second, it->second, t);
        }
    }
    return out;
}

std::vector<Vec3f> read_metadata_csv(const std::filesystem::path& path, int num_frames) {
    std::string text = read_file_text(path, uint64_t(256) << 20);
    const std::string name = path.string();
    if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
    std::map<int, std::pair<Vec3f, int>> keys;  // frame -> (arrow, line)
    int line_no = 0;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        std::string_view line = trim(std::string_view(text).substr(start, end - start));
        start = end + 1;
        ++line_no;
        if (line.empty() || line[0] == '#') continue;
        if (line_no == 1 && (line[0] < '0' || line[0] > '9') && line[0] != '-') continue;  // header
        double vals[4];
        size_t pos = 0;
        for (int k = 0; k < 4; ++k) {
            size_t comma = line.find(',', pos);
            std::string_view field =
                trim(line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos));
            auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), vals[k]);
            if (ec != std::errc() || ptr != field.data() + field.size() || field.empty())
                fail(Exit::data, FileLoc{name, line_no, int(pos) + 1}, "expected 4 numbers \"frame,x,y,z\", found \"",
                     field, "\" in field ", k + 1);
            if (k < 3 && comma == std::string_view::npos)
                fail(Exit::data, FileLoc{name, line_no, 0}, "expected 4 comma-separated fields \"frame,x,y,z\", found ",
                     k + 1);
            if (k == 3 && comma != std::string_view::npos)
                fail(Exit::data, FileLoc{name, line_no, int(comma) + 1},
                     "expected 4 fields \"frame,x,y,z\", found more");
            pos = comma + 1;
        }
        if (vals[0] != std::floor(vals[0]) || vals[0] < 0 || vals[0] >= num_frames)
            fail(Exit::data, FileLoc{name, line_no, 1}, "frame ", vals[0], " is not a frame of this animation (0..",
                 num_frames - 1, ")");
        Vec3f a{float(vals[1]), float(vals[2]), float(vals[3])};
        float len = norm3(a);
        if (!std::isfinite(len)) fail(Exit::data, FileLoc{name, line_no, 0}, "arrow is not finite");
        if (len > 1.0f + 1e-4f)
            fail(Exit::data, FileLoc{name, line_no, 0}, "arrow length ", len, " exceeds 1 (1 = the strongest)");
        int frame = int(vals[0]);
        if (keys.count(frame))
            fail(Exit::data, FileLoc{name, line_no, 1}, "frame ", frame, " given twice (first on line ",
                 keys[frame].second, ")");
        keys[frame] = {a, line_no};
    }
    if (keys.empty()) fail(Exit::data, {name}, "metadata file has no arrows (expected lines \"frame,x,y,z\")");
    std::vector<std::pair<int, Vec3f>> list;
    for (auto& [f, v] : keys) list.emplace_back(f, v.first);
    return interpolate_arrow_keys(list, num_frames);
}

void write_metadata_csv(const std::filesystem::path& path, const std::vector<Vec3f>& arrows) {
    std::string out = "frame,x,y,z\n";
    char buf[128];
    for (size_t f = 0; f < arrows.size(); ++f) {
        int n = std::snprintf(buf, sizeof buf, "%zu,%.9g,%.9g,%.9g\n", f, arrows[f][0], arrows[f][1], arrows[f][2]);
        out.append(buf, n);
    }
    write_file_atomic(path, out);
}

}  // namespace synth
