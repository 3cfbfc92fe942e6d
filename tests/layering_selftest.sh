#!/usr/bin/env bash
# The layering test must reject the includes it exists for (a check that cannot fail proves
# nothing): each case below is a one-file tree in a temporary folder, run through
# layering_test.sh, which must fail on the bad ones and pass on the good ones.
set -u
here="$(cd "$(dirname "$0")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail=0
n=0

# verdict layer file include-line
check() {
  local verdict="$1" layer="$2" file="$3" line="$4"
  n=$((n + 1))
  local root="$tmp/case$n"
  mkdir -p "$root/src/$layer"
  printf '%s\n' "$line" > "$root/src/$layer/$file"
  if bash "$here/layering_test.sh" "$root" > "$root.out"; then got=pass; else got=fail; fi
  if [ "$got" != "$verdict" ]; then
    echo "layering_selftest: src/$layer/$file with '$line': expected $verdict, got $got"
    cat "$root.out"
    fail=1
  fi
}

# The cycle of issue 7: volume and mesh including the scene layer above them.
check fail volume volume_scene.h '#include "scene/scene.h"'
check fail volume volume_renderer.h '#include "scene/render_settings.h"'
check fail mesh mesh_scene.h '#include "scene/render_settings.h"'
check fail mesh mesh_loader.cpp '#include "volume/volume_io.h"'
# The decoder side: no layer above it, no third-party header.
check fail decoder bitstream.cpp '#include "render/model_renderer.h"'
check fail decoder decoder.cpp '#include <zlib.h>'
check fail base status.h '#include "decoder/bitstream.h"'
# What the layers may do.
check pass volume volume_scene.h '#include "render/model_renderer.h"'
check pass mesh mesh_scene.h '#include "mesh/mesh_settings.h"'
check pass scene scene.cpp '#include "volume/volume_scene.h"'
check pass decoder decoder.cpp '#include <vector>'

if [ $fail -eq 0 ]; then echo "layering_selftest: all $n cases as expected"; fi
exit $fail
