"""Motion path editing (Gleicher, "Motion Path Editing", I3D 2001; thesis section 4.3).

The root's ground trajectory (x, z; y is up) is fitted with a least-squares cubic B-spline
over the frame parameter ``u`` (0 .. F-1, clamped uniform knots).  Its coefficients are the
control points the user drags: a cubic B-spline is local (moving one control point bends at
most four knot spans) and stays well conditioned however long the motion is, unlike the one
high-degree Bezier curve of the thesis.  The density is settable (control points per second).

The motion is represented relative to the path: per frame ``f`` the path point ``p0(f)``,
its tangent heading ``theta0(f)`` (radians about +y, 0 = +z, ``atan2(dx, dz)``), and the
root's residual offset ``r(f) = Ry(-theta0) (root_xz - p0)`` and residual yaw
``yaw - theta0`` in the path's moving frame.  When the control points move, the root is
rebuilt on the new path at the matching arc length:

    u1(f)      = S1^-1( S0(f) * L1 / L0 )             (arc-length parametrisation)
    root_xz'   = p1(u1) + Ry(dtheta) (root_xz - p0)    dtheta = theta1(u1) - theta0(f)
    G_root'    = Ry(dtheta) G_root                     (about the vertical only: pitch, roll kept)

``mode="duration"`` keeps the number of frames (strides stretch or shrink with the path);
``mode="speed"`` keeps the speed along the path: the motion is resampled in time by the
factor L1 / L0 (a longer path takes longer; rotations are interpolated as quaternions).
With unchanged control points both give the input motion back (to rounding).

Where the path hardly moves (a dance in place) the tangent heading is noise; the heading
change is computed as ``angle(P1' conj(P0') + eps^2)`` with ``eps`` = 0.1 m/s, which is the
plain angle between the tangents for any walk or run and tends to "no turn" where both
tangents are near zero.

Turning with the path only makes sense when the path's tangent is the motion's direction of
travel.  A dance that wanders about (CMU 05_10) has a path whose tangent swings round while
the dancer faces elsewhere; bent, its heading change unwound by 460 degrees and the dancer
spun.  ``turn="auto"`` (the default) measures how well the root's facing keeps to the
tangent: the speed-weighted mean resultant length ``R`` of the residual yaw (1 for any walk,
run, backwards walk or side-step, whatever the constant angle; 0.3 for 05_10) and applies the
heading change times ``smoothstep((R - 0.6) / 0.25)``: walks and runs (R >= 0.93 on the
shared CMU files, a drunk walk 0.83) follow the path, a motion whose facing ignores its path
is only carried along it (``turn="carry"`` forces that, ``turn="follow"`` the full turn).

Everything is vectorised over frames.  Units: file units (the caller converts to metres
with ``skeleton.metres_per_unit``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.cache import memo
from ..core.kinematics import channels_from_local_rotations, local_rotations
from ..core.rotations import (euler_matrices, ground_heading, hemisphere_align, matrices_to_quats,
                              quats_to_matrices, rotate_ground, yaw_matrices)

MODES = ("duration", "speed")
TURNS = ("auto", "follow", "carry")
FOLLOW_R = (0.6, 0.85)    # turn="auto": no turn at R <= 0.6, the full turn at R >= 0.85
MIN_TURN_DPS = 180.0      # an edit may always turn the root this fast (degrees per second)
TURN_SMOOTH_S = 0.25      # partial turns: the heading change averaged over this (gaussian sigma, s)
DEFAULT_PER_SECOND = 1.5  # control points per second of motion (thesis: 5 per 400 frames = 1.5/s)
HEADING_EPS_MPS = 0.1     # speed (m/s) under which a tangent stops defining a heading change
MAX_TIME_SCALE = 4.0      # "speed" mode: the duration changes at most by this factor


class PathError(ValueError):
    pass


# --------------------------------------------------------------------------- the curve
@dataclass(frozen=True)
class PathCurve:
    """A clamped cubic B-spline ground path (x, z) over the frame parameter u in [0, F-1]."""
    knots: np.ndarray  # full knot vector (n + 4,)
    ctrl: np.ndarray   # (n, 2) control points (x, z), file units
    degree: int = 3

    def __post_init__(self):
        k = np.array(self.knots, dtype=np.float64)
        c = np.array(self.ctrl, dtype=np.float64).reshape(-1, 2)
        k.setflags(write=False)
        c.setflags(write=False)
        object.__setattr__(self, "knots", k)
        object.__setattr__(self, "ctrl", c)
        if len(k) != len(c) + self.degree + 1:
            raise PathError(f"{len(c)} control points need {len(c) + self.degree + 1} knots, got {len(k)}")

    def __deepcopy__(self, memo):  # immutable: snapshots share it
        return self

    @property
    def n_ctrl(self) -> int:
        return len(self.ctrl)

    @property
    def u_max(self) -> float:
        return float(self.knots[-1])

    def spline(self):
        from scipy.interpolate import BSpline  # scipy loads on first use
        return BSpline(self.knots, self.ctrl, self.degree, extrapolate=False)

    def __call__(self, u, nu: int = 0) -> np.ndarray:
        from scipy.interpolate import BSpline
        u = np.clip(np.asarray(u, dtype=np.float64), self.knots[0], self.knots[-1])
        return BSpline(self.knots, self.ctrl, self.degree, extrapolate=True)(u, nu)

    def with_ctrl(self, ctrl) -> "PathCurve":
        ctrl = np.asarray(ctrl, dtype=np.float64)
        if ctrl.shape != self.ctrl.shape:
            raise PathError(f"expected {self.ctrl.shape} control points, got {ctrl.shape}")
        if not np.all(np.isfinite(ctrl)):
            raise PathError("control points must be finite")
        return PathCurve(self.knots, ctrl, self.degree)

    def moved(self, index: int, xz) -> "PathCurve":
        if not -self.n_ctrl <= index < self.n_ctrl:
            raise PathError(f"control point {index} does not exist (0..{self.n_ctrl - 1})")
        c = np.array(self.ctrl)
        c[index] = np.asarray(xz, dtype=np.float64)
        return self.with_ctrl(c)

    def control_frames(self) -> np.ndarray:
        """The frame parameter each control point mostly acts on (its Greville abscissa)."""
        k = self.degree
        return np.array([self.knots[i + 1:i + k + 1].mean() for i in range(self.n_ctrl)])

    def polyline(self, samples_per_span: int = 8) -> np.ndarray:
        """(N, 2) points along the curve for drawing."""
        n = max(2, (self.n_ctrl - self.degree) * samples_per_span + 1)
        return self(np.linspace(self.knots[0], self.knots[-1], n))

    def inserted(self, u: float) -> "PathCurve":
        """The same curve with one more control point (knot insertion at parameter u)."""
        from scipy.interpolate import insert
        lo, hi = self.knots[0], self.knots[-1]
        if not lo < u < hi:
            raise PathError(f"the new control point must lie inside the path (u in ({lo:g}, {hi:g}))")
        if np.min(np.abs(self.knots - u)) < 1e-6 * (hi - lo):
            raise PathError("a knot already lies there")
        t, c, k = insert(u, (self.knots, self.ctrl.T, self.degree))
        c = np.asarray(c).T[:len(t) - k - 1]
        return PathCurve(t, c, k)

    def removed(self, index: int) -> "PathCurve":
        """The curve with control point ``index`` removed (refit: one interior knot fewer)."""
        if self.n_ctrl <= self.degree + 1:
            raise PathError(f"a path keeps at least {self.degree + 1} control points")
        if not 0 <= index < self.n_ctrl:
            raise PathError(f"control point {index} does not exist (0..{self.n_ctrl - 1})")
        k = self.degree
        interior = list(self.knots[k + 1:-(k + 1)])
        # the interior knot nearest the control point's Greville abscissa goes
        g = self.control_frames()[index]
        drop = int(np.argmin(np.abs(np.array(interior) - g)))
        del interior[drop]
        t = np.concatenate([[self.knots[0]] * (k + 1), interior, [self.knots[-1]] * (k + 1)])
        u = np.linspace(self.knots[0], self.knots[-1], max(200, 20 * self.n_ctrl))
        from scipy.interpolate import make_lsq_spline
        sp = make_lsq_spline(u, self(u), t, k)
        return PathCurve(t, sp.c, k)


def n_control_points(n_frames: int, fps: float, per_second: float = DEFAULT_PER_SECOND) -> int:
    if not per_second > 0:
        raise PathError(f"the control-point density must be positive, got {per_second}")
    return int(max(4, min(n_frames // 4, round(n_frames / fps * per_second) + 1)))


def root_xz(motion) -> np.ndarray:
    skel = motion.skeleton
    root = skel.joints[0]
    if "tx" not in root.dofs or "tz" not in root.dofs:
        raise PathError("the root has no TX/TZ channels: the motion has no ground path")
    return np.stack([motion.channels[:, skel.channel_index(root.name, "tx")],
                     motion.channels[:, skel.channel_index(root.name, "tz")]], axis=1)


def fit_path(motion, per_second: float = DEFAULT_PER_SECOND, n_ctrl: int | None = None,
             knots=None) -> PathCurve:
    """Least-squares cubic B-spline through the root's ground trajectory (frame parameter):
    with ``knots`` (a full clamped knot vector over 0..F-1) on those knots, else on uniform
    knots for ``n_ctrl`` control points (default: ``per_second`` of them a second)."""
    F = motion.n_frames
    if F < 8:
        raise PathError(f"a path needs at least 8 frames, the motion has {F}")
    k = 3
    if knots is not None:
        t = np.asarray(knots, dtype=np.float64)
        if len(t) < 2 * (k + 1) or abs(t[-1] - (F - 1)) > 1e-6 * F or t[0] != 0.0 or np.any(np.diff(t) < 0):
            raise PathError("the path's knots do not span the motion's frames")
    else:
        n = n_control_points(F, motion.fps, per_second) if n_ctrl is None else int(n_ctrl)
        n = max(4, min(n, F // 2))
        interior = np.linspace(0.0, F - 1.0, n - k + 1)[1:-1]
        t = np.concatenate([[0.0] * (k + 1), interior, [F - 1.0] * (k + 1)])
    u = np.arange(F, dtype=np.float64)
    from scipy.interpolate import make_lsq_spline
    sp = make_lsq_spline(u, root_xz(motion), t, k)
    return PathCurve(t, sp.c, k)


# --------------------------------------------------------------------------- arc length
def arc_length_table(path: PathCurve, u: np.ndarray, eps: float) -> np.ndarray:
    """Cumulative arc length S(u) at the (sorted) samples u: trapezoid rule on |P'(u)|, plus
    ``eps * u`` so that S is strictly increasing even where the path stands still."""
    speed = np.linalg.norm(path(u, 1), axis=1) + eps
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
    return s


def root_heading(motion) -> np.ndarray:
    """(F,) heading of the root (radians about +y from +z, unwrapped): where its local +z
    axis points on the ground (``rotations.yaw_angle`` of that axis)."""
    return np.unwrap(ground_heading(_root_rotations(motion)[:, [0, 2], 2]))


def _root_rotations(motion) -> np.ndarray:
    """(F, 3, 3) the root's rotation from its channels only (no FK)."""
    skel = motion.skeleton
    root = skel.joints[0]
    order = root.rotation_order
    if not order:
        return np.broadcast_to(skel.C[0] @ skel.Cinv[0], (motion.n_frames, 3, 3))
    cols = [int(skel.channel_offset[0]) + root.dofs.index("r" + a) for a in order]
    return skel.C[0] @ euler_matrices(order, motion.channels[:, cols]) @ skel.Cinv[0]


def heading_coherence(motion, path: "PathCurve") -> float:
    """How well the root's facing keeps to the path's tangent: the mean resultant length of
    the residual yaw (root yaw - tangent heading) over the frames, weighted by the path's
    speed (1: a constant angle, whatever it is; 0: no relation).  Only frames where the path
    moves faster than HEADING_EPS_MPS count (a motion standing still has a path whose tangent
    is rounding noise: 0, carried)."""
    u = np.arange(motion.n_frames, dtype=np.float64)
    d = path(u, 1)
    speed = np.linalg.norm(d, axis=1)
    speed = np.where(speed > _eps(motion), speed, 0.0)
    if speed.sum() <= 0.0:
        return 0.0
    res = ground_heading(_root_rotations(motion)[:, [0, 2], 2]) - ground_heading(d)
    return float(np.abs(np.sum(speed * np.exp(1j * res))) / speed.sum())


def limit_rate(a: np.ndarray, limit: float, sigma: float, passes: int = 40) -> np.ndarray:
    """``a`` (F,) smoothed where it changes faster than ``limit`` per frame: each pass blends
    in a gaussian-smoothed copy around the too-fast frames (the blend weight is itself
    smooth), until no step exceeds the limit or the passes run out.  Untouched where ``a``
    is slow enough (a walk's heading change comes back bit for bit)."""
    a = np.asarray(a, dtype=np.float64)
    if a.size < 3 or limit <= 0:
        return a
    sigma = max(1.0, float(sigma))
    reach = int(np.ceil(3 * sigma))
    for _ in range(passes):
        bad = np.abs(np.diff(a)) > limit * (1.0 + 1e-9)
        if not bad.any():
            break
        m = np.zeros(a.size)
        m[:-1][bad] = 1.0
        m[1:][bad] = 1.0
        from scipy import ndimage
        m = ndimage.maximum_filter1d(m, 2 * reach + 1)
        wgt = np.clip(ndimage.gaussian_filter1d(m, sigma, mode="constant") * 2.0, 0.0, 1.0)
        a = a + wgt * (ndimage.gaussian_filter1d(a, 2 * sigma, mode="nearest") - a)
    return a


def turn_weight(motion, path: "PathCurve", turn="auto") -> float:
    """The share of the path's heading change the root turns by (see the module doc)."""
    if turn == "follow":
        return 1.0
    if turn == "carry":
        return 0.0
    if turn != "auto":
        raise PathError(f"unknown turn {turn!r} (expected one of {', '.join(TURNS)})")
    a, b = FOLLOW_R
    x = float(np.clip((heading_coherence(motion, path) - a) / (b - a), 0.0, 1.0))
    return x * x * (3.0 - 2.0 * x)


@dataclass
class PathFrame:
    """The motion relative to its path, per frame (file units, radians)."""
    u: np.ndarray         # (F,) path parameter of each frame
    point: np.ndarray     # (F, 2) path point p0(u)
    heading: np.ndarray   # (F,) tangent heading theta0 (unwrapped)
    offset: np.ndarray    # (F, 2) residual root offset in the path frame (x: side, z: forward)
    yaw: np.ndarray       # (F,) residual root yaw (root heading - path heading)
    arc: np.ndarray       # (F,) arc length from the path's start


def decompose(motion, path: PathCurve, u: np.ndarray | None = None) -> PathFrame:
    """Represent the motion's root relative to ``path`` (frame f at parameter u[f], default f)."""
    u = np.arange(motion.n_frames, dtype=np.float64) if u is None else np.asarray(u, float)
    p = path(u)
    th = np.unwrap(ground_heading(path(u, 1)))
    off = rotate_ground(root_xz(motion) - p, -th)
    eps = _eps(motion)
    grid = np.linspace(0.0, path.u_max, max(2, 2 * int(path.u_max) + 1))
    s = np.interp(u, grid, arc_length_table(path, grid, 1e-3 * eps))
    return PathFrame(u, p, th, off, root_heading(motion) - th, s)


def _eps(motion) -> float:
    """HEADING_EPS_MPS in file units per frame (the tangent's units)."""
    return HEADING_EPS_MPS / motion.skeleton.metres_per_unit / motion.fps


# --------------------------------------------------------------------------- resampling
def _local_quats(motion) -> np.ndarray:
    """(F, J, 4) local rotations as quaternions, sign-continuous along the frames; cached on
    the (immutable) motion, so repeated resamplings of one base (drags in "speed" mode) pay
    for it once."""
    def compute():
        q = hemisphere_align(matrices_to_quats(local_rotations(motion.skeleton, motion.channels)))
        q.setflags(write=False)
        return q
    return memo(motion, "path_local_quats", compute)


def resample_motion(motion, u: np.ndarray):
    """The motion sampled at fractional frames u (sorted, within 0..F-1): translations
    linear, rotations by normalised quaternion interpolation between the two neighbours,
    written back with continuous angle branches."""
    skel = motion.skeleton
    F = motion.n_frames
    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, F - 1.0)
    i0 = np.minimum(np.floor(u).astype(np.int64), F - 2) if F > 1 else np.zeros(len(u), np.int64)
    w = (u - i0)[:, None]
    ch = motion.channels
    lin = ch[i0] * (1.0 - w) + ch[np.minimum(i0 + 1, F - 1)] * w
    q = _local_quats(motion)
    qa, qb = q[i0], q[np.minimum(i0 + 1, F - 1)]
    qi = qa * (1.0 - w[:, :, None]) + qb * w[:, :, None]
    qi /= np.linalg.norm(qi, axis=-1, keepdims=True)
    out = channels_from_local_rotations(skel, quats_to_matrices(qi), lin)
    return motion.with_channels(out)


# --------------------------------------------------------------------------- editing
@dataclass
class PathEdit:
    motion: object              # the edited Motion
    source_u: np.ndarray        # (F',) frame of the input each output frame shows (fractional)
    path_u: np.ndarray          # (F',) parameter on the NEW path of each output frame
    dtheta: np.ndarray          # (F',) heading change applied (radians)
    length0: float              # arc length of the old path (file units)
    length1: float              # arc length of the new path
    mode: str = "duration"
    info: dict = field(default_factory=dict)

    def map_intervals(self, intervals):
        """Foot-plant intervals of the input -> intervals of the output (frames it shows)."""
        n = len(self.source_u)
        out = []
        for s, e in intervals:
            a = int(np.searchsorted(self.source_u, s - 1e-9, side="left"))
            b = int(np.searchsorted(self.source_u, e + 1e-9, side="right")) - 1
            a, b = max(0, a), min(n - 1, b)
            if b >= a:
                out.append([a, b])
        return out

    def map_footplants(self, plants: dict) -> dict:
        if self.mode == "duration":
            return {p: [list(iv) for iv in ivs] for p, ivs in plants.items() if isinstance(ivs, list)}
        return {p: self.map_intervals(ivs) for p, ivs in plants.items() if isinstance(ivs, list)}


def edit_path(motion, old: PathCurve, new: PathCurve, mode: str = "duration", turn="auto",
              weight: float | None = None) -> PathEdit:
    """Rebuild the root of ``motion`` (whose path is ``old``) to follow ``new``.

    Joint angles other than the root's yaw are untouched; see the module doc for the maths
    (``turn``: "auto", "follow" or "carry"; ``weight``: its ``turn_weight``, when the caller
    keeps it: it depends on the motion and ``old`` only, not on the edit).
    """
    if mode not in MODES:
        raise PathError(f"unknown mode {mode!r} (expected one of {', '.join(MODES)})")
    F = motion.n_frames
    if abs(old.u_max - (F - 1)) > 1e-9 or old.knots.shape != new.knots.shape or \
            not np.allclose(old.knots, new.knots):
        raise PathError("the paths do not belong to this motion (fit the path again)")
    skel = motion.skeleton
    eps = _eps(motion)
    ngrid = max(2, 2 * (F - 1) + 1)
    grid = np.linspace(0.0, F - 1.0, ngrid)
    S0 = arc_length_table(old, grid, 1e-3 * eps)
    S1 = arc_length_table(new, grid, 1e-3 * eps)
    L0, L1 = float(S0[-1]), float(S1[-1])
    if mode == "speed":
        scale = float(np.clip(L1 / L0, 1.0 / MAX_TIME_SCALE, MAX_TIME_SCALE))
        n_out = max(2, int(round((F - 1) * scale)) + 1)
        if n_out == F:
            src_u = np.arange(F, dtype=np.float64)
            base = motion
        else:
            src_u = np.linspace(0.0, F - 1.0, n_out)
            base = resample_motion(motion, src_u)
    else:
        src_u = np.arange(F, dtype=np.float64)
        base = motion
    s0 = np.interp(src_u, grid, S0)
    u1 = np.interp(s0 * (L1 / L0), S1, grid)
    p0, d0 = old(src_u), old(src_u, 1)
    p1, d1 = new(u1), new(u1, 1)
    # heading change: angle of P1' conj(P0') (+eps^2), as complex numbers z + i x
    c0 = d0[:, 1] + 1j * d0[:, 0]
    c1 = d1[:, 1] + 1j * d1[:, 0]
    z = c1 * np.conj(c0)
    w = turn_weight(motion, old, turn) if weight is None else float(weight)
    if 0.0 < w < 1.0:
        # a motion that only partly faces along its path: its tangents reverse now and then
        # (a dancer stepping back), where the heading change swings through 180 degrees in a
        # few frames; averaged over TURN_SMOOTH_S the swing is gone (walks, w = 1, keep the
        # exact tangent)
        from scipy import ndimage
        z = ndimage.gaussian_filter1d(z.real, TURN_SMOOTH_S * motion.fps, mode="nearest") + \
            1j * ndimage.gaussian_filter1d(z.imag, TURN_SMOOTH_S * motion.fps, mode="nearest")
    dth = np.angle(z + eps * eps)
    if w < 1.0:
        dth = w * np.unwrap(dth)
    # where the new path reverses against the old one (a path bent back on itself, a slow
    # wandering motion) the heading change goes through 180 degrees as the tangents' product
    # passes zero, in a few frames; no root turns faster than the motion's own fastest turn
    # (at least MIN_TURN_DPS) because of the edit
    own = float(np.abs(np.diff(root_heading(base))).max()) if base.n_frames > 1 else 0.0
    dth = limit_rate(np.unwrap(dth), max(own, np.radians(MIN_TURN_DPS) / base.fps), 0.05 * base.fps)
    rx = root_xz(base)
    new_xz = p1 + rotate_ground(rx - p0, dth)
    ch = np.array(base.channels)
    root = skel.joints[0]
    ch[:, skel.channel_index(root.name, "tx")] = new_xz[:, 0]
    ch[:, skel.channel_index(root.name, "tz")] = new_xz[:, 1]
    order = root.rotation_order
    if order:
        cols = [int(skel.channel_offset[0]) + root.dofs.index("r" + a) for a in order]
        L = skel.C[0] @ euler_matrices(order, base.channels[:, cols]) @ skel.Cinv[0]
        Lnew = np.matmul(yaw_matrices(dth), L)
        ch = channels_from_local_rotations(skel, Lnew[:, None], ch, joints=[0])
    out = base.with_channels(ch)
    return PathEdit(out, src_u, u1, dth, L0, L1, mode,
                    {"length0_m": L0 * skel.metres_per_unit, "length1_m": L1 * skel.metres_per_unit,
                     "frames": out.n_frames, "turn": turn, "turn_weight": w})

