// The per-frame oracle of the constraint error (issue 12): at every output
// frame the source frame whose arrow best matches ĉ, smoothness ignored. No
// walk can do better, so it is the floor the methods' errors are measured
// against.
#include <algorithm>
#include <limits>

#include "synthesis/internal.h"
#include "synthesis/plan.h"

namespace synth {

float oracle_constraint_error(const std::vector<TemplateMotion>& templates,
                              const std::vector<InstanceRequest>& requests, const SynthesisOptions& options) {
    if (requests.empty()) return 0.0f;
    // Per template and group: the arrows of every source frame.
    std::vector<std::vector<std::vector<Vec3f>>> arrows(templates.size());
    for (size_t ti = 0; ti < templates.size(); ++ti)
        for (int g = 0; g < detail::group_count(templates[ti], options.method); ++g)
            arrows[ti].push_back(detail::group_metadata(
                templates[ti], detail::layer_for(templates[ti], options.method, g), options.speed_ref_mps));
    double sum = 0;
    for (const InstanceRequest& req : requests) {
        const TemplateMotion& tm = templates[size_t(req.template_index)];
        std::vector<Vec3f> target = detail::request_target(tm, req, options);
        double ci = 0;
        const auto& groups = arrows[size_t(req.template_index)];
        for (size_t g = 0; g < groups.size(); ++g) {
            float share = detail::group_share(tm, options.method, int(g));
            if (share <= 0.0f || groups[g].empty()) continue;
            double cg = 0;
            for (const Vec3f& c_hat : target) {
                float best = std::numeric_limits<float>::infinity();
                for (const Vec3f& c : groups[g]) best = std::min(best, detail::arrow_distance(c, c_hat));
                cg += best;
            }
            ci += share * cg / double(std::max<size_t>(1, target.size()));
        }
        sum += ci;
    }
    return float(sum / double(requests.size()));
}

}  // namespace synth
