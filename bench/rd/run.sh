#!/usr/bin/env bash
# Rate-distortion curves of issue 8 (docs/results.md, "Video transports"): `ibrac encode
# --transport av1|vp9|h264` on IBRAC's frames at several --crf values and reference policies,
# against the same encoders on R_M's full renders, SVT-AV1 low-delay, x265, MPEG-2 and today's
# IBRAC stream. One ibrac_video_bench --set rd run per scene and path writes
# OUT/rd_<scene>_<path>.csv; bench/rd/report.py then writes OUT/rd_report.md (tables, BD-rates,
# targets) and one plot per scene and path (FIGURES/rd_<scene>_<path>.png).
#
# The full renders are rendered once per scene, path, size and frame count and kept in CACHE
# (frame 0 is re-rendered to check that the renderer has not changed since).
#
# Usage: bench/rd/run.sh [--build DIR] [--scenes brainsmall,volume,mesh,bunny,dragon]
#          [--paths orbit,zoom] [--frames 120] [--size 512x512] [--crf63 LIST] [--crf51 LIST]
#          [--qscale LIST] [--max-angles c4,6,20] [--stream-angles 6,12,20] [--tolerances LIST]
#          [--transports av1,vp9,h264]
#          [--curves LIST] [--out DIR] [--figures DIR] [--cache DIR] [--ibrac BIN] [--merge] [--report-only]
# Defaults: everything, 120 frames, 512x512, OUT=bench/results, FIGURES=docs/figures; the
# transports default to av1,vp9,h264 when `ibrac encode --help` offers --transport, else none.
# --curves runs only the named curves (e.g. "ibrac-av1 a6,svt-av1 full"); with --merge the rows
# of the curves not run stay in the CSV (same scene, path, size and frames only) and the run's
# table is appended to OUT/rd_<scene>_<path>.txt.
# A development run: bench/rd/run.sh --scenes brainsmall --paths orbit --frames 16 --size 256x256 --out /tmp/rd --figures /tmp/rd
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$root/build" scenes="brainsmall,volume,mesh,bunny,dragon" paths="orbit,zoom"
frames=120 size=512x512 out="$root/bench/results" figures="$root/docs/figures"
cache="${XDG_CACHE_HOME:-$HOME/.cache}/ibrac/full-renders" report_only=0 ibrac="" failed=0
bench_args=() transports="" transports_given=0 merge=0
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --ibrac) ibrac="$2"; shift 2 ;;
    --scenes) scenes="$2"; shift 2 ;;
    --paths) paths="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --figures) figures="$2"; shift 2 ;;
    --cache) cache="$2"; shift 2 ;;
    --transports) transports="$2"; transports_given=1; shift 2 ;;
    --curves) bench_args+=(--codecs "$2"); shift 2 ;;
    --crf63|--crf51|--qscale|--max-angles|--stream-angles|--tolerances) bench_args+=("$1" "$2"); shift 2 ;;
    --merge) bench_args+=(--merge); merge=1; shift ;;
    --report-only) report_only=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "run.sh: unknown option $1 (--help lists them)" >&2; exit 2 ;;
  esac
done
[[ "$size" =~ ^([0-9]+)x([0-9]+)$ ]] || { echo "run.sh: --size must be WxH" >&2; exit 2; }
width="${BASH_REMATCH[1]}" height="${BASH_REMATCH[2]}"
bench="$build/bin/ibrac_video_bench" ibrac="${ibrac:-$build/bin/ibrac}"
data="${IBRAC_DATA:-$root/data}"
mkdir -p "$out" "$figures"

if [ "$report_only" = 0 ]; then
  for tool in "$bench" "$ibrac"; do
    [ -x "$tool" ] || { echo "run.sh: $tool not built (cmake --build $build)" >&2; exit 1; }
  done
  for tool in ffmpeg ffprobe gnuplot; do
    command -v "$tool" >/dev/null || { echo "run.sh: $tool not found (scripts/setup installs it)" >&2; exit 1; }
  done
  if [ "$transports_given" = 0 ] && "$ibrac" encode --help 2>/dev/null | grep -q -- "--transport"; then
    transports="av1,vp9,h264"
  fi
  work="$(mktemp -d "${TMPDIR:-/tmp}/ibrac-rd.XXXXXX")"
  trap 'rm -rf "$work"' EXIT
  IFS=, read -r -a scene_list <<< "$scenes"
  IFS=, read -r -a path_list <<< "$paths"
  for scene in "${scene_list[@]}"; do
    case "$scene" in
      brainsmall) spec="$data/brainsmall.den" ;;
      volume) spec=builtin:volume ;;
      mesh) spec=builtin:mesh ;;
      bunny) spec="$data/bunny.obj" ;;
      dragon) spec="$data/dragon.ply.gz" ;;
      *) echo "run.sh: unknown scene $scene" >&2; exit 2 ;;
    esac
    case "$spec" in builtin:*) ;; *) [ -s "$spec" ] || { echo "run.sh: $spec missing (make get-data)" >&2; exit 1; } ;; esac
    for path in "${path_list[@]}"; do
      echo "run.sh: $scene $path, $frames frames at $size ($(date -u +%H:%M) UTC)" >&2
      start=$SECONDS txt="$out/rd_${scene}_${path}.txt"
      "$bench" --set rd --scene "$spec" --label "$scene" --path "$path" --frames "$frames" \
        --width "$width" --height "$height" --threads 2 --ibrac "$ibrac" \
        --transports "$transports" "${bench_args[@]}" \
        --truth-dir "$cache/${scene}_${path}_${size}_${frames}" --work-dir "$work/${scene}_$path" \
        --csv "$out/rd_${scene}_${path}.csv" > "$txt.new" || failed=1
      # With --merge the text tables of the earlier runs stay, as their rows stay in the CSV.
      if [ "$merge" = 1 ]; then cat "$txt.new" >> "$txt"; rm -f "$txt.new"; else mv "$txt.new" "$txt"; fi
      echo "run.sh: $scene $path done in $((SECONDS - start)) s" >&2
    done
  done
fi

shopt -s nullglob
csvs=("$out"/rd_*.csv)
[ ${#csvs[@]} -gt 0 ] || { echo "run.sh: no $out/rd_*.csv to report" >&2; exit 1; }
python3 "$root/bench/rd/report.py" --markdown "$out/rd_report.md" --figures "$figures" "${csvs[@]}"
echo "run.sh: wrote $out/rd_report.md and $figures/rd_*.png" >&2
[ "$failed" = 0 ] || { echo "run.sh: some settings failed (see the lines above)" >&2; exit 1; }
