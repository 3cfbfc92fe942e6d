#!/usr/bin/env bash
# The whole-stream frontier of issue 9 (docs/results.md, "Whole-stream bits (issue 9, session
# 9)"): one `ibrac encode --psnr --stats` per configuration, one after another, each summarized
# by stream_summary.py plus the I-frames' share of the bits and the references' mean size.
#   bench/whole_stream/run.sh [IBRAC] CONFIGS_FILE
#   e.g. IBRAC_DATA=/work/data SIZE=256x256 FRAMES=60 nice -n 10 \
#          bench/whole_stream/run.sh build/bin/ibrac bench/whole_stream/depth_bits.txt
# CONFIGS_FILE: one configuration a line, "NAME OPTIONS..." (encode options after the scene,
# size, path and frames); '#' starts a comment. SCENE (default brainsmall.den, a file under
# $IBRAC_DATA or builtin:NAME), PATH_KIND (orbit), SIZE (512x512), FRAMES (120) from the
# environment. Prints one JSON line per configuration; stats and streams stay in $OUT.
set -euo pipefail
ibrac="$(realpath "${1:-build/bin/ibrac}")"
configs="${2:?a configurations file}"
here="$(dirname "$(realpath "$0")")"
data="${IBRAC_DATA:-$here/../../data}"
scene="${SCENE:-brainsmall.den}"
[[ "$scene" == builtin:* ]] || scene="$data/$scene"
size="${SIZE:-512x512}"
frames="${FRAMES:-120}"
path_kind="${PATH_KIND:-orbit}"
out="${OUT:-$(mktemp -d)}"
mkdir -p "$out"
while read -r name options; do
  [[ -z "$name" || "$name" == \#* ]] && continue
  # shellcheck disable=SC2086  # the options are words
  "$ibrac" encode --scene "$scene" --size "$size" --path "$path_kind" --frames "$frames" \
    --psnr --stats "$out/$name.jsonl" -o "$out/$name.ibrac" $options > "$out/$name.txt"
  python3 "$here/summarize.py" "$name" "$out/$name.jsonl" "${size%x*}" "${size#*x}" \
    "$(grep '^rate control' "$out/$name.txt" || true)"
done < "$configs"
