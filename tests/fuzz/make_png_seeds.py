#!/usr/bin/env python3
"""Writes small PNGs of every colour type and bit depth libpng reads (and one interlaced file) into
corpus/fuzz_png/, as seeds for fuzz_png. Usage: make_png_seeds.py [OUT_DIR]"""
import os
import struct
import sys
import zlib


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def png(width, height, bit_depth, colour_type, rows, extra=b"", interlace=0, filters=None):
    raw = b""
    for i, row in enumerate(rows):
        raw += bytes([filters[i % len(filters)] if filters else 0]) + row
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, interlace)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + extra + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus", "fuzz_png")
    os.makedirs(out, exist_ok=True)
    files = {
        "rgb8.png": png(3, 2, 8, 2, [bytes(range(9)), bytes(range(100, 109))]),
        "rgb8_filters.png": png(4, 4, 8, 2, [bytes((x * 37 + y) % 256 for x in range(12)) for y in range(4)],
                                filters=[1, 2, 3, 4]),
        "rgba8.png": png(2, 2, 8, 6, [bytes(range(8)), bytes(range(8, 16))]),
        "gray1.png": png(9, 3, 1, 0, [b"\xa5\x80", b"\x0f\x00", b"\xff\x80"]),
        "gray16.png": png(2, 2, 16, 0, [b"\x12\x34\xff\xff", b"\x00\x00\x80\x00"]),
        "gray_alpha8.png": png(2, 1, 8, 4, [b"\x10\x20\x30\x40"]),
        "rgb16.png": png(1, 2, 16, 2, [bytes(range(6)), bytes(range(6, 12))]),
        "palette4_trns.png": png(5, 2, 4, 3, [b"\x01\x23\x40", b"\x32\x10\x00"],
                                 extra=chunk(b"PLTE", bytes(range(12))) + chunk(b"tRNS", b"\x00\x80")),
    }
    # An interlaced image needs its passes laid out; build it from the seven Adam7 passes.
    w = h = 9
    passes = [(0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2)]
    raw = b""
    for x0, y0, dx, dy in passes:
        cols = len(range(x0, w, dx))
        for y in range(y0, h, dy):
            if cols:
                raw += b"\x00" + bytes(((x * 29 + y * 7) % 256) for x in range(x0, w, dx) for _ in range(3))
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 1)
    files["rgb8_adam7.png"] = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) +
                               chunk(b"IEND", b""))
    for name, data in files.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
