#!/usr/bin/env bash
# View-dependent pixels (docs/results.md, "View-dependent pixels"): `ibrac encode --stats --psnr`
# for each --view-dependent threshold (and off) on one scene and path, one JSON line of figures
# per run (bench/stream_summary.py, plus the P-frames' possible hits marked view_dependent).
#   bench/view_dependent/run.sh [IBRAC] [FRAMES] [THRESHOLDS] [EXTRA ENCODE OPTIONS...]
#   e.g. IBRAC_DATA=/work/data nice -n 10 bench/view_dependent/run.sh build/bin/ibrac 24 off,0.1,0.05,0.02
# SCENE (default dragon.ply.gz), PATH_KIND (orbit) and SIZE (512x512) from the environment; the
# stats files stay in $OUT (default: a temp dir).
set -euo pipefail
ibrac="$(realpath "${1:-build/bin/ibrac}")"
frames="${2:-24}"
thresholds="${3:-off,0.1,0.05,0.02}"
shift $(( $# > 3 ? 3 : $# ))
here="$(dirname "$(realpath "$0")")"
data="${IBRAC_DATA:-$here/../../data}"
scene="${SCENE:-dragon.ply.gz}"
path_kind="${PATH_KIND:-orbit}"
size="${SIZE:-512x512}"
out="${OUT:-$(mktemp -d)}"
mkdir -p "$out"
for t in ${thresholds//,/ }; do
  stats="$out/vd_$t.stats"
  "$ibrac" encode --scene "$data/$scene" --size "$size" --path "$path_kind" --frames "$frames" \
    --view-dependent "$t" --psnr --stats "$stats" -o "$out/vd_$t.ibrac" "$@" > /dev/null
  summary="$(python3 "$here/../stream_summary.py" "$stats" "${size%x*}" "${size#*x}")"
  marked="$(python3 -c 'import json,sys; print(sum(json.loads(l).get("view_dependent", 0) for l in open(sys.argv[1]) if l.strip()))' "$stats")"
  echo "{\"view_dependent\": \"$t\", \"p_possible_view_dependent\": $marked, ${summary#\{}"
done
