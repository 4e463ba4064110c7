"""Labelling assistant (see README.md in this folder): from rough contact intervals read off
the overview plots of plot_signals.py, apply the written contact rule around each of them and
print the bounds and the per-frame numbers around them, for review by eye.

    python tests/data/labels/propose.py ASF AMC PART S E [S E ...]

Rule: plateau = median height of the point over the middle half of the rough interval;
the point is in contact while height <= plateau + TOL (heel 10 mm, toe/ball 25 mm) and
speed <= 0.30 m/s (toe 0.40 m/s), or while it is within 3 mm of the plateau with a speed
under 0.60 m/s (the landing: the foot still rolls onto the floor); the contact interval is the run of such frames that contains the rough
interval's middle, with breaks of at most 2 frames bridged.  The result is only a proposal:
the bounds written to the label files are the reviewed ones.
"""
from __future__ import annotations

import sys

import numpy as np
from scipy import ndimage

import mocapviewer
from mocapviewer.analysis import footplants as fp

TOL = {"heel": 0.010, "toe": 0.025}
VMAX = {"heel": 0.30, "toe": 0.40}
START_TOL, START_VMAX = 0.003, 0.60


def propose(sig, part, s, e, verbose=True):
    h, v = sig.height[part], sig.speed[part]
    n = h.size
    q = max(1, (e - s) // 4)
    plateau = float(np.median(h[s + q:e - q + 1])) if e - s >= 4 else float(h[s:e + 1].min())
    ok = (h - plateau <= TOL[part.split("_")[1]]) & (v <= VMAX[part.split("_")[1]])
    ok |= (h - plateau <= START_TOL) & (v <= START_VMAX)  # touching down: at the plateau, decelerating
    ok = ndimage.binary_closing(ok, structure=np.ones(3, bool)) | ok
    lab, _ = ndimage.label(ok)
    mid = (s + e) // 2
    k = lab[mid] if lab[mid] else (lab[s:e + 1][lab[s:e + 1] > 0][0] if (lab[s:e + 1] > 0).any() else 0)
    if not k:
        return None
    idx = np.flatnonzero(lab == k)
    a, b = int(idx[0]), int(idx[-1])
    if verbose:
        print(f"== {part} rough {s}-{e} plateau {plateau * 1000:.1f} mm -> {a} {b}")
        for a0, a1 in ((max(0, a - 8), min(n - 1, a + 6)), (max(0, b - 6), min(n - 1, b + 8))):
            print("   f:" + " ".join(f"{f:4d}" for f in range(a0, a1 + 1)))
            print("  mm:" + " ".join(f"{(h[f] - plateau) * 1000:4.0f}" for f in range(a0, a1 + 1)))
            print("cm/s:" + " ".join(f"{v[f] * 100:4.0f}" for f in range(a0, a1 + 1)))
    return [a, b]


def main(argv):
    """propose.py ASF AMC PART S E ...   or   propose.py ASF AMC --rough ROUGH.json OUT.json"""
    import json
    asf, amc, part, *b = argv
    m = mocapviewer.load(asf, amc)
    sig = fp.signals(m)
    if part == "--rough":
        rough = json.load(open(b[0]))
        out = {"motion": rough["motion"], "frames": m.n_frames, "segment": rough.get("segment", [0, m.n_frames - 1])}
        for p in fp.FOOT_PARTS:
            out[p] = [propose(sig, p, s, e, verbose="-v" in b) for s, e in rough[p]]
            out[p] = [iv for iv in out[p] if iv]
        out.update({k: v for k, v in rough.get("corrections", {}).items()})
        json.dump(out, open(b[1], "w"), indent=1)
        print(json.dumps(out))
        return
    out = [propose(sig, part, s, e) for s, e in zip(map(int, b[0::2]), map(int, b[1::2]))]
    print(part, out)


if __name__ == "__main__":
    main(sys.argv[1:])
