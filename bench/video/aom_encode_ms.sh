#!/usr/bin/env bash
# The realtime cost of an AV1 setting (docs/results.md, "AV1 quantization matrices and the
# default crf"): PAIRS alternated runs of two ibrac builds (A first, then B, each in its own
# exclusive hold of the benchmark lock), brainsmall.den's orbit, 21 frames at 512x512, and per
# run the median video_encode_ms of the P-frames (the codec's time on a video P-frame).
#
# Usage: bench/video/aom_encode_ms.sh A=IBRAC B=IBRAC [PAIRS, default 3]
#   environment: SCENE (default data/brainsmall.den), CRF_A, CRF_B (default: each build's own),
#   LOCK (default /work/wt/bench.lock)
set -euo pipefail
a="$1" b="$2" pairs="${3:-3}"
scene="${SCENE:-data/brainsmall.den}" lock="${LOCK:-/work/wt/bench.lock}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
run() {  # label binary crf
  local crf_args=()
  [ -n "$3" ] && crf_args=(--crf "$3")
  flock -x "$lock" "$2" encode --scene "$scene" --size 512x512 --path orbit --step 2 \
    --max-angle 10 --frames 21 --transport av1 "${crf_args[@]}" --stats "$tmp/s.jsonl" \
    -o "$tmp/s.ibrv" > /dev/null
  python3 - "$tmp/s.jsonl" "$1" "$(uptime | sed 's/.*load average: //')" << 'EOF'
import json, statistics, sys
rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
p = sorted(r["video_encode_ms"] for r in rows if r["type"] == "P")
i = [r["video_encode_ms"] for r in rows if r["type"] != "P"]
print("%s P median %.2f ms (min %.2f, max %.2f, %d P); other frames %s; load %s" % (
    sys.argv[2], statistics.median(p), p[0], p[-1], len(p),
    " ".join("%.1f" % v for v in i), sys.argv[3]))
EOF
}
for ((k = 0; k < pairs; ++k)); do
  run "${a%%=*}" "${a#*=}" "${CRF_A:-}"
  run "${b%%=*}" "${b#*=}" "${CRF_B:-}"
done
