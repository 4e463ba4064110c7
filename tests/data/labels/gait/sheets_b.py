"""Labeller b's contact sheets: viewer_strips_b.py's sheets (leg, ankle, ball, toe tip, heel)
plus a FRONT-OF-FOOT marker, for reading toe off where the toes bone jitters.

    python tests/data/labels/gait/sheets_b.py ASF AMC --side left|right [viewer_strips_b.py options]
           [--zoom K]

The front marker (green; with ``--trail N`` its previous N positions as fading green dots) is
the end of the foot bone (the ball) plus the foot bone's world direction times the rest length
of the toes bone: where the toe tip would be if the toes stayed in line with the foot.  With
``--hold F`` the heel point, the ball, the toe tip and the front marker of frame F get white
level marks on either side (a short horizontal line through each), so the first frame a part
leaves (or reaches) its planted level is seen directly.  ``--zoom K`` enlarges the written
sheets K times (nearest pixel) for reading a millimetre or two.  Pure geometry of the skeleton;
nothing derived from the motion is written on the tiles.  Sheets are written as
``<side>[_<focus>...]_hb_fr[_zK]_<first>-<last>.png``.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import viewer_strips as vs  # noqa: E402
import viewer_strips_b as vsb  # noqa: E402


class FrontStripMaker(vsb.HeelStripMaker):
    zoom = 1  # main() sets the --zoom factor on a subclass

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        skel = self.motion.skeleton
        toes_len = skel.joints[self.tip].length * float(skel.metres_per_unit or 1.0)
        v = self.P[:, self.ball] - self.P[:, self.ankle]
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        self.front = self.P[:, self.ball] + v * toes_len  # (F, 3) metres
        self.suffix += "_fr"

    def overlays(self, f: int):
        lines, s10 = super().overlays(f)
        g = self.front
        extra = []
        for hf in self.hold:  # level marks through the held frame's heel, ball, toe tip and front
            if 0 <= hf < len(g):
                for p in (self.heel[hf], self.P[hf, self.ball], self.P[hf, self.tip], g[hf]):
                    q = np.array([p - 0.015 * self.d, p - 0.004 * self.d, p + 0.004 * self.d, p + 0.015 * self.d])
                    extra.append({"kind": "segments", "points": q.astype(np.float32), "color": (0.9, 0.9, 0.9, 1.0),
                                  "width": 2.0, "depth": False})
        extra += vsb.marks(g, f, self.trail, self.P[f, self.ball], vsb.GREEN)  # fading green trail, line, point
        return lines + extra, s10

    def sheets(self, a, b, cols, rows, out_dir, name):
        """viewer_strips' sheets, enlarged ``zoom`` times (nearest pixel) when asked."""
        from PIL import Image
        paths = super().sheets(a, b, cols, rows, out_dir, name)
        if self.zoom <= 1:
            return paths
        out = []
        for p in paths:
            img = Image.open(p)
            q = p.with_name(p.name.replace("_fr_", f"_fr_z{self.zoom}_"))
            img.resize((img.width * self.zoom, img.height * self.zoom), Image.NEAREST).save(q)
            p.unlink()
            out.append(q)
        return out


def main(argv=None) -> int:
    import argparse
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--zoom", type=int, default=1)
    known, rest = ap.parse_known_args(argv)

    class Zoomed(FrontStripMaker):
        zoom = known.zoom

    return vsb.run(Zoomed, rest)


if __name__ == "__main__":
    sys.exit(main())
