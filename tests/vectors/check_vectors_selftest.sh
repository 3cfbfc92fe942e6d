#!/usr/bin/env bash
# check_vectors.sh can fail: on a copy of one committed vector of each format it passes, and
# after one edited expectation (a frame hash, a preview depth hash, an error line) it fails.
#   tests/vectors/check_vectors_selftest.sh build/bin/ibrac
set -u
ibrac="$1"
here="$(dirname "$(realpath "$0")")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0
check() {  # check "what" command...
  local what="$1"; shift
  if "$@" > "$tmp/out" 2>&1; then echo "ok: $what"; else echo "FAIL: $what"; cat "$tmp/out"; failures=$((failures + 1)); fi
}
fails() { ! bash "$here/check_vectors.sh" "$@"; }
passes() { bash "$here/check_vectors.sh" "$@"; }
copy() {  # copy DIR NAME: a fresh root holding DIR/NAME.* alone
  rm -rf "$tmp/root" && mkdir -p "$tmp/root/$1" && cp "$here/$1/$2".* "$tmp/root/$1/"
}
edit_hash() {  # edit_hash FILE: change the first hash's last digit
  sed -i '1s/\(.\)$/\1x/; 1s/[0-9a-f]x$/g/' "$1"
}

copy v1 volume_orbit
check "v1: an intact copy passes" passes --threads 1,2 "$ibrac" "$tmp/root"
edit_hash "$tmp/root/v1/volume_orbit.hashes"
check "v1: an edited frame hash fails" fails --threads 1 "$ibrac" "$tmp/root"
check "--threads without a list is a usage error" fails --threads
copy video-v2 vp9_volume
check "video-v2: an intact copy passes" passes --video "$ibrac" "$tmp/root"
check "video-v2: without --video no .ibrac vectors are found, which fails" fails "$ibrac" "$tmp/root"
edit_hash "$tmp/root/video-v2/vp9_volume.hashes"
check "video-v2: an edited picture hash fails" fails --video "$ibrac" "$tmp/root"
copy video-v2 vp9_volume
edit_hash "$tmp/root/video-v2/vp9_volume.depth"
check "video-v2: an edited preview depth hash fails" fails --video "$ibrac" "$tmp/root"
copy video-v2 av1_damaged
echo "an error line the decoder does not write" >> "$tmp/root/video-v2/av1_damaged.stderr"
check "video-v2: an edited error line fails" fails --video "$ibrac" "$tmp/root"
copy video-v2 av1_damaged
echo 0 > "$tmp/root/video-v2/av1_damaged.exit"
check "video-v2: an edited exit code fails" fails --video "$ibrac" "$tmp/root"
[ $failures -eq 0 ] && echo "check_vectors selftest: all checks passed"
[ $failures -eq 0 ]
