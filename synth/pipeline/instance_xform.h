// An instance's local-to-world transform (placement x scale x yaw x root
// motion), the rigid part of instance_world_positions: applied to the
// evaluator's local positions without the root pose it gives the same points.
#pragma once

#include "pipeline/pipeline.h"

namespace synth {

/// 3 by 4 row-major: world = m[0..2]·p + m[3], m[4..6]·p + m[7], m[8..10]·p + m[11],
/// where p is the instance's local position from the evaluator's group_mixes
/// (without the root pose, which this transform carries) at output frame t.
void instance_transform(const PreparedScene& scene, const PlanEvaluator& eval, int instance, float t, float m[12]);
/// The same from the placement alone (a renderer reading OUT has no PreparedScene).
void instance_transform(const Instance& placement, const PlanEvaluator& eval, int instance, float t, float m[12]);

/// instance_world_positions (pipeline.h) from the placement alone.
void instance_world_positions(const Instance& placement, const PlanEvaluator& eval, int instance, float t, float* xyz);

}  // namespace synth
