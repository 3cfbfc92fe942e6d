#!/usr/bin/env bash
# Regenerates the conformance vectors of one stream version (tests/vectors/README.md):
#   tests/vectors/make_vectors.sh build/bin/ibrac [DIR]        (DIR defaults to tests/vectors/v1)
# Run it only when a new bitstream version is created, on the code that introduces it, into a
# new directory; a committed vector never changes while its version is decodable.
# For every NAME it writes NAME.ibrac and NAME.hashes ('<frame> <hash>' per decoded frame, as
# `ibrac decode --hashes` writes them); for the damaged streams also NAME.stderr (the decoder's
# error lines, the stream named as NAME.ibrac) and NAME.exit (its exit code).
set -euo pipefail
ibrac="$(realpath "$1")"
out="${2:-$(dirname "$(realpath "$0")")/v1}"
mkdir -p "$out"
cd "$out"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# Small streams: 96x96 (one non-square), 8-10 frames, the fast rendering preset (the decoder
# does not care how the pixels were rendered). Each reaches parts of the format the others
# do not: see README.md.
encode() {  # encode NAME options...
  local name="$1"; shift
  "$ibrac" encode --quality fast "$@" -o "$name.ibrac" --hashes "$tmp/$name.enc" > /dev/null
}
encode volume_orbit  --scene builtin:volume --size 96x96 --path orbit --frames 8
encode volume_zoom   --scene builtin:volume --size 96x96 --path zoom --frames 8 --step 1 --max-angle 0
encode mesh_orbit    --scene builtin:mesh --size 128x96 --path orbit --frames 8
encode mesh_zoom     --scene builtin:mesh --size 96x96 --path zoom --frames 8 --step 1 --max-angle 0
encode volume_derived --scene builtin:volume --size 96x96 --path orbit --frames 10 --step 2 \
  --derived-references --iframe-interval 6

# Damage, by byte offsets found from the records' size fields (docs/bitstream.md section 3):
# derived_damaged: one flipped payload byte in frame 2 (checksum), so frames 3-5, predicted
#   from frame 2's derived reference, are undecodable until the I-frame 6.
# mesh_resync: frame 2's size field runs past the end (the decoder resumes at frame 3, which is
#   predicted from the intact frame 0), and the stream ends halfway through frame 7.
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
PY

# The expectations are what today's decoder writes; for intact streams they must equal the
# encoder's own hashes of its derived frames.
for f in *.ibrac; do
  name="${f%.ibrac}"
  set +e
  "$ibrac" decode "$f" -o "$tmp/$name" --hashes "$name.hashes" > /dev/null 2> "$tmp/$name.stderr"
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
