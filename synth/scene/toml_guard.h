// A linear pre-scan of scene-file text before toml++ sees it: toml++ recurses
// per dotted-key segment and per nesting level, so a hostile file of 100 KB
// (a 50,000-segment key) overflowed the stack. Real scene files are nowhere
// near these limits.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace synth {

inline constexpr size_t MAX_SCENE_FILE_BYTES = size_t(16) << 20;  ///< 16 MiB
inline constexpr int MAX_TOML_KEY_SEGMENTS = 64;                  ///< a.b.c... in one key
inline constexpr int MAX_TOML_NESTING = 64;                       ///< [ and { inside each other

struct TomlScanProblem {
    int line = 0, col = 0;  ///< 1-based; line 0 = no problem
    std::string message;
};

/// The first place where `text` exceeds a limit above, or line 0 when none does.
TomlScanProblem prescan_toml(std::string_view text);

}  // namespace synth
