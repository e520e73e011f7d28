#!/usr/bin/python3
"""Write the small demo clip the README's main command tracks: a round plate moving along a
conveyor belt, leaving the view and coming back, as PNG frames plus init.txt and
groundtruth.txt (x,y,w,h per frame, -1,-1,-1,-1 while the plate is out of view).

    /usr/bin/python3 tools/make_demo_clip.py -o data/demo_clip [--frames 40] [--seed 0]

Needs numpy only; the PNG encoder is the standard library's zlib.
"""
import argparse
import os
import struct
import zlib

import numpy as np

W, H = 320, 240


def write_png(path, rgb):
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


def belt(rng, t):
    img = np.zeros((H, W, 3), np.float32)
    img[:] = (70, 72, 78)
    # belt with moving slats
    img[60:200] = (40, 40, 44)
    for x in range(-40, W + 40, 32):
        xs = (x + 3 * t) % (W + 32) - 16
        img[60:200, max(0, xs):max(0, min(W, xs + 3))] = (58, 58, 62)
    img += rng.integers(0, 2, img.shape)  # a little sensor noise, cheap to compress
    return img


def plate(img, cx, cy, r):
    yy, xx = np.mgrid[0:H, 0:W]
    d = np.sqrt((xx - cx) ** 2 + (yy - cy) ** 2)
    img[d < r] = (225, 222, 210)
    img[(d < 0.7 * r)] = (205, 200, 188)
    ring = (d > 0.8 * r) & (d < 0.86 * r)
    img[ring] = (40, 90, 170)
    sushi = (np.abs(xx - cx) < 0.35 * r) & (np.abs(yy - cy) < 0.18 * r)
    img[sushi] = (235, 120, 90)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    os.makedirs(a.output, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    r = 28.0
    gt = []
    for t in range(a.frames):
        img = belt(rng, t)
        # left to right, out of view for a while, then back in from the left
        cx = 60 + 9.0 * t if t < 30 else -40 + 9.0 * (t - 30)
        cy = 130 + 4 * np.sin(t / 5.0)
        if -r < cx < W + r:
            plate(img, cx, cy, r)
        x0, x1 = max(0.0, cx - r), min(float(W), cx + r)
        if x1 - x0 >= 4:
            gt.append("%d,%d,%d,%d" % (round(x0), round(cy - r), round(x1 - x0), round(2 * r)))
        else:
            gt.append("-1,-1,-1,-1")
        write_png(os.path.join(a.output, "frame_%04d.png" % t), np.clip(img, 0, 255).astype(np.uint8))
    with open(os.path.join(a.output, "groundtruth.txt"), "w") as f:
        f.write("\n".join(gt) + "\n")
    with open(os.path.join(a.output, "init.txt"), "w") as f:
        f.write(gt[0] + "\n")
    print("wrote %d frames to %s" % (a.frames, a.output))


if __name__ == "__main__":
    main()
