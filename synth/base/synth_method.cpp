#include "base/synth_method.h"

#include "base/enum_names.h"
#include "base/error.h"

namespace synth {

const char* to_string(SynthMethod m) { return enum_entry(SYNTH_METHOD_NAMES, m); }

std::optional<SynthMethod> method_named(const std::string& name) {
    for (size_t i = 0; i < SYNTH_METHOD_NAMES.size(); ++i)
        if (name == SYNTH_METHOD_NAMES[i]) return static_cast<SynthMethod>(i);
    return std::nullopt;
}

std::optional<SynthMethod> method_option(const std::string& name) {
    if (name.empty()) return std::nullopt;
    if (auto m = method_named(name)) return m;
    fail(Exit::usage, {}, "--method must be layered, traditional or naive, got \"", name, "\"");
}

}  // namespace synth
