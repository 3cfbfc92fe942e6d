#!/usr/bin/env bash
# The video transports of `ibrac encode`, `decode` and `info` end to end (issue 8,
# docs/video-stream.md): each transport encodes a short path, decode's hashes equal encode's,
# info names the codec, ffprobe reads --video-out with every frame, --transport ibrac is
# byte for byte the default stream, and damage and misuse give one line and the right exit code.
set -u
ibrac="$1"
here="$(dirname "$(realpath "$0")")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0
check() {  # check "what" command...
  local what="$1"; shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; failures=$((failures + 1)); fi
}
common=(--scene builtin:volume --quality fast --size 64x48 --path orbit --frames 6)

"$ibrac" encode "${common[@]}" -o "$tmp/default.ibrac" > /dev/null 2>&1
"$ibrac" encode "${common[@]}" --transport ibrac -o "$tmp/ibrac.ibrac" > /dev/null 2>&1
check "--transport ibrac is the default stream, byte for byte" cmp -s "$tmp/default.ibrac" "$tmp/ibrac.ibrac"
"$ibrac" encode "${common[@]}" -o "$tmp/s.ibrac" --stats "$tmp/s.stats" > /dev/null 2>&1
check "ibrac stats carry rendered_fraction" grep -q '"frame":1,"type":"P".*"rendered_fraction":0\.[0-9]*' "$tmp/s.stats"

for t in av1 vp9 h264; do
  case $t in h264) out=mp4 ;; vp9) out=ivf ;; *) out=webm ;; esac
  # References behind (as `serve` places them): frame 0 is the first reference.
  "$ibrac" encode "${common[@]}" --transport $t --crf 30 --reference-placement behind \
    -o "$tmp/$t.ibrv" --stats "$tmp/$t.stats" \
    --hashes "$tmp/$t.enc" --video-out "$tmp/$t.$out" > "$tmp/$t.out" 2>&1
  check "$t: encode exits 0" test $? -eq 0
  check "$t: the summary counts bits per pixel and the rendered fraction" \
    bash -c "grep -q '$t video stream, 6 frames' '$tmp/$t.out' && grep -q 'bits/pixel/frame, median rendered fraction' '$tmp/$t.out'"
  check "$t: stats have one line per frame" test "$(wc -l < "$tmp/$t.stats")" -eq 6
  check "$t: stats carry rendered_fraction, key and the video times" \
    grep -q '"frame":0,"type":"I".*"rendered_fraction":1.000000.*"key":true,"preview_depth":true,"preview_depth_bytes":[1-9][0-9]*,.*"video_encode_ms":[0-9.]*,"video_decode_ms":[0-9.]*' "$tmp/$t.stats"
  check "$t: P-frames ray-cast a fraction of the pixels" grep -q '"type":"P".*"rendered_fraction":0\.0.*"key":false' "$tmp/$t.stats"
  "$ibrac" decode "$tmp/$t.ibrv" -o "$tmp/$t.frames" --hashes "$tmp/$t.dec" --stats "$tmp/$t.dstats" > /dev/null 2>&1
  check "$t: decode exits 0" test $? -eq 0
  check "$t: decoder hashes equal encoder hashes" cmp -s "$tmp/$t.enc" "$tmp/$t.dec"
  check "$t: decode wrote 6 PNG files" test "$(ls "$tmp/$t.frames"/frame_*.png | wc -l)" -eq 6
  check "$t: decode stats give preview_depth_bytes and video_decode_ms" grep -q '"frame":0,"type":"video".*"preview_depth_bytes":[1-9][0-9]*,"key":true,"video_decode_ms"' "$tmp/$t.dstats"
  "$ibrac" info "$tmp/$t.ibrv" > "$tmp/$t.info" 2>&1
  check "$t: info names the codec" grep -q "ibrac video stream version 2, 64x48, codec $t" "$tmp/$t.info"
  check "$t: info lists 6 video records and the first reference's depth" \
    bash -c "test \$(grep -cE '^ +[0-9]+ video .* -( |$)' '$tmp/$t.info') -eq 6 && grep -qE '^ +0 preview depth .*\[1/8, 4 bits dropped\]' '$tmp/$t.info'"
  frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$tmp/$t.$out")
  check "$t: ffprobe reads all 6 frames of --video-out .$out" test "$frames" = "6"
  space=$(ffprobe -v error -select_streams v:0 -show_entries stream=color_space,color_range -of csv=p=0 "$tmp/$t.$out")
  check "$t: --video-out says BT.709 limited range" test "$space" = "tv,bt709"
done

# --preview-scale: the record says it, the depth costs less, the video is the same.
"$ibrac" encode "${common[@]}" --transport av1 --crf 30 --reference-placement behind --preview-scale 2 -o "$tmp/s2.ibrv" \
  --hashes "$tmp/s2.enc" --stats "$tmp/s2.stats" > /dev/null 2>&1
"$ibrac" encode "${common[@]}" --transport av1 --crf 30 --reference-placement behind --preview-scale 8 -o "$tmp/s8.ibrv" \
  --hashes "$tmp/s8.enc" --stats "$tmp/s8.stats" > /dev/null 2>&1
"$ibrac" encode "${common[@]}" --transport av1 --crf 30 --reference-placement behind --preview-scale 1 -o "$tmp/s1.ibrv" \
  --stats "$tmp/s1.stats" > /dev/null 2>&1
"$ibrac" info "$tmp/s8.ibrv" > "$tmp/s8.info" 2>&1
check "--preview-scale 8: info shows the scale" grep -qE '^ +0 preview depth .*\[1/8, 4 bits dropped\]' "$tmp/s8.info"
depth_of() { grep -o '"preview_depth_bytes":[0-9]*' "$1" | head -1 | cut -d: -f2; }
check "--preview-scale 8: less depth than 1" test "$(depth_of "$tmp/s8.stats")" -lt "$(depth_of "$tmp/s1.stats")"
check "--preview-scale 8: the same video frames" cmp -s "$tmp/s8.enc" "$tmp/av1.enc"
check "--preview-scale 8 is the default" cmp -s "$tmp/s8.ibrv" "$tmp/av1.ibrv"
check "--preview-scale 2: more depth than the default 8" test "$(depth_of "$tmp/s2.stats")" -gt "$(depth_of "$tmp/av1.stats")"
"$ibrac" decode "$tmp/s8.ibrv" -o "$tmp/s8.frames" > /dev/null 2>&1
check "--preview-scale 8: decodes" test $? -eq 0
"$ibrac" encode "${common[@]}" --transport av1 --preview-scale 3 -o "$tmp/x.ibrv" > /dev/null 2>&1
check "--preview-scale 3: exit 2" test $? -eq 2
"$ibrac" encode "${common[@]}" --transport av1 --reference-placement behind --preview-drop-bits 0 -o "$tmp/k0.ibrv" \
  --stats "$tmp/k0.stats" > /dev/null 2>&1
check "--preview-drop-bits 0: more depth bytes than the default 4" \
  test "$(depth_of "$tmp/k0.stats")" -gt "$(depth_of "$tmp/av1.stats")"
"$ibrac" encode "${common[@]}" --transport av1 --depth-bits 10 --preview-drop-bits 3 -o "$tmp/x.ibrv" > /dev/null 2> "$tmp/k3.err"
check "--preview-drop-bits beyond --depth-bits - 8: exit 2, one line" \
  bash -c "test $? -eq 2 && test \$(wc -l < '$tmp/k3.err') -eq 1"

# --preview-spacing (default 20 degrees): references behind, every 2nd frame at --max-angle 4
# and 3 degrees a frame; a new reference's depth goes out only when the last one sent is more
# than the spacing away, so with the default the frames carrying depth are more than 20
# degrees (6 frames) apart, and with --preview-spacing 0 every reference carries its depth.
sp=(--scene builtin:volume --quality fast --size 64x48 --path orbit --frames 16 --step 3
    --transport av1 --crf 40 --reference-placement behind --max-angle 4)
"$ibrac" encode "${sp[@]}" -o "$tmp/sp.ibrv" --stats "$tmp/sp.stats" > /dev/null 2>&1
"$ibrac" encode "${sp[@]}" --preview-spacing 0 -o "$tmp/sp0.ibrv" --stats "$tmp/sp0.stats" > /dev/null 2>&1
depth_frames() { grep '"preview_depth":true' "$1" | grep -o '"frame":[0-9]*' | cut -d: -f2 | tr '\n' ' '; }
ref_frames() { grep '"type":"I"' "$1" | grep -o '"frame":[0-9]*' | cut -d: -f2 | tr '\n' ' '; }
check "--preview-spacing 0: every reference carries its depth" \
  bash -c "test '$(depth_frames "$tmp/sp0.stats")' = '$(ref_frames "$tmp/sp0.stats")' && test $(ref_frames "$tmp/sp0.stats" | wc -w) -ge 5"
check "--preview-spacing default 20: depth only on references more than 20 degrees from the last" \
  python3 -c "
f = [int(x) for x in '$(depth_frames "$tmp/sp.stats")'.split()]
r = [int(x) for x in '$(ref_frames "$tmp/sp.stats")'.split()]
want, last = [], None
for x in r:
    if last is None or 3 * (x - last) > 20: want.append(x); last = x
assert f == want and len(f) >= 2, (f, want)"

# Version 1 of the video stream is refused as unsupported.
python3 - "$tmp/av1.ibrv" "$tmp/v1.ibrv" <<'PY'
import struct, sys, zlib
b = bytearray(open(sys.argv[1], 'rb').read())
b[4:6] = struct.pack('<H', 1)
b[76:80] = struct.pack('<I', zlib.crc32(bytes(b[:76])))
open(sys.argv[2], 'wb').write(b)
PY
"$ibrac" decode "$tmp/v1.ibrv" -o "$tmp/v1.frames" > /dev/null 2> "$tmp/v1.err"
check "video stream version 1: exit 1, one line saying unsupported version" \
  bash -c "test $? -eq 1 && test \$(wc -l < '$tmp/v1.err') -eq 1 && grep -q 'version 1 at byte 4; this decoder reads version 2' '$tmp/v1.err'"

# References centered (the default, with --max-angle 4): 6 frames 2 degrees apart, at most 4
# degrees from their reference, so frame 2's reference serves frames 0-4 and frame 5 has its
# own; frame 2's is rendered first, frames 0-1 are predicted from ahead of them, and its depth
# goes out with frame 2's picture.
"$ibrac" encode "${common[@]}" --transport vp9 -o "$tmp/c.ibrv" --stats "$tmp/c.stats" \
  --hashes "$tmp/c.enc" > /dev/null 2>&1
check "centered: encode exits 0" test $? -eq 0
check "centered: frame 0 is predicted (from frame 2's reference) and a video key frame" \
  grep -q '"frame":0,"type":"P".*"key":true' "$tmp/c.stats"
check "centered: frame 2 shows the reference, ray-cast whole, with its depth" \
  grep -q '"frame":2,"type":"I".*"rendered_fraction":1.000000.*"preview_depth":true' "$tmp/c.stats"
check "centered: references at frames 2 and 5 only" \
  test "$(grep '"type":"I"' "$tmp/c.stats" | grep -o '"frame":[0-9]*' | tr '\n' ' ')" = '"frame":2 "frame":5 '
"$ibrac" decode "$tmp/c.ibrv" -o "$tmp/c.frames" --hashes "$tmp/c.dec" > /dev/null 2>&1
check "centered: decoder hashes equal encoder hashes" cmp -s "$tmp/c.enc" "$tmp/c.dec"
"$ibrac" encode "${common[@]}" --reference-placement centered -o "$tmp/x.ibrac" > /dev/null 2>&1
check "--reference-placement without a video transport: exit 2" test $? -eq 2

# A damaged video packet: reported, the frames after it wait for a key frame, exit 1.
PYTHONPATH="$here/../bench/video" python3 - "$tmp/av1.ibrv" "$tmp/damaged.ibrv" <<'PY'
import sys
from ibrv_parts import records
b = bytearray(open(sys.argv[1], 'rb').read())
video = [r['payload'] for r in records(b) if r['kind'] == 3]
b[video[2] + 10] ^= 0x40
open(sys.argv[2], 'wb').write(b)
PY
"$ibrac" decode "$tmp/damaged.ibrv" -o "$tmp/damaged.frames" > /dev/null 2> "$tmp/damaged.err"
code=$?
check "damaged video record: decode exits 1" test $code -eq 1
check "damaged video record: the error names the byte offset" grep -q "at byte [0-9]*: checksum mismatch" "$tmp/damaged.err"
check "damaged video record: frames before it are written, later ones wait for a key frame" \
  bash -c "test -f '$tmp/damaged.frames/frame_0001.png' && ! test -f '$tmp/damaged.frames/frame_0003.png'"

# Misuse.
"$ibrac" encode "${common[@]}" --crf 30 -o "$tmp/x.ibrac" > /dev/null 2> "$tmp/crf.err"
check "--crf without a video transport: exit 2, one line" bash -c "test $? -eq 2 && test \$(wc -l < '$tmp/crf.err') -eq 1"
"$ibrac" encode "${common[@]}" --transport hevc -o "$tmp/x.ibrac" > /dev/null 2>&1
check "unknown transport: exit 2" test $? -eq 2
"$ibrac" encode "${common[@]}" --transport h264 --video-out "$tmp/x.ivf" -o "$tmp/x.ibrv" > /dev/null 2> "$tmp/ivf.err"
check "H.264 in .ivf: exit 2 naming the containers" bash -c "test $? -eq 2 && grep -q '.mp4' '$tmp/ivf.err'"
"$ibrac" encode "${common[@]}" --transport h264 --size 63x48 -o "$tmp/x.ibrv" > /dev/null 2> "$tmp/odd.err"
check "H.264 with an odd width: exit 2" test $? -eq 2
head -c 60 "$tmp/vp9.ibrv" > "$tmp/short.ibrv"
"$ibrac" info "$tmp/short.ibrv" > /dev/null 2> "$tmp/short.err"
check "truncated video header: exit 1, one line" bash -c "test $? -eq 1 && test \$(wc -l < '$tmp/short.err') -eq 1 && grep -q truncated '$tmp/short.err'"

if [ $failures -ne 0 ]; then echo "$failures check(s) failed"; exit 1; fi
echo "all video CLI checks passed"
