#!/usr/bin/env bash
# Cycles (Blender, CPU) on the scene of scripts/bench_render.sh, next to backlot-render:
# same OBJ, size, spp, path length (Cycles max_bounces = LEN - 1), pinhole camera,
# sun (irradiance 3 along 0.3 -1 0.5, 0.53 degree disk) + constant world 0.3, one grey
# diffuse material, no denoising, no adaptive sampling; 1 and 2 threads, best of REPEAT.
# Reports whole-process wall/CPU, Cycles' in-Blender render time, and throughput from
# the extra CPU seconds of 2x spp (start-up, import and BVH excluded), as bench_render.sh.
# Usage: scripts/bench_cycles.sh [FLAGS=100] [RES=14] [W=640] [H=360] [SPP=16] [LEN=4] [REPEAT=3]
set -euo pipefail
cd "$(dirname "$0")/.."
FLAGS=${1:-100} RES=${2:-14} W=${3:-640} H=${4:-360} SPP=${5:-16} LEN=${6:-4} REPEAT=${7:-3}
BLENDER=${BLENDER:-blender}
BIN=${BIN:-build/bin/backlot-render}  # BIN=... compares another build
command -v "$BLENDER" >/dev/null || { echo "blender not installed (scripts/setup --peers)" >&2; exit 69; }
[ -x "$BIN" ] || { echo "$BIN missing: run scripts/build" >&2; exit 69; }
SCENE=$(BENCH_SCENE_ONLY=1 scripts/bench_render.sh "$FLAGS" "$RES" "$W" "$H" "$SPP" "$LEN" 1)
OUT=out/bench_render
PYFILE="$OUT/cycles_scene.py"
cat >"$PYFILE" <<'PY'
# Written to out/bench_render/cycles_scene.py by scripts/bench_cycles.sh, run inside Blender:
#   blender -b --factory-startup --python out/bench_render/cycles_scene.py -- \
#       OBJ W H SPP LEN THREADS OUT.png  VPX VPY VPZ VIX VIY VIZ FOV  DX DY DZ E  AR AG AB
# Builds the benchmark scene of scripts/bench_render.sh in Cycles (CPU): the OBJ
# imported without axis conversion (y stays up, as in backlot-render and Embree's
# pathtracer), one grey Diffuse BSDF, a sun of irradiance E travelling along D
# (0.53 degree disk), a constant world colour, the same pinhole camera and
# vertical field of view, SPP samples, no adaptive sampling, no denoising and
# LEN surface interactions per path (Cycles counts bounces after the first hit:
# max_bounces = LEN - 1). Prints one JSON line: render seconds inside Blender.
import json
import math
import sys
import time

import bpy
from mathutils import Matrix, Vector

argv = sys.argv[sys.argv.index("--") + 1:]
obj, W, H, SPP, LEN, THREADS, OUT = argv[0], int(argv[1]), int(argv[2]), int(argv[3]), int(argv[4]), int(argv[5]), argv[6]
vp, vi = Vector(map(float, argv[7:10])), Vector(map(float, argv[10:13]))
fov = float(argv[13])
sun_dir, sun_e = Vector(map(float, argv[14:17])).normalized(), float(argv[17])
ambient = tuple(map(float, argv[18:21]))

t_setup = time.perf_counter()
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
bpy.ops.wm.obj_import(filepath=obj, forward_axis="Y", up_axis="Z")  # keep file coordinates

mat = bpy.data.materials.new("grey")
mat.use_nodes = True
nodes = mat.node_tree.nodes
nodes.clear()
diffuse = nodes.new("ShaderNodeBsdfDiffuse")
diffuse.inputs["Color"].default_value = (0.8, 0.8, 0.8, 1.0)
out = nodes.new("ShaderNodeOutputMaterial")
mat.node_tree.links.new(diffuse.outputs["BSDF"], out.inputs["Surface"])
for o in scene.objects:
    if o.type == "MESH":
        o.data.materials.clear()
        o.data.materials.append(mat)
        for p in o.data.polygons:
            p.use_smooth = False

# Camera: looks along its local -Z with local +Y up; y is up in this scene.
cam_data = bpy.data.cameras.new("cam")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle_y = math.radians(fov)
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
fwd = (vi - vp).normalized()
right = fwd.cross(Vector((0, 1, 0))).normalized()
up = right.cross(fwd)
rot = Matrix((right, up, -fwd)).transposed()
cam.matrix_world = Matrix.Translation(vp) @ rot.to_4x4()
scene.camera = cam

# Sun: a light object shines along its local -Z.
sun_data = bpy.data.lights.new("sun", "SUN")
sun_data.energy = sun_e  # W/m^2 = irradiance
sun_data.angle = math.radians(0.53)
sun = bpy.data.objects.new("sun", sun_data)
scene.collection.objects.link(sun)
z = -sun_dir
x = (Vector((0, 1, 0)) if abs(z.y) < 0.9 else Vector((1, 0, 0))).cross(z).normalized()
y = z.cross(x)
sun.matrix_world = Matrix((x, y, z)).transposed().to_4x4()

world = bpy.data.worlds.new("world")
world.use_nodes = True
bg = world.node_tree.nodes["Background"]
bg.inputs["Color"].default_value = (*ambient, 1.0)
bg.inputs["Strength"].default_value = 1.0
scene.world = world

scene.render.engine = "CYCLES"
cy = scene.cycles
cy.device = "CPU"
cy.samples = SPP
cy.use_adaptive_sampling = False
cy.use_denoising = False
cy.max_bounces = LEN - 1
cy.diffuse_bounces = LEN - 1
cy.glossy_bounces = LEN - 1
cy.transmission_bounces = LEN - 1
cy.transparent_max_bounces = 0
cy.volume_bounces = 0
cy.caustics_reflective = False
cy.caustics_refractive = False
cy.sample_clamp_indirect = 0
cy.seed = 0
scene.render.resolution_x, scene.render.resolution_y = W, H
scene.render.resolution_percentage = 100
scene.render.threads_mode = "FIXED"
scene.render.threads = THREADS
scene.render.use_persistent_data = False
scene.render.image_settings.file_format = "PNG"
scene.render.filepath = OUT
scene.view_settings.view_transform = "Standard"
setup_s = time.perf_counter() - t_setup

t0 = time.perf_counter()
bpy.ops.render.render(write_still=True)
render_s = time.perf_counter() - t0
tris = sum(len(o.data.polygons) for o in scene.objects if o.type == "MESH")
print("BENCH_JSON " + json.dumps({"render_s": round(render_s, 4), "setup_s": round(setup_s, 4),
                                  "threads": THREADS, "spp": SPP, "triangles": tris}), flush=True)
PY
VP=(0 7 -22) VI=(0 1 8) FOV=40 DIR=(0.3 -1 0.5) E=3 AMB=(0.3 0.3 0.3)
COMMON=(--size "$W" "$H" --max-path-length "$LEN" --vp "${VP[@]}" --vi "${VI[@]}" --vu 0 1 0
        --fov "$FOV" --directionallight "${DIR[@]}" "$E" "$E" "$E" --ambientlight "${AMB[@]}")

# run_cycles SPP THREADS: prints "wall cpu render_s" (least of REPEAT runs each).
run_cycles() {
  local tfile all="" log
  tfile=$(mktemp) log=$(mktemp)
  for _ in $(seq "$REPEAT"); do
    /usr/bin/time -f "%e %U %S" -o "$tfile" "$BLENDER" -b --factory-startup -noaudio --python "$PYFILE" -- \
      "$SCENE" "$W" "$H" "$1" "$LEN" "$2" "$OUT/cycles_t$2.png" "${VP[@]}" "${VI[@]}" "$FOV" "${DIR[@]}" "$E" "${AMB[@]}" >"$log" 2>&1
    r=$(sed -n 's/^BENCH_JSON //p' "$log" | python3 -c "import json,sys; print(json.load(sys.stdin)['render_s'])")
    all+="$(tail -1 "$tfile") $r"$'\n'
  done
  rm -f "$tfile" "$log"
  printf '%s' "$all" | awk 'NF==4 { c = $2 + $3; if (w == "" || $1 < w) w = $1; if (m == "" || c < m) m = c; if (r == "" || $4 < r) r = $4 }
                           END { printf "%.2f %.2f %.3f\n", w, m, r }'
}
source scripts/bench_lib.sh  # best_of (the working directory is the repo root)

echo "== machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== $("$BLENDER" --version 2>/dev/null | head -1); scene: $SCENE, ${W}x${H}, spp $SPP, path length $LEN, best of $REPEAT"
PATHS=$((W * H * SPP))
printf '%-7s %-15s %9s %9s %11s %10s %14s\n' threads renderer wall_s cpu_s "cpu_s@2xspp" render_s "Mpaths/cpu_s"
for T in 1 2; do
  read -r cw cc cr < <(run_cycles "$SPP" "$T")
  read -r cw2 cc2 cr2 < <(run_cycles $((SPP * 2)) "$T")
  read -r bw bc < <(best_of "$BIN" --obj "$SCENE" "${COMMON[@]}" --spp "$SPP" --threads "$T" -q -o "$OUT/backlot_t$T.png")
  read -r bw2 bc2 < <(best_of "$BIN" --obj "$SCENE" "${COMMON[@]}" --spp $((SPP * 2)) --threads "$T" -q -o "$OUT/backlot2_t$T.png")
  br=$("$BIN" --obj "$SCENE" "${COMMON[@]}" --spp "$SPP" --threads "$T" --repeat "$REPEAT" --json -q -o "$OUT/backlot_t$T.exr" |
       python3 -c "import json,sys; print(json.load(sys.stdin)['render_s'])")
  thr() { awk -v p="$PATHS" -v a="$1" -v b="$2" 'BEGIN { d = b - a; if (d > 0) printf "%.2f", p / d / 1e6; else print "n/a" }'; }
  printf '%-7s %-15s %9s %9s %11s %10s %14s\n' "$T" cycles "$cw" "$cc" "$cc2" "$cr" "$(thr "$cc" "$cc2")"
  printf '%-7s %-15s %9s %9s %11s %10s %14s\n' "$T" backlot-render "$bw" "$bc" "$bc2" "$br" "$(thr "$bc" "$bc2")"
done
echo "(images: $OUT/cycles_t*.png, $OUT/backlot_t*.png; render_s: Cycles' render call inside Blender, backlot's in-process render)"
