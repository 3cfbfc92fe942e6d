#!/usr/bin/env bash
# Load and faults against one `ibrac serve` on loopback (issue 11 part 5; tests/web/load.js):
# 32 clients orbit for SECONDS (default 60) alone, then SECONDS more with 4 clients that vanish
# mid-frame, 4 that never read and 2 that send garbage as fast as they can; in the ibrac and
# the av1 transport. Writes bench/results/load.json and prints the table of docs/results.md.
#   bench/load/run.sh [BUILD_DIR] [SECONDS] [CLIENTS]
# Extra `ibrac serve` options: LOAD_SERVE="--size 128x128 --quality fast" (the default).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="${1:-$root/build}"
seconds="${2:-60}"
clients="${3:-32}"
serve="${LOAD_SERVE:---quality fast}"
size="${LOAD_SIZE:-128x128}"
out="$root/bench/results"
mkdir -p "$out"
[ -x "$build/bin/ibrac" ] || { echo "bench-load: $build/bin/ibrac not built (make build)"; exit 1; }
echo "bench-load: $clients clients, ${seconds} s clean + ${seconds} s with faults, $size, $serve" >&2
node "$root/tests/web/load.js" --ibrac "$build/bin/ibrac" --web "$root/web" --transport ibrac,av1 \
  --clients "$clients" --seconds "$seconds" --size "$size" --extra "$serve" --json "$out/load.json" > /dev/null
node "$root/bench/load/report.js" "$out/load.json"
