// Pipeline role: no stage of its own: the base every stage stands on (errors with exit
// codes, files, hashing, threads, seeds, binary IO).
// One exception type for every user-facing failure, carrying the exit code of
// the command-line contract and, where it applies, the place in the input.
#pragma once

#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace synth {

/// Exit codes of the command-line contract (sysexits.h values).
enum class Exit : int {
    ok = 0,
    usage = 64,        ///< bad command line
    data = 65,         ///< bad input data
    no_input = 66,     ///< missing input file
    internal = 70,     ///< a bug of ours
    cant_create = 73,  ///< cannot create an output file
    io = 74,           ///< read/write failure
};

/// A place in an input file. line/col are 1-based; 0 means "not applicable".
struct FileLoc {
    std::string file;
    int line = 0;
    int col = 0;

    /// "file", "file:line" or "file:line:col".
    std::string str() const;
};

/// Concatenate anything streamable: str_cat("frame ", 3, " of ", n).
template <typename... Args>
std::string str_cat(Args&&... args) {
    std::ostringstream out;
    (out << ... << std::forward<Args>(args));
    return out.str();
}

class Error : public std::runtime_error {
public:
    Error(Exit code, FileLoc loc, const std::string& message)
        : std::runtime_error(message), m_code(code), m_loc(std::move(loc)) {}
    Error(Exit code, const std::string& message) : Error(code, FileLoc{}, message) {}

    Exit code() const { return m_code; }
    const FileLoc& loc() const { return m_loc; }
    /// The one-line form main prints after "error: ": "file:line:col: message".
    std::string describe() const;

private:
    Exit m_code;
    FileLoc m_loc;
};

/// Throw an Error built from streamable parts.
template <typename... Args>
[[noreturn]] void fail(Exit code, const FileLoc& loc, Args&&... args) {
    throw Error(code, loc, str_cat(std::forward<Args>(args)...));
}

/// Run a command's body the way both executables do: a synth::Error prints
/// "error: file:line:col: message" and returns its exit code; anything else is
/// an internal error (70). Never lets an exception escape main.
int run_reporting_errors(const std::function<int()>& body);

/// Internal invariant check that stays in release builds (cheap checks only).
#define BL_CHECK(cond)                                                                      \
    do {                                                                                    \
        if (!(cond))                                                                        \
            ::synth::fail(::synth::Exit::internal, ::synth::FileLoc{__FILE__, __LINE__, 0}, \
                          "internal check failed: " #cond);                                 \
    } while (0)

#ifdef NDEBUG
#define BL_DCHECK(cond) ((void)0)
#else
#define BL_DCHECK(cond) BL_CHECK(cond)
#endif

}  // namespace synth
