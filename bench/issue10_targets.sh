#!/bin/bash
# Issue 10's targets, every command of docs/results.md "Issue 10's targets after session 11" in
# one run (about 5 minutes on a quiet 2-core machine; run it with nothing else running).
#   bench/issue10_targets.sh [BUILD_DIR] [OUT_DIR]      defaults: build, /tmp/ibrac-issue10
# Reads data/brainsmall.den (scripts/get-data). Writes each benchmark's output to OUT_DIR and a
# log of when each ended, with the load.
set -u
cd "$(dirname "$0")/.."
BUILD=${1:-build}
OUT=${2:-${TMPDIR:-/tmp}/ibrac-issue10}
B=$BUILD/bin
mkdir -p "$OUT"
log() { echo "$(date -u +%H:%M:%S) load $(cut -d' ' -f1 /proc/loadavg): $*" | tee -a "$OUT/log"; }
log start
# Decode against a full render: the P-frames' decode_ms against the full_render_ms.
$B/ibrac encode --scene data/brainsmall.den --size 512x512 --path orbit --frames 40 --psnr \
  --stats "$OUT/enc.jsonl" -o "$OUT/bs40.ibrac" > "$OUT/enc.out" 2>&1
$B/ibrac decode "$OUT/bs40.ibrac" -o "$OUT/dec" --stats "$OUT/dec.jsonl" > "$OUT/dec.out" 2>&1
python3 - "$OUT" <<'PY' | tee -a "$OUT/log"
import json, statistics, sys
out = sys.argv[1]
full = [r['full_render_ms'] for r in map(json.loads, open(out + '/enc.jsonl')) if r.get('full_render_ms')]
dec = [r['decode_ms'] for r in map(json.loads, open(out + '/dec.jsonl')) if r.get('type') == 'P']
f, d = statistics.median(full), statistics.median(dec)
print(f'full render median {f:.1f} ms, P-frame decode median {d:.2f} ms: {f / d:.1f}x')
PY
log ratio
$B/ibrac encode --scene data/brainsmall.den --size 512x512 --path orbit --frames 20 -o "$OUT/bs20.ibrac" > /dev/null 2>&1
for t in 1 2; do $B/ibrac_decode_bench "$OUT/bs20.ibrac" --rounds 5 --threads $t > "$OUT/decode_bench_$t.out" 2>&1; done
log decode_bench
$B/ibrac_ri_bench '--benchmark_filter=BM_Extract/[01]/2/1/1/' --benchmark_min_time=0.3 \
  --benchmark_repetitions=3 > "$OUT/ri_bench.out" 2>&1
log ri_bench
node bench/wasm_browser_bench.js "$BUILD/web/site" "$OUT/bs20.ibrac" --rounds 3 --scales 4 --threads 1,2 > "$OUT/wasm.out" 2>&1
log wasm_browser_bench
for T in av1 ibrac; do
  for S in data/brainsmall.den builtin:mesh builtin:volume; do
    n=$(basename "$S" | tr ':.' '__')
    node bench/web_latency.js --ibrac "$B/ibrac" --scene "$S" --steps 60 --csv none --transport $T > "$OUT/latency_${T}_$n.out" 2>&1
    log "web_latency $T $S"
  done
done
for Q in pace=1 pace=0; do
  for S in data/brainsmall.den builtin:volume; do
    n=$(basename "$S" | tr ':.' '__')
    node bench/web_drag.js --ibrac "$B/ibrac" --scene "$S" --page-query $Q > "$OUT/drag_${n}_$Q.out" 2>&1
    log "web_drag $S $Q"
  done
done
node bench/web_many.js --ibrac "$B/ibrac" --clients 1 --seconds 20 --size 512x512 > "$OUT/many_1.out" 2>&1
node bench/web_many.js --ibrac "$B/ibrac" --clients 8 --seconds 30 --size 512x512 > "$OUT/many_8.out" 2>&1
log web_many
