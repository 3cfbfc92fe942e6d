#!/usr/bin/env bash
# Regenerates the conformance vectors of one video stream version (tests/vectors/README.md,
# docs/video-stream.md):
#   tests/vectors/make_video_vectors.sh build/bin/ibrac [DIR]   (DIR defaults to tests/vectors/video-v2)
# Run it only when a new video stream version is created, on the code that introduces it, into a
# new directory; a committed vector never changes while its version is decodable.
# For every NAME it writes NAME.ibrv, NAME.hashes ('<frame> <hash>' per decoded picture, as
# `ibrac decode --hashes` writes them: FNV-1a 64 of the packed I420 planes) and NAME.depth
# (`ibrac decode --depth-hashes`: per preview depth record the hash of its decoded depth); for
# the damaged streams also NAME.stderr (the decoder's error lines, the stream named as
# NAME.ibrv) and NAME.exit (its exit code).
set -euo pipefail
ibrac="$(realpath "$1")"
out="${2:-$(dirname "$(realpath "$0")")/video-v2}"
mkdir -p "$out"
cd "$out"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# Tiny streams: 64x64 (one 64x48), 8-12 frames, the fast rendering preset; --preview-spacing 0
# sends every new IBRAC reference's depth (one in four frames), so that each stream has several.
encode() {  # encode NAME options...
  local name="$1"; shift
  "$ibrac" encode --quality fast --path orbit --preview-spacing 0 "$@" -o "$name.ibrv" \
    --hashes "$tmp/$name.enc" > /dev/null
}
k0=--preview-drop-bits=0
encode av1_volume   --scene builtin:volume --size 64x64 --frames 10 --transport av1 --crf 40 --preview-scale 1 $k0
encode vp9_volume   --scene builtin:volume --size 64x64 --frames 8 --transport vp9 --crf 40 --preview-scale 2 $k0
encode h264_mesh    --scene builtin:mesh --size 64x48 --frames 8 --transport h264 --crf 30 --preview-scale 4 $k0
encode av1_mesh_s8  --scene builtin:mesh --size 64x64 --frames 12 --transport av1 --crf 40 --preview-scale 8 $k0
encode av1_volume_k4 --scene builtin:volume --size 64x64 --frames 10 --transport av1 --crf 40 --preview-scale 2 --preview-drop-bits 4

# Damage, at offsets found by walking the compact records (docs/video-stream.md section 3):
# av1_damaged: av1_volume with one flipped payload byte in frame 3's video record (checksum; the
#   packets after it cannot be decoded without a key frame, which never comes), frame 8's preview
#   depth record with a payload_size that runs past the end of the stream (reported,
#   resynchronized on the next record, frame 8's video record), and the stream cut in the middle
#   of its last record.
python3 - <<'PY'
def records(b):
    def leb(p):
        v, s = 0, 0
        while True:
            v |= (b[p] & 0x7F) << s
            s += 7
            p += 1
            if not b[p - 1] & 0x80:
                return v, p
    pos, out = 80, []
    while pos < len(b):
        kind = b[pos]
        frame, p = leb(pos + 2)
        size_at = p
        size, p = leb(p)
        payload = p + (0 if kind == 3 else 104 + (2 if kind == 4 else 0))
        out.append(dict(pos=pos, kind=kind, frame=frame, size_at=size_at, size_len=p - size_at,
                        payload=payload))
        pos = payload + size + 4
    return out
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

# The expectations are what today's decoder writes; for intact streams its picture hashes must
# equal the encoder's own.
for f in *.ibrv; do
  name="${f%.ibrv}"
  set +e
  "$ibrac" decode "$f" -o "$tmp/$name" --hashes "$name.hashes" --depth-hashes "$name.depth" \
    > /dev/null 2> "$tmp/$name.stderr"
  code=$?
  set -e
  if [ -f "$tmp/$name.enc" ]; then
    if [ $code -ne 0 ] || ! cmp -s "$tmp/$name.enc" "$name.hashes"; then
      echo "make_video_vectors: $name: the decoder disagrees with the encoder" >&2
      exit 1
    fi
  else
    cp "$tmp/$name.stderr" "$name.stderr"
    echo "$code" > "$name.exit"
  fi
done
ls -l "$out"
