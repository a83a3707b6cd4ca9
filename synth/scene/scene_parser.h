// Reading and validating scene files (TOML, version 1). Every problem of a file
// is collected in one pass (unknown keys with a did-you-mean, wrong types,
// out-of-range values, dangling template names, TOML syntax errors), each with
// its file:line:col, so that a user fixes them all in one round.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "base/error.h"
#include "scene/scene_desc.h"

namespace synth {

struct Diagnostic {
    enum class Severity { error, warning };
    Severity severity = Severity::error;
    FileLoc loc;
    std::string message;

    /// "file:line:col: error: message" (compiler style).
    std::string str() const;
};

struct SceneParseResult {
    SceneDesc scene;  ///< meaningful only when ok()
    std::vector<Diagnostic> diagnostics;

    bool ok() const;
    int error_count() const;
};

/// Parse and validate a scene file; never throws for bad content (only
/// Exit::no_input when the file cannot be read).
/// @param[in] path  scene file; FileLocs name it as given
SceneParseResult parse_scene_file(const std::filesystem::path& path);

/// Same, from text. `file` names it in diagnostics; relative source paths
/// resolve against `folder`.
SceneParseResult parse_scene_string(std::string_view text, const std::string& file,
                                    const std::filesystem::path& folder);

/// parse_scene_file, then: warnings go to the log; any error throws one
/// synth::Error (Exit::data) located at the first error whose message carries
/// every further error as an extra line "error: file:line:col: message", so
/// that main's "error: " + describe() prints one line per problem.
SceneDesc load_scene(const std::filesystem::path& path);

/// The same conversion for an existing result (throws when !result.ok()).
SceneDesc take_scene_or_throw(SceneParseResult&& result);

/// Levenshtein distance (for did-you-mean suggestions).
int edit_distance(std::string_view a, std::string_view b);

/// The candidate closest to `word` when it is close enough to be a likely typo
/// (distance <= max(1, |word| / 3)), else "".
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);

/// Parse a "sample:NAME[?vertices=N&frames=F&seed=S]" or path source string.
/// On a bad string, fills `error` and returns a partly filled ref.
SourceRef parse_source_ref(const std::string& text, const std::filesystem::path& folder, std::string& error);

}  // namespace synth
