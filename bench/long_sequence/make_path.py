#!/usr/bin/env python3
"""The long sequence of issue 9 as a key-frame file (docs/camera-paths.md): 600 frames at 2
degrees a frame, an orbit (frames 0-180, one turn at the default distance D), then a zoom
(180-390, still turning, the distance falling to 0.55 D as the built-in zoom's does), then a
swing (390-599, plus and minus 30 degrees about where the zoom ended, at 0.55 D).

  make_path.py EYE_X EYE_Y EYE_Z CENTER_X CENTER_Y CENTER_Z > path.json

EYE is frame 0's camera position (the default viewpoint, `default_camera`) and CENTER the
scene's center, which run.sh reads from `ibrac info` of a one-frame stream. Key frames lie 60
degrees apart at most, so the slerp between them stays on the orbit.
"""
import json
import math
import sys


def eye_at(center, offset, azimuth_deg, scale):
    # The default viewpoint's offset turned about the vertical axis through the center (azimuth
    # from +z towards +x, as docs/camera-paths.md measures it) and scaled.
    a = math.radians(azimuth_deg)
    x, y, z = offset
    rx = x * math.cos(a) + z * math.sin(a)
    rz = -x * math.sin(a) + z * math.cos(a)
    return [center[0] + rx * scale, center[1] + y * scale, center[2] + rz * scale]


def main():
    if len(sys.argv) != 7:
        sys.exit(__doc__)
    v = [float(a) for a in sys.argv[1:]]
    eye0, center = v[:3], v[3:]
    offset = [eye0[i] - center[i] for i in range(3)]
    keys = []  # (frame, azimuth, distance scale)
    for f in range(0, 181, 30):  # orbit
        keys.append((f, 2.0 * f, 1.0))
    for f in (210, 240, 270, 300, 330, 360, 390):  # zoom, turning on
        keys.append((f, 2.0 * f, 1.0 - 0.45 * (f - 180) / 210.0))
    swing_center = 2.0 * 390
    f, side = 390, 1
    while f < 599:  # swing: to +30, to -30, ... at 2 degrees a frame
        nxt = min(599, f + (15 if f == 390 else 30))
        target = swing_center + 30.0 * side if nxt - f == 30 or f == 390 else None
        if target is None:  # the last, shorter stretch: 2 degrees a frame towards the next side
            last_az = keys[-1][1]
            target = last_az + 2.0 * (nxt - f) * (1 if side > 0 else -1)
        keys.append((nxt, target, 0.55))
        f, side = nxt, -side
    path = {
        "fov": 40,
        "keyframes": [
            {"frame": k, "eye": eye_at(center, offset, az, s), "target": center}
            for k, az, s in keys
        ],
    }
    json.dump(path, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
