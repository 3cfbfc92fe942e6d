#!/usr/bin/env python3
"""One JSON line for a configuration of bench/whole_stream/run.sh:

  summarize.py NAME STATS WIDTH HEIGHT [RATE_CONTROL_LINE]

stream_summary.py's figures (whole stream bits/pixel/frame over the displayed frames, the mean
PSNR over the frames that are not exact, the lowest frame, R_M's share) plus the references'
share of the bits, their mean size in bits/pixel, and the frames under 33 dB.
"""
import json
import os
import subprocess
import sys

name, stats, width, height = sys.argv[1:5]
here = os.path.dirname(os.path.realpath(__file__))
line = subprocess.run([sys.executable, os.path.join(here, "..", "stream_summary.py"), stats,
                       width, height], check=True, capture_output=True, text=True).stdout
out = {"name": name, **json.loads(line)}
rows = [json.loads(l) for l in open(stats) if l.strip()]
i_rows = [r for r in rows if r["type"] == "I"]
total = 80 + sum(r["bytes"] for r in rows)
out["i_share"] = round(sum(r["bytes"] for r in i_rows) / total, 3)
out["i_mean_bpp"] = round(sum(r["bpp"] for r in i_rows) / len(i_rows), 3) if i_rows else None
out["below_33"] = sum(1 for r in rows
                      if not r.get("hidden") and r.get("psnr_db") is not None
                      and r["psnr_db"] < 33)
if len(sys.argv) > 5 and sys.argv[5]:
    out["rate_control"] = sys.argv[5]
print(json.dumps(out), flush=True)
