#!/usr/bin/env python3
"""Splits video streams (docs/video-stream.md, version 2) into what their bytes are for.

    bench/video/ibrv_parts.py WIDTHxHEIGHT FILE.ibrv...

One line per file: frames (video records), bits/pixel/frame of the whole file, of it the
preview depth payloads, the framing (the 80-byte header and every record byte outside its
payload: kind, flags, LEB128 fields, the cameras of preview depth records, CRC), the video
packets, and the preview depth records' count and mean size. Walks the records as section 3
lays them out; it checks no checksum (ibrac decode does)."""
import sys


def leb(b, p):
    v, s = 0, 0
    while True:
        v |= (b[p] & 0x7F) << s
        s += 7
        p += 1
        if not b[p - 1] & 0x80:
            return v, p


def parts(b):
    assert b[:4] == b'IBRV' and int.from_bytes(b[4:6], 'little') == 2, 'not a version 2 video stream'
    out = {'framing': 80, 'depth': 0, 'video': 0, 'exact': 0, 'frames': 0, 'depth_records': 0}
    pos = 80
    while pos < len(b):
        kind = b[pos]
        _, p = leb(b, pos + 2)
        size, p = leb(b, p)
        fields = {3: 0, 1: 104, 4: 106}[kind]
        out['framing'] += p - pos + fields + 4
        name = {3: 'video', 1: 'exact', 4: 'depth'}[kind]
        out[name] += size
        out['frames'] += kind != 4
        out['depth_records'] += kind == 4
        pos = p + fields + size + 4
    assert pos == len(b), 'the records do not tile the file'
    return out


def main():
    w, h = (int(x) for x in sys.argv[1].split('x'))
    print('file,frames,whole_bpp,depth_bpp,framing_bpp,video_bpp,depth_records,depth_bytes_per_record')
    for f in sys.argv[2:]:
        b = open(f, 'rb').read()
        p = parts(b)
        scale = 8.0 / (w * h * p['frames'])
        per = p['depth'] / p['depth_records'] if p['depth_records'] else 0
        print(f"{f},{p['frames']},{len(b) * scale:.4f},{p['depth'] * scale:.4f},"
              f"{p['framing'] * scale:.5f},{p['video'] * scale:.4f},{p['depth_records']},{per:.0f}")


if __name__ == '__main__':
    main()
