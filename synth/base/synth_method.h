// The synthesis methods the paper compares (§7), as one enum for the scene
// file, the synthesis options, the plan, the template bank and the renderer.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "base/enum_names.h"

namespace synth {

/// layered: per-group motion graphs (the paper's method); traditional: one
/// whole-mesh graph; naive: the source looped. The values are stored in plans.
enum class SynthMethod : uint8_t { layered = 0, traditional = 1, naive = 2 };
/// The methods' names (scene files, command lines, reports), by value.
inline constexpr std::array SYNTH_METHOD_NAMES = {"layered", "traditional", "naive"};
static_assert(SYNTH_METHOD_NAMES.size() == enum_count(SynthMethod::naive));

/// "layered", "traditional" or "naive".
const char* to_string(SynthMethod m);
/// The method called `name`; none for any other name.
std::optional<SynthMethod> method_named(const std::string& name);

/// The value of the command lines' `--method NAME` (backlot-synth's run, export
/// and export-scene, backlot-render's scene mode): none for an empty NAME (the
/// scene's method); any name but layered, traditional or naive fails (Exit::usage).
std::optional<SynthMethod> method_option(const std::string& name);

}  // namespace synth
