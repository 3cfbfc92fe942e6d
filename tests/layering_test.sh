#!/usr/bin/env bash
# The layers of docs/architecture (README "Layout") as a test: the decoder side includes only
# the C++ standard library and its own layers, so it can be compiled to WebAssembly, and no
# layer includes one above it. Prints every offending include and fails if there is one.
# Usage: layering_test.sh [ROOT]   (ROOT holds src/; default: this repository;
# tests/layering_selftest.sh runs it on small trees that must fail)
set -u
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
fail=0

# allowed project includes per layer (folders under src/). volume/ and mesh/ take their own
# settings (volume_options.h, mesh_settings.h); scene/ is the layer above that composes them,
# so neither may include scene/.
declare -A allowed=(
  [base]="base"
  [decoder]="base decoder"
  [render]="base render"
  [fileio]="base fileio"
  [volume]="base render fileio volume"
  [mesh]="base render fileio mesh"
  [imageio]="base imageio"
  [scene]="base render fileio scene volume mesh"
  [video]="base video"
  [encoder]="base decoder render encoder scene mesh volume video"
)

for layer in "${!allowed[@]}"; do
  dir="$root/src/$layer"
  [ -d "$dir" ] || continue
  while IFS= read -r line; do
    file="${line%%:*}"
    inc="$(sed -E 's/.*#include[[:space:]]*"([^"]+)".*/\1/' <<<"$line")"
    top="${inc%%/*}"
    ok=0
    for a in ${allowed[$layer]}; do [ "$top" = "$a" ] && ok=1; done
    # Tests may use whatever they test with; only library code is layered.
    case "$file" in *_test.cpp|*test_util.h) ok=1 ;; esac
    if [ $ok -eq 0 ]; then
      echo "layering: ${file#$root/} includes \"$inc\", which $layer/ must not depend on"
      fail=1
    fi
  done < <(grep -rnH --include='*.h' --include='*.cpp' -E '^[[:space:]]*#include[[:space:]]*"' "$dir" | sed -E 's/^([^:]+):[0-9]+:/\1:/')
done

# The decoder side: standard headers only among its <...> includes (its tests and test-only
# headers aside, as above).
std_re='^(algorithm|array|atomic|bit|cassert|cmath|cstddef|cstdint|cstdio|cstdlib|cstring|functional|limits|map|memory|numeric|optional|span|sstream|string|string_view|thread|tuple|type_traits|utility|vector|mutex|condition_variable|chrono|iosfwd|ostream)$'
while IFS= read -r line; do
  file="${line%%:*}"
  inc="$(sed -E 's/.*#include[[:space:]]*<([^>]+)>.*/\1/' <<<"$line")"
  if ! [[ "$inc" =~ $std_re ]]; then
    echo "layering: ${file#$root/} includes <$inc>, but the decoder side builds with the C++ standard library alone"
    fail=1
  fi
done < <(grep -rnH --include='*.h' --include='*.cpp' -E '^[[:space:]]*#include[[:space:]]*<' "$root/src/base" "$root/src/decoder" 2>/dev/null | grep -vE '(_test\.cpp|test_util\.h):' | sed -E 's/^([^:]+):[0-9]+:/\1:/')

if [ $fail -eq 0 ]; then echo "layering: every include respects the layers"; fi
exit $fail
