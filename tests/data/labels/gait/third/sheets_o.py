"""Labeller o's sheets: viewer_strips_b.py's heel sheets plus the rigid toe tip (green).

    python tests/data/labels/gait/third/sheets_o.py ASF AMC --side left|right [viewer_strips_b.py options]

Draws, on every tile of ``viewer_strips.StripMaker``, the heel point (red) and the front of the
foot taken rigidly from the foot bone (green: the ball plus the foot bone's rotation applied to
the toes bone's rest offset, ``viewer_strips_b.TipStripMaker``), next to the toes bone's own end
(magenta), so toe off can be read where the toes channel jitters.  Geometry only: no heights,
speeds or thresholds on the tiles.  Sheets are named ``<side>..._hb_tip_<first>-<last>.png``.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import viewer_strips_b as vsb  # noqa: E402

if __name__ == "__main__":
    sys.exit(vsb.run(vsb.TipStripMaker))
