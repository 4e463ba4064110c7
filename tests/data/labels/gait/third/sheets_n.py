"""Labeller n's contact sheets: viewer_strips_b.py's heel sheets (heel point in red) plus the
rigid toe tip in green (the ball plus the foot bone's rotation applied to the toes bone's rest
offset: a front-of-foot marker that ignores the jittery toes channel), i.e.
``viewer_strips_b.TipStripMaker`` driven from the command line.

    python tests/data/labels/gait/third/sheets_n.py ASF AMC --side left|right [viewer_strips_b.py options]

Sheets are written as ``<side>[_<focus>...]_hb_tip_<first>-<last>.png``.  No numbers derived
from the motion are drawn.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import viewer_strips_b as vsb  # noqa: E402

if __name__ == "__main__":
    sys.exit(vsb.run(vsb.TipStripMaker))
