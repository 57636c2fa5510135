"""The UW photometric-stereo folders re-encoded as 8-bit JPEG (docs/RESULTS.md, "UW
photometric-stereo photos, end to end": the same pipeline from camera-like files).

    .venv/bin/python scripts/uw_to_jpeg.py ../shared/data/uw-psm OUT chrome gray cat

Each `NAME.K.tga` becomes `OUT/FOLDER/NAME.K.jpg` (Mitsuba's JPEG writer at its default quality:
lossy), each mask `NAME.mask.png` (lossless: refshare refuses JPEG masks). The TGAs are read
here by hand: 24- or 32-bit uncompressed, rows flipped when the header's origin is bottom-left.
"""

import glob
import os
import sys

import numpy as np


def read_tga(path):
    data = open(path, "rb").read()
    id_length, kind, bits, descriptor = data[0], data[2], data[16], data[17]
    width, height = data[12] | data[13] << 8, data[14] | data[15] << 8
    if kind != 2 or bits not in (24, 32):
        raise SystemExit(f"{path}: not an uncompressed 24/32-bit TGA")
    channels = bits // 8
    start = 18 + id_length
    pixels = np.frombuffer(data[start:start + width * height * channels], np.uint8)
    rgb = pixels.reshape(height, width, channels)[:, :, [2, 1, 0]]
    return np.ascontiguousarray(rgb if descriptor & 0x20 else rgb[::-1])


def main():
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    source, out, folders = sys.argv[1], sys.argv[2], sys.argv[3:]
    for folder in folders:
        os.makedirs(os.path.join(out, folder), exist_ok=True)
        for path in sorted(glob.glob(os.path.join(source, folder, "*.tga"))):
            name = os.path.basename(path)[:-4]
            bitmap = mi.Bitmap(read_tga(path), mi.Bitmap.PixelFormat.RGB)
            bitmap.set_srgb_gamma(True)
            bitmap.write(os.path.join(out, folder, name + (".png" if "mask" in name else ".jpg")))
    print("wrote", out)


if __name__ == "__main__":
    main()
