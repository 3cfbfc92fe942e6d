#!/usr/bin/env bash
# End-to-end test of `ibrac render` and of the options every rendering command shares
# (src/cli/cli_scene_options.h). Usage: cli_render_test.sh PATH/TO/ibrac
set -uo pipefail
ibrac="${1:?usage: cli_render_test.sh PATH/TO/ibrac}"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/ibrac-cli-render.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect_ok DESCRIPTION CMD...: the command exits 0.
expect_ok() {
  local what="$1"; shift
  if ! "$@" >"$tmp/out" 2>"$tmp/err"; then
    fail "$what: exit $? ($(head -n3 "$tmp/err"))"
    return 1
  fi
}

# expect_error DESCRIPTION WORD CMD...: the command exits non-zero with exactly one line on
# stderr that starts with "ibrac: " and contains WORD (the option or file it is about).
expect_error() {
  local what="$1" word="$2"; shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  [ "$rc" -ne 0 ] || { fail "$what: exit 0, expected an error"; return; }
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "$what: expected one line on stderr, got: $(cat "$tmp/err")"
  grep -q '^ibrac: ' "$tmp/err" || fail "$what: stderr does not start with 'ibrac: ': $(cat "$tmp/err")"
  grep -qF -- "$word" "$tmp/err" || fail "$what: stderr does not name '$word': $(cat "$tmp/err")"
}

# is_png FILE W H: FILE is a PNG of W x H pixels (IHDR read with od, no other tool needed).
is_png() {
  [ -s "$1" ] || return 1
  [ "$(od -An -tx1 -N8 "$1" | tr -d ' \n')" = "89504e470d0a1a0a" ] || return 1
  local w h
  w=$(od -An -tu1 -j16 -N4 "$1" | awk '{print $1*16777216 + $2*65536 + $3*256 + $4}')
  h=$(od -An -tu1 -j20 -N4 "$1" | awk '{print $1*16777216 + $2*65536 + $3*256 + $4}')
  [ "$w" = "$2" ] && [ "$h" = "$3" ]
}

expect_ok "ibrac --help" "$ibrac" --help && grep -q render "$tmp/out" || fail "--help lists no render"
expect_ok "ibrac render --help" "$ibrac" render --help && {
  for opt in --scene --size --quality --path --frames --step --camera --sample-step --ao; do
    grep -qF -- "$opt" "$tmp/out" || fail "render --help does not mention $opt"
  done
}

for scene in builtin:volume builtin:mesh; do
  dir="$tmp/${scene#builtin:}"
  if expect_ok "$scene orbit" "$ibrac" render --scene "$scene" --size 64x48 --quality fast \
      --path orbit --frames 3 -o "$dir"; then
    n=$(find "$dir" -name 'frame_*.png' | wc -l)
    [ "$n" -eq 3 ] || fail "$scene orbit: $n PNG files, expected 3"
    for f in frame_0000.png frame_0001.png frame_0002.png; do
      is_png "$dir/$f" 64 48 || fail "$scene orbit: $dir/$f is not a 64x48 PNG"
    done
    grep -q "time per frame: .* ms (mean), .* ms (median)" "$tmp/out" ||
      fail "$scene orbit: no time per frame in: $(cat "$tmp/out")"
    grep -qF "$dir" "$tmp/out" || fail "$scene orbit: output does not say where the files are"
    cmp -s "$dir/frame_0000.png" "$dir/frame_0001.png" && fail "$scene orbit: frames 0 and 1 equal"
  fi
done

if expect_ok "single frame" "$ibrac" render --scene builtin:mesh --size 40x30 --quality fast \
    -o "$tmp/one.png"; then
  is_png "$tmp/one.png" 40 30 || fail "single frame: one.png is not a 40x30 PNG"
fi
if expect_ok "--camera" "$ibrac" render --size 32x32 --quality fast \
    --camera "eye=0,0.5,4;target=0,0,0;fov=30" -o "$tmp/cam.png"; then
  is_png "$tmp/cam.png" 32 32 || fail "--camera: cam.png is not a 32x32 PNG"
fi

echo '{"not a scene": 1}' >"$tmp/scene.xyz"
expect_error "bad --size" --size "$ibrac" render --size 0x64 -o "$tmp/x.png"
expect_error "garbage --size" --size "$ibrac" render --size big -o "$tmp/x.png"
expect_error "huge --size" --size "$ibrac" render --size 9000x10 -o "$tmp/x.png"
expect_error "missing scene file" "$tmp/nope.den" "$ibrac" render --scene "$tmp/nope.den" -o "$tmp/x.png"
expect_error "unknown format" "$tmp/scene.xyz" "$ibrac" render --scene "$tmp/scene.xyz" -o "$tmp/x.png"
expect_error "broken --camera" --camera "$ibrac" render --size 16x16 --camera "eye=1,2;target=0,0,0" -o "$tmp/x.png"
expect_error "eye == target" --camera "$ibrac" render --size 16x16 --camera "eye=1,1,1;target=1,1,1" -o "$tmp/x.png"
expect_error "--camera and --path" --camera "$ibrac" render --size 16x16 --path orbit --camera "eye=0,0,1;target=0,0,0"
expect_error "bad --quality" --quality "$ibrac" render --quality best -o "$tmp/x.png"
expect_error "unknown --path" --path "$ibrac" render --size 16x16 --path spiral -o "$tmp/d"
# Raw volumes: the loader names the fields it was given, the CLI adds the flags they came from.
for i in $(seq 0 23); do printf "\\$(printf '%03o' $((i * 10)))"; done >"$tmp/tiny.raw"
expect_ok "raw volume" "$ibrac" render --scene "$tmp/tiny.raw" --dims 4x3x2 --size 16x16 \
  --quality fast -o "$tmp/raw.png" && { is_png "$tmp/raw.png" 16 16 || fail "raw volume: no PNG"; }
expect_error "raw without --dims" --dims "$ibrac" render --scene "$tmp/tiny.raw" -o "$tmp/x.png"
expect_error "raw of another size" "needs 36 bytes but the file holds 24 (read as --dims 4x3x3" \
  "$ibrac" render --scene "$tmp/tiny.raw" --dims 4x3x3 -o "$tmp/x.png"
expect_error "raw of another type" "--type uint16" \
  "$ibrac" render --scene "$tmp/tiny.raw" --dims 4x3x2 --type uint16 -o "$tmp/x.png"
[ -e "$tmp/x.png" ] && fail "a failed render left $tmp/x.png behind"

if [ "$failures" -ne 0 ]; then
  echo "cli_render: $failures failure(s)"
  exit 1
fi
echo "cli_render: all checks passed"
