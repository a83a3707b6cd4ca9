#include "io/name_pattern.h"

#include <cctype>

namespace synth {
namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_separator(char c) { return c == '.' || c == '_' || c == '-'; }
bool iequals(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
            return false;
    return true;
}

/// Start of a frame token ending right before `end` ("%0Nd", "#+", or digits
/// when `digits_ok`), or npos.
size_t token_start(std::string_view s, size_t end, bool digits_ok) {
    if (end == 0) return std::string_view::npos;
    if (s[end - 1] == 'd') {
        size_t i = end - 1;
        while (i > 0 && is_digit(s[i - 1])) --i;
        if (i > 0 && s[i - 1] == '%') return i - 1;
    }
    if (s[end - 1] == '#') {
        size_t i = end - 1;
        while (i > 0 && s[i - 1] == '#') --i;
        return i;
    }
    if (digits_ok && is_digit(s[end - 1])) {
        size_t i = end - 1;
        while (i > 0 && is_digit(s[i - 1])) --i;
        return i;
    }
    return std::string_view::npos;
}

}  // namespace

std::optional<NumberedName> split_numbered_obj(std::string_view name) {
    if (name.size() < 5 || !iequals(name.substr(name.size() - 4), ".obj")) return std::nullopt;
    size_t end = name.size() - 4, begin = end;
    while (begin > 0 && is_digit(name[begin - 1])) --begin;
    if (begin == end) return std::nullopt;
    return NumberedName{std::string(name.substr(0, begin)), std::string(name.substr(begin, end - begin)),
                        std::string(name.substr(end))};
}

std::optional<PrintfName> split_printf(std::string_view name) {
    for (size_t pct = name.rfind('%'); pct != std::string_view::npos;
         pct = pct ? name.rfind('%', pct - 1) : std::string_view::npos) {
        size_t i = pct + 1;
        bool zero = i < name.size() && name[i] == '0';
        if (zero) ++i;
        size_t digits_begin = i;
        while (i < name.size() && is_digit(name[i])) ++i;
        if (i >= name.size() || name[i] != 'd') {
            if (pct == 0) break;
            continue;
        }
        PrintfName out;
        out.prefix = std::string(name.substr(0, pct));
        out.suffix = std::string(name.substr(i + 1));
        std::string_view digits = name.substr(digits_begin, i - digits_begin);
        size_t significant = digits.find_first_not_of('0');
        digits = significant == std::string_view::npos ? std::string_view() : digits.substr(significant);
        if (digits.size() > 2) {
            out.width_too_big = true;
        } else {
            int w = 0;
            for (char c : digits) w = w * 10 + (c - '0');
            out.width_too_big = w > MAX_FRAME_DIGITS;
            // "%3d" pads with spaces: not a file-name pattern matched exactly.
            out.width = zero ? w : 0;
        }
        return out;
    }
    return std::nullopt;
}

std::string strip_pattern_token(std::string_view stem) {
    size_t start = token_start(stem, stem.size(), false);
    if (start == std::string_view::npos) return std::string(stem);
    if (start > 0 && is_separator(stem[start - 1])) --start;
    return std::string(stem.substr(0, start));
}

std::string strip_frame_token(std::string_view name) {
    size_t dot = name.rfind('.');
    if (dot == std::string_view::npos || dot + 1 == name.size()) return std::string(name);
    for (size_t i = dot + 1; i < name.size(); ++i)
        if (!std::isalnum(static_cast<unsigned char>(name[i]))) return std::string(name);
    size_t start = token_start(name, dot, true);
    if (start == std::string_view::npos) return std::string(name);
    if (start > 0 && is_separator(name[start - 1])) --start;
    return std::string(name.substr(0, start));
}

}  // namespace synth
