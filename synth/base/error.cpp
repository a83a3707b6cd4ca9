#include "base/error.h"

#include <cstdio>
#include <new>

namespace synth {

std::string FileLoc::str() const {
    std::string s = file;
    if (line > 0) {
        s.push_back(':');
        s.append(std::to_string(line));
        if (col > 0) {
            s.push_back(':');
            s.append(std::to_string(col));
        }
    }
    return s;
}

std::string Error::describe() const {
    if (m_loc.file.empty()) return what();
    return m_loc.str() + ": " + what();
}

int run_reporting_errors(const std::function<int()>& body) {
    try {
        return body();
    } catch (const Error& e) {
        std::fprintf(stderr, "error: %s\n", e.describe().c_str());
        return static_cast<int>(e.code());
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "error: out of memory\n");
        return static_cast<int>(Exit::internal);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: internal: %s\n", e.what());
        return static_cast<int>(Exit::internal);
    }
}

}  // namespace synth
