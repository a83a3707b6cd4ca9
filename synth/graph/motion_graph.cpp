#include "graph/motion_graph.h"

#include <unistd.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "base/error.h"
#include "base/parallel.h"
#include "rootmotion/root_motion.h"

namespace synth {
namespace {

// Frame index i mapped into [0, F): wrap for loops, clamp for open clips.
inline int frame_at(int i, int nf, bool loops) {
    if (loops) return ((i % nf) + nf) % nf;
    return std::clamp(i, 0, nf - 1);
}

// The positions a graph compares (F by N by 3): the source's own, or with root
// motion removed its in-place motion (translation and heading out), the space
// synthesis plays a dynamic source in (rootmotion/root_motion.h).
class Frames {
public:
    Frames(const MeshAnimation& anim, bool remove_root_motion, const std::vector<float>* in_place = nullptr)
        : m_anim(&anim) {
        if (remove_root_motion && in_place)
            m_given = in_place->data();
        else if (remove_root_motion)
            m_in_place = in_place_positions(anim);
    }
    Frames(const MeshAnimation& anim, const GraphOptions& o) : Frames(anim, o.remove_root_motion, o.in_place) {}
    const float* frame(int f) const {
        const float* base = m_given ? m_given : m_in_place.empty() ? m_anim->positions.data() : m_in_place.data();
        return base + size_t(f) * m_anim->num_vertices * 3;
    }
    Vec3f vertex(int f, int v) const {
        const float* p = frame(f) + size_t(v) * 3;
        return {p[0], p[1], p[2]};
    }
    int num_frames() const { return m_anim->num_frames; }
    int num_vertices() const { return m_anim->num_vertices; }
    bool in_place() const { return m_given || !m_in_place.empty(); }

private:
    const MeshAnimation* m_anim;
    std::vector<float> m_in_place;   // empty: the source's positions (or m_given's)
    const float* m_given = nullptr;  // in-place frames computed by the caller
};

// Central-difference velocity of vertex v at frame f, per frame. At the ends of
// an open clip the difference becomes one-sided (divided by its real span).
inline Vec3f velocity(const Frames& x, int v, int f, bool loops) {
    const int nf = x.num_frames();
    int a = frame_at(f - 1, nf, loops), b = frame_at(f + 1, nf, loops);
    float span = loops ? 2.0f : float(b - a);
    Vec3f out{0, 0, 0};
    if (span <= 0) return out;
    Vec3f pa = x.vertex(a, v), pb = x.vertex(b, v);
    for (int c = 0; c < 3; ++c) out[c] = (pb[c] - pa[c]) / span;
    return out;
}

// Position Gram matrix G = XᵀX of a vertex set, full and symmetric, F by F
// row-major. The velocity Gram matrix follows from it (velocities are fixed
// combinations of positions), so only positions go through the matrix product.
struct Gram {
    int nf = 0;
    std::vector<double> g;
    double at(int i, int j) const { return g[size_t(i) * nf + j]; }
};

// Lower triangle of XᵀX for the (3·count) by F matrix X of positions of
// vertices [verts, verts+count), one column per frame, centred per row
// (distances are invariant to it, and centring removes the cancellation a
// far-from-origin mesh would cause in float). `buffer` holds X.
void chunk_gram(const Frames& x, const int32_t* verts, int count, std::vector<float>& buffer, Eigen::MatrixXf& G) {
    const int nf = x.num_frames();
    G.setZero(nf, nf);
    if (count == 0) return;
    const size_t rows = size_t(3) * count;
    if (buffer.size() < rows * nf) buffer.resize(rows * nf);
    Eigen::Map<Eigen::MatrixXf> A(buffer.data(), Eigen::Index(rows), nf);
    for (int f = 0; f < nf; ++f) {
        float* col = A.col(f).data();
        const float* frame = x.frame(f);
        for (int i = 0; i < count; ++i)
            for (int c = 0; c < 3; ++c) col[size_t(i) * 3 + c] = frame[size_t(verts[i]) * 3 + c];
    }
    Eigen::VectorXf mean = A.rowwise().mean();
    A.colwise() -= mean;
    G.selfadjointView<Eigen::Lower>().rankUpdate(A.transpose());
}

// Buffers reused from graph to graph: on a virtual machine fresh pages cost
// more than the arithmetic at these sizes.
struct Workspace {
    std::vector<std::vector<float>> positions;  // per chunk
    std::vector<Eigen::MatrixXf> partial;       // per chunk
    std::vector<float> dist;
};

// Chunks of at least 512 vertices; each holds an F by F float partial: at most 8
// of them, and at most 1 GiB together (10,000 frames: 2 chunks, not 8 x 400 MB).
int gram_chunks(int nf, int n) {
    constexpr int MIN_CHUNK = 512;
    const int max_chunks = int(std::clamp<int64_t>((int64_t(1) << 28) / std::max<int64_t>(1, int64_t(nf) * nf), 1, 8));
    const int chunk = std::max(MIN_CHUNK, (n + max_chunks - 1) / max_chunks);
    return std::max(1, (n + chunk - 1) / chunk);
}

// Computed in a fixed number of chunks (never dependent on the thread count)
// whose partial sums are added in order: deterministic at any thread count.
void group_gram(const Frames& x, const std::vector<int32_t>& verts, Workspace& ws, Gram& G) {
    const int nf = x.num_frames();
    const int n = static_cast<int>(verts.size());
    const int chunks = gram_chunks(nf, n);
    const int chunk = (n + chunks - 1) / chunks;
    if (int(ws.partial.size()) < chunks) ws.partial.resize(chunks), ws.positions.resize(chunks);
    parallel_for(0, chunks, 1, [&](int64_t b, int64_t e) {
        for (int64_t c = b; c < e; ++c) {
            int begin = int(c) * chunk, end = std::min(n, begin + chunk);
            chunk_gram(x, verts.data() + begin, end - begin, ws.positions[c], ws.partial[c]);
        }
    });
    G.nf = nf;
    G.g.assign(size_t(nf) * nf, 0.0);
    for (int c = 0; c < chunks; ++c) {
        const Eigen::MatrixXf& P = ws.partial[c];
        for (int q = 0; q < nf; ++q)
            for (int p = q; p < nf; ++p) G.g[size_t(p) * nf + q] += P(p, q);
    }
    for (int p = 0; p < nf; ++p)
        for (int q = p + 1; q < nf; ++q) G.g[size_t(p) * nf + q] = G.g[size_t(q) * nf + p];
}

// Frame distances d(p, q) = α|x_p − x_q|² + β|x̂_p − x̂_q|² (F by F row-major),
// with x̂_f = (x_b − x_a)/span, a, b the neighbours of f (see velocity()).
void frame_distances(const Gram& G, bool loops, const GraphOptions& opt, std::vector<float>& d) {
    const int nf = G.nf;
    std::vector<int> a(nf), b(nf);
    std::vector<double> inv(nf), diag_x(nf), diag_v(nf);
    for (int f = 0; f < nf; ++f) {
        a[f] = frame_at(f - 1, nf, loops);
        b[f] = frame_at(f + 1, nf, loops);
        double span = loops ? 2.0 : double(b[f] - a[f]);
        inv[f] = span > 0 && a[f] != b[f] ? 1.0 / span : 0.0;
    }
    auto gv = [&](int p, int q) {
        return (G.at(b[p], b[q]) - G.at(b[p], a[q]) - G.at(a[p], b[q]) + G.at(a[p], a[q])) * inv[p] * inv[q];
    };
    for (int f = 0; f < nf; ++f) diag_x[f] = G.at(f, f), diag_v[f] = gv(f, f);
    const double alpha = opt.position_weight, beta = opt.velocity_weight;
    d.resize(size_t(nf) * nf);
    // Rows per task: enough work that small clips do not pay for threads.
    parallel_for(0, nf, std::max<int64_t>(8, (int64_t(1) << 20) / nf), [&](int64_t pb, int64_t pe) {
        for (int p = int(pb); p < int(pe); ++p)
            for (int q = 0; q < nf; ++q) {
                double dx = std::max(0.0, diag_x[p] + diag_x[q] - 2.0 * G.at(p, q));
                double dv = std::max(0.0, diag_v[p] + diag_v[q] - 2.0 * gv(p, q));
                d[size_t(p) * nf + q] = float(alpha * dx + beta * dv);
            }
    });
    // Exact symmetry, whatever the rounding of the two triangles.
    for (int p = 0; p < nf; ++p)
        for (int q = p + 1; q < nf; ++q) d[size_t(q) * nf + p] = d[size_t(p) * nf + q];
}

// The diagonal box filter: D(p, q) = Σ_{k=−n..n} d(p+k, q+k).
std::vector<float> windowed_cost(const std::vector<float>& d, int nf, int window, bool loops) {
    const int taps = 2 * window + 1;
    std::vector<int> idx(size_t(taps) * nf);  // frame_at(f + k), tap-major
    for (int k = 0; k < taps; ++k)
        for (int f = 0; f < nf; ++f) idx[size_t(k) * nf + f] = frame_at(f + k - window, nf, loops);
    std::vector<float> D(size_t(nf) * nf);
    parallel_for(0, nf, std::max<int64_t>(4, (int64_t(1) << 20) / (int64_t(nf) * taps)), [&](int64_t pb, int64_t pe) {
        std::vector<double> row(nf);
        for (int p = int(pb); p < int(pe); ++p) {
            std::fill(row.begin(), row.end(), 0.0);
            for (int k = 0; k < taps; ++k) {
                const int* ik = idx.data() + size_t(k) * nf;
                const float* dr = d.data() + size_t(ik[p]) * nf;
                for (int q = 0; q < nf; ++q) row[q] += dr[ik[q]];
            }
            for (int q = 0; q < nf; ++q) D[size_t(p) * nf + q] = float(row[q]);
        }
    });
    return D;
}

// Sum of d over k in [k0, k1] (D_pre, D_post).
double partial_window(const std::vector<float>& d, int nf, int p, int q, int k0, int k1, bool loops) {
    double s = 0;
    for (int k = k0; k <= k1; ++k) s += d[size_t(frame_at(p + k, nf, loops)) * nf + frame_at(q + k, nf, loops)];
    return s;
}

// Largest strongly connected component (iterative Tarjan). Ties go to the
// component holding the smallest frame; a single frame counts only with a
// self-edge. Returns F flags.
std::vector<uint8_t> largest_scc(const std::vector<std::vector<int>>& adj) {
    const int n = static_cast<int>(adj.size());
    std::vector<int> index(n, -1), low(n, 0), comp(n, -1), stack;
    std::vector<uint8_t> on_stack(n, 0);
    std::vector<std::pair<int, size_t>> call;  // (node, next edge)
    int counter = 0, ncomp = 0;
    std::vector<int> comp_size, comp_min;
    std::vector<uint8_t> comp_cyclic;
    for (int root = 0; root < n; ++root) {
        if (index[root] >= 0) continue;
        call.push_back({root, 0});
        index[root] = low[root] = counter++;
        stack.push_back(root);
        on_stack[root] = 1;
        while (!call.empty()) {
            auto& [v, e] = call.back();
            if (e < adj[v].size()) {
                int w = adj[v][e++];
                if (index[w] < 0) {
                    index[w] = low[w] = counter++;
                    stack.push_back(w);
                    on_stack[w] = 1;
                    call.push_back({w, 0});
                } else if (on_stack[w]) {
                    low[v] = std::min(low[v], index[w]);
                }
                continue;
            }
            int done = v;
            call.pop_back();
            if (!call.empty()) low[call.back().first] = std::min(low[call.back().first], low[done]);
            if (low[done] != index[done]) continue;
            int size = 0, mn = n;
            for (;;) {
                int w = stack.back();
                stack.pop_back();
                on_stack[w] = 0;
                comp[w] = ncomp;
                ++size;
                mn = std::min(mn, w);
                if (w == done) break;
            }
            bool cyclic = size > 1 || std::find(adj[done].begin(), adj[done].end(), done) != adj[done].end();
            comp_size.push_back(size);
            comp_min.push_back(mn);
            comp_cyclic.push_back(cyclic);
            ++ncomp;
        }
    }
    int best = -1;
    for (int c = 0; c < ncomp; ++c) {
        if (!comp_cyclic[c]) continue;
        if (best < 0 || comp_size[c] > comp_size[best] ||
            (comp_size[c] == comp_size[best] && comp_min[c] < comp_min[best]))
            best = c;
    }
    std::vector<uint8_t> alive(n, 0);
    for (int v = 0; v < n; ++v) alive[v] = best >= 0 && comp[v] == best;
    return alive;
}

// Everything after the Gram matrix: costs, transitions, pruning, statistics.
MotionGraph graph_from_gram(const Gram& G, bool loops, const GraphOptions& opt, Workspace& ws) {
    MotionGraph g;
    const int nf = G.nf;
    const int n = std::max(0, opt.window);
    g.num_frames = nf;
    g.loops = loops;
    g.window = n;
    std::vector<float>& d = ws.dist;
    frame_distances(G, loops, opt, d);
    g.cost = windowed_cost(d, nf, n, loops);

    // ---- the scale: mean natural-step cost ------------------------------
    double step_sum = 0;
    int steps = 0;
    for (int p = 0; p < nf; ++p)
        if (int s = g.successor(p); s >= 0) {
            step_sum += g.at(p, s);
            ++steps;
        }
    g.frame_step_cost = steps ? float(step_sum / steps) : 0.0f;
    // Candidates are gathered once under the largest threshold the coverage rule may reach.
    const double limit =
        double(std::max(opt.threshold, opt.min_coverage > 0 ? opt.max_threshold : opt.threshold)) * g.frame_step_cost;

    // ---- candidate transitions: local minima of D under the threshold ------
    // Minima in the 8-neighbourhood among the allowed entries (|p − q| > n).
    // Strict order on (cost, index) so that ties (identical frames) still give
    // one deterministic minimum.
    auto less = [&](int p, int q, int r, int s) {
        float a = g.at(p, q), b = g.at(r, s);
        if (a != b) return a < b;
        return size_t(p) * nf + q < size_t(r) * nf + s;
    };
    auto gap = [&](int p, int q) {
        int d = std::abs(p - q);
        return loops ? std::min(d, nf - d) : d;
    };
    std::vector<Transition> cand;
    for (int p = 0; p < nf; ++p)
        for (int q = 0; q < nf; ++q) {
            if (gap(p, q) <= n || g.at(p, q) > limit) continue;
            if (g.successor(q) < 0) continue;  // nothing to continue with after q
            bool minimum = true;
            for (int dp = -1; dp <= 1 && minimum; ++dp)
                for (int dq = -1; dq <= 1; ++dq) {
                    if (!dp && !dq) continue;
                    int r = p + dp, s = q + dq;
                    if (loops) {
                        r = frame_at(r, nf, true);
                        s = frame_at(s, nf, true);
                    } else if (r < 0 || s < 0 || r >= nf || s >= nf) {
                        continue;
                    }
                    // Entries of the excluded band are no competitors: beside the
                    // zero diagonal they would hide every minimum of a short cycle.
                    if ((r != p || s != q) && gap(r, s) > n && !less(p, q, r, s)) {
                        minimum = false;
                        break;
                    }
                }
            if (!minimum) continue;
            Transition t;
            t.from = p;
            t.to = q;
            t.cost = g.at(p, q);
            t.cost_pre = float(partial_window(d, nf, p, q, -n, 0, loops));
            t.cost_post = float(partial_window(d, nf, p, q, 0, n, loops));
            // Eq. 1 on per-term means, so that the half window compares with the full one.
            double mean_full = double(t.cost) / (2 * n + 1), mean_pre = double(t.cost_pre) / (n + 1);
            double den = std::max(mean_full, mean_pre);
            double b_max = double(opt.blend_max_fraction) * nf;
            t.blend_frames = den > 0 ? int(std::lround(b_max * std::abs(mean_pre - mean_full) / den)) : 0;
            cand.push_back(t);
        }
    // ---- prune to the largest strongly connected component ----------------
    // Under the given threshold first; doubled while too few frames survive.
    std::vector<std::vector<int>> adj;
    std::vector<Transition> all = std::move(cand);
    float factor = opt.threshold;
    for (;;) {
        const double lim = double(factor) * g.frame_step_cost;
        cand.clear();
        for (const auto& t : all)
            if (t.cost <= lim) cand.push_back(t);
        adj.assign(nf, {});
        for (int p = 0; p < nf; ++p)
            if (int s = g.successor(p); s >= 0) adj[p].push_back(s);
        for (const auto& t : cand) adj[t.from].push_back(g.successor(t.to));
        g.alive = largest_scc(adj);
        const int kept = static_cast<int>(std::count(g.alive.begin(), g.alive.end(), uint8_t(1)));
        if (opt.min_coverage <= 0 || kept >= opt.min_coverage * nf || factor * 2 > opt.max_threshold) break;
        factor *= 2;
    }
    g.threshold_used = factor;
    g.candidate_transitions = static_cast<int>(cand.size());
    g.out_edges.assign(nf, {});
    for (int p = 0; p < nf; ++p) {
        if (!g.alive[p]) continue;
        for (int s : adj[p])
            if (g.alive[s]) g.out_edges[p].push_back(s);
        std::sort(g.out_edges[p].begin(), g.out_edges[p].end());
        g.out_edges[p].erase(std::unique(g.out_edges[p].begin(), g.out_edges[p].end()), g.out_edges[p].end());
    }
    for (const auto& t : cand)
        if (g.alive[t.from] && g.alive[g.successor(t.to)]) g.transitions.push_back(t);

    // ---- statistics -------------------------------------------------------
    double cost_sum = 0;
    for (const auto& t : g.transitions) cost_sum += t.cost;
    g.stats.nodes = static_cast<int>(std::count(g.alive.begin(), g.alive.end(), uint8_t(1)));
    for (const auto& e : g.out_edges) g.stats.edges += static_cast<int>(e.size());
    g.stats.transitions = static_cast<int>(g.transitions.size());
    g.stats.mean_cost_ratio = g.transitions.empty() || g.frame_step_cost <= 0
                                  ? 0.0f
                                  : float(cost_sum / g.transitions.size() / g.frame_step_cost);
    return g;
}

// Squared distance of frames a and b over all vertices.
double frame_distance(const Frames& x, int a, int b) {
    const float *pa = x.frame(a), *pb = x.frame(b);
    double s = 0;
    for (size_t i = 0; i < size_t(x.num_vertices()) * 3; ++i) {
        double d = double(pa[i]) - pb[i];
        s += d * d;
    }
    return s;
}

// The seam F−1 → 0 is about one step: no more than `factor` × the median step.
// In place, a travelling body's steps are uneven (the root's fit takes its
// sway and twist out, more in some frames than in others), so there the seam
// may also measure against the two steps beside it, which a loop continues.
bool loops_by_distance(const Frames& x, float factor) {
    const int nf = x.num_frames();
    if (nf < 3) return false;
    std::vector<double> steps(nf - 1);
    for (int f = 0; f + 1 < nf; ++f) steps[f] = frame_distance(x, f, f + 1);
    const double beside = 0.5 * (steps.front() + steps.back());
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    double reference = steps[steps.size() / 2];
    if (x.in_place()) reference = std::max(reference, beside);
    return frame_distance(x, nf - 1, 0) <= double(factor) * reference;
}

bool resolve_loop(const Frames& x, const GraphOptions& o) {
    if (o.loop == LoopMode::loop) return true;
    if (o.loop == LoopMode::clamp) return false;
    return loops_by_distance(x, 4.0f);
}

void check_frames(const MeshAnimation& anim) {
    if (anim.num_frames < 2)
        fail(Exit::data, FileLoc{anim.source_name}, "a motion graph needs at least 2 frames, the source has ",
             anim.num_frames);
    check_graph_frames(anim);
}

}  // namespace

void check_graph_frames(const MeshAnimation& anim) {
    if (anim.num_frames > MAX_GRAPH_FRAMES)
        fail(Exit::data, FileLoc{anim.source_name}, "source has ", anim.num_frames,
             " frames; motion analysis compares every pair of frames and takes at most ", MAX_GRAPH_FRAMES,
             " (trim or subsample the clip)");
}

uint64_t graph_memory_bytes(int frames, int vertices, int groups) {
    const uint64_t cells = uint64_t(std::max(frames, 0)) * uint64_t(std::max(frames, 0));
    const uint64_t floats =
        uint64_t(gram_chunks(frames, std::max(vertices, 1))) + 1 + uint64_t(std::max(groups, 1)) + 1;
    return cells * (2 * sizeof(double) + floats * sizeof(float));
}

void check_graph_memory(const MeshAnimation& anim, int groups, uint64_t cap_bytes) {
    if (cap_bytes == 0) {
        const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
        cap_bytes = pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) : uint64_t(16) << 30;
    }
    const uint64_t need = graph_memory_bytes(anim.num_frames, anim.num_vertices, groups);
    if (need > cap_bytes)
        fail(Exit::data, FileLoc{anim.source_name}, "motion graphs of ", anim.num_frames, " frames in ", groups,
             " groups need about ", std::round(double(need) / 1e8) / 10, " GB (frames² per group), more than the ",
             std::round(double(cap_bytes) / 1e8) / 10, " GB of memory here (use fewer groups or a shorter clip)");
}

bool detect_loop(const MeshAnimation& anim, float factor, bool remove_root_motion, const std::vector<float>* in_place) {
    if (anim.num_frames < 3) return false;
    return loops_by_distance(Frames(anim, remove_root_motion, in_place), factor);
}

MotionGraph build_motion_graph(const MeshAnimation& anim, const std::vector<int32_t>& vertices,
                               const GraphOptions& options) {
    check_frames(anim);
    std::vector<int32_t> all;
    const std::vector<int32_t>* verts = &vertices;
    if (vertices.empty()) {
        all.resize(anim.num_vertices);
        std::iota(all.begin(), all.end(), 0);
        verts = &all;
    }
    for (int32_t v : *verts)
        if (v < 0 || v >= anim.num_vertices)
            fail(Exit::internal, FileLoc{anim.source_name}, "vertex ", v, " out of range");
    const Frames x(anim, options);
    bool loops = resolve_loop(x, options);
    Workspace ws;
    Gram G;
    group_gram(x, *verts, ws, G);
    return graph_from_gram(G, loops, options, ws);
}

std::vector<MotionGraph> build_layers(const MeshAnimation& anim, const std::vector<int32_t>& group_of_vertex,
                                      int num_groups, const GraphOptions& options, MotionGraph* whole) {
    check_frames(anim);
    check_graph_memory(anim, num_groups);
    if (group_of_vertex.size() != size_t(anim.num_vertices))
        fail(Exit::internal, FileLoc{anim.source_name}, "group_of_vertex has ", group_of_vertex.size(), " entries for ",
             anim.num_vertices, " vertices");
    std::vector<std::vector<int32_t>> members(std::max(0, num_groups));
    for (int v = 0; v < anim.num_vertices; ++v) {
        int g = group_of_vertex[v];
        if (g < 0 || g >= num_groups)
            fail(Exit::internal, FileLoc{anim.source_name}, "vertex ", v, " has group ", g, " outside 0..",
                 num_groups - 1);
        members[g].push_back(v);
    }
    const Frames x(anim, options);
    bool loops = resolve_loop(x, options);
    std::vector<MotionGraph> layers;
    Workspace ws;
    Gram G, total{anim.num_frames, std::vector<double>(size_t(anim.num_frames) * anim.num_frames, 0.0)};
    for (const auto& m : members) {
        group_gram(x, m, ws, G);
        for (size_t i = 0; i < G.g.size(); ++i) total.g[i] += G.g[i];
        layers.push_back(graph_from_gram(G, loops, options, ws));
    }
    if (whole) *whole = num_groups == 1 ? layers[0] : graph_from_gram(total, loops, options, ws);
    return layers;
}

double brute_force_cost(const MeshAnimation& anim, const std::vector<int32_t>& vertices, const GraphOptions& options,
                        bool loops, int p, int q) {
    const int nf = anim.num_frames;
    std::vector<int32_t> verts = vertices;
    if (verts.empty()) {
        verts.resize(anim.num_vertices);
        std::iota(verts.begin(), verts.end(), 0);
    }
    const Frames x(anim, options);
    double sum = 0;
    for (int k = -options.window; k <= options.window; ++k) {
        int a = frame_at(p + k, nf, loops), b = frame_at(q + k, nf, loops);
        for (int v : verts) {
            Vec3f xa = x.vertex(a, v), xb = x.vertex(b, v);
            Vec3f va = velocity(x, v, a, loops), vb = velocity(x, v, b, loops);
            for (int c = 0; c < 3; ++c) {
                double dx = double(xa[c]) - xb[c], dv = double(va[c]) - vb[c];
                sum += options.position_weight * dx * dx + options.velocity_weight * dv * dv;
            }
        }
    }
    return sum;
}

}  // namespace synth
