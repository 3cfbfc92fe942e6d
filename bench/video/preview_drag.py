#!/usr/bin/env python3
"""What a drag's preview is worth at each preview depth scale and spacing, from the CSV lines of
ibrac_preview_bench (docs/results.md, "Preview depth: what a drag needs").

    bench/video/preview_drag.py [--step 2] [--frames 120] [--reference-every 5] [--latency 3] CSV...

The model of a drag along the orbit: the camera turns --step degrees a frame; IBRAC takes a new
reference every --reference-every frames (the encoder's centered --max-angle 4: every 5th frame);
a `preview depth` record goes out with a reference more than the spacing away from the last one
sent (docs/video-stream.md 4.2); the page shows its preview for input --latency frames ahead of
the latest frame it has, so it warps its preview reference by the distance of the latest frame
from it plus the latency. The preview's PSNR at a distance is the bench's mean over its
reference cameras (nearest-surface rule), interpolated linearly between the measured angles and
extrapolated beyond the last. One line per scale, dropped bits and spacing: records, depth
bytes of the drag, and the PSNR of the preview's mean MSE over the drag's frames.
"""
import argparse
import collections
import csv
import math


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--step', type=float, default=2.0)
    ap.add_argument('--frames', type=int, default=120)
    ap.add_argument('--reference-every', type=int, default=5)
    ap.add_argument('--latency', type=int, default=3)
    ap.add_argument('--spacings', default='0,10,20,30,40,60')
    ap.add_argument('csv', nargs='+', help='ibrac_preview_bench output, one file per --dropped-bits')
    a = ap.parse_args()
    psnr = collections.defaultdict(lambda: collections.defaultdict(list))
    size = collections.defaultdict(list)
    for name in a.csv:
        for r in csv.DictReader(open(name)):
            if r['sample'] != 'nearest':
                continue
            # The dropped bits are not in the CSV: the file name says them (..._kN.csv).
            k = int(name.rsplit('_k', 1)[1].split('.')[0]) if '_k' in name else 0
            key = (int(r['scale']), k)
            psnr[key][float(r['angle_deg'])].append(float(r['preview_psnr_db']))
            size[key].append(int(r['depth_bytes']))
    print('scale,dropped_bits,spacing_deg,records,depth_bytes,record_bytes,drag_preview_psnr_db')
    for key in sorted(psnr):
        angles = sorted(psnr[key])
        mean = [sum(psnr[key][x]) / len(psnr[key][x]) for x in angles]

        def at(d):
            if d <= angles[0]:
                return mean[0]
            for i in range(len(angles) - 1):
                if d <= angles[i + 1]:
                    t = (d - angles[i]) / (angles[i + 1] - angles[i])
                    return mean[i] + t * (mean[i + 1] - mean[i])
            slope = (mean[-1] - mean[-2]) / (angles[-1] - angles[-2])
            return mean[-1] + slope * (d - angles[-1])

        record = sum(size[key]) / len(size[key])
        for spacing in (float(x) for x in a.spacings.split(',')):
            sent, records, mse = None, 0, 0.0
            for f in range(a.frames):
                azimuth = a.step * f
                if f % a.reference_every == 0 and (sent is None or azimuth - sent > spacing):
                    sent, records = azimuth, records + 1
                mse += 10 ** (-at(azimuth - sent + a.step * a.latency) / 10)
            drag = -10 * math.log10(mse / a.frames)
            print('%d,%d,%g,%d,%.0f,%.0f,%.2f' % (key[0], key[1], spacing, records, record * records,
                                                record, drag))


if __name__ == '__main__':
    main()
