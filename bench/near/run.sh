#!/usr/bin/env bash
# Near-lossless sweep (docs/results.md, "Near-lossless coding"): `ibrac encode --stats --psnr`
# for each --near on one scene and path, summarized by summarize.py into a CSV.
#   bench/near/run.sh [IBRAC] [FRAMES] [NEARS] [EXTRA ENCODE OPTIONS...]
#   e.g. IBRAC_DATA=/work/data nice -n 10 bench/near/run.sh build/bin/ibrac 120 0,1,2,3,4
# Writes bench/results/near_<scene>_<path>.csv (SCENE, PATH_KIND from the environment:
# brainsmall.den, orbit by default) and keeps the stats files in $OUT (default: a temp dir).
set -euo pipefail
ibrac="$(realpath "${1:-build/bin/ibrac}")"
frames="${2:-120}"
nears="${3:-0,1,2,3,4}"
shift $(( $# > 3 ? 3 : $# ))
here="$(dirname "$(realpath "$0")")"
data="${IBRAC_DATA:-$here/../../data}"
scene="${SCENE:-brainsmall.den}"
path_kind="${PATH_KIND:-orbit}"
out="${OUT:-$(mktemp -d)}"
mkdir -p "$out"
csv="$here/../results/near_${scene%%.*}_${path_kind}${TAG:+_$TAG}.csv"
for n in ${nears//,/ }; do
  "$ibrac" encode --scene "$data/$scene" --size 512x512 --path "$path_kind" --frames "$frames" \
    --near "$n" --psnr --stats "$out/near_$n.stats" -o "$out/near_$n.ibrac" "$@" > /dev/null
done
python3 "$here/summarize.py" "$out" "$nears" > "$csv"
cat "$csv"
