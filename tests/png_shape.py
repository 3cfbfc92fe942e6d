#!/usr/bin/env python3
"""Prints the shape of what a rendered PNG shows, for the CLI tests.

Usage: png_shape.py FILE.png
Output, one line: width height count x0 y0 x1 y1 top bottom, where the pixels that differ from
the top-left corner's color (the background) number `count`, lie in the box x0..x1, y0..y1
(inclusive), and `top` and `bottom` are the widths of that set in the upper and lower quarter of
the box (the widest row of each). Reads 8-bit RGB/RGBA non-interlaced PNGs (what ibrac writes)
with the standard library alone.
"""
import struct
import sys
import zlib


def read_png(path):
    data = open(path, 'rb').read()
    if data[:8] != b'\x89PNG\r\n\x1a\n':
        sys.exit(f'{path}: not a PNG')
    pos, idat, width = 8, b'', 0
    while pos < len(data):
        length, kind = struct.unpack_from('>I4s', data, pos)
        body = data[pos + 8:pos + 8 + length]
        if kind == b'IHDR':
            width, height, depth, color, _, _, interlace = struct.unpack('>IIBBBBB', body)
            if depth != 8 or color not in (2, 6) or interlace:
                sys.exit(f'{path}: only 8-bit RGB/RGBA non-interlaced PNGs')
            channels = 3 if color == 2 else 4
        elif kind == b'IDAT':
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        rows.append([tuple(line[x * channels:x * channels + 3]) for x in range(width)])
        prev = line
    return width, height, rows


def main():
    width, height, rows = read_png(sys.argv[1])
    background = rows[0][0]
    inside = [[x for x in range(width) if rows[y][x] != background] for y in range(height)]
    ys = [y for y in range(height) if inside[y]]
    if not ys:
        print(width, height, 0, -1, -1, -1, -1, 0, 0)
        return
    y0, y1 = ys[0], ys[-1]
    x0 = min(min(r) for r in inside if r)
    x1 = max(max(r) for r in inside if r)
    quarter = max(1, (y1 - y0 + 1) // 4)
    row_width = lambda y: (max(inside[y]) - min(inside[y]) + 1) if inside[y] else 0
    top = max(row_width(y) for y in range(y0, y0 + quarter))
    bottom = max(row_width(y) for y in range(y1 - quarter + 1, y1 + 1))
    count = sum(len(r) for r in inside)
    print(width, height, count, x0, y0, x1, y1, top, bottom)


main()
