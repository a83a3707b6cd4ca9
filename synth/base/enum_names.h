// Pipeline role: shared by every stage that prints or parses an enum's value.
// An enum's names as one table indexed by the enumerator, instead of a switch per direction.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace synth {

/// Each table sits beside its to_string with
///   static_assert(NAMES.size() == enum_count(E::last_enumerator));
/// so a table that misses a name, or names one too many, does not compile. C++20
/// cannot count an enum's enumerators, so one added after the last must also
/// replace it in that assert.
template <typename E>
constexpr std::size_t enum_count(E last) {
    return static_cast<std::size_t>(last) + 1;
}

/// The entry of `e` (its name, or another string per enumerator, e.g. a colour)
/// in `table`, indexed by E's values 0..N-1; `fallback` for a value past its end,
/// which only a cast from an unchecked number makes.
template <typename E, std::size_t N>
constexpr const char* enum_entry(const std::array<const char*, N>& table, E e, const char* fallback = "?") {
    const auto i = static_cast<std::size_t>(e);
    return i < N ? table[i] : fallback;
}

/// The names as a list of strings, in enumerator order (what a parser offers as choices).
template <std::size_t N>
std::vector<std::string> enum_choices(const std::array<const char*, N>& names) {
    return {names.begin(), names.end()};
}

}  // namespace synth
