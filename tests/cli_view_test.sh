#!/usr/bin/env bash
# End-to-end test of the orientation, floor and lighting options every rendering command takes
# (--up, --floor, --light; src/cli/cli_scene_options.h). Images are measured with
# tests/png_shape.py: the box of the pixels that are not background and the widths of its top
# and bottom quarters. Usage: cli_view_test.sh PATH/TO/ibrac
set -uo pipefail
ibrac="${1:?usage: cli_view_test.sh PATH/TO/ibrac}"
here="$(cd "$(dirname "$0")" && pwd)"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/ibrac-cli-view.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# render NAME ARGS...: renders a small fast frame to $tmp/NAME.png, reports a failure.
render() {
  local name="$1"; shift
  "$ibrac" render --size 96x96 --quality fast "$@" -o "$tmp/$name.png" >"$tmp/out" 2>"$tmp/err" ||
    fail "render $name ($*): $(head -n2 "$tmp/err")"
}
# shape NAME: sets w h count x0 y0 x1 y1 top bottom of $tmp/NAME.png.
shape() {
  read -r w h count x0 y0 x1 y1 top bottom < <(python3 "$here/png_shape.py" "$tmp/$1.png")
  tall=$((y1 - y0 + 1)); wide=$((x1 - x0 + 1))
}
# expect_usage DESCRIPTION WORD CMD...: exit 2, one line on stderr naming WORD.
expect_usage() {
  local what="$1" word="$2"; shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  [ "$rc" -eq 2 ] || fail "$what: exit $rc, expected 2"
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "$what: expected one line on stderr: $(cat "$tmp/err")"
  grep -qF -- "$word" "$tmp/err" || fail "$what: stderr does not name '$word': $(cat "$tmp/err")"
}

# A Z-up part: a 2x2 slab at z 0..0.5 with a 0.6x0.6 tower on it up to z = 5. Upright, it is
# taller than wide and widest at the bottom.
python3 - "$tmp/tower.stl" <<'PY'
import sys
def box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = [(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)]
    faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    for a, b, c, d in faces:
        for t in ((a, b, c), (a, c, d)):
            yield [v[i] for i in t]
with open(sys.argv[1], 'w') as f:
    f.write('solid tower\n')
    for tri in list(box((-1, -1, 0), (1, 1, 0.5))) + list(box((-0.3, -0.3, 0.5), (0.3, 0.3, 5))):
        f.write(' facet normal 0 0 0\n  outer loop\n')
        for p in tri:
            f.write('   vertex %g %g %g\n' % p)
        f.write('  endloop\n endfacet\n')
    f.write('endsolid tower\n')
PY

render up_z --scene "$tmp/tower.stl" --up z --floor off
shape up_z
[ "$tall" -gt $((wide * 3 / 2)) ] || fail "--up z: the tower should stand (box ${wide}x${tall})"
[ "$bottom" -gt $((top * 2)) ] || fail "--up z: the slab should be at the bottom (top $top, bottom $bottom)"

render up_minus_z --scene "$tmp/tower.stl" --up -z --floor off
shape up_minus_z
[ "$tall" -gt $((wide * 3 / 2)) ] || fail "--up -z: the tower should stand (box ${wide}x${tall})"
[ "$top" -gt $((bottom * 2)) ] || fail "--up -z: the slab should be on top (top $top, bottom $bottom)"

# Default (y up): the slab faces the camera like a wall, the tower points at the camera and,
# seen from above, covers less than the slab's width below it.
render up_y --scene "$tmp/tower.stl" --floor off
shape up_y
[ "$top" -gt "$bottom" ] || fail "default --up y: expected the slab facing the camera (top $top, bottom $bottom)"
cmp -s "$tmp/up_y.png" "$tmp/up_z.png" && fail "--up z: same image as the default"

# The floor, on by default, is wider than the standing part: it widens the picture.
render floor_on --scene "$tmp/tower.stl" --up z
shape floor_on
[ "$wide" -gt "$tall" ] || fail "--floor on: expected the wide floor (box ${wide}x${tall})"
render floor_default --scene "$tmp/tower.stl" --up z --floor on
cmp -s "$tmp/floor_on.png" "$tmp/floor_default.png" || fail "--floor on is not the default"

# A headlight changes the shading, for meshes and volumes; the silhouette stays.
render fixed_mesh --scene "$tmp/tower.stl" --up z --floor off --light fixed
cmp -s "$tmp/fixed_mesh.png" "$tmp/up_z.png" || fail "--light fixed is not the default"
render head_mesh --scene "$tmp/tower.stl" --up z --floor off --light headlight
cmp -s "$tmp/fixed_mesh.png" "$tmp/head_mesh.png" && fail "--light headlight: mesh image unchanged"
shape head_mesh
[ "$tall" -gt $((wide * 3 / 2)) ] || fail "--light headlight moved the mesh"
render fixed_volume --scene builtin:volume
render head_volume --scene builtin:volume --light headlight
cmp -s "$tmp/fixed_volume.png" "$tmp/head_volume.png" && fail "--light headlight: volume image unchanged"

# Volumes turn too: -y is upside down, so the picture is the default one mirrored vertically
# only if the volume were symmetric; it is not, so the images differ but keep the box size.
render volume_down --scene builtin:volume --up -y
cmp -s "$tmp/fixed_volume.png" "$tmp/volume_down.png" && fail "--up -y: volume image unchanged"

# Every rendering command takes them.
"$ibrac" encode --scene "$tmp/tower.stl" --up z --floor off --light headlight --quality fast \
  --size 64x64 --path orbit --frames 2 -o "$tmp/tower.ibrac" >"$tmp/out" 2>"$tmp/err" ||
  fail "encode with --up/--floor/--light: $(head -n2 "$tmp/err")"
for cmd in render encode serve; do
  "$ibrac" "$cmd" --help >"$tmp/help" 2>&1
  for opt in --up --floor --light; do
    grep -q -- "$opt" "$tmp/help" || fail "$cmd --help does not list $opt"
  done
done

expect_usage "--up w" "--up" "$ibrac" render --up w -o "$tmp/x.png"
expect_usage "--floor maybe" "--floor" "$ibrac" render --floor maybe -o "$tmp/x.png"
expect_usage "--light sun" "--light" "$ibrac" render --light sun -o "$tmp/x.png"
expect_usage "encode --up w" "--up" "$ibrac" encode --up w -o "$tmp/x.ibrac"

if [ "$failures" -ne 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "cli_view: all checks passed"
