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

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import viewer_strips_b as vb  # noqa: E402


class FrontStripMaker(vb.TipStripMaker):
    suffix_tag = "_f"


def main(argv=None) -> int:
    return vb.run(FrontStripMaker, argv)


if __name__ == "__main__":
    sys.exit(main())
