// Grouping of over-segments by motion (paper §4.1): kernel k-means on the motion
// vectors P_j through their Gram matrix, so that a k-means pass costs O(S²)
// whatever the frame count.
#include <limits>

#include "base/log.h"
#include "base/parallel.h"

#include "segment/segment_internal.h"

namespace synth::seg {
namespace {

constexpr int RESTARTS = 4;
constexpr int MAX_ITERATIONS = 100;

struct Clustering {
    std::vector<int32_t> label;
    int k = 0;
    double inertia = std::numeric_limits<double>::infinity();
};

class KernelKMeans {
public:
    KernelKMeans(const std::vector<double>& gram, const std::vector<double>& weight)
        : m_G(gram), m_w(weight), m_n(static_cast<int>(weight.size())) {}
    double g(int i, int j) const { return m_G[size_t(i) * m_n + j]; }

    /// One k-means run from a k-means++ start; empty when k distinct starts do not exist.
    Clustering run(int k, Rng& rng) const {
        Clustering c;
        c.k = k;
        // k-means++: each next centre drawn with probability ∝ squared distance.
        std::vector<int> centre;
        centre.push_back(rng.range(0, m_n - 1));
        std::vector<double> d2(m_n);
        for (int i = 0; i < m_n; ++i) d2[i] = m_w[i] * dist_point(i, centre[0]);
        while (int(centre.size()) < k) {
            double total = 0;
            for (double v : d2) total += v;
            if (!(total > 0)) return {};
            double r = rng.uniform() * total;
            int pick = m_n - 1;
            for (int i = 0; i < m_n; ++i) {
                r -= d2[i];
                if (r < 0 && d2[i] > 0) {
                    pick = i;
                    break;
                }
            }
            if (!(d2[pick] > 0)) return {};
            centre.push_back(pick);
            for (int i = 0; i < m_n; ++i) d2[i] = std::min(d2[i], m_w[i] * dist_point(i, pick));
        }
        c.label.assign(m_n, 0);
        for (int i = 0; i < m_n; ++i) {
            double best = std::numeric_limits<double>::infinity();
            for (int j = 0; j < k; ++j) {
                double d = dist_point(i, centre[j]);
                if (d < best) best = d, c.label[i] = j;
            }
        }
        // Lloyd iterations in kernel form.
        std::vector<double> s(size_t(m_n) * k), q(k), count(k);
        for (int it = 0; it < MAX_ITERATIONS; ++it) {
            fix_empty(c.label, k, s, q, count);
            bool changed = false;
            for (int i = 0; i < m_n; ++i) {
                int best_j = c.label[i];
                double best = dist(i, best_j, s, q, count);
                for (int j = 0; j < k; ++j) {
                    double d = dist(i, j, s, q, count);
                    if (d < best) best = d, best_j = j;
                }
                if (best_j != c.label[i]) c.label[i] = best_j, changed = true;
            }
            if (!changed) break;
        }
        fix_empty(c.label, k, s, q, count);
        c.inertia = 0;
        for (int i = 0; i < m_n; ++i) c.inertia += m_w[i] * dist(i, c.label[i], s, q, count);
        return c;
    }

    /// Smallest squared distance between two cluster centroids.
    double min_centroid_distance2(const Clustering& c) const {
        std::vector<double> s(size_t(m_n) * c.k), q(c.k), count(c.k);
        stats(c.label, c.k, s, q, count);
        double best = std::numeric_limits<double>::infinity();
        for (int a = 0; a < c.k; ++a)
            for (int b = a + 1; b < c.k; ++b) {
                double cross = 0;
                for (int i = 0; i < m_n; ++i)
                    if (c.label[i] == a) cross += m_w[i] * s[size_t(i) * c.k + b];
                double d = q[a] + q[b] - 2.0 * cross / (count[a] * count[b]);
                best = std::min(best, d);
            }
        return best;
    }

private:
    double dist_point(int i, int j) const { return std::max(0.0, g(i, i) + g(j, j) - 2 * g(i, j)); }
    double dist(int i, int j, const std::vector<double>& s, const std::vector<double>& q,
                const std::vector<double>& count) const {
        if (!(count[j] > 0)) return std::numeric_limits<double>::infinity();
        size_t k = q.size();
        return std::max(0.0, g(i, i) - 2.0 * s[i * k + j] / count[j] + q[j]);
    }
    /// count[j] = Σ_{l in j} w_l; s[i][j] = Σ_{l in j} w_l G_il; q[j] = |centroid j|².
    void stats(const std::vector<int32_t>& label, int k, std::vector<double>& s,
               std::vector<double>& q, std::vector<double>& count) const {
        std::fill(s.begin(), s.end(), 0.0);
        std::fill(q.begin(), q.end(), 0.0);
        std::fill(count.begin(), count.end(), 0.0);
        for (int l = 0; l < m_n; ++l) count[label[l]] += m_w[l];
        for (int i = 0; i < m_n; ++i)
            for (int l = 0; l < m_n; ++l) s[size_t(i) * k + label[l]] += m_w[l] * g(i, l);
        for (int i = 0; i < m_n; ++i) q[label[i]] += m_w[i] * s[size_t(i) * k + label[i]];
        for (int j = 0; j < k; ++j)
            if (count[j] > 0) q[j] /= count[j] * count[j];
    }
    /// Refill empty clusters with the point farthest from its centroid, then refresh stats.
    void fix_empty(std::vector<int32_t>& label, int k, std::vector<double>& s, std::vector<double>& q,
                   std::vector<double>& count) const {
        stats(label, k, s, q, count);
        std::vector<int> members(k);
        for (int j = 0; j < k; ++j) {
            if (count[j] > 0) continue;
            std::fill(members.begin(), members.end(), 0);
            for (int i = 0; i < m_n; ++i) ++members[label[i]];
            int far = -1;
            double far_d = -1;
            for (int i = 0; i < m_n; ++i) {
                if (members[label[i]] < 2) continue;
                double d = dist(i, label[i], s, q, count);
                if (d > far_d) far_d = d, far = i;
            }
            if (far < 0) break;
            label[far] = j;
            stats(label, k, s, q, count);
        }
    }

    const std::vector<double>& m_G;
    const std::vector<double>& m_w;
    int m_n;
};

}  // namespace

namespace {

constexpr int MICRO_LIMIT = 128;     // k-means runs on at most this many (weighted) points
constexpr int EXACT_D_LIMIT = 512;   // D over all segment pairs up to this many segments

double distance2(const double* a, const double* b, int F) {
    double acc = 0;
    for (int t = 0; t < F; ++t) acc += (a[t] - b[t]) * (a[t] - b[t]);
    return acc;
}

/// Pool many segments into at most MICRO_LIMIT weighted points: farthest-point
/// traversal picks the leaders (segment 0 first, then always the segment
/// farthest from all leaders so far), each segment joins its nearest leader.
/// Segments that move alike (hundreds of leaves) then cost k-means one point.
std::vector<int32_t> micro_clusters(const std::vector<double>& motion, int S, int F,
                                    std::vector<int>& leaders) {
    std::vector<int32_t> micro(S, 0);
    std::vector<double> nearest(S);
    leaders.assign(1, 0);
    for (int i = 0; i < S; ++i) nearest[i] = distance2(&motion[size_t(i) * F], &motion[0], F);
    while (int(leaders.size()) < MICRO_LIMIT) {
        int far = 0;
        for (int i = 1; i < S; ++i)
            if (nearest[i] > nearest[far]) far = i;
        if (!(nearest[far] > 0)) break;  // every segment coincides with a leader
        const int id = static_cast<int>(leaders.size());
        leaders.push_back(far);
        const double* c = &motion[size_t(far) * F];
        parallel_for(0, S, 256, [&](int64_t b, int64_t e) {
            for (int64_t i = b; i < e; ++i) {
                double d = distance2(&motion[size_t(i) * F], c, F);
                if (d < nearest[i]) nearest[i] = d, micro[i] = id;
            }
        });
    }
    return micro;
}

}  // namespace

std::vector<int32_t> group_segments(const std::vector<double>& motion, int S, int F,
                                    double degenerate_below, const SegmentOptions& options,
                                    double& max_difference) {
    max_difference = 0;
    if (S <= 1) return std::vector<int32_t>(S, 0);

    // ---- weighted points: the segments themselves, or micro-clusters of them
    std::vector<int> leaders;
    std::vector<int32_t> micro;
    if (S <= MICRO_LIMIT) {
        micro.resize(S);
        for (int i = 0; i < S; ++i) micro[i] = i, leaders.push_back(i);
    } else {
        micro = micro_clusters(motion, S, F, leaders);
    }
    const int Q = static_cast<int>(leaders.size());
    std::vector<double> X(size_t(Q) * F, 0.0), w(Q, 0.0);
    for (int i = 0; i < S; ++i) {
        w[micro[i]] += 1;
        for (int t = 0; t < F; ++t) X[size_t(micro[i]) * F + t] += motion[size_t(i) * F + t];
    }
    for (int q = 0; q < Q; ++q)
        for (int t = 0; t < F; ++t) X[size_t(q) * F + t] /= w[q];

    // ---- D: over all pairs, or (many segments) over the leaders, which are segments too
    double D2 = 0;
    if (S <= EXACT_D_LIMIT) {
        for (int i = 0; i < S; ++i)
            for (int j = i + 1; j < S; ++j)
                D2 = std::max(D2, distance2(&motion[size_t(i) * F], &motion[size_t(j) * F], F));
    } else {
        for (int a = 0; a < Q; ++a)
            for (int b = a + 1; b < Q; ++b)
                D2 = std::max(D2, distance2(&motion[size_t(leaders[a]) * F],
                                            &motion[size_t(leaders[b]) * F], F));
    }
    max_difference = std::sqrt(D2);
    if (Q <= 1 || (options.groups <= 0 && max_difference <= degenerate_below))
        return std::vector<int32_t>(S, 0);

    std::vector<double> G(size_t(Q) * Q);
    for (int i = 0; i < Q; ++i)
        for (int j = i; j < Q; ++j) {
            double acc = 0;
            const double* a = X.data() + size_t(i) * F;
            const double* b = X.data() + size_t(j) * F;
            for (int t = 0; t < F; ++t) acc += a[t] * b[t];
            G[size_t(i) * Q + j] = G[size_t(j) * Q + i] = acc;
        }

    KernelKMeans km(G, w);
    auto best_of = [&](int k) {
        Clustering best;
        for (int r = 0; r < RESTARTS; ++r) {
            Rng rng(mix_seed(options.seed, 0x6B6D65616E73ull, uint64_t(k), uint64_t(r)));
            Clustering c = km.run(k, rng);
            if (!c.label.empty() && c.inertia < best.inertia) best = std::move(c);
        }
        return best;
    };

    Clustering chosen;
    if (options.groups > 0) {
        // A manual count above the distinct motions falls back to the largest that works.
        for (int k = std::min(options.groups, Q); k >= 1 && chosen.label.empty(); --k) chosen = best_of(k);
    } else {
        // Every k of the scan is independent: run them in parallel, then take the
        // largest that passes, exactly as a downward scan would stop.
        const double threshold2 = double(options.alpha) * options.alpha * D2;
        const int k_top = std::min(Q, std::max(1, options.max_group_scan));
        std::vector<Clustering> trial(k_top + 1);
        std::vector<double> closest(k_top + 1, 0.0);
        parallel_for(2, k_top + 1, 1, [&](int64_t b, int64_t e) {
            for (int64_t k = b; k < e; ++k) {
                trial[k] = best_of(int(k));
                if (!trial[k].label.empty()) closest[k] = km.min_centroid_distance2(trial[k]);
            }
        });
        for (int k = k_top; k >= 2; --k) {
            if (trial[k].label.empty()) continue;
            if (k <= 8 && log_level() >= LogLevel::debug)
                log_debug(str_cat("segment: k=", k, " closest clusters at ", std::sqrt(closest[k] / D2), " D"));
            if (closest[k] > threshold2) {
                chosen = std::move(trial[k]);
                break;
            }
        }
    }
    if (chosen.label.empty()) return std::vector<int32_t>(S, 0);

    // Number groups by first appearance so that labels are canonical.
    std::vector<int32_t> remap(chosen.k, -1), out(S);
    int next = 0;
    for (int i = 0; i < S; ++i) {
        int32_t l = chosen.label[micro[i]];
        if (remap[l] < 0) remap[l] = next++;
        out[i] = remap[l];
    }
    return out;
}

}  // namespace synth::seg
