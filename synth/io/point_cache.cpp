// PC2 (little-endian) and MDD (big-endian) point caches. Every size is checked
// in 64-bit against the real file size before anything is allocated.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>

#include "base/error.h"
#include "base/file_util.h"
#include "base/memory.h"
#include "io/mesh_anim.h"

namespace synth {
namespace {

constexpr uint64_t PC2_HEADER = 32;

template <typename T>
T load_le(const uint8_t* p) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
}
uint32_t load_be32(const uint8_t* p) {
    return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}
float load_be_float(const uint8_t* p) { return std::bit_cast<float>(load_be32(p)); }

std::vector<uint8_t> read_head(const std::filesystem::path& path, size_t n) {
    std::vector<uint8_t> head(n);
    std::ifstream f(path, std::ios::binary);
    f.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(n));
    head.resize(static_cast<size_t>(f.gcount()));
    return head;
}

void read_exact(const std::filesystem::path& path, uint64_t offset, void* dst, uint64_t bytes) {
    std::ifstream f(path, std::ios::binary);
    f.seekg(static_cast<std::streamoff>(offset));
    f.read(static_cast<char*>(dst), static_cast<std::streamsize>(bytes));
    if (!f || static_cast<uint64_t>(f.gcount()) != bytes)
        fail(Exit::io, {path.string()}, "short read at byte ", offset);
}

void check_finite(const std::filesystem::path& path, const std::vector<float>& pos, int points) {
    for (size_t i = 0; i < pos.size(); ++i)
        if (!std::isfinite(pos[i]))
            fail(Exit::data, {path.string()}, "non-finite coordinate at frame ", i / 3 / points, ", point ",
                 (i / 3) % points);
}

}  // namespace

PointCache read_pc2(const std::filesystem::path& path) {
    const std::string name = path.string();
    uint64_t size = file_size_checked(path);
    auto head = read_head(path, PC2_HEADER);
    reject_export_junk(path, head, "a PC2 point cache");
    if (size < PC2_HEADER) fail(Exit::data, {name}, "truncated PC2 header: ", size, " bytes, expected at least 32");
    if (std::memcmp(head.data(), "POINTCACHE2\0", 12) != 0)
        fail(Exit::data, {name}, "not a PC2 file: expected the signature \"POINTCACHE2\"");
    int32_t version = load_le<int32_t>(&head[12]);
    int32_t points = load_le<int32_t>(&head[16]);
    float start = load_le<float>(&head[20]);
    float rate = load_le<float>(&head[24]);
    int32_t samples = load_le<int32_t>(&head[28]);
    if (version != 1) fail(Exit::data, {name}, "unsupported PC2 version ", version, ", expected 1");
    if (points <= 0) fail(Exit::data, {name}, "PC2 header gives ", points, " points, expected > 0");
    if (samples <= 0) fail(Exit::data, {name}, "PC2 header gives ", samples, " samples, expected > 0");
    if (!std::isfinite(start) || !std::isfinite(rate))
        fail(Exit::data, {name}, "PC2 header has a non-finite start frame or sample rate");
    // 12 * points * samples can pass 2^64 (both up to 2^31): compare by
    // division first, so a wrapped product never matches the file size.
    if (uint64_t(points) > (size - PC2_HEADER) / 12 / uint64_t(samples))
        fail(Exit::data, {name}, "PC2 header promises ", points, " points x ", samples, " samples (",
             12.0 * double(points) * double(samples) + PC2_HEADER, " bytes) but the file has ", size,
             " bytes (truncated)");
    uint64_t expected = PC2_HEADER + uint64_t(12) * uint64_t(points) * uint64_t(samples);
    if (size != expected)
        fail(Exit::data, {name}, "PC2 header promises ", points, " points x ", samples, " samples (", expected,
             " bytes) but the file has ", size, " bytes", size < expected ? " (truncated)" : "");
    PointCache pc;
    pc.num_points = points;
    pc.num_frames = samples;
    pc.start_frame = start;
    pc.sample_rate = rate;
    resize_large(pc.positions, size_t(points) * samples * 3);
    read_exact(path, PC2_HEADER, pc.positions.data(), pc.positions.size() * sizeof(float));
    static_assert(std::endian::native == std::endian::little, "PC2 is read in place on little-endian hosts");
    check_finite(path, pc.positions, points);
    return pc;
}

PointCache read_mdd(const std::filesystem::path& path, int expected_points) {
    const std::string name = path.string();
    uint64_t size = file_size_checked(path);
    auto head = read_head(path, 8);
    reject_export_junk(path, head, "an MDD point cache");
    if (size < 8) fail(Exit::data, {name}, "truncated MDD header: ", size, " bytes, expected at least 8");
    int32_t frames = static_cast<int32_t>(load_be32(&head[0]));
    int32_t points = static_cast<int32_t>(load_be32(&head[4]));
    if (frames <= 0 || points <= 0)
        fail(Exit::data, {name}, "MDD header gives ", frames, " frames and ", points,
             " points, expected both > 0 (big-endian)");
    // As for PC2: rule out products past 2^64 before computing them.
    if (uint64_t(points) > (size - 8) / 12 / uint64_t(frames))
        fail(Exit::data, {name}, "MDD header promises ", frames, " frames x ", points, " points (",
             8 + 4.0 * double(frames) + 12.0 * double(points) * double(frames), " bytes) but the file has ", size,
             " bytes");
    uint64_t plain = 8 + 4 * uint64_t(frames) + 12 * uint64_t(points) * uint64_t(frames);
    uint64_t with_rest = plain + 12 * uint64_t(points);
    bool extra_rest = false;
    if (size == with_rest)
        extra_rest = true;
    else if (size != plain)
        fail(Exit::data, {name}, "MDD header promises ", frames, " frames x ", points, " points (", plain,
             " bytes, or ", with_rest, " with a rest frame) but the file has ", size, " bytes");
    if (expected_points > 0 && points != expected_points)
        fail(Exit::data, {name}, "MDD has ", points, " points but the rest mesh has ", expected_points, " vertices");
    std::vector<uint8_t> raw(size - 8);
    read_exact(path, 8, raw.data(), raw.size());
    PointCache pc;
    pc.num_points = points;
    pc.num_frames = frames;
    std::vector<float> times(frames);
    for (int f = 0; f < frames; ++f) times[f] = load_be_float(&raw[4 * size_t(f)]);
    // Frame rate from the median time step (seconds); 0 when times are not usable.
    if (frames > 1) {
        std::vector<float> dt;
        for (int f = 1; f < frames; ++f) dt.push_back(times[f] - times[f - 1]);
        std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
        float step = dt[dt.size() / 2];
        pc.sample_rate = (std::isfinite(step) && step > 1e-6f) ? 1.0f / step : 0.0f;
    } else {
        pc.sample_rate = 0.0f;
    }
    pc.start_frame = std::isfinite(times[0]) ? times[0] : 0.0f;
    size_t offset = 4 * size_t(frames) + (extra_rest ? 12 * size_t(points) : 0);
    pc.positions.resize(size_t(points) * frames * 3);
    for (size_t i = 0; i < pc.positions.size(); ++i) pc.positions[i] = load_be_float(&raw[offset + 4 * i]);
    check_finite(path, pc.positions, points);
    return pc;
}

void write_pc2(const std::filesystem::path& path, const MeshAnimation& anim) {
    std::string out(PC2_HEADER, '\0');
    std::memcpy(out.data(), "POINTCACHE2\0", 12);
    int32_t version = 1, points = anim.num_vertices, samples = anim.num_frames;
    float start = 0.0f, rate = 1.0f;
    std::memcpy(&out[12], &version, 4);
    std::memcpy(&out[16], &points, 4);
    std::memcpy(&out[20], &start, 4);
    std::memcpy(&out[24], &rate, 4);
    std::memcpy(&out[28], &samples, 4);
    out.append(reinterpret_cast<const char*>(anim.positions.data()), anim.positions.size() * sizeof(float));
    write_file_atomic(path, out);
}

}  // namespace synth
