#!/usr/bin/env bash
# The conformance vectors (tests/vectors/README.md): `ibrac decode --hashes` must decode every
# committed stream to exactly the committed per-frame hashes, with exactly the committed error
# lines and exit code for the damaged ones, whatever the number of R_I threads.
#   tests/vectors/check_vectors.sh build/bin/ibrac [tests/vectors]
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

for dir in "$root"/v[0-9]*/; do
  version="$(basename "$dir")"
  version="${version#v}"
  for stream in "$dir"*.ibrac; do
    [ -e "$stream" ] || continue
    name="$(basename "$stream" .ibrac)"
    what="v$version/$name"
    # Bytes 4-5 of the sequence header: the stream version, which names the directory.
    got_version="$(od -An -tu2 -j4 -N2 --endian=little "$stream" | tr -d ' ')"
    [ "$got_version" = "$version" ] || fail "$what: header says version $got_version"
    [ -s "$dir$name.hashes" ] || { fail "$what: no $name.hashes"; continue; }
    want_exit=0
    [ -f "$dir$name.exit" ] && want_exit="$(cat "$dir$name.exit")"
    want_stderr=/dev/null
    [ -f "$dir$name.stderr" ] && want_stderr="$dir$name.stderr"
    failures_before=$failures
    for threads in 1 3 0; do
      out="$tmp/$version.$name.$threads"
      # From inside the directory, so that the error lines name the stream as NAME.ibrac.
      (cd "$dir" && "$ibrac" decode "$name.ibrac" --threads $threads -o "$out.frames" \
         --hashes "$out.hashes" > /dev/null 2> "$out.stderr")
      code=$?
      [ "$code" = "$want_exit" ] || fail "$what (--threads $threads): exit code $code, expected $want_exit"
      diff -u "$dir$name.hashes" "$out.hashes" > "$out.diff" ||
        { fail "$what (--threads $threads): frame hashes differ:"; cat "$out.diff"; }
      diff -u "$want_stderr" "$out.stderr" > "$out.diff" ||
        { fail "$what (--threads $threads): error lines differ:"; cat "$out.diff"; }
    done
    checked=$((checked + 1))
    [ $failures -eq $failures_before ] && echo "ok: $what"
  done
done
[ $checked -gt 0 ] || fail "no vectors found under $root"
if [ $failures -eq 0 ]; then
  echo "conformance_vectors: $checked streams decode to their committed hashes"
else
  echo "conformance_vectors: $failures checks failed"
fi
[ $failures -eq 0 ]
