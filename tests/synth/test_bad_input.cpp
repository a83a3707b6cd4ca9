// The bad-input corpus (tests/data/bad, made by make_corpus.py): every case
// gets the contract's exit code and a one-line message naming the file (and
// line for text formats) and what was expected. Run through the real CLI.
#include "test_util.h"

using bltest::run_synth;
using bltest::test_data;

namespace {

struct BadCase {
    const char* name;    ///< test name
    const char* source;  ///< relative to tests/data/bad
    int exit_code;
    const char* message;  ///< must appear in stderr
};

const BadCase BAD_CASES[] = {
    {"Pc2TruncatedHeader", "pc2_truncated_header.obj", 65, "pc2_truncated_header.pc2: truncated PC2 header: 20 bytes"},
    {"Pc2OversizedHeader", "pc2_oversized_header.obj", 65, "promises 2147483647 points x 2147483647 samples"},
    {"Pc2TruncatedData", "pc2_truncated_data.obj", 65, "but the file has 120 bytes (truncated)"},
    {"Pc2BadSignature", "pc2_bad_signature.obj", 65, "expected the signature \"POINTCACHE2\""},
    {"Pc2NegativeCount", "pc2_negative_count.obj", 65, "gives -4 points, expected > 0"},
    {"Pc2PointMismatch", "pc2_point_mismatch.obj", 65,
     "cache has 3 points but the rest mesh pc2_point_mismatch.obj has 4 vertices"},
    {"Pc2Nan", "pc2_nan.obj", 65, "pc2_nan.pc2: non-finite coordinate at frame 0, point 2"},
    {"Pc2ExportJunk", "pc2_dummy.obj", 65, "placeholder left by a failed export"},
    {"Pc2OneByte", "pc2_one_byte.obj", 65, "truncated PC2 header: 1 bytes"},
    {"MddTruncated", "mdd_truncated.obj --cache BAD/mdd_truncated.mdd", 65,
     "mdd_truncated.mdd: MDD header promises 2 frames x 4 points"},
    {"MddOversized", "mdd_oversized.obj --cache BAD/mdd_oversized.mdd", 65,
     "promises 2147483647 frames x 2147483647 points"},
    {"MddPointMismatch", "mdd_point_mismatch.obj --cache BAD/mdd_point_mismatch.mdd", 65,
     "MDD has 3 points but the rest mesh has 4"},
    {"ObjNan", "obj_nan.obj", 65, "obj_nan.obj:2:3: a vertex coordinate is not finite"},
    {"ObjHugeValue", "obj_inf.obj", 65, "obj_inf.obj:3:5: a vertex coordinate \"1e39\" is out of range"},
    {"ObjBadNumber", "obj_bad_number.obj", 65, "obj_bad_number.obj:3:5: expected a vertex coordinate, found \"abc\""},
    {"ObjZeroIndex", "obj_zero_index.obj", 65, "obj_zero_index.obj:4:3: vertex index 0 is invalid"},
    {"ObjNegativeUnderflow", "obj_negative_underflow.obj", 65,
     "obj_negative_underflow.obj:4:9: relative vertex index -5 reaches before the first"},
    {"ObjIndexOutOfRange", "obj_index_out_of_range.obj", 65,
     "obj_index_out_of_range.obj:4:7: vertex index 9 is out of range (3 defined so far)"},
    {"ObjTwoVertexFace", "obj_two_vertex_face.obj", 65,
     "obj_two_vertex_face.obj:3:1: a face needs at least 3 vertices, found 2"},
    {"ObjNoVertices", "obj_no_vertices.obj", 65, "OBJ file has no vertices"},
    {"ObjExportJunk", "obj_dummy.obj", 65,
     "obj_dummy.obj: not an OBJ file: the file is a placeholder left by a failed export"},
    {"ObjBinary", "obj_binary.obj", 65, "not an OBJ file: it contains binary data"},
    {"ObjBadUvIndex", "obj_bad_uv_index.obj", 65,
     "obj_bad_uv_index.obj:5:7: texture coordinate index 2 is out of range"},
    {"SequenceGap", "seq_gap", 65, "gap in the numbered sequence: frame 2"},
    {"SequenceVertexMismatch", "seq_vertex_mismatch", 65, "frame_01.obj: has 5 vertices but frame_00.obj has 4"},
    {"SequenceFaceMismatch", "seq_face_mismatch", 65, "frame_01.obj: face list differs from frame_00.obj"},
    {"MetadataTooLong", "meta_too_long.obj", 65, "meta_too_long.meta.csv:3: arrow length 2 exceeds 1"},
    {"MetadataBadField", "meta_bad_field.obj", 65,
     "meta_bad_field.meta.csv:2:5: expected 4 numbers \"frame,x,y,z\", found \"zz\""},
    {"MetadataFrameOutOfRange", "meta_frame_range.obj", 65,
     "meta_frame_range.meta.csv:2:1: frame 7 is not a frame of this animation (0..1)"},
    {"UnsupportedFormat", "unsupported.fbx", 65, "unknown source format \".fbx\""},
    {"MissingFile", "does_not_exist.obj", 66, "does_not_exist.obj: no such file"},
    {"MissingCache", "pc2_nan.obj --cache BAD/nope.pc2", 66, "nope.pc2: no such file"},
    {"MissingFolder", "no_such_folder/x_%03d.obj", 66, "no_such_folder: no such folder"},
};

// Readable names in ctest output instead of a byte dump.
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ExitCodeAndMessage) {
    const BadCase& c = GetParam();
    std::string bad = (test_data() / "bad").string();
    std::string args = c.source;
    for (size_t p; (p = args.find("BAD/")) != std::string::npos;) args.replace(p, 3, bad);
    auto r = run_synth("info " + bad + "/" + args);
    EXPECT_EQ(r.exit_code, c.exit_code) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << "stderr was: " << r.err;
    // One line, prefixed the same way every time; never a crash trace.
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInput, ::testing::ValuesIn(BAD_CASES),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(BadInputQuirks, BomCrlfAndMissingMtlAreAcceptedWithAWarning) {
    auto r = run_synth("info --json " + (test_data() / "bad" / "ok_bom_crlf.obj").string());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("\"vertices\":3"), std::string::npos) << r.out;
    EXPECT_NE(r.err.find("warning: "), std::string::npos);
    EXPECT_NE(r.err.find("ok_bom_crlf.obj:1: material library \"missing.mtl\" not found"), std::string::npos) << r.err;
}

TEST(BadInputQuirks, UsageErrorsExit64) {
    EXPECT_EQ(run_synth("info").exit_code, 64);
    EXPECT_EQ(run_synth("frobnicate x").exit_code, 64);
    EXPECT_EQ(run_synth("info a.obj --bogus").exit_code, 64);
}

}  // namespace
