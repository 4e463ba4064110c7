"""Plot heel/toe heights and speeds of a motion to PNG (Pillow) for hand labelling.

    python tests/data/labels/plot_signals.py ASF AMC OUT_PREFIX [--from A --to B] [--labels FILE.json]

One image per 300 frames: four lanes (left heel, left toe, right heel, right toe); in each,
the height above the point's contact level (blue, 0..0.15 m, grey lines at 1, 2, 4 cm) and
the speed (red, 0..1.5 m/s, pink lines at 0.1, 0.2, 0.4 m/s).  Under each lane: the hand
labels (black bar) if given, and the threshold and knee detections (green, orange).
Vertical grid every 5 frames (darker every 10, numbered every 20).
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np
from PIL import Image, ImageDraw, ImageFont

import mocapviewer
from mocapviewer.analysis import footplants as fp

PX = 4
LANE = 170
TOP = 20


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("asf"); ap.add_argument("amc"); ap.add_argument("out")
    ap.add_argument("--from", dest="a", type=int, default=0); ap.add_argument("--to", dest="b", type=int, default=None)
    ap.add_argument("--labels", default=None); ap.add_argument("--chunk", type=int, default=300)
    a = ap.parse_args(argv)
    m = mocapviewer.load(a.asf, a.amc)
    sig = fp.signals(m)
    dets = {"threshold": fp.detect_footplants(m, "threshold")}
    try:
        dets["knee"] = fp.detect_footplants(m, "knee")
    except fp.FootplantError as exc:
        print("knee:", exc, file=sys.stderr)
    labels = json.load(open(a.labels)) if a.labels else None
    b = m.n_frames - 1 if a.b is None else min(a.b, m.n_frames - 1)
    font = ImageFont.truetype("/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf", 11)
    for c0 in range(a.a, b + 1, a.chunk):
        c1 = min(b, c0 + a.chunk - 1)
        nf = c1 - c0 + 1
        W, H = 60 + nf * PX + 10, TOP + 4 * (LANE + 30)
        img = Image.new("RGB", (W, H), "white")
        d = ImageDraw.Draw(img)
        d.text((5, 3), f"{m.name} frames {c0}-{c1}  ground y={sig.ground:.3f}", fill="black", font=font)
        for li, p in enumerate(fp.FOOT_PARTS):
            y0 = TOP + li * (LANE + 30)
            d.rectangle([60, y0, W - 10, y0 + LANE], outline="black")
            d.text((2, y0 + 2), p.replace("_", "\n"), fill="black", font=font)
            for f in range(c0, c1 + 1):
                x = 60 + (f - c0) * PX
                if f % 10 == 0:
                    d.line([x, y0, x, y0 + LANE], fill=(170, 170, 170))
                    if f % 20 == 0:
                        d.text((x - 8, y0 + LANE + 18), str(f), fill="black", font=font)
                elif f % 5 == 0:
                    d.line([x, y0, x, y0 + LANE], fill=(225, 225, 225))
            for hv in (0.01, 0.02, 0.04):
                yy = y0 + LANE - hv / 0.15 * LANE
                d.line([60, yy, W - 10, yy], fill=(150, 150, 220))
            for vv in (0.1, 0.2, 0.4):
                yy = y0 + LANE - vv / 1.5 * LANE
                d.line([60, yy, W - 10, yy], fill=(240, 180, 180))
            fr = np.arange(c0, c1 + 1)
            hy = y0 + LANE - np.clip(sig.height[p][fr] / 0.15, -0.05, 1.0) * LANE
            vy = y0 + LANE - np.clip(sig.speed[p][fr] / 1.5, 0, 1.0) * LANE
            xs = 60 + (fr - c0) * PX
            d.line(list(zip(xs.tolist(), hy.tolist())), fill="blue", width=2)
            d.line(list(zip(xs.tolist(), vy.tolist())), fill="red", width=1)
            for k, (ivs, col) in enumerate([(labels.get(p, []) if labels else [], "black"),
                                            (dets["threshold"][p], (0, 160, 0)),
                                            (dets.get("knee", {}).get(p, []), (230, 140, 0))]):
                yb = y0 + LANE + 2 + 5 * k
                for s, e in ivs:
                    if e < c0 or s > c1:
                        continue
                    s2, e2 = max(s, c0), min(e, c1)
                    d.rectangle([60 + (s2 - c0) * PX, yb, 60 + (e2 - c0) * PX + PX - 1, yb + 3], fill=col)
        out = f"{a.out}_{c0:05d}.png"
        img.save(out)
        print(out)


if __name__ == "__main__":
    main()
