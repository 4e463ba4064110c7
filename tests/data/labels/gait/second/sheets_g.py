"""Labeller g's contact sheets: viewer_strips_b.py (leg, ankle/ball/toe markers, heel point in
red) plus a rigid FRONT-OF-FOOT point in green (with --focus foot the camera keeps the whole foot, heel to front point, in the tile): the ball plus the foot bone's rotation applied to
the toes bone's rest offset (``foot_points(..., tips=True)``: pure skeleton geometry), drawn
because the toes bone's own channel (magenta end) can jitter.  Same options as viewer_strips.py.

    python tests/data/labels/gait/second/sheets_g.py ASF AMC --side left [--frames A:B] ...
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import viewer_strips as vs  # noqa: E402
import viewer_strips_b as vb  # noqa: E402


class FrontStripMaker(vb.HeelStripMaker):
    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        from mocapviewer.analysis.footplants import foot_points
        s = float(self.motion.skeleton.metres_per_unit or 1.0)
        self.front = foot_points(self.motion, tips=True)[f"{self.side}_tip"] * s
        self.suffix += "_g"
        if kw.get("focus", "foot") == "foot":
            # keep the whole foot (heel point .. front point) in the tile, not only ankle+ball
            self.s = np.c_[self.s, self.heel @ self.d, self.front @ self.d]
            self.focus = list(range(self.s.shape[1]))
            self.anchors = self._anchors()

    def overlays(self, f: int):
        lines, s10 = super().overlays(f)
        p = self.front[f:f + 1].astype(np.float32)
        lines.append({"kind": "points", "points": p, "color": (0.2, 1.0, 0.2, 1.0), "size": 6.0,
                      "depth": False})
        return lines, s10


def main(argv=None) -> int:
    orig = vb.HeelStripMaker
    vb.HeelStripMaker = FrontStripMaker
    try:
        return vb.main(argv)
    finally:
        vb.HeelStripMaker = orig


if __name__ == "__main__":
    sys.exit(main())
