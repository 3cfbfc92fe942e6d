#!/usr/bin/env python3
"""Tables and plots of the rate-distortion benchmark (bench/rd/run.sh).

Reads bench/results/rd_<scene>_<path>.csv (ibrac_video_bench --set rd: one row per curve and
point), writes a Markdown report (the points, the BD-rates of each pair, issue 8's targets) and
one gnuplot plot per scene and path.

Quality is the PSNR of the mean per-frame MSE over all frames (`sequence_psnr_db`: lossless
frames count with MSE 0), the same for every codec; rate is bits per pixel per frame of the
whole stream. "payload" figures leave out the project's record framing (sequence header, every
record's fixed fields and CRC) and IVF's container, to show what the framing costs.

Usage: bench/rd/report.py [--markdown FILE] [--figures DIR] CSV...
"""

import argparse
import csv
import math
import os
import re
import subprocess
import tempfile
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bdrate  # noqa: E402

SVT = "svt-av1 full"
# Today's IBRAC stream at its best: the points of every reference policy and tolerance run
# ("ibrac a6", "ibrac a20", ...) that no other point beats in both rate and PSNR.
TODAY = "ibrac stream, best"


class Point:
    def __init__(self, row):
        self.curve = row["codec"]
        self.setting = row["setting"]
        self.bpp = float(row["bits_per_pixel_per_frame"])
        self.psnr = float(row["sequence_psnr_db"])
        total = int(row["total_bytes"])
        framing = int(row.get("framing_bytes") or 0)
        depth = int(row.get("depth_bytes") or 0)
        self.payload_bpp = self.bpp * (total - framing) / total if total else self.bpp
        self.video_bpp = self.bpp * (total - framing - depth) / total if total else self.bpp
        self.depth_share = depth / total if total else 0
        self.rendered = float(row.get("rendered_fraction") or 1)
        self.server_ms = float(row["server_ms_per_frame"])
        self.decode_ms = float(row["decode_ms_per_frame"])
        self.frames = int(row["frames"])
        self.intra = row.get("intra_frames") or ""


def read_curves(path):
    curves = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            p = Point(row)
            curves.setdefault(p.curve, []).append(p)
    for pts in curves.values():
        pts.sort(key=lambda p: p.psnr)
    stream = [p for c, pts in curves.items() if re.match(r"ibrac a\d", c) for p in pts]
    front = [p for p in stream
             if not any(q.bpp <= p.bpp and q.psnr >= p.psnr and q is not p for q in stream)]
    if front:
        curves[TODAY] = sorted(front, key=lambda p: p.psnr)
    return curves


RATES = {"whole": lambda p: p.bpp, "payload": lambda p: p.payload_bpp,
         "video": lambda p: p.video_bpp}


def bd(curves, a, b, kind="whole"):
    """BD-rate of curve a against curve b (percent more bits a needs than b), or None. kind:
    "whole" stream, "payload" (no framing), "video" (no framing, no preview depth)."""
    if a not in curves or b not in curves:
        return None
    pa, pb = curves[a], curves[b]
    rate = RATES[kind]
    try:
        return bdrate.bd_rate([rate(p) for p in pb], [p.psnr for p in pb],
                              [rate(p) for p in pa], [p.psnr for p in pa])
    except ValueError:
        return None


def pct(v):
    return "no overlap" if v is None else "%+.0f%%" % v


def three(curves, a, b):
    """The BD-rate of a against b for the whole stream / without framing / video alone."""
    return " / ".join(pct(bd(curves, a, b, k)) for k in ("whole", "payload", "video"))


def fewer_bits(curves, a, b, kind="whole"):
    """How many times fewer bits curve a needs than b at equal PSNR: the geometric mean over the
    PSNR overlap (1 + BD-rate); without overlap, a's highest-PSNR point against b's lowest.
    kind applies to a's rate (b is today's stream, whole)."""
    if a not in curves or b not in curves:
        return "", None
    rate = RATES[kind]
    alone = {b: curves[b], a: [_with_rate(p, rate(p)) for p in curves[a]]}
    v = bd(alone, b, a)
    if v is not None:
        return "%.0fx (BD)" % (1 + v / 100), 1 + v / 100
    hi = max(curves[a], key=lambda p: p.psnr)
    lo = min(curves[b], key=lambda p: p.psnr)
    ratio = lo.bpp / rate(hi)
    return ("%.0fx (no overlap: %.2f dB against %.2f dB)" % (ratio, hi.psnr, lo.psnr), ratio)


def _with_rate(p, bpp):
    q = Point.__new__(Point)
    q.__dict__.update(p.__dict__)
    q.bpp = bpp
    return q


def speedup(curves, a, b):
    """Server frames per second of curve a over curve b at equal PSNR: per point of a inside b's
    PSNR range, b's server time interpolated at a's PSNR over a's. Returns (min, max) or None."""
    if a not in curves or b not in curves:
        return None
    pb = curves[b]
    ratios = []
    for p in curves[a]:
        t = bdrate.value_at([q.server_ms for q in pb], [q.psnr for q in pb], p.psnr)
        if t is not None:
            ratios.append(t / p.server_ms)
    return (min(ratios), max(ratios)) if ratios else None


def label_of(path):
    m = re.match(r"rd_(.+)_([a-z]+)\.csv$", os.path.basename(path))
    return (m.group(1), m.group(2)) if m else (os.path.basename(path), "")


# Curve styles: colour by encoder, line by what it coded.
COLOURS = {"av1": "#1f77b4", "vp9": "#2ca02c", "h264": "#d62728", "svt-av1": "#9467bd",
           "x265": "#8c564b", "mpeg2": "#7f7f7f", "ibrac": "#000000"}


def style(curve):
    m = re.match(r"ibrac-(\w+) ([ac])(\d+)( s\d+)?", curve)
    if m:
        dash = 5 if m.group(4) else 6 if m.group(2) == "c" else 2 if m.group(3) == "6" else 3
        return COLOURS.get(m.group(1), "#000000"), dash, 7, "%s on IBRAC frames, max-angle %s%s%s" % (
            m.group(1), m.group(3), ", references centered" if m.group(2) == "c" else "",
            ", preview depth every %s deg" % m.group(4)[2:] if m.group(4) else "")
    m = re.match(r"ibrac a(\d+)", curve)
    if m:
        return "#000000", 1 if m.group(1) == "6" else 4, 5, "IBRAC stream today, max-angle " + \
            m.group(1)
    if curve == TODAY:
        return "#000000", 1, 5, "IBRAC stream today (best over --max-angle and --tolerance)"
    enc = curve.split(" ")[0]
    return COLOURS.get(enc, "#17becf"), 1, 9, "%s on full renders" % enc


def plot(curves, title, png, workdir):
    # Today's stream as one curve over its policies (its best points), not a curve per policy.
    names = sorted((c for c in curves if not re.match(r"ibrac a\d", c)),
                   key=lambda c: (not c.startswith("ibrac-"), c == TODAY, c))
    plots = []
    for i, name in enumerate(names):
        dat = os.path.join(workdir, "curve%d.dat" % i)
        with open(dat, "w") as f:
            for p in sorted(curves[name], key=lambda p: p.bpp):
                f.write("%.6f %.4f\n" % (p.bpp, p.psnr))
        colour, dash, pt, text = style(name)
        plots.append("'%s' using 1:2 with linespoints lw 2 dt %d pt %d ps 0.8 lc rgb '%s' "
                     "title \"%s\"" % (dat, dash, pt, colour, text))
        if name.startswith("ibrac-av1"):
            # What the video packets alone cost: the gap to the whole stream is the preview
            # depth and the record framing.
            alone = os.path.join(workdir, "alone%d.dat" % i)
            with open(alone, "w") as f:
                for p in sorted(curves[name], key=lambda p: p.video_bpp):
                    f.write("%.6f %.4f\n" % (p.video_bpp, p.psnr))
            plots.append("'%s' using 1:2 with linespoints lw 1 dt %d pt 6 ps 0.8 lc rgb '%s' "
                         "title \"%s, video alone\"" % (alone, dash, colour, text))
    gp = "\n".join([
        "set terminal pngcairo size 1000,800 font 'DejaVu Sans,11'",
        "set output '%s'" % png,
        "set title \"%s\"" % title,
        "set logscale x",
        "set xlabel 'bits per pixel per frame, whole stream (log scale)' offset 0,0.4",
        "set ylabel 'PSNR of the mean MSE, RGB, against the full renders (dB)'",
        "set grid xtics ytics mxtics",
        "set key outside bottom center horizontal Left reverse maxcols 2 height 2 box",
        "plot " + ", \\\n  ".join(plots),
    ])
    script = os.path.join(workdir, "plot.gp")
    with open(script, "w") as f:
        f.write(gp + "\n")
    subprocess.run(["gnuplot", script], check=True)


# The transport's defaults (`ibrac encode --transport av1`), the curve the summary compares.
DEFAULT = "ibrac-av1 c4"


def summary_row(scene, camera_path, curves):
    """One line of the summary across scenes and paths, for the default AV1 curve."""
    c = DEFAULT if DEFAULT in curves else next(
        (x for x in sorted(curves) if x.startswith("ibrac-av1")), None)
    if c is None:
        return None
    pts = curves[c]
    rendered = sum(p.rendered for p in pts) / len(pts)
    top = max(pts, key=lambda p: p.psnr)
    svt = curves.get(SVT)
    span = "%.1f-%.1f dB" % (min(p.psnr for p in svt), max(p.psnr for p in svt)) if svt else ""
    sp = speedup(curves, c, "av1 full")
    fb, _ = fewer_bits(curves, c, TODAY)
    full = ", ".join("%s %s" % (e, pct(bd(curves, e + " full", SVT)))
                     for e in ("av1", "vp9", "h264", "x265", "mpeg2") if e + " full" in curves)
    return "| %s, %s | %s | %.2f dB | %s | %.1f%% | %s / %s | %s / %s | %s | %s | %s |" % (
        scene, camera_path, c, top.psnr, span, 100 * rendered, pct(bd(curves, c, SVT)),
        pct(bd(curves, c, SVT, "video")), pct(bd(curves, c, "av1 full")),
        pct(bd(curves, c, "av1 full", "video")), fb,
        "%.1f-%.1fx" % sp if sp else "no overlap", full)


SUMMARY_HEAD = [
    "| scene, path | curve | IBRAC frames' highest PSNR | SVT-AV1's PSNR range | ray-cast | "
    "BD-rate vs SVT-AV1 on full renders: whole / video alone | vs libaom (the same encoder) on "
    "full renders: whole / video alone | fewer bits than today's IBRAC stream | server fps vs "
    "full renders + libaom, equal PSNR | on the full renders vs SVT-AV1 |",
    "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]


def report(paths, figures, md):
    out = []
    targets = []
    summary = []
    for path in paths:
        scene, camera_path = label_of(path)
        curves = read_curves(path)
        if not curves:
            continue
        frames = next(iter(curves.values()))[0].frames
        title = "%s, %s, %d frames" % (scene, camera_path, frames)
        out.append("### %s\n" % title)
        if figures:
            os.makedirs(figures, exist_ok=True)
            png = os.path.join(figures, "rd_%s_%s.png" % (scene, camera_path))
            with tempfile.TemporaryDirectory() as work:
                plot(curves, title, png, work)
            rel = os.path.relpath(png, os.path.dirname(os.path.abspath(md)) if md else ".")
            out.append("![rate-distortion, %s](%s)\n" % (title, rel))

        video = sorted(c for c in curves if c.startswith("ibrac-"))
        out.append("| IBRAC frames as | BD-rate vs the same encoder on full renders: whole "
                   "stream / no framing / video alone | the same vs SVT-AV1 low-delay on full "
                   "renders | fewer bits than today's IBRAC stream | preview depth, share of "
                   "the stream | pixels ray-cast | server fps vs full renders, same encoder, "
                   "equal PSNR |")
        out.append("| --- | --- | --- | --- | --- | --- | --- |")
        for c in video:
            codec = re.match(r"ibrac-(\w+)", c).group(1)
            same = codec + " full"
            sp = speedup(curves, c, same)
            fb, _ = fewer_bits(curves, c, TODAY)
            rendered = sum(p.rendered for p in curves[c]) / len(curves[c])
            depth = [p.depth_share for p in curves[c]]
            out.append("| %s | %s | %s | %s | %.0f-%.0f%% | %.1f%% | %s |" % (
                c, three(curves, c, same), three(curves, c, SVT), fb, 100 * min(depth),
                100 * max(depth), 100 * rendered, "%.1f-%.1fx" % sp if sp else "no overlap"))
        if not video:
            out.append("| (no video transport run) | | | | | | |")
        others = [c for c in curves if c.endswith(" full") and c != SVT]
        if SVT in curves and others:
            out.append("\nOn the full renders, BD-rate against SVT-AV1 low-delay: " + ", ".join(
                "%s %s" % (c, pct(bd(curves, c, SVT))) for c in sorted(others)) + ".\n")

        out.append("<details><summary>every point</summary>\n")
        out.append("| curve | point | bits/pixel/frame | no framing | video alone | PSNR dB | "
                   "IBRAC I-frames | ray-cast | server ms/frame | decode ms/frame |")
        out.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for c in sorted(curves):
            if c == TODAY:
                continue
            for p in sorted(curves[c], key=lambda p: -p.bpp):
                out.append("| %s | %s | %.4f | %.4f | %.4f | %.2f | %s | %.1f%% | %.1f | %.2f |"
                           % (c, p.setting, p.bpp, p.payload_bpp, p.video_bpp, p.psnr,
                              p.intra if c.startswith("ibrac") else "", 100 * p.rendered,
                              p.server_ms, p.decode_ms))
        out.append("\n</details>\n")

        if scene == "brainsmall" and camera_path == "orbit":
            targets.append(target_rows(curves))
        row = summary_row(scene, camera_path, curves)
        if row:
            summary.append(row)

    if summary:
        out.insert(0, "### Across scenes and paths (%s, the defaults)\n\n" % DEFAULT +
                   "\n".join(SUMMARY_HEAD + summary) + "\n")
    if targets:
        out.insert(0, targets[0] + "\n")
    text = "\n".join(out) + "\n"
    if md:
        with open(md, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


def target_rows(curves):
    """Issue 8's targets on brainsmall.den orbit, for each AV1-on-IBRAC curve measured."""
    rows = ["| target (issue 8, brainsmall.den orbit) | goal | measured |", "| --- | --- | --- |"]
    av1 = sorted(c for c in curves if c.startswith("ibrac-av1"))
    if not av1:
        rows.append("| (ibrac-av1 not run) | | |")
    for c in av1:
        rendered = sum(p.rendered for p in curves[c]) / len(curves[c])
        rows.append("| pixels R_M ray-casts, %s | at most 25%% | %.1f%% |" % (c, 100 * rendered))
        rows.append("| BD-rate against SVT-AV1 low-delay on full renders, %s | at most +25%% "
                    "| %s (whole stream / no framing / video alone) |" % (c, three(curves, c, SVT)))
        fb, _ = fewer_bits(curves, c, TODAY)
        fv, _ = fewer_bits(curves, c, TODAY, "video")
        rows.append("| fewer bits than today's IBRAC stream at equal PSNR, %s | at least 30x | %s "
                    "(video alone: %s) |" % (c, fb, fv))
        sp = speedup(curves, c, "av1 full")
        rows.append("| server frames per second against full renders + libaom, equal PSNR, %s "
                    "| (more) | %s |" % (c, "%.1f-%.1fx" % sp if sp else "no overlap"))
    return "\n".join(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", help="write the report here (default: stdout)")
    ap.add_argument("--figures", help="write one PNG plot per scene and path here")
    ap.add_argument("csv", nargs="+")
    args = ap.parse_args()
    report(args.csv, args.figures, args.markdown)


if __name__ == "__main__":
    main()
