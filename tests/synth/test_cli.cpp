// backlot-synth as users run it: JSON on stdout, logs on stderr.
#include <nlohmann/json.hpp>

#include "io/mesh_anim.h"
#include "test_util.h"

using bltest::run_synth;

TEST(Cli, InfoJsonHasTheContractFields) {
    bltest::TempDir dir;
    synth::MeshAnimation a;
    a.num_vertices = 3;
    a.num_frames = 2;
    a.triangles = {{0, 1, 2}};
    a.positions = {0, 0, 0, 1, 0, 0, 0, 2, 0, /* frame 1 */ 0, 0, -1, 1, 0, 0, 0, 2, 3};
    a.metadata = {{0.5f, 0, 0}, {0, 0, 1}};
    synth::write_obj_pc2((dir / "tri").string(), a);
    auto r = run_synth("info --json " + (dir / "tri.obj").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["vertices"], 3);
    EXPECT_EQ(j["triangles"], 1);
    EXPECT_EQ(j["frames"], 2);
    EXPECT_EQ(j["fps"], 24.0);
    EXPECT_EQ(j["metadata"], true);
    EXPECT_EQ(j["bounds"], nlohmann::json::parse("[[0,0,-1],[1,2,3]]"));
    // Human form names the counts too.
    auto h = run_synth("info " + (dir / "tri.obj").string());
    EXPECT_NE(h.out.find("vertices   3"), std::string::npos) << h.out;
}

TEST(Cli, FpsOverrideAppliesToPointCaches) {
    bltest::TempDir dir;
    synth::MeshAnimation a;
    a.num_vertices = 3;
    a.num_frames = 1;
    a.triangles = {{0, 1, 2}};
    a.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    synth::write_obj_pc2((dir / "t").string(), a);
    auto r = run_synth("info --json --fps 30 " + (dir / "t.obj").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["fps"], 30.0);
}

TEST(Cli, InfoAndAnalyzeTakeBuiltInSamples) {
    using bltest::RunResult;
    RunResult r = run_synth("info sample:flag --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("\"vertices\":115"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\"frames\":300"), std::string::npos) << r.out;
    RunResult q = run_synth("info 'sample:bamboo?vertices=800&frames=12' --json");
    ASSERT_EQ(q.exit_code, 0) << q.err;
    EXPECT_NE(q.out.find("\"frames\":12"), std::string::npos) << q.out;
    RunResult bad = run_synth("info sample:flagg");
    EXPECT_EQ(bad.exit_code, 64);
    EXPECT_NE(bad.err.find("did you mean \"sample:flag\""), std::string::npos) << bad.err;
}
