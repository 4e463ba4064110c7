"""Labeller m's contact sheets: viewer_strips_b.py's TipStripMaker (ankle, ball, magenta toes-bone
end, red heel point, green rigid toe tip) with the camera turned to ONE FOOT'S HEADING.

    python tests/data/labels/gait/sheets_m.py ASF AMC --side left|right --heading F [--turn 90]
           [--step K] [viewer_strips.py options, --focus foot|ankle|ball|tip|heel]

viewer_strips.py looks perpendicular to the root's travel over the whole clip; in a kata the
body turns and steps in several directions, so a foot seen from that fixed side is
foreshortened and a slide along the line of sight is invisible.  Here the "walking direction"
(the axis of the 2 cm reference lines, the camera looking across it) is the foot's heading at
frame ``--heading F`` (ankle -> ball on the ground plane, pure geometry), turned by ``--turn``
degrees about the vertical: ``--turn 0`` is the usual side view of that foot, ``--turn 90``
looks along the foot (front or back), so the reference lines then show a sideways slide.
``--step K`` draws every K-th frame only (overview sheets).  Sheets are written as
``<side>[...]_h<F>[_t<turn>][_s<K>]_<first>-<last>.png``.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import viewer_strips as vs  # noqa: E402
import viewer_strips_b as vb  # noqa: E402


class HeadingStripMaker(vb.TipStripMaker):
    def __init__(self, *args, heading: int = 0, turn: float = 0.0, focus="foot", **kw):
        super().__init__(*args, focus=focus, **kw)
        P = self.P
        d = P[heading, self.ball] - P[heading, self.ankle]
        d[1] = 0.0
        c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
        d = np.array([c * d[0] + s * d[2], 0.0, -s * d[0] + c * d[2]])
        self.d = d / np.linalg.norm(d)
        right = np.cross(self.d, self.up)
        self.lat = right if self.side == "right" else -right
        pts = P[:, [self.ankle, self.ball, self.tip]]
        self.s = pts @ self.d
        if focus == "heel":
            self.s = np.c_[self.s, self.heel @ self.d]
        self.lat_pos = float(np.median(pts[max(0, heading - 60):heading + 60] @ self.lat))
        self.anchors = self._anchors()
        self.suffix += f"_h{heading}" + (f"_t{turn:g}" if turn else "")
        self.top = None  # plan view: the fixed ground point the camera looks down on

    def plan(self, a: int, b: int) -> None:
        """Look straight down on the foot (frames a..b share one fixed camera): a slide or a
        pivot on the floor shows against the 1 cm ground grid."""
        pts = np.r_[self.P[a:b + 1, self.ankle], self.P[a:b + 1, self.ball], self.heel[a:b + 1]]
        self.top = pts.mean(axis=0)
        self.top[1] = self.floor
        self.suffix += "_plan"

    def camera(self, f: int):
        cam = super().camera(f)
        if self.top is not None:
            cam.target, cam.pitch = self.top, 87.0  # look_at swaps its up vector above 87.4 deg
        return cam

    def overlays(self, f: int):
        lines, s10 = super().overlays(f)
        if self.top is None:
            return lines, s10
        return self._grid() + [ln for ln in lines if ln.get("depth") is False], np.array([])

    def _grid(self) -> list:
        """1 cm ground grid (every 5 cm brighter) around the plan view's centre."""
        c, d, lat, half = self.top, self.d, self.lat, max(self.W, self.H)
        k = np.arange(-int(half / 0.01) - 1, int(half / 0.01) + 2)
        out = []
        for sel, col in ((k % 5 != 0, (0.30, 0.32, 0.36, 1.0)), (k % 5 == 0, (0.60, 0.62, 0.68, 1.0))):
            o = 0.01 * k[sel, None]
            out.append({"kind": "segments", "color": col, "points": np.r_[
                vs.seg(c + o * d - half * lat, c + o * d + half * lat),
                vs.seg(c + o * lat - half * d, c + o * lat + half * d)]})
        return out


def sheets(mk, a: int, b: int, step: int, cols: int, rows: int, out_dir: Path) -> list:
    """viewer_strips.StripMaker.sheets over every ``step``-th frame of a..b."""
    from PIL import Image
    out_dir.mkdir(parents=True, exist_ok=True)
    frames = list(range(a, b + 1, step))
    per, (w, h) = cols * rows, mk.tile
    written = []
    for k0 in range(0, len(frames), per):
        chunk = frames[k0:k0 + per]
        sheet = Image.new("RGB", (cols * (w + 2), rows * (h + 2)), (0, 0, 0))
        for k, f in enumerate(chunk):
            r, c = divmod(k, cols)
            sheet.paste(mk.render_tile(f), (c * (w + 2), r * (h + 2)))
        tag = f"_s{step}" if step > 1 else ""
        path = out_dir / f"{mk.side}{mk.suffix}{tag}_{chunk[0]:04d}-{chunk[-1]:04d}.png"
        sheet.save(path)
        written.append(path)
    return written


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("asf")
    ap.add_argument("amc")
    ap.add_argument("--side", required=True, choices=("left", "right"))
    ap.add_argument("--heading", type=int, required=True, help="frame whose foot heading sets the view")
    ap.add_argument("--turn", type=float, default=0.0, help="degrees to turn the view about the vertical")
    ap.add_argument("--step", type=int, default=1, help="draw every K-th frame")
    ap.add_argument("--frames", default=":")
    ap.add_argument("--cols", type=int, default=8)
    ap.add_argument("--rows", type=int, default=6)
    ap.add_argument("--tile", default="256x192")
    ap.add_argument("--mm-per-px", type=float, default=1.25)
    ap.add_argument("--focus", default="foot", choices=("foot", "ankle", "ball", "tip", "heel"))
    ap.add_argument("--centre", type=float, default=None)
    ap.add_argument("--trail", type=int, default=0)
    ap.add_argument("--hold", default="")
    ap.add_argument("--plan", action="store_true", help="look down on the foot (one camera for --frames)")
    ap.add_argument("--out", default="/tmp/strips")
    args = ap.parse_args(argv)
    tw, th = (int(v) for v in args.tile.lower().split("x"))
    mk = HeadingStripMaker(args.asf, args.amc, args.side, (tw, th), args.mm_per_px,
                           heading=args.heading, turn=args.turn, focus=args.focus,
                           centre_cm=args.centre, trail=args.trail,
                           hold=[int(v) for v in args.hold.split(",") if v.strip()])
    try:
        a, b = vs.parse_frames(args.frames, mk.motion.n_frames)
        if args.plan:
            mk.plan(a, b)
        for p in sheets(mk, a, b, max(1, args.step), args.cols, args.rows, Path(args.out) / Path(args.amc).stem):
            print(p)
    finally:
        mk.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
