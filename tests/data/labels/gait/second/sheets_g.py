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
import viewer_strips_b as vb  # noqa: E402


class FrontStripMaker(vb.TipStripMaker):
    suffix_tag = "_g"
    mark = (6.0, False)  # the point alone

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        if kw.get("focus", "foot") == "foot":
            # keep the whole foot (heel point .. front point) in the tile, not only ankle+ball
            self.s = np.c_[self.s, self.heel @ self.d, self.front @ self.d]
            self.focus = list(range(self.s.shape[1]))
            self.anchors = self._anchors()


def main(argv=None) -> int:
    return vb.run(FrontStripMaker, argv)


if __name__ == "__main__":
    sys.exit(main())
