#!/usr/bin/env python3
"""Writes the image loader's seed corpus (tests/fuzz/corpus/fuzz_image/): tiny 8- and 16-bit grey
images in every container image_io.h reads (PNG, PGM, TIFF), plus colour and alpha variants, written
byte by byte so that the seeds do not depend on any imaging library. Usage: make_image_seeds.py DIR"""
import struct
import sys
import zlib
from pathlib import Path

W, H = 12, 6


def pixels(bits):
    top = (1 << bits) - 1
    return [[(x * 37 + y * 101) * top // (37 * (W - 1) + 101 * (H - 1)) for x in range(W)] for y in range(H)]


def png(bits, channels=1):
    colour_type = {1: 0, 2: 4, 3: 2, 4: 6}[channels]
    rows = b""
    for row in pixels(bits):
        rows += b"\0"  # filter: none
        for v in row:
            sample = struct.pack(">H", v) if bits == 16 else bytes([v])
            rows += sample * channels
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", W, H, bits, colour_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def pgm(bits):
    top = (1 << bits) - 1
    data = b"".join(struct.pack(">H", v) if bits > 8 else bytes([v]) for row in pixels(bits) for v in row)
    return f"P5\n# lscal fuzz seed\n{W} {H}\n{top}\n".encode() + data


def ppm():
    data = b"".join(bytes([v, 255 - v, v // 2]) for row in pixels(8) for v in row)
    return f"P6\n{W} {H}\n255\n".encode() + data


def tiff(bits):
    """Baseline little-endian TIFF, one strip, uncompressed, BlackIsZero."""
    data = b"".join(struct.pack("<H", v) if bits > 8 else bytes([v]) for row in pixels(bits) for v in row)
    entries = [(256, 3, 1, W), (257, 3, 1, H), (258, 3, 1, bits), (259, 3, 1, 1), (262, 3, 1, 1),
               (273, 4, 1, 0), (277, 3, 1, 1), (278, 3, 1, H), (279, 4, 1, len(data))]
    ifd_offset = 8
    ifd_size = 2 + 12 * len(entries) + 4
    strip_offset = ifd_offset + ifd_size
    ifd = struct.pack("<H", len(entries))
    for tag, kind, count, value in entries:
        if tag == 273:
            value = strip_offset
        packed = struct.pack("<HI", value, 0)[:4] if kind == 3 else struct.pack("<I", value)
        ifd += struct.pack("<HHI", tag, kind, count) + packed
    ifd += struct.pack("<I", 0)
    return b"II*\0" + struct.pack("<I", ifd_offset) + ifd + data


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    seeds = {
        "grey8.png": png(8), "grey16.png": png(16), "grey-alpha8.png": png(8, 2), "rgb8.png": png(8, 3),
        "rgba16.png": png(16, 4), "grey8.pgm": pgm(8), "grey16.pgm": pgm(16), "grey12.pgm": pgm(12),
        "rgb8.ppm": ppm(), "grey8.tif": tiff(8), "grey16.tif": tiff(16),
    }
    for name, data in seeds.items():
        (out / name).write_bytes(data)


if __name__ == "__main__":
    main()
