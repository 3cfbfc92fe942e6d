#!/usr/bin/env bash
# Rate-distortion points of the AV1 transport for several builds of ibrac (docs/results.md,
# "AV1 quantization matrices and the default crf"): `ibrac encode --transport av1 --crf C
# --psnr --stats` on each scene's orbit, and per point the whole stream's bytes (the file:
# header, preview depth, records and packets; only the packets differ between the builds) and
# the mean PSNR of its frames against R_M's full renders. Bytes and PSNR do not depend on the load, so the runs need no lock.
#
# Usage: bench/video/aom_qm_rd.sh OUT.csv LABEL=IBRAC [LABEL=IBRAC ...]
#   environment: SCENES (comma-separated, default data/brainsmall.den,builtin:volume,
#   builtin:mesh,data/bunny.obj), CRFS (default 24,28,32,36,40), FRAMES (default 30)
# Rows: label,scene,crf,bytes,mean_psnr_db,frames. Points already in OUT.csv are kept, not rerun.
# bench/video/aom_qm_report.py OUT.csv then gives BD-rates and the default-crf check.
set -euo pipefail
out="$1"
shift
scenes="${SCENES:-data/brainsmall.den,builtin:volume,builtin:mesh,data/bunny.obj}"
crfs="${CRFS:-24,28,32,36,40}"
frames="${FRAMES:-30}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
[ -s "$out" ] || echo "label,scene,crf,bytes,mean_psnr_db,frames" > "$out"
IFS=, read -ra scene_list <<< "$scenes"
IFS=, read -ra crf_list <<< "$crfs"
for scene in "${scene_list[@]}"; do
  for crf in "${crf_list[@]}"; do
    for pair in "$@"; do
      label="${pair%%=*}" bin="${pair#*=}"
      if grep -q "^$label,$scene,$crf," "$out"; then continue; fi
      "$bin" encode --scene "$scene" --size 512x512 --path orbit --step 2 --max-angle 10 \
        --frames "$frames" --transport av1 --crf "$crf" --psnr --stats "$tmp/s.jsonl" \
        -o "$tmp/s.ibrv" > /dev/null
      python3 - "$tmp/s.jsonl" "$label" "$scene" "$crf" "$(stat -c %s "$tmp/s.ibrv")" >> "$out" << 'EOF'
import json, sys
rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
psnr = [r["psnr_db"] for r in rows if r.get("psnr_db") is not None]
print("%s,%s,%s,%d,%.4f,%d" % (sys.argv[2], sys.argv[3], sys.argv[4],
      int(sys.argv[5]), sum(psnr) / len(psnr), len(rows)))
EOF
      tail -n 1 "$out"
    done
  done
done
