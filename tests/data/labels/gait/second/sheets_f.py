"""viewer_strips_b.py's sheets (leg, heel point in red) plus a rigid FRONT-OF-FOOT point (green),
for reading toe off where the toes bone's channel jitters.

    python tests/data/labels/gait/second/sheets_f.py ASF AMC --side left|right [viewer_strips_b.py options]

The green point is ``foot_points(motion, tips=True)[side + "_tip"]``: the ball plus the foot
bone's rotation applied to the toes bone's rest offset (the toe tip with the toes at their rest
angle; pure skeleton geometry, no heights or speeds).  With ``--trail N`` its previous N
positions are drawn as fading green dots.  Sheets get ``_f`` in their names.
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
        self.front = foot_points(self.motion, tips=True)[f"{self.side}_tip"] * s  # (F, 3) metres
        self.suffix += "_f"

    def overlays(self, f: int):
        lines, s10 = super().overlays(f)
        g = self.front
        for k in range(self.trail, 0, -1):
            if f - k >= 0:
                al = 0.25 + 0.5 * (self.trail - k) / self.trail
                lines.append({"kind": "points", "points": g[f - k:f - k + 1].astype(np.float32),
                              "color": (0.3, 1.0, 0.3, al), "size": 5.0, "depth": False})
        lines.append({"kind": "segments", "points": vs.seg(self.P[f, self.ball], g[f]),
                      "color": (0.3, 1.0, 0.3, 0.8), "depth": False})
        lines.append({"kind": "points", "points": g[f:f + 1].astype(np.float32), "color": (0.2, 1.0, 0.2, 1.0),
                      "size": 7.0, "depth": False})
        return lines, s10


def main(argv=None) -> int:
    orig = vb.HeelStripMaker
    vb.HeelStripMaker = FrontStripMaker  # viewer_strips_b.main builds the maker through this name
    try:
        return vb.main(argv)
    finally:
        vb.HeelStripMaker = orig


if __name__ == "__main__":
    sys.exit(main())
