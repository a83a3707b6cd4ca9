#!/usr/bin/env bash
# Cycles (Blender 3.4, CPU) on the bamboo grove of scripts/bench_grove.sh, next to
# backlot-render on the same frame: `backlot-synth export-scene --format blend`
# writes one object per instance with a Mesh Cache modifier on its PC2 (the
# synthesized motion, baked), and this script adds the scene's camera, sun, the
# ground plane and one two-sided green material (diffuse + translucent, as
# backlot's thin sheets), then renders frame FRAME with SPP samples, no
# denoising, no adaptive sampling, no clamping, max_bounces = depth - 1.
# Both renderers are lit by the same sky: one constant lat-long map
# (sky_const.exr), backlot's [render] environment and Cycles' world texture.
#
# Reported per renderer, from /usr/bin/time -v: the whole process's wall and
# CPU seconds (user + sys; the fair figure on a loaded machine) and peak RSS;
# inside, Cycles' render() (depsgraph evaluation, sync, BVH build and sampling:
# a frame of animated meshes needs them all) and backlot-render's update +
# render. The images' channel means show they render the same scene.
#
# The export is the peer's one-time set-up, not a render cost: it is kept and
# reused while the scene file and backlot-synth are unchanged (REEXPORT=1
# forces it). Only FRAME + 1 frames are synthesized and baked.
# Usage: scripts/bench_cycles_grove.sh [COUNT=1000] [W=1280] [H=720] [SPP=16] [FRAME=1]
# Env: RUNS="cycles shared lod" (renders, in that order); THREADS=2; NICE=5 (each
#      renderer's niceness: start the script itself without nice); BLENDER=blender;
#      BIN_DIR=build/bin; REEXPORT=1
set -euo pipefail
cd "$(dirname "$0")/.."
COUNT=${1:-1000} W=${2:-1280} H=${3:-720} SPP=${4:-16} FRAME=${5:-1}
BLENDER=${BLENDER:-blender} BIN_DIR=${BIN_DIR:-build/bin} THREADS=${THREADS:-2} NICE=${NICE:-5}
RUNS=${RUNS:-cycles shared lod}
command -v "$BLENDER" >/dev/null || { echo "blender not installed (scripts/setup --peers)" >&2; exit 69; }
command -v oiiotool >/dev/null || { echo "oiiotool not installed (scripts/setup)" >&2; exit 69; }
OUT=out/bench_grove
mkdir -p "$OUT"
SCENE="$OUT/bamboo${COUNT}.toml"
oiiotool --pattern constant:color=0.45,0.6,0.9 64x32 3 -d float -o "$OUT/sky_const.exr"
ENVIRONMENT=sky_const.exr SCENE_ONLY=1 SCENE_FRAMES=$((FRAME + 1)) scripts/bench_grove.sh bamboo "$COUNT" "$W" "$H" "$SPP" 1
BLEND="$OUT/bamboo${COUNT}.blend"
key=$(cat "$SCENE" "$BIN_DIR/backlot-synth" | sha256sum | cut -c1-16)
if [[ -n ${REEXPORT:-} || ! -s $BLEND || "$(cat "$BLEND.key" 2>/dev/null)" != "$key" ]]; then
  rm -f "$BLEND.key"
  /usr/bin/time -f "export-scene: %e s wall, %U s user + %S s sys, peak RSS %M KB" \
    nice -n "$NICE" "$BIN_DIR/backlot-synth" export-scene "$SCENE" --format blend -o "$BLEND" >/dev/null
  echo "$key" >"$BLEND.key"
else
  echo "export-scene: $BLEND is current (key $key), reused"
fi

PYFILE="$OUT/cycles_grove.py"
cat >"$PYFILE" <<'PY'
# Written by scripts/bench_cycles_grove.sh; run inside Blender on the exported .blend:
#   blender -b GROVE.blend --python cycles_grove.py -- SCENE.toml W H SPP FRAME THREADS OUT.exr
import json, math, os, sys, time, tomllib
import bpy
from mathutils import Matrix, Vector
argv = sys.argv[sys.argv.index("--") + 1:]
toml_path, W, H, SPP, FRAME, THREADS, OUT = argv[0], int(argv[1]), int(argv[2]), int(argv[3]), int(argv[4]), int(argv[5]), argv[6]
desc = tomllib.load(open(toml_path, "rb"))
def b(v):  # scene (x, y, z), y up -> Blender (x, -z, y), z up (as export-scene writes)
    return Vector((v[0], -v[2], v[1]))
scene = bpy.context.scene
t_setup, c_setup = time.perf_counter(), time.process_time()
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
# Backlot's ground is diffuse: a Principled BSDF would add a specular sheen.
ground = bpy.data.materials.new("ground"); ground.use_nodes = True
gn = ground.node_tree
gn.nodes.remove(gn.nodes["Principled BSDF"])
gd = gn.nodes.new("ShaderNodeBsdfDiffuse"); gd.inputs["Color"].default_value = (0.28, 0.33, 0.18, 1)
gn.links.new(gd.outputs["BSDF"], gn.nodes["Material Output"].inputs["Surface"])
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
# The sky: the scene's own lat-long map (a constant one here, so its orientation is moot).
world = bpy.data.worlds.new("world"); world.use_nodes = True
env = world.node_tree.nodes.new("ShaderNodeTexEnvironment")
env.image = bpy.data.images.load(os.path.join(os.path.dirname(toml_path), desc["render"]["environment"]))
world.node_tree.links.new(env.outputs["Color"], world.node_tree.nodes["Background"].inputs["Color"])
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
scene.world = world
scene.render.engine = "CYCLES"
scene.render.use_motion_blur = False  # backlot's default shutter is 0
cy = scene.cycles
cy.device = "CPU"; cy.samples = SPP; cy.use_adaptive_sampling = False; cy.use_denoising = False
cy.sample_clamp_direct = cy.sample_clamp_indirect = 0.0  # Cycles clamps indirect light at 10 by default
L = int(desc["render"]["max_depth"]) - 1
cy.max_bounces = cy.diffuse_bounces = cy.glossy_bounces = cy.transmission_bounces = L
cy.transparent_max_bounces = 0; cy.volume_bounces = 0
cy.caustics_reflective = cy.caustics_refractive = False
scene.render.resolution_x, scene.render.resolution_y = W, H
scene.render.resolution_percentage = 100
scene.render.threads_mode = "FIXED"; scene.render.threads = THREADS
scene.render.image_settings.file_format = "OPEN_EXR"; scene.render.image_settings.color_depth = "32"
scene.render.image_settings.exr_codec = "ZIP"
scene.render.filepath = OUT
# frame_current, not frame_set(): frame_set would evaluate every modifier once
# more for the viewport's depsgraph, which a background render never uses.
scene.frame_current = scene.frame_start + FRAME
setup_s, setup_cpu = time.perf_counter() - t_setup, time.process_time() - c_setup
t0, c0 = time.perf_counter(), time.process_time()
bpy.ops.render.render(write_still=True)
render_s, render_cpu = time.perf_counter() - t0, time.process_time() - c0
print("BENCH_JSON " + json.dumps({"render_s": round(render_s, 3), "render_cpu_s": round(render_cpu, 3),
      "setup_s": round(setup_s, 3), "setup_cpu_s": round(setup_cpu, 3), "objects": len(meshes),
      "triangles": sum(len(o.data.polygons) for o in meshes)}), flush=True)
PY

# /usr/bin/time -v's figures of one process: "wall W s, CPU C s (user U + sys S), peak RSS R GB".
time_summary() {
  python3 - "$1" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
def f(name):
    m = re.search(re.escape(name) + r": ([^\n]+)", t)
    return m.group(1).strip() if m else "0"
u, s = float(f("User time (seconds)")), float(f("System time (seconds)"))
w = f("Elapsed (wall clock) time (h:mm:ss or m:ss)").split(":")
wall = sum(float(x) * 60 ** i for i, x in enumerate(reversed(w)))
print(f"wall {wall:.1f} s, CPU {u + s:.1f} s (user {u:.1f} + sys {s:.1f}), peak RSS {int(f('Maximum resident set size (kbytes)')) / 1e6:.2f} GB")
PY
}
load() { cut -d' ' -f1-3 /proc/loadavg; }
CY_EXR="$OUT/cycles_bamboo${COUNT}.exr"
for run in $RUNS; do
  log="$OUT/bamboo${COUNT}.peer_${run}.log" tlog="$OUT/bamboo${COUNT}.peer_${run}.time"
  echo "== $run, load before $(load)"
  case $run in
    cycles)
      rm -f "$CY_EXR"
      /usr/bin/time -v -o "$tlog" nice -n "$NICE" "$BLENDER" -b "$BLEND" -noaudio -t "$THREADS" --python-exit-code 1 \
        --python "$PYFILE" -- "$SCENE" "$W" "$H" "$SPP" "$FRAME" "$THREADS" "$CY_EXR" >"$log" 2>&1 ||
        { echo "Cycles failed:"; tail -5 "$log"; exit 1; }
      echo "   Cycles process: $(time_summary "$tlog")"
      grep -E "^BENCH_JSON" "$log" | sed 's/^BENCH_JSON/   inside Blender:/'
      ;;
    shared | lod)
      mode=$([[ $run == lod ]] && echo --lod || echo --no-lod)
      touch "$tlog.start"
      /usr/bin/time -v -o "$tlog" nice -n "$NICE" "$BIN_DIR/backlot-render" "$SCENE" --frames "$FRAME" --width "$W" \
        --height "$H" --spp "$SPP" --threads "$THREADS" "$mode" -v >"$log" 2>&1 ||
        { echo "backlot-render failed:"; tail -5 "$log"; exit 1; }
      echo "   backlot-render $mode process: $(time_summary "$tlog")"
      grep -oE "frame [0-9]+: .*update [0-9.e-]+ s, render .*" "$log" | sed -E 's/shared geometry:.*evicted; //; s/^/   /'
      exr=$(find "out/grove_bamboo${COUNT}" -name "*.exr" -newer "$tlog.start" 2>/dev/null | sort | tail -1 || true)
      rm -f "$tlog.start"
      if [[ -n $exr ]]; then cp "$exr" "$OUT/backlot_${run}_bamboo${COUNT}.exr"; fi
      ;;
    *) echo "unknown run '$run' (cycles, shared, lod)" >&2; exit 64 ;;
  esac
  echo "   load after $(load)"
done

# The same scene? Channel means (linear RGB) of each image, and an sRGB side by side to look at.
for img in "$CY_EXR" "$OUT"/backlot_shared_bamboo"${COUNT}".exr "$OUT"/backlot_lod_bamboo"${COUNT}".exr; do
  [[ -s $img ]] || continue
  echo "   mean RGB $(oiiotool "$img" --ch R,G,B --printstats 2>/dev/null | sed -n 's/.*Stats Avg: //p') $(basename "$img")"
done
if [[ -s $CY_EXR && -s $OUT/backlot_shared_bamboo${COUNT}.exr ]]; then
  oiiotool "$OUT/backlot_shared_bamboo${COUNT}.exr" --ch R,G,B "$CY_EXR" --ch R,G,B --mosaic 2x1 --colorconvert linear sRGB \
    -d uint8 -o "$OUT/peer_bamboo${COUNT}_backlot_cycles.png" 2>/dev/null || true
fi
