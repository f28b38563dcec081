#!/usr/bin/env python3
"""How much of a body is visible in each frame, against the mid-line sandswim tracked.

A check made outside the tracker, for docs/tracking.md: a faint tail blurred by its own speed
fades into the field, and a line that ends where the tail stops being visible is as long as the
visible body, not the animal. This measures the visible length independently of the tracker's
tip search, so the line's length can be judged with the visible part allowed for.

    python3 docs/scripts/visible_length.py OUT/RUN/midlines.csv VIDEO_OR_FRAME_DIR [--split F]

For each tracked frame: the background is the per-pixel median over every frame with each
frame's body masked out (within 8 px of its tracked line, and of the line's last direction
15 px on past its tail end); the difference (background - frame for a dark body, the other way
for a light one), less its median off the body (a flickering lamp), is smoothed by a 1 px Gaussian; the noise sigma is the difference's MAD over
the frame. Along the line from its middle to its tail end, then 15 px straight on, the largest
difference within 2 px across the line is sampled every 0.5 px; the visible end is the last
place where three samples in a row (1.5 px) stand over K noise sigma (--k, default 3).

Prints, for all frames and for frames before and after --split: the CV of the tracked length,
of the visible length and of their ratio. Needs numpy, scipy and opencv-python.
"""

import argparse
import collections
import csv
import pathlib
import sys

import cv2
import numpy as np
from scipy.ndimage import distance_transform_edt, gaussian_filter, map_coordinates

BEYOND_PX = 15.0
MASK_PX = 8.0


def read_frames(source):
    p = pathlib.Path(source)
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if f.suffix.lower() in (".png", ".tif", ".tiff", ".bmp", ".jpg"))
        frames = [cv2.imread(str(f), cv2.IMREAD_GRAYSCALE) for f in files]
        bad = [str(f) for f, im in zip(files, frames) if im is None]
        if bad:
            sys.exit(f"{bad[0]}: not a readable image")
    else:
        cap = cv2.VideoCapture(str(p))
        frames = []
        while True:
            ok, im = cap.read()
            if not ok:
                break
            frames.append(cv2.cvtColor(im, cv2.COLOR_BGR2GRAY) if im.ndim == 3 else im)
    if not frames:
        sys.exit(f"{source}: no frames read")
    return np.array(frames, dtype=float)


def read_lines(path):
    pts = collections.defaultdict(list)
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["x_px"]:
                pts[int(r["frame"])].append((float(r["x_px"]), float(r["y_px"])))
    if not pts:
        sys.exit(f"{path}: no tracked stations")
    return {k: np.array(v) for k, v in pts.items()}


def extended(line):
    """The line, then BEYOND_PX straight on along its last direction, sampled every 0.5 px."""
    seg = np.hypot(*np.diff(line, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    d = line[-1] - line[-4]
    d /= np.hypot(*d)
    ss = np.arange(0.0, s[-1] + BEYOND_PX, 0.5)
    x = np.where(ss <= s[-1], np.interp(ss, s, line[:, 0]), line[-1, 0] + (ss - s[-1]) * d[0])
    y = np.where(ss <= s[-1], np.interp(ss, s, line[:, 1]), line[-1, 1] + (ss - s[-1]) * d[1])
    return ss, x, y, s[-1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("midlines")
    ap.add_argument("frames", help="the run's video file or folder of frames")
    ap.add_argument("--split", type=int, default=None, help="report frames before and from this one apart")
    ap.add_argument("--k", type=float, default=3.0, help="noise sigmas for a sample to count as visible")
    ap.add_argument("--per-frame", action="store_true")
    a = ap.parse_args()
    fr = read_frames(a.frames)
    lines = read_lines(a.midlines)
    h, w = fr.shape[1:]
    masked = fr.copy()
    for f, line in lines.items():
        if f >= len(fr):
            sys.exit(f"{a.midlines}: frame {f} is past the {len(fr)} frames of {a.frames}")
        _, x, y, _ = extended(line)
        on = np.ones((h, w), bool)
        on[np.clip(np.round(y).astype(int), 0, h - 1), np.clip(np.round(x).astype(int), 0, w - 1)] = False
        masked[f][distance_transform_edt(on) < MASK_PX] = np.nan
    bg = np.nanmedian(masked, axis=0)
    bg = np.where(np.isnan(bg), np.nanmedian(bg), bg)
    # Polarity: the body's pixels against the background, on the tracked lines.
    sign = -1.0 if np.median([np.median(fr[f][line[:, 1].astype(int), line[:, 0].astype(int)]) for f, line in lines.items()]) < np.median(bg) else 1.0
    res = []
    for f, line in sorted(lines.items()):
        # The lamp may flicker: each frame's field level is taken out (its median off the body).
        raw = sign * (fr[f] - bg)
        d = gaussian_filter(raw - np.median(raw[~np.isnan(masked[f])]), 1.0)
        noise = 1.4826 * np.median(np.abs(d - np.median(d)))
        ss, x, y, length = extended(line)
        keep = ss >= 0.5 * length
        ss, x, y = ss[keep], x[keep], y[keep]
        tx, ty = np.gradient(x), np.gradient(y)
        tl = np.hypot(tx, ty)
        nx, ny = -ty / tl, tx / tl
        v = np.max([map_coordinates(d, [y + o * ny, x + o * nx], order=1) for o in np.linspace(-2, 2, 9)], axis=0)
        run = np.convolve((v > a.k * noise).astype(int), np.ones(3, int), "same") >= 3
        idx = np.nonzero(run)[0]
        res.append((f, length, ss[idx[-1]] if len(idx) else length))
    res = np.array(res)
    if a.per_frame:
        for f, length, vis in res:
            print(f"{int(f)} tracked {length:.1f} visible {vis:.1f}")
    cv = lambda v: 100 * v.std() / v.mean()
    groups = [("all", np.ones(len(res), bool))]
    if a.split is not None:
        groups += [(f"before {a.split}", res[:, 0] < a.split), (f"from {a.split}", res[:, 0] >= a.split)]
    for name, sel in groups:
        r = res[sel]
        if len(r) == 0:
            continue
        print(
            f"{name}: {len(r)} frames, tracked length {r[:, 1].mean():.1f} px (CV {cv(r[:, 1]):.2f} %), "
            f"visible {r[:, 2].mean():.1f} px (CV {cv(r[:, 2]):.2f} %), tracked/visible CV {cv(r[:, 1] / r[:, 2]):.2f} %"
        )


if __name__ == "__main__":
    main()
