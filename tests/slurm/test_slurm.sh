#!/usr/bin/env bash
# A real single-node Slurm cluster: a small scene submitted as synthesis + a
# 4-task render array must give every frame, pixel-identical to a local render;
# a bad scene fails synthesis and the array never runs; a resubmission after
# lost or broken frames renders only those. Skips (exit 77) where Slurm cannot run.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin="${1:-$root/build/bin}"
if [[ $(id -u) -ne 0 ]]; then echo "SKIP: Slurm needs root to start slurmctld/slurmd/munged"; exit 77; fi
for b in slurmctld slurmd munged sbatch idiff; do
  command -v $b >/dev/null || { echo "SKIP: $b not installed (scripts/setup installs it)"; exit 77; }
done
tmp=$(mktemp -d /tmp/bl_slurm.XXXXXX)
chmod 755 "$tmp"  # munged (user munge) must reach its socket inside
cleanup() { "$root/scripts/slurm-local" stop "$tmp/cluster" || true; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
conf=$("$root/scripts/slurm-local" start "$tmp/cluster") || fail "the cluster did not start (logs: $tmp/cluster/log)"
eval "$conf"

cat > "$tmp/tiny.toml" <<'TOML'
version = 1
[scene]
name = "tiny"
frames = 8
seed = 4
[[template]]
name = "flag"
source = "sample:flag"
yaw_deg = [0, 0]
material = { color = [0.8, 0.1, 0.1], two_sided = true }
[[region]]
template = "flag"
polygon = [[-3, 0], [3, 0], [3, 3], [-3, 3]]
count = 3
[[force]]
position = [0, 0, 0]
arrow = [0.8, 0.0, 0.2]
[camera]
position = [0, 2.5, -7]
look_at = [0, 1, 1]
[render]
width = 40
height = 24
spp = 2
max_depth = 3
TOML

# ---- the farm render against a local one
"$root/scripts/slurm-submit" "$tmp/tiny.toml" --chunks 4 --out "$tmp/farm" --wait || fail "array did not succeed"
"$bin/backlot-render" -q "$tmp/tiny.toml" --out "$tmp/local" >/dev/null 2>&1 || fail "local render failed"
for f in 0 1 2 3 4 5 6 7; do
  name=$(printf 'tiny.%04d.exr' $f)
  [[ -s "$tmp/farm/frames/$name" ]] || fail "frame $f missing from the farm output"
  idiff -q "$tmp/farm/frames/$name" "$tmp/local/frames/$name" >/dev/null || fail "frame $f differs from the local render"
done
for k in 1 2 3 4; do [[ -f "$tmp/farm/logs/render_$k.log" ]] || fail "no log of array task $k"; done
"$root/scripts/slurm-submit" --status "$tmp/farm" | grep -q "8 frames written" || fail "status does not count 8 frames"
echo "ok: 4-task array wrote 8 frames, identical to a local render"

# ---- lost and broken frames: a resubmission renders only those
rm "$tmp/farm/frames/tiny.0001.exr"
: > "$tmp/farm/frames/tiny.0006.exr"
rm -f "$tmp/farm/logs/render_"*.log
"$root/scripts/slurm-submit" "$tmp/tiny.toml" --chunks 4 --out "$tmp/farm" --wait || fail "resubmission failed"
rendered=$(cat "$tmp/farm/logs/render_"*.log | sed -n 's/.*rendered \([0-9]*\) frame(s).*/\1/p' | paste -sd+ | bc)
[[ "$rendered" == 2 ]] || fail "resubmission rendered $rendered frames, expected the 2 missing ones"
idiff -q "$tmp/farm/frames/tiny.0006.exr" "$tmp/local/frames/tiny.0006.exr" >/dev/null || fail "re-rendered frame 6 differs"
echo "ok: resubmission rendered only the 2 lost frames"

# ---- a bad scene fails synthesis and the array never runs
sed 's/count = 3/count = "three"/' "$tmp/tiny.toml" > "$tmp/bad.toml"
if "$root/scripts/slurm-submit" "$tmp/bad.toml" --chunks 4 --out "$tmp/bad" --wait; then fail "bad scene succeeded"; fi
grep -q "bad.toml:.*count" "$tmp/bad/logs/synth.log" || fail "synthesis log does not name the bad key"
ls "$tmp/bad/logs/render_"*.log >/dev/null 2>&1 && fail "render tasks ran after a failed synthesis"
[[ -d "$tmp/bad/frames" ]] && fail "frames written for a bad scene"
echo "ok: a bad scene failed synthesis and the array never started"
echo "1 passed, 0 failed"
