// File-name patterns of numbered OBJ sequences, parsed by hand: names come from
// users (and from scene files), and std::regex recurses per character, so a
// long name overflowed the stack. Every function here is linear in the name.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace synth {

/// "frame_0012.obj" (".obj" in any case): prefix "frame_", digits "0012", suffix ".obj".
struct NumberedName {
    std::string prefix, digits, suffix;
};
std::optional<NumberedName> split_numbered_obj(std::string_view name);

/// A printf field "%d" / "%0Nd" in a name: what precedes and follows it, the
/// zero-padded width (0 = any, also for space-padded "%Nd") and the width as
/// written. Widths over `MAX_FRAME_DIGITS` are reported through `width_too_big`.
struct PrintfName {
    std::string prefix, suffix;
    int width = 0;
    bool width_too_big = false;
};
constexpr int MAX_FRAME_DIGITS = 9;
/// The last '%' that starts a field "%[0][digits]d" (as the greedy pattern did).
std::optional<PrintfName> split_printf(std::string_view name);

/// `stem` without a trailing frame token ("%03d", "####") and one separator
/// before it ("." "_" "-"): "x_%03d" -> "x".
std::string strip_pattern_token(std::string_view stem);

/// `name` without the frame token before its extension and the separator
/// before that token: "x_%03d.obj", "x.####.obj", "x_0001.obj" -> "x"; a name
/// without such a token comes back unchanged.
std::string strip_frame_token(std::string_view name);

}  // namespace synth
