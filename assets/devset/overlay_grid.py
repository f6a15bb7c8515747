#!/usr/bin/env python3
"""Tiles PNG images (8-bit grey/RGB/RGBA, not interlaced: what `bench photo-set --overlays` writes)
into one grid PNG, each scaled (nearest) to a common cell height. Standard library only.

  python3 assets/devset/overlay_grid.py --cols 5 --height 256 --out grid.png a.png b.png ...
"""
import argparse
import struct
import sys
import zlib


def read_png(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit(f"{path}: not a PNG")
    i, idat, w = 8, b"", None
    while i < len(data):
        n, tag = struct.unpack(">I4s", data[i:i + 8])
        body = data[i + 8:i + 8 + n]
        if tag == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or interlace or ctype not in (0, 2, 6):
                sys.exit(f"{path}: only 8-bit grey/RGB/RGBA non-interlaced PNGs")
            ch = {0: 1, 2: 3, 6: 4}[ctype]
        elif tag == b"IDAT":
            idat += body
        i += 12 + n
    raw = zlib.decompress(idat)
    stride = w * ch
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - ch] if x >= ch else 0
            b = prev[x]
            c = prev[x - ch] if x >= ch else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x * ch:x * ch + 3]) if ch >= 3 else (line[x],) * 3 for x in range(w)])
        prev = line
    return w, h, rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cols", type=int, default=5)
    ap.add_argument("--height", type=int, default=256)
    ap.add_argument("--out", required=True)
    ap.add_argument("images", nargs="+")
    a = ap.parse_args()
    cells = []
    for p in a.images:
        w, h, rows = read_png(p)
        cw = max(1, round(w * a.height / h))
        cells.append([[rows[min(h - 1, y * h // a.height)][min(w - 1, x * w // cw)] for x in range(cw)] for y in range(a.height)])
    cw = max(len(c[0]) for c in cells)
    nrows = (len(cells) + a.cols - 1) // a.cols
    W, H = cw * a.cols, a.height * nrows
    img = [[(255, 255, 255)] * W for _ in range(H)]
    for k, c in enumerate(cells):
        ox, oy = (k % a.cols) * cw + (cw - len(c[0])) // 2, (k // a.cols) * a.height
        for y, row in enumerate(c):
            img[oy + y][ox:ox + len(row)] = row
    raw = b"".join(b"\0" + bytes(v for px in r for v in px) for r in img)

    def chunk(tag, body):
        return struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    open(a.out, "wb").write(png)
    print(f"{a.out}: {W}x{H}, {len(cells)} images")


if __name__ == "__main__":
    main()
