// Field-by-field little-endian binary files (playback plans, analysis caches):
// a writer that appends plain values, vectors and strings, and a reader that
// checks every read against the bytes left.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "base/error.h"

namespace synth {

class BinaryWriter {
public:
    template <typename T>
    void pod(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        m_out.append(reinterpret_cast<const char*>(&v), sizeof(T));
    }
    /// uint64 count, then the items.
    template <typename T>
    void vec(const std::vector<T>& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        pod(uint64_t(v.size()));
        m_out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    }
    /// uint64 length, then the characters.
    void str(const std::string& s) {
        pod(uint64_t(s.size()));
        m_out += s;
    }
    void raw(const void* p, size_t n) { m_out.append(static_cast<const char*>(p), n); }
    std::string& bytes() { return m_out; }

private:
    std::string m_out;
};

/// Thrown by BinaryReader on a read past the end; callers turn it into their
/// own error (a corrupt plan, a cache to rebuild).
struct BinaryTruncated : std::runtime_error {
    BinaryTruncated() : std::runtime_error("truncated") {}
};

class BinaryReader {
public:
    BinaryReader(const char* p, size_t n) : m_p(p), m_n(n) {}
    template <typename T>
    T pod() {
        static_assert(std::is_trivially_copyable_v<T>);
        T v;
        take(&v, sizeof(T));
        return v;
    }
    template <typename T>
    std::vector<T> vec() {
        uint64_t n = pod<uint64_t>();
        if (n > remaining() / std::max<size_t>(1, sizeof(T))) throw BinaryTruncated();
        std::vector<T> v(static_cast<size_t>(n));
        take(v.data(), size_t(n) * sizeof(T));
        return v;
    }
    std::string str() {
        uint64_t n = pod<uint64_t>();
        if (n > remaining()) throw BinaryTruncated();
        std::string s(m_p + m_at, size_t(n));
        m_at += size_t(n);
        return s;
    }
    void skip(size_t n) {
        if (n > remaining()) throw BinaryTruncated();
        m_at += n;
    }
    size_t position() const { return m_at; }
    size_t remaining() const { return m_n - m_at; }
    bool done() const { return m_at == m_n; }

private:
    void take(void* dst, size_t bytes) {
        if (bytes > remaining()) throw BinaryTruncated();
        if (bytes) std::memcpy(dst, m_p + m_at, bytes);
        m_at += bytes;
    }
    const char* m_p;
    size_t m_n, m_at = 0;
};

/// A BinaryReader whose errors name the file and the byte offset: "corrupt
/// KIND: truncated at byte N" (Exit::data), for the plan and the render files.
struct CheckedReader {
    BinaryReader in;
    const std::string& name;  ///< the file (or buffer) read, for the message
    const char* kind;         ///< what it holds: "plan", "render file"

    [[noreturn]] void bad(const char* what) const {
        fail(Exit::data, FileLoc{name}, "corrupt ", kind, ": ", what, " at byte ", in.position());
    }
    template <typename T>
    T pod() {
        try {
            return in.pod<T>();
        } catch (const BinaryTruncated&) {
            bad("truncated");
        }
    }
    template <typename T>
    std::vector<T> vec() {
        try {
            return in.vec<T>();
        } catch (const BinaryTruncated&) {
            bad("array longer than the file");
        }
    }
    std::string str() {
        try {
            return in.str();
        } catch (const BinaryTruncated&) {
            bad("string longer than the file");
        }
    }
};

}  // namespace synth
