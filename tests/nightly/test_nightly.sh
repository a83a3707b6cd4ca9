#!/usr/bin/env bash
# scripts/nightly end to end: a batch with a good and a bad scene renders the
# good one, reports the bad one and exits non-zero; a rerun renders only what
# is missing or broken.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d /tmp/bl_nightly.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cat > "$tmp/tiny.toml" <<'TOML'
version = 1
[scene]
name = "tiny"
frames = 4
[[template]]
name = "flag"
source = "sample:flag"
[[region]]
template = "flag"
polygon = [[-3, 0], [3, 0], [3, 3], [-3, 3]]
count = 2
[camera]
position = [0, 2.5, -7]
look_at = [0, 1, 1]
[render]
width = 32
height = 20
spp = 1
TOML
printf 'version = 1\n[scene]\nframes = 0\n' > "$tmp/broken.toml"
cat > "$tmp/batch.toml" <<'TOML'
[[scene]]
file = "tiny.toml"
out = "out/tiny"
spp = 2
[[scene]]
file = "broken.toml"
out = "out/broken"
TOML
set +e
"$root/scripts/nightly" "$tmp/batch.toml" --logs "$tmp/logs" > "$tmp/first.txt"
rc=$?
set -e
cat "$tmp/first.txt"
[[ $rc -ne 0 ]] || fail "a failed scene must give a non-zero exit"
grep -Eq '^tiny +4 +0 .* ok' "$tmp/first.txt" || fail "tiny should render 4 frames"
grep -q '^broken .*synthesis failed' "$tmp/first.txt" || fail "broken should fail in synthesis"
grep -q 'broken.toml:3' "$tmp/logs/broken.log" || fail "the log should name the bad line"
[[ $(ls "$tmp/out/tiny/frames"/*.exr | wc -l) == 4 ]] || fail "4 frames expected"

# rerun after losing one frame and breaking another
rm "$tmp/out/tiny/frames/tiny.0001.exr"
: > "$tmp/out/tiny/frames/tiny.0002.exr"
printf '[[scene]]\nfile = "tiny.toml"\nout = "out/tiny"\nspp = 2\n' > "$tmp/batch.toml"
"$root/scripts/nightly" "$tmp/batch.toml" --logs "$tmp/logs" > "$tmp/second.txt" || fail "rerun failed"
cat "$tmp/second.txt"
grep -Eq '^tiny +2 +2 .* ok' "$tmp/second.txt" || fail "the rerun should render 2 and skip 2"
echo "1 passed, 0 failed"
