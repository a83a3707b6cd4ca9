#include "pipeline/instance_xform.h"

#include <cmath>

namespace synth {

void instance_transform(const PreparedScene& scene, const PlanEvaluator& eval, int instance, float t, float m[12]) {
    instance_transform(scene.instances[size_t(instance)], eval, instance, t, m);
}

void instance_transform(const Instance& inst, const PlanEvaluator& eval, int instance, float t, float m[12]) {
    const float s = float(inst.scale);
    float c, sn, px, pz, py = 0.0f;
    if (inst.path_index >= 0) {
        // Path instances: scale × root pose (the evaluator's walk is scale-divided).
        float rx = 0, rz = 0, h = 0;
        eval.root_pose_at(instance, t, rx, rz, h);
        c = std::cos(h), sn = std::sin(h);
        px = s * rx, pz = s * rz;
    } else {
        c = float(std::cos(inst.yaw)), sn = float(std::sin(inst.yaw));
        px = float(inst.position[0]), py = float(inst.position[1]), pz = float(inst.position[2]);
    }
    const float r[12] = {c * s, 0, sn * s, px, 0, s, 0, py, -sn * s, 0, c * s, pz};
    for (int k = 0; k < 12; ++k) m[k] = r[k];
}

void instance_world_positions(const Instance& inst, const PlanEvaluator& eval, int instance, float t, float* xyz) {
    eval.evaluate(instance, t, xyz);
    const int n = eval.num_vertices(instance);
    const float s = float(inst.scale);
    if (inst.path_index >= 0) {
        // The evaluator already posed the walk at the (scale-divided) root path.
        for (int v = 0; v < n * 3; ++v) xyz[v] *= s;
        return;
    }
    const float c = float(std::cos(inst.yaw)), sn = float(std::sin(inst.yaw));
    const float px = float(inst.position[0]), py = float(inst.position[1]), pz = float(inst.position[2]);
    for (int v = 0; v < n; ++v) {
        float* p = xyz + size_t(v) * 3;
        float x = p[0] * s, y = p[1] * s, z = p[2] * s;
        p[0] = c * x + sn * z + px;
        p[1] = y + py;
        p[2] = -sn * x + c * z + pz;
    }
}

}  // namespace synth
