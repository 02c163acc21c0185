#!/usr/bin/python3
"""Does a grab of the virtual monitor (qemu's screendump, a PPM of the whole mode) show
a reference frame (the headless render of the same frame, a PNG) the way the KMS display
presents it? The display letterboxes the frame into the mode (the largest rectangle of the
frame's aspect, centred, bars black) and scales it with GL_LINEAR where the sizes differ
(drivers/display: fit_rect, blit_letterboxed). This re-derives that rectangle, resamples
the reference bilinearly at the pixel centres GL samples, and compares.

usage: screen_matches.py GRAB.ppm REFERENCE.png [--share 0.99] [--levels 2]
Prints the figures; exit 0 if at least SHARE of the picture's pixels are within LEVELS
of the reference in every channel and the bars are black, 1 if not, 2 on bad input."""
import argparse
import sys

import numpy as np
from PIL import Image


def fit_rect(sw, sh, dw, dh):
    """The letterbox: width-limited if the frame is wider than the mode, else height."""
    if dw * sh <= dh * sw:
        w, h = dw, (2 * dw * sh + sw) // (2 * sw)  # rounded half up, in integers
    else:
        w, h = (2 * dh * sw + sh) // (2 * sh), dh
    return (dw - w) // 2, (dh - h) // 2, w, h


def bilinear(image, w, h):
    """image (H, W, 3) resampled to (h, w, 3) as GL_LINEAR samples: texel centres at +0.5."""
    sh, sw = image.shape[:2]
    u = np.clip((np.arange(w) + 0.5) * sw / w - 0.5, 0, sw - 1)
    v = np.clip((np.arange(h) + 0.5) * sh / h - 0.5, 0, sh - 1)
    u0, v0 = np.floor(u).astype(int), np.floor(v).astype(int)
    u1, v1 = np.minimum(u0 + 1, sw - 1), np.minimum(v0 + 1, sh - 1)
    fu, fv = (u - u0)[None, :, None], (v - v0)[:, None, None]
    img = image.astype(np.float64)
    top = img[v0][:, u0] * (1 - fu) + img[v0][:, u1] * fu
    bottom = img[v1][:, u0] * (1 - fu) + img[v1][:, u1] * fu
    return top * (1 - fv) + bottom * fv


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("grab")
    parser.add_argument("reference")
    parser.add_argument("--share", type=float, default=0.99)
    parser.add_argument("--levels", type=int, default=2)
    args = parser.parse_args()
    try:
        grab = np.asarray(Image.open(args.grab).convert("RGB")).astype(np.int16)
        reference = np.asarray(Image.open(args.reference).convert("RGB"))
    except (OSError, ValueError) as e:
        print(f"screen_matches: cannot read the pictures: {e}")
        return 2
    dh, dw = grab.shape[:2]
    sh, sw = reference.shape[:2]
    x, y, w, h = fit_rect(sw, sh, dw, dh)
    if (w, h) == (sw, sh):
        expected = reference.astype(np.int16)
        how = "1:1"
    else:
        expected = np.rint(bilinear(reference, w, h)).astype(np.int16)
        how = f"scaled {w / sw:.4f}"
    content = grab[y:y + h, x:x + w]
    diff = np.abs(content - expected).max(axis=2)
    within = float((diff <= args.levels).mean())
    bars = np.ones((dh, dw), bool)
    bars[y:y + h, x:x + w] = False
    bar_pixels = grab[bars]
    bars_black = bar_pixels.size == 0 or float((bar_pixels.max(axis=1) <= args.levels).mean()) >= args.share
    print(f"{args.grab}: {dw}x{dh}, the {sw}x{sh} frame {how} at {w}x{h}+{x}+{y}; "
          f"{100 * within:.3f} % of its pixels within {args.levels} levels of the headless render "
          f"(bound {100 * args.share:g} %), max difference {int(diff.max())}; "
          f"bars: {int(bars.sum())} pixels, {'black' if bars_black else 'NOT black'}")
    return 0 if within >= args.share and bars_black else 1


if __name__ == "__main__":
    sys.exit(main())
