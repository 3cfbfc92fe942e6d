#!/usr/bin/env bash
# The video stream conformance vectors (tests/vectors/README.md, docs/video-stream.md):
# `ibrac decode --hashes --depth-hashes` must decode every committed stream of video-vN/ to
# exactly the committed picture hashes and preview depth hashes, with exactly the committed
# error lines and exit code for the damaged ones.
#   tests/vectors/check_video_vectors.sh build/bin/ibrac [tests/vectors]
set -u
ibrac="$(realpath "$1")"
root="${2:-$(dirname "$(realpath "$0")")}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0 checked=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

for dir in "$root"/video-v[0-9]*/; do
  version="$(basename "$dir")"
  version="${version#video-v}"
  for stream in "$dir"*.ibrv; do
    [ -e "$stream" ] || continue
    name="$(basename "$stream" .ibrv)"
    what="video-v$version/$name"
    # Bytes 4-5 of the sequence header: the stream version, which names the directory.
    got_version="$(od -An -tu2 -j4 -N2 --endian=little "$stream" | tr -d ' ')"
    [ "$got_version" = "$version" ] || fail "$what: header says version $got_version"
    [ -s "$dir$name.hashes" ] || { fail "$what: no $name.hashes"; continue; }
    [ -f "$dir$name.depth" ] || { fail "$what: no $name.depth"; continue; }
    want_exit=0
    [ -f "$dir$name.exit" ] && want_exit="$(cat "$dir$name.exit")"
    want_stderr=/dev/null
    [ -f "$dir$name.stderr" ] && want_stderr="$dir$name.stderr"
    failures_before=$failures
    out="$tmp/$version.$name"
    # From inside the directory, so that the error lines name the stream as NAME.ibrv.
    (cd "$dir" && "$ibrac" decode "$name.ibrv" -o "$out.frames" --hashes "$out.hashes" \
       --depth-hashes "$out.depth" > /dev/null 2> "$out.stderr")
    code=$?
    [ "$code" = "$want_exit" ] || fail "$what: exit code $code, expected $want_exit"
    diff -u "$dir$name.hashes" "$out.hashes" > "$out.diff" ||
      { fail "$what: picture hashes differ:"; cat "$out.diff"; }
    diff -u "$dir$name.depth" "$out.depth" > "$out.diff" ||
      { fail "$what: preview depth hashes differ:"; cat "$out.diff"; }
    diff -u "$want_stderr" "$out.stderr" > "$out.diff" ||
      { fail "$what: error lines differ:"; cat "$out.diff"; }
    checked=$((checked + 1))
    [ $failures -eq $failures_before ] && echo "ok: $what"
  done
done
[ $checked -gt 0 ] || fail "no video vectors found under $root"
if [ $failures -eq 0 ]; then
  echo "conformance_video_vectors: $checked streams decode to their committed hashes"
else
  echo "conformance_video_vectors: $failures checks failed"
fi
[ $failures -eq 0 ]
