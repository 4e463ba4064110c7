"""viewer_strips_b.py's sheets (leg, ankle, ball, toes end, heel point) plus a rigid toe tip.

    python tests/data/labels/gait/second/sheets_e.py ASF AMC --side left|right [viewer_strips options]

Adds a green marker at the front of the foot that is rigid on the foot bone: the ball plus the
foot bone's rotation applied to the toes bone's rest offset
(``mocapviewer.analysis.footplants.foot_points(..., tips=True)``, pure skeleton geometry), so
toe off can be read where the toes channel jitters.  With ``--trail N`` its previous positions
are drawn as fading green dots.  Sheets are named like viewer_strips_b.py's with ``_e`` added.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

LABELS = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(LABELS))
import viewer_strips as vs  # noqa: E402
import viewer_strips_b as vb  # noqa: E402


class TipStripMaker(vb.HeelStripMaker):
    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        from mocapviewer.analysis.footplants import foot_points
        s = float(self.motion.skeleton.metres_per_unit or 1.0)
        self.tip_rigid = foot_points(self.motion, tips=True)[f"{self.side}_tip"] * s
        self.suffix += "_e"

    def overlays(self, f: int):
        lines, s10 = super().overlays(f)
        t = self.tip_rigid
        for k in range(self.trail, 0, -1):
            if f - k >= 0:
                al = 0.25 + 0.5 * (self.trail - k) / self.trail
                lines.append({"kind": "points", "points": t[f - k:f - k + 1].astype(np.float32),
                              "color": (0.3, 1.0, 0.3, al), "size": 5.0, "depth": False})
        lines.append({"kind": "segments", "points": vs.seg(self.P[f, self.ball], t[f]),
                      "color": (0.3, 1.0, 0.3, 0.8), "depth": False})
        lines.append({"kind": "points", "points": t[f:f + 1].astype(np.float32), "color": (0.2, 1.0, 0.2, 1.0),
                      "size": 7.0, "depth": False})
        return lines, s10


def main(argv=None) -> int:
    import argparse
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--focus", default="foot")
    known, rest = ap.parse_known_args(argv)
    orig = vs.StripMaker
    focus = "ankle" if known.focus == "heel" else known.focus
    vs.StripMaker = lambda *a, focus="foot", **kw: TipStripMaker(*a, focus=known.focus, **kw)
    try:
        return vs.main(rest + ["--focus", focus])
    finally:
        vs.StripMaker = orig


if __name__ == "__main__":
    sys.exit(main())
