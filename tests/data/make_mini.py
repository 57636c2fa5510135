#!/usr/bin/env python3
"""Make a small DiLiGenT object for the tests (tests/data/diligent-ball-mini, diligent-reading-mini)
from one in ../shared/data.

Standard library only. Picks K of the 48 images with lights spread over the set (farthest-point
sampling on the light directions, starting from the light closest to the view), downsamples the
images 2x and writes the same DiLiGenT layout:
- images: each 2x2 block of 16-bit codes averaged (rounded); a block with any channel code at or
  above 65535*0.995 (saturated) is written as 65535 in that channel, so saturation survives;
- mask: a pixel is inside when all four pixels of its block are inside;
- Normal_gt.mat: the four normals of a block averaged and renormalized (inside the mask; zero
  outside), written as an uncompressed MATLAB v5 double array `Normal_gt`, 80 x 80 x 3;
- filenames.txt, light_directions.txt, light_intensities.txt: the chosen rows, unchanged.

Usage: python3 tests/data/make_mini.py SOURCE_DIR OUT_DIR K
  ball:    python3 tests/data/make_mini.py ../shared/data/diligent-ball tests/data/diligent-ball-mini 8
  reading: python3 tests/data/make_mini.py ../shared/data/diligent-reading tests/data/diligent-reading-mini 12
"""
import math
import os
import struct
import sys
import zlib

SATURATED = 65535 * 0.995


def read_png(path):
    """(width, height, channels, bit_depth, rows of ints) for a non-interlaced 8/16-bit PNG."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        chunk = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", chunk)
        elif kind == b"IDAT":
            idat += chunk
        pos += 12 + length
    w, h, depth, colour, _, _, interlace = ihdr
    assert interlace == 0 and depth in (8, 16), path
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[colour]
    bpp = channels * depth // 8
    stride = w * bpp
    raw = zlib.decompress(idat)
    rows, prev = [], bytearray(stride)
    for r in range(h):
        f = raw[r * (stride + 1)]
        line = bytearray(raw[r * (stride + 1) + 1 : (r + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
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
        prev = line
        if depth == 16:
            rows.append(list(struct.unpack(">%dH" % (w * channels), bytes(line))))
        else:
            rows.append(list(line))
    return w, h, channels, depth, rows


def write_png(path, w, h, channels, depth, rows):
    colour = {1: 0, 3: 2}[channels]
    raw = bytearray()
    for row in rows:
        raw.append(0)
        raw += struct.pack(">%dH" % len(row), *row) if depth == 16 else bytes(row)

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, colour, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(bytes(raw), 9)) + chunk(b"IEND", b"")
    open(path, "wb").write(png)


def read_mat_normals(path):
    """Normal_gt from an uncompressed MATLAB v5 file: (rows, cols, column-major doubles)."""
    data = open(path, "rb").read()
    pos = 128
    ty, size = struct.unpack("<II", data[pos : pos + 8])
    assert ty == 14, "expected an uncompressed miMATRIX element"
    body = data[pos + 8 : pos + 8 + size]
    p, elems = 0, []
    while p < len(body):
        t, n = struct.unpack("<II", body[p : p + 8])
        if t >> 16:  # small data element: 4 bytes of data in the tag
            elems.append((t & 0xFFFF, body[p + 4 : p + 4 + (t >> 16)]))
            p += 8
        else:
            elems.append((t, body[p + 8 : p + 8 + n]))
            p += 8 + n + (-n % 8)
    dims = struct.unpack("<%di" % (len(elems[1][1]) // 4), elems[1][1])
    assert elems[2][1] == b"Normal_gt" and elems[3][0] == 9, "expected doubles named Normal_gt"
    values = struct.unpack("<%dd" % (len(elems[3][1]) // 8), elems[3][1])
    return dims[0], dims[1], values


def write_mat_normals(path, h, w, values):
    header = b"MATLAB 5.0 MAT-file, written by tests/data/make_mini.py".ljust(116, b" ")
    header += b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    body = struct.pack("<IIII", 6, 8, 6, 0)  # array flags: mxDOUBLE_CLASS
    body += struct.pack("<II", 5, 12) + struct.pack("<3i", h, w, 3) + b"\0" * 4
    body += struct.pack("<II", 1, 9) + b"Normal_gt" + b"\0" * 7
    body += struct.pack("<II", 9, len(values) * 8) + struct.pack("<%dd" % len(values), *values)
    open(path, "wb").write(header + struct.pack("<II", 14, len(body)) + body)


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, out, K = sys.argv[1], sys.argv[2], int(sys.argv[3])
    os.makedirs(out, exist_ok=True)
    names = [l.strip() for l in open(os.path.join(src, "filenames.txt")) if l.strip()]
    dirs = [l.strip() for l in open(os.path.join(src, "light_directions.txt")) if l.strip()]
    ints = [l.strip() for l in open(os.path.join(src, "light_intensities.txt")) if l.strip()]
    vecs = [[float(x) for x in d.split()] for d in dirs]

    chosen = [max(range(len(vecs)), key=lambda i: vecs[i][2])]
    while len(chosen) < K:
        dist = lambda i: min(math.acos(max(-1.0, min(1.0, sum(a * b for a, b in zip(vecs[i], vecs[j]))))) for j in chosen)
        chosen.append(max((i for i in range(len(vecs)) if i not in chosen), key=dist))
    chosen.sort()

    mw, mh, mc, _, mrows = read_png(os.path.join(src, "mask.png"))
    inside = [[any(mrows[r][c * mc : (c + 1) * mc]) for c in range(mw)] for r in range(mh)]
    W, H = mw // 2, mh // 2
    small_mask = [[all(inside[2 * r + a][2 * c + b] for a in (0, 1) for b in (0, 1)) for c in range(W)] for r in range(H)]
    write_png(os.path.join(out, "mask.png"), W, H, 1, 8, [[255 if m else 0 for m in row] for row in small_mask])

    nh, nw, nv = read_mat_normals(os.path.join(src, "Normal_gt.mat"))
    assert (nh, nw) == (mh, mw)
    at = lambda i, j, k: nv[i + nh * (j + nw * k)]
    small = [0.0] * (H * W * 3)
    for r in range(H):
        for c in range(W):
            if not small_mask[r][c]:
                continue
            n = [sum(at(2 * r + a, 2 * c + b, k) for a in (0, 1) for b in (0, 1)) for k in range(3)]
            length = math.sqrt(sum(x * x for x in n))
            for k in range(3):
                small[r + H * (c + W * k)] = n[k] / length
    write_mat_normals(os.path.join(out, "Normal_gt.mat"), H, W, small)

    for i in chosen:
        w, h, ch, depth, rows = read_png(os.path.join(src, names[i]))
        assert (w, h, ch, depth) == (mw, mh, 3, 16), names[i]
        small_rows = []
        for r in range(H):
            row = []
            for c in range(W):
                for k in range(3):
                    block = [rows[2 * r + a][(2 * c + b) * 3 + k] for a in (0, 1) for b in (0, 1)]
                    row.append(65535 if max(block) >= SATURATED else (sum(block) + 2) // 4)
            small_rows.append(row)
        write_png(os.path.join(out, names[i]), W, H, 3, 16, small_rows)
    for fname, rows in (("filenames.txt", names), ("light_directions.txt", dirs), ("light_intensities.txt", ints)):
        with open(os.path.join(out, fname), "w") as f:
            f.write("".join(rows[i] + "\n" for i in chosen))
    print("chose", [names[i] for i in chosen])


if __name__ == "__main__":
    main()
