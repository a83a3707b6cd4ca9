#!/usr/bin/env bash
# Dense backgrounds (issue 14): a grove of COUNT bamboo1 clumps or COUNT flags,
# synthesized once (layered), then FRAMES frames rendered by backlot-render with
# shared instanced geometry, unless LOD=0 also with levels of detail (--lod),
# and, unless FLAT=0, with one flat scene of every instance's mesh
# (--no-instancing) under the same address-space cap.
# Reports per-frame scene update (evaluation + BVH), render time and peak RSS.
# Usage: scripts/bench_grove.sh bamboo|flag COUNT [W=1280] [H=720] [SPP=16] [FRAMES=4]
# Env: SCENE_FRAMES=24 frames of the scene; ENVIRONMENT=FILE.exr lights it with that lat-long map
# (relative to the scene file) instead of the default sky; SCENE_ONLY=1 stops after synthesis; FLAT=0 skips the flat run; LOD=0 the LOD run; RUNS="shared lod flat" picks and orders them; CAP_GB=12 caps each render's address space
# (ulimit -v); BIN_DIR=build/bin.
set -euo pipefail
cd "$(dirname "$0")/.."
KIND=${1:?bamboo or flag} COUNT=${2:?count} W=${3:-1280} H=${4:-720} SPP=${5:-16} FRAMES=${6:-4}
BIN_DIR=${BIN_DIR:-build/bin} CAP_GB=${CAP_GB:-12} FLAT=${FLAT:-1} LOD=${LOD:-1}
if [[ -z ${RUNS:-} ]]; then
  RUNS=shared
  if [[ $LOD == 1 ]]; then RUNS+=" lod"; fi
  if [[ $FLAT == 1 ]]; then RUNS+=" flat"; fi
fi
OUT=out/bench_grove
mkdir -p "$OUT"
SCENE="$OUT/${KIND}${COUNT}.toml"
# Square region holding COUNT footprints at about 40 % coverage.
python3 - "$SCENE" "$KIND" "$COUNT" "${SCENE_FRAMES:-24}" "${ENVIRONMENT:-}" <<'PY'
import math, sys
path, kind, count, frames, env = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
foot = 3.4 if kind == "bamboo" else 2.6           # metres per instance, roughly (placement keeps footprints apart)
half = math.sqrt(count * foot * foot / 0.4) / 2
if kind == "bamboo":
    tmpl = '''[[template]]
name = "bamboo1"
source = "sample:bamboo?vertices=8188&frames=300"
kind = "stationary"
material = { color = [0.35, 0.55, 0.2], two_sided = true }
'''
    name = "bamboo1"
else:
    tmpl = '''[[template]]
name = "flag"
source = "sample:flag"
kind = "stationary"
material = { color = [0.8, 0.15, 0.1], two_sided = true }
'''
    name = "flag"
with open(path, "w") as fh:
    fh.write(f'''version = 1
[scene]
name = "grove_{kind}{count}"
frames = {frames}
fps = 24
seed = 3

{tmpl}
[[region]]
template = "{name}"
polygon = [[{-half:.2f}, {-half:.2f}], [{half:.2f}, {-half:.2f}], [{half:.2f}, {half:.2f}], [{-half:.2f}, {half:.2f}]]
count = {count}

[[force]]
position = [0, 0, 0]
arrow = [0.8, 0.0, 0.2]

[camera]
position = [0, {0.12 * half + 3:.2f}, {-half - 6:.2f}]
look_at = [0, 1.5, {-half * 0.3:.2f}]
fov_deg = 50

[render]
width = 1280
height = 720
spp = 16
max_depth = 4
''' + (f'environment = "{env}"\n' if env else ''))
PY
echo "== machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); scene $SCENE"
/usr/bin/time -f "synth: %e s wall, peak RSS %M KB" "$BIN_DIR/backlot-synth" run "$SCENE" --json >"$OUT/${KIND}${COUNT}.synth.json"
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print('placed', j['placed'], 'instances', j['instances'])" "$OUT/${KIND}${COUNT}.synth.json"
if [[ -n ${SCENE_ONLY:-} ]]; then exit 0; fi
render() {  # $1 = label, rest = extra flags
  local label=$1; shift
  local log="$OUT/${KIND}${COUNT}.${label}.log"
  set +e
  ( ulimit -v $((CAP_GB * 1024 * 1024)); /usr/bin/time -f "peak_rss_kb %M wall_s %e" \
      nice -n "${NICE:-5}" "$BIN_DIR/backlot-render" "$SCENE" --frames "0-$((FRAMES - 1))" --width "$W" --height "$H" --spp "$SPP" -v "$@" ) \
      >"$log" 2>&1
  local rc=$?
  set -e
  python3 - "$log" "$label" "$rc" "$OUT/${KIND}${COUNT}" <<'PY'
import glob, re, subprocess, sys
log, label, rc, prefix = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
text = open(log).read()
rss = re.findall(r"peak_rss_kb (\d+) wall_s ([\d.]+)", text)
frames = re.findall(r"frame (\d+): shared geometry: (\d+) instance parts on (\d+) scenes \((\d+) built\), (\d+) triangles drawn, (\d+) stored, (\d+) unique, (\d+) in seams, (\d+) in blends; cache (\d+) MB", text)
print(f"-- {label}: exit {rc}" + (f", peak RSS {int(rss[-1][0]) / 1e6:.2f} GB, wall {rss[-1][1]} s" if rss else ""))
if rc != 0:
    print("   " + "\n   ".join(text.strip().splitlines()[-4:]))
lods = dict((n, (c, d, f)) for n, c, d, f in re.findall(r"frame (\d+): .*?lod: (\d+) instances coarser, (\d+) of (\d+) full-detail triangles", text))
for n, (c, d, f) in lods.items():
    print(f"   frame {n}: LOD: {c} instances coarser, {int(d)/1e6:.2f} M of {int(f)/1e6:.2f} M full-detail triangles drawn")
for f in frames:
    n, refs, dist, built, drawn, stored, uniq, seam, blend, mb = f
    print(f"   frame {n}: {refs} instance parts on {dist} BLAS ({built} built), triangles drawn {int(drawn)/1e6:.2f} M, "
          f"stored {int(stored)/1e6:.3f} M, unique {100*int(uniq)/max(1,int(drawn)):.2f} %, seams {100*int(seam)/max(1,int(drawn)):.2f} %, blends {100*int(blend)/max(1,int(drawn)):.2f} %, cache {mb} MB")
times = [(int(a), float(b), float(c)) for a, b, c in re.findall(r"frame (\d+): .*?update ([\d.e-]+) s, render ([\d.e-]+) s", text)]
cpu = dict((int(a), float(b)) for a, b in re.findall(r"frame (\d+): .*?update CPU ([\d.e-]+) s", text))
for n, u, r in times:
    print(f"   frame {n}: update {u:.3f} s" + (f" ({cpu[n]:.3f} CPU s)" if n in cpu else "") + f", render {r:.3f} s")
if times:
    later = [u for n, u, r in times[1:]] or [times[0][1]]
    print(f"   first update {times[0][1]:.3f} s, later updates max {max(later):.3f} s, "
          f"render total {sum(r for n, u, r in times):.2f} s, update+render total {sum(u + r for n, u, r in times):.2f} s")
PY
}
echo "== load before the renders $(cut -d' ' -f1-3 /proc/loadavg)"
for run in $RUNS; do
  case $run in
    shared) render shared --no-lod ;;
    lod) render lod --lod ;;
    flat) render flat --no-instancing ;;
  esac
  echo "   (load after $run: $(cut -d' ' -f1-3 /proc/loadavg))"
done
