#!/usr/bin/env python3
"""Splits video streams (docs/video-stream.md, version 2) into what their bytes are for.

    bench/video/ibrv_parts.py WIDTHxHEIGHT FILE.ibrv...

One line per file: frames (video records), bits/pixel/frame of the whole file, of it the
preview depth payloads, the framing (the 80-byte header and every record byte outside its
payload: kind, flags, LEB128 fields, the cameras of preview depth records, CRC), the video
packets, and the preview depth records' count and mean size. Walks the records as section 3
lays them out; it checks no checksum (ibrac decode does)."""
import sys


# Bytes between a record's payload_size field and its payload, by kind (section 3): the camera
# of `exact` and `preview depth` records, and the scale and dropped_bits of the latter.
KINDS = {3: ('video', 0), 1: ('exact', 104), 4: ('depth', 106)}


def leb(b, p):
    """The LEB128 value at b[p] and the offset after it (section 3.1, not validated)."""
    v, s = 0, 0
    while True:
        v |= (b[p] & 0x7F) << s
        s += 7
        p += 1
        if not b[p - 1] & 0x80:
            return v, p


def records(b):
    """The records of a version 2 stream, in order: dicts with the record's offset `pos`, its
    `kind` (1, 3 or 4), `frame`, `size` (payload_size), the offset `size_at` and byte count
    `size_len` of its payload_size field, the offset `payload` of its payload and `end` (the
    offset after its CRC). Also used by tests/vectors/make_vectors.sh and tests/cli_video_test.sh
    to damage streams at a chosen field."""
    assert b[:4] == b'IBRV' and int.from_bytes(b[4:6], 'little') == 2, 'not a version 2 video stream'
    pos, out = 80, []
    while pos < len(b):
        kind = b[pos]
        frame, size_at = leb(b, pos + 2)
        size, p = leb(b, size_at)
        payload = p + KINDS[kind][1]
        out.append(dict(pos=pos, kind=kind, frame=frame, size=size, size_at=size_at,
                        size_len=p - size_at, payload=payload, end=payload + size + 4))
        pos = payload + size + 4
    return out


def parts(b):
    out = {'framing': 80, 'depth': 0, 'video': 0, 'exact': 0, 'frames': 0, 'depth_records': 0}
    end = 80
    for r in records(b):
        name = KINDS[r['kind']][0]
        out['framing'] += r['end'] - r['pos'] - r['size']
        out[name] += r['size']
        out['frames'] += r['kind'] != 4
        out['depth_records'] += r['kind'] == 4
        end = r['end']
    assert end == len(b), 'the records do not tile the file'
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
