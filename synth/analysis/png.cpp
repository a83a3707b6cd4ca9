#include "analysis/png.h"

#include <zlib.h>

#include <array>
#include <cstdlib>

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
    // Raw scanlines, each with the "up" filter: pictures are mostly smooth
    // vertically, so the residues compress well under deflate.
    const size_t row = size_t(img.width) * 3;
    std::vector<uint8_t> raw((row + 1) * size_t(img.height));
    for (int y = 0; y < img.height; ++y) {
        uint8_t* out = raw.data() + size_t(y) * (row + 1);
        const uint8_t* cur = img.at(0, y);
        out[0] = 2;
        for (size_t i = 0; i < row; ++i) out[1 + i] = uint8_t(cur[i] - (y > 0 ? cur[i - row] : 0));
    }
    uLongf zsize = compressBound(uLong(raw.size()));
    std::string z(zsize, '\0');
    int rc = compress2(reinterpret_cast<Bytef*>(z.data()), &zsize, raw.data(), uLong(raw.size()), 6);
    BL_CHECK(rc == Z_OK);
    z.resize(zsize);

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

namespace {

uint32_t be32_at(const std::string& s, size_t at) {
    return uint32_t(uint8_t(s[at])) << 24 | uint32_t(uint8_t(s[at + 1])) << 16 | uint32_t(uint8_t(s[at + 2])) << 8 |
           uint32_t(uint8_t(s[at + 3]));
}

int paeth(int a, int b, int c) {
    int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
    return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

}  // namespace

RgbImage decode_png(const std::string& bytes, const std::string& name) {
    auto bad = [&](const std::string& what) -> RgbImage { fail(Exit::data, FileLoc{name}, "not a readable PNG: ", what); };
    if (bytes.size() < 8 || bytes.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) != 0) return bad("bad signature");
    size_t at = 8;
    uint32_t width = 0, height = 0;
    int channels = 0;
    std::string idat;
    bool ended = false;
    while (!ended) {
        if (at + 12 > bytes.size()) return bad("truncated chunk");
        uint32_t n = be32_at(bytes, at);
        if (n > bytes.size() - at - 12) return bad("truncated chunk");
        std::string type = bytes.substr(at + 4, 4);
        uint32_t crc = be32_at(bytes, at + 8 + n);
        if (crc != crc32(reinterpret_cast<const uint8_t*>(bytes.data() + at + 4), n + 4))
            return bad("CRC mismatch in " + type);
        const char* d = bytes.data() + at + 8;
        if (type == "IHDR") {
            if (n != 13) return bad("IHDR size");
            width = be32_at(bytes, at + 8);
            height = be32_at(bytes, at + 12);
            int depth = uint8_t(d[8]), color = uint8_t(d[9]), interlace = uint8_t(d[12]);
            channels = color == 0 ? 1 : color == 2 ? 3 : color == 4 ? 2 : color == 6 ? 4 : 0;
            if (depth != 8 || channels == 0) return bad("only 8-bit grey, grey+alpha, RGB and RGBA are read");
            if (interlace != 0) return bad("interlaced images are not read");
            if (width == 0 || height == 0 || uint64_t(width) * height > (uint64_t(1) << 28))
                return bad("image size out of range");
        } else if (type == "IDAT") {
            idat.append(d, n);
        } else if (type == "IEND") {
            ended = true;
        }
        at += 12 + n;
    }
    if (channels == 0) return bad("no IHDR");
    const size_t row = size_t(width) * size_t(channels);
    std::vector<uint8_t> raw((row + 1) * height);
    uLongf raw_size = uLongf(raw.size());
    if (uncompress(raw.data(), &raw_size, reinterpret_cast<const Bytef*>(idat.data()), uLong(idat.size())) != Z_OK ||
        raw_size != raw.size())
        return bad("corrupt image data");
    RgbImage img{int(width), int(height)};
    std::vector<uint8_t> prev(row, 0), cur(row);
    for (uint32_t y = 0; y < height; ++y) {
        const uint8_t* in = raw.data() + size_t(y) * (row + 1);
        int filter = in[0];
        for (size_t i = 0; i < row; ++i) {
            int a = i >= size_t(channels) ? cur[i - size_t(channels)] : 0, b = prev[i],
                c = i >= size_t(channels) ? prev[i - size_t(channels)] : 0;
            int pred = filter == 0 ? 0 : filter == 1 ? a : filter == 2 ? b : filter == 3 ? (a + b) / 2
                       : filter == 4 ? paeth(a, b, c) : -1;
            if (pred < 0) return bad("unknown row filter");
            cur[i] = uint8_t(in[1 + i] + pred);
        }
        for (uint32_t x = 0; x < width; ++x) {
            const uint8_t* px = cur.data() + size_t(x) * size_t(channels);
            uint8_t* o = img.at(int(x), int(y));
            if (channels <= 2) o[0] = o[1] = o[2] = px[0];
            else o[0] = px[0], o[1] = px[1], o[2] = px[2];
        }
        std::swap(prev, cur);
    }
    return img;
}

RgbImage read_png(const std::filesystem::path& path) {
    std::vector<uint8_t> b = read_file_bytes(path, uint64_t(1) << 30);
    return decode_png(std::string(b.begin(), b.end()), path.string());
}

void write_png(const std::filesystem::path& path, const RgbImage& image) {
    write_file_atomic(path, encode_png(image));
}

}  // namespace synth
