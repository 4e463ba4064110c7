"""Labeller c's contact sheets: viewer_strips_b.py (leg, ankle, ball, toe tip, heel point) plus
a FRONT-OF-FOOT marker, and sparse overview sheets.

    python tests/data/labels/gait/sheets_c.py ASF AMC --side left|right [--every K] [--heading F]
           [--centre-at F] [viewer_strips_b.py options, incl. --focus heel]

(the options above are read before viewer_strips.py's parser, so ``--help`` does not list them)

* green dot (with ``--trail N`` its previous N positions as fading green dots): the front of
  the foot from the foot's geometry alone, the ball (end of the foot bone) plus the foot bone's
  direction times the rest length of the toes bone -- where the toes would end if they stayed
  in line with the foot.  It does not use the toes' own channel, which jitters in some takes;
  while the toes are bent up on the floor (the pivot before toe off) it dips below the real
  tip, so toe off is read on the magenta tip and the green dot only confirms it;
* ``--heading F`` looks at the foot perpendicular to ITS direction at frame F (the ankle-to-ball
  line on the ground) instead of the root's overall travel: for turning or toed-out walks, so
  the foot is seen side-on in the stance being read;
* ``--centre-at F`` puts the tile's centre 2 cm above where the focused part is at frame F (a
  frame of the stance being read): the capture's floor line can sit several cm below a stance
  (it is the lowest level over the whole clip), and a 0.5 mm/px tile is under 10 cm tall;
* ``--hold F`` (viewer_strips.py's onion skin) also draws the heel point and the front marker
  of frame F in grey;
* ``--every K`` draws every K-th frame of ``--frames`` (overview sheets to find the steps);
  sheets are then named ``<side>..._e<K>_<first>-<last>.png``.

No numbers derived from the motion are drawn.  Run under ``nice``.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import viewer_strips as vs  # noqa: E402
import viewer_strips_b as vsb  # noqa: E402

GREEN = (0.3, 1.0, 0.3)


class FrontStripMaker(vsb.HeelStripMaker):
    def __init__(self, *args, every=1, heading=None, centre_at=None, **kw):
        super().__init__(*args, **kw)
        if heading is not None:
            self._look_along(int(heading))
        if centre_at is not None:
            part = self.heel if self.focus == [3] else self.P[:, [self.ankle, self.ball, self.tip][self.focus[0]]]
            self.centre_cm = (float(part[int(centre_at), 1]) - self.floor) * 100.0 + 2.0
            self.suffix += f"_ca{int(centre_at)}"
        skel = self.motion.skeleton
        toes = skel.joints[self.tip]
        toes_len = float(toes.length) * float(skel.metres_per_unit or 1.0)
        P = self.P
        axis = P[:, self.ball] - P[:, self.ankle]
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        self.front = P[:, self.ball] + axis * toes_len  # (F, 3) metres
        self.every = max(1, int(every))
        if self.every > 1:
            self.suffix += f"_e{self.every}"

    def _look_along(self, f: int):
        """Re-aim the side camera: walking direction = the foot's ground direction at frame f."""
        d = self.P[f, self.ball] - self.P[f, self.ankle]
        d[1] = 0.0
        self.d = d / np.linalg.norm(d)
        right = np.cross(self.d, self.up)
        self.lat = right if self.side == "right" else -right
        foot_pts = self.P[:, [self.ankle, self.ball, self.tip]]
        s = foot_pts @ self.d
        self.s = np.c_[s, self.heel @ self.d] if self.s.shape[1] == 4 else s
        self.lat_pos = float(np.mean(foot_pts[f] @ self.lat))  # the foot at frame f
        self.anchors = self._anchors()
        self.suffix += f"_h{f}"

    def overlays(self, f: int):
        lines, s10 = super().overlays(f)
        q = self.front
        for hf in self.hold:  # the onion skin also gets the heel point (and the front marker)
            if 0 <= hf < len(q):
                pts = np.array([self.heel[hf], q[hf]], dtype=np.float32) - 0.05 * self.lat.astype(np.float32)
                lines.insert(0, {"kind": "points", "points": pts, "color": (0.75, 0.75, 0.75, 1.0), "size": 9.0})
        for k in range(self.trail, 0, -1):
            if f - k >= 0:
                al = 0.25 + 0.5 * (self.trail - k) / self.trail
                lines.append({"kind": "points", "points": q[f - k:f - k + 1].astype(np.float32),
                              "color": GREEN + (al,), "size": 5.0, "depth": False})
        lines.append({"kind": "segments", "points": vs.seg(self.P[f, self.ball], q[f]),
                      "color": GREEN + (0.6,), "depth": False})
        lines.append({"kind": "points", "points": q[f:f + 1].astype(np.float32), "color": GREEN + (1.0,),
                      "size": 6.0, "depth": False})
        return lines, s10

    def sheets(self, a, b, cols, rows, out_dir, name):
        if self.every == 1:
            return super().sheets(a, b, cols, rows, out_dir, name)
        from PIL import Image
        out_dir.mkdir(parents=True, exist_ok=True)
        frames = list(range(a, b + 1, self.every))
        per, (w, h) = cols * rows, self.tile
        written = []
        for i in range(0, len(frames), per):
            chunk = frames[i:i + per]
            sheet = Image.new("RGB", (cols * (w + 2), rows * (h + 2)), (0, 0, 0))
            for k, f in enumerate(chunk):
                r, c = divmod(k, cols)
                sheet.paste(self.render_tile(f), (c * (w + 2), r * (h + 2)))
            path = out_dir / f"{self.side}{self.suffix}_{chunk[0]:04d}-{chunk[-1]:04d}.png"
            sheet.save(path)
            written.append(path)
        return written


def main(argv=None) -> int:
    import argparse
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--focus", default="foot")
    ap.add_argument("--every", type=int, default=1)
    ap.add_argument("--heading", type=int, default=None)
    ap.add_argument("--centre-at", type=int, default=None)
    known, rest = ap.parse_known_args(argv)
    orig = vs.StripMaker
    vs.StripMaker = lambda *a, focus="foot", **kw: FrontStripMaker(*a, focus=known.focus, every=known.every,
                                                                  heading=known.heading, centre_at=known.centre_at, **kw)
    try:
        return vs.main(rest + ["--focus", "ankle" if known.focus == "heel" else known.focus])
    finally:
        vs.StripMaker = orig


if __name__ == "__main__":
    sys.exit(main())
