#!/usr/bin/env bash
# Sharp zooms (docs/results.md, "Sharp zooms"): --max-magnification swept on a dolly (the
# camera flies straight at the scene's center from the default distance D to 0.55 D in 60
# frames, no turn: the magnification between a frame and its reference is all zoom) and on any
# built-in path, one `ibrac encode --psnr --stats` per value, one stream_summary.py line each.
#   bench/sharp_zoom/run.sh [IBRAC] SCENE PATH VALUES [EXTRA ENCODE OPTIONS...]
#   e.g. IBRAC_DATA=/work/data nice -n 10 bench/sharp_zoom/run.sh build/bin/ibrac bunny.obj \
#          dolly 0,1.0625,1.125,1.25 --max-angle 20
# PATH is dolly or a built-in path (orbit, zoom, swing; 120 frames). SCENE is builtin:NAME or a
# file under $IBRAC_DATA. Streams and stats stay in $OUT (default: a temp dir).
set -euo pipefail
ibrac="$(realpath "${1:-build/bin/ibrac}")"
scene="${2:-builtin:mesh}"
path_kind="${3:-dolly}"
values="${4:-0,1.0625,1.125,1.25}"
shift $(( $# > 4 ? 4 : $# ))
here="$(dirname "$(realpath "$0")")"
data="${IBRAC_DATA:-$here/../../data}"
[[ "$scene" == builtin:* ]] || scene="$data/$scene"
out="${OUT:-$(mktemp -d)}"
mkdir -p "$out"
path_args=(--path "$path_kind" --frames 120)
if [[ "$path_kind" == dolly ]]; then
  "$ibrac" encode --scene "$scene" --size 512x512 --frames 1 -o "$out/first.ibrac" "$@" > /dev/null
  "$ibrac" info "$out/first.ibrac" | python3 -c '
import json, re, sys
text = sys.stdin.read()
lo, hi = [list(map(float, g.split(","))) for g in
          re.search(r"bounds \(([^)]*)\) \.\. \(([^)]*)\)", text).groups()]
eye = [float(e) for e in re.search(r"^\s+0\s+I\s.*?\(([^)]*)\)", text, re.M).group(1).split(",")]
c = [(a + b) / 2 for a, b in zip(lo, hi)]
near = [c[i] + 0.55 * (eye[i] - c[i]) for i in range(3)]
json.dump({"keyframes": [{"frame": 0, "eye": eye, "target": c},
                         {"frame": 59, "eye": near, "target": c}]}, sys.stdout)' > "$out/dolly.json"
  path_args=(--path "$out/dolly.json")
fi
for m in ${values//,/ }; do
  "$ibrac" encode --scene "$scene" --size 512x512 "${path_args[@]}" --max-magnification "$m" \
    --psnr --stats "$out/m_$m.jsonl" -o "$out/m_$m.ibrac" "$@" > /dev/null
  echo "max-magnification $m: $(python3 "$here/../stream_summary.py" "$out/m_$m.jsonl" 512 512)"
done
