#!/usr/bin/env python3
"""One line of figures for a .ibrac stream from `ibrac encode --stats FILE [--psnr]`
(docs/architecture.md, "Per-frame stats"):

  bench/stream_summary.py STATS WIDTH HEIGHT

whole stream bits/pixel/frame (every record and the 80-byte header over the displayed frames:
hidden references, docs/bitstream.md 3.4, cost bits but are not frames), the P-frames' median
bits/pixel and PSNR (without the exact copies that show a hidden reference, a P-frame from it
alone with no residual), the mean PSNR over every displayed frame that is not exact, and the
share of displayed pixels R_M ray-cast (I-frames and hidden references whole, P-frames their
residual).
"""
import json
import statistics
import sys


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    pixels = int(sys.argv[2]) * int(sys.argv[3])
    rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
    shown = [r for r in rows if not r.get("hidden")]
    total_bytes = 80 + sum(r["bytes"] for r in rows)
    cast = sum(r["rendered_fraction"] for r in rows)
    # A copy of a hidden reference is a P-frame with no residual: R_I's own-camera rule (6.0)
    # settles it whole.
    p = [r for r in shown if r["type"] == "P" and r["residual_pixels"] > 0]
    psnr_p = [r["psnr_db"] for r in p if r.get("psnr_db") is not None]
    psnr_all = [r["psnr_db"] for r in shown if r.get("psnr_db") is not None]
    out = {
        "frames": len(shown),
        "records": len(rows),
        "I": sum(1 for r in rows if r["type"] == "I"),
        "whole_bpp_per_frame": round(8.0 * total_bytes / (pixels * len(shown)), 4),
        "p_median_bpp": round(statistics.median(r["bpp"] for r in p), 4) if p else None,
        "p_median_psnr": round(statistics.median(psnr_p), 2) if psnr_p else None,
        "mean_psnr_not_exact": round(statistics.mean(psnr_all), 2) if psnr_all else None,
        "min_psnr": round(min(psnr_all), 2) if psnr_all else None,
        "ray_cast_fraction": round(cast / len(shown), 4),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
