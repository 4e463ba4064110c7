"""Labeller l's contact sheets: viewer_strips_b.py's heel sheets plus the rigid toe tip (green).

    python tests/data/labels/gait/sheets_l.py ASF AMC --side left|right [viewer_strips.py options]
           [--focus foot|ankle|ball|tip|heel]

Every tile is viewer_strips.StripMaker's (leg from the side, floor, 1 cm level lines, 2 cm
vertical reference lines; orange ankle, cyan ball, magenta end of the toes bone) with
viewer_strips_b's red heel point and its ``TipStripMaker`` green toe tip: the ball plus the
foot bone's rotation applied to the toes bone's rest offset, a point at the front of the foot
that does not share the toes channel's jitter.  Sheets are named
``<side>[_<focus>...]_hb_tip_<first>-<last>.png``.  No numbers derived from the motion are drawn.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import viewer_strips_b as vb  # noqa: E402

if __name__ == "__main__":
    sys.exit(vb.run(vb.TipStripMaker))
