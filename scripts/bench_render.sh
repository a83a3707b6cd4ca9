#!/usr/bin/env bash
# Renderer throughput: backlot-render vs Embree's own `pathtracer` (embree-tools)
# on the same OBJ scene (deforming-flag-like grids + ground, one frozen frame),
# same size, spp, path length, camera and lights; 1 and 2 threads, side by side.
# Both are timed as whole processes (wall and CPU seconds, best of REPEAT);
# backlot-render also reports its in-process render time and rays/s.
# Usage: scripts/bench_render.sh [FLAGS=100] [RES=14] [W=640] [H=360] [SPP=16] [LEN=4] [REPEAT=3]
# (FLAGS*2*RES^2 triangles: the defaults give 39,200 + 2 for the ground.)
# BENCH_SCENE_ONLY=1 writes the scene and prints its path (scripts/bench_cycles.sh uses it).
set -euo pipefail
cd "$(dirname "$0")/.."
FLAGS=${1:-100} RES=${2:-14} W=${3:-640} H=${4:-360} SPP=${5:-16} LEN=${6:-4} REPEAT=${7:-3}
BIN=${BIN:-build/bin/backlot-render}  # BIN=... compares another build
OUT=out/bench_render
SCENE="$OUT/flags_${FLAGS}x${RES}.obj"
mkdir -p "$OUT"
if [ "${BENCH_SCENE_ONLY:-0}" != 1 ]; then
command -v pathtracer >/dev/null || { echo "pathtracer (embree-tools) not installed" >&2; exit 69; }
if [ ! -x "$BIN" ]; then
  cmake -S . -B build -G Ninja >/dev/null && cmake --build build -j2 --target backlot-render >/dev/null
fi
fi

# ---- scene: FLAGS grids of RES x RES quads, each its own OBJ object, over a ground quad
python3 - "$SCENE" "$FLAGS" "$RES" <<'PY'
import math, os, sys
out, flags, res = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
mtl = os.path.splitext(out)[0] + ".mtl"
with open(mtl, "w") as fh:  # same grey Lambertian for both renderers
    fh.write("newmtl grey\nKd 0.8 0.8 0.8\nKs 0 0 0\nNs 1\nd 1\n")
lines, base = [f"mtllib {os.path.basename(mtl)}", "usemtl grey"], 1
cols = int(math.ceil(math.sqrt(flags)))
for f in range(flags):
    cx, cz, phase = (f % cols - (cols - 1) / 2) * 3.0, (f // cols) * 3.0, f * 0.7
    lines.append(f"o flag{f:04d}")
    for j in range(res + 1):
        for i in range(res + 1):
            u, v = i / res, j / res
            lines.append(f"v {cx - 1 + 2 * u:.5f} {0.5 + 1.5 * v:.5f} "
                         f"{cz + 0.25 * u * math.sin(6 * u + 2 * v + phase):.5f}")
    for j in range(res):
        for i in range(res):
            a = base + j * (res + 1) + i
            lines += [f"f {a} {a + 1} {a + res + 2}", f"f {a} {a + res + 2} {a + res + 1}"]
    base += (res + 1) ** 2
lines.append("o ground")
for x, z in ((-200, -200), (-200, 200), (200, 200), (200, -200)):
    lines.append(f"v {x} 0 {z}")
lines += [f"f {base} {base + 1} {base + 2}", f"f {base} {base + 2} {base + 3}"]
with open(out, "w") as fh:
    fh.write("\n".join(lines) + "\n")
PY
if [ "${BENCH_SCENE_ONLY:-0}" = 1 ]; then echo "$SCENE"; exit 0; fi

COMMON=(--size "$W" "$H" --spp "$SPP" --max-path-length "$LEN" --vp 0 7 -22 --vi 0 1 8 --vu 0 1 0
        --fov 40 --directionallight 0.3 -1 0.5 3 3 3 --ambientlight 0.3 0.3 0.3)

source scripts/bench_lib.sh  # best_of (the working directory is the repo root)

echo "== machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== scene: $SCENE ($((FLAGS * 2 * RES * RES + 2)) triangles), ${W}x${H}, spp $SPP, path length $LEN, best of $REPEAT"
SPP2=$((SPP * 2))
COMMON2=("${COMMON[@]}")
COMMON2[4]=$SPP2  # --spp value
PATHS=$((W * H * SPP))
# Marginal throughput: the extra CPU seconds of spp 2N over spp N buy W*H*N paths,
# free of process start, scene load and BVH build (which differ between the two).
printf '%-7s %-18s %9s %9s %11s %11s %14s %12s\n' threads renderer wall_s cpu_s "cpu_s@2xspp" render_s "Mpaths/cpu_s" "Mrays/s"
for T in 1 2; do
  read -r ew ec < <(best_of pathtracer -i "$SCENE" "${COMMON[@]}" --threads "$T" -o "$OUT/embree_t$T.ppm")
  read -r ew2 ec2 < <(best_of pathtracer -i "$SCENE" "${COMMON2[@]}" --threads "$T" -o "$OUT/embree2_t$T.ppm")
  read -r bw bc < <(best_of "$BIN" --obj "$SCENE" "${COMMON[@]}" --threads "$T" -q -o "$OUT/backlot_t$T.png")
  read -r bw2 bc2 < <(best_of "$BIN" --obj "$SCENE" "${COMMON2[@]}" --threads "$T" -q -o "$OUT/backlot2_t$T.png")
  json=$("$BIN" --obj "$SCENE" "${COMMON[@]}" --threads "$T" --repeat "$REPEAT" --json -q -o "$OUT/backlot_t$T.exr")
  field() { echo "$json" | python3 -c "import json,sys; print(json.load(sys.stdin)['$1'])"; }
  em=$(awk -v p="$PATHS" -v a="$ec" -v b="$ec2" 'BEGIN { d = b - a; if (d > 0) printf "%.2f", p / d / 1e6; else print "n/a" }')
  bm=$(awk -v p="$PATHS" -v a="$bc" -v b="$bc2" 'BEGIN { d = b - a; if (d > 0) printf "%.2f", p / d / 1e6; else print "n/a" }')
  printf '%-7s %-18s %9s %9s %11s %11s %14s %12s\n' "$T" embree-pathtracer "$ew" "$ec" "$ec2" - "$em" -
  printf '%-7s %-18s %9s %9s %11s %11s %14s %12s\n' "$T" backlot-render "$bw" "$bc" "$bc2" "$(field render_s)" "$bm" "$(field mrays_per_s)"
  echo "        backlot in-process: render CPU $(field render_cpu_s) s = $(field mpaths_per_cpu_s) Mpaths/cpu_s, $(field rays) rays"
done
echo "(images: $OUT/embree_t*.ppm, $OUT/backlot_t*.png/.exr; wall and cpu_s are whole processes incl. start and load)"
