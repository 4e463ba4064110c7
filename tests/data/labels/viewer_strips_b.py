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
        h = self.heel
        extra = []
        for k in range(self.trail, 0, -1):
            if f - k >= 0:
                al = 0.25 + 0.5 * (self.trail - k) / self.trail
                extra.append({"kind": "points", "points": h[f - k:f - k + 1].astype(np.float32),
                              "color": (1.0, 0.35, 0.35, al), "size": 5.0, "depth": False})
        extra.append({"kind": "segments", "points": vs.seg(self.P[f, self.ankle], h[f]),
                      "color": (1.0, 0.3, 0.3, 0.8), "depth": False})
        extra.append({"kind": "points", "points": h[f:f + 1].astype(np.float32), "color": (1.0, 0.15, 0.15, 1.0),
                      "size": 7.0, "depth": False})
        return lines + extra, s10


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
