"""Contact sheets of one foot seen from the side, drawn with the viewer's own renderer, for
labelling foot plants BY EYE (independently of the detector's signals).

    python tests/data/labels/viewer_strips.py ASF AMC --side left|right [--frames A:B]
           [--cols 8 --rows 6] [--tile 256x192] [--mm-per-px 1.25] [--out /tmp/strips]

Writes /tmp/strips/<motion>/<side>_<first>-<last>.png (with the defaults; other settings add
``_<focus>[_c<centre>]_<mm>mm[_hold<F>]`` after the side), one sheet per ``cols*rows``
consecutive frames (0-based, inclusive).  Every tile is one frame:

* the chosen leg (shin, foot, toes) drawn by ``mocapviewer.app.scene.SceneRenderer`` (the GUI's
  renderer, here in an EGL ``OffscreenRenderer``) with thin bones (4 px radius at any scale; the
  viewer's are 22 mm) so the joint centres stay readable; the other leg is hidden (``--ghost`` draws it as faint lines behind);
  markers: orange = ankle (the heel end of the foot bone), cyan = ball (end of the foot bone),
  magenta = toe tip (end of the toes bone);
* camera on that foot's side, perpendicular to the root's overall travel direction, very far
  away with a narrow field of view (nearly orthographic), ``--mm-per-px`` millimetres per pixel;
  the camera stays FIXED in world while the foot stays inside the tile and re-centres only when
  the foot would leave it (then the tile's frame number is drawn in red);
* the floor: a white line (hatched below) at the motion's ground level = the lowest level the
  foot joints of BOTH feet reach (2nd percentile of the lowest foot joint over the clip, so a
  single noisy frame does not set it), and faint horizontal lines every 1 cm above it (every
  5 cm brighter): the joint centres sit above the floor (the heel and sole are not in the
  skeleton) and the floor of a capture is not always level, so "down" is read as "at the
  lowest level this part reaches in this step, and not moving";
* vertical reference lines fixed in world every 2 cm along the walking direction (every 10 cm
  brighter and numbered: world position along the walk in cm), behind the foot: a foot that
  slides moves against them, a planted one does not;
* the frame number (0-based) in the top-left corner; an arrow shows the walking direction;
  ``--trail N`` adds the markers of the previous N frames (yellow dots, fading), so a part that
  moves by a millimetre or two between frames shows as a short streak, a planted one as one dot;
  ``--hold F`` draws the leg at frame F in grey behind every tile (onion skin of a planted pose):
  the first frame whose heel or ball leaves (or reaches) the grey one is the bound.

Close-ups of an event: ``--mm-per-px 0.5 --focus ankle --centre 8 --frames 58:75`` (the tile's
centre 8 cm above the floor, the camera fixed on the ankle).

No numbers derived from the motion (heights, speeds) are printed on the tiles: the sheets are
for judging contact visually.  Rendering is cheap (one small framebuffer, one draw per tile);
run it under ``nice``.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from mocapviewer.app.render import OffscreenRenderer, build_store, parse_frames
from mocapviewer.app.scene import ArrayCache, Camera, CharacterDraw

LEG = {"left": ("ltibia", "lfoot", "ltoes"), "right": ("rtibia", "rfoot", "rtoes")}
THIN_BONE_PX = 4.0  # bone radius in pixels (the viewer's bones are 22 mm: too thick to see a few mm of lift)
THIN_JOINT_PX = 5.0


class LegArrays:
    """The parts of a MotionArrays that ``gather_instances`` reads, restricted to a few bones
    (and thinner): the viewer's renderer then draws only that leg."""

    def __init__(self, arrays, joints: list[int], bone_radius: float, joint_radius: float):
        from mocapviewer.app.scene import BONE_RADIUS
        self._a = arrays
        keep = [k for k, j in enumerate(arrays.bone_joints) if int(j) in joints]
        self._bones = np.array(keep, dtype=np.int64)
        self.bone_joints = arrays.bone_joints[self._bones]
        self._joints = np.array(sorted(set(joints)), dtype=np.int64)
        self.joint_radius = np.full(len(self._joints), joint_radius, dtype=np.float32)
        self._r = bone_radius / BONE_RADIUS
        self.n_frames = arrays.n_frames

    def at(self, frame):
        mats, centres, ends, starts = self._a.at(frame)
        m = mats[self._bones].copy()
        m[:, 0:3] *= self._r  # column 0 (x radius), column-major flattening
        m[:, 8:11] *= self._r  # column 2 (z radius)
        return m, centres[self._joints], ends, starts


def seg(points_a, points_b) -> np.ndarray:
    """(2N, 3) float32 vertices of segments a[i]-b[i] (for kind='segments')."""
    a = np.asarray(points_a, dtype=np.float32).reshape(-1, 3)
    b = np.asarray(points_b, dtype=np.float32).reshape(-1, 3)
    out = np.empty((2 * len(a), 3), dtype=np.float32)
    out[0::2], out[1::2] = a, b
    return out


class StripMaker:
    def __init__(self, asf, amc, side: str, tile=(256, 192), mm_per_px=1.25, ghost=False, samples=4,
                 focus="foot", centre_cm=None, trail=0, hold=()):
        if side not in LEG:
            raise SystemExit(f"--side expects left or right, found {side!r}")
        self.store = build_store([(asf, amc)])
        self.entry = next(iter(self.store.motions.values()))
        self.motion = self.entry.motion
        self.cache = ArrayCache()
        self.arrays = self.cache.get(self.motion)
        names = self.motion.joint_names
        self.side = side
        tib, foot, toes = (names.index(n) for n in LEG[side])
        self.ankle, self.ball, self.tip = tib, foot, toes  # end points: ankle, ball, toe tip
        other = LEG["right" if side == "left" else "left"]
        self.other = [names.index(n) for n in other]
        self.knee = self.motion.skeleton.joints[tib].parent
        P = self.arrays.positions  # (F, J, 3) metres
        self.P = P
        # walking direction: the root's overall travel on the ground
        d = P[-1, 0] - P[0, 0]
        d[1] = 0.0
        if np.linalg.norm(d) < 0.2:  # (nearly) in place: the pelvis' mean facing
            d = np.array([0.0, 0.0, 1.0])
        self.d = d / np.linalg.norm(d)
        self.up = np.array([0.0, 1.0, 0.0])
        right = np.cross(self.d, self.up)
        self.lat = right if side == "right" else -right  # from the body towards the camera
        # the ground: the lowest level the foot joints reach (robust to one noisy frame)
        feet = [names.index(n) for n in LEG["left"][1:] + LEG["right"][1:]] + \
               [names.index(n) for n in (LEG["left"][0], LEG["right"][0])]
        self.floor = float(np.percentile(P[:, feet, 1].min(axis=1), 2))
        self.origin_s = float(P[0, 0] @ self.d)
        foot_pts = P[:, [tib, foot, toes]]
        self.s = foot_pts @ self.d  # (F, 3) positions along the walk
        self.focus = {"foot": [0, 1], "ankle": [0], "ball": [1], "tip": [2]}[focus]
        self.centre_cm = centre_cm
        self.trail = int(trail)
        self.hold = [int(h) for h in hold]
        self.suffix = "" if (focus == "foot" and centre_cm is None and mm_per_px == 1.25) else \
            f"_{focus}{'' if centre_cm is None else f'_c{centre_cm:g}'}_{mm_per_px:g}mm"
        if self.hold:
            self.suffix += "_hold" + "-".join(str(h) for h in self.hold)
        self.lat_pos = float(np.median(foot_pts @ self.lat))
        self.tile = (int(tile[0]), int(tile[1]))
        self.mm = float(mm_per_px)
        self.H = self.tile[1] * self.mm / 1000.0
        self.W = self.tile[0] * self.mm / 1000.0
        self.ghost = ghost
        self.off = OffscreenRenderer(self.tile, samples=samples)
        self.off.scene.show_ground = False  # the motion's own floor is drawn instead (the viewer's is y = 0)
        self.off.scene.show_shadows = False
        leg = [self.knee, tib, foot, toes]
        self.leg = LegArrays(self.arrays, leg, THIN_BONE_PX * self.mm / 1000, THIN_JOINT_PX * self.mm / 1000)
        self.anchors = self._anchors()

    def _anchors(self) -> np.ndarray:
        """Camera position along the walk per frame: fixed while the foot stays in the tile."""
        F = self.motion.n_frames
        half = max(self.W / 2 - 0.012, self.W / 4) if len(self.focus) > 1 else self.W / 4
        out = np.empty(F)
        a = None
        for f in range(F):  # hysteresis: a tool, not core code
            lo, hi = self.s[f, self.focus].min(), self.s[f, self.focus].max()
            if a is None or lo < a - half or hi > a + half:
                a = round((lo + hi) / 2 / 0.01) * 0.01
            out[f] = a
        return out

    def camera(self, f: int) -> Camera:
        cam = Camera()
        dist = 40.0
        cam.distance = dist
        cam.fovy = math.degrees(2 * math.atan(self.H / 2 / dist))
        yc = self.floor + (0.38 * self.H if self.centre_cm is None else self.centre_cm / 100.0)
        tgt = self.anchors[f] * self.d + self.lat_pos * self.lat + yc * self.up
        cam.target = tgt
        v = self.lat
        cam.yaw = math.degrees(math.atan2(v[0], v[2]))
        cam.pitch = 0.0
        return cam

    def overlays(self, f: int):
        d, up, lat = self.d, self.up, self.lat
        a = self.anchors[f]
        back = (self.lat_pos - 0.25) * lat  # plane of the reference lines, behind the foot
        yc = self.floor + (0.38 * self.H if self.centre_cm is None else self.centre_cm / 100.0)
        y1 = yc + self.H
        s0 = math.floor((a - self.W) / 0.02) * 0.02
        ss = np.arange(s0, a + self.W, 0.02)
        k10 = np.mod(np.round(ss / 0.02).astype(int), 5) == 0
        lines = []

        def vert(sv, y_lo):
            return seg(sv[:, None] * d + back + y_lo * up, sv[:, None] * d + back + y1 * up)

        lines.append({"kind": "segments", "points": vert(ss[~k10], self.floor), "color": (0.42, 0.45, 0.50, 1.0)})
        lines.append({"kind": "segments", "points": vert(ss[k10], self.floor), "color": (0.70, 0.72, 0.78, 1.0)})
        sl = np.array([a - self.W, a + self.W])
        # floor (in front of the reference plane and behind the foot) and hatching below it
        lines.append({"kind": "segments", "points": seg(sl[0] * d + back + self.floor * up,
                                                        sl[1] * d + back + self.floor * up),
                      "color": (1.0, 1.0, 1.0, 1.0), "width": 2.0})
        hs = np.arange(s0, a + self.W, 0.01)
        lines.append({"kind": "segments", "points": seg(hs[:, None] * d + back + self.floor * up,
                                                        (hs[:, None] - 0.008) * d + back + (self.floor - 0.008) * up),
                      "color": (0.75, 0.75, 0.75, 1.0)})
        # horizontal lines every 1 cm above the floor (every 5 cm brighter): a part that is down
        # stays on one level; the floor of a capture is not always level, so a plant is judged
        # against its own step, not only against the floor line
        hy = self.floor + 0.01 * np.arange(1, int((y1 - self.floor) / 0.01) + 1)
        k5 = (np.arange(1, len(hy) + 1) % 5) == 0
        for sel, col in ((~k5, (0.30, 0.32, 0.36, 1.0)), (k5, (0.55, 0.57, 0.62, 1.0))):
            lines.append({"kind": "segments", "points": seg(sl[0] * d + back + hy[sel, None] * up - 0.001 * lat,
                                                            sl[1] * d + back + hy[sel, None] * up - 0.001 * lat),
                          "color": col})
        P = self.P[f]
        for hf in self.hold:  # onion skin: the leg at a planted frame, drawn behind (grey)
            if 0 <= hf < len(self.P):
                q = self.P[hf][[self.knee, self.ankle, self.ball, self.tip]].astype(np.float32) - 0.05 * lat.astype(np.float32)
                lines.append({"kind": "segments", "points": seg(q[:-1], q[1:]), "color": (0.65, 0.65, 0.65, 1.0)})
                lines.append({"kind": "points", "points": q[1:], "color": (0.75, 0.75, 0.75, 1.0), "size": 9.0})
        if self.mm < 0.6:  # 5 mm level lines in close-ups
            hy5 = self.floor + 0.005 + 0.01 * np.arange(0, int((y1 - self.floor) / 0.01) + 1)
            lines.append({"kind": "segments", "points": seg(sl[0] * d + back + hy5[:, None] * up - 0.001 * lat,
                                                            sl[1] * d + back + hy5[:, None] * up - 0.001 * lat),
                          "color": (0.26, 0.27, 0.30, 1.0)})
        if self.trail:  # where the markers were in the previous frames (fading)
            for k in range(self.trail, 0, -1):
                if f - k < 0:
                    continue
                q = self.P[f - k][[self.ankle, self.ball, self.tip]].astype(np.float32)
                al = 0.25 + 0.5 * (self.trail - k) / self.trail
                lines.append({"kind": "points", "points": q, "color": (1.0, 1.0, 0.2, al), "size": 5.0,
                              "depth": False})
        if self.ghost:
            o = self.other
            lines.append({"kind": "segments", "points": seg(P[o[:-1]], P[o[1:]]) + (-0.10 * lat).astype(np.float32),
                          "color": (0.6, 0.6, 0.6, 0.35)})
        # bone centre lines and joint markers of the chosen leg (drawn over the bones)
        chain = P[[self.knee, self.ankle, self.ball, self.tip]]
        lines.append({"kind": "segments", "points": seg(chain[:-1], chain[1:]), "color": (1, 1, 1, 1), "depth": False})
        for j, col in ((self.ankle, (1.0, 0.6, 0.1, 1.0)), (self.ball, (0.2, 0.9, 1.0, 1.0)),
                       (self.tip, (1.0, 0.3, 1.0, 1.0))):
            lines.append({"kind": "points", "points": P[j:j + 1].astype(np.float32), "color": col,
                          "size": 7.0, "depth": False})
        return lines, ss[k10]

    def render_tile(self, f: int):
        from PIL import Image, ImageDraw
        cam = self.camera(f)
        ch = CharacterDraw(self.leg, f, np.zeros(3, dtype=np.float32), tuple(self.entry.display.get("color", (0.8, 0.8, 0.8))))
        ov, s10 = self.overlays(f)
        img = Image.fromarray(self.off.render(cam, [ch], ov))
        dr = ImageDraw.Draw(img)
        font = _font(13)
        small = _font(9)
        moved = f > 0 and self.anchors[f] != self.anchors[f - 1]
        dr.text((4, 2), str(f), fill=(255, 80, 80) if moved else (255, 255, 255), font=font)
        # numbered 10 cm lines (world position along the walk, cm)
        w, h = self.tile
        pts = s10[:, None] * self.d + (self.lat_pos - 0.25) * self.lat + np.asarray(cam.target)[1] * self.up
        px, ok = cam.project(pts, w, h)
        for (x, y), sv, good in zip(px, s10, ok):
            if good and 0 <= x < w - 10:
                dr.text((x + 2, h - 11), f"{round(sv * 100):d}", fill=(170, 170, 180), font=small)
        # walking direction arrow
        p2, _ = cam.project(np.array([self.anchors[f] * self.d, (self.anchors[f] + 0.01) * self.d]), w, h)
        sx = 1 if p2[1, 0] > p2[0, 0] else -1
        xa = w - 24
        dr.line([(xa - 10 * sx, 9), (xa + 10 * sx, 9)], fill=(200, 200, 200), width=1)
        dr.polygon([(xa + 10 * sx, 9), (xa + 4 * sx, 5), (xa + 4 * sx, 13)], fill=(200, 200, 200))
        return img

    def sheets(self, a: int, b: int, cols: int, rows: int, out_dir: Path, name: str):
        from PIL import Image
        out_dir.mkdir(parents=True, exist_ok=True)
        per = cols * rows
        w, h = self.tile
        written = []
        for first in range(a, b + 1, per):
            last = min(first + per - 1, b)
            sheet = Image.new("RGB", (cols * (w + 2), rows * (h + 2)), (0, 0, 0))
            for k, f in enumerate(range(first, last + 1)):
                r, c = divmod(k, cols)
                sheet.paste(self.render_tile(f), (c * (w + 2), r * (h + 2)))
            path = out_dir / f"{self.side}{self.suffix}_{first:04d}-{last:04d}.png"
            sheet.save(path)
            written.append(path)
        return written

    def release(self):
        self.off.release()


_FONTS: dict = {}


def _font(size: int):
    from PIL import ImageFont
    if size not in _FONTS:
        try:
            _FONTS[size] = ImageFont.truetype("DejaVuSans-Bold.ttf", size)
        except OSError:
            _FONTS[size] = ImageFont.load_default()
    return _FONTS[size]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("asf")
    ap.add_argument("amc")
    ap.add_argument("--side", required=True, choices=("left", "right"))
    ap.add_argument("--frames", default=":", help="A:B, 0-based inclusive (default: all)")
    ap.add_argument("--cols", type=int, default=8)
    ap.add_argument("--rows", type=int, default=6)
    ap.add_argument("--tile", default="256x192", help="tile size WxH in pixels")
    ap.add_argument("--mm-per-px", type=float, default=1.25)
    ap.add_argument("--ghost", action="store_true", help="draw the other leg as faint lines behind")
    ap.add_argument("--focus", default="foot", choices=("foot", "ankle", "ball", "tip"),
                    help="what the camera keeps in the tile (it stays fixed while this stays inside; foot = ankle and ball)")
    ap.add_argument("--centre", type=float, default=None,
                    help="height of the tile's centre above the floor in cm (default: floor near the bottom)")
    ap.add_argument("--trail", type=int, default=0, help="also draw the markers of the previous N frames (yellow)")
    ap.add_argument("--hold", default="", help="comma-separated frames whose leg is drawn in grey behind "
                    "every tile (onion skin of a planted pose: a part that leaves it has lifted or slid)")
    ap.add_argument("--out", default="/tmp/strips")
    ap.add_argument("--name", default=None, help="folder name (default: the AMC file's stem)")
    args = ap.parse_args(argv)
    tw, th = (int(v) for v in args.tile.lower().split("x"))
    mk = StripMaker(args.asf, args.amc, args.side, (tw, th), args.mm_per_px, args.ghost,
                    focus=args.focus, centre_cm=args.centre, trail=args.trail,
                    hold=[int(v) for v in args.hold.split(",") if v.strip()])
    try:
        a, b = parse_frames(args.frames, mk.motion.n_frames)
        name = args.name or Path(args.amc).stem
        for p in mk.sheets(a, b, args.cols, args.rows, Path(args.out) / name, name):
            print(p)
    finally:
        mk.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
