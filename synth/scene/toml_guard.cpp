#include "scene/toml_guard.h"

#include <vector>

#include "base/error.h"

namespace synth {

TomlScanProblem prescan_toml(std::string_view text) {
    int line = 1, col = 0;
    std::vector<char> stack;  // open '[' and '{' (a table header counts as '[')
    // Whether the parser expects a key here: at the start of a line outside any
    // bracket, inside a table header, or after '{' / ',' within an inline table.
    bool key_context = true;
    int segments = 1;
    auto problem = [&](std::string msg) { return TomlScanProblem{line, col, std::move(msg)}; };
    for (size_t i = 0; i < text.size(); ++i) {
        char c = text[i];
        ++col;
        if (c == '\n') {
            ++line, col = 0;
            if (stack.empty()) key_context = true, segments = 1;
            continue;
        }
        if (c == '#') {  // comment to the end of the line
            while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
            continue;
        }
        if (c == '"' || c == '\'') {
            // Skip a (possibly multi-line) string, counting lines.
            const bool triple = text.substr(i, 3) == std::string_view(c == '"' ? "\"\"\"" : "'''");
            size_t j = i + (triple ? 3 : 1);
            for (; j < text.size(); ++j) {
                if (text[j] == '\n')
                    ++line, col = 0;
                else
                    ++col;
                if (c == '"' && text[j] == '\\') {
                    ++j;
                    if (j < text.size() && text[j] == '\n') ++line, col = 0;
                    continue;
                }
                if (text[j] == c && (!triple || text.substr(j, 3) == std::string_view(c == '"' ? "\"\"\"" : "'''"))) {
                    if (triple) j += 2;
                    break;
                }
                if (!triple && text[j] == '\n') break;  // unterminated: toml++ reports it
            }
            i = j;
            continue;
        }
        if (c == '[' || c == '{') {
            if (int(stack.size()) >= MAX_TOML_NESTING)
                return problem(str_cat("more than ", MAX_TOML_NESTING, " nested arrays or tables"));
            // "[" at a line start is a table header, whose name is a key.
            const bool header = c == '[' && stack.empty() && key_context;
            stack.push_back(c);
            key_context = header || c == '{' || (key_context && c == '[' && stack.size() == 2 && stack[0] == '[');
            segments = 1;
            continue;
        }
        if (c == ']' || c == '}') {
            if (!stack.empty()) stack.pop_back();
            key_context = !stack.empty() && stack.back() == '{' ? false : stack.empty() ? false : key_context;
            continue;
        }
        if (c == '=') {
            key_context = false;
            continue;
        }
        if (c == ',') {
            if (!stack.empty() && stack.back() == '{') key_context = true, segments = 1;
            continue;
        }
        if (c == '.' && key_context && ++segments > MAX_TOML_KEY_SEGMENTS)
            return problem(str_cat("a dotted key of more than ", MAX_TOML_KEY_SEGMENTS, " parts"));
    }
    return {};
}

}  // namespace synth
