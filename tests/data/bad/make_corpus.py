#!/usr/bin/env python3
"""Regenerates the bad-input corpus (one file or folder per case). The expected
exit code and message of each case live in tests/synth/test_bad_input.cpp."""
import os, struct

here = os.path.dirname(os.path.abspath(__file__))
QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"

def put(name, data):
    path = os.path.join(here, name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)

def pc2(points, samples, floats=None, magic=b"POINTCACHE2\0", version=1):
    head = magic + struct.pack("<iiffi", version, points, 0.0, 1.0, samples)
    body = struct.pack("<%df" % len(floats), *floats) if floats else b""
    return head + body

quad_frames = [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0] * 2
# PC2
put("pc2_truncated_header.obj", QUAD); put("pc2_truncated_header.pc2", pc2(4, 2)[:20])
put("pc2_oversized_header.obj", QUAD); put("pc2_oversized_header.pc2", pc2(2**31 - 1, 2**31 - 1))
put("pc2_truncated_data.obj", QUAD); put("pc2_truncated_data.pc2", pc2(4, 2, quad_frames)[:-8])
put("pc2_bad_signature.obj", QUAD); put("pc2_bad_signature.pc2", pc2(4, 2, quad_frames, magic=b"POINTCACHE3\0"))
put("pc2_negative_count.obj", QUAD); put("pc2_negative_count.pc2", pc2(-4, 2))
put("pc2_point_mismatch.obj", QUAD); put("pc2_point_mismatch.pc2", pc2(3, 2, quad_frames[:18]))
nan_frames = list(quad_frames); nan_frames[7] = float("nan")
put("pc2_nan.obj", QUAD); put("pc2_nan.pc2", pc2(4, 2, nan_frames))
put("pc2_dummy.obj", QUAD); put("pc2_dummy.pc2", "DUMMIFILE - export failed\n")
put("pc2_one_byte.obj", QUAD); put("pc2_one_byte.pc2", b"\0")
# MDD (big-endian)
put("mdd_truncated.obj", QUAD); put("mdd_truncated.mdd", struct.pack(">ii", 2, 4) + b"\0" * 10)
put("mdd_oversized.obj", QUAD); put("mdd_oversized.mdd", struct.pack(">ii", 2**31 - 1, 2**31 - 1))
put("mdd_point_mismatch.obj", QUAD)
put("mdd_point_mismatch.mdd", struct.pack(">ii", 1, 3) + struct.pack(">f", 0) + struct.pack(">9f", *([0.0] * 9)))
# OBJ
put("obj_nan.obj", "v 0 0 0\nv nan 0 0\nv 1 1 0\nf 1 2 3\n")
put("obj_inf.obj", "v 0 0 0\nv 1 0 0\nv 1 1e39 0\nf 1 2 3\n")
put("obj_bad_number.obj", "v 0 0 0\nv 1 0 0\nv 1 abc 0\nf 1 2 3\n")
put("obj_zero_index.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n")
put("obj_negative_underflow.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -1 -2 -5\n")
put("obj_index_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n")
put("obj_two_vertex_face.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n")
put("obj_no_vertices.obj", "# nothing here\n")
put("obj_dummy.obj", "DUMMIFILE - export failed")
put("obj_binary.obj", b"v 0 0 0\n\0\0\0\x01")
put("obj_bad_uv_index.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nf 1/1 2/2 3/1\n")
# numbered sequences
for i in (0, 1, 3):
    put("seq_gap/frame_%02d.obj" % i, QUAD)
put("seq_vertex_mismatch/frame_00.obj", QUAD)
put("seq_vertex_mismatch/frame_01.obj", QUAD + "v 2 2 0\n")
put("seq_face_mismatch/frame_00.obj", QUAD)
put("seq_face_mismatch/frame_01.obj", QUAD.replace("f 1 2 3 4", "f 1 2 4 3"))
# metadata sidecars
put("meta_too_long.obj", QUAD); put("meta_too_long.pc2", pc2(4, 2, quad_frames))
put("meta_too_long.meta.csv", "frame,x,y,z\n0,1,0,0\n1,2,0,0\n")
put("meta_bad_field.obj", QUAD); put("meta_bad_field.pc2", pc2(4, 2, quad_frames))
put("meta_bad_field.meta.csv", "frame,x,y,z\n0,1,zz,0\n")
put("meta_frame_range.obj", QUAD); put("meta_frame_range.pc2", pc2(4, 2, quad_frames))
put("meta_frame_range.meta.csv", "0,0,0,0\n7,0,0,0\n")
# formats we do not read
put("unsupported.fbx", "Kaydara FBX Binary")
# accepted quirks (not errors): BOM + CRLF, a missing .mtl
put("ok_bom_crlf.obj", "\ufeffmtllib missing.mtl\r\nv 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nf 1 2 3\r\n")
