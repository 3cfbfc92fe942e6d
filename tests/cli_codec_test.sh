#!/usr/bin/env bash
# `ibrac encode`, `decode` and `info` end to end, as a user runs them: the decoder's hashes
# equal the encoder's, the stats files have the promised fields, a damaged stream is reported
# and decoded around, and bad input gives one line and a meaningful exit code.
set -u
ibrac="$1"
version="$2"  # project(VERSION ...) of the root CMakeLists.txt
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0
check() {  # check "what" command...
  local what="$1"; shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; failures=$((failures + 1)); fi
}

check "--version prints the project's version" test "$("$ibrac" --version)" = "ibrac $version"
"$ibrac" encode --help > "$tmp/help" 2>&1
check "encode --help explains the options" grep -q -- "--tolerance" "$tmp/help"
check "decode --help explains the options" bash -c "'$ibrac' decode --help | grep -q -- '--hashes'"

for scene in builtin:volume builtin:mesh; do
  name="${scene#builtin:}"
  "$ibrac" encode --scene "$scene" --quality fast --size 64x48 --path orbit --frames 6 \
    -o "$tmp/$name.ibrac" --stats "$tmp/$name.stats" --hashes "$tmp/$name.enc" --psnr > "$tmp/$name.out" 2>&1
  check "$name: encode exits 0" test $? -eq 0
  check "$name: encode stats have one line per frame" test "$(wc -l < "$tmp/$name.stats")" -eq 6
  check "$name: encode stats carry the promised fields" \
    grep -q '"frame":1,"type":"P","bytes":[0-9]*,"bpp":[0-9.]*,"residual_fraction":[0-9.]*.*"encode_ms".*"ri_ms".*"rm_ms".*"psnr_db".*"full_render_ms"' "$tmp/$name.stats"
  "$ibrac" decode "$tmp/$name.ibrac" -o "$tmp/$name.frames" --hashes "$tmp/$name.dec" --stats "$tmp/$name.dstats" > /dev/null 2>&1
  check "$name: decode exits 0" test $? -eq 0
  check "$name: decoder hashes equal encoder hashes" cmp -s "$tmp/$name.enc" "$tmp/$name.dec"
  check "$name: decode wrote 6 PNG files" test "$(ls "$tmp/$name.frames"/frame_*.png | wc -l)" -eq 6
  check "$name: decode stats give decode_ms" grep -q '"frame":0,"type":"I","bytes":[0-9]*,"residual_pixels":[0-9]*,"decode_ms"' "$tmp/$name.dstats"
  "$ibrac" info "$tmp/$name.ibrac" > "$tmp/$name.info" 2>&1
  check "$name: info lists the header and 6 frames" bash -c "grep -q '64x48, 6 frames' '$tmp/$name.info' && test \$(grep -cE '^ +[0-9]+ +[IP] ' '$tmp/$name.info') -eq 6"
done

# --references 2 (bitstream version 2): hidden references ahead, shown by neither side's hashes.
"$ibrac" encode --scene builtin:mesh --quality fast --size 64x48 --path orbit --frames 7 --step 3 \
  --references 2 --max-angle 4.6 -o "$tmp/two.ibrac" --stats "$tmp/two.stats" --hashes "$tmp/two.enc" > "$tmp/two.out" 2>&1
check "--references 2: encode exits 0" test $? -eq 0
check "--references 2: encode stats mark the 2 hidden references" test "$(grep -c '"hidden":true' "$tmp/two.stats")" -eq 2
check "--references 2: encode hashes list the 7 displayed frames" test "$(wc -l < "$tmp/two.enc")" -eq 7
"$ibrac" decode "$tmp/two.ibrac" -o "$tmp/two.frames" --hashes "$tmp/two.dec" > /dev/null 2>&1
check "--references 2: decoder hashes equal encoder hashes" cmp -s "$tmp/two.enc" "$tmp/two.dec"
check "--references 2: decode wrote 7 PNG files" test "$(ls "$tmp/two.frames"/frame_*.png | wc -l)" -eq 7
"$ibrac" info "$tmp/two.ibrac" > "$tmp/two.info" 2>&1
check "--references 2: info shows version 2, both references and the hidden ones" bash -c "grep -q 'version 2' '$tmp/two.info' && grep -qE '^ +1 +P .* 0\+3 ' '$tmp/two.info' && test \$(grep -c 'hidden reference' '$tmp/two.info') -eq 2"
# The outline options of meshes (docs/results.md, "builtin:mesh's zoom at 36 dB"): the references
# carry outline marks, and the decoder still gives the encoder's frames.
"$ibrac" encode --scene builtin:mesh --quality fast --size 64x48 --path zoom --frames 5 --spp 4 \
  --pixel-filter tent --silhouette-margin 0.75 --mark-silhouettes -o "$tmp/outline.ibrac" \
  --hashes "$tmp/outline.enc" > /dev/null 2>&1
check "outline options: encode exits 0" test $? -eq 0
"$ibrac" decode "$tmp/outline.ibrac" -o "$tmp/outline.frames" --hashes "$tmp/outline.dec" > /dev/null 2>&1
check "outline options: decoder hashes equal encoder hashes" cmp -s "$tmp/outline.enc" "$tmp/outline.dec"
check "outline options: the references are marked" bash -c "'$ibrac' info '$tmp/outline.ibrac' | grep -q 'view-dependent'"
check "outline options: a bad --pixel-filter is a usage error" test "$("$ibrac" encode --scene builtin:mesh --pixel-filter gauss -o "$tmp/x.ibrac" > /dev/null 2>&1; echo $?)" -eq 2
"$ibrac" encode --scene builtin:volume --size 24x16 --frames 3 --near 2 --end-at-rest \
  --max-magnification 1.25 -o "$tmp/rest.ibrac" > /dev/null 2>&1
"$ibrac" info "$tmp/rest.ibrac" > "$tmp/rest.info" 2>&1
check "--end-at-rest: info shows the exact last frame and the magnification limit" bash -c "grep -qE '^ +3 +I .*\[reference, exact\]' '$tmp/rest.info' && grep -q 'near 2, depth bits 12, magnification limit 1.25' '$tmp/rest.info'"
"$ibrac" encode --scene builtin:mesh --size 64x48 --frames 2 --references 2 --transport av1 -o "$tmp/x.ibrv" > /dev/null 2> "$tmp/two_video.err"
check "--references 2 with a video transport: exit 2" bash -c "test $? -eq 2 && grep -q 'needs --transport ibrac' '$tmp/two_video.err'"

# One damaged frame: reported with its offset, every other frame still written, exit 1.
python3 - "$tmp/mesh.ibrac" "$tmp/damaged.ibrac" <<'PY'
import struct, sys
b = bytearray(open(sys.argv[1], 'rb').read())
pos, offsets = 80, []
while pos < len(b):
    offsets.append(pos)
    pos += 4 + struct.unpack_from('<I', b, pos)[0]
b[offsets[2] + 130] ^= 0x40
open(sys.argv[2], 'wb').write(b)
PY
"$ibrac" decode "$tmp/damaged.ibrac" -o "$tmp/damaged.frames" > "$tmp/damaged.out" 2> "$tmp/damaged.err"
code=$?
check "damaged stream: decode exits 1" test $code -eq 1
check "damaged stream: the error names the byte offset" grep -q "at byte [0-9]*: checksum mismatch" "$tmp/damaged.err"
check "damaged stream: the other 5 frames are written" test "$(ls "$tmp/damaged.frames"/frame_*.png | wc -l)" -eq 5

# Bad input.
head -c 50 "$tmp/mesh.ibrac" > "$tmp/short.ibrac"
"$ibrac" decode "$tmp/short.ibrac" -o "$tmp/x" > /dev/null 2> "$tmp/short.err"
check "truncated header: exit 1 with one line" bash -c "test $? -eq 1 && test \$(wc -l < '$tmp/short.err') -eq 1 && grep -q 'truncated' '$tmp/short.err'"
echo "not a stream at all, just text" > "$tmp/text.ibrac"
"$ibrac" info "$tmp/text.ibrac" > /dev/null 2> "$tmp/text.err"
check "wrong magic: exit 1 naming the file" bash -c "test $? -eq 1 && grep -q 'text.ibrac: sequence header: wrong magic' '$tmp/text.err'"
"$ibrac" decode "$tmp/missing.ibrac" > /dev/null 2> "$tmp/missing.err"
check "missing stream: exit 1" bash -c "test $? -eq 1 && grep -q 'missing.ibrac' '$tmp/missing.err'"
# exit_code CMD...: runs CMD with its output discarded and prints its exit code.
exit_code() { "$@" > /dev/null 2>&1; echo $?; }
check "bad --tolerance: exit 2" test "$(exit_code "$ibrac" encode --tolerance 7 -o "$tmp/t.ibrac")" -eq 2
check "--max-magnification below 1: exit 2" \
  test "$(exit_code "$ibrac" encode --max-magnification 0.5 -o "$tmp/t.ibrac")" -eq 2
check "--end-at-rest with a video transport: exit 2" \
  test "$(exit_code "$ibrac" encode --end-at-rest --transport av1 -o "$tmp/t.ivf")" -eq 2
check "a size decoders refuse: exit 2" \
  test "$(exit_code "$ibrac" encode --size 5000x5000 -o "$tmp/t.ibrac")" -eq 2
check "encode, missing scene file: exit 1" \
  test "$(exit_code "$ibrac" encode --scene "$tmp/nope.nii" -o "$tmp/t.ibrac")" -eq 1
check "serve --web-root that does not exist: exit 2" \
  test "$(exit_code timeout 20 "$ibrac" serve --port 0 --web-root "$tmp/no-such-dir")" -eq 2
check "serve --port 70000: exit 2" test "$(exit_code timeout 20 "$ibrac" serve --port 70000)" -eq 2
check "serve, missing scene file: exit 1" \
  test "$(exit_code timeout 20 "$ibrac" serve --port 0 --scene "$tmp/nope.obj")" -eq 1

if [ $failures -eq 0 ]; then echo "cli_codec: all checks passed"; else echo "cli_codec: $failures checks failed"; fi
exit $failures
