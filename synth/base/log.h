// Diagnostics go to stderr so that --json output on stdout stays clean.
#pragma once

#include <string>

#include "base/error.h"

namespace synth {

enum class LogLevel { quiet = 0, warn = 1, info = 2, debug = 3 };

void set_log_level(LogLevel level);
LogLevel log_level();

/// Write "warning: msg" to stderr (unless quiet). Thread-safe; one line per call.
void log_warn(const std::string& msg);
/// Write "msg" to stderr at info level or above.
void log_info(const std::string& msg);
void log_debug(const std::string& msg);

template <typename... Args>
void warn(Args&&... args) {
    if (log_level() >= LogLevel::warn) log_warn(str_cat(std::forward<Args>(args)...));
}
template <typename... Args>
void info(Args&&... args) {
    if (log_level() >= LogLevel::info) log_info(str_cat(std::forward<Args>(args)...));
}

}  // namespace synth
