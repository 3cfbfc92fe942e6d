#!/usr/bin/env bash
# IBRAC against MPEG-2, H.264, H.265 and AV1 (Debian's ffmpeg) on the codec benchmark's camera
# path: orbit, 2 degrees per frame, 512x512, quality high, on brainsmall.den and builtin:mesh.
# Writes bench/results/video_<scene>.csv (one row per codec setting) and
# bench/results/video_<scene>_frames.csv (one row per setting and frame), and prints the tables.
# Builds nothing: build the ibrac_video_bench target first. Needs ffmpeg and ffprobe on PATH.
# Each scene is bounded by a 30-minute timeout; 120 frames take a few minutes on 2 cores.
#
# Usage: bench/video/run.sh [BUILD_DIR] [FRAMES]     (defaults: build/ of the repository, 120)
#        bench/video/run.sh FRAMES                    (a number alone is the frame count)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$here/build"
frames=120
if [[ "${1:-}" =~ ^[0-9]+$ ]]; then
  frames="$1"
else
  build="${1:-$build}"
  frames="${2:-$frames}"
fi
bench="$build/bin/ibrac_video_bench"
[ -x "$bench" ] || { echo "run.sh: $bench not built (cmake --build $build --target ibrac_video_bench)" >&2; exit 1; }
for tool in ffmpeg ffprobe; do
  command -v "$tool" >/dev/null || { echo "run.sh: $tool not found (scripts/setup installs ffmpeg)" >&2; exit 1; }
done
data="${IBRAC_DATA:-$here/data}"
[ -s "$data/brainsmall.den" ] || "$here/scripts/get-data" "$data"

out="$here/bench/results"
mkdir -p "$out"
work="$(mktemp -d "${TMPDIR:-/tmp}/ibrac-video.XXXXXX")"
trap 'rm -rf "$work"' EXIT

run_scene() {  # run_scene LABEL SPEC
  local label="$1" spec="$2"
  echo "run.sh: $label, $frames frames" >&2
  local start=$SECONDS
  timeout 1800 "$bench" --scene "$spec" --label "$label" --frames "$frames" --threads 2 \
    --work-dir "$work/$label" --csv "$out/video_$label.csv" --frames-csv "$out/video_${label}_frames.csv"
  echo "run.sh: $label done in $((SECONDS - start)) s; wrote $out/video_$label.csv" >&2
  echo
}

run_scene brainsmall "$data/brainsmall.den"
run_scene mesh builtin:mesh
