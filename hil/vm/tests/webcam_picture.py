"""A frame as the emulated webcam sent it (YUYV or NV12), decoded here without arkiosk's
code into a PNG: BT.601 limited-range equations; YUYV's chroma for its pixel pair,
NV12's for its 2x2 block (what a renderer sampling the chroma with GL_NEAREST shows).
usage: webcam_picture.py yuyv|nv12 FRAME WIDTH HEIGHT OUT.png"""
import sys

import numpy as np
from PIL import Image


def to_rgb(y, u, v):
    luma = (y - 16.0) * 255.0 / 219.0
    k = 255.0 / 224.0
    u, v = u - 128.0, v - 128.0
    r = luma + k * 1.402 * v
    g = luma - k * (1.772 * 0.114 / 0.587 * u + 1.402 * 0.299 / 0.587 * v)
    b = luma + k * 1.772 * u
    return np.clip(np.rint(np.stack([r, g, b], -1)), 0, 255).astype(np.uint8)


def decode(fmt, raw, width, height):
    if fmt == "yuyv":
        b = raw.reshape(height, width // 2, 4).astype(np.float64)
        y = np.empty((height, width))
        y[:, 0::2], y[:, 1::2] = b[:, :, 0], b[:, :, 2]
        return to_rgb(y, np.repeat(b[:, :, 1], 2, axis=1), np.repeat(b[:, :, 3], 2, axis=1))
    y = raw[: width * height].reshape(height, width).astype(np.float64)
    uv = raw[width * height :].reshape(height // 2, width // 2, 2).astype(np.float64)
    up = lambda c: np.repeat(np.repeat(c, 2, axis=0), 2, axis=1)
    return to_rgb(y, up(uv[:, :, 0]), up(uv[:, :, 1]))


def main(fmt, path, width, height, out):
    raw = np.fromfile(path, np.uint8)
    expected = width * height * (2 if fmt == "yuyv" else 3) // (1 if fmt == "yuyv" else 2)
    if fmt not in ("yuyv", "nv12") or raw.size != expected:
        raise SystemExit(f"webcam_picture: {path}: {raw.size} bytes, not a {width}x{height} {fmt} frame ({expected})")
    Image.fromarray(decode(fmt, raw, width, height)).save(out)


if __name__ == "__main__":
    if len(sys.argv) != 6:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5])
