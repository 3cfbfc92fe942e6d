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

# expect_error DESCRIPTION CODE WORD CMD...: the command exits with CODE (README: 1 the work
# failed, 2 a bad command line) and exactly one line on stderr that starts with "ibrac: " and
# contains WORD (the option or file it is about).
expect_error() {
  local what="$1" code="$2" word="$3"; shift 3
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  [ "$rc" -eq "$code" ] || fail "$what: exit $rc, expected $code"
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
  for opt in --scene --size --quality --path --frames --step --turns --camera --sample-step --ao \
      --codec --crf --fps; do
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

# A video of the path: -o FILE.mp4 (H.264), .webm (VP9), .ivf (AV1); ffprobe counts the frames.
# --turns 1 at 30 degrees a frame is 12 frames.
for out in fly.mp4 fly.webm fly.ivf; do
  if expect_ok "-o $out" "$ibrac" render --size 64x48 --quality fast --path orbit --turns 1 \
      --step 30 -o "$tmp/$out"; then
    if command -v ffprobe >/dev/null; then
      got=$(ffprobe -v error -count_frames -select_streams v:0 \
        -show_entries stream=codec_name,width,height,nb_read_frames -of csv=p=0 "$tmp/$out")
      want=$(case "$out" in *.mp4) echo h264 ;; *.webm) echo vp9 ;; *) echo av1 ;; esac)
      [ "$got" = "$want,64,48,12" ] || fail "-o $out: ffprobe reads '$got', expected '$want,64,48,12'"
    fi
  fi
done
expect_ok "--codec av1 in .mp4 at --crf 40" "$ibrac" render --size 32x32 --quality fast \
  --path orbit --frames 3 --codec av1 --crf 40 -o "$tmp/av1.mp4"
if command -v ffprobe >/dev/null; then
  got=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=codec_name,nb_read_frames \
    -of csv=p=0 "$tmp/av1.mp4")
  [ "$got" = "av1,3" ] || fail "--codec av1 -o av1.mp4: ffprobe reads '$got'"
fi
expect_error "odd size for h264" 2 --size "$ibrac" render --size 33x32 -o "$tmp/odd.mp4"
expect_error "--crf beyond h264's scale" 2 --crf "$ibrac" render --size 32x32 --crf 60 -o "$tmp/x.mp4"
expect_error "--crf without a video" 2 --crf "$ibrac" render --size 32x32 --crf 20 -o "$tmp/x.png"
expect_error "h264 in .ivf" 2 "-o" "$ibrac" render --size 32x32 --codec h264 -o "$tmp/x.ivf"
expect_error "--turns on swing" 2 --turns "$ibrac" render --size 16x16 --path swing --turns 1 -o "$tmp/d"
expect_error "--turns with --frames and --step" 2 --turns "$ibrac" render --size 16x16 --path orbit \
  --turns 1 --frames 10 --step 3 -o "$tmp/d"
expect_error "--turns without --path" 2 --turns "$ibrac" render --size 16x16 --turns 1 -o "$tmp/x.png"
[ -e "$tmp/x.mp4" ] || [ -e "$tmp/odd.mp4" ] && fail "a refused video left a file behind"

echo '{"not a scene": 1}' >"$tmp/scene.xyz"
printf '0 0 0 0 0\n0.5 1 1 oops 1\n' >"$tmp/bad.tf"
echo '{"keyframes": [{"frame": 0, "eye": [0, 0, 4]}]}' >"$tmp/bad.json"
# A bad command line: exit 2.
expect_error "bad --size" 2 --size "$ibrac" render --size 0x64 -o "$tmp/x.png"
expect_error "garbage --size" 2 --size "$ibrac" render --size big -o "$tmp/x.png"
expect_error "huge --size" 2 --size "$ibrac" render --size 9000x10 -o "$tmp/x.png"
expect_error "--ao not a number" 2 --ao "$ibrac" render --ao many -o "$tmp/x.png"
expect_error "unknown option" 2 --colour "$ibrac" render --colour red -o "$tmp/x.png"
expect_error "broken --camera" 2 --camera "$ibrac" render --size 16x16 --camera "eye=1,2;target=0,0,0" -o "$tmp/x.png"
expect_error "eye == target" 2 --camera "$ibrac" render --size 16x16 --camera "eye=1,1,1;target=1,1,1" -o "$tmp/x.png"
expect_error "--camera and --path" 2 --camera "$ibrac" render --size 16x16 --path orbit --camera "eye=0,0,1;target=0,0,0"
expect_error "bad --quality" 2 --quality "$ibrac" render --quality best -o "$tmp/x.png"
expect_error "unknown --path" 2 --path "$ibrac" render --size 16x16 --path spiral -o "$tmp/d"
expect_error "--frames 0" 2 --frames "$ibrac" render --size 16x16 --path orbit --frames 0 -o "$tmp/d"
expect_error "--tf preset that does not exist" 2 nosuch "$ibrac" render --size 16x16 --tf nosuch -o "$tmp/x.png"
# The work failed (a data file is missing or broken): exit 1.
expect_error "missing scene file" 1 "$tmp/nope.den" "$ibrac" render --scene "$tmp/nope.den" -o "$tmp/x.png"
expect_error "unknown format" 1 "$tmp/scene.xyz" "$ibrac" render --scene "$tmp/scene.xyz" -o "$tmp/x.png"
expect_error "bad .tf file" 1 "$tmp/bad.tf" "$ibrac" render --size 16x16 --tf "$tmp/bad.tf" -o "$tmp/x.png"
expect_error "missing .tf file" 1 "$tmp/none.tf" "$ibrac" render --size 16x16 --tf "$tmp/none.tf" -o "$tmp/x.png"
expect_error "bad key-frame file" 1 "$tmp/bad.json" "$ibrac" render --size 16x16 --path "$tmp/bad.json" -o "$tmp/d"
expect_error "missing key-frame file" 1 "$tmp/none.json" "$ibrac" render --size 16x16 --path "$tmp/none.json" -o "$tmp/d"
# Raw volumes: the loader names the fields it was given, the CLI adds the flags they came from.
for i in $(seq 0 23); do printf "\\$(printf '%03o' $((i * 10)))"; done >"$tmp/tiny.raw"
expect_ok "raw volume" "$ibrac" render --scene "$tmp/tiny.raw" --dims 4x3x2 --size 16x16 \
  --quality fast -o "$tmp/raw.png" && { is_png "$tmp/raw.png" 16 16 || fail "raw volume: no PNG"; }
expect_error "raw without --dims" 1 --dims "$ibrac" render --scene "$tmp/tiny.raw" -o "$tmp/x.png"
expect_error "raw of another size" 1 "needs 36 bytes but the file holds 24 (read as --dims 4x3x3" \
  "$ibrac" render --scene "$tmp/tiny.raw" --dims 4x3x3 -o "$tmp/x.png"
expect_error "raw of another type" 1 "--type uint16" \
  "$ibrac" render --scene "$tmp/tiny.raw" --dims 4x3x2 --type uint16 -o "$tmp/x.png"
[ -e "$tmp/x.png" ] && fail "a failed render left $tmp/x.png behind"

if [ "$failures" -ne 0 ]; then
  echo "cli_render: $failures failure(s)"
  exit 1
fi
echo "cli_render: all checks passed"
