"""Footskate clean-up (Kovar, Schreiner, Gleicher, "Footskate cleanup for motion capture
editing", SCA 2002; thesis section 4.3).

Input: a motion and its foot-plant intervals ``{"left_heel": [[s, e], ...], "left_toe",
"right_heel", "right_toe"}`` (0-based, inclusive; from detection or the user).  The points
are those of :func:`mocapviewer.analysis.footplants.foot_points`: the heel a point rigid in
the foot under the ankle, the ball the end of the foot bone, the toe tip the ball plus the
foot bone's rotation applied to the toes' rest offset (``tips=True``).

The point that holds (footplants.toe_pivots and :func:`forefoot_split`, read from the
motion and the toe intervals, so edited intervals and edited motions have theirs): a heel
plant holds the heel; a toe plant holds the ball up to its ball off (the detector's, given
as ``ball_offs``; else the onset of its steady rise off its level) and then the toe tip, the foot pivoting about
it, up to toe off (the tip's last frame down), except where a heel plant still holds: there
the ball holds with the heel, past its ball off, to the end of the heel plant or the toe
plant (heel and forefoot down, the foot cannot turn; let go, the forefoot swung round the
pinned heel where a graph walk's blend lifted a flat foot's ball 6 mm).  A tip
plant after a held ball or heel goes on from the leg solved at that frame, turning about the
tip at the hips the root placement moved (:func:`_follow_the_ball`).  :func:`foot_slides`
measures each plant on the point that holds.

The stages (:func:`footskate_cleanup` runs them; each leg is a :class:`Leg` record):

1. **Plant targets** (:func:`_plant_targets`): per plant, horizontally the point's place in
   the still part of the plant, vertically the input's own height frame by frame (the heel
   rises at heel-off, the toe settles at foot-flat).  A plant sliding less than ``HOLD_M``
   keeps its own positions.  Heel first: a toe plant overlapping a heel plant gets its target
   at the foot's horizontal heel-toe distance from the heel's, and the other heel plants it
   overlaps are placed from that toe target (along chains of plants handing over to each
   other).  Plants the IK cannot pin (sliding further than ``max_slide``, the foot spinning
   about one point, heel and toe targets the foot cannot join) are let go and reported.
   Where heel and toe are both held the mismatch the foot's roll leaves is split between the
   two targets (capped by ``ROLL_M``).
2. **Ankle targets and pivots**: per frame a wanted foot orientation (while heel and toe are
   both held, the smallest rotation turning the foot's heel-toe line onto the targets' one,
   blended in and out), which gives the ankle target.  A toe held alone lets the foot turn
   about the toe (:func:`_pivot_about_toe`): the ankle goes where the foot's length around
   the toe target meets the input's own hip-ankle distance, so the knee keeps its angle; the
   same about the toe tip where it holds.
3. **Root placement** (:func:`_root_step`): the smallest root translation putting each
   constrained hip within reach of its ankle target (intersection of the reach spheres; the
   gap's middle when they do not meet).  Reach = per frame the input's own hip-ankle
   distance, at least ``margin`` of the straight leg.  Smoothed (gaussian) a few times, each
   time re-projected; a last projection guarantees reach.
4. **Leg solve** (:func:`_solve_leg`, :func:`mocapviewer.editing.ik.fixed_point`): knee by
   the law of cosines, hip by the smallest rotation (swivel kept), foot pointed at the toe
   target (2-dof CMU foot: exactly; the ankle target absorbs the twist a 2-dof foot cannot
   make, a few fixed-point steps); the heel and ball frames first, then the tip frames
   (the chain's toe point the tip, ``LegChain.on_tip``), placed from the solved hand-overs;
   a ball held alone next to a heel plant goes on from the foot solved there
   (:func:`_ball_beside_heel`).  Bones stretch by at most ``max_stretch`` only when the
   skeleton has ``l`` dofs on the thigh and shin (CMU skeletons have none: the needed stretch
   is reported instead).  Stages 3 and 4 alternate until the targets are met and in reach.
5. **Blending in and out** (:func:`_blend_leg`): the joint-angle adjustments (femur as a
   quaternion, knee and foot angles as channel deltas) and the root translation ease in and
   out over ``blend`` seconds around each plant (smoothstep), so nothing pops.

The result is written back with ``channels_from_local_rotations`` (continuous branches).
Everything is vectorised over frames; Python loops run over the legs, the plants and the
few solver passes.  On a motion whose planted points already stay on their targets (a clean
walk) the result equals the input to rounding.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np

from ..core.bodyparts import FOOT_PARTS
from ..core.cache import LRU
from ..core.intervals import clip_intervals, intervals_to_mask, mask_to_intervals
from ..core.kinematics import channels_from_local_rotations
from ..core.rotations import IDENTITY_QUAT, hemisphere_align, matrices_to_quats, quats_to_matrices, rotate, swing_matrices
from ..core._jit import lazy_njit
from .ik import HAVE_JIT, FixedPoint, IKError, LegChain, LegInput, cross, fixed_point, foot_pose, leg_chains, offset_at, reach, unit

PARTS = FOOT_PARTS
DEFAULT_STRETCH = 0.03
DEFAULT_BLEND_S = 0.10   # blend window around each plant (seconds)
DEFAULT_SMOOTH_S = 0.04  # gaussian sigma of the root adjustment (seconds)
DEFAULT_MAX_SLIDE = 0.30  # metres: plants whose point travels further are not pinned (a turn on one foot)
DEFAULT_MARGIN = 0.98  # the leg may be extended at most this share of the straight leg
ROLL_M = 0.003  # metres: the widest range of heel-toe mismatch the roll of the foot may cause
HOLD_M = 0.0020  # metres: a plant sliding less than this is already held (left as it is)
PIVOT_TURN_DEG = 60.0  # a foot turning more than this about a point while heel and toe are held (a spin; walking turns: up to 22): one is let go
LIFT_M = 0.04  # metres: heel and toe targets the foot could only join by lifting a point further conflict
BRIDGE_M = 0.02  # metres: plants of a point closer in time than the blend and in place than this merge
ITERATIONS = 12
OUTER = 3
REACH_SLACK = 3e-3  # reach violations under this share of the leg are ignored
PLACE_MARGIN = 2e-3  # ... and corrections go this share inside the reach


class FootskateError(ValueError):
    pass


@dataclass
class CleanupResult:
    motion: object
    report: dict = field(default_factory=dict)
    root_offset: np.ndarray | None = None  # (F, 3) file units


# --------------------------------------------------------------------------- helpers
def _norm(x: np.ndarray) -> np.ndarray:
    """Lengths of the vectors along the last axis (np.linalg.norm(x, axis=-1) without its
    overhead: the clean-up calls it a few thousand times a drag on (F, 3) arrays)."""
    return np.sqrt(np.einsum("...i,...i->...", x, x))


def bridge_gaps(ivs, pts: np.ndarray, max_gap: int, max_move: float, hold: float | None = None) -> list:
    """Sorted intervals of one point with the short breaks closed: two plants less than
    ``max_gap`` frames apart between which the point moves less than ``max_move``
    horizontally are one plant (two targets a few millimetres apart would force the foot's
    other point up).  Not two plants that each already hold (travel at most ``hold``) with
    the point more than ``hold`` away between them: they are two places, each kept (merged,
    a second clean-up would place the pair anew and change a cleaned motion)."""
    out: list = []
    for s, e in sorted(ivs):
        if out:
            ps, pe = out[-1]
            jump = np.hypot(pts[s, 0] - pts[pe, 0], pts[s, 2] - pts[pe, 2])
            # two places: each plant holds and the point moved further than that between them
            apart = hold is not None and s > pe and jump > hold and max(_extents(pts, [(ps, pe), (s, e)])) <= hold
            if s - pe - 1 <= max_gap and jump <= max_move and not apart:
                out[-1] = (ps, max(pe, e))
                continue
            if s <= pe:  # overlapping: one plant
                out[-1] = (ps, max(pe, e))
                continue
        out.append((s, e))
    return out


PIVOT_SOFT = 0.04  # _pivot_ankle: weight of staying near the rigid place (per foot length of arc)
# _pivot_ankle: the foot turns no nearer than this to the toe-hip line while the reach allows (a
# hip drawn far from a pinned toe tip: the knee extends instead, then the root moves); raw
# captures, a dancer on the ball included, keep 11 degrees and more
PIVOT_FLOOR = np.radians(10.0)
PIVOT_WALL = 1.0  # ... by a cost of (PIVOT_WALL foot lengths of hip distance) per radian under it


def _pivot_ankle(T, r1, H, r2, A, soft: float = None, rmax=None, jit: bool = True, floor: float = None):
    """(N, 3) ankle targets at distance ``r1`` (one, or (N,)) from the toe targets T and, as nearly as
    possible, ``r2`` from the hips H, turned about the toe from the rigid places A.

    The ankle stays on the circle of the toe's sphere through A in the plane of T, H and A, at
    the angle ``t`` from the toe-hip line that minimises (|P(t) - H| - r2)^2 + (soft r1 (t -
    tA))^2, tA being A's angle.  The exact meeting of the two spheres (``soft`` 0) goes like
    the square root of the slack r1 + r2 - |H - T| near a straight leg and foot, so a
    millimetre of hip-ankle distance swings the ankle centimetres round the toe; the second
    term keeps the answer smooth, close to A where the distance hardly depends on the angle.
    Where A already is at ``r2`` (and on the toe's sphere, as the caller's are) it is A
    itself.  With ``rmax`` the ankle is at most that far from the hip (the pull towards A
    must not put the target out of the reach).  The foot turns no nearer than ``floor``
    (default PIVOT_FLOOR) to the toe-hip line while the reach allows (a third term holds it).
    (A 1-D minimisation per frame, bracketed between the exact angle and tA, written out: no
    library does this shape of problem vectorised over frames; compiled with ``jit``.)"""
    soft = PIVOT_SOFT if soft is None else soft
    floor = PIVOT_FLOOR if floor is None else floor
    r1 = np.broadcast_to(np.asarray(r1, float), (len(T),))
    r2 = np.broadcast_to(np.asarray(r2, float), (len(T),))
    if jit and HAVE_JIT:
        f64 = partial(np.ascontiguousarray, dtype=np.float64)
        out = np.empty((len(T), 3))
        lim = np.broadcast_to(np.asarray(np.inf if rmax is None else rmax, float), (len(T),))
        _pivot_ankle_kernel(f64(T), f64(r1), f64(H), f64(r2), f64(A), f64((soft * r1) ** 2),
                            f64((PIVOT_WALL * r1) ** 2), f64(lim), rmax is not None, _PIVOT_GRID, floor, out)
        return out
    n = H - T
    L = np.maximum(_norm(n), 1e-300)
    n = n / L[:, None]
    a_vec = A - T
    along = np.sum(a_vec * n, axis=1)
    w = a_vec - along[:, None] * n
    wl = _norm(w)
    # a rigid place on the toe-hip line: any perpendicular will do (its angle is 0 or pi)
    alt = np.cross(n, np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]]))
    u = np.where((wl > 1e-12 * np.maximum(r1, 1e-300))[:, None], w / np.maximum(wl, 1e-300)[:, None], unit(alt))
    tA = np.arctan2(wl, along)  # in [0, pi]
    cos_exact = np.clip((L * L + r1 * r1 - r2 * r2) / (2.0 * L * r1), -1.0, 1.0)
    t_exact = np.arccos(cos_exact)
    t = _pivot_angles(L, r1, r2, tA, np.minimum(t_exact, tA), np.maximum(t_exact, tA), (soft * r1) ** 2,
                      (PIVOT_WALL * r1) ** 2, floor)
    if rmax is not None:  # the distance grows with the angle from the toe-hip line
        rmax = np.broadcast_to(np.asarray(rmax, float), (len(T),))
        t = np.minimum(t, np.arccos(np.clip((L * L + r1 * r1 - rmax * rmax) / (2.0 * L * r1), -1.0, 1.0)))
    return T + r1[:, None] * (np.cos(t)[:, None] * n + np.sin(t)[:, None] * u)


_PIVOT_GRID = np.linspace(0.0, 1.0, 33)  # _pivot_ankle's samples of the bracket


def _pivot_angles(L, r1, r2, tA, lo, hi, mu, kappa, floor):
    """(N,) _pivot_ankle's angles: the best of 33 samples of [lo, hi] then 4 Newton steps
    kept inside, minimising (dist(t) - r2)^2 + mu (t - tA)^2 + kappa (floor - t)+^2
    (dist: the ankle-hip distance at the angle t from the toe-hip line, L that line's length,
    r1 the foot's; all (N,))."""
    def dist(t):
        return np.sqrt(np.maximum(L[:, None] ** 2 + r1[:, None] ** 2 - 2.0 * L[:, None] * r1[:, None] * np.cos(t), 0.0))

    floor = np.minimum(floor, tA)  # (a rigid place nearer the line is left as it is)

    def cost(t):
        past = np.maximum(floor[:, None] - t, 0.0)
        return (dist(t) - r2[:, None]) ** 2 + mu[:, None] * (t - tA[:, None]) ** 2 + kappa[:, None] * past ** 2

    grid = lo[:, None] + (hi - lo)[:, None] * _PIVOT_GRID[None, :]
    t = grid[np.arange(len(L)), np.argmin(cost(grid), axis=1)]
    for _ in range(4):  # Newton steps from the best sample, kept inside the bracket
        D = dist(t[:, None])[:, 0]
        Dp = L * r1 * np.sin(t) / np.maximum(D, 1e-300)
        Dpp = (L * r1 * np.cos(t) - Dp * Dp) / np.maximum(D, 1e-300)
        past = np.maximum(floor - t, 0.0)
        g = 2.0 * (D - r2) * Dp + 2.0 * mu * (t - tA) - 2.0 * kappa * past
        hss = 2.0 * Dp * Dp + 2.0 * (D - r2) * Dpp + 2.0 * mu + 2.0 * kappa * (past > 0)
        step = np.where(hss > 0, g / np.maximum(hss, 1e-300), 0.0)
        t = np.clip(t - step, lo, hi)
    return t


# The same compiled (numba, when installed): per frame a few dozen scalars, 33 samples and 4
# steps; vectorised, each is an (N, 3), (N, 33) or (N,) temporary, which is what a drag step's
# eight calls cost (numpy overhead, not arithmetic).  The numpy code is the reference; the
# tests check they agree.
_njit = lazy_njit(globals(), fastmath=False)


@_njit
def _pivot_ankle_kernel(T, R1, H, r2, A, MU, KAPPA, rmax, limit, grid, floor, out):
    for i in range(T.shape[0]):  # scalars only (a small array per frame costs more than its maths)
        r1, mu, kappa = R1[i], MU[i], KAPPA[i]
        n0, n1, n2 = H[i, 0] - T[i, 0], H[i, 1] - T[i, 1], H[i, 2] - T[i, 2]
        L = max(np.sqrt(n0 * n0 + n1 * n1 + n2 * n2), 1e-300)
        n0, n1, n2 = n0 / L, n1 / L, n2 / L
        a0, a1, a2 = A[i, 0] - T[i, 0], A[i, 1] - T[i, 1], A[i, 2] - T[i, 2]
        along = a0 * n0 + a1 * n1 + a2 * n2
        w0, w1, w2 = a0 - along * n0, a1 - along * n1, a2 - along * n2
        wl = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        if wl > 1e-12 * max(r1, 1e-300):
            u0, u1, u2 = w0 / max(wl, 1e-300), w1 / max(wl, 1e-300), w2 / max(wl, 1e-300)
        else:  # A on the toe-hip line: a perpendicular (n x x, or n x y)
            u0, u1, u2 = (0.0, n2, -n1) if abs(n0) < 0.9 else (-n2, 0.0, n0)
            ul = max(np.sqrt(u0 * u0 + u1 * u1 + u2 * u2), 1e-300)
            u0, u1, u2 = u0 / ul, u1 / ul, u2 / ul
        tA = np.arctan2(wl, along)
        t_exact = np.arccos(min(max((L * L + r1 * r1 - r2[i] * r2[i]) / (2.0 * L * r1), -1.0), 1.0))
        lo, hi = min(t_exact, tA), max(t_exact, tA)
        c0 = L * L + r1 * r1
        best, t = np.inf, lo
        for k in range(grid.size):
            tk = lo + (hi - lo) * grid[k]
            past = max(min(floor, tA) - tk, 0.0)
            d = (np.sqrt(max(c0 - 2.0 * L * r1 * np.cos(tk), 0.0)) - r2[i]) ** 2 + mu * (tk - tA) ** 2 + kappa * past * past
            if np.isnan(d) or d < best:  # the first minimum (numpy's argmin: the first NaN)
                best, t = d, tk
                if np.isnan(d):
                    break
        for _ in range(4):
            D = np.sqrt(max(c0 - 2.0 * L * r1 * np.cos(t), 0.0))
            Dp = L * r1 * np.sin(t) / max(D, 1e-300)
            Dpp = (L * r1 * np.cos(t) - Dp * Dp) / max(D, 1e-300)
            past = max(min(floor, tA) - t, 0.0)
            g = 2.0 * (D - r2[i]) * Dp + 2.0 * mu * (t - tA) - 2.0 * kappa * past
            hss = 2.0 * Dp * Dp + 2.0 * (D - r2[i]) * Dpp + 2.0 * mu + (2.0 * kappa if past > 0 else 0.0)
            x = t - (g / max(hss, 1e-300) if hss > 0 else 0.0)
            t = lo if x < lo else (hi if x > hi else x)
        if limit:
            t = min(t, np.arccos(min(max((L * L + r1 * r1 - rmax[i] * rmax[i]) / (2.0 * L * r1), -1.0), 1.0)))
        c, sn = np.cos(t), np.sin(t)
        out[i, 0] = T[i, 0] + r1 * (c * n0 + sn * u0)
        out[i, 1] = T[i, 1] + r1 * (c * n1 + sn * u1)
        out[i, 2] = T[i, 2] + r1 * (c * n2 + sn * u2)

def _still_xz(pts: np.ndarray, ivs, fps: float) -> list:
    """Per interval the horizontal (x, z) place of a point where it is stillest: the mean over
    the half of the interval's frames with the lowest (lightly smoothed) horizontal speed, so
    the landing and the roll at the plant's ends do not drag the target away."""
    from scipy import ndimage  # scipy.ndimage costs ~0.4 s to import: only where used
    if not ivs:
        return []
    xz = pts[:, [0, 2]]
    v = np.zeros(len(pts))
    if len(pts) > 1:
        v[1:-1] = _norm(xz[2:] - xz[:-2]) / 2.0
        v[0], v[-1] = np.linalg.norm(xz[1] - xz[0]), np.linalg.norm(xz[-1] - xz[-2])
        v = ndimage.gaussian_filter1d(v, max(1.0, 0.015 * fps), mode="nearest")
    out = []
    for s, e in ivs:
        seg = v[s:e + 1]
        sel = seg <= _median(seg)
        out.append(xz[s:e + 1][sel].mean(axis=0))
    return out


def _median(x: np.ndarray) -> float:
    """np.median of a 1-D array without NaNs (the same value, without its overhead)."""
    k = x.size // 2
    if x.size % 2:
        return np.partition(x, k)[k]
    p = np.partition(x, (k - 1, k))
    return (p[k - 1] + p[k]) / 2.0


def _foot_span(toe, heel, lo, hi, ht, mpu, fallback):
    """(horizontal heel-to-toe distance, unit direction (x, z)) of the foot over frames
    [lo, hi], for placing one of its points' targets from the other's: the distance for the
    middle of the overlap's range of foot pitches (a foot that goes through level there gets
    the level foot's: the heights cannot make up a shorter one without the raised point
    changing from toe to heel); the direction the foot's own over the overlap (the one
    towards the other point's still place flips when that point slid far); ``fallback``
    where the foot points straight down."""
    dy = toe[lo:hi + 1, 1] - heel[lo:hi + 1, 1]
    hz = np.sqrt(np.maximum(ht * ht - dy * dy, 0.0))
    passes_level = (dy > 1e-3 / mpu).any() and (dy < -1e-3 / mpu).any()
    hz = hz.max() if passes_level else 0.5 * (hz.min() + hz.max())
    dv = (toe[lo:hi + 1] - heel[lo:hi + 1])[:, [0, 2]].mean(axis=0)
    if np.hypot(*dv) < 1e-9:
        dv = np.asarray(fallback, float)
    return hz, dv / max(np.hypot(*dv), 1e-300)


def _roll_heights(hzv, dy, ht, B, sgn):
    """Heel-to-toe height differences nearest ``dy`` that put two targets ``hzv`` apart
    horizontally at the foot's heel-toe distance ``ht`` within ``B`` either way, with the
    higher point given by ``sgn`` (+1: the toe)."""
    lo = np.sqrt(np.maximum((ht - B) ** 2 - hzv * hzv, 0.0))
    hi = np.sqrt(np.maximum((ht + B) ** 2 - hzv * hzv, 0.0))
    x = sgn * dy
    # below ``lo`` the lift eases off towards a level foot (x -> 0 gives 0), so the fix goes
    # continuously through level where the higher point changes from toe to heel; the little
    # that is left there (a millimetre or two) is taken up along the heel-toe line
    low = (x < lo) & (lo > 0)
    up = np.where(low, x + (lo - x) * _smoothstep(np.abs(x) / np.maximum(lo, 1e-300)), x)
    return sgn * np.minimum(np.maximum(up, np.where(low, up, lo)), hi)


def _pairs_to_drop(hiv, tiv, verdict) -> tuple:
    """(heel indices, toe indices) of the plants to let go: ``verdict(heel interval, toe
    interval, a, b)`` of every overlapping heel and toe plant ([a, b] their overlap) says
    "heel", "toe" or None; a heel let go is not judged against further toes, nor a toe
    against further heels."""
    drop_h, drop_t = set(), set()
    for i, hv in enumerate(hiv):
        for k, tv in enumerate(tiv):
            a, b = max(hv[0], tv[0]), min(hv[1], tv[1])
            if b < a or k in drop_t:
                continue
            v = verdict(tuple(hv), tuple(tv), a, b)
            if v == "heel":
                drop_h.add(i)
                break
            if v == "toe":
                drop_t.add(k)
    return drop_h, drop_t


class LetGo(list):
    """The plants let go, ``[part, [first, last]]`` as the report lists them, and ``why``: per
    plant the reason given by the stage that let it go (``because``, before the stage)."""

    def __init__(self):
        super().__init__()
        self.why, self.reason = [], ""

    def because(self, why: str) -> None:
        self.reason = why

    def extend(self, items) -> None:
        items = list(items)
        super().extend(items)
        self.why.extend([self.reason] * len(items))


def _let_go(ivs: list, dropped: set, part: str, skipped: list, given=()) -> None:
    """Remove the plants ``dropped`` (indices into ``ivs``) and report them as not pinned:
    the caller's plants ``given`` each one bridged (itself when none)."""
    for i in sorted(dropped, reverse=True):
        s, e = ivs.pop(i)
        skipped.extend([part, list(g)] for g in ([g for g in given if s <= g[0] and g[1] <= e] or [(s, e)]))


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


_MASKS = LRU(4 << 20, max_items=96)  # weights of masks by the masks' content (read-only arrays)


def _by_mask(fn, mask, width):
    """``fn(mask, width)`` kept by the mask's content: a clean-up eases the same masks several
    times, and every drag step of a path handle has the same plants."""
    mask = np.asarray(mask, dtype=bool)
    return _MASKS.get((fn.__name__, mask.tobytes(), mask.shape, width), lambda: _frozen(fn(mask, width)))


def _frozen(out):
    for a in out if isinstance(out, tuple) else (out,):
        a.setflags(write=False)
    return out


def ease_weights(mask: np.ndarray, width: int):
    """For every frame: (index of the previous constrained frame, its weight, index of the
    next, its weight); weights ease from 1 at the plant to 0 ``width`` frames away."""
    return _by_mask(_ease_weights, mask, width)


def _ease_weights(mask: np.ndarray, width: int):
    n = mask.size
    idx = np.arange(n)
    prev = np.maximum.accumulate(np.where(mask, idx, -1))
    nxt = np.minimum.accumulate(np.where(mask, idx, n)[::-1])[::-1]
    wp = np.where(prev >= 0, _smoothstep(1.0 - (idx - prev) / (width + 1.0)), 0.0)
    wn = np.where(nxt < n, _smoothstep(1.0 - (nxt - idx) / (width + 1.0)), 0.0)
    # in a gap shorter than the two windows the eases overlap: cross-fade from the previous
    # plant's value to the next's (weights wp (1 - s) and wn s, s easing 0 -> 1 across the
    # gap), so the weight leaves 1 smoothly at both plants
    gap = nxt - prev
    short = (~mask) & (prev >= 0) & (nxt < n) & (gap <= 2 * (width + 1))
    if short.any():
        sx = _smoothstep((idx - prev) / np.maximum(gap, 1))
        wp = np.where(short, wp * (1.0 - sx), wp)
        wn = np.where(short, wn * sx, wn)
    tot = wp + wn
    over = tot > 1.0
    wp = np.where(over, wp / np.maximum(tot, 1e-300), wp)
    wn = np.where(over, wn / np.maximum(tot, 1e-300), wn)
    wp = np.where(mask, 1.0, wp)
    wn = np.where(mask, 0.0, wn)
    return np.clip(prev, 0, n - 1), wp, np.clip(nxt, 0, n - 1), wn


def blend_values(values: np.ndarray, mask: np.ndarray, width: int, identity=None) -> np.ndarray:
    """Values known where ``mask`` (F, ...) eased to ``identity`` (default 0) away from it."""
    ip, wp, inx, wn = ease_weights(mask, width)
    sh = (-1,) + (1,) * (values.ndim - 1)
    wp, wn = wp.reshape(sh), wn.reshape(sh)
    ident = np.zeros(values.shape[1:]) if identity is None else np.asarray(identity, float)
    return values[ip] * wp + values[inx] * wn + ident * (1.0 - wp - wn)


def blend_quats(q: np.ndarray, mask: np.ndarray, width: int) -> np.ndarray:
    """Delta quaternions (F, 4) known where ``mask`` eased to the identity away from it."""
    q = np.where(q[..., 3:] < 0.0, -q, q)  # hemisphere_align(q, IDENTITY_QUAT), without its overhead
    out = blend_values(q, mask, width, identity=IDENTITY_QUAT)
    return out / np.sqrt(np.sum(out * out, axis=-1, keepdims=True))


def _vertical_need(c, r, active):
    """(F,) how far the hip must move down so a target at c (hip -> target) is within r
    (0 where moving down cannot bring it within reach)."""
    rho2 = c[:, 0] ** 2 + c[:, 2] ** 2
    cy = c[:, 1]
    inside = rho2 + cy * cy <= r * r
    reach_y = np.sqrt(np.maximum(r * r - rho2, 0.0))
    # out of reach horizontally: dropping cannot help (and would crouch): leave it to the
    # smallest translation
    need = np.where(rho2 < r * r, -reach_y - cy, 0.0)
    return np.where(active & ~inside, np.maximum(need, 0.0), 0.0)


def min_norm_in_balls(c1, r1, a1, c2, r2, a2, tol=1e-9):
    """(F, 3) the smallest vector d with |d - c_i| <= r_i for the active constraints (1 or 2
    per frame); when two balls do not meet, the point splitting their gap in proportion to
    the radii.  Inactive frames give 0."""
    def proj(c, r):
        n = _norm(c)
        return c * np.maximum(0.0, 1.0 - r / np.maximum(n, 1e-300))[:, None]

    def inside(p, c, r):
        return _norm(p - c) <= r + tol * (1.0 + r)

    p1, p2 = proj(c1, r1), proj(c2, r2)
    out = np.zeros_like(c1)
    only1, only2, both = a1 & ~a2, a2 & ~a1, a1 & a2
    out[only1] = p1[only1]
    out[only2] = p2[only2]
    if both.any():
        b = np.flatnonzero(both)
        C1, C2, R1, R2, P1, P2 = c1[b], c2[b], r1[b], r2[b], p1[b], p2[b]
        ok1, ok2 = inside(P1, C2, R2), inside(P2, C1, R1)
        n1, n2 = _norm(P1), _norm(P2)
        res = np.where((ok1 & (~ok2 | (n1 <= n2)))[:, None], P1, P2)
        circ = ~ok1 & ~ok2
        if circ.any():
            k = np.flatnonzero(circ)
            A, B, RA, RB = C1[k], C2[k], R1[k], R2[k]
            dv = B - A
            dl = np.maximum(_norm(dv), 1e-300)
            n = dv / dl[:, None]
            gap = dl >= RA + RB
            a = (dl * dl + RA * RA - RB * RB) / (2.0 * dl)
            h = np.sqrt(np.maximum(RA * RA - a * a, 0.0))
            m = A + a[:, None] * n
            w = -m - np.sum(-m * n, axis=1)[:, None] * n
            wl = _norm(w)
            perp = cross(n, np.array([0.0, 1.0, 0.0]))
            perp = np.where((_norm(perp) > 1e-9)[:, None], perp,
                            cross(n, np.array([1.0, 0.0, 0.0])))
            w = np.where((wl > 1e-12)[:, None], w, perp)
            on_circle = m + h[:, None] * unit(w)
            mid = A + n * (dl * RA / np.maximum(RA + RB, 1e-300))[:, None]
            res[k] = np.where(gap[:, None], mid, on_circle)
        out[b] = res
    return out



def smooth_envelope(d: np.ndarray, sigma: float) -> np.ndarray:
    """Smooth a displacement track (F, 3) without shrinking its peaks: the magnitudes are
    dilated (running maximum over +-2 sigma) and then gaussian-smoothed, the directions
    gaussian-smoothed; the result is at least as long as the input almost everywhere, so
    the root starts moving before a plant instead of jumping at its first frame."""
    from scipy import ndimage
    m = _norm(d)
    if not np.any(m):
        return d
    w = 2 * int(np.ceil(2.0 * sigma)) + 1
    m = ndimage.gaussian_filter1d(ndimage.maximum_filter1d(m, size=w, mode="nearest"), sigma, mode="nearest")
    u = ndimage.gaussian_filter1d(d, sigma, axis=0, mode="nearest")
    n = _norm(u)
    return np.where((n > 1e-12 * max(m.max(), 1e-300))[:, None], u / np.maximum(n, 1e-300)[:, None] * m[:, None], 0.0)


def spike_frames(motion, ratio: float = 20.0, min_deg: float = 4.0, min_m: float = 0.01, joints: bool = False):
    """Frames (1..F-2) where the capture jumps away for one frame and back (a glitch): some
    channel lies further from the mean of its two neighbours than ``ratio`` times that
    channel's median such deviation, more than ``min_deg`` degrees (rotations) or ``min_m``
    metres (translations), and more than 1.6 times its neighbours' deviations (which a
    one-frame jump makes half as large), both of which go the other way.  Smooth motions give none.  With ``joints=True``,
    an (F, J) mask of the glitching joints instead of the frame list."""
    ch = motion.channels
    F = motion.n_frames
    skel = motion.skeleton
    if F < 5:
        return np.zeros((F, skel.n_joints), dtype=bool) if joints else np.zeros(0, dtype=np.int64)
    sdev = ch[1:-1] - 0.5 * (ch[:-2] + ch[2:])
    dev = np.abs(sdev)
    med = np.median(dev, axis=0)
    floor = np.array([min_m / skel.metres_per_unit if d in ("tx", "ty", "tz", "l") else min_deg
                      for _, d in skel.channel_names])
    pad = np.zeros((1, dev.shape[1]))
    nbr = np.maximum(np.vstack([pad, dev[:-1]]), np.vstack([dev[1:], pad]))
    # a one-frame glitch: its neighbours deviate by about half as much
    bad = (dev > ratio * med[None]) & (dev > floor[None]) & (dev > 1.6 * nbr)
    # ... and back: both neighbours deviate the other way (a knee leaving its limit, a kink
    # with one still neighbour, is motion, not a glitch)
    spad = np.zeros((1, dev.shape[1]))
    before, after = np.vstack([spad, sdev[:-1]]), np.vstack([sdev[1:], spad])
    bad &= (sdev * before < 0) & (sdev * after < 0) & (np.minimum(np.abs(before), np.abs(after)) > 0.2 * dev)
    if not joints:
        return np.flatnonzero(bad.any(axis=1)) + 1
    jb = np.zeros((F, skel.n_joints), dtype=bool)
    owner = np.repeat(np.arange(skel.n_joints), skel.channel_count)
    fr, cc = np.nonzero(bad)
    jb[fr + 1, owner[cc]] = True
    return jb



def _blend_width(mask, W, qf, L_f_all, dk, knee, dfo, foot, fps) -> int:
    """Frames over which a leg's adjustments ease out: at least ``W``, and long enough that the
    easing (smoothstep, steepest slope 1.5 / width) turns no joint faster than half its
    fastest frame-to-frame change in the input (slow motions with large adjustments need
    long blends); at most one second."""
    F = mask.size
    if F < 3 or not mask.any():
        return W
    inner = np.concatenate([[True], mask[:-1]]) & np.concatenate([mask[1:], [True]])
    edge = mask & ~inner  # first and last frames of each plant run
    if not edge.any():
        return W
    wq = np.clip(np.abs(qf[edge, 3]), 0.0, 1.0)
    need = [np.degrees(2.0 * np.arccos(wq)).max() / max(_max_step_deg(L_f_all), 0.05)]
    if knee is not None:
        need.append(np.abs(dk[edge]).max() / max(np.abs(np.diff(knee)).max(), 0.05))
    if foot is not None and foot.shape[1]:
        need.append(np.abs(dfo[edge]).max() / max(np.abs(np.diff(foot, axis=0)).max(), 0.05))
    return int(np.clip(np.ceil(3.0 * max(need)), W, max(W, fps)))


def _max_step_deg(R) -> float:
    """The largest frame-to-frame rotation (degrees) of a rotation track (F, 3, 3)."""
    if len(R) < 2:
        return 0.0
    q = matrices_to_quats(R)
    d = np.abs(np.sum(q[1:] * q[:-1], axis=1))
    return float(np.degrees(2.0 * np.arccos(np.clip(d, 0.0, 1.0))).max())


def _near_plants(plants: dict, n: int, width: int) -> np.ndarray:
    """Frames inside any plant or within ``width`` frames of one."""
    from scipy import ndimage
    m = np.zeros(n, dtype=bool)
    for p in PARTS:
        m |= intervals_to_mask(plants.get(p, []), n)
    if m.any() and width > 0:
        m = ndimage.binary_dilation(m, iterations=width)
    return m


def repair_glitches(motion, plants: dict, blend: float = DEFAULT_BLEND_S):
    """Repair the one-frame capture glitches (:func:`spike_frames`) in and near the plants at
    the frames where the root or a leg jumps (with whatever else jumps there), repeatedly (repairing a cluster can leave a new one-frame jump).  Returns (motion, the
    (F, J) mask of repaired joints).  A pinned foot would turn such a glitch into a knee pop."""
    from ..analysis.footplants import holds
    plants = holds(plants)
    spikes = np.zeros((motion.n_frames, motion.skeleton.n_joints), dtype=bool)
    near = _near_plants(plants, motion.n_frames, max(1, int(round(blend * motion.fps))))
    from ..core.bodyparts import body_part_joints
    try:
        lower = np.zeros(motion.skeleton.n_joints, dtype=bool)
        lower[body_part_joints(motion.skeleton, "LOWER")] = True
    except Exception:  # noqa: BLE001 - no recognisable legs: every joint counts
        lower = np.ones(motion.skeleton.n_joints, dtype=bool)
    for _ in range(4):
        sj = spike_frames(motion, joints=True) & near[:, None]
        # only frames where the root or a leg jumps matter to pinned feet; the other joints
        # jumping at that frame (the spine compensating a root jump) are repaired with them
        sj &= (sj & lower[None]).any(axis=1)[:, None]
        if not sj.any():
            break
        motion = repair_spikes(motion, sj)
        spikes |= sj
    return motion, spikes


def repair_spikes(motion, mask) -> object:
    """The motion with each glitching joint of ``mask`` ((F, J) bool, from
    ``spike_frames(..., joints=True)``) replaced at that frame by the midpoint of its two
    neighbours (rotations: normalised quaternion mean; translations: mean)."""
    frames = np.flatnonzero(mask.any(axis=1)) if mask.size else np.zeros(0, dtype=np.int64)
    if frames.size == 0:
        return motion
    from ..core.kinematics import local_rotations
    skel = motion.skeleton
    ch = np.array(motion.channels)
    a, b = frames - 1, frames + 1
    qa = matrices_to_quats(local_rotations(skel, ch[a]))
    qb = hemisphere_align(matrices_to_quats(local_rotations(skel, ch[b])), qa)
    q = qa + qb
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    mid = channels_from_local_rotations(skel, quats_to_matrices(q), 0.5 * (ch[a] + ch[b]))
    owner = np.repeat(np.arange(skel.n_joints), skel.channel_count)
    cols = mask[frames][:, owner]  # (n, n_channels): channels of the glitching joints
    ch[frames] = np.where(cols, mid, ch[frames])
    return motion.with_channels(ch)


def _extents(points: np.ndarray, intervals, metres_per_unit: float = 1.0) -> list:
    """Per interval the diagonal of the point's horizontal bounding box (>= its slide, at
    most 1.42 x it): a cheap measure of how far a planted point travels."""
    out = []
    for s, e in intervals:
        xz = points[s:e + 1, ::2]  # x and z (a view)
        d = xz.max(axis=0) - xz.min(axis=0)
        out.append(float(np.hypot(d[0], d[1]) * metres_per_unit))
    return out


def slide(points: np.ndarray, intervals, metres_per_unit: float = 1.0) -> list:
    """Horizontal slide of a point within each interval: the largest horizontal distance
    between two of its positions (metres when given ``metres_per_unit``)."""
    out = []
    for s, e in intervals:
        xz = points[s:e + 1][:, [0, 2]]
        if len(xz) < 2:
            out.append(0.0)
            continue
        if len(xz) > 64:
            # the farthest pair lies on the convex hull: a long standing plant (thousands of
            # frames) would otherwise need a k x k distance table
            try:
                from scipy.spatial import ConvexHull
                xz = xz[ConvexHull(xz).vertices]
            except Exception:  # noqa: BLE001 - degenerate (collinear, coincident): its extreme points do
                xz = xz[[int(np.argmin(xz[:, 0])), int(np.argmax(xz[:, 0])),
                         int(np.argmin(xz[:, 1])), int(np.argmax(xz[:, 1]))]]
        dd = _norm(xz[:, None] - xz[None])
        out.append(float(dd.max() * metres_per_unit))
    return out


def foot_slides(motion, plants: dict, ball_offs: dict | None = None) -> dict:
    """{part: [slide in metres per plant]} of a motion, on the point that holds (the points of
    footplants.foot_points): the heel over a heel plant; over a toe plant the ball up to the
    hand-over and the toe tip after it up to its last frame down (footplants.toe_pivots),
    where no heel plant holds, the worse of the two -- the hand-over being the one under which
    the forefoot slides least where either point may hold (:func:`forefoot_split`); a plant's
    drag (footplants.holds) is no hold and is not measured.  ``ball_offs`` ({side: frames}, as
    :func:`footskate_cleanup` takes them): the ball offs of the toe plants that hold one."""
    from ..analysis.footplants import foot_points, holds, toe_pivots
    plants = holds(plants)
    pts = foot_points(motion, tips=True)
    n = motion.n_frames
    mpu = motion.skeleton.metres_per_unit
    out = {}
    for side in ("left", "right"):
        heel = clip_intervals(plants.get(f"{side}_heel", []), n)
        toe = clip_intervals(plants.get(f"{side}_toe", []), n)
        ball, tip = pts[f"{side}_toe"], pts[f"{side}_tip"]
        out[f"{side}_heel"] = slide(pts[f"{side}_heel"], heel, mpu)
        free = ~intervals_to_mask(heel, n)
        out[f"{side}_toe"] = []
        pivots = toe_pivots(ball[:, 1], tip[:, 1], toe, motion.skeleton, motion.fps,
                            ball_offs=(ball_offs or {}).get(side))
        for (s, e), piv in zip(toe, pivots):
            b, t = forefoot_split(ball, tip, s, piv, free)
            runs = _tip_runs((b + 1, t) if t > b else None, free)
            out[f"{side}_toe"].append(max(slide(ball, [(s, b)], mpu) + slide(tip, runs, mpu)))
    return {p: out[p] for p in PARTS}


def forefoot_split(ball: np.ndarray, tip: np.ndarray, s: int, pivot, free: np.ndarray,
                   hold: float | None = None, end: int | None = None) -> tuple[int, int]:
    """(b, t): over a toe plant starting at ``s`` the ball holds [s, b] and the toe tip
    (b, t], counted at the frames ``free`` (no heel plant holds there); ``pivot`` the plant's
    footplants.ToePivot, ``ball``, ``tip`` (F, 3).  The hand-over may lie anywhere the ball or
    the tip may be what holds: from the ball off back through the frames the tip counts
    (where a heel holds, the ball holds with it) up to the last ball; the tip holds at least
    to its last frame down.  Measured (no ``hold``): the hand-over under which both travel
    least (the larger of the horizontal bounding-box diagonals, the ball's up to it and the
    tip's after it), nearest the ball off among equals, the tip to its last frame down.  With
    ``hold`` (the clean-up): where some hand-over has both travel at most ``hold`` (the plant
    already holds: a cleaned motion), the one nearest the ball off, the tip on as long as it
    still holds up to its end; else the ball off and the tip's end (pin what may hold).  In
    the clean-up a hand-over under a heel plant moves on to that plant's end or the toe
    plant's, ``end``, whichever comes first (:func:`_with_the_heel`; without ``end``, not)."""
    b, z, td, te = pivot
    a = s + max(0, _last_false(free[s + 1:b + 1]) + 1)
    cost = _extent_prefix(ball[s:z + 1])[a - s:]
    if td > a:
        T = np.where(free[a + 1:td + 1, None], tip[a + 1:td + 1][:, [0, 2]], np.nan)
        suf = _diag(np.fmax.accumulate(T[::-1])[::-1] - np.fmin.accumulate(T[::-1])[::-1])
        k = min(cost.size, suf.size)
        cost[:k] = np.maximum(cost[:k], np.nan_to_num(suf[:k]))
    near = np.abs(np.arange(a, z + 1) - b)
    if hold is None:
        k = a + int(np.lexsort((near, cost))[0])
        return k, max(k, td)
    ok = np.flatnonzero(cost <= hold)
    if not ok.size:
        k = _with_the_heel(b, end, free)
        return k, max(k, te)
    k = _with_the_heel(a + int(ok[np.argmin(near[ok])]), end, free)
    if te <= k:
        return k, k
    T = np.where(free[k + 1:te + 1, None], tip[k + 1:te + 1][:, [0, 2]], np.nan)
    ext = np.nan_to_num(_diag(np.fmax.accumulate(T) - np.fmin.accumulate(T)))
    return k, max(k, td, k + _last_true(ext <= hold) + 1)


def _with_the_heel(k: int, z: int | None, free: np.ndarray) -> int:
    """A hand-over at ``k`` moved on through the heel plant holding after it, up to frame
    ``z`` (the toe plant's end): where the heel and the forefoot are both down the foot cannot
    turn, so the ball holds with the heel, lifted or not (let go there, the forefoot swings
    round the pinned heel).  Bounded by the plants, which a clean-up does not move, so a
    cleaned motion reads the same hand-over (its heights would not: a fixed point)."""
    if z is None or k >= z or free[k + 1]:
        return k
    after = free[k + 1:z + 1]  # the heel plant ends at the first free frame after k, if any
    return k + int(np.argmax(after)) if after.any() else z


def _last_false(m: np.ndarray) -> int:
    """Index of the last False of a 1-D bool array, -1 when none."""
    return _last_true(~m)


def _last_true(m: np.ndarray) -> int:
    """Index of the last True of a 1-D bool array, -1 when none."""
    k = np.flatnonzero(m)
    return int(k[-1]) if k.size else -1


def _extent_prefix(xyz: np.ndarray) -> np.ndarray:
    """Per frame k, the horizontal bounding-box diagonal of the points 0..k."""
    X = xyz[:, [0, 2]]
    return _diag(np.maximum.accumulate(X) - np.minimum.accumulate(X))


def _diag(d: np.ndarray) -> np.ndarray:
    return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])


def _tip_runs(t, free) -> list:
    """The runs of a tip part ``t`` (or None) at the frames ``free`` (no heel plant holds)."""
    if t is None:
        return []
    return [(t[0] + a, t[0] + b) for a, b in mask_to_intervals(free[t[0]:t[1] + 1])]


# --------------------------------------------------------------------------- the records
@dataclass
class _Input:
    """What every stage reads of the motion being cleaned (file units, frames)."""
    skel: object
    F: int
    fps: float
    mpu: float          # metres per file unit
    P: np.ndarray       # (F, J, 3) joint end positions
    G: np.ndarray       # (F, J, 3, 3) global joint rotations
    S: np.ndarray       # (F, J, 3) joint start positions
    ch: np.ndarray      # (F, C) input channels
    W: int              # blend window (frames)
    sigma: float        # gaussian sigma of the root adjustment (frames)
    tol: float          # a target nearer than this is met (file units)
    jit: bool = True    # the compiled kernels where numba is installed (else the numpy references)

    @classmethod
    def of(cls, motion, blend: float, smooth: float, jit: bool = True) -> "_Input":
        skel, fk, fps = motion.skeleton, motion.fk(), motion.fps
        return cls(skel, motion.n_frames, fps, skel.metres_per_unit, fk.positions, fk.rotations, fk.starts,
                   motion.channels, max(1, int(round(blend * fps))), max(0.0, smooth * fps),
                   1e-9 * max(skel.size(), 1e-9), jit)


@dataclass
class _Foot:
    """The input heel, toe (ball) and toe-tip points (F, 3) of one foot and the heel-toe
    distance (file units; (F,) where the ball moves on the foot, ``LegChain.per_frame``)."""
    heel: np.ndarray
    toe: np.ndarray
    ht: float | np.ndarray
    mpu: float
    tip: np.ndarray | None = None

    def ht_at(self, k):
        """The heel-toe distance at the frames ``k`` (one number where the foot is rigid)."""
        return self.ht if np.ndim(self.ht) == 0 else self.ht[k]

    def span(self, lo: int, hi: int, fallback) -> tuple:
        """(horizontal heel-toe distance, unit direction (x, z)) over frames [lo, hi]."""
        return _foot_span(self.toe, self.heel, lo, hi, self.ht_at(slice(lo, hi + 1)), self.mpu, fallback)


@dataclass
class LegSolve:
    """A leg's solve at its constrained frames: the input joints there and the solution."""
    idx: np.ndarray                 # (N,) the constrained frames
    joints: LegInput                # the input joints at idx
    result: FixedPoint | None = None
    last: tuple | None = None       # (hips, ankle targets) at idx the last result was solved for and ended on


@dataclass
class Leg:
    """One leg through the clean-up: plants and targets (stages 1-2), reach, solve (3-4).
    Arrays are per frame, in file units."""
    chain: LegChain
    Gf: np.ndarray      # (F, 3, 3) input global foot rotation
    hiv: list           # heel, toe (ball) and toe-tip plants pinned, [(s, e)]
    tiv: list
    piv: list
    mh: np.ndarray      # (F,) frames where the heel / the ball / the toe tip is pinned
    mt: np.ndarray
    mp: np.ndarray
    Th: np.ndarray      # (F, 3) heel / ball / toe-tip targets (NaN where not pinned)
    Tt: np.ndarray
    Tp: np.ndarray
    Gdes: np.ndarray    # (F, 3, 3) wanted global foot rotation
    Astar: np.ndarray   # (F, 3) ankle targets (updated by each solve)
    H: np.ndarray       # (F, 3) input hip (the femur's start)
    R: np.ndarray       # (F,) reach: the hip-ankle distance allowed
    Dmax: np.ndarray    # (F,) hip-ankle distance of the straight leg
    has_l: bool         # the skeleton stores bone lengths on thigh and shin
    stretch: float      # bone stretch allowed (0 without length dofs)
    foot: _Foot         # the input's foot points
    want: np.ndarray    # (F,) the input's own hip-ankle distance, within the reach
    follow: list        # the tip plants that go on from the ball's last frame (_follow_the_ball)
    handover: tuple | None = None  # the leg's (ankles, foot rotations) they were placed from
    hips: np.ndarray | None = None  # (F, 3) the hips the ankle targets of those plants were placed from
    ball_base: np.ndarray | None = None  # (F, 3) the ball-alone frames' ankle targets as built (_ball_beside_heel)
    info: dict = field(default_factory=dict)  # report of the last solve
    solve: LegSolve | None = None

    @property
    def cons(self) -> np.ndarray:
        return self.mh | self.mt | self.mp


# --------------------------------------------------------------------------- stage 1: plant targets
def _pinnable(inp: _Input, plants: dict, part: str, pts, max_slide: float, skipped: list) -> list:
    """The plants of ``part`` the IK can pin, their short breaks not yet bridged (``_bridger``).
    A plant whose point travels further than ``max_slide`` (a dance turning on one foot, its
    path bent) is let go and reported in ``skipped``."""
    ivs = clip_intervals(plants.get(part, []), inp.F)
    far = _too_far(pts, ivs, max_slide, inp.mpu)
    skipped.extend([part, list(iv)] for iv, f in zip(ivs, far) if f)
    return [tuple(iv) for iv, f in zip(ivs, far) if not f]


def _bridger(inp: _Input):
    """``bridge(ivs, pts)``: intervals with their short breaks bridged (:func:`bridge_gaps`
    with the clean-up's limits)."""
    return partial(bridge_gaps, max_gap=inp.W, max_move=BRIDGE_M / inp.mpu, hold=HOLD_M / inp.mpu)


def _too_far(pts, ivs, max_slide: float, mpu: float) -> list:
    """Per interval: does the point slide further than ``max_slide`` (metres) in it?"""
    sl = _extents(pts, ivs, mpu)  # >= the slide (<= 1.42 x): the real slide only where it matters
    return [v > max_slide and slide(pts, [iv], mpu)[0] > max_slide for iv, v in zip(ivs, sl)]


@dataclass
class _ToePlants:
    """A foot's toe plants split by the point that holds (footplants.toe_pivots,
    :func:`forefoot_split`): per toe plant kept [whole interval, its ToePivot, ball part, tip
    part or None], and the ball plants and the tip plants the IK can pin (short breaks
    bridged) of those not let go.  A toe plant is let go as a whole."""
    side: str
    kept: list
    bridge: object
    foot: "_Foot"
    hold: float
    gone: set = field(default_factory=set)
    ball: list = field(default_factory=list)
    tip: list = field(default_factory=list)

    @classmethod
    def of(cls, inp: _Input, side: str, plants: dict, foot: _Foot, max_slide: float, skipped: list, free,
           ball_offs=None):
        """The toe plants of ``side``, the tip counting at the frames ``free`` (no heel plant
        pinned), the ball offs ``ball_offs`` where given (footplants.toe_pivots).  A toe plant
        whose ball (over the whole plant) or tip slides further than ``max_slide`` is let go."""
        from ..analysis.footplants import toe_pivots
        toe = clip_intervals(plants.get(f"{side}_toe", []), inp.F)
        bridge = _bridger(inp)
        out = cls(side, [[tuple(w), piv, None, None] for w, piv in
                         zip(toe, toe_pivots(foot.toe[:, 1], foot.tip[:, 1], toe, inp.skel, inp.fps,
                                             ball_offs=ball_offs))],
                  bridge, foot, HOLD_M / inp.mpu)
        out.resplit(free, bridge=False)  # bridged below, once the plants that slide too far are gone
        far_b = _too_far(foot.toe, toe, max_slide, inp.mpu)  # the ball over the whole plant: robust to where ball off falls
        far_t = _too_far(foot.tip, [k[3] for k in out.kept if k[3]], max_slide, inp.mpu)
        it = iter(far_t)
        far = {i for i, (k, fb) in enumerate(zip(out.kept, far_b)) if fb | (next(it) if k[3] else False)}
        skipped.extend([f"{side}_toe", list(out.kept[i][0])] for i in sorted(far))
        out.kept = [k for i, k in enumerate(out.kept) if i not in far]
        out._bridge()
        return out

    def resplit(self, free, bridge: bool = True) -> None:
        """Split each toe plant anew, the tip counting at the frames ``free``."""
        for k in self.kept:
            (s, _), piv = k[0], k[1]
            b, t = forefoot_split(self.foot.toe, self.foot.tip, s, piv, free, self.hold, k[0][1])
            k[2], k[3] = (s, b), ((b + 1, t) if t > b else None)
        if bridge:
            self._bridge()

    def _bridge(self) -> None:
        live = [k for i, k in enumerate(self.kept) if i not in self.gone]
        self.ball = self.bridge([k[2] for k in live], self.foot.toe)
        self.tip = self.bridge([k[3] for k in live if k[3]], self.foot.tip)

    def let_go(self, dropped: set, skipped: list) -> None:
        """Let go the toe plants of the ball plants ``dropped`` (indices) and report them."""
        self.let_go_plants({i for i, k in enumerate(self.kept) if i not in self.gone and
                            any(self.ball[j][0] <= k[2][0] and k[2][1] <= self.ball[j][1] for j in dropped)}, skipped)

    def let_go_plants(self, dropped: set, skipped: list) -> None:
        """Let go the toe plants ``dropped`` (indices into ``kept``) and report them."""
        new = dropped - self.gone
        skipped.extend([f"{self.side}_toe", list(self.kept[i][0])] for i in sorted(new))
        if new:  # (none: the bridged plants stay as they are)
            self.gone |= new
            self._bridge()

    def forefoot(self, foot: "_Foot", w: tuple, a: int, b: int) -> float:
        """How far the point holding the forefoot travels over [a, b] of the toe plant ``w``
        (the ball over its part, the tip over its part): the larger horizontal extent."""
        _, _, bp, tp = next(k for k in self.kept if k[0] == w)
        runs = [(pts, max(a, q[0]), min(b, q[1])) for pts, q in ((foot.toe, bp), (foot.tip, tp)) if q]
        return max([_extents(pts, [(lo, hi)])[0] for pts, lo, hi in runs if lo <= hi] or [0.0])


def _spin_verdict(foot: _Foot, hv, tv, a: int, b: int, toes: "_ToePlants" = None):
    """The foot spinning about one of its points while the heel and the forefoot are both
    held (a dancer turning on the heel or the ball; the foot swung round on the toe tip under
    a heel plant) cannot be pinned at both: the point travelling round the other (the heel, or
    the forefoot's: the ball, then the toe tip) is let go.  Judged on the input alone, before
    any target is placed from another.  ``tv`` a toe plant of ``toes`` (without: the ball)."""
    fv = (foot.toe[a:b + 1] - foot.heel[a:b + 1])[:, [0, 2]]
    flat = np.hypot(fv[:, 0], fv[:, 1]) > 0.5 * foot.ht_at(slice(a, b + 1))  # its heading is defined
    if flat.sum() >= 2 and np.ptp(np.unwrap(np.arctan2(fv[flat, 1], fv[flat, 0]))) > np.radians(PIVOT_TURN_DEG):
        fore = _extents(foot.toe, [(a, b)])[0] if toes is None else toes.forefoot(foot, tv, a, b)
        return "heel" if _extents(foot.heel, [(a, b)])[0] > fore else "toe"
    return None


def _join_verdict(foot: _Foot, Th, Tt, hv, tv, a: int, b: int):
    """Heel and toe targets the foot cannot join: over the overlap [a, b] the targets'
    horizontal distance must be the foot's own, up to its roll (a toe plant spanning two heel
    plants that slid apart cannot keep both).  The shorter plant of such a pair is let go."""
    mpu = foot.mpu
    dt = np.hypot(Tt[a:b + 1, 0] - Th[a:b + 1, 0], Tt[a:b + 1, 2] - Th[a:b + 1, 2])
    dy = Tt[a:b + 1, 1] - Th[a:b + 1, 1]
    lift = np.abs(_roll_heights(dt, dy, foot.ht_at(slice(a, b + 1)), 0.5 * ROLL_M / mpu, np.where(dy < 0, -1.0, 1.0)) - dy).max()
    hz_in = np.hypot(foot.toe[a:b + 1, 0] - foot.heel[a:b + 1, 0], foot.toe[a:b + 1, 2] - foot.heel[a:b + 1, 2])
    if max(lift, np.abs(dt - hz_in).max()) > LIFT_M / mpu:
        return "heel" if hv[1] - hv[0] <= tv[1] - tv[0] else "toe"
    return None


def _drop_pairs(hiv: list, toes: "_ToePlants", verdict, side: str, skipped: list, whole: bool = False, given=()) -> None:
    """Let go the heel and toe plants ``verdict`` rejects (see :func:`_pairs_to_drop`; judged
    against the toe plants' ball plants, or with ``whole`` against the whole toe plants;
    ``given`` the caller's heel plants, reported for the bridged ones let go)."""
    live = [k[0] for i, k in enumerate(toes.kept) if i not in toes.gone]
    drop_h, drop_t = _pairs_to_drop(hiv, live if whole else toes.ball, verdict)
    if whole:  # indices into the live plants -> into kept
        idx = [i for i in range(len(toes.kept)) if i not in toes.gone]
        drop_t = {idx[j] for j in drop_t}
    _let_go(hiv, drop_h, f"{side}_heel", skipped, given)
    (toes.let_go_plants if whole else toes.let_go)(drop_t, skipped)


def _plant_targets(inp: _Input, foot: _Foot, hiv: list, tiv: list) -> tuple:
    """(F, 3) heel and toe targets, NaN outside the plants: horizontally the point's place in
    the still part of its plant, vertically the input's own height frame by frame (pinning a
    height would pull the foot into the floor at heel-off and foot-flat).  A plant that
    already holds keeps its positions, so a cleaned motion is a fixed point.  Heel first: the
    toe plants are placed from the heels, then the heels the toes overlap from the toes."""
    hold = HOLD_M / inp.mpu
    h_xz = _still_xz(foot.heel, hiv, inp.fps)
    h_ok = [v <= hold for v in _extents(foot.heel, hiv)]  # >= the slide: cheap and conservative
    Th = np.full((inp.F, 3), np.nan)
    Tt = np.full((inp.F, 3), np.nan)
    for (s, e), m, ok in zip(hiv, h_xz, h_ok):
        Th[s:e + 1] = foot.heel[s:e + 1]
        if not ok:
            Th[s:e + 1, 0], Th[s:e + 1, 2] = m
    placed, held_t = _toe_targets(inp, foot, Tt, tiv, hiv, h_xz, h_ok)
    moved = _heels_from_toes(foot, Th, Tt, placed, hiv, h_xz)
    _held_toes_follow(foot, Tt, held_t, moved, hiv, h_xz)
    return Th, Tt


def _toe_targets(inp: _Input, foot: _Foot, Tt, tiv, hiv, h_xz, h_ok) -> tuple:
    """Fill the toe targets ``Tt``.  A toe plant that holds keeps its positions, unless it
    overlaps a heel plant that does not (the heel is put at its still place: kept where it
    was, the toe would pull the foot's two points apart); such a toe, and one that slides, is
    put at the foot's heel-toe distance from the target of the heel plant it overlaps most.  Returns (the toe plants so placed, as (interval,
    target (x, z), heel index, overlap start, end); the toe plants that hold)."""
    hold = HOLD_M / inp.mpu
    placed, held = [], []
    for (s, e), m, ok in zip(tiv, _still_xz(foot.toe, tiv, inp.fps), [v <= hold for v in _extents(foot.toe, tiv)]):
        if ok and not any(min(e, he) >= max(s, hs) and not hok for (hs, he), hok in zip(hiv, h_ok)):
            Tt[s:e + 1] = foot.toe[s:e + 1]
            held.append((s, e))
            continue
        best, ov, bi = None, 0, None
        for i, ((hs, he), hm, hok) in enumerate(zip(hiv, h_xz, h_ok)):
            o = min(e, he) - max(s, hs) + 1
            if o > ov and not hok:
                best, ov, bi, lo, hi = hm, o, i, max(s, hs), min(e, he)
        if best is not None:
            hz, u = foot.span(lo, hi, m - best)
            m = best + hz * u
            placed.append(((s, e), m, bi, lo, hi))
        Tt[s:e + 1] = foot.toe[s:e + 1]
        Tt[s:e + 1, 0], Tt[s:e + 1, 2] = m
    return placed, held


def _heels_from_toes(foot: _Foot, Th, Tt, placed: list, hiv: list, h_xz: list) -> dict:
    """Place the other heel plants each placed toe plant overlaps from its target, at the
    foot's heel-toe distance (the foot rocking back onto its heel: the toe held through both
    keeps one place), also those that hold (a one-frame plant always does).  In time order,
    so along a chain of plants handing over to each other a toe whose heel was moved follows
    it; never a heel an earlier toe was placed from (its target would go stale).  Returns
    {heel index: its new target (x, z)}."""
    moved: dict = {}
    used: set = set()
    for (s, e), m, bi, lo, hi in placed:
        if bi in moved:
            hz, u = foot.span(lo, hi, m - moved[bi])
            m = moved[bi] + hz * u
            Tt[s:e + 1, 0], Tt[s:e + 1, 2] = m
        used.add(bi)
        for i, (hs, he) in enumerate(hiv):
            a, b = max(s, hs), min(e, he)
            if i in used or i in moved or b < a:
                continue
            hz, u = foot.span(a, b, m - np.asarray(h_xz[i]))
            moved[i] = m - hz * u
            Th[hs:he + 1] = foot.heel[hs:he + 1]
            Th[hs:he + 1, 0], Th[hs:he + 1, 2] = moved[i]
    return moved


def _held_toes_follow(foot: _Foot, Tt, held: list, moved: dict, hiv: list, h_xz: list) -> None:
    """A toe plant that holds next to a heel :func:`_heels_from_toes` moved follows it (kept
    where it was, the moved heel would slide; in a cleaned motion nothing moves)."""
    for s, e in held:
        for i, mv in moved.items():
            hs, he = hiv[i]
            a, b = max(s, hs), min(e, he)
            if b >= a:
                hz, u = foot.span(a, b, mv - np.asarray(h_xz[i]))
                Tt[s:e + 1, 0], Tt[s:e + 1, 2] = mv + hz * u
                break


def _join_heel_and_toe(inp: _Input, foot: _Foot, Th, Tt, mh, mt) -> None:
    """Where heel and toe are both held, put the two targets at the foot's heel-toe distance,
    each moved by half the mismatch along their line (the foot's roll: a fraction of a
    millimetre).  A roll too large for that (a plant running into heel-off) is capped first:
    the higher point moves vertically until the mismatch is at most ROLL_M / 2 either way.
    What this moves is eased out into the frames next to them where one point is held alone."""
    both = mh & mt
    if not both.any():
        return
    Th0, Tt0 = Th.copy(), Tt.copy()
    b = np.flatnonzero(both)
    hzv = np.hypot(Tt[b, 0] - Th[b, 0], Tt[b, 2] - Th[b, 2])
    dy = Tt[b, 1] - Th[b, 1]
    sgn = np.where(dy < 0, -1.0, 1.0)
    dyc = _roll_heights(hzv, dy, foot.ht_at(b), 0.5 * ROLL_M / inp.mpu, sgn)
    fix = dyc != dy
    up = fix & (sgn > 0)  # the toe is the higher point
    Tt[b[up], 1] = Th[b[up], 1] + dyc[up]
    dn = fix & (sgn < 0)
    Th[b[dn], 1] = Tt[b[dn], 1] - dyc[dn]
    dv = Tt[both] - Th[both]
    dl = _norm(dv)
    u = dv / np.maximum(dl, 1e-300)[:, None]
    half = (0.5 * (dl - foot.ht_at(both)))[:, None] * u
    Th[both] += half
    Tt[both] -= half
    for T, T0, alone in ((Th, Th0, mh & ~mt), (Tt, Tt0, mt & ~mh)):
        if alone.any():
            delta = np.where(both[:, None], T - T0, 0.0)
            T[alone] += blend_values(delta, both, inp.W)[alone]


# --------------------------------------------------------------------------- stage 2: ankle targets, pivots
def _wanted_foot(inp: _Input, foot: _Foot, Gf, Th, Tt, both) -> np.ndarray:
    """(F, 3, 3) the wanted foot rotation: where heel and toe are both held, the smallest
    rotation turning the foot's heel-toe line onto the targets' line, blended in and out."""
    if not both.any():
        return Gf
    qd = np.tile(IDENTITY_QUAT, (inp.F, 1))
    b = np.flatnonzero(both)
    qd[b] = matrices_to_quats(swing_matrices((foot.toe - foot.heel)[b], (Tt - Th)[b]))
    return np.matmul(quats_to_matrices(blend_quats(qd, both, inp.W)), Gf)


def _ease_from(mask, width: float) -> np.ndarray:
    """(F,) 0 at the frames ``mask``, easing (smoothstep) to 1 ``width`` frames away from them."""
    return _by_mask(_ease_from_mask, mask, width)


def _ease_from_mask(mask, width: float) -> np.ndarray:
    F = mask.size
    prev = np.maximum.accumulate(np.where(mask, np.arange(F), -10 * F - 10))
    nxt = np.minimum.accumulate(np.where(mask, np.arange(F), 11 * F + 10)[::-1])[::-1]
    return _smoothstep(np.minimum(np.arange(F) - prev, nxt - np.arange(F)) / (width + 1.0))


def _pivot_ramp(inp: _Input, mh, hand_over=None) -> np.ndarray:
    """(F,) how far a foot held on one point turns about it, from 0 (held rigidly: the
    rigid place) to 1 (the input's own hip-ankle distance): 0 at the heel plants, easing in
    over twice the blend window; and with ``hand_over`` (the frames of the other toe point:
    the tip's for the ball, the ball's and heel's for the tip), 0 there too, easing in over
    one blend window, so the foot goes from the ball to the tip as the input's does."""
    ramp = _ease_from(mh, 2 * inp.W)
    return ramp if hand_over is None else np.minimum(ramp, _ease_from(hand_over, inp.W))


def _pivot_about_toe(inp: _Input, c: LegChain, Astar, mh, mt, Tt, H, Dnow, R, offset=None, hand_over=None) -> None:
    """Ankle targets where the toe is held alone (the roll before ball off, a toe-first
    landing; with ``offset`` = the chain's tip offset, the pivot on the toe tip before toe
    off): the foot turns about the held point, so the ankle goes where the foot's length
    around its target meets the input's own hip-ankle distance, nearest the rigid place
    (followed rigidly, a straight leg at toe-off bends the knee or pulls the root down).  Next
    to a heel plant (and the ``hand_over`` frames) the distance eases from the rigid one
    (:func:`_pivot_ramp`)."""
    offset = c.toe_offset if offset is None else offset
    toe_only = mt & ~mh
    if not toe_only.any():
        return
    k = np.flatnonzero(toe_only)
    Drig = _norm(Astar[k] - H[k])
    ramp = _pivot_ramp(inp, mh, hand_over)[k]
    want = np.minimum(Dnow[k], R[k])
    r2 = Drig + ramp * (want - Drig)
    Astar[k] = _pivot_ankle(Tt[k], np.linalg.norm(offset_at(offset, k), axis=-1), H[k], r2, Astar[k],
                            rmax=np.maximum(R[k], r2), jit=inp.jit)


def _build_leg(inp: _Input, c: LegChain, plants: dict, max_slide: float, margin: float,
               max_stretch: float, skipped: LetGo, ball_offs: dict | None = None) -> Leg:
    """Stages 1 and 2 for one leg: the plants it can pin, their targets, the ankle targets
    and the reach (never less than the input's own extension: a walk's stance leg is all but
    straight, and allowing less lowers the root through every stance; else ``margin`` of the
    straight leg)."""
    Gf = inp.G[:, c.foot if c.foot is not None else c.tibia]
    A = inp.P[:, c.tibia]
    foot = _Foot(A + rotate(Gf, c.heel_offset), A + rotate(Gf, c.toe_offset), np.linalg.norm(c.toe_offset - c.heel_offset, axis=-1),
                 inp.mpu, A + rotate(Gf, c.tip_offset))
    skipped.because(f"it slides more than {100 * max_slide:.0f} cm")
    hiv = _pinnable(inp, plants, f"{c.side}_heel", foot.heel, max_slide, skipped)
    bridge = _bridger(inp)
    bridged = bridge(hiv, foot.heel)
    toes = _ToePlants.of(inp, c.side, plants, foot, max_slide, skipped, ~intervals_to_mask(bridged, inp.F),
                         (ball_offs or {}).get(c.side))
    skipped.because("the foot spins on it")
    given, n_given = [tuple(iv) for iv in clip_intervals(plants.get(f"{c.side}_heel", []), inp.F)], len(hiv)
    # the foot spinning on a heel plant is judged on the plants as given, then again once their
    # breaks are bridged: a plant let go does not depend on whether a neighbour is bridged to it
    spin = partial(_spin_verdict, foot, toes=toes)
    _drop_pairs(hiv, toes, spin, c.side, skipped, whole=True, given=given)
    let_go = len(hiv) < n_given
    hiv = bridge(hiv, foot.heel) if let_go else bridged
    n_bridged = len(hiv)
    _drop_pairs(hiv, toes, spin, c.side, skipped, whole=True, given=given)
    if let_go or len(hiv) < n_bridged:  # where a heel let go no longer holds, the tip may
        toes.resplit(~intervals_to_mask(hiv, inp.F))
    tiv, n_heels = toes.ball, len(hiv)
    Th, Tt = _plant_targets(inp, foot, hiv, tiv)
    skipped.because("its heel and toe targets are too far apart for the foot")
    _drop_pairs(hiv, toes, partial(_join_verdict, foot, Th, Tt), c.side, skipped, given=given)
    if toes.ball is not tiv or len(hiv) < n_heels:  # plants let go: the targets of those that remain
        tiv = toes.ball
        Th, Tt = _plant_targets(inp, foot, hiv, tiv)
    mh, mt = intervals_to_mask(hiv, inp.F), intervals_to_mask(tiv, inp.F)
    mp = intervals_to_mask(toes.tip, inp.F) & ~mh & ~mt  # the tip where no heel (nor a bridged ball) holds
    piv = [tuple(iv) for iv in mask_to_intervals(mp)]
    Th[~mh] = np.nan  # the targets of the plants let go
    Tt[~mt] = np.nan
    _join_heel_and_toe(inp, foot, Th, Tt, mh, mt)
    Gdes = _wanted_foot(inp, foot, Gf, Th, Tt, mh & mt)
    Astar = np.where(mh[:, None], Th - rotate(Gdes, c.heel_offset), Tt - rotate(Gdes, c.toe_offset))
    H = inp.S[:, c.femur]
    Dnow = _norm(A - H)
    Dmax = reach(inp.skel, c, inp.ch[:, c.knee_col] if c.knee_kind == "hinge" else np.zeros(inp.F))
    R = np.maximum(margin * Dmax, np.minimum(Dnow, Dmax))
    _pivot_about_toe(inp, c, Astar, mh, mt, Tt, H, Dnow, R)
    Tp, follow = _tip_targets(inp, foot, piv, (mh, mt), (Th, Tt))
    Astar[mp] = Tp[mp] - rotate(Gdes[mp], c.take(mp).tip_offset)
    alone = mp & ~intervals_to_mask(follow, inp.F)  # the tip plants that do not go on from a held point
    _pivot_about_toe(inp, c, Astar, mh, alone, Tp, H, Dnow, R, offset=c.tip_offset)
    joints = inp.skel.joints
    has_l = "l" in joints[c.femur].dofs and "l" in joints[c.tibia].dofs
    leg = Leg(c, Gf, hiv, tiv, piv, mh, mt, mp, Th, Tt, Tp, Gdes, Astar, H, R, Dmax, has_l,
              max_stretch if has_l else 0.0, foot, np.minimum(Dnow, R), follow)
    if _heel_ends(leg).size:
        leg.ball_base = Astar.copy()
    if follow:  # a first placement from the ankle targets (the passes place them from the solved legs)
        k = np.array([s - 1 for s, _ in follow])
        ball = rotate(Gdes[k], c.take(k).toe_offset)
        aim = np.where(mt[k][:, None], np.nan_to_num(Tt[k]) - Astar[k], ball)
        _follow_the_ball(inp, leg, (Astar[k], np.matmul(swing_matrices(ball, aim), Gdes[k])), H)
    return leg


def _tip_targets(inp: _Input, foot: _Foot, piv: list, masks, targets) -> tuple:
    """(F, 3) toe-tip targets, NaN outside the tip plants: a tip plant that holds keeps its
    positions, one that slides is put at its still place, vertically the input's own height
    frame by frame; and the tip plants that follow a held ball or heel (``masks``, their
    ``targets``) and are to go on from it (:func:`_follow_the_ball`): all but those where that
    point is at its own place at the hand-over and the tip already holds (a cleaned motion is
    a fixed point)."""
    hold = HOLD_M / inp.mpu
    Tp = np.full((inp.F, 3), np.nan)
    follow = []
    for (s, e), m, ok in zip(piv, _still_xz(foot.tip, piv, inp.fps), [v <= hold for v in _extents(foot.tip, piv)]):
        Tp[s:e + 1] = foot.tip[s:e + 1]
        if not ok:
            Tp[s:e + 1, 0], Tp[s:e + 1, 2] = m
        k = s - 1
        held = [(T, p) for msk, T, p in zip(masks, targets, (foot.heel, foot.toe)) if k >= 0 and msk[k]]
        if held and not (ok and all(_norm(T[k] - p[k]) <= inp.tol for T, p in held)):
            follow.append((s, e))
    return Tp, follow


def _follow_the_ball(inp: _Input, leg: "Leg", poses: tuple, H, which=None) -> None:
    """The tip plants ``leg.follow`` (the pivot after ball off) go on from the frame k before
    them (the ball's last, or the heel's), the leg there in ``poses`` (ankles (n, 3), foot
    rotations (n, 3, 3)): the tip is pinned where that foot has it, and the foot's rotation
    goes on from that foot, turning as the input's (the turn about the ball may have changed
    the foot's pitch by degrees: pinned where the input's foot has it, the foot would jump);
    the tip's height puts the free ball at the input's own height (its rise reads ball off).
    The ankle targets turn about the tip at the hip-ankle distance from the hips ``H``
    (F, 3: the input's, then those the root placement moved, so the foot's turn, not the
    knee, takes up the root's move) of the leg at k, its gap to the wanted distance easing
    out as the ball's would have (:func:`_pivot_ramp`), over one blend window at least.  Vectorised over the plants' frames; ``which``: the
    plants to place (indices into ``leg.follow``; default all), their poses kept in
    ``leg.handover``."""
    c, foot = leg.chain, leg.foot
    which = np.arange(len(leg.follow)) if which is None else np.asarray(which)
    ank, G = poses[0][which], poses[1][which]
    if leg.handover is None:
        leg.handover = (poses[0].copy(), poses[1].copy())
        leg.hips = H.copy()
    leg.handover[0][which], leg.handover[1][which] = ank, G
    plants = [leg.follow[i] for i in which]
    plant = np.concatenate([np.full(e - s + 1, i) for i, (s, e) in enumerate(plants)])
    fr = np.concatenate([np.arange(s, e + 1) for s, e in plants])
    k = np.array([s - 1 for s, _ in plants])
    leg.hips[fr], leg.hips[k] = H[fr], H[k]
    turn = np.matmul(G, np.transpose(leg.Gf[k], (0, 2, 1)))  # hand-over foot = turn @ the input's
    Gt = np.matmul(turn[plant], leg.Gf[fr])
    ck, cf = c.take(k), c.take(fr)
    tip = ank + rotate(G, ck.tip_offset)
    leg.Tp[fr] = tip[plant]
    leg.Tp[fr, 1] = foot.toe[fr, 1] + rotate(Gt, cf.tip_offset - cf.toe_offset)[:, 1]
    rigid = leg.Tp[fr] - rotate(Gt, cf.tip_offset)
    ramp = _pivot_ramp(inp, leg.mh)
    left = np.minimum((1.0 - ramp[fr]) / np.maximum(1.0 - ramp[k], 1e-12)[plant], 1.0)
    left = np.maximum(left, 1.0 - _smoothstep((fr - k[plant]) / (inp.W + 1.0)))  # at least over a blend window
    r2 = leg.want[fr] + (_norm(ank - H[k]) - leg.want[k])[plant] * left
    leg.Astar[fr] = _pivot_ankle(leg.Tp[fr], np.linalg.norm(cf.tip_offset, axis=-1), H[fr], r2, rigid,
                                 rmax=np.maximum(leg.R[fr], r2), jit=inp.jit)


# --------------------------------------------------------------------------- stage 3: root placement
def _root_need(legs: list, d, strict, jit: bool = True) -> np.ndarray:
    """(F, 3) the smallest extra root translation (on top of ``d``) putting every constrained
    hip within reach of its ankle target, PLACE_MARGIN inside the reach: the root is lowered
    first (that keeps the edited path exactly), then moved by the smallest translation.
    Frames out of reach by less than REACH_SLACK leg lengths get none, unless ``strict`` (the
    leg solve missed its target there, and only the root can bring it in).  ``jit``: the
    compiled kernel (the same per frame; this numpy code is its reference)."""
    Lg, Rg = legs
    if jit and HAVE_JIT:
        e = np.empty((len(d), 3))
        f64 = partial(np.ascontiguousarray, dtype=np.float64)
        _root_need_kernel(f64(Lg.Astar), f64(Lg.H), f64(Lg.R), np.ascontiguousarray(Lg.cons), f64(Rg.Astar),
                          f64(Rg.H), f64(Rg.R), np.ascontiguousarray(Rg.cons), f64(d), np.ascontiguousarray(strict),
                          1.0 - PLACE_MARGIN, 1.0 + REACH_SLACK, e)
        return e
    c1 = np.where(Lg.cons[:, None], Lg.Astar - Lg.H - d, 0.0)
    c2 = np.where(Rg.cons[:, None], Rg.Astar - Rg.H - d, 0.0)
    inner = 1.0 - PLACE_MARGIN
    drop = np.maximum(_vertical_need(c1, Lg.R * inner, Lg.cons), _vertical_need(c2, Rg.R * inner, Rg.cons))
    ev = np.zeros_like(c1)
    ev[:, 1] = -drop
    e = ev + min_norm_in_balls(c1 - ev, Lg.R * inner, Lg.cons, c2 - ev, Rg.R * inner, Rg.cons)
    ok = ((~Lg.cons) | (_norm(c1) <= Lg.R * (1 + REACH_SLACK))) & \
         ((~Rg.cons) | (_norm(c2) <= Rg.R * (1 + REACH_SLACK))) & ~strict
    e[ok] = 0.0
    return e


# _root_need compiled: the root placement asks it ~11 times a clean-up, each some 40 numpy
# calls on (F, 3) arrays (what a drag step paid: ~2 ms); per frame it is a few dozen scalars.
# The same steps as _vertical_need and min_norm_in_balls, frame by frame, on scalars (small
# arrays per frame cost more than the maths, and compile slowly).
@_njit
def _vertical_need_1(cx, cy, cz, r, active):
    rho2 = cx * cx + cz * cz
    if not active or rho2 + cy * cy <= r * r:
        return 0.0
    need = -np.sqrt(max(r * r - rho2, 0.0)) - cy if rho2 < r * r else 0.0
    return max(need, 0.0)


@_njit
def _two_balls_1(x1, y1, z1, R1, x2, y2, z2, R2):
    """min_norm_in_balls where both balls (centres (x, y, z), radii R) are active: one frame."""
    tol = 1e-9
    n1 = np.sqrt(x1 * x1 + y1 * y1 + z1 * z1)
    k1 = max(0.0, 1.0 - R1 / max(n1, 1e-300))
    p1x, p1y, p1z = x1 * k1, y1 * k1, z1 * k1
    n2 = np.sqrt(x2 * x2 + y2 * y2 + z2 * z2)
    k2 = max(0.0, 1.0 - R2 / max(n2, 1e-300))
    p2x, p2y, p2z = x2 * k2, y2 * k2, z2 * k2
    ok1 = np.sqrt((p1x - x2) ** 2 + (p1y - y2) ** 2 + (p1z - z2) ** 2) <= R2 + tol * (1.0 + R2)
    ok2 = np.sqrt((p2x - x1) ** 2 + (p2y - y1) ** 2 + (p2z - z1) ** 2) <= R1 + tol * (1.0 + R1)
    if ok1 and (not ok2 or np.sqrt(p1x * p1x + p1y * p1y + p1z * p1z) <= np.sqrt(p2x * p2x + p2y * p2y + p2z * p2z)):
        return p1x, p1y, p1z
    if ok1 or ok2:
        return p2x, p2y, p2z
    dx, dy, dz = x2 - x1, y2 - y1, z2 - z1
    dl = max(np.sqrt(dx * dx + dy * dy + dz * dz), 1e-300)
    nx, ny, nz = dx / dl, dy / dl, dz / dl
    if dl >= R1 + R2:  # the balls do not meet: the gap's point in proportion to the radii
        f = dl * R1 / max(R1 + R2, 1e-300)
        return x1 + nx * f, y1 + ny * f, z1 + nz * f
    a = (dl * dl + R1 * R1 - R2 * R2) / (2.0 * dl)
    h = np.sqrt(max(R1 * R1 - a * a, 0.0))
    mx, my, mz = x1 + a * nx, y1 + a * ny, z1 + a * nz
    sm = -mx * nx + -my * ny + -mz * nz
    wx, wy, wz = -mx - sm * nx, -my - sm * ny, -mz - sm * nz
    if not np.sqrt(wx * wx + wy * wy + wz * wz) > 1e-12:  # n x y, or n x x
        wx, wy, wz = -nz, 0.0, nx
        if not np.sqrt(wx * wx + wy * wy + wz * wz) > 1e-9:
            wx, wy, wz = 0.0, nz, -ny
    wl = max(np.sqrt(wx * wx + wy * wy + wz * wz), 1e-300)
    return mx + h * (wx / wl), my + h * (wy / wl), mz + h * (wz / wl)


@_njit
def _root_need_kernel(A1, H1, R1, a1, A2, H2, R2, a2, d, strict, inner, slack, e):
    for f in range(d.shape[0]):
        x1 = A1[f, 0] - H1[f, 0] - d[f, 0] if a1[f] else 0.0
        y1 = A1[f, 1] - H1[f, 1] - d[f, 1] if a1[f] else 0.0
        z1 = A1[f, 2] - H1[f, 2] - d[f, 2] if a1[f] else 0.0
        x2 = A2[f, 0] - H2[f, 0] - d[f, 0] if a2[f] else 0.0
        y2 = A2[f, 1] - H2[f, 1] - d[f, 1] if a2[f] else 0.0
        z2 = A2[f, 2] - H2[f, 2] - d[f, 2] if a2[f] else 0.0
        ok = not strict[f]
        if a1[f] and not np.sqrt(x1 * x1 + y1 * y1 + z1 * z1) <= R1[f] * slack:
            ok = False
        if a2[f] and not np.sqrt(x2 * x2 + y2 * y2 + z2 * z2) <= R2[f] * slack:
            ok = False
        e[f, 0] = e[f, 1] = e[f, 2] = 0.0
        if ok or not (a1[f] or a2[f]):
            continue
        r1, r2 = R1[f] * inner, R2[f] * inner
        drop = max(_vertical_need_1(x1, y1, z1, r1, a1[f]), _vertical_need_1(x2, y2, z2, r2, a2[f]))
        y1, y2 = y1 + drop, y2 + drop
        if a1[f] and a2[f]:
            px, py, pz = _two_balls_1(x1, y1, z1, r1, x2, y2, z2, r2)
        else:  # one ball: its point nearest the origin
            x, y, z, r = (x1, y1, z1, r1) if a1[f] else (x2, y2, z2, r2)
            k = max(0.0, 1.0 - r / max(np.sqrt(x * x + y * y + z * z), 1e-300))
            px, py, pz = x * k, y * k, z * k
        e[f, 0], e[f, 1], e[f, 2] = px, py - drop, pz


def _root_step(inp: _Input, legs: list, d_prev, strict, anycons) -> np.ndarray:
    """(F, 3) what this pass adds to the root translation ``d_prev``: what the ankle targets
    still need, smoothed (only what is added: smoothing the whole translation again widens
    it), re-projected after each smoothing, eased out where no foot is constrained."""
    x = _root_need(legs, d_prev, strict, inp.jit)
    if inp.sigma > 0 and np.any(x):
        x = smooth_envelope(x, inp.sigma)
        for _ in range(3):
            x = x + _root_need(legs, d_prev + x, strict, inp.jit)
            x = smooth_envelope(x, inp.sigma / 2.0)
    x = x + _root_need(legs, d_prev + x, strict, inp.jit)
    if not anycons.all() and anycons.any():
        ip, wp, inx, wn = ease_weights(anycons, inp.W)
        x = x * np.where(anycons, 1.0, np.clip(wp + wn, 0.0, 1.0))[:, None]
    elif not anycons.any():
        x = np.zeros((inp.F, 3))
    return x


# --------------------------------------------------------------------------- stage 4: leg solve
def _solve_leg(inp: _Input, leg: Leg, d, passes: int, strict) -> bool:
    """Solve ``leg`` at its constrained frames with the hips moved by ``d``: the frames where
    the heel or the ball is held, then (the tip plants placed from the solved hand-overs,
    :func:`_follow_the_ball`) those where the toe tip is; in a later pass only the frames
    whose hips or ankle targets the pass changed (the others would solve the same).  Its
    ankle targets become those the solve ended on (where a target stayed out of reach: the
    place the ankle needs).  Frames still missing by more than 1e3 tol are marked in
    ``strict`` for the root placement; returns False when there are any."""
    c = leg.chain
    idx = np.flatnonzero(leg.cons)
    info = leg.info = {"constrained_frames": int(idx.size), "stretch_needed_max": 1.0, "stretch_used_max": 1.0,
                       "iterations": 0, "max_error_m": 0.0, "passes": passes, "tip_frames": int(leg.mp.sum())}
    if idx.size == 0:
        return True
    if leg.solve is None:
        leg.solve = LegSolve(idx, LegInput.at(c, inp.G, inp.ch, idx))
    Hd = leg.H + d
    tip = leg.mp[idx]
    rows = np.flatnonzero(~tip)
    ends = _heel_ends(leg)
    if ends.size:  # the heel frames first, the ball alone going on from them
        heel = leg.mh[idx[rows]]
        parts = [_solve_group(inp, leg, c, idx, rows[heel], Hd)]
        _ball_beside_heel(inp, leg, idx, parts[0], Hd, ends)
        parts.append(_solve_group(inp, leg, c, idx, rows[~heel], Hd))
    else:
        parts = [_solve_group(inp, leg, c, idx, rows, Hd)]
    if tip.any():
        if leg.follow:
            at = rows[np.searchsorted(idx[rows], [s - 1 for s, _ in leg.follow])]
            held = FixedPoint.combine(parts, idx.size)  # (its tip rows are not filled: not read)
            ank, G = foot_pose(inp.skel, c, leg.solve.joints.take(at), Hd[idx[at]], _take(held, at))
            moved = (_norm(ank - leg.handover[0]) > inp.tol) | (np.abs(G - leg.handover[1]).max(axis=(1, 2)) > 1e-12)
            moved |= [bool(np.any(Hd[s - 1:e + 1] != leg.hips[s - 1:e + 1])) for s, e in leg.follow]
            if moved.any():  # the hand-overs the solve moved, the plants whose hips moved (a later pass: near the root's change)
                _follow_the_ball(inp, leg, (ank, G), Hd, np.flatnonzero(moved))
        parts.append(_solve_group(inp, leg, c.on_tip(), idx, np.flatnonzero(tip), Hd))
    res = leg.solve.result = FixedPoint.combine(parts, idx.size)
    leg.solve.last = (Hd[idx], res.ankle.copy())
    err = float(res.err.max())
    info["iterations"] = res.iterations
    info["max_error_m"] = err * inp.mpu
    info["stretch_used_max"] = float(res.sol.stretch.max())
    info["stretch_needed_max"] = float(max(1.0, (_norm(leg.Astar[idx] - Hd[idx]) / np.maximum(leg.Dmax[idx], 1e-300)).max()))
    leg.Astar[idx] = res.ankle
    if err > 1e3 * inp.tol:
        strict[idx[res.err > 1e3 * inp.tol]] = True
        return False
    return True


def _ball_alone(leg: Leg) -> np.ndarray:
    """(F,) the frames where the ball is held and neither the heel nor the toe tip is."""
    return leg.mt & ~leg.mh & ~leg.mp


def _heel_ends(leg: Leg) -> np.ndarray:
    """The frames where the heel is held next to a frame where the ball is held alone."""
    alone = _ball_alone(leg)
    near = np.zeros_like(alone)
    near[:-1] |= alone[1:]
    near[1:] |= alone[:-1]
    return np.flatnonzero(leg.mh & near)


def _ball_beside_heel(inp: _Input, leg: Leg, idx, heel: tuple, Hd, ends) -> None:
    """The ball held alone next to a heel plant goes on from the foot solved at the heel's
    last (or first) frame, the difference to the wanted foot eased out over a blend window:
    with heel and ball both held, a 2-dof foot (no twist) rolls about the heel-ball line as the
    solve can make it, not as wanted, and the ankle would jump where one of them is let go.
    ``heel``: (rows, FixedPoint) of the heel frames' solve."""
    rows, fp = heel
    at = np.searchsorted(idx[rows], ends)
    _, G = foot_pose(inp.skel, leg.chain, leg.solve.joints.take(rows[at]), Hd[ends], _take(fp, at))
    met = fp.err[at] <= 1e3 * inp.tol  # a missed solve (out of reach: a later pass) is no foot to go on from
    q = np.tile(IDENTITY_QUAT, (inp.F, 1))
    q[ends[met]] = matrices_to_quats(np.matmul(G[met], np.transpose(leg.Gdes[ends[met]], (0, 2, 1))))
    mask = np.zeros(inp.F, dtype=bool)
    mask[ends] = True
    b = np.flatnonzero(_ball_alone(leg))
    turn = quats_to_matrices(blend_quats(q, mask, inp.W)[b])
    leg.Astar[b] = leg.Tt[b] + rotate(turn, leg.ball_base[b] - leg.Tt[b])


def _solve_group(inp: _Input, leg: Leg, c: LegChain, idx, rows, Hd) -> tuple:
    """(rows, FixedPoint of those rows): the solve of the constrained frames ``idx[rows]``
    (one toe point, the chain ``c``'s), re-using the last pass's result where neither the
    hips nor the ankle targets changed since."""
    if leg.solve.result is None or not rows.size:
        return rows, _solve_rows(inp, leg, c, idx, rows, Hd)
    H0, A0 = leg.solve.last
    f = idx[rows]
    stale = np.any(Hd[f] != H0[rows], axis=1) | np.any(leg.Astar[f] != A0[rows], axis=1)
    if stale.all():
        return rows, _solve_rows(inp, leg, c, idx, rows, Hd)
    old = _take(leg.solve.result, rows)
    if not stale.any():
        return rows, old
    new = _solve_rows(inp, leg, c, idx, rows[stale], Hd)
    return rows, FixedPoint.combine([(np.flatnonzero(~stale), _take(old, ~stale)), (np.flatnonzero(stale), new)], rows.size)


def _solve_rows(inp: _Input, leg: Leg, c: LegChain, idx, rows, Hd) -> FixedPoint:
    """The fixed-point leg solve at the constrained frames ``idx[rows]`` with the chain ``c``
    (its toe point the ball, or the toe tip), the hips at ``Hd``."""
    f = idx[rows]
    tip = leg.mp[f]
    mt = leg.mt[f] | tip
    Tt = np.where(tip[:, None], leg.Tp[f], leg.Tt[f])
    A = leg.Astar[f].copy()
    c = c.take(f)
    v = rotate(leg.Gdes[f], unit(c.toe_offset))
    # the foot is aimed at the toe target wherever the toe is held (a toe held alone keeps
    # this first aim: re-aimed, the ankle wanders round the toe out of the leg's reach)
    if mt.any():
        v[mt] = unit(Tt[mt] - A[mt])
    return fixed_point(inp.skel, c, leg.solve.joints.take(rows), Hd[f], A, v, leg.mh[f], mt, leg.Th[f], Tt,
                       leg.stretch, inp.tol, ITERATIONS, inp.jit)


def _take(fp: FixedPoint, k) -> FixedPoint:
    """The rows ``k`` of a fixed-point result."""
    sol = fp.sol
    cut = [None if x is None else x[k] for x in (sol.L_femur, sol.G_femur, sol.knee, sol.G_tibia, sol.ankle, sol.stretch)]
    return FixedPoint(type(sol)(*cut), fp.foot[k], fp.err[k], fp.ankle[k], fp.iterations)


def _place_root_and_solve(inp: _Input, legs: list) -> np.ndarray:
    """Stages 3 and 4 in turn: place the root, solve the legs from it, until every target is
    met and in reach (at most OUTER passes).  Each pass adds only what the targets still need
    to the previous placement (placed anew, a target the last pass just reached falls under
    REACH_SLACK and the passes alternate).  Returns the root translation (F, 3)."""
    anycons = legs[0].cons | legs[1].cons
    d = np.zeros((inp.F, 3))
    strict = np.zeros(inp.F, dtype=bool)
    for outer in range(OUTER):
        d = d + _root_step(inp, legs, d, strict, anycons)
        converged = [_solve_leg(inp, leg, d, outer + 1, strict) for leg in legs]
        if all(converged) and not np.any(_root_need(legs, d, strict, inp.jit)):
            break
    return d


# --------------------------------------------------------------------------- stage 5: blending in and out
def _blended_rotation(G_parent, G_joint, L_in, L_new, idx, mask, width: int) -> np.ndarray:
    """(F, 3, 3) a 3-dof joint's local rotation with its change at ``idx`` (from ``L_in`` to
    ``L_new``) eased in and out around ``mask``."""
    q = np.tile(IDENTITY_QUAT, (mask.size, 1))
    q[idx] = matrices_to_quats(np.matmul(np.transpose(L_in, (0, 2, 1)), L_new))
    L_all = np.matmul(np.transpose(G_parent, (0, 2, 1)), G_joint)
    return np.matmul(L_all, quats_to_matrices(blend_quats(q, mask, width)))


def _blend_leg(inp: _Input, leg: Leg, out, L_full) -> list:
    """Stage 5 for one leg: its adjustments at the constrained frames (the femur's as a
    quaternion, hinge knee and 2-dof foot as channel deltas, 3-dof joints as quaternions, the
    bones' stretch) eased in and out over the leg's blend width.  Channels go to ``out``, 3-dof
    rotations to ``L_full``; returns the (joint, frames) to take from ``L_full``."""
    c, s, G, ch_in, F = leg.chain, leg.solve, inp.G, inp.ch, inp.F
    idx, mask, sol, fo = s.idx, leg.cons, s.result.sol, s.result.foot
    hinge, two = c.knee_kind == "hinge", c.foot is not None and c.foot_kind == "two"
    qf = np.tile(IDENTITY_QUAT, (F, 1))
    qf[idx] = matrices_to_quats(np.matmul(np.transpose(s.joints.L_femur, (0, 2, 1)), sol.L_femur))
    L_f_all = np.matmul(np.transpose(G[:, c.hip], (0, 2, 1)), G[:, c.femur])
    dk = np.zeros(F)
    if hinge:
        dk[idx] = sol.knee - s.joints.knee
    dfo = np.zeros((F, len(c.foot_cols)))
    if two:
        dfo[idx] = fo - s.joints.foot
    Wl = _blend_width(mask, inp.W, qf, L_f_all, dk, ch_in[:, c.knee_col] if hinge else None,
                      dfo, ch_in[:, list(c.foot_cols)] if c.foot_kind == "two" else None, inp.fps)
    leg.info["blend_frames"] = Wl
    ip, wp, inx, wn = ease_weights(mask, Wl)
    touched = (wp + wn) > 0
    L_full[:, c.femur] = np.matmul(L_f_all, quats_to_matrices(blend_quats(qf, mask, Wl)))
    joints = [(c.femur, touched)]
    if hinge:
        out[:, c.knee_col] = ch_in[:, c.knee_col] + blend_values(dk, mask, Wl)
    else:
        L_full[:, c.tibia] = _blended_rotation(G[:, c.femur], G[:, c.tibia], s.joints.knee, sol.knee, idx, mask, Wl)
        joints.append((c.tibia, touched))
    if two:
        out[:, list(c.foot_cols)] = ch_in[:, list(c.foot_cols)] + blend_values(dfo, mask, Wl)
    elif c.foot is not None and c.foot_kind == "ball":
        L_full[:, c.foot] = _blended_rotation(G[:, c.tibia], G[:, c.foot], s.joints.L_foot, fo, idx, mask, Wl)
        joints.append((c.foot, touched))
    if leg.stretch > 0 and sol.stretch.max() > 1.0:
        for j in (c.femur, c.tibia):
            col = inp.skel.channel_index(inp.skel.joints[j].name, "l")
            ext = np.zeros(F)
            ext[idx] = (sol.stretch - 1.0) * inp.skel.joints[j].length
            out[:, col] = ch_in[:, col] + blend_values(ext, mask, Wl)
    return joints


def _write_back(inp: _Input, legs: list, d) -> np.ndarray:
    """The output channels: the root translated by ``d``, each solved leg blended in (its
    3-dof rotations converted on the frames they touch, on the input's angle branches)."""
    skel = inp.skel
    out = np.array(inp.ch)
    root = skel.joints[0]
    for k, dof in enumerate(("tx", "ty", "tz")):
        if dof in root.dofs:
            out[:, skel.channel_index(root.name, dof)] += d[:, k]
    L_full = np.empty((inp.F, skel.n_joints, 3, 3))
    rotated = []
    for leg in legs:
        if leg.solve is not None:
            rotated += _blend_leg(inp, leg, out, L_full)
    if rotated:
        conv = channels_from_local_rotations(skel, L_full, out, joints=[j for j, _ in rotated])
        for j, touched in rotated:
            o = int(skel.channel_offset[j])
            cols = [o + k for k, dof in enumerate(skel.joints[j].dofs) if dof in ("rx", "ry", "rz")]
            out[np.ix_(touched, cols)] = conv[np.ix_(touched, cols)]
    return out


# --------------------------------------------------------------------------- the clean-up
def footskate_cleanup(motion, plants: dict, *, max_stretch: float = DEFAULT_STRETCH,
                      blend: float = DEFAULT_BLEND_S, smooth: float = DEFAULT_SMOOTH_S,
                      margin: float = DEFAULT_MARGIN, repair: bool = True, jit: bool = True,
                      max_slide: float = DEFAULT_MAX_SLIDE, ball_offs: dict | None = None) -> CleanupResult:
    """Pin the planted heels and toes of ``motion`` (see the module doc).  Returns a new
    motion (same skeleton, same frames) and a report.  A foot's ``*_drag`` intervals in
    ``plants`` (footplants.holds: its forefoot slides on the floor there, or its heel skids as
    it lands) are not pinned.  ``ball_offs`` ({side: frames}: the detector's ball offs, on
    these frames): a toe plant holding some hands over from the ball to the toe tip at the
    last of them, where the detector's contact says (without, read from the heights)."""
    from ..analysis.footplants import holds
    if not 0.0 <= max_stretch <= 0.2:
        raise FootskateError(f"the stretch must lie in [0, 0.2], got {max_stretch}")
    plants = holds(plants)
    spikes = np.zeros((0, 0), dtype=bool)
    if repair:  # a pinned foot would turn a capture glitch into a knee pop
        motion, spikes = repair_glitches(motion, plants, blend)
    try:
        chains = leg_chains(motion)
    except IKError as exc:
        raise FootskateError(str(exc)) from None
    inp = _Input.of(motion, blend, smooth, jit)
    skipped = LetGo()
    legs = [_build_leg(inp, c, plants, max_slide, margin, max_stretch, skipped, ball_offs) for c in chains]
    d = _place_root_and_solve(inp, legs)
    out = _write_back(inp, legs, d)
    rep = {"legs": {leg.chain.side: leg.info for leg in legs},
           "root_offset_max_m": float(_norm(d).max() * inp.mpu) if inp.F else 0.0, "blend_frames": inp.W,
           "stretch_stored": any(leg.has_l for leg in legs), "stretch_limit": max_stretch,
           "skipped_plants": list(skipped), "skipped_why": list(skipped.why),
           "repaired_frames": [int(f) for f in np.flatnonzero(spikes.any(axis=1))] if spikes.size else []}
    return CleanupResult(motion.with_channels(out), rep, d)


def cleanup_or_keep(motion, footplants: dict | None):
    """The clean-up for callers whose own result must survive it (a blend, a motion-graph
    walk): (motion, applied, message).  Without plants, or when the clean-up cannot run (no
    legs the IK knows, an error), the motion comes back as it was and the message says why."""
    if not footplants:
        return motion, False, "footskate clean-up skipped: no foot plants known for the motion"
    try:
        res = footskate_cleanup(motion, footplants)
    except Exception as exc:  # noqa: BLE001 - the caller's result is still usable uncleaned
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return motion, False, f"footskate clean-up failed ({detail}); result left uncleaned"
    return res.motion, True, "footskate clean-up applied"


def warm_up() -> bool:
    """Compile (or load from numba's cache) the clean-up's kernels, this module's and ik's, by
    cleaning the bundled sample walk with its stride lengthened by a tenth (so every stage has
    work), e.g. at install time (``tools/setup.sh``) or in the viewer's background: the first
    path drag then does not wait for the compiler (~8 s).  False without numba or without the
    repository's ``assets/`` (an install from a wheel: the first clean-up compiles, saying so)."""
    from pathlib import Path
    from ..analysis.footplants import detect_footplants
    from ..io.loader import load
    assets = Path(__file__).resolve().parents[2] / "assets"
    if not HAVE_JIT or not (assets / "07.asf").is_file() or not (assets / "07_01.amc").is_file():
        return False
    m = load(assets / "07.asf", assets / "07_01.amc")
    plants = detect_footplants(m)
    ch = np.array(m.channels)
    skel = m.skeleton
    for dof in ("tx", "tz"):
        c = skel.channel_index(skel.joints[0].name, dof)
        ch[:, c] = ch[0, c] + 1.1 * (ch[:, c] - ch[0, c])
    footskate_cleanup(m.with_channels(ch), plants)
    return True
