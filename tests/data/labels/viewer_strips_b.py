"""viewer_strips.py (helper A's contact sheets) plus the HEEL point, for labelling heel contact by eye.

    python tests/data/labels/viewer_strips_b.py ASF AMC --side left|right [viewer_strips.py options]
           [--focus foot|ankle|ball|tip|heel]

The skeleton has no heel joint, and the end of the shin (the ankle, orange) is not where the
heel touches: after heel strike the foot rolls about the heel and the ankle moves forward by a
few mm a frame while the heel stays put.  This wrapper draws, on every tile of
``viewer_strips.StripMaker``, the heel point the labels are about (red; with ``--trail N`` its
previous N positions as fading red dots): the ankle plus the foot bone's rotation applied to
the rest-pose vector from the ankle straight down to sole level
(``mocapviewer.analysis.footplants.foot_points``: pure geometry of the skeleton, no heights,
speeds or thresholds), and a thin red line from the ankle to it.  ``--focus heel`` keeps the
camera fixed on the heel.  Sheets are written as ``<side>[_<focus>...]_hb_<first>-<last>.png``
next to viewer_strips.py's.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import viewer_strips as vs  # noqa: E402


class HeelStripMaker(vs.StripMaker):
    def __init__(self, *args, focus="foot", **kw):
        super().__init__(*args, focus="ankle" if focus == "heel" else focus, **kw)
        from mocapviewer.analysis.footplants import foot_points
        s = float(self.motion.skeleton.metres_per_unit or 1.0)
        self.heel = foot_points(self.motion)[f"{self.side}_heel"] * s  # (F, 3) metres, like P
        if focus == "heel":
            self.s = np.c_[self.s, self.heel @ self.d]
            self.focus = [3]
            self.suffix = self.suffix.replace("_ankle", "_heel")
            self.anchors = self._anchors()
        self.suffix += "_hb"

    def overlays(self, f: int):
        lines, s10 = super().overlays(f)
        return lines + marks(self.heel, f, self.trail, self.P[f, self.ankle], RED), s10


RED = ((1.0, 0.35, 0.35), (1.0, 0.3, 0.3), (1.0, 0.15, 0.15))  # trail, line, point
GREEN = ((0.3, 1.0, 0.3), (0.3, 1.0, 0.3), (0.2, 1.0, 0.2))


def marks(points, f: int, trail: int, start, colours, size: float = 7.0, line: bool = True) -> list:
    """The overlay of a foot point ((F, 3) metres) at frame ``f``: its previous ``trail``
    positions as fading dots and a thin line from ``start`` (a joint) to it (with ``line``),
    and the point."""
    tc, lc, pc = colours
    out = []
    if line:
        for k in range(trail, 0, -1):
            if f - k >= 0:
                out.append({"kind": "points", "points": points[f - k:f - k + 1].astype(np.float32),
                            "color": (*tc, 0.25 + 0.5 * (trail - k) / trail), "size": 5.0, "depth": False})
        out.append({"kind": "segments", "points": vs.seg(start, points[f]), "color": (*lc, 0.8), "depth": False})
    out.append({"kind": "points", "points": points[f:f + 1].astype(np.float32), "color": (*pc, 1.0),
                "size": size, "depth": False})
    return out


class TipStripMaker(HeelStripMaker):
    """The heel sheets plus the rigid toe tip in green (the ball plus the foot bone's rotation
    applied to the toes bone's rest offset, ``foot_points(..., tips=True)``), for a toes
    channel that jitters; ``mark`` = (size, with trail and line)."""
    suffix_tag = "_tip"
    mark = (7.0, True)

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        from mocapviewer.analysis.footplants import foot_points
        s = float(self.motion.skeleton.metres_per_unit or 1.0)
        self.front = foot_points(self.motion, tips=True)[f"{self.side}_tip"] * s  # (F, 3) metres
        self.suffix += self.suffix_tag

    def overlays(self, f: int):
        lines, s10 = super().overlays(f)
        size, line = self.mark
        return lines + marks(self.front, f, self.trail, self.P[f, self.ball], GREEN, size, line), s10


def run(maker, argv=None) -> int:
    """``main`` with ``maker`` (a HeelStripMaker subclass) drawing the sheets."""
    global HeelStripMaker
    orig, HeelStripMaker = HeelStripMaker, maker  # main builds the maker through this name
    try:
        return main(argv)
    finally:
        HeelStripMaker = orig


def main(argv=None) -> int:
    import argparse
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--focus", default="foot")
    known, rest = ap.parse_known_args(argv)
    orig = vs.StripMaker
    # viewer_strips.main builds its StripMaker from the parsed options: hand it ours
    vs.StripMaker = lambda *a, focus="foot", **kw: HeelStripMaker(*a, focus=known.focus, **kw)
    try:
        return vs.main(rest + ["--focus", "ankle" if known.focus == "heel" else known.focus])
    finally:
        vs.StripMaker = orig


if __name__ == "__main__":
    sys.exit(main())
