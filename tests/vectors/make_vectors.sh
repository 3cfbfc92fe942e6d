#!/usr/bin/env bash
# Regenerates the conformance vectors of one stream version (tests/vectors/README.md):
#   tests/vectors/make_vectors.sh build/bin/ibrac [DIR]          .ibrac streams (DIR: tests/vectors/v2)
#   tests/vectors/make_vectors.sh --video build/bin/ibrac [DIR]  video streams (DIR: tests/vectors/video-v2)
# Run it only when a new stream version is created, on the code that introduces it, into a new
# directory; a committed vector never changes while its version is decodable.
# For every NAME it writes the stream NAME.ibrac or NAME.ibrv and NAME.hashes ('<frame> <hash>'
# per decoded frame, as `ibrac decode --hashes` writes them: FNV-1a 64 of the RGB8 pixels, or of
# a video stream's packed I420 planes); for video streams NAME.depth (`ibrac decode
# --depth-hashes`: per preview depth record the hash of its decoded depth); for the damaged
# streams also NAME.stderr (the decoder's error lines, the stream named as NAME.ibrac or
# NAME.ibrv) and NAME.exit (its exit code).
set -euo pipefail
video=0
if [ "${1:-}" = --video ]; then video=1; shift; fi
[ $# -ge 1 ] || { echo "usage: make_vectors.sh [--video] IBRAC [DIR]" >&2; exit 2; }
ibrac="$(realpath "$1")"
here="$(dirname "$(realpath "$0")")"
if [ $video = 1 ]; then ext=ibrv default_dir=video-v2; else ext=ibrac default_dir=v2; fi
out="${2:-$here/$default_dir}"
mkdir -p "$out"
out="$(realpath "$out")"
cd "$out"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

encode() {  # encode NAME options...
  local name="$1"; shift
  "$ibrac" encode --quality fast "$@" -o "$name.$ext" --hashes "$tmp/$name.enc" > /dev/null
}

make_ibrac_streams() {
  # Small streams: 96x96 (one non-square), 8-10 frames, the fast rendering preset (the decoder
  # does not care how the pixels were rendered). Each reaches parts of the format the others
  # do not: see README.md.
  encode volume_orbit  --scene builtin:volume --size 96x96 --path orbit --frames 8
  encode volume_zoom   --scene builtin:volume --size 96x96 --path zoom --frames 8 --step 1 --max-angle 0
  encode mesh_orbit    --scene builtin:mesh --size 128x96 --path orbit --frames 8
  encode mesh_zoom     --scene builtin:mesh --size 96x96 --path zoom --frames 8 --step 1 --max-angle 0
  encode volume_derived --scene builtin:volume --size 96x96 --path orbit --frames 10 --step 2 \
    --derived-references --iframe-interval 6
  # Version 2: near-lossless colors (docs/bitstream.md 5.5), in I-frames, residuals and derived
  # references; the near = 0 streams above are version 1's coding in a version 2 header.
  encode volume_near2  --scene builtin:volume --size 96x96 --path orbit --frames 8 --near 2
  encode mesh_near4    --scene builtin:mesh --size 128x96 --path zoom --frames 8 --step 1 \
    --max-angle 0 --near 4
  encode volume_derived_near1 --scene builtin:volume --size 96x96 --path orbit --frames 10 \
    --step 2 --derived-references --iframe-interval 6 --near 1
  # Version 2: hidden references coded ahead and P-frames from two references (3.4, 6.7).
  encode volume_two_refs --scene builtin:volume --size 96x96 --path orbit --frames 9 --step 2 \
    --references 2 --max-angle 4.1
  encode mesh_two_refs_zoom --scene builtin:mesh --size 128x96 --path zoom --frames 10 --step 1 \
    --references 2 --max-angle 6
  # Version 2: view-dependent planes (5.6, 6.8), with mirror reflections (--bounces 1) and
  # highlights marked in I-frames and in the residuals of derived references.
  encode mesh_view_dependent --scene builtin:mesh --size 96x96 --path orbit --frames 8 \
    --bounces 1 --view-dependent 0.05 --derived-references --iframe-interval 6
  # Version 2: the magnification limit (header byte 75, 6.8) on a zoom from one reference, and an
  # `exact` I-frame (flag bit 2, 5.5) after near-lossless frames.
  encode mesh_magnified --scene builtin:mesh --size 96x96 --path zoom --frames 8 --step 1 \
    --max-angle 0 --max-residual 1 --max-magnification 1.25
  encode volume_rest_exact --scene builtin:volume --size 96x96 --path orbit --frames 6 --near 2 \
    --end-at-rest

  # Damage, by byte offsets found from the records' size fields (docs/bitstream.md section 3):
  # derived_damaged: one flipped payload byte in frame 2 (checksum), so frames 3-5, predicted
  #   from frame 2's derived reference, are undecodable until the I-frame 6.
  # mesh_resync: frame 2's size field runs past the end (the decoder resumes at frame 3, which is
  #   predicted from the intact frame 0), and the stream ends halfway through frame 7.
  # two_refs_lost_hidden: one flipped payload byte in volume_two_refs' second hidden reference
  #   (record 6, frame 8; checksum): frames 5-7, which name it beside frame 4's, and frame 8's
  #   copy of it are refused, naming it; the rest decodes.
  python3 - <<'PY'
import struct
def records(b):
    pos, offsets = 80, []
    while pos < len(b):
        offsets.append(pos)
        pos += 4 + struct.unpack_from('<I', b, pos)[0]
    return offsets
b = bytearray(open('volume_derived.ibrac', 'rb').read())
b[records(b)[2] + 130] ^= 0x40
open('derived_damaged.ibrac', 'wb').write(b)
b = bytearray(open('mesh_orbit.ibrac', 'rb').read())
r = records(b)
struct.pack_into('<I', b, r[2], 0x7FFFFFF0)
b = b[:(r[7] + len(b)) // 2]
open('mesh_resync.ibrac', 'wb').write(b)
b = bytearray(open('volume_two_refs.ibrac', 'rb').read())
b[records(b)[6] + 130] ^= 0x40
open('two_refs_lost_hidden.ibrac', 'wb').write(b)
PY
}

make_video_streams() {
  # Tiny streams: 64x64 (one 64x48), 8-12 frames, the fast rendering preset; --preview-spacing 0
  # sends every new IBRAC reference's depth (one in four frames), so that each stream has several.
  # The reference policy the vectors were made with, pinned so that later changes of the
  # encoder's defaults (centered references at --max-angle 4 since) do not change them.
  local pinned=(--reference-placement behind --max-angle 6)
  v() { local name="$1"; shift; encode "$name" --path orbit --preview-spacing 0 "${pinned[@]}" "$@"; }
  local k0=--preview-drop-bits=0
  v av1_volume    --scene builtin:volume --size 64x64 --frames 10 --transport av1 --crf 40 --preview-scale 1 $k0
  v vp9_volume    --scene builtin:volume --size 64x64 --frames 8 --transport vp9 --crf 40 --preview-scale 2 $k0
  v h264_mesh     --scene builtin:mesh --size 64x48 --frames 8 --transport h264 --crf 30 --preview-scale 4 $k0
  v av1_mesh_s8   --scene builtin:mesh --size 64x64 --frames 12 --transport av1 --crf 40 --preview-scale 8 $k0
  v av1_volume_k4 --scene builtin:volume --size 64x64 --frames 10 --transport av1 --crf 40 --preview-scale 2 --preview-drop-bits 4

  # Damage, at offsets found by walking the compact records (docs/video-stream.md section 3,
  # bench/video/ibrv_parts.py):
  # av1_damaged: av1_volume with one flipped payload byte in frame 3's video record (checksum;
  #   the packets after it cannot be decoded without a key frame, which never comes), frame 8's
  #   preview depth record with a payload_size that runs past the end of the stream (reported,
  #   resynchronized on the next record, frame 8's video record), and the stream cut in the
  #   middle of its last record.
  PYTHONPATH="$here/../../bench/video" python3 - <<'PY'
from ibrv_parts import records
b = bytearray(open('av1_volume.ibrv', 'rb').read())
r = records(b)
video3 = next(x for x in r if x['kind'] == 3 and x['frame'] == 3)
b[video3['payload'] + 5] ^= 0x40
depth6 = next(x for x in r if x['kind'] == 4 and x['frame'] >= 6)
n = depth6['size_len']
b[depth6['size_at']:depth6['size_at'] + n] = bytes([0xFF] * (n - 1) + [0x7F])
last = r[-1]
b = b[:(last['pos'] + len(b)) // 2]
open('av1_damaged.ibrv', 'wb').write(b)
PY
}

if [ $video = 1 ]; then make_video_streams; else make_ibrac_streams; fi

# The expectations are what today's decoder writes; for intact streams its hashes must equal
# the encoder's own (of its derived frames, or of its own decode of each packet).
for f in *.$ext; do
  name="${f%."$ext"}"
  depth=()
  [ $video = 1 ] && depth=(--depth-hashes "$name.depth")
  set +e
  "$ibrac" decode "$f" -o "$tmp/$name" --hashes "$name.hashes" "${depth[@]}" \
    > /dev/null 2> "$tmp/$name.stderr"
  code=$?
  set -e
  if [ -f "$tmp/$name.enc" ]; then
    if [ $code -ne 0 ] || ! cmp -s "$tmp/$name.enc" "$name.hashes"; then
      echo "make_vectors: $name: the decoder disagrees with the encoder" >&2
      exit 1
    fi
  else
    cp "$tmp/$name.stderr" "$name.stderr"
    echo "$code" > "$name.exit"
  fi
done
ls -l "$out"
