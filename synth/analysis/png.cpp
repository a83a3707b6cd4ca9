#include "analysis/png.h"

#include <array>

#include "base/error.h"
#include "base/file_util.h"

namespace synth {
namespace {

const std::array<uint32_t, 256>& crc_table() {
    static const std::array<uint32_t, 256> table = [] {
        std::array<uint32_t, 256> t{};
        for (uint32_t n = 0; n < 256; ++n) {
            uint32_t c = n;
            for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            t[n] = c;
        }
        return t;
    }();
    return table;
}

void put_be32(std::string& out, uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) out.push_back(char((v >> s) & 0xFF));
}

void put_chunk(std::string& out, const char type[4], const std::string& data) {
    put_be32(out, static_cast<uint32_t>(data.size()));
    std::string body(type, 4);
    body += data;
    out += body;
    put_be32(out, crc32(reinterpret_cast<const uint8_t*>(body.data()), body.size()));
}

}  // namespace

uint32_t crc32(const uint8_t* data, size_t size, uint32_t crc) {
    const auto& t = crc_table();
    crc = ~crc;
    for (size_t i = 0; i < size; ++i) crc = t[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
    return ~crc;
}

uint32_t adler32(const uint8_t* data, size_t size) {
    uint32_t a = 1, b = 0;
    for (size_t i = 0; i < size; ++i) {
        a = (a + data[i]) % 65521u;
        b = (b + a) % 65521u;
    }
    return (b << 16) | a;
}

std::string encode_png(const RgbImage& img) {
    BL_CHECK(img.width > 0 && img.height > 0 && img.rgb.size() == size_t(img.width) * img.height * 3);
    // Raw scanlines: a filter byte (0 = none) before each row.
    const size_t row = size_t(img.width) * 3;
    std::vector<uint8_t> raw;
    raw.reserve((row + 1) * img.height);
    for (int y = 0; y < img.height; ++y) {
        raw.push_back(0);
        raw.insert(raw.end(), img.at(0, y), img.at(0, y) + row);
    }
    // zlib stream: header (deflate, 32 K window, no preset dictionary, check bits),
    // stored blocks of at most 65535 bytes, Adler-32 of the raw data.
    std::string z;
    z.push_back(char(0x78));
    z.push_back(char(0x01));
    size_t pos = 0;
    do {
        size_t len = std::min<size_t>(65535, raw.size() - pos);
        bool last = pos + len == raw.size();
        z.push_back(char(last ? 1 : 0));  // BFINAL, BTYPE = 00 (stored)
        z.push_back(char(len & 0xFF));
        z.push_back(char(len >> 8));
        z.push_back(char(~len & 0xFF));
        z.push_back(char((~len >> 8) & 0xFF));
        z.append(reinterpret_cast<const char*>(raw.data() + pos), len);
        pos += len;
    } while (pos < raw.size());
    put_be32(z, adler32(raw.data(), raw.size()));

    std::string out("\x89PNG\r\n\x1a\n", 8);
    std::string ihdr;
    put_be32(ihdr, uint32_t(img.width));
    put_be32(ihdr, uint32_t(img.height));
    ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit, RGB, deflate, filter 0, no interlace
    put_chunk(out, "IHDR", ihdr);
    put_chunk(out, "IDAT", z);
    put_chunk(out, "IEND", "");
    return out;
}

void write_png(const std::filesystem::path& path, const RgbImage& image) {
    write_file_atomic(path, encode_png(image));
}

}  // namespace synth
