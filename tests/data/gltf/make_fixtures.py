#!/usr/bin/env python3
"""Writes the small glTF fixtures of tests/synth/test_gltf.cpp (rerun after edits).

Valid assets go to tests/data/gltf/, broken ones to tests/data/bad/gltf/. Buffers
are embedded as base64 data: URIs so every .gltf is a single file."""
import base64, copy, json, os, struct, zlib

HERE = os.path.dirname(os.path.abspath(__file__))
BAD = os.path.join(HERE, "..", "bad", "gltf")
FLOAT, USHORT, UBYTE = 5126, 5123, 5121


class Builder:
    """Accumulates one buffer, its bufferViews and accessors."""

    def __init__(self):
        self.data = bytearray()
        self.views, self.accessors = [], []

    def add(self, fmt, values, type_, ctype, count):
        while len(self.data) % 4:
            self.data.append(0)
        raw = struct.pack("<" + fmt * len(values), *values)
        self.views.append({"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw)})
        self.data += raw
        self.accessors.append({"bufferView": len(self.views) - 1, "componentType": ctype,
                               "count": count, "type": type_})
        return len(self.accessors) - 1

    def vec3(self, pts):
        return self.add("f", [c for p in pts for c in p], "VEC3", FLOAT, len(pts))

    def vec2(self, pts):
        return self.add("f", [c for p in pts for c in p], "VEC2", FLOAT, len(pts))

    def vec4(self, pts):
        return self.add("f", [c for p in pts for c in p], "VEC4", FLOAT, len(pts))

    def scalars(self, xs):
        return self.add("f", xs, "SCALAR", FLOAT, len(xs))

    def indices(self, ix):
        return self.add("H", ix, "SCALAR", USHORT, len(ix))

    def gltf(self, **top):
        doc = {"asset": {"version": "2.0", "generator": "backlot make_fixtures.py"},
               "buffers": [{"byteLength": len(self.data),
                            "uri": "data:application/octet-stream;base64,"
                                   + base64.b64encode(bytes(self.data)).decode()}],
               "bufferViews": self.views, "accessors": self.accessors}
        doc.update(top)
        return doc


def png_1x1(rgb):
    def chunk(tag, body):
        return struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(b"\x00" + bytes(rgb))) + chunk(b"IEND", b""))


def write(path, doc):
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def glb(doc, bin_data):
    doc = copy.deepcopy(doc)
    doc["buffers"] = [{"byteLength": len(bin_data)}]
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    bin_data = bytes(bin_data) + b"\0" * (-len(bin_data) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(bin_data), 0x004E4942) + bin_data
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


# ---- morph_quad: the known-answer asset -------------------------------------
# A unit quad in z = 0 whose corner (1,1,0) is stored twice (a UV seam: vertices
# 2 and 4). Morph target 0 moves vertex 1 by +1 in x and the seam corner by +2 in
# z. Weights are keyed 0 -> 1 over t = 0..1 s (LINEAR); the node translates by
# (10, 0, 0). Base colour: a 1x1 PNG (data: URI).
QUAD_POS = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (1, 1, 0)]
QUAD_UV = [(0, 1), (1, 1), (1, 0), (0, 0), (0.5, 0.5)]
QUAD_IDX = [0, 1, 2, 0, 4, 3]
QUAD_DELTA = [(0, 0, 0), (1, 0, 0), (0, 0, 2), (0, 0, 0), (0, 0, 2)]


def morph_quad(interp="LINEAR", times=(0.0, 1.0), weights=(0.0, 1.0)):
    b = Builder()
    pos, uv, idx, dlt = b.vec3(QUAD_POS), b.vec2(QUAD_UV), b.indices(QUAD_IDX), b.vec3(QUAD_DELTA)
    t_in, w_out = b.scalars(list(times)), b.scalars(list(weights))
    b.accessors[pos]["min"], b.accessors[pos]["max"] = [0, 0, 0], [1, 1, 0]
    doc = b.gltf(
        scene=0, scenes=[{"nodes": [0]}],
        nodes=[{"name": "quad", "mesh": 0, "translation": [10, 0, 0]}],
        meshes=[{"name": "quad", "weights": [0.0], "primitives": [{
            "attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": idx, "material": 0, "mode": 4,
            "targets": [{"POSITION": dlt}]}]}],
        materials=[{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        textures=[{"source": 0}],
        images=[{"uri": "data:image/png;base64," + base64.b64encode(png_1x1((200, 30, 40))).decode()}],
        animations=[{"name": "grow", "samplers": [{"input": t_in, "output": w_out, "interpolation": interp}],
                     "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}])
    return doc, b


doc, b = morph_quad()
write(os.path.join(HERE, "morph_quad.gltf"), doc)
with open(os.path.join(HERE, "morph_quad.glb"), "wb") as f:
    f.write(glb(doc, b.data))
QUAD_GLB = glb(doc, b.data)


def textured_glb(view_length_extra=0):
    """morph_quad as GLB with its PNG inside the BIN chunk (a bufferView image)."""
    d, b = morph_quad()
    png = png_1x1((10, 200, 30))
    b.add("B", list(png), "SCALAR", UBYTE, len(png))
    b.accessors.pop()
    b.views[-1]["byteLength"] += view_length_extra
    d = copy.deepcopy(d)
    d["bufferViews"] = b.views
    d["images"] = [{"bufferView": len(b.views) - 1, "mimeType": "image/png"}]
    return glb(d, b.data)


with open(os.path.join(HERE, "morph_quad_texture.glb"), "wb") as f:
    f.write(textured_glb())
with open(os.path.join(BAD, "image_past_buffer.glb"), "wb") as f:
    f.write(textured_glb(4096))

# STEP: keys at 0, 0.5, 1 s with weights 0, 1, 0.5.
write(os.path.join(HERE, "morph_step.gltf"), morph_quad("STEP", (0.0, 0.5, 1.0), (0.0, 1.0, 0.5))[0])
# CUBICSPLINE: (in-tangent, value, out-tangent) per key: key 0 = (0, 0, 1), key 1 = (0, 1, 0).
write(os.path.join(HERE, "morph_cubic.gltf"), morph_quad("CUBICSPLINE", (0.0, 1.0), (0, 0, 1, 0, 1, 0))[0])

# ---- node_trs: rigid node animation, two primitives (strip + fan) ------------
# Parent node 0 translates (0,0,0) -> (0,2,0) over 1 s (LINEAR) and child node 1
# (the mesh) rotates identity -> 90 degrees about z. Primitive 0 is a
# TRIANGLE_STRIP of 4 vertices, primitive 1 a TRIANGLE_FAN of 5, both unindexed.
b = Builder()
strip = b.vec3([(1, 0, 0), (1, 1, 0), (2, 0, 0), (2, 1, 0)])
fan = b.vec3([(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1), (-1, 1, 1)])
t_in = b.scalars([0.0, 1.0])
tr = b.vec3([(0, 0, 0), (0, 2, 0)])
s45 = 2 ** -0.5
ro = b.vec4([(0, 0, 0, 1), (0, 0, s45, s45)])
write(os.path.join(HERE, "node_trs.gltf"), b.gltf(
    scenes=[{"nodes": [0]}],
    nodes=[{"name": "mover", "children": [1]}, {"name": "spinner", "mesh": 0}],
    meshes=[{"name": "pieces", "primitives": [{"attributes": {"POSITION": strip}, "mode": 5},
                                              {"attributes": {"POSITION": fan}, "mode": 6}]}],
    animations=[{"samplers": [{"input": t_in, "output": tr}, {"input": t_in, "output": ro}],
                 "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}},
                              {"sampler": 1, "target": {"node": 1, "path": "rotation"}}]}]))

# ---- static: a mesh without animation ----------------------------------------
b = Builder()
pos, idx = b.vec3(QUAD_POS[:4]), b.indices([0, 1, 2, 0, 2, 3])
write(os.path.join(HERE, "static_quad.gltf"), b.gltf(
    scenes=[{"nodes": [0]}], nodes=[{"mesh": 0, "scale": [2, 2, 2]}],
    meshes=[{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}]))

# ---- broken assets ------------------------------------------------------------
good = morph_quad()[0]


def bad(name, edit):
    d = copy.deepcopy(good)
    edit(d)
    write(os.path.join(BAD, name), d)


def past_buffer(d):
    d["accessors"][0]["count"] = 50  # POSITION: 50 VEC3 in a 60-byte view
bad("accessor_past_buffer.gltf", past_buffer)


def view_past(d):
    d["bufferViews"][3]["byteLength"] = 4096
bad("view_past_buffer.gltf", view_past)


def wrong_component(d):
    d["accessors"][0]["componentType"] = USHORT
bad("wrong_component.gltf", wrong_component)


def wrong_type(d):
    d["accessors"][0]["type"] = "VEC2"
bad("wrong_type.gltf", wrong_type)


def uri(u):
    def edit(d):
        d["buffers"][0]["uri"] = u
    return edit
bad("dotdot_uri.gltf", uri("../gltf/secret.bin"))
bad("absolute_uri.gltf", uri("/etc/passwd"))
bad("scheme_uri.gltf", uri("http://example.com/quad.bin"))
bad("missing_buffer_file.gltf", uri("missing.bin"))


def version1(d):
    d["asset"]["version"] = "1.0"
bad("version1.gltf", version1)


def sparse_doc(indices, count=3):
    """morph_quad with its morph target as a sparse accessor over zeros."""
    d, b = morph_quad()
    iv = b.indices(indices)
    vv = b.vec3([QUAD_DELTA[1], QUAD_DELTA[2], QUAD_DELTA[4]])
    d = b.gltf(**{k: v for k, v in d.items() if k not in ("buffers", "bufferViews", "accessors", "asset")})
    d["accessors"].append({"componentType": FLOAT, "count": 5, "type": "VEC3",
                           "sparse": {"count": count,
                                      "indices": {"bufferView": b.accessors[iv]["bufferView"], "componentType": USHORT},
                                      "values": {"bufferView": b.accessors[vv]["bufferView"]}}})
    d["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": len(d["accessors"]) - 1}]
    return d


write(os.path.join(HERE, "morph_sparse.gltf"), sparse_doc([1, 2, 4]))
write(os.path.join(BAD, "sparse_index_range.gltf"), sparse_doc([1, 2, 7]))
write(os.path.join(BAD, "sparse_unsorted.gltf"), sparse_doc([2, 1, 4]))
write(os.path.join(BAD, "sparse_past_view.gltf"), sparse_doc([1, 2, 4], count=4))


def skinned(d):
    d["nodes"].append({"name": "joint"})
    d["scenes"][0]["nodes"].append(1)
    d["nodes"][0]["skin"] = 0
    d["skins"] = [{"joints": [1]}]
bad("skinned.gltf", skinned)


def draco(d):
    d["extensionsUsed"] = ["KHR_draco_mesh_compression"]
    d["extensionsRequired"] = ["KHR_draco_mesh_compression"]
bad("draco_required.gltf", draco)


def ext_required(d):
    d["extensionsUsed"] = ["KHR_mesh_quantization"]
    d["extensionsRequired"] = ["KHR_mesh_quantization"]
bad("extension_required.gltf", ext_required)


def no_mesh(d):
    for k in ("meshes", "materials", "textures", "images", "animations"):
        del d[k]
    del d["nodes"][0]["mesh"]
bad("no_mesh.gltf", no_mesh)


def lines(d):
    d["meshes"][0]["primitives"][0]["mode"] = 1
bad("lines_mode.gltf", lines)


def index_range(d):
    b = Builder()
    b.vec3(QUAD_POS), b.vec2(QUAD_UV), b.indices([0, 1, 2, 0, 4, 99]), b.vec3(QUAD_DELTA)
    b.scalars([0.0, 1.0]), b.scalars([0.0, 1.0])
    d["buffers"] = b.gltf()["buffers"]
bad("index_out_of_range.gltf", index_range)


def nan_position(d):
    b = Builder()
    b.vec3(QUAD_POS[:2] + [(float("nan"), 1, 0)] + QUAD_POS[3:]), b.vec2(QUAD_UV), b.indices(QUAD_IDX)
    b.vec3(QUAD_DELTA), b.scalars([0.0, 1.0]), b.scalars([0.0, 1.0])
    d["buffers"] = b.gltf()["buffers"]
bad("nan_position.gltf", nan_position)


def inf_time(d):
    b = Builder()
    b.vec3(QUAD_POS), b.vec2(QUAD_UV), b.indices(QUAD_IDX), b.vec3(QUAD_DELTA)
    b.scalars([0.0, float("inf")]), b.scalars([0.0, 1.0])
    d["buffers"] = b.gltf()["buffers"]
bad("inf_key_time.gltf", inf_time)


def times_backwards(d):
    b = Builder()
    b.vec3(QUAD_POS), b.vec2(QUAD_UV), b.indices(QUAD_IDX), b.vec3(QUAD_DELTA)
    b.scalars([1.0, 0.5]), b.scalars([0.0, 1.0])
    d["buffers"] = b.gltf()["buffers"]
bad("times_backwards.gltf", times_backwards)


def weights_count(d):
    d["accessors"][5]["count"] = 1  # 2 keys but 1 weight
bad("weights_count.gltf", weights_count)

def node_cycle(d):
    d["nodes"] = [{"name": "a", "children": [1]}, {"name": "b", "mesh": 0, "children": [0]}]
    d["animations"][0]["channels"][0]["target"]["node"] = 1
bad("node_cycle.gltf", node_cycle)


def uri_newline(d):
    d["buffers"][0]["uri"] = "../x\nsecond line.bin"
bad("uri_newline.gltf", uri_newline)

with open(os.path.join(BAD, "bad_json.gltf"), "w") as f:
    f.write('{"asset": {"version": "2.0"}, "meshes": [\n')
with open(os.path.join(BAD, "truncated.glb"), "wb") as f:
    f.write(QUAD_GLB[: len(QUAD_GLB) // 2])
with open(os.path.join(BAD, "dummy.glb"), "wb") as f:
    f.write(b"DUMMIFILE - export failed\n")
with open(os.path.join(BAD, "one_byte.glb"), "wb") as f:
    f.write(b"\n")
with open(os.path.join(BAD, "not_glb.glb"), "wb") as f:
    f.write(b"PK\x03\x04 this is a zip archive, not a GLB container\n")
