#!/usr/bin/env bash
# Runs every benchmark whose figures docs/results.md quotes and writes them under
# bench/results/ (CSV, so that a regression shows in a diff). Needs `make get-data` first for
# the real data sets; run on an idle machine, timings are wall-clock.
#   bench/run_all.sh [BUILD_DIR] [FRAMES]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
frames="${2:-120}"
out="$root/bench/results"
data="$root/data"
mkdir -p "$out"
bench="$build/bin/ibrac_codec_bench"
[ -x "$bench" ] || { echo "run_all: $bench not built (make build)"; exit 1; }

summary="$out/codec_summary.csv"
rm -f "$summary" "$out/codec_summary.txt"
run() {  # run LABEL ARGS...
  local label="$1"; shift
  echo "run_all: $label" >&2
  "$bench" --label "$label" --summary-csv "$summary" --csv "$out/codec_$label.csv" "$@" 2>/dev/null \
    | tee -a "$out/codec_summary.txt"
}

# Issue 3's targets: brainsmall.den (the paper's Table 1 (a)), builtin:mesh with ambient
# occlusion, the dragon; default tolerance, quality and reference policy.
[ -f "$data/brainsmall.den" ] && run brainsmall --scene "$data/brainsmall.den" --frames "$frames"
run builtin-volume --scene builtin:volume --frames "$frames"
run builtin-mesh-ao --scene builtin:mesh --frames "$frames"
[ -f "$data/dragon.ply.gz" ] && run dragon --scene "$data/dragon.ply.gz" --frames "$frames"
[ -f "$data/dragon_res4.ply.gz" ] && run dragon-res4 --scene "$data/dragon_res4.ply.gz" --frames "$frames"
[ -f "$data/bunny.obj" ] && run bunny --scene "$data/bunny.obj" --frames "$frames"

# The paper's Fig. 10: one knob, the tolerance, against bits, PSNR and time.
tol="$out/tolerance.csv"
rm -f "$tol"
if [ -f "$data/brainsmall.den" ]; then
  for t in 0.002 0.005 0.01 0.02 0.05 0.1 0.3; do
    echo "run_all: tolerance $t" >&2
    "$bench" --label brainsmall --scene "$data/brainsmall.den" --frames 40 --tolerance "$t" \
      --summary-csv "$tol" > /dev/null 2>&1
  done
fi

# R_I's traversals, by the same harness.
"$build/bin/ibrac_ri_bench" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  2>/dev/null | grep -E "median|^BM_" > "$out/ri.txt" || true

# f(M), the model renderer's cost per pixel.
[ -x "$root/bench/run_fm.sh" ] && "$root/bench/run_fm.sh" "$build" > /dev/null 2>&1 || true
echo "run_all: results in $out" >&2
