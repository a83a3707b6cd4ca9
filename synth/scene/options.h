// The scene file's option keys of [synthesis], [render] and a template's
// `analysis` table, described once: name, type, default (the struct's own
// initializer), range and doc. The parser reads by these tables, and the
// reference tables (SCENE_FILE.md, the README) and `backlot-synth options` are
// printed from them.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "scene/scene_desc.h"

namespace synth {

/// The values a number may take: [lo, hi], either end open or unbounded.
struct OptionRange {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool lo_open = false, hi_open = false;
};

/// One key of a table whose struct is `Desc`. A key that is not a plain value
/// (a sub-table, a path, an enum) has no field: the parser reads it by hand,
/// and type_text/default_text describe it. An int field with `choices` is a
/// string key naming one of them (the field holds its index); an optional
/// number is left empty when the key is not written.
template <typename Desc>
struct OptionSpec {
    const char* key;
    std::variant<std::monostate, int Desc::*, int64_t Desc::*, double Desc::*, bool Desc::*,
                 std::optional<double> Desc::*>
        field;
    OptionRange range;
    const char* doc;
    const char* type_text = nullptr;     ///< without a field: the type as the docs say it
    const char* default_text = nullptr;  ///< overrides the printed default ("0.1 F", "1280 x 720")
    const char* range_text = nullptr;    ///< overrides the printed range
    std::vector<std::string> choices;    ///< an int field: the strings it may name (no "= {}": gcc 12 ICEs)
};

/// The keys of [synthesis], in the order the docs list them.
const std::vector<OptionSpec<SynthesisDesc>>& synthesis_option_specs();
/// The keys of [render], in the order the docs list them.
const std::vector<OptionSpec<RenderDesc>>& render_option_specs();
/// The keys of a [[template]]'s `analysis` table, in the order the docs list them.
const std::vector<OptionSpec<AnalysisDesc>>& analysis_option_specs();

/// The field's value as a number (booleans 0 or 1, a choice its index); NaN
/// without a field or for an empty optional.
template <typename Desc>
double option_value(const OptionSpec<Desc>& spec, const Desc& d) {
    return std::visit(
        [&](auto field) -> double {
            using F = decltype(field);
            if constexpr (std::is_same_v<F, std::monostate>)
                return std::numeric_limits<double>::quiet_NaN();
            else if constexpr (std::is_same_v<F, std::optional<double> Desc::*>)
                return (d.*field).value_or(std::numeric_limits<double>::quiet_NaN());
            else
                return double(d.*field);
        },
        spec.field);
}

/// "integer", "number", "boolean", "string" (choices) or the spec's type_text.
template <typename Desc>
std::string option_type(const OptionSpec<Desc>& spec);
/// The default as the docs print it: the struct's initializer, or default_text.
template <typename Desc>
std::string option_default(const OptionSpec<Desc>& spec);
/// "[0, 1]", "(0, 1000]", ">= 1", the choices, or range_text.
template <typename Desc>
std::string option_range(const OptionSpec<Desc>& spec);

/// The Markdown reference table of one section ("synthesis", "render" or "analysis"):
/// | key | type | default | range | meaning |. Throws Exit::usage for another section.
std::string options_markdown(const std::string& section);
/// Every section as plain text (one key per line) for `backlot-synth options`.
std::string options_text();

}  // namespace synth
