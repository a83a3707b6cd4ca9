#!/usr/bin/env bash
# Cycles (Blender 3.4, CPU) on the bamboo grove of scripts/bench_grove.sh, next to
# backlot-render on the same frame: `backlot-synth export-scene --format blend`
# writes one object per instance with a Mesh Cache modifier on its PC2 (the
# synthesized motion, baked), and this script adds the scene's camera, sun, a
# constant sky, the ground plane and one two-sided green material (diffuse +
# translucent, as backlot's thin sheets), then renders frame FRAME with
# SPP samples, no denoising, no adaptive sampling, max_bounces = depth - 1.
# Reports Cycles' render time inside Blender (BVH build and synchronisation
# included: a frame of animated meshes needs both) and the whole process, against
# backlot-render's update + render of the same frame (`--frames FRAME`).
# Usage: scripts/bench_cycles_grove.sh [COUNT=1000] [W=1280] [H=720] [SPP=16] [FRAME=1]
set -euo pipefail
cd "$(dirname "$0")/.."
COUNT=${1:-1000} W=${2:-1280} H=${3:-720} SPP=${4:-16} FRAME=${5:-1}
BLENDER=${BLENDER:-blender} BIN_DIR=${BIN_DIR:-build/bin} THREADS=${THREADS:-2}
command -v "$BLENDER" >/dev/null || { echo "blender not installed (scripts/setup --peers)" >&2; exit 69; }
OUT=out/bench_grove
SCENE="$OUT/bamboo${COUNT}.toml"
# The grove, with only the frames rendered (the PC2 files hold every frame).
SCENE_ONLY=1 SCENE_FRAMES=$((FRAME + 1)) scripts/bench_grove.sh bamboo "$COUNT" "$W" "$H" "$SPP" 1
BLEND="$OUT/bamboo${COUNT}.blend"
/usr/bin/time -f "export-scene: %e s wall, peak RSS %M KB" \
  "$BIN_DIR/backlot-synth" export-scene "$SCENE" --format blend -o "$BLEND" >/dev/null
PYFILE="$OUT/cycles_grove.py"
cat >"$PYFILE" <<'PY'
# Written by scripts/bench_cycles_grove.sh; run inside Blender on the exported .blend:
#   blender -b GROVE.blend --python cycles_grove.py -- SCENE.toml W H SPP FRAME THREADS OUT.png
import json, math, sys, time, tomllib
import bpy
from mathutils import Matrix, Vector
argv = sys.argv[sys.argv.index("--") + 1:]
toml_path, W, H, SPP, FRAME, THREADS, OUT = argv[0], int(argv[1]), int(argv[2]), int(argv[3]), int(argv[4]), int(argv[5]), argv[6]
desc = tomllib.load(open(toml_path, "rb"))
def b(v):  # scene (x, y, z), y up -> Blender (x, -z, y), z up (as export-scene writes)
    return Vector((v[0], -v[2], v[1]))
scene = bpy.context.scene
t_setup = time.perf_counter()
tm = desc["template"][0]["material"]
mat = bpy.data.materials.new("thin")
mat.use_nodes = True
nt = mat.node_tree
nt.nodes.clear()
col = (*tm["color"], 1.0)
dif = nt.nodes.new("ShaderNodeBsdfDiffuse"); dif.inputs["Color"].default_value = col
tra = nt.nodes.new("ShaderNodeBsdfTranslucent"); tra.inputs["Color"].default_value = col
mix = nt.nodes.new("ShaderNodeMixShader"); mix.inputs["Fac"].default_value = 0.25
out = nt.nodes.new("ShaderNodeOutputMaterial")
nt.links.new(dif.outputs["BSDF"], mix.inputs[1]); nt.links.new(tra.outputs["BSDF"], mix.inputs[2])
nt.links.new(mix.outputs["Shader"], out.inputs["Surface"])
meshes = [o for o in scene.objects if o.type == "MESH"]
for o in meshes:
    o.data.materials.clear(); o.data.materials.append(mat)
ground = bpy.data.materials.new("ground"); ground.use_nodes = True
ground.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.28, 0.33, 0.18, 1)
bpy.ops.mesh.primitive_plane_add(size=2000, location=(0, 0, 0))
bpy.context.active_object.data.materials.append(ground)
c = desc["camera"]
cam_data = bpy.data.cameras.new("cam"); cam_data.sensor_fit = "VERTICAL"; cam_data.angle_y = math.radians(c["fov_deg"])
cam = bpy.data.objects.new("cam", cam_data); scene.collection.objects.link(cam)
vp, vi = b(c["position"]), b(c["look_at"])
fwd = (vi - vp).normalized(); right = fwd.cross(Vector((0, 0, 1))).normalized(); up = right.cross(fwd)
cam.matrix_world = Matrix.Translation(vp) @ Matrix((right, up, -fwd)).transposed().to_4x4()
scene.camera = cam
sun_data = bpy.data.lights.new("sun", "SUN"); sun_data.energy = 3.0; sun_data.angle = math.radians(0.53)
sun = bpy.data.objects.new("sun", sun_data); scene.collection.objects.link(sun)
z = b([0.3, 1, -0.5]).normalized()  # towards the sun (backlot's default): the light's local +Z
x = (Vector((0, 0, 1)) if abs(z.z) < 0.9 else Vector((1, 0, 0))).cross(z).normalized(); y = z.cross(x)
sun.matrix_world = Matrix((x, y, z)).transposed().to_4x4()
world = bpy.data.worlds.new("world"); world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.45, 0.6, 0.9, 1)
scene.world = world
scene.render.engine = "CYCLES"
cy = scene.cycles
cy.device = "CPU"; cy.samples = SPP; cy.use_adaptive_sampling = False; cy.use_denoising = False
L = int(desc["render"]["max_depth"]) - 1
cy.max_bounces = cy.diffuse_bounces = cy.glossy_bounces = cy.transmission_bounces = L
cy.transparent_max_bounces = 0; cy.volume_bounces = 0
cy.caustics_reflective = cy.caustics_refractive = False
scene.render.resolution_x, scene.render.resolution_y = W, H
scene.render.resolution_percentage = 100
scene.render.threads_mode = "FIXED"; scene.render.threads = THREADS
scene.render.image_settings.file_format = "PNG"; scene.render.filepath = OUT
scene.view_settings.view_transform = "Standard"
scene.frame_set(scene.frame_start + FRAME)
setup_s = time.perf_counter() - t_setup
t0 = time.perf_counter()
bpy.ops.render.render(write_still=True)
render_s = time.perf_counter() - t0
print("BENCH_JSON " + json.dumps({"render_s": round(render_s, 3), "setup_s": round(setup_s, 3), "objects": len(meshes),
      "triangles": sum(len(o.data.polygons) for o in meshes)}), flush=True)
PY
echo "== load $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/time -f "cycles process: %e s wall, %U s user, peak RSS %M KB" \
  nice -n "${NICE:-5}" "$BLENDER" -b "$BLEND" -noaudio -t "$THREADS" --python-exit-code 1 --python "$PYFILE" -- \
  "$SCENE" "$W" "$H" "$SPP" "$FRAME" "$THREADS" "$OUT/cycles_bamboo${COUNT}.png" 2>&1 | grep -E "BENCH_JSON|cycles process|Error" || true
echo "== load $(cut -d' ' -f1-3 /proc/loadavg)"
for mode in --no-lod --lod; do
  /usr/bin/time -f "backlot-render $mode process: %e s wall, %U s user, peak RSS %M KB" \
    nice -n "${NICE:-5}" "$BIN_DIR/backlot-render" "$SCENE" --frames "$FRAME" --width "$W" --height "$H" --spp "$SPP" \
    --threads "$THREADS" "$mode" -v 2>&1 | grep -E "update .* s, render|process:" | sed -E 's/shared geometry:.*evicted; //'
done
