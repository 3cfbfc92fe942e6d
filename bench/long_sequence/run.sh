#!/usr/bin/env bash
# The long sequence of issue 9 (docs/results.md, "The long sequence"): 600 frames, orbit then
# zoom then swing (make_path.py), encoded with --psnr; prints stream_summary.py's line and the
# worst frames.
#   bench/long_sequence/run.sh [IBRAC] SCENE [EXTRA ENCODE OPTIONS...]
#   e.g. IBRAC_DATA=/work/data SIZE=256x256 nice -n 10 bench/long_sequence/run.sh build/bin/ibrac brainsmall.den
#        nice -n 10 bench/long_sequence/run.sh build/bin/ibrac builtin:mesh --spp 4
# SCENE is builtin:NAME or a file under $IBRAC_DATA (default: data/ beside bench/). The stats,
# the stream and the path file stay in $OUT (default: a temp dir).
set -euo pipefail
ibrac="$(realpath "${1:-build/bin/ibrac}")"
scene="${2:-brainsmall.den}"
shift $(( $# > 2 ? 2 : $# ))
here="$(dirname "$(realpath "$0")")"
data="${IBRAC_DATA:-$here/../../data}"
[[ "$scene" == builtin:* ]] || scene="$data/$scene"
out="${OUT:-$(mktemp -d)}"
mkdir -p "$out"
size="${SIZE:-512x512}"  # SIZE=256x256 for a quicker run
# Frame 0 of every built-in path is the default viewpoint; `ibrac info` prints its position and
# the stream's bounds (the renderer's, padded evenly: the same center).
"$ibrac" encode --scene "$scene" --size "$size" --frames 1 -o "$out/first.ibrac" "$@" > /dev/null
read -r ex ey ez cx cy cz < <("$ibrac" info "$out/first.ibrac" | python3 -c '
import re, sys
text = sys.stdin.read()
lo, hi = [list(map(float, g.split(","))) for g in
          re.search(r"bounds \(([^)]*)\) \.\. \(([^)]*)\)", text).groups()]
eye = re.search(r"^\s+0\s+I\s.*?\(([^)]*)\)", text, re.M).group(1).split(",")
print(*[float(e) for e in eye], *[(a + b) / 2 for a, b in zip(lo, hi)])')
python3 "$here/make_path.py" "$ex" "$ey" "$ez" "$cx" "$cy" "$cz" > "$out/long_path.json"
"$ibrac" encode --scene "$scene" --size "$size" --path "$out/long_path.json" --psnr \
  --stats "$out/long.jsonl" -o "$out/long.ibrac" "$@" > /dev/null
python3 "$here/../stream_summary.py" "$out/long.jsonl" "${size%x*}" "${size#*x}"
python3 - "$out/long.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
shown = [r for r in rows if not r.get("hidden") and r.get("psnr_db") is not None]
worst = sorted(shown, key=lambda r: r["psnr_db"])[:5]
part = lambda f: "orbit" if f < 180 else "zoom" if f < 390 else "swing"
print("worst frames:", ", ".join(f'{r["frame"]} ({part(r["frame"])}) {r["psnr_db"]:.2f} dB'
                                 for r in worst))
print("below 33 dB:", sum(1 for r in shown if r["psnr_db"] < 33), "of", len(shown))
PY
