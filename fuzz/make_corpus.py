#!/usr/bin/env python3
"""Writes the seed corpus of every fuzz target into fuzz/corpus/<target>/ (fuzz/README.md).

Streams come from the project's own encoder (`ibrac encode`, path given as the first argument);
everything else is built here byte by byte, small and valid, so that the fuzzer starts from
inputs that reach deep into each parser. The last byte(s) of each seed are the target's option
bytes (see the header comment of each fuzz_<name>.cpp). Deterministic: running it again writes
the same files. Reproducers of bugs found by fuzzing are kept beside the seeds, named
`bug-<what>`; this script never touches them.

  python3 fuzz/make_corpus.py build/bin/ibrac
"""
import os
import struct
import subprocess
import sys
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "corpus")


def put(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "seed-" + name), "wb") as f:
        f.write(data)


def gzip_bytes(data):
    c = zlib.compressobj(6, zlib.DEFLATED, 31)
    return c.compress(data) + c.flush()


def records(stream):
    """(offset, bytes) of each frame record, by size fields (docs/bitstream.md section 3)."""
    out, pos = [], 80
    while pos + 4 <= len(stream):
        n = struct.unpack_from("<I", stream, pos)[0] + 4
        out.append((pos, stream[pos:pos + n]))
        pos += n
    return out


def streams(ibrac):
    specs = {
        "mesh_48x32_4f": ["--scene", "builtin:mesh", "--size", "48x32", "--frames", "4"],
        "volume_32x24_derived": ["--scene", "builtin:volume", "--size", "32x24", "--frames", "4",
                                 "--derived-references"],
        "mesh_24x16_iframes": ["--scene", "builtin:mesh", "--size", "24x16", "--frames", "5",
                               "--iframe-interval", "2", "--step", "20"],
        # near-lossless colors (docs/bitstream.md 5.5), with derived references
        "volume_32x24_near3": ["--scene", "builtin:volume", "--size", "32x24", "--frames", "4",
                               "--derived-references", "--near", "3"],
        # Version 2: hidden references ahead, P-frames from two references.
        "mesh_48x32_two_refs": ["--scene", "builtin:mesh", "--size", "48x32", "--frames", "5",
                                "--step", "3", "--references", "2", "--max-angle", "4"],
        # Version 2: view-dependent planes (5.6, 6.8) in I-frames and derived residuals.
        "mesh_32x24_view_dependent": ["--scene", "builtin:mesh", "--size", "32x24", "--frames", "4",
                                      "--bounces", "1", "--view-dependent", "0.05",
                                      "--derived-references"],
        # Version 2: the magnification limit (header byte 75, 6.9) on a zoom.
        "mesh_32x24_magnified": ["--scene", "builtin:mesh", "--size", "32x24", "--path", "zoom",
                                 "--frames", "4", "--step", "1", "--max-angle", "0",
                                 "--max-residual", "1", "--max-magnification", "1.25"],
        # Version 2: an `exact` I-frame (flag bit 2) after near-lossless frames.
        "volume_24x16_rest_exact": ["--scene", "builtin:volume", "--size", "24x16", "--frames", "3",
                                    "--near", "2", "--end-at-rest"],
    }
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in specs.items():
            path = os.path.join(tmp, name + ".ibrac")
            subprocess.run([ibrac, "encode", "--quality", "fast", "--threads", "1", "-o", path] + args,
                           check=True, stdout=subprocess.DEVNULL)
            with open(path, "rb") as f:
                out[name] = f.read()
    return out


def stream_seeds(ibrac):
    s = streams(ibrac)
    mesh = s["mesh_48x32_4f"]
    # decoder: bit 0 repair CRCs, bit 1 index_stream, bit 2 second decode on 3 threads, bit 3 preview
    put("decoder", "mesh_48x32_4f", mesh + b"\x00")
    put("decoder", "mesh_48x32_4f_all_options", mesh + b"\x0f")
    put("decoder", "volume_32x24_derived", s["volume_32x24_derived"] + b"\x05")
    put("decoder", "mesh_24x16_iframes", s["mesh_24x16_iframes"] + b"\x08")
    put("decoder", "volume_32x24_near3", s["volume_32x24_near3"] + b"\x05")
    put("decoder", "mesh_truncated", mesh[: len(mesh) * 2 // 3] + b"\x02")
    two = s["mesh_48x32_two_refs"]
    put("decoder", "mesh_48x32_two_refs", two + b"\x0f")
    lost = bytearray(two)
    lost[records(two)[1][0] + 200] ^= 0x40  # inside the first hidden reference
    put("decoder", "mesh_two_refs_lost_hidden", bytes(lost) + b"\x02")
    put("decoder", "mesh_32x24_view_dependent", s["mesh_32x24_view_dependent"] + b"\x0f")
    put("decoder", "mesh_32x24_magnified", s["mesh_32x24_magnified"] + b"\x0d")
    put("decoder", "volume_24x16_rest_exact", s["volume_24x16_rest_exact"] + b"\x05")
    damaged = bytearray(mesh)
    damaged[records(mesh)[1][0] + 200] ^= 0x40  # inside the first P-frame
    put("decoder", "mesh_damaged_p_frame", bytes(damaged) + b"\x02")
    put("decoder", "mesh_damaged_repaired", bytes(damaged) + b"\x03")
    # index_stream: bit 0 repair the header CRC, bit 1 every record's
    put("index_stream", "mesh_48x32_4f", mesh + b"\x00")
    put("index_stream", "mesh_24x16_iframes", s["mesh_24x16_iframes"] + b"\x00")
    put("index_stream", "mesh_damaged_size", mesh[:80] + b"\xff\xff\xff\x7f" + mesh[84:] + b"\x00")
    put("index_stream", "mesh_truncated", mesh[: len(mesh) - 100] + b"\x00")
    # sequence_header: bit 0 repair the CRC
    put("sequence_header", "mesh_48x32", mesh[:80] + b"\x00")
    put("sequence_header", "volume_32x24", s["volume_32x24_derived"][:80] + b"\x01")
    put("sequence_header", "volume_32x24_near3", s["volume_32x24_near3"][:80] + b"\x01")
    # frame_record against a 48x32 header with max_references 1 (option byte 0)
    recs = records(mesh)
    put("frame_record", "intra", recs[0][1] + b"\x00")
    put("frame_record", "predicted", recs[1][1] + b"\x00")
    put("frame_record", "predicted_repair", recs[2][1] + b"\x18")
    put("frame_record", "predicted_version1", recs[1][1] + b"\x80")
    two = records(s["mesh_48x32_two_refs"])
    put("frame_record", "hidden_intra", two[1][1] + b"\x01")
    put("frame_record", "two_references", two[2][1] + b"\x01")


def den(x, y, z, data):
    h = bytearray(62)
    struct.pack_into("<h", h, 0, 1)
    for i, v in enumerate((x, y, z)):
        for arr in (2, 5, 8):  # orig_len, extr_len, map_len
            struct.pack_into("<h", h, 2 + 2 * (3 * arr + i), v)
    struct.pack_into("<i", h, 58, x * y * z)
    return bytes(h) + data


def nifti(x, y, z, datatype, bitpix, data, big=False):
    e = ">" if big else "<"
    h = bytearray(352)
    struct.pack_into(e + "i", h, 0, 348)
    struct.pack_into(e + "8h", h, 40, 3, x, y, z, 1, 1, 1, 1)
    struct.pack_into(e + "hh", h, 70, datatype, bitpix)
    struct.pack_into(e + "4f", h, 76, 1, 1, 2, 3)
    struct.pack_into(e + "ff", h, 108, 352.0, 1.0)
    struct.pack_into(e + "h", h, 252, 1)
    h[344:348] = b"n+1\0"
    return bytes(h) + data


def nifti2(x, y, z, datatype, bitpix, data, big=False, sform=False, qform=False, scale=None):
    e = ">" if big else "<"
    h = bytearray(544)
    struct.pack_into(e + "i", h, 0, 540)
    h[4:12] = b"n+2\0\r\n\x1a\n"
    struct.pack_into(e + "hh", h, 12, datatype, bitpix)
    struct.pack_into(e + "8q", h, 16, 3, x, y, z, 1, 1, 1, 1)
    struct.pack_into(e + "4d", h, 104, -1 if qform else 1, 1.5, 2, 3)  # pixdim[0]: qfac
    struct.pack_into(e + "q", h, 168, 544)
    struct.pack_into(e + "dd", h, 176, *(scale or (1.0, 0.0)))  # scl_slope, scl_inter
    struct.pack_into(e + "ii", h, 344, 1, 1 if sform else 0)
    if qform:  # a quarter turn about z (quatern_d = sqrt(1/2)), offsets
        struct.pack_into(e + "6d", h, 352, 0, 0, 0.5 ** 0.5, 10, -20, 30)
    if sform:
        struct.pack_into(e + "12d", h, 400, 0, -1.5, 0, 0, 1, 0, 0, 0, 0, 0, 3, 0)
    return bytes(h) + data


def volume_seeds():
    ramp = bytes(range(0, 240, 10))  # 24 voxels
    put("volume_den", "4x3x2", den(4, 3, 2, ramp) + b"\x00")
    put("volume_den", "4x3x2_render", den(4, 3, 2, ramp) + b"\x01")
    i16 = struct.pack("<24h", *[-100 + 20 * i for i in range(24)])
    put("volume_nifti", "int16_4x3x2", nifti(4, 3, 2, 4, 16, i16) + b"\x00")
    put("volume_nifti", "uint8_4x3x2_gz_render", nifti(4, 3, 2, 2, 8, ramp) + b"\x03")
    f32be = struct.pack(">24f", *[0.5 * i for i in range(24)])
    put("volume_nifti", "float32_big_endian", nifti(4, 3, 2, 16, 32, f32be, big=True) + b"\x00")
    put("volume_nifti", "already_gzipped", gzip_bytes(nifti(4, 3, 2, 2, 8, ramp)) + b"\x04")
    put("volume_nifti", "nifti2_int16_render", nifti2(4, 3, 2, 4, 16, i16) + b"\x01")
    put("volume_nifti", "nifti2_float32_big_endian_sform",
        nifti2(4, 3, 2, 16, 32, f32be, big=True, sform=True) + b"\x00")
    put("volume_nifti", "nifti2_uint8_qform_scaled_gz_render",
        nifti2(4, 3, 2, 2, 8, ramp, qform=True, scale=(0.5, -3.0)) + b"\x03")
    put("volume_nifti", "nifti2_already_gzipped", gzip_bytes(nifti2(4, 3, 2, 4, 16, i16)) + b"\x04")
    def head(t, e, *extra):
        return ("NRRD0004\n# seed\ntype: %s\ndimension: 3\nsizes: 4 3 2\nencoding: %s\n" % (t, e) +
                "".join(line + "\n" for line in extra) + "\n").encode()
    put("volume_nrrd", "raw", head("uint8", "raw") + ramp + b"\x00")
    put("volume_nrrd", "raw_render", head("uint8", "raw") + ramp + b"\x01")
    u16 = struct.pack(">24H", *[1000 * i for i in range(24)])
    put("volume_nrrd", "gzip_big_endian",
        head("ushort", "gzip", "endian: big", "space: left-posterior-superior",
             "space directions: (1,0,0) (0,1,0) (0,0,2)") + gzip_bytes(u16) + b"\x00")
    put("volume_nrrd", "ascii", head("float", "ascii") + " ".join(str(i) for i in range(24)).encode() + b"\x00")
    put("volume_nrrd", "hex", head("uchar", "hex") + ramp.hex().encode() + b"\x00")
    # The target writes the bytes after the blank line to data.raw (and gzipped to data.raw.gz).
    put("volume_nrrd", "detached_nhdr", head("uint8", "raw", "data file: data.raw") + ramp + b"\x02")
    put("volume_nrrd", "detached_gzip", head("uint8", "gzip", "data file: data.raw.gz") + ramp + b"\x03")
    # raw: options are the last three bytes, read from the end: byte -1 x, -2 y, -3 z/type/flags
    def raw_opts(x, y, z, t, big=False, gz=False, render=False, as_is=False):
        bz = (z - 1) | (t << 4) | (64 if big else 0) | (128 if gz else 0)
        by = y - 1
        bx = (x - 1) | (64 if render else 0) | (128 if as_is else 0)
        return bytes([bz, by, bx])
    put("volume_raw", "uint8_4x3x2", ramp + raw_opts(4, 3, 2, 0))
    put("volume_raw", "uint8_4x3x2_render", ramp + raw_opts(4, 3, 2, 0, render=True))
    put("volume_raw", "uint16_be_4x3x2", u16 + raw_opts(4, 3, 2, 1, big=True))
    put("volume_raw", "float32_gz", struct.pack("<24f", *[0.25 * i for i in range(24)]) +
        raw_opts(4, 3, 2, 2, gz=True))
    put("volume_raw", "gz_as_is", gzip_bytes(ramp) + raw_opts(4, 3, 2, 0, gz=True, as_is=True))


def mesh_seeds():
    obj = (b"# tetrahedron\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
           b"f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    quad_obj = b"o quad\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvn 0 1 0\nf 1//1 2//1 3//1 4//1\n"
    ply = (b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
           b"property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
           b"0 0 0\n1 0 0\n1 1 0\n0 1 0.5\n3 0 1 2\n3 0 2 3\n")
    stl = (b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
           b"endloop\nendfacet\nfacet normal 0 1 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\n"
           b"vertex 1 0 0\nendloop\nendfacet\nendsolid t\n")
    tri = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 2, 0, 0)
    stl_bin = b"\0" * 80 + struct.pack("<I", 2) + tri + struct.pack("<12fH", 0, 1, 0, 0, 0, 0, 0, 0, 2, 2, 0, 0, 0)
    off = b"OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"
    # bits 0..1: .obj .ply .stl .off; bit 2 gzip; bit 3 (with 2) the input as it is as .gz
    put("mesh", "tetra_obj", obj + b"\x00")
    put("mesh", "quad_obj_gz", quad_obj + b"\x04")
    put("mesh", "ply_ascii", ply + b"\x01")
    put("mesh", "ply_gz", ply + b"\x05")
    put("mesh", "stl_ascii", stl + b"\x02")
    put("mesh", "stl_binary", stl_bin + b"\x02")
    put("mesh", "off", off + b"\x03")
    put("mesh", "gz_as_is_two_members", gzip_bytes(obj[:40]) + gzip_bytes(obj[40:]) + b"\x0c")


def png(width, height, color_type, bit_depth, rows, interlace=0, extra=b""):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, interlace)
    raw = b"".join(b"\x00" + r for r in rows)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + extra +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def png_seeds():
    rgb = [b"".join(bytes((x * 60, y * 80, 128)) for x in range(4)) for y in range(3)]
    put("png", "rgb8_4x3", png(4, 3, 2, 8, rgb))
    put("png", "gray8_3x2", png(3, 2, 0, 8, [b"\x00\x80\xff", b"\x10\x20\x30"]))
    put("png", "palette_2x2", png(2, 2, 3, 8, [b"\x00\x01", b"\x01\x00"],
                                  extra=struct.pack(">I", 6) + b"PLTE\xff\x00\x00\x00\x00\xff" +
                                  struct.pack(">I", zlib.crc32(b"PLTE\xff\x00\x00\x00\x00\xff"))))
    rgba16 = [b"".join(struct.pack(">4H", 1000 * x, 2000 * y, 3000, 40000) for x in range(2)) for y in range(2)]
    put("png", "rgba16_2x2", png(2, 2, 6, 16, rgba16))
    put("png", "gray1_9x9", png(9, 9, 0, 1, [b"\xaa\x80"] * 9))


def camera_seeds():
    # last byte: image size 64x48, 1x1, 8192x8192, 7x4096
    put("camera", "eye_target", b"eye=0,1,5;target=0,0,0\x00")
    put("camera", "all_keys", b" eye = 1e3, -2.5, 3 ; target=0,0,0;up=0,0,1;fov=60 \x02")
    put("camera", "far", b"eye=1e11,0,0;target=0,0,0;fov=1.5\x01")
    put("camera", "error_parallel_up", b"eye=0,5,0;target=0,0,0\x03")


def keyframe_seeds():
    # last byte: bit 0 --frames given, bits 1..3 how many (1 2 3 10 0 -1 100000 100001), 4..5 size
    two = (b'{"fov": 50, "keyframes": [{"frame": 0, "eye": [0, 1, 5], "target": [0, 0, 0]},'
           b' {"frame": 8, "eye": [5, 1, 0], "target": [0, 0.5, 0], "up": [0, 1, 0.1]}]}')
    put("keyframes", "two_keys", two + b"\x00")
    put("keyframes", "two_keys_frames_10", two + b"\x07")
    put("keyframes", "one_key_late", b'{"keyframes":[{"frame":3,"eye":[1,2,3],"target":[0,0,0]}]}\x10')
    put("keyframes", "error_up_parallel",
        b'{"keyframes":[{"frame":0,"eye":[0,5,0],"target":[0,0,0]}]}\x00')


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: make_corpus.py PATH/TO/ibrac")
    stream_seeds(sys.argv[1])
    volume_seeds()
    mesh_seeds()
    png_seeds()
    camera_seeds()
    keyframe_seeds()


if __name__ == "__main__":
    main()
