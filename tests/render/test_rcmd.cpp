// backlot-render's benchmark/debug mode end to end: outputs and exit codes.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <fstream>

#include "test_util.h"

namespace {

std::string write_obj(const bltest::TempDir& tmp) {
    std::string path = (tmp / "scene.obj").string();
    std::ofstream f(path);
    f << "o left\nv -2 0 -1\nv -0.1 0 -1\nv -0.1 0 1\nv -2 0 1\nf 1 2 3 4\n"
      << "o right\nv 0.1 0 -1\nv 2 0 -1\nv 2 0 1\nv 0.1 0 1\nf 5 6 7 8\n";
    return path;
}

std::string render_cmd(const std::string& args) { return (bltest::bin_dir() / "backlot-render").string() + " " + args; }

}  // namespace

TEST(RenderCli, ObjToMultiChannelExr) {
    bltest::TempDir tmp;
    std::string obj = write_obj(tmp);
    std::string common = "--obj " + obj +
                         " --size 24 16 --spp 4 --max-path-length 2 --vp 0 4 0.01 --vi 0 0 0 --fov 50"
                         " --sun 0.3 -1 0.2 --threads 1 -q";
    auto r = bltest::run_command(render_cmd(common + " -o " + (tmp / "out.exr").string() + " --json"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("\"triangles\": 4"), std::string::npos) << r.out;
    auto in = OIIO::ImageInput::open((tmp / "out.exr").string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().width, 24);
    EXPECT_EQ(in->spec().height, 16);
    EXPECT_GE(in->spec().channelindex("CryptoInstance00.r"), 0);
}

TEST(RenderCli, ExitCodesFollowTheContract) {
    bltest::TempDir tmp;
    // Missing input: 66; broken OBJ: 65 naming the file, and no output left.
    // (Each run pays OIIO's dynamic-linking start-up, so keep them few.)
    auto r = bltest::run_command(render_cmd("--obj " + (tmp / "nope.obj").string() + " -o x.exr -q"));
    EXPECT_EQ(r.exit_code, 66) << r.err;
    std::ofstream(tmp / "bad.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
    r = bltest::run_command(render_cmd("--obj " + (tmp / "bad.obj").string() + " -o " + (tmp / "y.exr").string()));
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("bad.obj"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(tmp / "y.exr"));
}
