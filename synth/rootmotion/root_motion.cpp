#include "rootmotion/root_motion.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "base/error.h"
#include "base/memory.h"

namespace synth {

// Largest centroid excursion (fraction of the ground-plane size) that still
// counts as swaying in place rather than travelling.
constexpr double IN_PLACE_SWAY = 0.1;

std::vector<RootPose> extract_root_motion(const MeshAnimation& anim) {
    const int F = anim.num_frames, n = anim.num_vertices;
    std::vector<RootPose> root(size_t(std::max(0, F)));
    if (F <= 0 || n <= 0) return root;
    std::vector<double> cx(size_t(F), 0.0), cz(size_t(F), 0.0);
    for (int f = 0; f < F; ++f) {
        const float* p = anim.frame(f);
        double sx = 0, sz = 0;
        for (int v = 0; v < n; ++v) {
            sx += p[size_t(v) * 3 + 0];
            sz += p[size_t(v) * 3 + 2];
        }
        cx[size_t(f)] = sx / n;
        cz[size_t(f)] = sz / n;
        root[size_t(f)].x = float(cx[size_t(f)]);
        root[size_t(f)].z = float(cz[size_t(f)]);
    }
    if (F < 2) return root;
    auto b = anim.bounds();
    double size = std::hypot(b[1][0] - b[0][0], b[1][2] - b[0][2]);
    {
        // A clip played in place (its centroid only sways with the limbs) keeps
        // one fixed root: taking out the sway, or the body's yaw wobble, would
        // move the planted feet of the source (a crab's or a centipede's stance
        // feet are still in the file, not once turned back frame by frame).
        double mx = 0, mz = 0;
        for (int f = 0; f < F; ++f) {
            mx += cx[size_t(f)] / F;
            mz += cz[size_t(f)] / F;
        }
        double reach = 0;
        for (int f = 0; f < F; ++f) reach = std::max(reach, std::hypot(cx[size_t(f)] - mx, cz[size_t(f)] - mz));
        if (reach <= IN_PLACE_SWAY * std::max(size, 1e-12)) {
            for (RootPose& r : root) r = {float(mx), float(mz), 0.0f};
            return root;
        }
    }

    // The steadiest half: distance to the centroid (rotation-invariant) varies least.
    std::vector<std::pair<double, int>> spread(static_cast<size_t>(n));
    for (int v = 0; v < n; ++v) {
        double s = 0, s2 = 0;
        for (int f = 0; f < F; ++f) {
            const float* p = anim.frame(f) + size_t(v) * 3;
            double r = std::hypot(p[0] - cx[size_t(f)], p[2] - cz[size_t(f)]);
            s += r;
            s2 += r * r;
        }
        double mean = s / F;
        spread[size_t(v)] = {std::max(0.0, s2 / F - mean * mean), v};
    }
    std::sort(spread.begin(), spread.end());
    std::vector<int> core;
    for (int k = 0; k < std::max(std::min(n, 3), n / 2); ++k) core.push_back(spread[size_t(k)].second);
    std::sort(core.begin(), core.end());

    // Yaw of each frame's core against frame 0's, each centred on its own mean
    // (so the limbs' pull on the centroid does not read as a turn).
    auto centred = [&](int f, std::vector<double>& xz) {
        xz.clear();
        double mx = 0, mz = 0;
        for (int v : core) {
            mx += anim.frame(f)[size_t(v) * 3 + 0];
            mz += anim.frame(f)[size_t(v) * 3 + 2];
        }
        mx /= double(core.size());
        mz /= double(core.size());
        for (int v : core) {
            xz.push_back(anim.frame(f)[size_t(v) * 3 + 0] - mx);
            xz.push_back(anim.frame(f)[size_t(v) * 3 + 2] - mz);
        }
    };
    std::vector<double> p0, q, rel(size_t(F), 0.0);
    centred(0, p0);
    for (int f = 1; f < F; ++f) {
        centred(f, q);
        // q ≈ R_y(θ) p with R_y(θ)(x, z) = (x cos θ + z sin θ, −x sin θ + z cos θ).
        double c = 0, s = 0;
        for (size_t k = 0; k < q.size(); k += 2) {
            c += q[k] * p0[k] + q[k + 1] * p0[k + 1];
            s += q[k] * p0[k + 1] - q[k + 1] * p0[k];
        }
        double th = (c == 0 && s == 0) ? 0.0 : std::atan2(s, c);
        // Unwrap: consecutive frames turn by less than half a turn.
        double prev = rel[size_t(f - 1)];
        th += 2 * M_PI * std::round((prev - th) / (2 * M_PI));
        rel[size_t(f)] = th;
    }
    // Offset: the direction of travel in the body's frame.
    double tx = 0, tz = 0, travelled = 0;
    for (int f = 0; f + 1 < F; ++f) {
        double dx = cx[size_t(f) + 1] - cx[size_t(f)], dz = cz[size_t(f) + 1] - cz[size_t(f)];
        double th = 0.5 * (rel[size_t(f)] + rel[size_t(f) + 1]);
        double c = std::cos(th), sn = std::sin(th);
        // R_y(−θ)(dx, dz)
        tx += c * dx - sn * dz;
        tz += sn * dx + c * dz;
        travelled += std::hypot(dx, dz);
    }
    double h0 = std::hypot(tx, tz) > 1e-3 * std::max(size, 1e-9) && std::hypot(tx, tz) > 0.05 * travelled
                    ? std::atan2(-tz, tx)
                    : 0.0;
    for (int f = 0; f < F; ++f) root[size_t(f)].heading = float(h0 + rel[size_t(f)]);
    return root;
}

float authored_heading(const std::vector<RootPose>& root) {
    if (root.empty()) return 0.0f;
    double s = 0;
    for (const RootPose& r : root) s += r.heading;
    return float(s / double(root.size()));
}

std::vector<float> in_place_positions(const MeshAnimation& anim, const std::vector<RootPose>& root) {
    const int F = anim.num_frames, n = anim.num_vertices;
    BL_CHECK(int(root.size()) == F);
    // The whole clip again (118 MB for bamboo2, rebuilt on every analysis
    // cache hit): huge pages before the first touch, one pass from the source.
    std::vector<float> X;
    resize_large(X, anim.positions.size());
    float h_ref = authored_heading(root);
    for (int f = 0; f < F; ++f) {
        const RootPose& r = root[size_t(f)];
        // Turn by −(heading − h_ref): R_y(−d)(x, z) = (x cos d − z sin d, x sin d + z cos d).
        float d = r.heading - h_ref;
        float c = std::cos(d), s = std::sin(d);
        const float* src = anim.positions.data() + size_t(f) * n * 3;
        float* p = X.data() + size_t(f) * n * 3;
        for (int v = 0; v < n; ++v) {
            float x = src[size_t(v) * 3] - r.x, z = src[size_t(v) * 3 + 2] - r.z;
            p[size_t(v) * 3] = c * x - s * z;
            p[size_t(v) * 3 + 1] = src[size_t(v) * 3 + 1];
            p[size_t(v) * 3 + 2] = s * x + c * z;
        }
    }
    return X;
}

std::vector<float> in_place_positions(const MeshAnimation& anim) {
    return in_place_positions(anim, extract_root_motion(anim));
}

std::vector<float> root_advance(const std::vector<RootPose>& root) {
    const size_t F = root.size();
    std::vector<float> a(F, 0.0f);
    for (size_t f = 1; f < F; ++f) {
        float dx = root[f].x - root[f - 1].x, dz = root[f].z - root[f - 1].z;
        float h = 0.5f * (root[f].heading + root[f - 1].heading);
        // Heading h points along (cos h, −sin h) on the ground.
        a[f] = std::max(0.0f, dx * std::cos(h) - dz * std::sin(h));
    }
    if (F >= 3)
        a[0] = 0.5f * (a[1] + a[F - 1]);
    else if (F == 2)
        a[0] = a[1];
    return a;
}

RootMotion root_motion_from_track(const MeshAnimation& anim, std::vector<RootPose> track) {
    RootMotion m;
    m.track = std::move(track);
    m.in_place = in_place_positions(anim, m.track);
    m.heading = authored_heading(m.track);
    for (size_t f = 1; f < m.track.size(); ++f)
        m.top_speed = std::max(m.top_speed,
                               std::hypot(m.track[f].x - m.track[f - 1].x, m.track[f].z - m.track[f - 1].z) * anim.fps);
    m.advance = root_advance(m.track);
    return m;
}

RootMotion compute_root_motion(const MeshAnimation& anim) {
    return root_motion_from_track(anim, extract_root_motion(anim));
}

}  // namespace synth
