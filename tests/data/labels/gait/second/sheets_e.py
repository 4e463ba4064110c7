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

LABELS = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(LABELS))
import viewer_strips_b as vb  # noqa: E402


class TipStripMaker(vb.TipStripMaker):
    suffix_tag = "_e"


def main(argv=None) -> int:
    return vb.run(TipStripMaker, argv)


if __name__ == "__main__":
    sys.exit(main())
