"""Labeller i's contact sheets: sheets_c.py's (leg, ankle, ball, toe tip, heel point, green
front-of-foot marker) with the camera keeping the WHOLE foot in the tile and the tile's height
set by a stance frame.

    python tests/data/labels/gait/sheets_i.py ASF AMC --side left|right --level F
           [--frames A:B --tile WxH --mm-per-px MM --trail N --hold F ...]

* the camera stays fixed along the walk while the heel point, the ankle, the ball, the toe tip
  and the front marker all stay inside the tile (one fixed view for a whole stance, so strike,
  roll, heel rise and toe off are read against the same world grid);
* ``--level F``: the tile's centre is 3 cm (``--above CM``) above the heel point at frame F
  (a frame of the stance being read), so the floor of that stance sits near the bottom of a short, 0.5-0.6 mm/px
  tile whatever the clip's overall floor line is.

Pure skeleton geometry; nothing derived from the motion is written on the tiles.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import sheets_c  # noqa: E402
import viewer_strips as vs  # noqa: E402


class WholeFootMaker(sheets_c.FrontStripMaker):
    def __init__(self, *args, level=None, above=3.0, **kw):
        super().__init__(*args, **kw)
        if level is not None:
            self.centre_cm = (float(self.heel[int(level), 1]) - self.floor) * 100.0 + above
            self.suffix += f"_lv{int(level)}"
        base = self.s[:, :3]  # ankle, ball, toe tip along the walk
        self.s = np.c_[base, self.heel @ self.d, self.front @ self.d]
        self.focus = [0, 1, 2, 3, 4]
        self.anchors = self._anchors()
        self.suffix += "_wf"


def main(argv=None) -> int:
    import argparse
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    ap.add_argument("--level", type=int, default=None)
    ap.add_argument("--above", type=float, default=3.0)
    known, rest = ap.parse_known_args(argv)
    orig = vs.StripMaker
    vs.StripMaker = lambda *a, focus="foot", **kw: WholeFootMaker(*a, level=known.level,
                                                                  above=known.above, **kw)
    try:
        return vs.main(rest)
    finally:
        vs.StripMaker = orig


if __name__ == "__main__":
    sys.exit(main())
