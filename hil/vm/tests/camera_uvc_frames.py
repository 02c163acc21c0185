"""The VM camera test's grabs against what the emulated webcam sent, for each format and
size: decoded here without arkiosk's code (YUYV by BT.601's limited-range equations,
4:2:2 chroma per pixel pair; MJPEG by PIL), and against the picture they were made from.
Prints JSON: per case the share of pixels within 2 levels of the decoded wire frame,
within 8 of the picture, and, as a control, within 2 with the grab one row off.
usage: camera_uvc_frames.py RESULTS_DIR"""
import json
import sys

import numpy as np
from PIL import Image


def yuyv_to_rgb(path, width, height):
    b = np.fromfile(path, np.uint8).reshape(height, width // 2, 4).astype(np.float64)
    y = np.empty((height, width))
    y[:, 0::2], y[:, 1::2] = b[:, :, 0], b[:, :, 2]
    u = np.repeat(b[:, :, 1], 2, axis=1) - 128.0
    v = np.repeat(b[:, :, 3], 2, axis=1) - 128.0
    luma = (y - 16.0) * 255.0 / 219.0
    k = 255.0 / 224.0
    r = luma + k * 1.402 * v
    g = luma - k * (1.772 * 0.114 / 0.587 * u + 1.402 * 0.299 / 0.587 * v)
    blue = luma + k * 1.772 * u
    return np.clip(np.rint(np.stack([r, g, blue], -1)), 0, 255).astype(np.int32)


def rgb(path):
    return np.asarray(Image.open(path).convert("RGB")).astype(np.int32)


def main(d):
    out = {}
    for fmt, w, h in [("yuyv", 640, 480), ("yuyv", 1280, 720), ("mjpeg", 640, 480), ("mjpeg", 1280, 720)]:
        grab = rgb(f"{d}/grab-{fmt.upper()}-{w}x{h}.png")
        wire = yuyv_to_rgb(f"{d}/yuyv-{w}x{h}.yuyv", w, h) if fmt == "yuyv" else rgb(f"{d}/mjpeg-{w}x{h}.jpg")
        picture = rgb(f"{d}/rgb-{w}x{h}.ppm")
        if grab.shape != wire.shape:
            raise SystemExit(f"{fmt} {w}x{h}: the grab is {grab.shape[1]}x{grab.shape[0]}")
        worst = lambda a, b: np.abs(a - b).max(-1)
        out[f"{fmt}-{w}x{h}"] = {
            "wire_within_2": float((worst(grab, wire) <= 2).mean()),
            "wire_max": int(worst(grab, wire).max()),
            "picture_within_8": float((worst(grab, picture) <= 8).mean()),
            "picture_mean": float(np.abs(grab - picture).mean()),
            "shifted_within_2": float((worst(grab[1:], wire[:-1]) <= 2).mean()),
        }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main(sys.argv[1])
