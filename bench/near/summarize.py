#!/usr/bin/env python3
"""Summarizes the stats files of bench/near/run.sh into one CSV line per --near.

PSNR is the project's psnr_rgb against R_M's full render of each camera (`ibrac encode --psnr`).
`stream_psnr_db` is 10 log10(255^2 / MSE) of the MSE averaged over every frame, lossless frames
counting 0; `p_*` are P-frames only, `i_*` I-frames only (lossless I-frames have no PSNR).
"""
import json
import math
import os
import statistics
import sys

out_dir, nears = sys.argv[1], sys.argv[2].split(",")
print("near,frames,i_frames,stream_bits_per_pixel_frame,i_bpp_mean,p_bpp_mean,p_bpp_median,"
      "i_share_of_bits,p_psnr_mean_db,p_psnr_median_db,i_psnr_mean_db,stream_psnr_db,"
      "rendered_fraction_mean,p_residual_fraction_median")
for n in nears:
    lines = [json.loads(l) for l in open(os.path.join(out_dir, f"near_{n}.stats"))]
    size = os.path.getsize(os.path.join(out_dir, f"near_{n}.ibrac"))
    i = [l for l in lines if l["type"] == "I"]
    p = [l for l in lines if l["type"] == "P"]
    pixels = 8 * lines[0]["bytes"] / lines[0]["bpp"]  # bpp = 8 bytes / (width height)
    mse = []
    for l in lines:
        mse.append(0.0 if l["psnr_db"] is None else 255.0 ** 2 / 10 ** (l["psnr_db"] / 10))
    i_bytes = sum(l["bytes"] for l in i)
    all_bytes = sum(l["bytes"] for l in lines)
    stream_bits = 8 * size / (pixels * len(lines))  # the whole file, header included
    i_psnr = [l["psnr_db"] for l in i if l["psnr_db"] is not None]
    m = sum(mse) / len(mse)
    print(",".join(str(x) for x in [
        n, len(lines), len(i), f"{stream_bits:.4f}",
        f"{statistics.mean(l['bpp'] for l in i):.4f}" if i else "",
        f"{statistics.mean(l['bpp'] for l in p):.4f}" if p else "",
        f"{statistics.median(l['bpp'] for l in p):.4f}" if p else "",
        f"{i_bytes / all_bytes:.3f}",
        f"{statistics.mean(l['psnr_db'] for l in p):.2f}" if p else "",
        f"{statistics.median(l['psnr_db'] for l in p):.2f}" if p else "",
        f"{statistics.mean(i_psnr):.2f}" if i_psnr else "inf",
        f"{10 * math.log10(255 ** 2 / m):.2f}" if m > 0 else "inf",
        f"{statistics.mean(l['rendered_fraction'] for l in lines):.4f}",
        f"{statistics.median(l['residual_fraction'] for l in p):.4f}" if p else "",
    ]))
