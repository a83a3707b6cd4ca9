// Field-by-field little-endian binary files (playback plans, analysis caches,
// render files): a writer that appends plain values, vectors and strings, and a
// reader that checks every read against the bytes left. put(...) and get(...)
// take a row of fields, so a writer and its reader list each field once.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "base/error.h"
#include "base/hash.h"

namespace synth {

static_assert(sizeof(int) == 4, "put and get write an int as the files' int32");

namespace detail {
template <typename T>
struct IsVector : std::false_type {};
template <typename T, typename A>
struct IsVector<std::vector<T, A>> : std::true_type {};

// One field of put/get: bools as one byte, strings and vectors with their
// uint64 count (a vector of strings item by item), other plain values as they
// are. Enums are cast by the caller, which fixes their width and checks their range.
template <typename W, typename T>
void put_field(W& w, const T& v) {
    static_assert(!std::is_enum_v<T>, "cast an enum to the width the file gives it");
    if constexpr (std::is_same_v<T, bool>) {
        w.pod(uint8_t(v));
    } else if constexpr (std::is_same_v<T, std::string>) {
        w.str(v);
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
        w.pod(uint64_t(v.size()));
        for (const std::string& x : v) w.str(x);
    } else if constexpr (IsVector<T>::value) {
        w.vec(v);
    } else {
        w.pod(v);
    }
}
template <typename R, typename T>
void get_field(R& r, T& v) {
    static_assert(!std::is_enum_v<T>, "read an enum's width and check its range");
    if constexpr (std::is_same_v<T, bool>) {
        v = r.template pod<uint8_t>() != 0;
    } else if constexpr (std::is_same_v<T, std::string>) {
        v = r.str();
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
        // Grown as read: a corrupt count runs out of bytes (8 a string at least) first.
        const uint64_t n = r.template pod<uint64_t>();
        v.clear();
        for (uint64_t i = 0; i < n; ++i) v.push_back(r.str());
    } else if constexpr (IsVector<T>::value) {
        v = r.template vec<typename T::value_type>();
    } else {
        v = r.template pod<T>();
    }
}
}  // namespace detail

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
    /// LEB128: 7 bits a byte, low first; small counts and frame numbers take one or two bytes.
    void varint(uint64_t v) {
        for (; v >= 0x80; v >>= 7) m_out += char(uint8_t(v) | 0x80);
        m_out += char(uint8_t(v));
    }
    /// Each field in turn (detail::put_field).
    template <typename... T>
    void put(const T&... v) {
        (detail::put_field(*this, v), ...);
    }
    /// The fields that `fields(x, f)` passes to f, as put writes them: one list
    /// of a record's fields for its writer and its reader (get_fields).
    template <typename T, typename Fields>
    void put_fields(const T& x, const Fields& fields) {
        fields(x, [this](const auto&... v) { this->put(v...); });
    }
    /// uint64 count, then each item by `each` (vectors of structs).
    template <typename T, typename F>
    void list(const std::vector<T>& v, F&& each) {
        pod(uint64_t(v.size()));
        for (const T& x : v) each(x);
    }
    /// 8 magic bytes and a uint32 version: how the plan and the render files open.
    void header(const char magic[8], uint32_t version) {
        raw(magic, 8);
        pod(version);
    }
    /// The bytes with their hash_bytes appended (read by CheckedReader::open).
    std::string finish_checked() {
        pod(hash_bytes(m_out.data(), m_out.size()));
        return std::move(m_out);
    }
    std::string& bytes() { return m_out; }

private:
    std::string m_out;
};

/// Thrown by BinaryReader on a read past the end; callers turn it into their
/// own error (a corrupt plan, a cache to rebuild).
struct BinaryTruncated : std::runtime_error {
    BinaryTruncated() : std::runtime_error("truncated") {}
};

/// What BinaryReader and CheckedReader share, over R's pod, vec and str.
template <typename R>
class FieldReader {
public:
    /// Each field in turn, as BinaryWriter::put wrote them.
    template <typename... T>
    void get(T&... v) {
        (detail::get_field(self(), v), ...);
    }
    /// The fields that `fields(x, f)` passes to f (BinaryWriter::put_fields).
    template <typename T, typename Fields>
    void get_fields(T& x, const Fields& fields) {
        fields(x, [this](auto&... v) { this->get(v...); });
    }
    /// A uint64 count of at most `max` items (else R::count_error(what)), each
    /// read by `each(item)`; grown as read, so that a corrupt count fails on
    /// the bytes it lacks before it allocates for them.
    template <typename T, typename F>
    void list(std::vector<T>& v, uint64_t max, const char* what, F&& each) {
        const uint64_t n = self().template pod<uint64_t>();
        if (n > max) self().count_error(what);
        v.clear();
        for (uint64_t i = 0; i < n; ++i) {
            T x;
            each(x);
            v.push_back(std::move(x));
        }
    }
    template <typename T, typename F>
    void list(std::vector<T>& v, uint64_t max, F&& each) {
        list(v, max, "count", each);
    }

private:
    R& self() { return static_cast<R&>(*this); }
};

class BinaryReader : public FieldReader<BinaryReader> {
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
    [[noreturn]] void count_error(const char*) const { throw BinaryTruncated(); }
    /// BinaryWriter::varint; false where it runs past 10 bytes or 64 bits.
    bool varint(uint64_t& v) {
        v = 0;
        for (int shift = 0; shift < 64; shift += 7) {
            const uint8_t b = pod<uint8_t>();
            if (shift == 63 && b > 1) return false;
            v |= uint64_t(b & 0x7f) << shift;
            if (!(b & 0x80)) return true;
        }
        return false;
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
struct CheckedReader : FieldReader<CheckedReader> {
    BinaryReader in;
    const std::string& name;  ///< the file (or buffer) read, for the message
    const char* kind;         ///< what it holds: "plan", "template bank"

    /// A file written as header(magic, version), the fields, finish_checked():
    /// checks the magic, the trailing checksum and the version, and returns a
    /// reader over the fields (the checksum left out).
    static CheckedReader open(const std::string& bytes, const std::string& name, const char* kind, const char magic[8],
                              uint32_t version) {
        if (bytes.size() < 8 + 4 + 8 || std::memcmp(bytes.data(), magic, 8) != 0)
            fail(Exit::data, FileLoc{name}, "not a Backlot ", kind);
        uint64_t sum;
        std::memcpy(&sum, bytes.data() + bytes.size() - 8, 8);
        if (sum != hash_bytes(bytes.data(), bytes.size() - 8))
            fail(Exit::data, FileLoc{name}, "corrupt ", kind, ": checksum mismatch");
        CheckedReader r{{}, BinaryReader(bytes.data(), bytes.size() - 8), name, kind};
        r.in.skip(8);
        const uint32_t v = r.pod<uint32_t>();
        if (v != version)
            fail(Exit::data, FileLoc{name}, kind, " version ", v, " (this build reads ", version,
                 "): rerun backlot-synth run");
        return r;
    }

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
    [[noreturn]] void count_error(const char* what) const { bad(what); }
    /// A varint of at most `max`, else bad(what).
    uint64_t varint(uint64_t max, const char* what) {
        uint64_t v = 0;
        bool ok = false;
        try {
            ok = in.varint(v);
        } catch (const BinaryTruncated&) {
            bad("truncated");
        }
        if (!ok || v > max) bad(what);
        return v;
    }
    /// Trailing bytes are a corrupt file.
    void finish() const {
        if (!in.done()) bad("trailing bytes");
    }
};

}  // namespace synth
