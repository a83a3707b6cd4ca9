// The synthesis methods the paper compares (§7), as one enum for the scene
// file, the synthesis options, the plan, the template bank and the renderer.
#pragma once

#include <cstdint>

namespace synth {

/// layered: per-group motion graphs (the paper's method); traditional: one
/// whole-mesh graph; naive: the source looped. The values are stored in plans.
enum class SynthMethod : uint8_t { layered = 0, traditional = 1, naive = 2 };

}  // namespace synth
