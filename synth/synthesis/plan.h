// The playback plan: for every instance and group, the pieces of source frames
// with the transitions and blends between them. Its size grows with instances
// × transitions (dynamic instances add their root path), never with vertices.
// plan.h gathers its three parts: the format and IO, the evaluator, the metrics.
#pragma once

#include "synthesis/plan_evaluator.h"
#include "synthesis/plan_format.h"
#include "synthesis/plan_metrics.h"
