#include "base/synth_method.h"

#include "base/error.h"

namespace synth {

std::optional<SynthMethod> method_option(const std::string& name) {
    if (name.empty()) return std::nullopt;
    if (name == "layered") return SynthMethod::layered;
    if (name == "traditional") return SynthMethod::traditional;
    if (name == "naive") return SynthMethod::naive;
    fail(Exit::usage, {}, "--method must be layered, traditional or naive, got \"", name, "\"");
}

}  // namespace synth
