#include "synthesis/plan.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "base/binary_io.h"
#include "base/error.h"
#include "base/file_util.h"
#include "base/hash.h"
#include "synthesis/internal.h"

namespace synth {

static_assert(std::endian::native == std::endian::little, "plan files are little-endian");

size_t Plan::num_pieces() const {
    size_t n = 0;
    for (const InstancePlan& ip : instances)
        for (const GroupTrack& g : ip.groups) n += g.pieces.size();
    return n;
}

std::vector<int32_t> plan_walk(const Plan& plan, int instance, int group) {
    return detail::track_walk(plan.instances[size_t(instance)].groups[size_t(group)], plan.frames());
}

// ---- binary form ---------------------------------------------------------------

namespace {

constexpr char MAGIC[8] = {'B', 'L', 'P', 'L', 'A', 'N', '\0', '\0'};

using Writer = BinaryWriter;

using Reader = CheckedReader;  // errors name the plan and the byte

// Fields as for_each_option lists them: ints as int32, floats, the method and
// flags as one byte.
static_assert(sizeof(SynthesisOptions) == 72,
              "a new SynthesisOptions field: list it in for_each_option (synthesis.h), then update this size");
void write_options(Writer& w, const SynthesisOptions& o) {
    for_each_option(o, [&](const char*, const char*, const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, SynthesisOptions::Method>)
            w.pod(uint8_t(v));
        else if constexpr (std::is_same_v<T, int>)
            w.pod(int32_t(v));
        else
            w.pod(v);
    });
}

SynthesisOptions read_options(Reader& r) {
    SynthesisOptions o;
    for_each_option(o, [&](const char*, const char*, auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
            v = r.pod<uint8_t>() != 0;
        } else if constexpr (std::is_same_v<T, SynthesisOptions::Method>) {
            uint8_t m = r.pod<uint8_t>();
            if (m > 2) r.bad("unknown method");
            v = T(m);
        } else if constexpr (std::is_same_v<T, int>) {
            v = r.pod<int32_t>();
        } else {
            v = r.pod<T>();
        }
    });
    if (o.frames < 1) r.bad("frames < 1");
    return o;
}

// Pieces as varints (a typical piece takes 3 to 5 bytes, where its five
// int32 took 20): out_start follows from the lengths before it, and blend
// and past_end share one number, blend · 3 + past_end.
void write_pieces(Writer& w, const std::vector<Piece>& pieces) {
    w.varint(pieces.size());
    for (const Piece& p : pieces) {
        w.varint(uint32_t(p.src_start));
        w.varint(uint32_t(p.length));
        w.varint(uint64_t(uint32_t(p.blend)) * 3 + uint32_t(p.past_end));
    }
}

// write_pieces' pieces, checked to tile the output from frame 0 so that
// evaluation never reads outside. Returns the frames they cover.
int64_t read_pieces(Reader& r, std::vector<Piece>& pieces) {
    constexpr uint64_t INT32_LIMIT = uint64_t(std::numeric_limits<int32_t>::max());
    const uint64_t n = r.varint(r.in.remaining() / 3, "piece count");  // 3 bytes a piece at least
    pieces.resize(size_t(n));
    // 64-bit sum: lengths near 2^31 overflowed int (UBSan, found by fuzz_plan).
    int64_t t = 0;
    for (size_t k = 0; k < pieces.size(); ++k) {
        Piece& p = pieces[k];
        p.out_start = int32_t(t);
        p.src_start = int32_t(r.varint(INT32_LIMIT, "piece source frame"));
        p.length = int32_t(r.varint(INT32_LIMIT, "piece length"));
        const uint64_t blend = r.varint(uint64_t(detail::MAX_PIECE_BLEND) * 3 + PAST_END_LOOP_ON, "piece blend");
        p.blend = int32_t(blend / 3);
        p.past_end = int32_t(blend % 3);
        // The last piece may end (with the output) before its blend does.
        const int32_t blend_max = k + 1 == pieces.size() ? detail::MAX_PIECE_BLEND : p.length;
        if (p.length < 1 || p.blend > blend_max || t + p.length > int64_t(INT32_LIMIT))
            r.bad("pieces do not tile the output");
        t += p.length;
    }
    return t;
}

}  // namespace

std::string encode_options(const SynthesisOptions& options) {
    Writer w;
    write_options(w, options);
    return std::move(w.bytes());
}

std::string encode_plan(const Plan& plan) {
    Writer w;
    w.header(MAGIC, Plan::VERSION);
    w.str(plan.scene_hash);
    write_options(w, plan.options);
    w.pod(uint64_t(plan.instances.size()));
    for (const InstancePlan& ip : plan.instances) {
        w.put(ip.template_index, ip.ground_xz, ip.seed, ip.energy_initial, ip.energy, ip.resyntheses);
        w.pod(uint32_t(ip.groups.size()));
        for (const GroupTrack& g : ip.groups) write_pieces(w, g.pieces);
        w.put(ip.root_path, ip.target_hash, ip.clock, ip.arclength, ip.curve.points, ip.curve.loop, ip.curve.smooth,
              ip.facing);
    }
    return w.finish_checked();
}

Plan decode_plan(const std::string& bytes, const std::string& name) {
    Reader r = Reader::open(bytes, name, "plan", MAGIC, Plan::VERSION);
    Plan plan;
    try {
        plan.scene_hash = r.in.str();
    } catch (const BinaryTruncated&) {
        r.bad("scene hash");
    }
    plan.options = read_options(r);
    uint64_t n = r.pod<uint64_t>();
    if (n > bytes.size()) r.bad("instance count");
    plan.instances.resize(size_t(n));
    for (InstancePlan& ip : plan.instances) {
        r.get(ip.template_index, ip.ground_xz, ip.seed, ip.energy_initial, ip.energy, ip.resyntheses);
        uint32_t groups = r.pod<uint32_t>();
        int32_t walk = -1;  // shortest group walk
        if (groups > bytes.size()) r.bad("group count");
        ip.groups.resize(groups);
        for (GroupTrack& g : ip.groups) {
            const int64_t t = read_pieces(r, g.pieces);
            // A clocked walk may run longer (or shorter) than the output; the clock is checked below.
            if (t < plan.options.frames) r.bad("pieces do not cover the output");
            walk = walk < 0 ? int32_t(t) : std::min(walk, int32_t(t));
        }
        r.get(ip.root_path, ip.target_hash, ip.clock, ip.arclength, ip.curve.points, ip.curve.loop, ip.curve.smooth,
              ip.facing);
        if (!ip.clock.empty()) {
            if (int(ip.clock.size()) != plan.options.frames || int(ip.arclength.size()) != plan.options.frames)
                r.bad("clock or arclength not one per output frame");
            for (size_t k = 0; k < ip.clock.size(); ++k)
                if (!(ip.clock[k] >= 0.0f && ip.clock[k] <= float(walk - 1)) ||
                    (k > 0 && ip.clock[k] < ip.clock[k - 1]))
                    r.bad("clock outside the walk or running backwards");
            for (float a : ip.arclength)
                if (!std::isfinite(a)) r.bad("arclength not finite");
        }
    }
    r.finish();
    return plan;
}

void write_plan(const std::filesystem::path& path, const Plan& plan) { write_file_atomic(path, encode_plan(plan)); }

Plan read_plan(const std::filesystem::path& path) {
    std::vector<uint8_t> b = read_file_bytes(path);
    return decode_plan(std::string(b.begin(), b.end()), path.string());
}

// ---- neighbours -----------------------------------------------------------------

namespace {

// Intervals [a, b) of output frames where two tracks show the same source frame.
void same_intervals(const GroupTrack& x, const GroupTrack& y, std::vector<std::pair<int, int>>& out) {
    out.clear();
    size_t i = 0, j = 0;
    while (i < x.pieces.size() && j < y.pieces.size()) {
        const Piece& p = x.pieces[i];
        const Piece& q = y.pieces[j];
        int a = std::max(p.out_start, q.out_start);
        int b = std::min(p.out_start + p.length, q.out_start + q.length);
        // Inside both pieces the frame is out + offset: equal everywhere or nowhere.
        if (a < b && p.src_start - p.out_start == q.src_start - q.out_start) {
            if (!out.empty() && out.back().second == a)
                out.back().second = b;
            else
                out.push_back({a, b});
        }
        if (p.out_start + p.length <= q.out_start + q.length)
            ++i;
        else
            ++j;
    }
}

// Intersection of two sorted lists of disjoint intervals.
void intersect(const std::vector<std::pair<int, int>>& x, const std::vector<std::pair<int, int>>& y,
               std::vector<std::pair<int, int>>& out) {
    out.clear();
    size_t i = 0, j = 0;
    while (i < x.size() && j < y.size()) {
        int lo = std::max(x[i].first, y[j].first), hi = std::min(x[i].second, y[j].second);
        if (lo < hi) {
            // Touching intervals are one run (long pieces entered one from the other).
            if (!out.empty() && out.back().second == lo)
                out.back().second = hi;
            else
                out.push_back({lo, hi});
        }
        if (x[i].second <= y[j].second)
            ++i;
        else
            ++j;
    }
}

// Output intervals covered by runs of `track` at least min_piece frames long;
// a run continues across a piece boundary entered without a transition.
void long_runs(const GroupTrack& track, int F, bool loops, int min_piece, std::vector<std::pair<int, int>>& out) {
    out.clear();
    const auto& ps = track.pieces;
    for (size_t k = 0; k < ps.size();) {
        size_t e = k + 1;
        while (e < ps.size()) {
            int next = ps[e - 1].src_start + ps[e - 1].length;
            if (loops && next == F) next = 0;
            if (ps[e].src_start != next || ps[e].blend != 0) break;
            ++e;
        }
        int a = ps[k].out_start, b = ps[e - 1].out_start + ps[e - 1].length;
        if (b - a >= min_piece) out.push_back({a, b});
        k = e;
    }
}

// Longest interval of frames shared in every compared group (all where
// `compared` is null); per group optionally restricted to the long runs of x
// (F and loops per group given).
int shared_core(const InstancePlan& x, const InstancePlan& y, int min_piece, const std::vector<int>* F,
                const std::vector<uint8_t>* loops, const std::vector<uint8_t>* compared = nullptr) {
    if (x.template_index != y.template_index || x.groups.size() != y.groups.size() || x.groups.empty()) return 0;
    std::vector<std::pair<int, int>> acc, cur, merged, runs;
    bool first = true;
    for (size_t g = 0; g < x.groups.size(); ++g) {
        if (compared && !(*compared)[g]) continue;
        same_intervals(x.groups[g], y.groups[g], cur);
        if (min_piece > 1) {
            long_runs(x.groups[g], (*F)[g], (*loops)[g] != 0, min_piece, runs);
            intersect(cur, runs, merged);
            cur.swap(merged);
        }
        if (first) {
            acc.swap(cur);
            first = false;
        } else {
            intersect(acc, cur, merged);
            acc.swap(merged);
        }
        if (acc.empty()) return 0;
    }
    int best = 0;
    for (auto& iv : acc) best = std::max(best, iv.second - iv.first);
    return best;
}

}  // namespace

int shared_run(const Plan& plan, int a, int b) {
    return shared_core(plan.instances[size_t(a)], plan.instances[size_t(b)], 1, nullptr, nullptr);
}

int shared_run(const std::vector<TemplateMotion>& templates, const Plan& plan, int a, int b, int min_piece) {
    const InstancePlan& x = plan.instances[size_t(a)];
    BL_CHECK(x.template_index >= 0 && size_t(x.template_index) < templates.size());
    const TemplateMotion& tm = templates[size_t(x.template_index)];
    std::vector<int> F;
    std::vector<uint8_t> loops, moves;
    for (size_t g = 0; g < x.groups.size(); ++g) {
        bool layered = plan.options.method == SynthesisOptions::Method::layered && g < tm.layers.size();
        const Layer& layer = layered ? tm.layers[g] : tm.whole;
        F.push_back(tm.anim ? tm.anim->num_frames : layer.num_frames);
        loops.push_back(layer.loops);
        moves.push_back(layer.responds);
    }
    // A group that never moves shows one pose whatever frame it plays: it
    // neither makes nor breaks a run in step (unless no group moves).
    const bool any_moves = std::find(moves.begin(), moves.end(), uint8_t(1)) != moves.end();
    return shared_core(x, plan.instances[size_t(b)], min_piece, &F, &loops, any_moves ? &moves : nullptr);
}

std::vector<int32_t> nearest_neighbours(const Plan& plan) {
    size_t n = plan.instances.size();
    std::vector<int32_t> nn(n, -1);
    int templates = 0;
    for (const InstancePlan& ip : plan.instances) templates = std::max(templates, ip.template_index + 1);
    for (int tpl = 0; tpl < templates; ++tpl) {
        std::vector<int32_t> ids;
        float lo[2] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
        float hi[2] = {-lo[0], -lo[1]};
        for (size_t i = 0; i < n; ++i)
            if (plan.instances[i].template_index == tpl) {
                ids.push_back(int32_t(i));
                for (int k = 0; k < 2; ++k) {
                    lo[k] = std::min(lo[k], plan.instances[i].ground_xz[size_t(k)]);
                    hi[k] = std::max(hi[k], plan.instances[i].ground_xz[size_t(k)]);
                }
            }
        if (ids.size() < 2) continue;
        // A uniform grid of about one instance per cell.
        float ext = std::max({hi[0] - lo[0], hi[1] - lo[1], 1e-3f});
        int res = std::clamp(int(std::sqrt(double(ids.size()))), 1, 4096);
        float cell = ext / float(res) * 1.0001f;
        std::vector<int32_t> start(size_t(res) * res + 1, 0), items(ids.size());
        auto cell_of = [&](int32_t i, int k) {
            return std::clamp(int((plan.instances[size_t(i)].ground_xz[size_t(k)] - lo[k]) / cell), 0, res - 1);
        };
        for (int32_t i : ids) start[size_t(cell_of(i, 1) * res + cell_of(i, 0)) + 1]++;
        for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
        std::vector<int32_t> fill(start.begin(), start.end() - 1);
        for (int32_t i : ids) items[size_t(fill[size_t(cell_of(i, 1) * res + cell_of(i, 0))]++)] = i;
        for (int32_t i : ids) {
            int cx = cell_of(i, 0), cz = cell_of(i, 1);
            const auto& pi = plan.instances[size_t(i)].ground_xz;
            float best = std::numeric_limits<float>::max();
            int32_t best_j = -1;
            for (int ring = 0; ring < res; ++ring) {
                // Everything beyond this ring is at least ring*cell away.
                float reach = float(ring - 1) * cell;
                if (best_j >= 0 && reach > 0 && reach * reach > best) break;
                for (int z = cz - ring; z <= cz + ring; ++z)
                    for (int x = cx - ring; x <= cx + ring; ++x) {
                        if (std::max(std::abs(x - cx), std::abs(z - cz)) != ring) continue;
                        if (x < 0 || z < 0 || x >= res || z >= res) continue;
                        size_t c = size_t(z * res + x);
                        for (int32_t k = start[c]; k < start[c + 1]; ++k) {
                            int32_t j = items[size_t(k)];
                            if (j == i) continue;
                            const auto& pj = plan.instances[size_t(j)].ground_xz;
                            float d = (pi[0] - pj[0]) * (pi[0] - pj[0]) + (pi[1] - pj[1]) * (pi[1] - pj[1]);
                            if (d < best || (d == best && j < best_j)) {
                                best = d;
                                best_j = j;
                            }
                        }
                    }
            }
            nn[size_t(i)] = best_j;
        }
    }
    return nn;
}

}  // namespace synth
