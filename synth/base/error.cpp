#include "base/error.h"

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

}  // namespace synth
