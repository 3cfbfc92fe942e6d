#!/usr/bin/env bash
# Measures f(M), the model renderer's cost per pixel, and writes bench/results/fm.csv
# (scene, quality, us_per_pixel, us_per_covered_pixel, covered, threads): microseconds per
# pixel of a 256x256 frame from the default viewpoint, per pixel showing the scene, and the
# fraction of such pixels. Run scripts/get-data first for the real data sets.
# Usage: bench/run_fm.sh [BUILD_DIR]   (default: build/; IBRAC_THREADS=N: threads, default 1)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
bench="$build/bench/ibrac_fm_bench"
[ -x "$bench" ] || { echo "run_fm.sh: $bench not built (cmake --build $build --target ibrac_fm_bench)" >&2; exit 1; }
mkdir -p "$here/bench/results"
out="$here/bench/results/fm.csv"
raw="$(mktemp)"
trap 'rm -f "$raw"' EXIT
threads="${IBRAC_THREADS:-1}"
IBRAC_THREADS="$threads" IBRAC_DATA="${IBRAC_DATA:-$here/data}" "$bench" \
  --benchmark_out="$raw" --benchmark_out_format=csv >&2
# Google Benchmark's CSV: name,iterations,real_time,...,error_occurred,error_message,
# "us_per_pixel",... ; names are "fm/SCENE/QUALITY".
awk -F, -v threads="$threads" '
  /^name,/ { for (i = 1; i <= NF; ++i) { h = $i; gsub(/"/, "", h); col[h] = i }; print "scene,quality,us_per_pixel,us_per_covered_pixel,covered,threads"; next }
  col["name"] && $1 ~ /fm\// {
    name = $1; gsub(/"/, "", name); split(name, part, "/")
    if ($col["error_occurred"] == "true") next
    printf "%s,%s,%.4f,%.4f,%.3f,%s\n", part[2], part[3], $col["us_per_pixel"], $col["us_per_covered_pixel"], $col["covered"], threads
  }' "$raw" >"$out"
echo "run_fm.sh: wrote $out" >&2
cat "$out"
