#!/usr/bin/env python3
"""Writes a VolPack .den volume reduced 2x each way (the mean of each 2x2x2 block; an odd last
layer averages what it has) as raw uint8 voxels, x fastest, and prints its --dims:

  bench/paper_table1/halve_den.py IN.den OUT.raw      -> prints e.g. 64x64x42

For the paper's Table 1 (e), a 64x64x64 volume the paper does not name: brainsmall.den
(128x128x84) halved keeps its shape at about the paper's voxel count (172 k against 262 k).
"""
import struct
import sys


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    data = open(sys.argv[1], "rb").read()
    if len(data) < 62:
        sys.exit(f"{sys.argv[1]}: shorter than a .den header")
    fields = struct.unpack("<h27hhi", data[:62])
    nx, ny, nz = fields[25:28]  # map_len
    length = fields[29]
    voxels = data[62:62 + length]
    if nx * ny * nz != length or len(voxels) != length:
        sys.exit(f"{sys.argv[1]}: map_len {nx}x{ny}x{nz} does not match {length} voxels")
    mx, my, mz = (nx + 1) // 2, (ny + 1) // 2, (nz + 1) // 2
    out = bytearray(mx * my * mz)
    for z in range(mz):
        for y in range(my):
            for x in range(mx):
                total = count = 0
                for dz in (0, 1):
                    for dy in (0, 1):
                        for dx in (0, 1):
                            sx, sy, sz = 2 * x + dx, 2 * y + dy, 2 * z + dz
                            if sx < nx and sy < ny and sz < nz:
                                total += voxels[(sz * ny + sy) * nx + sx]
                                count += 1
                out[(z * my + y) * mx + x] = (total + count // 2) // count
    open(sys.argv[2], "wb").write(out)
    print(f"{mx}x{my}x{mz}")


if __name__ == "__main__":
    main()
