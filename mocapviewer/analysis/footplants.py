"""Foot-plant detection: the gait events of each foot and its plant intervals (thesis 4.1).

Per step of each foot its heel strike, toe strike, heel off, ball off and toe off (the thesis'
Figure 4.1; the definition is tests/data/labels/gait/README.md), and from them four interval
lists -- ``left_heel``, ``left_toe``, ``right_heel``, ``right_toe`` -- of 0-based inclusive
``[start, end]`` frames: ``*_heel`` from heel strike to heel off, ``*_toe`` from toe strike to
toe off, the pivot on the toe tip after the ball has lifted included.  Also which point of the
foot holds at each planted frame (:func:`contact_runs`: heel, heel and ball, ball, toe tip)
and the merged per-foot stances (:func:`stances`).

Points (the ASF has no heel, ball or tip joint; see docs/footplants.md)
------------------------------------------------------------------------
* **ball** (the ``*_toe`` point) = the end of the foot bone (``lfoot``/``rfoot``; the CMU toe
  marker sits there).  For other skeletons, the end of the second-to-last foot bone (or of the
  only one).
* **heel** = the ankle (end of the shin bone) plus the foot's global rotation applied to the
  rest-pose vector straight down from the ankle to sole level: rigid on the foot.
* **toe tip** = the ball plus the foot bone's rotation applied to the toes bone's rest offset
  (the toes channel, which jitters, is not used), or a point ``TOE_LENGTH_H`` of the body
  height ahead of the ball where there is no toes bone (:func:`toe_offsets`).

Ground
------
Found from the motion, not assumed: a plane ``y = level_p + b x + c z`` with one shared
slope and one contact level per point, fitted by least squares to the lower envelope of the
points' slow frames (iterative trimming; ``fit_ground``).  Capture floors are often tilted by
a degree or two (07_01: the later steps read 3-4 cm "above" a flat floor).

Methods
-------
``threshold`` (thesis 4.1.1) -- per point and frame: height above its contact level and
speed, against thresholds in metres and m/s for a 1.70 m skeleton, scaled by the skeleton's
size (heights linearly, speeds by its square root); the thesis' relative-speed test adds
frames where the point is low and much slower than the other foot.  Then the thesis' window
clean-up (``window_cleanup``).  These coarse marks give each foot's stance windows; the
events are read in them against each step's own levels (``read_steps``).

``knee`` (thesis 4.1.2) -- the stride frequency from the two knees' difference, the knee
curves low-passed with the FFT, swing maxima and minima found with moving windows; the frames
around each swing peak are "foot in the air" and the coarse marks are taken in the rest, the
events read as above.  Only for cyclic gaits (``KneeNotApplicable``).  The knee curves' own
reading of the events, the second opinion, is ``gait.knee_events``.

``auto`` -- ``threshold``: it applies to everything (docs/footplants.md).

Everything per frame is vectorised (numpy, numpy.fft and core/filters.py, which has ndimage's
1-D filters without its import cost); the Python loops run over the points, the steps or the
knee extrema.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from ..core import filters
from ..core.bodyparts import DRAG_PARTS, FOOT_PARTS, PLANT_PARTS, SKID_PARTS, UNHELD_OF, leg_points
from ..core.intervals import (clip_intervals, intersect_intervals, intervals_to_mask, mask_to_intervals,  # noqa: F401
                              runs as _runs, subtract_intervals)  # (re-exported)
from ..core.rotations import rotate

METHODS = ("threshold", "knee", "auto")
REFERENCE_HEIGHT_M = 1.70  # the size the metric thresholds are tuned for
# read_steps (the bounds by the gait definition; docs/footplants.md says where each value comes from)
LEVEL_HOLD_S = 4 / 120.0  # a step's level: the lowest height the point holds this long, 2 frames at least (a 1-3 frame dip at 120 Hz is ignored)
LEVEL_FRONT = 0.75      # ... over this first share of the plant (the rest is the push-off: a ball sinks as the foot rolls onto the toe tip)
STRIKE_REACH_S = 0.1    # a strike is looked for at most this long before the coarse plant (s)
LANDING_S = 0.2         # ... against the level the point holds over this first part of it (s)
LANDING_SKID = 0.5      # a landing heel slower than this share of the body's speed skids on the floor: it has struck
HOVER_LIFTS = 2.5       # a heel landing this many ``lift`` above its step's level may hover (``_hovers``)
BALL_UP_LIFTS = 2.5     # a ball (or tip) this many ``lift`` above its level has lifted off (a rock in mid-stance is lower)
TOE_LENGTH_H = 0.038    # ball to toe tip / body height, where the skeleton has no toes bone
TOES_SWING_M = 0.05     # the toes bone's end this far above its lowest since ball off is in the swing (m)
EDGE_MIN_S = 0.025      # a plant cut by the clip's first or last frame is kept from this long (s; 2 frames at least)
EDGE_LEVEL_S = 0.5      # ... and, when shorter than this (s), only if the point held still there (within lift/2 for LEVEL_HOLD_S) or reaches its usual level


class FootplantError(ValueError):
    """The motion has no legs/feet that foot-plant detection can use."""


class KneeNotApplicable(FootplantError):
    """The knee method needs a cyclic gait with a clear fundamental."""


@dataclass(frozen=True)
class Params:
    """Detection parameters (metres, m/s and seconds for a 1.70 m skeleton; scaled by size)."""
    height: float = 0.035          # toe: max height above the point's contact level (m)
    speed: float = 0.40            # toe: max speed of a planted point (m/s)
    heel_height: float = 0.015     # heel: max height above its contact level (m)
    heel_speed: float = 0.50       # heel: max speed (m/s)
    relative: float = 0.10         # also planted: low and slower than this * the other foot
    relative_cap: float = 1.3      # ... but never faster than this * the speed threshold
    relative_vy: float = 0.10      # ... nor rising or sinking faster than this (m/s): a toe-off rises
    max_level_offset: float = 0.06  # a point's contact level is at most this above the ground (m)
    smooth: float = 1.0            # gaussian sigma (frames at 120 Hz) applied to the positions
    window: int = 30               # clean-up window (frames at 120 Hz)
    window_ratio: float = 0.30     # fill a gap frame when this share of its window is marked
    max_gap: float = 0.10          # never fill gaps longer than this (s)
    max_gap_move: float = 0.03     # ... nor gaps over which the point moved more than this (m)
    min_length: float = 0.05       # drop intervals shorter than this (s)
    fft_keep: float = 0.10         # knee method: keep FFT components >= this * fundamental
    refine: bool = True            # bounds read by the gait definition (read_steps); off: the coarse marks
    lift: float = 0.005            # ... a point more than this above its step's level has left it (m)
    arrive: float = 0.002          # ... a point within this of its step's level is at it (m)
    rest_speed: float = 0.07       # ... a point sinking or rising slower than this rests (m/s)
    fast_speed: float = 0.20       # ... a strike's fast descent: sinking faster than this (m/s)

    def scaled(self, skel_height_m: float, fps: float) -> "_Scaled":
        s = skel_height_m / REFERENCE_HEIGHT_M if skel_height_m > 0 else 1.0
        k = fps / 120.0
        sv = np.sqrt(s)  # speeds scale like sqrt(size) (dynamic similarity: Froude number)
        return _Scaled(self.height * s, self.speed * sv, self.heel_height * s, self.heel_speed * sv,
                       self.relative, self.relative_cap, self.relative_vy * sv,
                       self.max_level_offset * s, self.smooth * k,
                       max(3, int(round(self.window * k))), self.window_ratio,
                       max(1, int(round(self.max_gap * fps))), max(1, int(round(self.min_length * fps))),
                       self.max_gap_move * s, s, max(2, int(round(EDGE_MIN_S * fps))))


@dataclass(frozen=True)
class _Scaled:
    height: float
    speed: float
    heel_height: float
    heel_speed: float
    relative: float
    relative_cap: float
    relative_vy: float
    max_level_offset: float
    smooth: float
    window: int
    window_ratio: float
    max_gap: int
    min_length: int
    max_gap_move: float
    size: float = 1.0  # skeleton height / REFERENCE_HEIGHT_M (seed calibration leaves it alone)
    edge_min: int = 3  # frames: a plant cut by the clip's first or last frame is kept from this length


DEFAULT_PARAMS = Params()
# the thresholds a user may set (the thesis' section 4.1.1 tunes the first four and the window):
# name -> (lowest, highest) accepted, in Params' units (for a 1.70 m skeleton at 120 Hz)
TUNABLE = {"height": (1e-4, 0.5), "speed": (1e-3, 5.0), "heel_height": (1e-4, 0.5), "heel_speed": (1e-3, 5.0),
           "window": (3, 600), "window_ratio": (0.01, 1.0)}
TUNABLE_HELP = {"height": "toe: highest above its contact level (m, for a 1.70 m skeleton)",
                "speed": "toe: fastest a planted ball moves (m/s)", "heel_height": "heel: highest above its level (m)",
                "heel_speed": "heel: fastest (m/s)", "window": "clean-up window (frames at 120 Hz)",
                "window_ratio": "share of the window marked that fills a gap in it"}


def thresholds_of(pairs) -> tuple:
    """The thresholds ``pairs`` set, checked (``params_of``) and in one form: ((name, value),
    ...) in TUNABLE's order, the value as Params holds it (a record's, a project's)."""
    pairs = list(pairs)
    params, names = params_of(pairs), {k for k, _ in pairs}
    return tuple((k, getattr(params, k)) for k in TUNABLE if k in names)


def thresholds_text(pairs) -> str:
    """The thresholds set ((name, value), ...) in words: "height 0.0155, speed 0.5"."""
    return ", ".join(f"{k} {v:g}" for k, v in pairs)


def params_of(pairs) -> Params:
    """Params with the thresholds ``pairs`` ((name, value), ...) set; FootplantError naming
    an unknown one or a value out of its range."""
    out = {}
    for name, value in pairs:
        if name not in TUNABLE:
            raise FootplantError(f"unknown detection threshold {name!r} (expected one of {', '.join(TUNABLE)})")
        lo, hi = TUNABLE[name]
        v = float(value)
        if not lo <= v <= hi or (name == "window" and v != int(v)):
            what = "a whole number of frames (at 120 Hz)" if name == "window" else "a number"
            raise FootplantError(f"{name}: expected {what} in [{lo:g}, {hi:g}], found {value!r}")
        out[name] = int(v) if name == "window" else v
    return replace(DEFAULT_PARAMS, **out)


# ------------------------------------------------------------------ geometry
_CMU = {"left": ("ltibia", "lfoot", "ltoes"), "right": ("rtibia", "rfoot", "rtoes")}


def leg_joints(skel) -> dict:
    """{side: {"shin": i, "foot": [i, ...]}}: per leg, the shin bone (whose end is the ankle)
    and the foot bones below it, in order.

    The leg points of :func:`mocapviewer.core.bodyparts.leg_points` when the skeleton follows a
    naming scheme (CMU/HDM05, Mixamo, CMU-BVH, LAFAN1, Bandai-Namco: the shin ends at the
    ankle, the foot bones run to the ball and the toe tip, whatever the rest pose); otherwise
    the CMU names (``ltibia``, ``lfoot``, ``ltoes``) when present, else the leg chains of
    :mod:`mocapviewer.core.bodyparts`, where the shin is the last mostly vertical bone (rest
    direction |y| >= 0.6) and the foot the bones after it."""
    pts = leg_points(skel)
    if pts is not None:
        return {side: {"shin": p["ankle"], "foot": list(dict.fromkeys([p["foot"], p["ball"], p["toe"]]))}
                for side, p in pts.items()}
    out = {}
    for side in ("left", "right"):
        names = _CMU[side]
        if skel.has_joint(names[0]):
            out[side] = {"shin": skel.index(names[0]), "foot": [skel.index(n) for n in names[1:] if skel.has_joint(n)]}
            continue
        from ..core.bodyparts import body_part_joints
        try:
            chain = sorted(j for j in body_part_joints(skel, "LEFT_LEG" if side == "left" else "RIGHT_LEG") if j != 0)
        except Exception:  # noqa: BLE001 - an exotic skeleton: reported below
            chain = []
        # follow the first child down the chain from its top
        path = []
        cur = chain[0] if chain else None
        while cur is not None:
            path.append(cur)
            kids = [k for k in skel.children(cur) if k in chain]
            cur = kids[0] if kids else None
        vertical = [k for k, j in enumerate(path)
                    if skel.joints[j].length > 0 and abs(skel.joints[j].direction[1]) >= 0.6 * np.linalg.norm(skel.joints[j].direction)]
        if not vertical:
            raise FootplantError(f"skeleton {skel.name!r} has no recognisable {side} leg")
        k = vertical[-1]
        out[side] = {"shin": path[k], "foot": [j for j in path[k + 1:] if skel.joints[j].length > 0]}
    return out


def _toe_joint(lj) -> int:
    """The joint whose end is the toe point: the ball (end of the foot bone before the toe
    tip bone) when the foot has 2+ bones, else the single foot bone's end, else the ankle."""
    f = lj["foot"]
    if len(f) >= 2:
        return f[-2]
    return f[0] if f else lj["shin"]


def _heel_offsets(skel, legs) -> dict:
    """Rest-pose vector (world = foot-local at rest) from the ankle down to sole level."""
    rest = skel.rest_positions()
    out = {}
    for side, lj in legs.items():
        ankle = rest[lj["shin"]]
        low = [rest[j, 1] for j in lj["foot"]]
        drop = ankle[1] - min(low) if low else 0.0
        out[side] = np.array([0.0, -max(drop, 0.0), 0.0])
    return out


def point_joints(skel, legs=None) -> dict:
    """{side: {"heel": j, "toe": j, "tip": j}}: the joint whose rotation carries the heel
    point (from the ankle), the joint whose end is the ball, the joint whose rotation carries
    the toe tip (from the ball) -- where ``foot_points`` hangs each point."""
    legs = leg_joints(skel) if legs is None else legs
    tips = toe_offsets(skel, legs)
    return {side: {"heel": lj["foot"][0] if lj["foot"] else lj["shin"], "toe": _toe_joint(lj),
                   "tip": tips[side][0]} for side, lj in legs.items()}


def foot_points(motion, tips: bool = False) -> dict:
    """{part: (F, 3)} world positions (file units) of the heel and toe points (see module doc);
    with ``tips``, also ``left_tip`` and ``right_tip``, the toe tips (``toe_offsets``)."""
    skel = motion.skeleton
    legs = leg_joints(skel)
    offs, joints = _heel_offsets(skel, legs), point_joints(skel, legs)
    fk = motion.fk()
    P, R = fk.positions, fk.rotations
    out = {}
    for side, lj in legs.items():
        out[f"{side}_heel"] = P[:, lj["shin"]] + rotate(R[:, joints[side]["heel"]], offs[side])
        out[f"{side}_toe"] = P[:, joints[side]["toe"]].copy()
    if tips:
        for side, (j, off) in toe_offsets(skel, legs).items():
            out[f"{side}_tip"] = out[f"{side}_toe"] + rotate(R[:, j], off)
    return out


def toe_offsets(skel, legs=None) -> dict:
    """{side: (joint, rest vector)}: the toe tip is the ball plus ``joint``'s global rotation
    applied to the rest vector (file units) -- a point rigid on the foot, where the toes lie
    at their rest angle.  With a toes bone (2+ foot bones: CMU ``ltoes``) the vector is that
    bone's rest offset and the joint the bone before it (its channel is ignored: it jitters
    1-2 cm in 07_01, tests/data/labels/gait/NOTES_a.md); without one, the foot bone's rest
    direction made horizontal, ``TOE_LENGTH_H`` of the body height long."""
    legs = leg_joints(skel) if legs is None else legs
    out = {}
    for side, lj in legs.items():
        f = lj["foot"]
        if len(f) >= 2:
            j = skel.joints[f[-1]]
            d = np.asarray(j.direction, float)
            out[side] = (f[-2], d / max(np.linalg.norm(d), 1e-12) * j.length)
            continue
        carrier = f[0] if f else lj["shin"]
        d = np.array(skel.joints[carrier].direction, float)
        d[1] = 0.0
        d = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-9 else np.array([0.0, 0.0, 1.0])
        out[side] = (carrier, d * TOE_LENGTH_H * skel.size())
    return out


def toe_tips(motion) -> dict:
    """{side: (F, 3)} world positions (file units) of the toe tips (``toe_offsets``)."""
    pts = foot_points(motion, tips=True)
    return {side: pts[f"{side}_tip"] for side in ("left", "right")}


def toe_ends(motion) -> dict:
    """{side: (F, 3) or None}: the end of the toes bone (file units), moved by its channel --
    the tip the viewer draws -- where the skeleton has a toes bone (2+ foot bones)."""
    P = motion.fk().positions
    return {side: P[:, lj["foot"][-1]] if len(lj["foot"]) >= 2 else None
            for side, lj in leg_joints(motion.skeleton).items()}


def skeleton_height_m(skel) -> float:
    return float(skel.size() * skel.metres_per_unit)


def window_cleanup(mask: np.ndarray, sp: "_Scaled", positions: np.ndarray | None = None) -> np.ndarray:
    """The thesis' window clean-up, vectorised over frames.

    1. An unmarked frame is marked when at least ``window_ratio`` of the ``window`` frames
       centred on it are marked -- but only inside a gap between two marked runs (never at an
       interval's outer edge, which would move the bounds) and only when the whole gap
       qualifies and is at most ``max_gap`` frames long.  With ``positions`` ((F, 3), metres)
       a gap is filled only when the point ends it within ``max_gap_move`` of where it began
       it: noise leaves the foot where it was, a quick shuffle step moves it.
    2. Marked runs shorter than ``min_length`` frames are dropped."""
    m = np.asarray(mask, dtype=bool).copy()
    n = m.size
    if not m.any():
        return m
    frac = filters.uniform_filter1d(m.astype(np.float64), sp.window)
    qual = frac >= sp.window_ratio - 1e-9
    gs, ge = _runs(~m)
    interior = (gs > 0) & (ge < n - 1) & (ge - gs + 1 <= sp.max_gap)
    if interior.any():
        gs, ge = gs[interior], ge[interior]
        # a gap qualifies when all its frames do: count the non-qualifying frames per gap
        bad = np.concatenate(([0], np.cumsum(~qual)))
        ok = (bad[ge + 1] - bad[gs]) == 0
        if positions is not None and sp.max_gap_move > 0:
            ok &= np.linalg.norm(positions[ge + 1] - positions[gs - 1], axis=1) <= sp.max_gap_move
        d = np.zeros(n + 1, dtype=np.int32)
        np.add.at(d, gs[ok], 1)
        np.add.at(d, ge[ok] + 1, -1)
        m |= np.cumsum(d[:-1]) > 0
    rs, re = _runs(m)
    # a plant cut by the clip's first or last frame is as long as it is: kept from edge_min frames
    edge = (rs == 0) | (re == n - 1)
    short = ((re - rs + 1) < sp.min_length) & ~(edge & (re - rs + 1 >= sp.edge_min))
    if short.any():
        d = np.zeros(n + 1, dtype=np.int32)
        np.add.at(d, rs[short], 1)
        np.add.at(d, re[short] + 1, -1)
        m &= ~(np.cumsum(d[:-1]) > 0)
    return m


# ------------------------------------------------------------------ signals
@dataclass
class Signals:
    """Per-point height above its contact level (m) and speed (m/s), (F,) each."""
    height: dict
    speed: dict
    ground: float  # the ground plane's height (file units)
    levels: dict   # per-point contact level (file units)
    fps: float
    scaled: "_Scaled"
    points: dict = field(repr=False, default_factory=dict)
    slope: tuple = (0.0, 0.0)  # ground plane: y = level + b x + c z
    mpu: float = 1.0           # metres per file unit
    vspeed: dict = field(repr=False, default_factory=dict)  # vertical velocity (m/s), (F,) per point
    hspeed: dict = field(repr=False, default_factory=dict)  # horizontal speed (m/s), filled on first use
    smooth_points: dict = field(repr=False, default_factory=dict)  # smoothed positions (file units), tips, toes ends, root too

    @property
    def body_speed(self) -> np.ndarray | None:
        """(F,) the root's horizontal speed (m/s), smoothed like the foot points (None without it)."""
        return _horizontal_speed(self, "root") if "root" in self.smooth_points else None

    def positions_m(self, part: str):
        """(F, 3) positions of a point in metres (None when the points are not kept)."""
        p = self.points.get(part) if self.points else None
        return None if p is None else p * self.mpu


def fit_ground(pts: dict, speed: dict, mpu: float, sp: "_Scaled"):
    """Fit the ground: a plane ``y = level_p + b x + c z`` with one shared slope (b, c) and
    one contact level per point, to the samples where the points are slow and low (the lower
    envelope of the foot's resting positions, by iterative trimming).  A floor tilted by a
    degree or two (common in capture volumes) is followed; slopes over 8 degrees, or too few
    samples, give a flat plane through the low percentiles.  Returns (levels {part: level at
    x = z = 0}, (b, c)) in file units."""
    parts = list(FOOT_PARTS)
    lows = {p: float(np.percentile(pts[p][:, 1], 3)) for p in parts}
    g0 = min(lows.values())
    cap = sp.max_level_offset / mpu
    rows, ys, ids = [], [], []
    for k, p in enumerate(parts):
        sel = (speed[p] < sp.speed) & (pts[p][:, 1] < g0 + 2.0 * cap)
        if sel.sum():
            X = pts[p][sel]
            rows.append(X[:, [0, 2]])
            ys.append(X[:, 1])
            ids.append(np.full(len(X), k))
    flat = ({p: min(lows[p], g0 + cap) for p in parts}, (0.0, 0.0))
    if not rows:
        return flat
    XZ, Y, I = np.concatenate(rows), np.concatenate(ys), np.concatenate(ids)
    if Y.size < 20:
        return flat
    A = np.zeros((Y.size, len(parts) + 2))
    A[np.arange(Y.size), I] = 1.0
    A[:, len(parts):] = XZ - XZ.mean(0)
    ridge = np.zeros((2, A.shape[1]))
    lam = np.sqrt(Y.size) * 1e-2 * (1.0 / mpu)  # keeps the slope at 0 when x, z hardly vary
    ridge[0, len(parts)] = ridge[1, len(parts) + 1] = lam
    keep = np.ones(Y.size, dtype=bool)
    tol = 0.01 / mpu
    coef = None
    for _ in range(4):
        if keep.sum() < 10:
            break
        Ak = A[keep]
        coef = np.linalg.solve(Ak.T @ Ak + ridge.T @ ridge + 1e-12 * np.eye(A.shape[1]), Ak.T @ Y[keep])
        r = Y - A @ coef
        keep = r < tol
    if coef is None:
        return flat
    b, c = coef[len(parts):]
    if np.degrees(np.arctan(np.hypot(b, c))) > 8.0:
        return flat
    x0, z0 = XZ.mean(0)
    lev = {p: float(coef[k] - b * x0 - c * z0) for k, p in enumerate(parts)}
    present = [k for k in range(len(parts)) if np.any(I == k)]
    base = min(lev[parts[k]] for k in present)
    for k, p in enumerate(parts):
        lev[p] = min(lev[p], base + cap) if k in present else base + cap
    return lev, (float(b), float(c))


def signals(motion, params: Params = DEFAULT_PARAMS, points: dict | None = None) -> Signals:
    skel = motion.skeleton
    mpu = skel.metres_per_unit
    fps = motion.fps
    sp = params.scaled(skeleton_height_m(skel), fps)
    pts = foot_points(motion, tips=True) if points is None else dict(points)
    if "left_tip" not in pts:  # points given without their toe tips: the motion's
        pts.update({f"{s}_tip": t for s, t in toe_tips(motion).items()})
    n = motion.n_frames
    sm = {}
    speed, vspeed = {}, {}
    for p in ("left_tip", "right_tip"):
        sm[p] = filters.gaussian_filter1d(pts[p], sp.smooth) if sp.smooth > 0 and n > 3 else pts[p]
    for p in FOOT_PARTS:
        x = pts[p]
        if sp.smooth > 0 and n > 3:
            x = filters.gaussian_filter1d(x, sp.smooth)
        sm[p] = x
        if n >= 2:
            g = np.gradient(x, axis=0) * (fps * mpu)
            speed[p] = np.linalg.norm(g, axis=1)
            vspeed[p] = g[:, 1]
        else:
            speed[p] = np.zeros(n)
            vspeed[p] = np.zeros(n)
    if n:
        levels, (b, c) = fit_ground(sm, speed, mpu, sp)
    else:
        levels, (b, c) = {p: 0.0 for p in FOOT_PARTS}, (0.0, 0.0)
    height = {p: (sm[p][:, 1] - levels[p] - b * sm[p][:, 0] - c * sm[p][:, 2]) * mpu for p in FOOT_PARTS}
    # the toes bone's ends: the motion's, or those given with the points (none given: none read)
    ends = toe_ends(motion) if points is None else {s: pts.get(f"{s}_toes") for s in ("left", "right")}
    for side in ("left", "right"):  # the toe tips and the toes bone's ends, against the ball's contact level
        if ends[side] is not None:
            sm[f"{side}_toes"] = filters.gaussian_filter1d(ends[side], sp.smooth) if sp.smooth > 0 and n > 3 \
                else ends[side]
        for q in ("tip", "toes"):
            t = sm.get(f"{side}_{q}")
            if t is not None:
                height[f"{side}_{q}"] = (t[:, 1] - levels[f"{side}_toe"] - b * t[:, 0] - c * t[:, 2]) * mpu
    root = motion.fk().positions[:, 0]  # the body's place: a drag is slower than it (_drag)
    sm["root"] = filters.gaussian_filter1d(root, sp.smooth) if sp.smooth > 0 and n > 3 else root
    ground = min(levels.values())
    return Signals(height, speed, ground, levels, fps, sp, pts, (b, c), mpu, vspeed, smooth_points=sm)


def part_thresholds(sp: "_Scaled", part: str) -> tuple[float, float]:
    """(height m, speed m/s) thresholds of a point."""
    return (sp.heel_height, sp.heel_speed) if part.endswith("heel") else (sp.height, sp.speed)


def _marks(sig: Signals, factor: float = 1.0) -> dict:
    """Per point, the frames under its height and speed thresholds.  The thesis' relative
    speed test extends the speed limit: a point that is low and slower than ``relative``
    times the other foot's slower point is also marked, up to ``relative_cap`` times the
    speed threshold (a planted foot slides a little in fast motions and on retargeted
    skeletons while the other foot swings at metres per second)."""
    sp = sig.scaled
    out = {}
    for p in FOOT_PARTS:
        h, v = part_thresholds(sp, p)
        other = "right" if p.startswith("left") else "left"
        vo = np.minimum(sig.speed[f"{other}_heel"], sig.speed[f"{other}_toe"])
        hh, vv = sig.height[p] / (h * factor), sig.speed[p] / (v * factor)
        m = (hh < 1.0) & (vv < 1.0)
        if sp.relative > 0:
            m |= ((hh < 1.0) & (vv < sp.relative_cap) & (sig.speed[p] < sp.relative * vo)
                  & (np.abs(sig.vspeed[p]) < sp.relative_vy))
        out[p] = m
    return out


# ------------------------------------------------------------------ threshold method
def _threshold_from_marks(marks: dict, sig: Signals) -> dict:
    sp = sig.scaled
    out = {}
    for p in FOOT_PARTS:
        out[p] = window_cleanup(marks[p], sp, sig.positions_m(p))
    return out


def _horizontal_speed(sig: Signals, part: str) -> np.ndarray:
    """(F,) horizontal speed (m/s) of a point, lightly smoothed (computed once per point:
    every refinement pass reads it)."""
    key = (part, sig.scaled.smooth)
    if key in sig.hspeed:
        return sig.hspeed[key]
    sm = sig.smooth_points.get(part)
    x = sm[:, [0, 2]] if sm is not None else sig.points[part][:, [0, 2]]
    n = len(x)
    if n < 2:
        v = np.zeros(n)
    else:
        if sm is None and sig.scaled.smooth > 0 and n > 3:
            x = filters.gaussian_filter1d(x, sig.scaled.smooth)
        v = np.hypot(*np.gradient(x, axis=0).T) * (sig.fps * sig.mpu)
    sig.hspeed[key] = v
    return v


def _running(x: np.ndarray, w: int, op) -> np.ndarray:
    """(len(x) - w + 1,) ``op`` (np.maximum or np.minimum) over each window of ``w``
    consecutive values of ``x`` (shifted slices: the windows are a few frames, and
    read_steps reads them for every plant)."""
    out = x[:x.size - w + 1].copy()
    for j in range(1, w):
        op(out, x[j:x.size - w + 1 + j], out=out)
    return out


def _step_level(h: np.ndarray, s: int, e: int, hold: int, front: float = None, run_max=None) -> float:
    """The level a point keeps in a step, "the level it keeps while carrying weight" (the
    gait definition; the older labels' "lowest steady level after the strike"): the lowest
    height it stays at or under for ``hold`` consecutive frames, i.e. the minimum of the
    running maximum over ``hold`` frames.  A shorter dip (1-3 frames at impact) does not
    lower it, a later slow rise does not raise it.  Read over the first ``front`` share of
    [s, e] (default LEVEL_FRONT): the end of a plant is its push-off, where a ball sinks
    below its level as the foot rolls onto the toe tip.  ``run_max``: ``_running(h, hold,
    np.maximum)`` when the caller has it."""
    run_max = _running(h, hold, np.maximum) if run_max is None and h.size >= hold else run_max
    return _level_at(h, s, e, hold, run_max, LEVEL_FRONT if front is None else front)[0]


# ------------------------------------------------------------------ the bounds: gait events
def _first(m: np.ndarray) -> int:
    """Index of the first True of a 1-D bool array, -1 when none (argmax: no index array)."""
    i = int(m.argmax()) if m.size else 0
    return i if m.size and m[i] else -1


def _last(m: np.ndarray) -> int:
    """Index of the last True of a 1-D bool array, -1 when none."""
    if not m.size:
        return -1
    i = m.size - 1 - int(m[::-1].argmax())
    return i if m[i] else -1


def _rise_onset(x: np.ndarray, lo: int, k: int, step: float) -> int:
    """The first frame of the run over which ``x`` rises by more than ``step`` at every frame
    up to ``k`` (the last frame before a steady rise that ends at ``k``), not before ``lo``."""
    if k <= lo:
        return lo
    i = _last(x[lo + 1:k + 1] - x[lo:k] <= step)  # the last frame step that does not rise
    return lo + i + 1 if i >= 0 else lo


def _level_at(h: np.ndarray, s: int, e: int, hold: int, run_max=None, front: float = LEVEL_FRONT) -> tuple[float, int]:
    """(the level of ``_step_level``, the first frame of the hold that sets it); a span
    shorter than a hold is one window."""
    k = min(e - s + 1, max(hold, int(round((e - s + 1) * front))))
    if k < hold or run_max is None:
        return float(h[s:s + k].max()), s
    i = s + int(np.argmin(run_max[s:s + k - hold + 1]))
    return float(run_max[i]), i


def _strike(h, vy, level, lo, kl, tol, c0: int, slides=None) -> int | None:
    """The strike of a point whose step level ``level`` is held from frame ``kl``: the first
    frame its fast descent is over -- after its last frame sinking faster than ``fast``, it is
    down: within ``lift`` of the level (the gait definition: a pause above it, fast or slow, is
    not yet the strike), and for the ball it no longer sinks (less than ``rest`` a frame over
    the next two frames: the ball's pad settles onto the floor), for the heel (``slides``, a
    bool mask: faster than a planted heel and than half the body, ``_Track.lands_sliding``) it
    no longer slides (the heel pad's slow sink of ~1 mm a frame after its fast descent is no
    longer part of the descent) -- or, if earlier, the first frame it is within ``arrive`` of
    the level after its last frame more than ``lift`` above it (an undershoot at impact: the
    strike is where it reaches the level, not the bottom of the dip).  None when its coarse
    plant starts at the clip's first frame (``c0`` = 0) and there it already is at its level
    or does not sink faster than ``rest_v`` (m/s): the clip cuts the strike."""
    arrive, lift, rest, fast, rest_v = tol
    last = h.size - 1
    if c0 == 0 and (vy[0] >= -rest_v or h[0] <= level + lift):
        return None
    down = _last(vy[lo:kl + 1] < -fast)
    if down < 0:  # no fast descent: a slow one (a foot placed gently, or still settling at the first frame)
        down = _last(vy[lo:kl + 1] < -rest_v)
    j_up = lo + _last(h[lo:kl + 1] > level + lift) + 1
    cands = []
    at = _first(h[j_up:kl + 1] <= level + arrive)
    if at >= 0:
        cands.append(j_up + at)
    if down >= 0:
        j = lo + down + 1
        idx = np.arange(j, kl + 1)
        sink = h[idx] - np.minimum(h[np.minimum(idx + 1, last)], h[np.minimum(idx + 2, last)])
        # ... and it is down: within lift of its level (one that stops sinking above it, skimming
        # forward or settling on its pad, has not landed yet); the ball has settled, the heel
        # stopped sliding
        settled = sink <= 2 * rest if slides is None else ~slides[idx]
        ok = _first(settled & (h[idx] <= level + lift))
        if ok >= 0:
            cands.append(j + ok)
    return min(cands) if cands else kl


def _off_anchor(h, level, kl, hi, up_h, lift, clear: bool, moving=None, rise_from=None,
                slides=None) -> int | None:
    """The frame at which a point has left its level for good, seen from frame ``kl`` up to
    ``hi``: with ``clear``, the first frame it is more than ``up_h`` above its level (the
    clear rise into the swing) or ``moving`` (a bool mask: it slides); else the first frame
    after its last frame within ``lift`` of the level before that.  None when it stays down
    to the clip's last frame ``hi``.  The heel's (``rise_from``: the level or the floor,
    whichever is higher; ``slides``: faster than a planted heel): its clear rise counts from
    ``rise_from``, and one that never rises clearly is down while within ``lift`` of it and
    not sliding (it rocks in place at a stop; 131_04's raw heel slides away)."""
    n = h.size
    base = level if rise_from is None else rise_from
    gone = h[kl:hi + 1] > base + up_h
    if moving is not None:
        gone = gone | moving[kl:hi + 1]
    up = _first(gone)
    k = kl + up if up >= 0 else None
    if clear and k is not None:
        return k
    end = k if k is not None else hi + 1
    down = h[kl:end] <= base + lift
    if slides is not None:
        down &= ~slides[kl:end]
    last = kl + max(0, _last(down))
    if last + 1 <= hi:
        return last + 1
    return None if hi == n - 1 else hi


def _lift_off(h, level, kl, anchor, rest) -> int:
    """The last frame a point is down before it leaves (``anchor``): the onset of its steady
    rise (``_rise_onset``), but not before its last frame at or below its step's level (an
    undershoot at the strike coming back up to the level is not a rise)."""
    return max(_rise_onset(h, kl, anchor, rest), kl + max(0, _last(h[kl:anchor] <= level)))


def _toe_off(sig, side: str, bo: int, hi: int, tip_level: float, up_h: float, tol, toes: bool = True) -> int | None:
    """Toe off after ball off ``bo``: the end of the pivot on the toe tip, the latest of three
    readings of the tip, each saying when the toes can no longer be on the floor:

    * toes bent at the ball, tip held: the tip stays where it lay when the ball lifted (``T``:
      the toes' length ahead of the ball, level with it), so while it holds the ball stays
      within the toes' length of T; it leaves at the onset of the ball's final move away from
      T (its distance beyond the toes' length grows by more than ``rest`` a frame until it
      exceeds ``lift``);
    * toes at their rest angle (the tip rigid on the foot): the tip is down while it is at
      most ``lift`` above its level (``tip_level``, from the foot-flat part of the step; it
      may go below it: the toes then bend up) and slides slower than a planted toe; it leaves
      at the onset of its rise from its last such frame before it is ``up_h`` above its level
      or slides (``_off_anchor``: a tip that hovers and comes back down still holds);
    * toes bent at the ball as far as the floor needs (``_bent_toes_off``): the tip holds
      while the point where they meet the floor stays put (a foot rising slowly onto its
      toes: 137_16's drunk stands on them for half a second).

    When a reading still holds at ``hi``: the latest end of the others if one has ended and
    ``hi`` is before the clip's last frame (the foot lands again after it), else ``hi``, or
    None at the clip's last frame (``hi`` = it: the tip still holds there).  Read over half a
    second first (pivots are shorter), over [bo, hi] only when that does not settle it.

    Where every reading has ended, the toes bone's own end -- the tip the labellers read,
    moved by the toes channel, which jitters 1-2 cm -- says which: the onset of its final rise
    into the swing (``_toes_rise``), kept between the middle reading (of two, the earlier)
    and the latest (the channel alone never decides); where it makes no such rise (toes
    skimming the floor: a shuffle), reading 1 ends no later than the first frame the tip,
    held at ball off, slides.  ``toes`` is False for a plant that starts at the clip's first
    frame with the heel already up there (the foot in its push-off at the clip's start, the
    tip's level read on push-off frames: 07_01 on 12.asf's first step): no such reading."""
    near = min(hi, bo + int(sig.fps * 0.5))
    if near < hi:
        to, settled = _read_toe_off(sig, side, bo, near, tip_level, up_h, tol, toes)
        if settled:
            return to
    return _read_toe_off(sig, side, bo, hi, tip_level, up_h, tol, toes)[0]


def _toes_rise(h: np.ndarray, bo: int, hi: int, rest: float, size: float) -> int | None:
    """The onset of the final rise of the toes bone's end (heights ``h``) after ball off
    ``bo``: the last frame before its steady rise to ``TOES_SWING_M`` above the lowest it has
    been since ``bo`` (no jitter of the toes channel reaches that), or None."""
    seg = h[bo:hi + 1]
    k = _first(seg > np.minimum.accumulate(seg) + TOES_SWING_M * size)
    return None if k < 0 else bo + _rise_onset(seg, 0, k, rest)


def _read_toe_off(sig, side, bo, hi, tip_level, up_h, tol, toes: bool = True) -> tuple:
    """(toe off over [bo, hi], whether every reading found its end there)."""
    lift, rest, slide = tol[1], tol[2], sig.scaled.speed
    n = sig.height[f"{side}_toe"].size
    ball = sig.smooth_points[f"{side}_toe"]
    fwd = sig.smooth_points[f"{side}_tip"][bo] - ball[bo]
    toe_len = float(np.linalg.norm(fwd))
    fwd[1] = 0.0
    nf = float(np.linalg.norm(fwd))
    ends, settled = [], True
    if nf > 1e-9:
        ex = (np.linalg.norm(ball[bo:hi + 1] - (ball[bo] + fwd * (toe_len / nf)), axis=1) - toe_len) * sig.mpu
        away = _first(ex > lift)
        ends.append(bo + _rise_onset(ex, 0, away, rest) if away >= 0 else None)
        settled &= away >= 0
    ht = sig.height[f"{side}_tip"]
    # slides: faster than a planted toe, unless it is the tip of toes bent up at the lifted ball
    # (the rigid tip more than lift under its level, the ball above it): its speed is not the
    # contact point's then
    bent = (ht < tip_level - lift) & (sig.height[f"{side}_toe"] > tip_level)
    moving = (_horizontal_speed(sig, f"{side}_tip") > slide) & ~bent
    settled &= bool(((ht[bo:hi + 1] > tip_level + up_h) | moving[bo:hi + 1]).any())
    k = _off_anchor(ht, tip_level, bo, hi, up_h, lift, clear=False, moving=moving)
    ends.append(None if k is None else max(bo, min(_rise_onset(ht, bo, k, rest), k - 1)))
    bent = _bent_toes_off(sig, side, bo, hi, tip_level, toe_len * sig.mpu, slide)
    settled &= bent is not None and bent < hi
    ends.append(bent)
    found = [e for e in ends if e is not None]
    if len(found) < len(ends):
        # a reading still holding at a window's end before the clip's (the foot lands again
        # after it) is no evidence of a hold while another has seen the tip leave: a foot
        # lifted nearly flat keeps its ball within the toes' length of T without a pivot
        if found and hi < n - 1:
            return max(found), settled
        return (None if hi == n - 1 else hi), settled
    if toes and f"{side}_toes" in sig.height:
        r = _toes_rise(sig.height[f"{side}_toes"], bo, hi, rest, sig.scaled.size)
        settled &= r is not None  # a half-second read that has not seen the final rise settles nothing
        if r is not None:
            return _between_readings(r, ends), settled
        slid = _first(moving[bo:hi + 1])
        if slid > 0 and nf > 1e-9:  # (ends[0] is reading 1: it exists where the foot has a heading)
            # no such rise: the toes skim the floor into the swing (a shuffle), and reading 1 --
            # the ball still within the toes' length of T -- holds on while the tip slides
            # ahead: not past the first frame the tip, held at ball off, slides (one sliding
            # at ball off already is a foot swivelling, not this)
            ends[0] = min(ends[0], bo + slid)
    return max(ends), settled


def _between_readings(r: int, ends: list) -> int:
    """``r`` kept between the middle of the toe-off readings ``ends`` (of two, the earlier)
    and the latest."""
    return min(max(r, sorted(ends)[(len(ends) - 1) // 2]), max(ends))


def _bent_toes_off(sig, side: str, bo: int, hi: int, tip_level: float, toe_len: float, slide: float) -> int | None:
    """The last frame from ``bo`` on at which toes ``toe_len`` (m) long, hinged at the ball and
    pointing ahead (the foot's heading), can reach the floor under the tip (``tip_level``)
    while the point where they meet it moves slower than ``slide`` (m/s) and the heel is
    higher above its level than the ball.  None when they
    still do at the clip's last frame (``hi`` = it)."""
    ball = sig.smooth_points[f"{side}_toe"][bo:hi + 1]
    head = (sig.smooth_points[f"{side}_tip"][bo:hi + 1] - ball)[:, [0, 2]]
    head /= np.maximum(np.linalg.norm(head, axis=1), 1e-12)[:, None]
    drop = sig.height[f"{side}_toe"][bo:hi + 1] - tip_level
    reach = np.sqrt(np.clip(toe_len * toe_len - drop * drop, 0.0, None))
    meet = ball[:, [0, 2]] * sig.mpu + head * reach[:, None]
    v = np.linalg.norm(np.diff(meet, axis=0), axis=1) * sig.fps
    # on its toes the foot is pitched toes-down: its heel has risen more than its ball (in a
    # tap the forefoot rises about the heel and the toes go up with it)
    tilt = (sig.height[f"{side}_heel"] - sig.height[f"{side}_toe"])[bo + 1:hi + 1]
    gone = _first((drop[1:] > toe_len) | (v > slide) | (tilt <= 0))
    if gone < 0:
        return None if hi == sig.height[f"{side}_toe"].size - 1 else hi
    return bo + gone


def _cut_plant_ok(h, c0, c1, hold, run_max, run_min, lift, usual) -> bool:
    """A short plant cut by the clip shows only part of its step (often just its lift): it is
    one if the point held still there (within lift / 2 for ``hold`` frames) or is down at its
    usual level (the median of its other steps'); a heel already rising at the first frame,
    above its usual level, is not."""
    if c1 - c0 + 1 >= hold and run_max is not None:
        k = c0 + int(np.argmin(run_max[c0:c1 - hold + 2]))
        spread = run_max[k] - run_min[k]
    else:
        spread = np.ptp(h[c0:c1 + 1])
    return spread <= 0.5 * lift or (usual is not None and h[c0:c1 + 1].min() <= usual + lift)


@dataclass(frozen=True)
class _Reading:
    """The constants of read_steps, in metres, m/s and frames for this skeleton and rate."""
    arrive: float
    lift: float
    rest: float      # m a frame
    fast: float      # m/s
    rest_v: float    # m/s
    reach: int
    hold: int
    land: int
    up: dict         # "heel"/"toe": how far above its level the point has clearly lifted off

    @classmethod
    def of(cls, sig: Signals, params: Params) -> "_Reading":
        fps, scale = sig.fps, sig.scaled.size
        lift, rest_v = params.lift * scale, params.rest_speed * np.sqrt(scale)
        hold = max(2, int(round(LEVEL_HOLD_S * fps)))
        return cls(params.arrive * scale, lift, rest_v / fps, params.fast_speed * np.sqrt(scale), rest_v,
                   max(1, int(round(STRIKE_REACH_S * fps))), hold, max(hold, int(round(LANDING_S * fps))),
                   {"heel": sig.scaled.heel_height, "toe": BALL_UP_LIFTS * lift})

    @property
    def tol(self):
        return self.arrive, self.lift, self.rest, self.fast, self.rest_v


class _Track:
    """One point of one foot over the clip: heights, vertical speeds, running maxima."""

    def __init__(self, sig: Signals, part: str, rd: _Reading):
        n = sig.height[part].size
        self.h, self.vy = sig.height[part], sig.vspeed.get(part)
        # it slides faster than a planted point of its kind: a ball doing so may have left; a
        # heel has not struck yet (it creeps forward as the foot rolls flat, so its height alone
        # says when it leaves)
        self.slides = _horizontal_speed(sig, part) > part_thresholds(sig.scaled, part)[1]
        self.moving = self.slides if part.endswith("_toe") else None
        # ... and at a heel strike, only while it is also faster than half the body: a landing
        # heel skids 1-2 cm in its first frames, already down (the labels of 07_01 on three
        # skeletons); a swinging foot, still in the air, moves at twice the body's speed or more
        body = sig.body_speed
        self.lands_sliding = self.slides if body is None else \
            self.slides & (_horizontal_speed(sig, part) >= LANDING_SKID * body)
        self.levels = {}
        self.rmax = _running(self.h, rd.hold, np.maximum) if n >= rd.hold else None
        self.rmin = _running(self.h, rd.hold, np.minimum) if n >= rd.hold else None

    def level(self, c0: int, c1: int, rd: _Reading, front: float = LEVEL_FRONT):
        key = (c0, c1, front)  # asked again for the same plant: cached
        if key not in self.levels:
            self.levels[key] = _level_at(self.h, c0, c1, rd.hold, self.rmax, front)
        return self.levels[key]


def _cores(mask: np.ndarray, windows, tr: _Track, rd: _Reading, fps: float) -> list:
    """Per window [a, b], the first and last frame of the point's coarse mask in it, or None
    (also for a short plant cut by the clip that ``_cut_plant_ok`` rejects)."""
    n = mask.size
    out = []
    for a, b in windows:
        idx = np.flatnonzero(mask[a:b + 1])
        out.append((a + int(idx[0]), a + int(idx[-1])) if idx.size else None)
    inner = [tr.level(c[0], c[1], rd)[0] for c in out if c is not None and c[0] > 0 and c[1] < n - 1]
    usual = float(np.median(inner)) if inner else None
    for k, c in enumerate(out):
        if c is not None and (c[0] == 0 or c[1] == n - 1) and c[1] - c[0] + 1 < fps * EDGE_LEVEL_S \
                and not _cut_plant_ok(tr.h, c[0], c[1], rd.hold, tr.rmax, tr.rmin, rd.lift, usual):
            out[k] = None
    return out


def _contact(sig, side, what, tr: _Track, rd: _Reading, lo, hi, c0, c1, tip: _Track, toe_strike=None,
             flat_start: bool = False) -> tuple:
    """One contact of a point whose coarse plant in this window runs from ``c0`` to ``c1``:
    (strike, off, toe off, held) -- off is heel off or ball off; toe off only for the toe (None
    where the clip cuts the event, or for the heel); held, the first frame the point holds
    still (a heel skids from its strike while faster than a planted heel: a skid, no hold).
    A heel that came down before the ball
    (``toe_strike``) carries the foot until the ball lands: its off is not before that
    frame unless it has clearly lifted off by then (the definition's order of events).
    ``flat_start``: the foot's heel is down at the clip's first frame too (a toe plant the clip
    cuts then shows its stance before the push-off: the toes' end is read, ``_toe_off``)."""
    level, kl = tr.level(c0, c1, rd)
    kl = max(kl, lo)
    s_lv, s_kl = tr.level(c0, min(c1, c0 + rd.land), rd, front=1.0)  # the level right after landing
    if what == "heel" and _hovers(sig, side, tr.h, s_lv, s_kl, level, c1, rd.lift):
        s_lv, s_kl = level, kl  # the heel struck where it came down to its step's level
    s = _strike(tr.h, tr.vy, s_lv, lo, max(s_kl, lo), rd.tol, c0, tr.lands_sliding if what == "heel" else None)
    held = s  # the heel skids from its strike until it is down and no faster than a planted heel
    if what == "heel" and s is not None and tr.slides[s]:
        stop = _first(~tr.slides[s:] & (tr.h[s:] <= s_lv + rd.lift))
        held = s + stop if stop >= 0 else tr.h.size
    early = _early_lift(tr, lo if s is None else s, kl, level, rd.up[what], rd.hold)
    # a heel pad pressed under the floor at the landing is no level to rise from: the heel's
    # off counts from its contact level (the floor, height 0) where its step's level lies
    # under it (_off_anchor)
    if early is None:
        heel = what == "heel"
        anchor = _off_anchor(tr.h, level, kl, hi, rd.up[what], rd.lift, clear=heel, moving=tr.moving,
                             rise_from=max(level, 0.0) if heel else None, slides=tr.slides if heel else None)
    else:  # it lifted off before the level it holds later: its contact ends there
        level, kl, up = early
        anchor = up if what == "heel" else _off_anchor(tr.h, level, kl, up, rd.up[what], rd.lift, clear=False)
    e = None if anchor is None else _lift_off(tr.h, level, kl, anchor, rd.rest)
    if what == "heel" and e is not None and toe_strike is not None and (s is None or s <= toe_strike):
        e = max(e, min(toe_strike, anchor - 1))
    if what == "heel" or e is None:
        return s, e, None, held
    tip_level = tip.level(c0, c1, rd)[0]  # the tip's level over the ball's plant
    return s, e, _toe_off(sig, side, e, hi, tip_level, rd.up[what], rd.tol, toes=c0 > 0 or flat_start), held


def _hovers(sig, side: str, h, s_lv: float, s_kl: int, level: float, c1: int, lift: float) -> bool:
    """Whether a heel whose level right after landing (``s_lv``, from ``s_kl``) lies more than
    HOVER_LIFTS ``lift`` above its step's ``level`` is off the floor there: up to the frame it
    comes within ``lift`` of that level, it is higher than the ball (each over its own floor):
    the foot stands on its forefoot or is held nearly flat above the floor (135_06's kata, a
    landing on the toes: 01_01, 137_04).  A heel lower than the ball is the heel landing first
    with the toes up: it rolls down its rounded back as the foot comes flat, in contact
    (the HDM05 sneak's heel, 2 cm over 75 frames)."""
    if s_lv <= level + HOVER_LIFTS * lift:
        return False
    down = _first(h[s_kl:c1 + 1] <= level + lift)
    if down <= 0:
        return False
    ball = sig.height[f"{side}_toe"][s_kl:s_kl + down]
    return bool(np.median(h[s_kl:s_kl + down] - ball) > 0.0)


def _early_lift(tr: "_Track", a: int, kl: int, level: float, up: float, hold: int):
    """A point that lifts clearly off after its strike ``a`` and comes down again before the
    frame ``kl`` where it holds its step's ``level`` (131_04's heel: down at 460-500, 4 cm up
    at 505-570, down from 575, at its level at 592): (the level it held since the strike, the
    frame that level starts, the first frame it is more than ``up`` above both that level and
    the step's), or None.  Coming back up from an undershoot below the step's level, or
    settling down onto it, is no lift."""
    if tr.rmax is None or kl - hold < a:
        return None
    low = np.minimum.accumulate(tr.rmax[a:kl - hold + 1])  # the lowest level held since the strike
    seg = tr.h[a + hold:kl + 1]
    f = _first(seg > np.maximum(low, level) + up)
    if f < 0:
        return None
    i = a + int(np.argmin(tr.rmax[a:a + f + 1]))
    return float(tr.rmax[i]), i, a + hold + f


def read_steps(masks: dict, sig: Signals, params: Params = DEFAULT_PARAMS) -> tuple[dict, dict]:
    """The bounds by the gait definition (tests/data/labels/gait/README.md; docs/footplants.md).

    The coarse marks of each foot's heel and ball, joined, give its stance windows; in each,
    against the step's own level of each point (``_step_level``): heel strike and toe strike
    (``_strike``: the point's fast descent ends at its level), heel off (the onset of the
    heel's steady rise that ends clearly up; a creep that stops is not one), ball off (the
    onset of the ball's rise off its level for good) and toe off (``_toe_off``: the end of
    the pivot on the toe tip).  A point that lifts clearly off and comes down again inside a
    window (a tap) has another contact there.  Returns (masks: ``*_heel`` = [heel strike, heel
    off], ``*_toe`` = [toe strike, toe off]; {side: [step dicts]}).  Loops over the steps."""
    n = masks[FOOT_PARTS[0]].size
    out = {p: np.zeros(n, dtype=bool) for p in PLANT_PARTS}
    steps = {"left": [], "right": []}
    if n == 0 or not sig.points:
        return out, steps
    rd = _Reading.of(sig, params)
    for side in ("left", "right"):
        win = mask_to_intervals(masks[f"{side}_heel"] | masks[f"{side}_toe"])
        tracks = {w: _Track(sig, f"{side}_{w}", rd) for w in ("heel", "toe", "tip")}
        cores = {w: _cores(masks[f"{side}_{w}"], win, tracks[w], rd, sig.fps) for w in ("heel", "toe")}
        for k, (a, b) in enumerate(win):
            lo = max(win[k - 1][1] + 1 if k else 0, a - rd.reach)
            hi = win[k + 1][0] - 1 if k + 1 < len(win) else n - 1
            found = []
            flat = cores["heel"][k] is not None and cores["heel"][k][0] == 0  # the foot flat at the clip's start
            for what in ("toe", "heel"):  # the toe first: the heel's off waits for the toe strike
                mask, c = masks[f"{side}_{what}"], cores[what][k]
                start = lo
                ts = next((f[1] for f in found if f[0] == "toe"), None)
                while c is not None:
                    s, e, to, held = _contact(sig, side, what, tracks[what], rd, start, hi, c[0], c[1],
                                              tracks["tip"], ts if what == "heel" else None, flat)
                    ts = None  # only the first heel contact waits for the toe strike
                    if what == "toe" and to is not None:
                        to = _drag(sig, side, rd, to, hi, out[f"{side}_drag"])
                    last = to if what == "toe" else e
                    end = n - 1 if last is None else last
                    if what == "heel" and s is not None and held > s:
                        out[f"{side}_skid"][s:min(held, end + 1)] = True  # the landing's skid
                    out[f"{side}_{what}"][0 if s is None else s:end + 1] = True
                    found.append((what, s, e, to))
                    start, c = end + 1, _next_core(mask, tracks[what], rd, what, end, c)
            steps[side] += _steps_of(found)
    return out, steps


def _drag(sig, side: str, rd: _Reading, to: int, hi: int, drag: np.ndarray) -> int | None:
    """The toe off of a contact whose toes leave at ``to`` by the toe-off readings, carried on
    over a drag (its frames set in ``drag``): from the next frame, while the ball stays within
    ``lift`` of its level (or under it) and slides slower than the body moves -- a swinging
    foot overtakes the body, a foot on the floor does not -- up to ``hi``.  None where the
    drag reaches the clip's last frame (the clip cuts it)."""
    n, body = drag.size, sig.body_speed
    if body is None or to + 1 > hi:
        return to
    a = to + 1
    on = (sig.height[f"{side}_toe"][a:hi + 1] <= rd.lift) & (_horizontal_speed(sig, f"{side}_toe")[a:hi + 1] < body[a:hi + 1])
    k = _first(~on)
    if a + k == n - 1:  # off at the clip's last frame only: one frame is no end seen, the clip cuts it
        k = -1
    end = hi if k < 0 else a + k - 1
    drag[a:end + 1] = True
    return None if end == n - 1 else end


def _next_core(mask, tr: _Track, rd: _Reading, what: str, end: int, core):
    """The coarse plant left in the window after a contact that ended at ``end``: from the
    first coarse frame at its level, and no longer sliding, after the point has clearly
    lifted off (``rd.up``) or slid (a tap), else None."""
    c0, c1 = core
    if end + 2 > c1:
        return None
    level = tr.level(c0, c1, rd)[0]
    gone = tr.h[end + 1:c1 + 1] > level + rd.up[what]
    up = np.flatnonzero(gone if tr.moving is None else gone | tr.moving[end + 1:c1 + 1])
    if not up.size:
        return None
    f = end + 1 + int(up[0])
    down = mask[f:c1 + 1] & (tr.h[f:c1 + 1] <= level + rd.lift)
    if tr.moving is not None:  # a point still sliding has not planted again
        down &= ~tr.moving[f:c1 + 1]
    more = np.flatnonzero(down)
    return (f + int(more[0]), c1) if more.size else None


def _steps_of(found) -> list[dict]:
    """Step dicts from the contacts read in one window: the first heel and toe contacts make
    one step, any further contact (a tap) a step of its own."""
    empty = dict.fromkeys(("heel_strike", "toe_strike", "heel_off", "ball_off", "toe_off"))
    out = []
    heels = [f for f in found if f[0] == "heel"]
    toes = [f for f in found if f[0] == "toe"]
    for i in range(max(len(heels), len(toes))):
        st = dict(empty)
        if i < len(heels):
            st["heel_strike"], st["heel_off"] = heels[i][1], heels[i][2]
        if i < len(toes):
            st["toe_strike"], st["ball_off"], st["toe_off"] = toes[i][1], toes[i][2], toes[i][3]
        out.append(st)
    return out


def _refined(masks: dict, sig: Signals, params: Params) -> tuple[dict, dict]:
    """(masks, steps): the bounds read by the gait definition, or the coarse masks (no steps)."""
    return read_steps(masks, sig, params) if params.refine else (masks, {"left": [], "right": []})


def detect_threshold(motion, params: Params = DEFAULT_PARAMS, sig: Signals | None = None,
                     seeds: dict | None = None) -> dict:
    """{part: (F,) mask} of the threshold method (thesis 4.1.1), bounds read by read_steps."""
    return _threshold(motion, params, sig, seeds)[0]


def _threshold(motion, params, sig, seeds) -> tuple[dict, dict]:
    sig = signals(motion, params) if sig is None else sig
    if seeds:
        sig = _calibrate(sig, seeds, params)
    return _refined(_threshold_from_marks(_marks(sig), sig), sig, params)


CALIBRATION_FACTORS = (0.5, 0.63, 0.79, 1.0, 1.26, 1.59, 2.0)
CALIBRATION_GAIN = 1.0  # frames of mean bound error a calibration must win on the seeds


def _calibrate(sig: Signals, seeds: dict, params: Params = DEFAULT_PARAMS) -> Signals:
    """Adapt the thresholds to the user's seed intervals (the thesis' "predict the threshold
    from examples"): try height and speed factors from CALIBRATION_FACTORS on all four
    points' thresholds, detect the seeded points with them, and keep the pair whose result
    is closest to the seeds (fewest missed + extra intervals, then the smallest mean bound
    error, then the factors closest to 1), judged from half a second before the first seed
    to half a second after the last.  The seeded parts themselves are returned as
    given by :func:`detect_footplants`; the calibration only changes the other parts."""
    n = sig.height[FOOT_PARTS[0]].size
    seeded = {p: ivs for p, ivs in seeds.items() if p in sig.height and ivs}
    if not seeded or n == 0:
        return sig
    # judge only around the seeds: a user may seed the first steps of a long motion
    lo = max(0, min(s for ivs in seeded.values() for s, _ in ivs) - int(sig.fps // 2))
    hi = min(n - 1, max(e for ivs in seeded.values() for _, e in ivs) + int(sig.fps // 2))
    labels = {"frames": n, "segment": [lo, hi], **{p: seeded.get(p, []) for p in FOOT_PARTS}}
    sp0 = sig.scaled
    best = None
    assert 1.0 in CALIBRATION_FACTORS  # the defaults are always among the candidates
    for kh in CALIBRATION_FACTORS:
        for kv in CALIBRATION_FACTORS:
            sp = replace(sp0, height=sp0.height * kh, heel_height=sp0.heel_height * kh,
                         speed=sp0.speed * kv, heel_speed=sp0.heel_speed * kv)
            s2 = replace(sig, scaled=sp)
            marks = _marks(s2)
            masks = {p: window_cleanup(marks[p], sp, sig.positions_m(p)) if p in seeded else np.zeros(n, bool)
                     for p in FOOT_PARTS}
            masks = _refined(masks, s2, params)[0]  # scored as detect_footplants returns them
            det = {p: mask_to_intervals(masks[p]) if p in seeded else [] for p in FOOT_PARTS}
            r = compare(det, labels)
            key = (r["missed"] + r["extra"], round(r["mean"], 3), abs(np.log(kh)) + abs(np.log(kv)))
            if kh == 1.0 and kv == 1.0:
                default = (key, s2)
            if best is None or key < best[0]:
                best = (key, s2)
    # the thresholds change only when the seeds are clearly better matched (fewer missed or
    # extra intervals, or a frame closer on average): a fit to two seeded parts that is
    # barely better there is often worse on the others
    if best[0][0] < default[0][0] or best[0][1] < default[0][1] - CALIBRATION_GAIN:
        return best[1]
    return default[1]


# ------------------------------------------------------------------ knee method
def knee_angles(motion) -> dict:
    """{side: (F,) knee flexion in degrees}: the tibia's rx channel when it has one (its sign
    turned where the bone's axes make flexion negative: it must rise as the knee bends, as the
    angle between the thigh and shin bones does), else that angle."""
    skel = motion.skeleton
    legs = leg_joints(skel)
    fk = motion.fk()
    out = {}
    for side, lj in legs.items():
        shin = lj["shin"]
        j = skel.joints[shin]
        a = fk.positions[:, shin] - fk.starts[:, shin]
        b = fk.positions[:, j.parent] - fk.starts[:, j.parent]
        c = np.sum(a * b, axis=1) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-12)
        bend = np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
        if "rx" in j.dofs:
            rx = np.asarray(motion.channels[:, skel.channel_index(j.name, "rx")], dtype=np.float64)
            out[side] = rx if np.dot(rx - rx.mean(), bend - bend.mean()) >= 0 else -rx
        else:
            out[side] = bend
    return out


def gait_frequency(left: np.ndarray, right: np.ndarray, fps: float, fmin: float = 0.3, fmax: float = 3.0):
    """The gait (stride) frequency in Hz from the two knee curves, and how clear it is.

    One knee's flexion has two bumps per stride (loading response and swing), so its
    strongest harmonic is often the second.  The right knee is the left one half a stride
    later, so their difference keeps only the odd harmonics: its strongest component is the
    stride frequency.  Returns (f0, concentration): the share of the difference's non-DC
    energy within one bin of f0 (near 1 for a clean cyclic gait, small for anything else)."""
    d = np.asarray(left, float) - np.asarray(right, float)
    n = d.size
    if n < 16:
        raise KneeNotApplicable("the motion is too short for the knee method")
    t = np.arange(n)
    d = d - np.polyval(np.polyfit(t, d, 1), t)
    mag = np.abs(np.fft.rfft(d * np.hanning(n)))
    freqs = np.fft.rfftfreq(n, 1.0 / fps)
    band = (freqs >= max(fmin, 1.5 * fps / n)) & (freqs <= fmax)
    if not band.any():
        raise KneeNotApplicable(f"the motion is too short to hold two strides at {fmin} Hz")
    k0 = int(np.flatnonzero(band)[np.argmax(mag[band])])
    e = mag[1:] ** 2
    conc = float(np.sum(mag[max(1, k0 - 1):k0 + 2] ** 2) / e.sum()) if e.sum() > 0 else 0.0
    return float(freqs[k0]), conc


def fft_lowpass(x: np.ndarray, fps: float, f0: float, keep: float = 0.10, harmonics: int = 4) -> np.ndarray:
    """Low-pass a curve with the FFT: keep the components whose magnitude is at least ``keep``
    times the magnitude at the fundamental ``f0`` (Hz) and whose frequency is at most
    ``harmonics`` * f0; drop the others (the thesis' 10 % rule).  The linear trend is removed
    first and put back, so the periodic extension has no jump."""
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    t = np.arange(n)
    coef = np.polyfit(t, x, 1)
    trend = np.polyval(coef, t)
    spec = np.fft.rfft(x - trend)
    freqs = np.fft.rfftfreq(n, 1.0 / fps)
    mag = np.abs(spec)
    k0 = int(np.argmin(np.abs(freqs - f0)))
    ref = mag[max(1, k0 - 1):k0 + 2].max()
    keepm = (mag >= keep * ref) & (freqs <= harmonics * f0 + 1e-9)
    keepm[0] = True
    return np.fft.irfft(np.where(keepm, spec, 0), n) + trend


def _extrema(x: np.ndarray, size: int, kind: str) -> np.ndarray:
    """Frames that are the extremum of a centred moving window of ``size`` frames (the
    thesis' window test), one per plateau, not at the clip's ends."""
    f = filters.maximum_filter1d if kind == "max" else filters.minimum_filter1d
    ext = f(x, size)
    idx = np.flatnonzero(x == ext)
    if idx.size == 0:
        return idx
    idx = idx[np.concatenate(([True], np.diff(idx) > 1))]
    return idx[(idx > 0) & (idx < x.size - 1)]


def _swing_reach(fps: float, f0: float) -> int:
    """Frames around a filtered knee extremum where its raw one is looked for (a tenth of a
    stride); a swing whose minimum before lies this near the clip's start is cut by it."""
    return max(1, int(round(0.1 * fps / f0)))


def knee_swings(angle: np.ndarray, fps: float, f0: float, keep: float = 0.10):
    """Swing phases of one leg from its knee flexion.

    The curve is low-passed (``fft_lowpass``); maxima are frames that are the largest in a
    window of 0.9 stride (the swing flexion, not the smaller loading-response bump), minima
    the smallest in a window of 0.3 stride.  Each maximum is paired with the minimum before
    and after it.  A swing rises from the first and falls back to the second, so its size
    is the smaller of the two changes, measured on the unfiltered curve (lightly smoothed:
    the FFT turns a step -- a knee that bends and stays bent, settling into a crouch -- into
    a bump); at the clip's ends, where one side is cut, the other side alone.  A swing is
    significant when its size is at least half the mean size and at least 15 degrees, and its
    peak at least 3/4 of the median peak.
    Returns ([(min_before, peak, min_after), ...], filtered)."""
    filt = fft_lowpass(angle, fps, f0, keep)
    n = filt.size
    period = fps / f0
    raw = filters.gaussian_filter1d(np.asarray(angle, float), max(1.0, 0.03 * period))
    maxs = _extrema(filt, max(3, int(round(0.9 * period))), "max")
    mins = _extrema(filt, max(3, int(round(0.3 * period))), "min")
    r = _swing_reach(fps, f0)  # the raw extremum near the filtered one
    cand = []
    for pk in maxs:
        before, after = mins[mins < pk], mins[mins > pk]
        lo_b = int(before[-1]) if before.size else int(np.argmin(filt[:pk + 1]))
        lo_a = int(after[0]) if after.size else pk + int(np.argmin(filt[pk:]))
        top = raw[max(0, pk - r):pk + r + 1].max()
        up = top - raw[max(0, lo_b - r):lo_b + r + 1].min()
        down = top - raw[max(0, lo_a - r):lo_a + r + 1].min()
        cut_b, cut_a = not before.size and lo_b <= r, not after.size and lo_a >= n - 1 - r
        size = up if cut_a and not cut_b else down if cut_b and not cut_a else min(up, down)
        cand.append((lo_b, int(pk), lo_a, float(size), float(top)))
    if not cand:
        return [], filt
    mean_size = float(np.mean([c[3] for c in cand]))
    # a swing is the stride's largest flexion: a peak far below the others' (the loading
    # response of a stance cut by the clip's start, 02_01: 37 degrees against swings of 60)
    # is not one
    top_ref = float(np.median([c[4] for c in cand]))
    return [c[:3] for c in cand if c[3] >= max(0.5 * mean_size, 15.0) and c[4] >= 0.75 * top_ref], filt


def knee_air(angle: np.ndarray, fps: float, f0: float, keep: float = 0.10, level: float = 0.5):
    """(F,) bool: the frames where the knee says the foot is in the air -- around each
    significant swing peak, while the low-passed flexion is above ``level`` of the way from
    the neighbouring minima to the peak (not for a swing the clip's start cuts).  Also
    returns the number of swings."""
    swings, filt = knee_swings(angle, fps, f0, keep)
    air = np.zeros(filt.size, dtype=bool)
    cut = _swing_reach(fps, f0)  # (a swing cut by the clip's start, as knee_swings reads it)
    for a, pk, b in swings:
        if a <= cut:
            # a swing the clip's start cuts says nothing of the foot: 49_04's run from standing
            # lands its right toes at 19 with the knee still bent 75 degrees (the peak 81, at 10),
            # which by the rule below is "in the air" to 38; the height and speed marks decide
            continue
        up = filt[a] + level * (filt[pk] - filt[a])
        down = filt[b] + level * (filt[pk] - filt[b])
        i0 = a + int(np.argmax(filt[a:pk + 1] >= up))
        i1 = pk + int(np.argmax(filt[pk:b + 1] <= down))
        if filt[b] > down or i1 <= pk:  # the curve never comes back down: to the clip's end
            i1 = b
        air[i0:i1 + 1] = True
    return air, len(swings)


def detect_knee(motion, params: Params = DEFAULT_PARAMS, sig: Signals | None = None,
                seeds: dict | None = None, min_concentration: float = 0.25) -> dict:
    """Knee-angle method (thesis 4.1.2).  Raises KneeNotApplicable for non-cyclic motions.

    The stride frequency comes from the two knees (``gait_frequency``); when it is not clear
    (concentration under ``min_concentration``) or a knee shows fewer than two swings, the
    method does not apply.  Each knee's swings (``knee_air``) mark the frames its foot cannot
    be planted; the stance windows are the rest, and inside them the plant bounds come from
    the height/speed marks.  So, unlike the threshold method alone, a foot near the floor in
    mid-swing (a scuff, a shuffle) is never taken for a plant."""
    return _knee(motion, params, sig, seeds, min_concentration)[0]


def _knee(motion, params, sig, seeds, min_concentration=0.25) -> tuple[dict, dict]:
    sig = signals(motion, params) if sig is None else sig
    if seeds:
        sig = _calibrate(sig, seeds, params)
    angles = knee_angles(motion)
    f0, conc = gait_frequency(angles["left"], angles["right"], motion.fps)
    if conc < min_concentration:
        raise KneeNotApplicable(f"no clear stride frequency (the strongest, {f0:.2f} Hz, holds only "
                                f"{100 * conc:.0f} % of the knees' energy): not a cyclic gait")
    marks = _marks(sig)
    out = {}
    for side in ("left", "right"):
        air, nsw = knee_air(angles[side], motion.fps, f0, params.fft_keep)
        if nsw < 2:
            raise KneeNotApplicable(f"fewer than two swings of the {side} knee: not a cyclic gait")
        for what in ("heel", "toe"):
            p = f"{side}_{what}"
            out[p] = window_cleanup(marks[p] & ~air, sig.scaled, sig.positions_m(p))
    return _refined(out, sig, params)


# ------------------------------------------------------------------ entry points
def detect_footplants(motion, method: str = "auto", seeds: dict | None = None,
                      params: Params = DEFAULT_PARAMS) -> dict:
    """Detect the heel and toe plant intervals of a motion.

    Returns ``{"left_heel": [[s, e], ...], "left_toe": ..., "right_heel": ..., "right_toe":
    ..., "left_drag", "right_drag": the toe intervals' frames where the forefoot drags, "left_skid",
    "right_skid": the heel intervals' frames where the heel skids as it lands (contact, no hold:
    ``holds``), "method": the method actually used, "frames": F, "steps": {side: [{"heel_strike",
    "toe_strike", "heel_off", "ball_off", "toe_off"}, ...]} (the detector's reading, frames or
    None), "contact": {side: [[s, e, point], ...]}}`` (``contact_runs``): 0-based inclusive
    intervals.  ``seeds`` ({part: intervals}) are user overrides: they are returned as given
    for their parts (and in the contact) and calibrate the thresholds used for the other parts.
    """
    if method not in METHODS:
        raise ValueError(f"unknown foot-plant method {method!r} (expected one of {', '.join(METHODS)})")
    seeds = {p: [[int(s), int(e)] for s, e in ivs] for p, ivs in (seeds or {}).items() if p in FOOT_PARTS}
    n = motion.n_frames
    head, tail = frozen_ends(motion.channels)
    if (head or tail) and n - head - tail >= _Scaled.edge_min:
        # copies of a pose at an end: read where it moves, the edge's plants held over them (a
        # clip that hardly moves is read whole: a plant needs edge_min frames to be read)
        return _on_frames(motion, head, n - 1 - tail, method, seeds, params, held=True)
    a, b = motion_frames(motion)
    if (a, b) != (0, n - 1):  # a pose that is no part of the motion at an end
        return _on_frames(motion, a, b, method, seeds, params, held=False)
    used = method
    steps = {"left": [], "right": []}
    if n == 0:
        masks = {p: np.zeros(0, dtype=bool) for p in PLANT_PARTS}
        used = "threshold" if method == "auto" else method
    else:
        sig = signals(motion, params)
        if method == "knee":
            masks, steps = _knee(motion, params, sig, seeds)
        else:
            masks, steps = _threshold(motion, params, sig, seeds)
            used = "threshold"
    out = {p: mask_to_intervals(masks[p]) if p in masks else [] for p in PLANT_PARTS}
    for p, ivs in seeds.items():
        out[p] = sorted(ivs)
    out.update(drags_within(out))
    out["method"] = used
    out["frames"] = int(n)
    out["steps"] = steps
    out["contact"] = contact_runs(out, steps, n)
    return out


EDGE_JUMP_M = 0.05  # a clip's end frame whose joints jump this far (median) from the next is another pose ...
EDGE_JUMP_RATIO = 5.0  # ... and this many times further than the next frame's joints move


def motion_frames(motion) -> tuple[int, int]:
    """(first, last) frame of the motion proper: without an end frame that is another pose --
    its joints jump (median over the joints) more than ``EDGE_JUMP_M`` from its neighbour and
    ``EDGE_JUMP_RATIO`` times more than the neighbour's joints move on (the T-pose the cgspeed
    BVH conversions of CMU put before the motion jumps 15-43 cm; a capture's frames move
    0-3 cm, a run's too)."""
    n = motion.n_frames
    if n < 4:
        return 0, n - 1
    p = motion.fk().positions
    mpu = motion.skeleton.metres_per_unit

    def jump(i, j):
        return float(np.median(np.linalg.norm(p[i] - p[j], axis=1))) * mpu

    def other(i, j, k):  # frame i another pose than j, which moves on to k
        return jump(i, j) > max(EDGE_JUMP_M, EDGE_JUMP_RATIO * jump(j, k))

    return (1 if other(0, 1, 2) else 0), (n - 2 if other(n - 1, n - 2, n - 3) else n - 1)


def frozen_ends(channels: np.ndarray) -> tuple[int, int]:
    """(head, tail): how many frames at the clip's start repeat the next one exactly, and at
    its end the one before (a recording padded with copies of a pose: 49_04's last six
    frames; a capture never repeats every channel bit for bit).  (0, 0) for a clip that is one
    pose throughout."""
    same = np.all(channels[1:] == channels[:-1], axis=1)
    if same.size == 0:
        return 0, 0
    return int(np.argmin(same)), int(np.argmin(same[::-1]))  # (0, 0) when all are the same


def _on_frames(motion, a: int, b: int, method: str, seeds: dict, params: Params, held: bool) -> dict:
    """The detection on the frames [a, b] of ``motion`` as frames of the whole clip; ``held``:
    the frames outside are copies of the poses at a and b, so a plant at that edge holds over
    them (else they are another pose, unplanted)."""
    inner = motion.with_channels(np.ascontiguousarray(motion.channels[a:b + 1]))
    cut = {p: clip_intervals([[s - a, e - a] for s, e in ivs], b - a + 1) for p, ivs in seeds.items()}
    return _shifted(detect_footplants(inner, method, cut, params), a, motion.n_frames, seeds, held)


def drags_within(plants: dict) -> dict:
    """{side_drag: intervals, side_skid: intervals}: each foot's drags kept where its toe
    intervals, its skids where its heel intervals still cover them, a skid only from its heel
    interval's first frame (the strike: a lane the user starts earlier is held from there on)
    -- the user's lane may have moved or dropped some; the rest stay drags and skids, not holds."""
    out = {}
    for lane, unheld in UNHELD_OF.items():
        ivs = plants.get(lane) or []
        kept = intersect_intervals(plants.get(unheld) or [], ivs)
        starts = {int(s) for s, _ in ivs}
        out[unheld] = kept if unheld in DRAG_PARTS else [iv for iv in kept if iv[0] in starts]
    return out


def _shifted(r: dict, a: int, n: int, seeds: dict, held: bool = False) -> dict:
    """A detection on frames [a, a + r["frames"]) as frames of the whole clip of ``n`` frames
    (the user's ``seeds`` as given, sorted, as ``detect_footplants`` returns them); ``held``:
    the intervals at those frames' edges go on to the clip's."""
    def at(f):
        return None if f is None else int(f) + a
    last = r["frames"] - 1

    def shift(s, e):
        return [0 if held and s == 0 else s + a, n - 1 if held and e == last else e + a]
    out = {p: sorted(seeds[p]) if p in seeds else [shift(s, e) for s, e in r[p]] for p in PLANT_PARTS}
    out.update(drags_within(out))  # (a drag held on over the copies, beyond a user's lane, is cut)
    out["method"], out["frames"] = r["method"], int(n)
    out["steps"] = {side: [{k: at(v) for k, v in st.items()} for st in sts] for side, sts in r["steps"].items()}
    out["contact"] = contact_runs(out, out["steps"], n)
    return out


class ToePivot(NamedTuple):
    """The points that can hold the forefoot in a toe interval (frames; :func:`toe_pivots`)."""
    ball_off: int   # the ball's last frame down: the onset of its rise off its level for good
    last_ball: int  # the ball's last frame not clearly up (>= ball_off)
    tip_down: int   # the toe tip's last frame down (>= ball_off)
    tip_end: int    # the toe tip's last frame not clearly up (>= tip_down)


def toe_pivots(ball_y: np.ndarray, tip_y: np.ndarray, intervals, skel, fps: float,
               params: Params = DEFAULT_PARAMS, ball_offs=None) -> list[ToePivot]:
    """Per toe interval [s, e] (inclusive, inside the clip), from the heights (file units) of
    the ball and the toe tip over the clip, which of the forefoot's points can hold in it --
    what a clean-up pins and measures (editing/footskate.py):

    * ball off: the onset of the ball's steady rise (every frame up by more than the
      detector's ``rest_speed``) from its last frame at its step level (``_step_level`` over
      the interval; within ``arrive``) to more than ``lift`` above it, not before its last
      frame at or under the level; ``e`` when it does not rise off.  The detector's reading
      of the event, read again here so that any interval (the user's, an edited motion's)
      has one.
    * last ball: the last frame before the ball's final stretch clearly up (more than
      BALL_UP_LIFTS ``lift`` above its level, the detector's "clearly up"): up to it either
      the ball or the toe tip may be what holds (a ball a few mm up, the foot about to pivot,
      or just lifted, the foot pivoting on the tip).
    * tip down, tip end: the toe tip's last frames before its final stretch more than
      ``lift``, and clearly up, above the lower of its own step level and the ball's (it must
      be down where it rests and not above the floor under the forefoot); between them it is
      leaving.  A tip that has risen for good is not holding (an interval that runs on past
      toe off, a coarse one; a dancer's foot coming down from the toe tip onto the heel; a
      foot pitched toes-up on its heel, its tip above the ball); one that rises a little while
      the toes bend and comes back down still is.

    Read from the heights alone, so a clean-up that keeps the heights of the points it pins
    reads the same, up to the points' last frames that are a few mm up; those are only
    points that may hold.  ``ball_offs`` (frames, the detector's own reading carried to these
    frames: ``store.evaluate``): an interval holding some (its last frame among them: no
    hand-over, the ball holds to its end) has the last of them as its ball off (the contact the
    detector reports is the one pinned), the other frames at least it."""
    hold = max(2, int(round(LEVEL_HOLD_S * fps)))
    size = skel.size() * skel.metres_per_unit / REFERENCE_HEIGHT_M
    lift = params.lift * size / skel.metres_per_unit
    arrive = params.arrive * size / skel.metres_per_unit
    rest = params.rest_speed * np.sqrt(size) / fps / skel.metres_per_unit
    up = BALL_UP_LIFTS * lift
    out = []
    for s, e in intervals:
        h = ball_y[s:e + 1]
        level = _step_level(h, 0, h.size - 1, hold)
        at = max(0, _last(h <= level + arrive))  # its last frame at the level
        up_at = _first(h[at:] > level + lift)  # ... and its first frame up after it
        b = h.size - 1
        if up_at >= 0:
            start = at + up_at
            b = max(_rise_onset(h, 0, start, rest), _last(h[:start] <= level))
        ht = tip_y[s:e + 1]
        floor = min(level, _step_level(ht, 0, ht.size - 1, hold))
        down = max(b, _last(ht <= floor + lift))
        piv = ToePivot(s + b, s + max(b, _last(h <= level + up)), s + down, s + max(down, _last(ht <= floor + up)))
        given = [int(f) for f in (ball_offs or ()) if s <= f <= e]  # (e: the ball holds to the end)
        out.append(piv if not given else _at_ball_off(piv, max(given)))
    return out


def _at_ball_off(piv: ToePivot, b: int) -> ToePivot:
    """``piv`` with its ball off at ``b``, its later frames not before it."""
    tip_down = max(piv.tip_down, b)
    return ToePivot(b, max(piv.last_ball, b), tip_down, max(piv.tip_end, tip_down))


CONTACT_POINTS = ("heel", "flat", "ball", "tip", "drag", "skid")  # heel; heel and ball; ball; the toe tip; none: forefoot sliding, heel skidding


def contact_runs(plants: dict, steps: dict, n_frames: int) -> dict:
    """{side: [[s, e, point], ...]}: which point of each foot holds still at each planted
    frame -- "heel" (the heel held, the forefoot not: its toe interval's off, or in a drag),
    "flat" (heel and forefoot held: the foot held at both -- after the ball off too, where the
    clean-up keeps the ball's place with the heel), "ball" (the forefoot held alone, up to the
    step's ball off) or "tip" (after the ball off, the heel not held: the pivot on the toe tip)
    or, in contact with nothing held, "drag" (the forefoot sliding: the foot's ``*_drag``
    intervals) or "skid" (the heel skidding as it lands: its ``*_skid`` ones).  ``steps`` give the ball
    offs (the detector's); a toe interval holding none (the user's) counts as the ball
    throughout."""
    n = int(n_frames)
    out = {}
    for side in ("left", "right"):
        heel = intervals_to_mask(plants.get(f"{side}_heel", []), n)
        toe = intervals_to_mask(plants.get(f"{side}_toe", []), n)
        heel_held = heel & ~intervals_to_mask(plants.get(f"{side}_skid", []), n)
        toe_held = toe & ~intervals_to_mask(plants.get(f"{side}_drag", []), n)
        tip = np.zeros(n, bool)
        offs = [st["ball_off"] for st in steps.get(side, []) if st.get("ball_off") is not None]
        # per held part of a toe interval (its drags split it), as the clean-up pins it
        for s, e in subtract_intervals(plants.get(f"{side}_toe", []), plants.get(f"{side}_drag", [])):
            inside = [b for b in offs if s <= b < e]
            if inside:
                tip[max(inside) + 1:e + 1] = True
        # heel and forefoot held hold the foot at both, before the ball off or after it
        # (CONTACT_POINTS' index + 1)
        code = np.select([heel_held & toe_held, heel_held, toe_held & tip, toe_held, toe, heel], [2, 1, 4, 3, 5, 6], 0)
        runs = []
        if n:
            edges = np.flatnonzero(np.diff(code)) + 1
            for a, b in zip(np.concatenate(([0], edges)), np.concatenate((edges, [n]))):
                if code[a]:
                    runs.append([int(a), int(b) - 1, CONTACT_POINTS[code[a] - 1]])
        out[side] = runs
    return out


def holds(plants: dict) -> dict:
    """The four interval lists a clean-up pins: ``plants``' own without the frames where that
    point holds still nowhere -- each foot's toe intervals without its ``*_drag`` frames (the
    forefoot slides), its heel intervals without its ``*_skid`` ones (the heel skids as it
    lands)."""
    out = {p: [list(iv) for iv in plants.get(p, [])] for p in FOOT_PARTS}
    for lane, unheld in UNHELD_OF.items():
        if plants.get(unheld):
            out[lane] = subtract_intervals(out[lane], plants[unheld])
    return out


def stances(footplants: dict) -> dict:
    """{"left": [[s, e], ...], "right": [...]}: heel and toe intervals merged per foot
    (overlapping or touching intervals join)."""
    out = {}
    for side in ("left", "right"):
        ivs = sorted([list(map(int, iv)) for p in (f"{side}_heel", f"{side}_toe")
                      for iv in footplants.get(p, [])])
        merged: list[list[int]] = []
        for s, e in ivs:
            if merged and s <= merged[-1][1] + 1:
                merged[-1][1] = max(merged[-1][1], e)
            else:
                merged.append([s, e])
        out[side] = merged
    return out


def format_table(fp: dict, name: str = "", user_parts=()) -> str:
    """Plain text like the thesis tables: one row per part with its intervals (``user_parts``
    are marked "(user)": set by the user, not detected)."""
    lines = []
    head = f"{name}: " if name else ""
    set_ = thresholds_text((fp.get("thresholds") or {}).items())
    lines.append(f"{head}{fp.get('frames', 0)} frames, method {fp.get('method', '?')}" + (f" ({set_})" if set_ else ""))
    w = max(len(p) for p in FOOT_PARTS)
    for p in FOOT_PARTS:
        ivs = fp.get(p, [])
        tail = "  (user)" if p in user_parts else ""
        lines.append(f"{p:<{w}}  " + (" ".join(f"{s}-{e}" for s, e in ivs) if ivs else "-") + tail)
    for parts, what in ((DRAG_PARTS, "the forefoot slides"), (SKID_PARTS, "the heel skids as it lands")):
        for p in parts:  # contact, not held, where there are any (or the user set them)
            if fp.get(p) or p in user_parts:
                ivs = " ".join(f"{s}-{e}" for s, e in fp.get(p) or []) or "-"
                lines.append(f"{p:<{w}}  {ivs}  ({what}: not held)" + ("  (user)" if p in user_parts else ""))
    return "\n".join(lines)


# ------------------------------------------------------------------ evaluation
def compare(detected: dict, labels: dict, segment=None) -> dict:
    """Compare detected intervals with hand labels, per part and overall.

    Intervals are clipped to ``segment`` ([a, b], default the whole labelled range); a label
    and a detection match when they overlap (one-to-one, largest overlap first).  Bound
    errors are |start difference| and |end difference| in frames, leaving out bounds that
    lie on a segment cut (where the clip was cut, not where the foot moved) unless it is
    also the clip's own end.  Returns {"mean", "max", "missed", "extra", "bounds",
    "parts": {part: {...}}}."""
    n = int(labels.get("frames", detected.get("frames", 0)))
    a, b = segment if segment is not None else labels.get("segment", [0, n - 1])
    cut_lo, cut_hi = a > 0, b < n - 1

    def clip(ivs):
        return [[max(int(s), a), min(int(e), b)] for s, e in ivs if e >= a and s <= b]

    errs_all, parts = [], {}
    missed = extra = 0
    for p in FOOT_PARTS:
        L, D = clip(labels.get(p, [])), clip(detected.get(p, []))
        pairs = []
        for i, (ls, le) in enumerate(L):
            for j, (ds, de) in enumerate(D):
                ov = min(le, de) - max(ls, ds) + 1
                if ov > 0:
                    pairs.append((ov, i, j))
        pairs.sort(reverse=True)
        used_l, used_d, match = set(), set(), []
        for ov, i, j in pairs:
            if i not in used_l and j not in used_d:
                used_l.add(i); used_d.add(j); match.append((i, j))
        errs = []
        for i, j in match:
            (ls, le), (ds, de) = L[i], D[j]
            if not (cut_lo and ls == a):
                errs.append(abs(ls - ds))
            if not (cut_hi and le == b):
                errs.append(abs(le - de))
        m, x = len(L) - len(used_l), len(D) - len(used_d)
        missed += m; extra += x
        errs_all += errs
        parts[p] = {"mean": float(np.mean(errs)) if errs else 0.0, "max": int(max(errs)) if errs else 0,
                    "missed": m, "extra": x}
    return {"mean": float(np.mean(errs_all)) if errs_all else 0.0, "max": int(max(errs_all)) if errs_all else 0,
            "missed": missed, "extra": extra, "bounds": len(errs_all), "parts": parts}
