#!/usr/bin/env bash
# The conformance vectors of one stream format (tests/vectors/README.md):
#   tests/vectors/check_vectors.sh [--video] [--threads LIST] build/bin/ibrac [tests/vectors]
# Without --video, every committed vN/NAME.ibrac (docs/bitstream.md) must decode with `ibrac
# decode --hashes` to exactly the committed per-frame hashes, whatever the number of R_I
# threads; with --video, every video-vN/NAME.ibrv (docs/video-stream.md) with `ibrac decode
# --hashes --depth-hashes` to exactly the committed picture hashes and preview depth hashes.
# Damaged streams must also give exactly the committed error lines and exit code.
# --threads LIST (comma-separated, default 1,3,0) names the R_I thread counts each stream is
# decoded with; the sanitizer pass gives one, since the thread count's independence is proven
# by the normal pass and each extra run under ASan only repeats the same memory accesses.
set -u
video=0 thread_list=""
while [ $# -gt 0 ]; do
  case "$1" in
    --video) video=1; shift ;;
    --threads) [ $# -ge 2 ] || { echo "check_vectors.sh: --threads needs a list" >&2; exit 2; }
      thread_list="$2"; shift 2 ;;
    *) break ;;
  esac
done
[ $# -ge 1 ] || { echo "usage: check_vectors.sh [--video] [--threads LIST] IBRAC [DIR]" >&2; exit 2; }
ibrac="$(realpath "$1")"
root="${2:-$(dirname "$(realpath "$0")")}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
if [ $video = 1 ]; then
  # The picture is the codec's and the preview depth the decoder's own; no R_I runs.
  prefix=video-v ext=ibrv test=conformance_video_vectors hashes="picture hashes"
  thread_runs=(default)
else
  prefix=v ext=ibrac test=conformance_vectors hashes="frame hashes"
  IFS=, read -r -a thread_runs <<< "${thread_list:-1,3,0}"
fi
failures=0 checked=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

for dir in "$root"/$prefix[0-9]*/; do
  [ -d "$dir" ] || continue
  version="$(basename "$dir")"
  version="${version#"$prefix"}"
  for stream in "$dir"*.$ext; do
    [ -e "$stream" ] || continue
    name="$(basename "$stream" .$ext)"
    what="$prefix$version/$name"
    # Bytes 4-5 of the sequence header: the stream version, which names the directory.
    got_version="$(od -An -tu2 -j4 -N2 --endian=little "$stream" | tr -d ' ')"
    [ "$got_version" = "$version" ] || fail "$what: header says version $got_version"
    [ -s "$dir$name.hashes" ] || { fail "$what: no $name.hashes"; continue; }
    [ $video = 0 ] || [ -f "$dir$name.depth" ] || { fail "$what: no $name.depth"; continue; }
    want_exit=0
    [ -f "$dir$name.exit" ] && want_exit="$(cat "$dir$name.exit")"
    want_stderr=/dev/null
    [ -f "$dir$name.stderr" ] && want_stderr="$dir$name.stderr"
    failures_before=$failures
    for threads in "${thread_runs[@]}"; do
      out="$tmp/$version.$name.$threads"
      args=(-o "$out.frames" --hashes "$out.hashes")
      if [ $video = 1 ]; then
        args+=(--depth-hashes "$out.depth") run=""
      else
        args+=(--threads "$threads") run=" (--threads $threads)"
      fi
      # From inside the directory, so that the error lines name the stream as NAME.ext.
      (cd "$dir" && "$ibrac" decode "$name.$ext" "${args[@]}" > /dev/null 2> "$out.stderr")
      code=$?
      [ "$code" = "$want_exit" ] || fail "$what$run: exit code $code, expected $want_exit"
      diff -u "$dir$name.hashes" "$out.hashes" > "$out.diff" ||
        { fail "$what$run: $hashes differ:"; cat "$out.diff"; }
      if [ $video = 1 ]; then
        diff -u "$dir$name.depth" "$out.depth" > "$out.diff" ||
          { fail "$what: preview depth hashes differ:"; cat "$out.diff"; }
      fi
      diff -u "$want_stderr" "$out.stderr" > "$out.diff" ||
        { fail "$what$run: error lines differ:"; cat "$out.diff"; }
    done
    checked=$((checked + 1))
    [ $failures -eq $failures_before ] && echo "ok: $what"
  done
done
[ $checked -gt 0 ] || fail "no $prefix* vectors found under $root"
if [ $failures -eq 0 ]; then
  echo "$test: $checked streams decode to their committed hashes"
else
  echo "$test: $failures checks failed"
fi
[ $failures -eq 0 ]
