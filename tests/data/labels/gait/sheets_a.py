"""Labeller a's contact sheets: viewer_strips_b.py (heel point, red) plus a FRONT-OF-FOOT point.

    python tests/data/labels/gait/sheets_a.py ASF AMC --side left|right [viewer_strips.py options]
           [--focus foot|ankle|ball|tip|heel|front]

The toe tip the gait definition needs for toe off is the end of the toes bone (magenta), but
that bone's one channel (rx) jitters by 1-2 cm in some takes.  This wrapper adds, on every tile
of ``viewer_strips_b.HeelStripMaker``, a green point rigidly attached to the foot bone: the
ball (end of the foot bone, cyan) plus the foot bone's rotation applied to the rest-pose toes
bone (ball -> toe tip), i.e. where the toe tip would be with the toes joint at its rest angle
(its jittering channel ignored; pure skeleton geometry, no heights, speeds or thresholds), with
a thin green line from the ball to it; with ``--trail N`` its previous N positions as fading green dots.
``--focus front`` keeps the camera fixed on it.  With ``--hold F`` the held frame's heel and
front points are drawn in grey too, and a short horizontal grey tick (3 cm) goes through each
held point (heel, front, ball, toe tip): a part that has risen by a millimetre sits above its tick.  Sheets are named like viewer_strips_b.py's with
``_fa`` added after the side's options.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import viewer_strips as vs  # noqa: E402
import viewer_strips_b as vb  # noqa: E402


class FrontStripMaker(vb.HeelStripMaker):
    def __init__(self, *args, focus="foot", **kw):
        super().__init__(*args, focus="ball" if focus == "front" else focus, **kw)
        skel = self.motion.skeleton
        rest_toes = skel.offsets[self.tip] * float(skel.metres_per_unit or 1.0)  # rest-pose ball -> toe tip
        R = self.motion.fk().rotations[:, self.ball]  # the foot bone's global rotation per frame
        self.front = self.P[:, self.ball] + R @ rest_toes  # (F, 3) metres
        if focus == "front":
            self.s = np.c_[self.s, self.front @ self.d]
            self.focus = [self.s.shape[1] - 1]
            self.suffix = self.suffix.replace("_ball", "_front")
            self.anchors = self._anchors()
        self.suffix += "_fa"

    def overlays(self, f: int):
        lines, s10 = super().overlays(f)
        q = self.front
        extra = vb.marks(q, f, self.trail, self.P[f, self.ball], vb.GREEN)
        lat = self.lat.astype(np.float32)
        d = self.d.astype(np.float32)
        held = []
        for hf in self.hold:  # the held frame's heel and front points (grey) with level ticks
            if 0 <= hf < len(q):
                pts = np.array([self.heel[hf], q[hf], self.P[hf, self.ball], self.P[hf, self.tip]],
                               dtype=np.float32) - 0.05 * lat
                held.append({"kind": "points", "points": pts[:2], "color": (0.6, 0.6, 0.6, 1.0), "size": 9.0})
                held.append({"kind": "segments", "points": vs.seg(pts - 0.015 * d, pts + 0.015 * d),
                             "color": (0.8, 0.8, 0.8, 1.0)})
        return held + lines + extra, s10  # the held pose first: behind everything


def main(argv=None) -> int:
    import argparse
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--focus", default="foot")
    known, rest = ap.parse_known_args(argv)
    base = {"heel": "ankle", "front": "ball"}.get(known.focus, known.focus)
    orig = vs.StripMaker
    # viewer_strips.main builds its StripMaker from the parsed options: hand it ours
    vs.StripMaker = lambda *a, focus="foot", **kw: FrontStripMaker(*a, focus=known.focus, **kw)
    try:
        return vs.main(rest + ["--focus", base])
    finally:
        vs.StripMaker = orig


if __name__ == "__main__":
    sys.exit(main())
