// Frame ranges, farm chunks and resume of the batch driver.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "base/error.h"
#include "batch/batch.h"
#include "render_fixtures.h"
#include "test_util.h"

using namespace render;

TEST(FrameRange, ParsesListsRangesAndSteps) {
    EXPECT_EQ(parse_frame_range("7"), (std::vector<int>{7}));
    EXPECT_EQ(parse_frame_range("1-4"), (std::vector<int>{1, 2, 3, 4}));
    EXPECT_EQ(parse_frame_range("1-9x4,3,2-3"), (std::vector<int>{1, 2, 3, 5, 9}));
    EXPECT_EQ(parse_frame_range("-2-0"), (std::vector<int>{-2, -1, 0}));
    for (const char* bad : {"", "a", "5-1", "1-3x0", "1,", "1-", "2x"}) {
        try {
            parse_frame_range(bad);
            ADD_FAILURE() << bad;
        } catch (const synth::Error& e) {
            EXPECT_EQ(e.code(), synth::Exit::usage) << bad;
        }
    }
}

TEST(FrameRange, ChunksCoverEveryFrameOnce) {
    std::vector<int> frames = parse_frame_range("1-103");
    for (int n : {1, 2, 7, 103, 150}) {
        std::multiset<int> seen;
        size_t smallest = frames.size(), largest = 0;
        for (int k = 1; k <= n; ++k) {
            auto c = chunk_frames(frames, k, n);
            smallest = std::min(smallest, c.size());
            largest = std::max(largest, c.size());
            seen.insert(c.begin(), c.end());
        }
        EXPECT_EQ(seen, std::multiset<int>(frames.begin(), frames.end())) << n;
        EXPECT_LE(largest - smallest, 1u) << n;
    }
    EXPECT_EQ(parse_chunk("3/8"), (std::pair<int, int>{3, 8}));
    EXPECT_THROW(parse_chunk("0/8"), synth::Error);
    EXPECT_THROW(parse_chunk("9/8"), synth::Error);
    EXPECT_THROW(parse_chunk("3"), synth::Error);
}

TEST(Batch, WritesFramesAndResumesOnlyMissingOnes) {
    bltest::TempDir tmp;
    RenderScene s = bltest::waving_scene();
    RenderSettings rs;
    rs.width = 16;
    rs.height = 12;
    rs.spp = 2;
    rs.max_path_length = 2;
    BatchOutput out;
    out.frames_dir = tmp / "frames";
    out.preview_dir = tmp / "preview";
    out.prefix = "waving";
    out.contact_sheet = tmp / "sheet.png";
    BatchResult r = render_batch(s, {1, 2, 3}, rs, out);
    EXPECT_EQ(r.rendered, (std::vector<int>{1, 2, 3}));
    for (int f : {1, 2, 3}) {
        EXPECT_TRUE(frame_is_complete(frame_exr_path(out, f), 16, 12));
        EXPECT_TRUE(std::filesystem::exists(frame_png_path(out, f)));
    }
    EXPECT_EQ(frame_exr_path(out, 2).filename(), "waving.0002.exr");
    EXPECT_TRUE(std::filesystem::exists(tmp / "sheet.png"));
    // Damage frame 2 (0 bytes) and frame 3 (junk): a resume renders exactly those.
    std::ofstream(frame_exr_path(out, 2), std::ios::trunc).close();
    std::ofstream(frame_exr_path(out, 3), std::ios::trunc) << "not an exr";
    EXPECT_FALSE(frame_is_complete(frame_exr_path(out, 2), 16, 12));
    EXPECT_FALSE(frame_is_complete(frame_exr_path(out, 3), 16, 12));
    EXPECT_FALSE(frame_is_complete(frame_exr_path(out, 1), 32, 12));  // other size = stale
    out.skip_existing = true;
    r = render_batch(s, {1, 2, 3, 4}, rs, out);
    EXPECT_EQ(r.skipped, (std::vector<int>{1}));
    EXPECT_EQ(r.rendered, (std::vector<int>{2, 3, 4}));
    for (int f : {1, 2, 3, 4}) EXPECT_TRUE(frame_is_complete(frame_exr_path(out, f), 16, 12));
}
