#!/usr/bin/env python3
"""The report of bench/video/aom_qm_rd.sh's CSV (docs/results.md, "AV1 quantization matrices
and the default crf"): per scene, each build's BD-rate against the reference build (bytes
against mean PSNR, bench/rd/bdrate.py), and for each build and crf whether it beats the
reference build's default crf on every scene: fewer bytes at no lower mean PSNR; and the bytes
each build needs for the reference's PSNR at its default crf (log-bytes interpolated linearly
between the two points around it; "above" when the build's best point stays below it).

Usage: bench/video/aom_qm_report.py OUT.csv [--reference LABEL] [--default-crf N]
"""

import argparse
import csv
import math
import os
import sys
from collections import defaultdict

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "rd"))
from bdrate import bd_rate  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("--reference", default="base")
    ap.add_argument("--default-crf", type=int, default=32)
    args = ap.parse_args()
    points = defaultdict(dict)  # (label, scene) -> crf -> (bytes, psnr)
    for row in csv.DictReader(open(args.csv)):
        points[(row["label"], row["scene"])][int(row["crf"])] = (
            int(row["bytes"]), float(row["mean_psnr_db"]))
    labels = sorted({l for l, _ in points}, key=lambda l: (l != args.reference, l))
    scenes = sorted({s for _, s in points})
    ref = args.reference

    print("## BD-rate against %s (all crfs each build has)" % ref)
    for label in labels[1:]:
        cells = []
        for scene in scenes:
            a, b = points.get((ref, scene)), points.get((label, scene))
            if not a or not b or len(a) < 2 or len(b) < 2:
                cells.append("%s: -" % scene)
                continue
            bd = bd_rate([v[0] for v in a.values()], [v[1] for v in a.values()],
                         [v[0] for v in b.values()], [v[1] for v in b.values()])
            cells.append("%s: %s" % (scene, "no overlap" if bd is None else "%+.1f%%" % bd))
        print("%s  %s" % (label, "  ".join(cells)))

    print("\n## Points against %s at crf %d (bytes %%, PSNR dB); * = fewer bytes, PSNR not lower"
          % (ref, args.default_crf))
    for label in labels:
        crfs = sorted({c for (l, _), pts in points.items() if l == label for c in pts})
        for crf in crfs:
            cells, wins, complete = [], 0, True
            for scene in scenes:
                base = points.get((ref, scene), {}).get(args.default_crf)
                p = points.get((label, scene), {}).get(crf)
                if not base or not p:
                    cells.append("%s: -" % scene)
                    complete = False
                    continue
                db, dp = 100.0 * (p[0] / base[0] - 1.0), p[1] - base[1]
                win = p[0] < base[0] and dp >= 0
                wins += win
                cells.append("%s: %+.1f%% %+.3f%s" % (scene, db, dp, "*" if win else ""))
            verdict = "  ALL" if complete and wins == len(scenes) else ""
            print("%s crf %d  %s%s" % (label, crf, "  ".join(cells), verdict))


    print("\n## Bytes at %s crf %d's mean PSNR, against its bytes" % (ref, args.default_crf))
    for label in labels[1:]:
        cells = []
        for scene in scenes:
            base = points.get((ref, scene), {}).get(args.default_crf)
            pts = sorted(points.get((label, scene), {}).values(), key=lambda v: v[1])
            if not base or len(pts) < 2:
                cells.append("%s: -" % scene)
                continue
            cells.append("%s: %s" % (scene, bytes_at(pts, base)))
        print("%s  %s" % (label, "  ".join(cells)))


def bytes_at(pts, base):
    """pts sorted by PSNR; the change of bytes at base's PSNR, as text."""
    target = base[1]
    if target > pts[-1][1]:
        return "above (best %.3f dB at %+.1f%%)" % (pts[-1][1], 100.0 * (pts[-1][0] / base[0] - 1))
    if target < pts[0][1]:
        return "below"
    for (r0, q0), (r1, q1) in zip(pts, pts[1:]):
        if q0 <= target <= q1:
            t = 0.0 if q1 == q0 else (target - q0) / (q1 - q0)
            r = math.exp(math.log(r0) + t * (math.log(r1) - math.log(r0)))
            return "%+.1f%%" % (100.0 * (r / base[0] - 1.0))
    return "-"


if __name__ == "__main__":
    main()
