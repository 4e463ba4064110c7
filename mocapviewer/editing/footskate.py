"""Footskate clean-up (Kovar, Schreiner, Gleicher, "Footskate cleanup for motion capture
editing", SCA 2002; thesis section 4.3).

Input: a motion and its foot-plant intervals ``{"left_heel": [[s, e], ...], "left_toe",
"right_heel", "right_toe"}`` (0-based, inclusive; from detection or the user).  The heel and
toe points are those of :func:`mocapviewer.analysis.footplants.foot_points` (the heel a point
rigid in the foot under the ankle, the toe the end of the foot bone).

1. Targets: per plant, horizontally the point's place in the still part of the plant (the
   half of its frames with the lowest speed), vertically the input's own height frame by
   frame (the heel rises at heel-off, the toe settles at foot-flat).  A plant sliding less
   than ``HOLD_M`` keeps its own positions (except a heel plant placed from a toe target,
   below).  Heel first: a toe plant that overlaps a heel plant of the same foot gets its
   target moved along the heel-toe line to the foot's horizontal heel-toe distance, and the
   other heel plants it overlaps are placed from that toe target (``HEEL_FROM_TOE``; in time
   order, along chains of plants handing over to each other);
   the mismatch the foot's roll leaves frame by frame is split between the two targets
   (capped by ``ROLL_M``).
2. Per frame and leg a wanted foot orientation: while heel and toe are both planted, the
   smallest rotation turning the foot's heel-toe line onto the targets' one; this adjustment
   is blended in and out around those frames.  It gives the ankle target (heel target minus
   the rotated heel offset).  A toe held alone lets the foot turn about the toe: the ankle
   goes where the foot's length around the toe target meets the input's own hip-ankle
   distance (nearest the rigidly carried place), so the knee keeps its angle.
3. Root placement: the smallest root translation putting each constrained hip within reach
   of its ankle target (intersection of the reach spheres; the gap's middle when they do
   not meet).  Reach = per frame the input's own hip-ankle distance, at least ``margin`` of
   the straight leg (a walk's stance leg is all but straight: a fixed 98 % lowered every
   stance of an unchanged path by up to 5 cm).  The translation is smoothed (gaussian) a few times,
   each time re-projected, and a last projection guarantees reach.
4. Each constrained leg is solved analytically (:mod:`mocapviewer.editing.ik`): knee by the
   law of cosines, hip by the smallest rotation (swivel kept), foot pointed at the toe
   target (2-dof CMU foot: exactly; the ankle target absorbs the twist that a 2-dof foot
   cannot make, a few fixed-point steps).  Bones stretch by at most ``max_stretch`` only when
   the skeleton has ``l`` dofs on the thigh and shin, which the AMC stores; CMU skeletons
   have none, so there is no stretch and nothing is lost when saving (the needed stretch is
   reported instead).
5. The joint-angle adjustments (femur as a quaternion, knee and foot angles as channel
   deltas) and the root translation are blended in and out over ``blend`` seconds around
   each plant (smoothstep), so nothing pops.

The result is written back with ``channels_from_local_rotations`` (continuous branches).
Everything is vectorised over frames; Python loops run over the legs, the plants and the
few solver iterations.  On a motion whose planted points already stay on their targets
(a clean walk) the result equals the input to rounding.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.bodyparts import FOOT_PARTS
from ..core.intervals import clip_intervals, intervals_to_mask
from ..core.kinematics import channels_from_local_rotations
from ..core.rotations import hemisphere_align, matrices_to_quats, quats_to_matrices
from .ik import HAVE_JIT, matrix_from_quat, quat_from_matrix, IKError, LegSolution, cross, fixed_point_kernel, leg_chains, reach, solve_foot, solve_leg, swing, unit

PARTS = FOOT_PARTS
DEFAULT_STRETCH = 0.03
DEFAULT_BLEND_S = 0.10   # blend window around each plant (seconds)
DEFAULT_SMOOTH_S = 0.04  # gaussian sigma of the root adjustment (seconds)
DEFAULT_MAX_SLIDE = 0.30  # metres: plants whose point travels further are not pinned (a turn on one foot)
DEFAULT_MARGIN = 0.98  # the leg may be extended at most this share of the straight leg
ROLL_M = 0.003  # metres: the widest range of heel-toe mismatch the roll of the foot may cause
HOLD_M = 0.0015  # metres: a plant sliding less than this is already held (left as it is)
HEEL_FROM_TOE = True  # the other heel plants a toe plant placed from a heel plant overlaps are placed from its target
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
    horizontally are one plant (a detector's 3-frame break in a heel plant would otherwise
    give the foot two targets a few millimetres apart, and the heel-toe distance of the foot
    then forces one of them centimetres up).  Not two plants that each already hold (travel
    at most ``hold``) with the point more than ``hold`` away between them: they are two
    places, each kept (a clean-up pins two plants of a heel that moved 7 cm between them 7 mm
    apart; merged on a second run, the heel was placed anew and the clean-up of a cleaned
    walk changed it by 4 degrees)."""
    out: list = []
    for s, e in sorted(ivs):
        if out:
            ps, pe = out[-1]
            jump = np.hypot(*(pts[s, [0, 2]] - pts[pe, [0, 2]]))
            # two places: each plant holds and the point moved further than that between them
            # (a short plant broken by the detector, still where it was, is still bridged)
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


def _pivot_ankle(T, r1, H, r2, A, soft: float = None, rmax=None):
    """(N, 3) ankle targets at distance ``r1`` from the toe targets T and, as nearly as
    possible, ``r2`` from the hips H, turned about the toe from the rigid places A.

    The ankle stays on the circle of the toe's sphere through A in the plane of T, H and A, at
    the angle ``t`` from the toe-hip line that minimises (|P(t) - H| - r2)^2 + (soft r1 (t -
    tA))^2, tA being A's angle.  The exact meeting of the two spheres (``soft`` 0) goes like
    the square root of the slack r1 + r2 - |H - T| near a straight leg and foot: there a
    millimetre of the input's hip-ankle distance swung the ankle 2 cm round the toe in one
    frame (a dancer on the ball); the second term keeps the answer smooth, close to A where
    the distance hardly depends on the angle.  Where A already is at ``r2`` (and on the toe's
    sphere, as the caller's are) it is A itself.  With ``rmax`` the ankle is at most that far
    from the hip (the reach: the pull towards A must not put the target out of it, which
    cost the root placement a second pass on plain walks).
    (A 1-D minimisation per frame, bracketed between the exact angle and tA, written out: no
    library does this shape of problem vectorised over frames.)"""
    soft = PIVOT_SOFT if soft is None else soft
    r2 = np.broadcast_to(np.asarray(r2, float), (len(T),))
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
    mu = (soft * r1) ** 2

    def dist(t):
        return np.sqrt(np.maximum(L[:, None] ** 2 + r1 * r1 - 2.0 * L[:, None] * r1 * np.cos(t), 0.0))

    def cost(t):
        return (dist(t) - r2[:, None]) ** 2 + mu * (t - tA[:, None]) ** 2

    lo, hi = np.minimum(t_exact, tA), np.maximum(t_exact, tA)
    grid = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, 33)[None, :]
    t = grid[np.arange(len(T)), np.argmin(cost(grid), axis=1)]
    for _ in range(4):  # Newton steps from the best sample, kept inside the bracket
        D = dist(t[:, None])[:, 0]
        Dp = L * r1 * np.sin(t) / np.maximum(D, 1e-300)
        Dpp = (L * r1 * np.cos(t) - Dp * Dp) / np.maximum(D, 1e-300)
        g = 2.0 * (D - r2) * Dp + 2.0 * mu * (t - tA)
        hss = 2.0 * Dp * Dp + 2.0 * (D - r2) * Dpp + 2.0 * mu
        step = np.where(hss > 0, g / np.maximum(hss, 1e-300), 0.0)
        t = np.clip(t - step, lo, hi)
    if rmax is not None:  # the distance grows with the angle from the toe-hip line
        rmax = np.broadcast_to(np.asarray(rmax, float), (len(T),))
        t = np.minimum(t, np.arccos(np.clip((L * L + r1 * r1 - rmax * rmax) / (2.0 * L * r1), -1.0, 1.0)))
    return T + r1 * (np.cos(t)[:, None] * n + np.sin(t)[:, None] * u)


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
        sel = seg <= np.median(seg)
        out.append(xz[s:e + 1][sel].mean(axis=0))
    return out


def _foot_span(toe, heel, lo, hi, ht, mpu, fallback):
    """(horizontal heel-to-toe distance, unit direction (x, z)) of the foot over frames
    [lo, hi], for placing one of its points' targets from the other's: the distance for the
    middle of the overlap's range of foot pitches (but a foot that goes through level there,
    the toe higher, then the heel, gets the level foot's: in between the heights cannot make
    up a shorter one without the raised point changing from toe to heel); the direction the
    foot's own over the overlap (the one from one target to the other point's still place
    flips when that point slid far: a dance carried along a bent path, the foot then spun);
    ``fallback`` where the foot points straight down."""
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


def _let_go(ivs: list, dropped: set, part: str, skipped: list) -> None:
    """Remove the plants ``dropped`` (indices into ``ivs``) and report them as not pinned."""
    for i in sorted(dropped, reverse=True):
        skipped.append([part, list(ivs.pop(i))])


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def blend_weights(mask: np.ndarray, width: int):
    """For every frame: (index of the previous constrained frame, its weight, index of the
    next, its weight); weights ease from 1 at the plant to 0 ``width`` frames away."""
    n = mask.size
    idx = np.arange(n)
    prev = np.maximum.accumulate(np.where(mask, idx, -1))
    nxt = np.minimum.accumulate(np.where(mask, idx, n)[::-1])[::-1]
    wp = np.where(prev >= 0, _smoothstep(1.0 - (idx - prev) / (width + 1.0)), 0.0)
    wn = np.where(nxt < n, _smoothstep(1.0 - (nxt - idx) / (width + 1.0)), 0.0)
    # in a gap shorter than the two windows the eases overlap: cross-fade from the previous
    # plant's value to the next's (weights wp (1 - s) and wn s, s easing 0 -> 1 across the
    # gap), so the weight leaves 1 smoothly at both plants (normalising wp + wn instead
    # dropped the previous plant's weight from 1 to 0.7 in the first frame of a 7-frame gap)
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
    ip, wp, inx, wn = blend_weights(mask, width)
    sh = (-1,) + (1,) * (values.ndim - 1)
    wp, wn = wp.reshape(sh), wn.reshape(sh)
    ident = np.zeros(values.shape[1:]) if identity is None else np.asarray(identity, float)
    return values[ip] * wp + values[inx] * wn + ident * (1.0 - wp - wn)


def blend_quats(q: np.ndarray, mask: np.ndarray, width: int) -> np.ndarray:
    """Delta quaternions (F, 4) known where ``mask`` eased to the identity away from it."""
    q = hemisphere_align(q, np.array([0.0, 0.0, 0.0, 1.0]))
    out = blend_values(q, mask, width, identity=[0.0, 0.0, 0.0, 1.0])
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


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


def despike_rotations(R: np.ndarray, mask: np.ndarray, min_deg: float = 0.75, ratio: float = 3.0) -> np.ndarray:
    """Replace isolated one- or two-frame spikes of a rotation track (F, 3, 3) inside
    ``mask`` by the median of their 5-frame neighbourhood (Hampel filter on the quaternion):
    a frame is a spike when it lies more than ``min_deg`` degrees and ``ratio`` times the
    local median frame step away from that median.  Smooth tracks are returned unchanged,
    so a clean motion stays bit for bit the same."""
    from scipy import ndimage
    F = len(R)
    if F < 5 or not mask.any():
        return R
    q = hemisphere_align(matrices_to_quats(R))
    med = ndimage.median_filter(q, size=(5, 1), mode="nearest")
    med /= np.linalg.norm(med, axis=1, keepdims=True)
    dev = 2.0 * np.degrees(np.arcsin(np.clip(_norm(q - med) / 2.0, 0.0, 1.0)))
    step = np.concatenate([[0.0], 2.0 * np.degrees(np.arcsin(np.clip(
        _norm(np.diff(q, axis=0)) / 2.0, 0.0, 1.0)))])
    typ = ndimage.median_filter(step, size=9, mode="nearest")
    bad = mask & (dev > min_deg) & (dev > ratio * typ)
    if not bad.any():
        return R
    out = np.array(R)
    out[bad] = quats_to_matrices(med[bad])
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


def _jit_fixed_point(skel, c, hipR, Hn, Gfe, knee_in, foot_in, A, v, mh, mt, aim, Th, Tt, ms, tol):
    """The fixed-point loop of the clean-up through the compiled kernel (hinge knee, 2-dof foot)."""
    n = len(Hn)
    L = np.empty((n, 3, 3)); knee = np.empty(n); fo = np.empty((n, 2)); st = np.empty(n)
    err = np.empty(n); Aout = np.empty((n, 3)); its = np.zeros(n, dtype=np.int64)
    jf, jt = skel.joints[c.femur], skel.joints[c.tibia]
    f64 = lambda x: np.ascontiguousarray(x, dtype=np.float64)  # noqa: E731
    fixed_point_kernel(f64(hipR), f64(Hn), f64(Gfe), f64(knee_in), f64(foot_in), f64(A), f64(v),
                       np.ascontiguousarray(mh), np.ascontiguousarray(mt), np.ascontiguousarray(aim),
                       f64(np.nan_to_num(Th)),
                       f64(np.nan_to_num(Tt)), float(jf.length), float(jt.length), f64(jf.direction),
                       f64(jt.direction), f64(skel.C[c.tibia]), f64(skel.Cinv[c.tibia]), "xyz".index(c.knee_axis),
                       float(c.flex_sign), f64(skel.C[c.foot]), f64(skel.Cinv[c.foot]),
                       "xyz".index(c.foot_order[0]), "xyz".index(c.foot_order[1]), f64(c.heel_offset),
                       f64(c.toe_offset), float(ms), float(tol), ITERATIONS, L, knee, fo, st, err, Aout, its)
    sol = LegSolution(L, None, knee, None, None, st)
    return sol, fo, err, Aout, int(its.max()) if n else 0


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
    q = quat_from_matrix(R)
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
        xz = points[s:e + 1][:, [0, 2]]
        out.append(float(np.hypot(*np.ptp(xz, axis=0)) * metres_per_unit))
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


def foot_slides(motion, plants: dict) -> dict:
    """{part: [slide in metres per plant]} of a motion (foot points of footplants.foot_points)."""
    from ..analysis.footplants import foot_points
    pts = foot_points(motion)
    n = motion.n_frames
    mpu = motion.skeleton.metres_per_unit
    return {p: slide(pts[p], clip_intervals(plants.get(p, []), n), mpu) for p in PARTS}


# --------------------------------------------------------------------------- the clean-up
def footskate_cleanup(motion, plants: dict, *, max_stretch: float = DEFAULT_STRETCH,
                      blend: float = DEFAULT_BLEND_S, smooth: float = DEFAULT_SMOOTH_S,
                      margin: float = DEFAULT_MARGIN, repair: bool = True, jit: bool = True,
                      max_slide: float = DEFAULT_MAX_SLIDE,
                      debug: dict | None = None) -> CleanupResult:
    """Pin the planted heels and toes of ``motion`` (see the module doc).  Returns a new
    motion (same skeleton, same frames) and a report."""
    if not 0.0 <= max_stretch <= 0.2:
        raise FootskateError(f"the stretch must lie in [0, 0.2], got {max_stretch}")
    if repair:
        motion, spikes = repair_glitches(motion, plants, blend)
    else:
        spikes = np.zeros((0, 0), dtype=bool)
    skel = motion.skeleton
    F = motion.n_frames
    try:
        chains = leg_chains(motion)
    except IKError as exc:
        raise FootskateError(str(exc)) from None
    fk = motion.fk()
    P, G, S = fk.positions, fk.rotations, fk.starts
    ch_in = motion.channels
    fps = motion.fps
    W = max(1, int(round(blend * fps)))
    sigma = max(0.0, smooth * fps)
    tol = 1e-9 * max(skel.size(), 1e-9)
    has_l = {c.side: ("l" in skel.joints[c.femur].dofs and "l" in skel.joints[c.tibia].dofs) for c in chains}
    legs = []
    skipped: list = []
    for c in chains:
        foot_rot = c.foot if c.foot is not None else c.tibia
        Gf = G[:, foot_rot]
        A = P[:, c.tibia]
        heel = A + Gf @ c.heel_offset
        toe = A + Gf @ c.toe_offset
        hiv = clip_intervals(plants.get(f"{c.side}_heel", []), F)
        tiv = clip_intervals(plants.get(f"{c.side}_toe", []), F)
        # a plant whose point travels further than max_slide cannot be pinned by IK (a dance
        # turning on one foot whose path was bent): it is left alone, and reported
        mpu = skel.metres_per_unit
        for part, ivs, pts in ((f"{c.side}_heel", hiv, heel), (f"{c.side}_toe", tiv, toe)):
            sl = _extents(pts, ivs, mpu)  # >= the slide (<= 1.42 x): the real slide only where it matters
            sl = [v if v <= max_slide else slide(pts, [iv], mpu)[0] for iv, v in zip(ivs, sl)]
            keep = [iv for iv, v in zip(ivs, sl) if v <= max_slide]
            skipped.extend([part, list(iv)] for iv, v in zip(ivs, sl) if v > max_slide)
            ivs[:] = bridge_gaps(keep, pts, W, BRIDGE_M / mpu, HOLD_M / mpu)
        # the foot spinning about one of its points while heel and toe are both held (a
        # dancer turning on the heel or the ball): both cannot be pinned; the point that
        # travels round the other is let go (held, the foot twisted 108 degrees; and a second
        # clean-up, the toe's travel round the pinned heel then under max_slide, pinned what
        # the first had let go).  Read on the input alone, before any target is placed from
        # another plant's (a plant dropped later leaves the ones placed from it stale)
        ht = np.linalg.norm(c.toe_offset - c.heel_offset)
        def spins(hv, tv, a, b):
            fv = (toe[a:b + 1] - heel[a:b + 1])[:, [0, 2]]
            flat = np.hypot(fv[:, 0], fv[:, 1]) > 0.5 * ht  # its heading is defined
            if flat.sum() >= 2 and np.ptp(np.unwrap(np.arctan2(fv[flat, 1], fv[flat, 0]))) > \
                    np.radians(PIVOT_TURN_DEG):
                return "heel" if _extents(heel, [(a, b)])[0] > _extents(toe, [(a, b)])[0] else "toe"
            return None
        spin_h, spin_t = _pairs_to_drop(hiv, tiv, spins)
        _let_go(hiv, spin_h, f"{c.side}_heel", skipped)
        _let_go(tiv, spin_t, f"{c.side}_toe", skipped)
        mh, mt = intervals_to_mask(hiv, F), intervals_to_mask(tiv, F)
        Th = np.full((F, 3), np.nan)
        Tt = np.full((F, 3), np.nan)
        # targets: horizontally the point's place in the still part of the plant, vertically
        # the input's own height frame by frame (the heel rises at heel-off, the toe settles
        # at foot-flat: pinning that height would pull the foot into the floor and the root
        # down with it)
        # a plant that already holds (slides less than HOLD_M) is held where it is, frame by
        # frame: nothing to correct there (and a cleaned motion is a fixed point); a heel
        # plant placed from a toe target below is the exception
        hold = HOLD_M / mpu
        h_xz = _still_xz(heel, hiv, fps)
        h_ok = [v <= hold for v in _extents(heel, hiv)]  # >= the slide: cheap and conservative
        for (s, e), m, ok in zip(hiv, h_xz, h_ok):
            Th[s:e + 1] = heel[s:e + 1]
            if not ok:
                Th[s:e + 1, 0], Th[s:e + 1, 2] = m
        placed = []  # toe plants placed from a heel plant: (interval, target, heel index, overlap lo, hi)
        held_t = []  # toe plants that already hold (kept as they are, unless their heel moves)
        for (s, e), m, ok in zip(tiv, _still_xz(toe, tiv, fps), [v <= hold for v in _extents(toe, tiv)]):
            if ok:
                Tt[s:e + 1] = toe[s:e + 1]
                held_t.append((s, e))
                continue
            # heel first: move the toe target to the foot's heel-toe distance (horizontally,
            # for the middle of the overlap's range of foot pitches) from an overlapping heel
            # plant's target (the one overlapping most)
            best, ov, bi = None, 0, None
            for i, ((hs, he), hm, hok) in enumerate(zip(hiv, h_xz, h_ok)):
                o = min(e, he) - max(s, hs) + 1
                if o > ov and not hok:
                    best, ov, bi, lo, hi = hm, o, i, max(s, hs), min(e, he)
            if best is not None:
                hz, u = _foot_span(toe, heel, lo, hi, ht, mpu, m - best)
                m = best + hz * u
                placed.append(((s, e), m, bi, lo, hi))
            Tt[s:e + 1] = toe[s:e + 1]
            Tt[s:e + 1, 0], Tt[s:e + 1, 2] = m
        # ... and the other heel plants such a toe plant overlaps (the foot rocked back onto
        # its heel, or a motion-graph transition moved the whole foot while the toe was down)
        # are placed from the toe target the same way: the toe held through both keeps one place (with the two heel
        # targets each at its own still place the foot could only join them by sliding the
        # toe: 1.3 cm in a motion-graph walk).  In time order, so a chain of plants handing
        # over to each other (heel, toe, heel, toe: a foot rocking) is placed along it: a
        # toe placed from a heel moved this way follows it.  Not a heel an earlier toe was
        # placed from (that target would go stale).  One that already holds is placed too
        # (a one-frame heel plant always "holds"; left where it was the toe slid); in a
        # cleaned motion the toe plants hold and are not placed, so it stays as it is.
        moved: dict = {}  # heel index -> its new target (x, z)
        used: set = set()  # heels an earlier toe was placed from
        for j, ((s, e), m, bi, lo, hi) in enumerate(placed if HEEL_FROM_TOE else []):
            if bi in moved:  # its heel was placed from an earlier toe: follow it
                hz, u = _foot_span(toe, heel, lo, hi, ht, mpu, m - moved[bi])
                m = moved[bi] + hz * u
                Tt[s:e + 1, 0], Tt[s:e + 1, 2] = m
                placed[j] = ((s, e), m, bi, lo, hi)
            used.add(bi)
            for i, (hs, he) in enumerate(hiv):
                a, b = max(s, hs), min(e, he)
                if i in used or i in moved or b < a:
                    continue
                hz, u = _foot_span(toe, heel, a, b, ht, mpu, m - np.asarray(h_xz[i]))
                moved[i] = m - hz * u
                Th[hs:he + 1] = heel[hs:he + 1]
                Th[hs:he + 1, 0], Th[hs:he + 1, 2] = moved[i]
        # a toe plant that already holds next to a heel moved that way follows it (kept where
        # it was, the moved heel slid; in a cleaned motion nothing moves, so it stays)
        for s, e in held_t:
            for i, mv in moved.items():
                hs, he = hiv[i]
                a, b = max(s, hs), min(e, he)
                if b >= a:
                    hz, u = _foot_span(toe, heel, a, b, ht, mpu, mv - np.asarray(h_xz[i]))
                    Tt[s:e + 1, 0], Tt[s:e + 1, 2] = mv + hz * u
                    break
        # heel and toe targets that the foot cannot join: where a heel plant and a toe plant
        # overlap, the targets' horizontal distance must be the foot's own (up to its roll);
        # a toe plant spanning two heel plants that slid apart (a bent dance: 17 cm) cannot
        # keep both, and forcing the foot's length between them lifted the heel 10 cm.  The
        # shorter plant of such a pair is not pinned (reported in ``skipped_plants``)
        hz_in = np.hypot(toe[:, 0] - heel[:, 0], toe[:, 2] - heel[:, 2])
        B_roll = 0.5 * ROLL_M / mpu
        def cannot_join(hv, tv, a, b):
            dt = np.hypot(Tt[a:b + 1, 0] - Th[a:b + 1, 0], Tt[a:b + 1, 2] - Th[a:b + 1, 2])
            dy = Tt[a:b + 1, 1] - Th[a:b + 1, 1]
            lift = np.abs(_roll_heights(dt, dy, ht, B_roll, np.where(dy < 0, -1.0, 1.0)) - dy).max()
            if debug is not None:
                debug.setdefault("lifts", []).append((c.side, hv, tv, float(lift * mpu),
                                                      float(np.abs(dt - hz_in[a:b + 1]).max() * mpu)))
            if max(lift, np.abs(dt - hz_in[a:b + 1]).max()) > LIFT_M / mpu:
                return "heel" if hv[1] - hv[0] <= tv[1] - tv[0] else "toe"
            return None
        drop_h, drop_t = _pairs_to_drop(hiv, tiv, cannot_join)
        _let_go(hiv, drop_h, f"{c.side}_heel", skipped)
        _let_go(tiv, drop_t, f"{c.side}_toe", skipped)
        if drop_h or drop_t:  # their targets cleared with the masks
            mh, mt = intervals_to_mask(hiv, F), intervals_to_mask(tiv, F)
            Th[~mh] = np.nan
            Tt[~mt] = np.nan
        both = mh & mt
        Th0, Tt0 = Th.copy(), Tt.copy()
        if both.any():
            # both held: the two targets at the heel-toe distance, each moved by half the
            # mismatch along their line (per frame the heights differ from the reference of
            # the toe target only by the roll of the foot: a fraction of a millimetre each)
            # a roll too large for that (a user's plant running into heel-off) is capped:
            # the higher of the two points is moved vertically until the mismatch is at
            # most ROLL_M / 2 either way (each target then moves within ROLL_M / 2)
            b = np.flatnonzero(both)
            hzv = np.hypot(Tt[b, 0] - Th[b, 0], Tt[b, 2] - Th[b, 2])
            dy = Tt[b, 1] - Th[b, 1]
            sgn = np.where(dy < 0, -1.0, 1.0)
            dyc = _roll_heights(hzv, dy, ht, 0.5 * ROLL_M / mpu, sgn)
            fix = dyc != dy
            up = fix & (sgn > 0)  # the toe is the higher point
            Tt[b[up], 1] = Th[b[up], 1] + dyc[up]
            dn = fix & (sgn < 0)
            Th[b[dn], 1] = Tt[b[dn], 1] - dyc[dn]
            dv = Tt[both] - Th[both]
            dl = _norm(dv)
            u = dv / np.maximum(dl, 1e-300)[:, None]
            half = (0.5 * (dl - ht))[:, None] * u
            Th[both] += half
            Tt[both] -= half
            # ... and what that moved eased out into the frames where one point is held alone
            # next to them (the toe raised 1 cm for the roll fell back in one frame when the
            # heel lifted)
            for T, T0, alone in ((Th, Th0, mh & ~mt), (Tt, Tt0, mt & ~mh)):
                if alone.any():
                    delta = np.where(both[:, None], T - T0, 0.0)
                    T[alone] += blend_values(delta, both, W)[alone]
        # the wanted foot orientation: heel-toe line onto the targets' line, blended
        qd = np.tile([0.0, 0.0, 0.0, 1.0], (F, 1))
        if both.any():
            b = np.flatnonzero(both)
            cur = (toe - heel)[b]
            qd[b] = quat_from_matrix(swing(cur, (Tt - Th)[b]))
            Qb = matrix_from_quat(blend_quats(qd, both, W))
            Gdes = np.matmul(Qb, Gf)
        else:
            Gdes = Gf
        cons = mh | mt
        Astar = np.where(mh[:, None], Th - Gdes @ c.heel_offset, Tt - Gdes @ c.toe_offset)
        H = S[:, c.femur]
        Dnow = _norm(A - H)
        if c.knee_kind == "hinge":
            Dmax = reach(skel, c, ch_in[:, c.knee_col])
        else:
            Dmax = reach(skel, c, np.zeros(F))
        Dcap = Dmax * (1.0 + (max_stretch if has_l[c.side] else 0.0))
        # the reach: never less than the input's own extension (a walk's stance leg is all
        # but straight: forbidding what the capture does lowers the root and bends the knee
        # through every stance), else ``margin`` of the straight leg
        R = np.maximum(margin * Dmax, np.minimum(Dnow, Dmax))
        # a toe held alone (the roll before toe-off): the foot may turn about the toe, so
        # instead of following the toe's correction rigidly (at the straight leg of toe-off
        # that would bend the knee by 10-20 degrees or pull the root down) the ankle goes
        # where the foot's length around the toe target meets the input's own hip-ankle
        # distance, nearest the rigid place; next to a heel plant (after it: the roll to
        # toe-off; before it: a toe-first landing) the distance eases between the rigid one
        # and the input's over twice the blend window (the root placement below then makes
        # whatever is left reachable)
        toe_only = mt & ~mh
        if toe_only.any():
            k = np.flatnonzero(toe_only)
            Drig = _norm(Astar[k] - H[k])
            # eased from the rigid place next to a heel plant, before it (a toe-first landing)
            # as after it (the roll to toe-off)
            prev = np.maximum.accumulate(np.where(mh, np.arange(F), -10 * F - 10))[k]
            nxt = np.minimum.accumulate(np.where(mh, np.arange(F), 11 * F + 10)[::-1])[::-1][k]
            ramp = _smoothstep(np.minimum(k - prev, nxt - k) / (2 * W + 1.0))
            r2 = Drig + ramp * (np.minimum(Dnow[k], R[k]) - Drig)
            Astar[k] = _pivot_ankle(Tt[k], np.linalg.norm(c.toe_offset), H[k], r2, Astar[k],
                                    rmax=np.maximum(R[k], r2))
        legs.append(dict(chain=c, Gf=Gf, heel=heel, toe=toe, mh=mh, mt=mt, Th=Th, Tt=Tt, Gdes=Gdes,
                         Astar=Astar, cons=cons, H=H, R=R, Dmax=Dmax, Dcap=Dcap, hiv=hiv, tiv=tiv))
    # ---------------------------------------------------------------- root placement + legs
    Lg, Rg = legs[0], legs[1]

    def need(d, slack=0.0):
        """The smallest extra root translation putting every constrained hip within reach
        (a violation below ``slack`` leg lengths is ignored)."""
        c1 = np.where(Lg["cons"][:, None], Lg["Astar"] - Lg["H"] - d, 0.0)
        c2 = np.where(Rg["cons"][:, None], Rg["Astar"] - Rg["H"] - d, 0.0)
        inner = 1.0 - PLACE_MARGIN if slack > 0 else 1.0
        # lower the root first (keeps the edited path exactly), then the smallest move
        drop = np.maximum(_vertical_need(c1, Lg["R"] * inner, Lg["cons"]),
                          _vertical_need(c2, Rg["R"] * inner, Rg["cons"]))
        ev = np.zeros_like(c1)
        ev[:, 1] = -drop
        e = ev + min_norm_in_balls(c1 - ev, Lg["R"] * inner, Lg["cons"], c2 - ev, Rg["R"] * inner, Rg["cons"])
        if slack > 0:
            # corrections go all the way to the reach; tiny violations trigger none, except
            # where the legs' solve missed its targets (``strict``: the target is out of the
            # leg's reach by less than the slack, and only the root can bring it in)
            ok = ((~Lg["cons"]) | (_norm(c1) <= Lg["R"] * (1 + slack))) & \
                 ((~Rg["cons"]) | (_norm(c2) <= Rg["R"] * (1 + slack))) & ~strict
            e[ok] = 0.0
        return e

    anycons = Lg["cons"] | Rg["cons"]
    report_legs = {}
    d_prev = np.zeros((F, 3))
    strict = np.zeros(F, dtype=bool)
    for outer in range(OUTER):
        # what the legs' ankle targets still need on top of the previous pass's placement
        # (from scratch, a target the previous pass just reached, now a fraction of a
        # millimetre beyond the reach, fell under REACH_SLACK and the passes alternated)
        # (only what is added is smoothed and eased: smoothing the whole translation again
        # each pass widened it, and lowered the root by a centimetre where no pass needed it)
        x = need(d_prev, REACH_SLACK)
        if debug is not None:
            debug.update(legs=legs, d0=(d_prev + x).copy())
        if sigma > 0 and np.any(x):
            x = smooth_envelope(x, sigma)
            for _ in range(3):
                x = x + need(d_prev + x, REACH_SLACK)
                x = smooth_envelope(x, sigma / 2.0)
        x = x + need(d_prev + x, REACH_SLACK)
        # ease the translation out where no foot is constrained
        if not anycons.all() and anycons.any():
            ip, wp, inx, wn = blend_weights(anycons, W)
            x = x * np.where(anycons, 1.0, np.clip(wp + wn, 0.0, 1.0))[:, None]
        elif not anycons.any():
            x = np.zeros((F, 3))
        d = d_prev + x
        d_prev = d
        converged = True
        for lg in legs:
            c = lg["chain"]
            idx = np.flatnonzero(lg["cons"])
            info = {"constrained_frames": int(idx.size), "stretch_needed_max": 1.0, "stretch_used_max": 1.0, "iterations": 0,
                    "max_error_m": 0.0, "passes": outer + 1}
            report_legs[c.side] = info
            lg["idx"] = idx
            if idx.size == 0:
                continue
            hipR = G[idx, c.hip]
            Gfe = G[idx, c.femur]
            L_f_e = np.matmul(np.transpose(hipR, (0, 2, 1)), Gfe)
            Gte = G[idx, c.tibia]
            if c.knee_kind == "hinge":
                knee_in = ch_in[idx, c.knee_col]
            else:
                knee_in = np.matmul(np.transpose(Gfe, (0, 2, 1)), Gte)
            L_foot_e = np.matmul(np.transpose(Gte, (0, 2, 1)), lg["Gf"][idx])
            foot_in = ch_in[idx][:, list(c.foot_cols)] if c.foot_cols else np.zeros((idx.size, 0))
            Hn = lg["H"][idx] + d[idx]
            mh, mt = lg["mh"][idx], lg["mt"][idx]
            both = mh & mt
            Th, Tt = lg["Th"][idx], lg["Tt"][idx]
            A = lg["Astar"][idx].copy()
            that = c.toe_offset / max(np.linalg.norm(c.toe_offset), 1e-300)
            v = np.einsum("nij,j->ni", lg["Gdes"][idx], that)
            tl = np.linalg.norm(c.toe_offset)
            # the foot is aimed at the toe target wherever the toe is held; with the heel held
            # too the ankle is kept on the toe's sphere while it is corrected (``aim``), a toe
            # held alone keeps that first aim (re-aiming it lets the ankle wander round the
            # toe out of the leg's reach)
            aim = both
            if mt.any():
                v[mt] = unit(Tt[mt] - A[mt])
            Dreq = _norm(A - Hn) / np.maximum(lg["Dmax"][idx], 1e-300)
            info["stretch_needed_max"] = float(max(1.0, Dreq.max()))
            ms = max_stretch if has_l[c.side] else 0.0
            if HAVE_JIT and c.knee_kind == "hinge" and c.foot_kind == "two" and jit:
                sol, fo, errs, A, iters = _jit_fixed_point(skel, c, hipR, Hn, Gfe, knee_in, foot_in, A, v,
                                                           mh, mt, aim, Th, Tt, ms, tol)
                info["iterations"] = iters
            else:
                # fixed-point steps on the frames that still miss their targets only
                act = np.arange(idx.size)
                sol = None
                errs = np.zeros(idx.size)
                A_need = A.copy()
                for it in range(ITERATIONS):
                    sl = solve_leg(skel, c, hipR[act], Hn[act], L_f_e[act], knee_in[act], A[act], ms)
                    fa, Ga = solve_foot(skel, c, sl.G_tibia, L_foot_e[act], foot_in[act], v[act])
                    if sol is None:
                        sol, fo = sl, fa
                    else:
                        for name in ("L_femur", "G_femur", "knee", "G_tibia", "ankle", "stretch"):
                            getattr(sol, name)[act] = getattr(sl, name)
                        fo[act] = fa
                    heel = sl.ankle + Ga @ c.heel_offset
                    toe = sl.ankle + Ga @ c.toe_offset
                    mha, mta, ba = mh[act], mt[act], both[act]
                    aa = aim[act]
                    eh = np.where(mha[:, None], Th[act] - heel, 0.0)
                    et = np.where((mta & ~mha)[:, None], Tt[act] - toe, 0.0)
                    eb = np.where(ba[:, None], Tt[act] - toe, 0.0)
                    e2 = np.sqrt(np.sum(eh * eh + et * et + eb * eb, axis=1))
                    errs[act] = e2
                    # where the ankle needs to be for this step's foot to meet its targets
                    # (returned where they stay out of reach: the sum of the steps drifts)
                    A_need[act] = sl.ankle + eh + et
                    if debug is not None:
                        debug.setdefault("iter", []).append((c.side, outer, it, int(act.size), float(e2.max())))
                    info["iterations"] = it + 1
                    keep = e2 > tol
                    if not keep.any():
                        break
                    act, eh, et, aa = act[keep], eh[keep], et[keep], aa[keep]
                    A[act] = A[act] + eh + et
                    if aa.any():
                        k = act[aa]
                        A[k] = Tt[k] - tl * unit(Tt[k] - A[k])
                        v[k] = unit(Tt[k] - A[k])
                miss = errs > tol
                if miss.any():  # as the compiled kernel: the needed place, not the drift
                    A[miss] = A_need[miss]
                    k = np.flatnonzero(miss & aim)
                    A[k] = Tt[k] - tl * unit(Tt[k] - A[k])
            err = float(errs.max())
            info["max_error_m"] = err * skel.metres_per_unit
            info["stretch_used_max"] = float(sol.stretch.max())
            if err > 1e3 * tol:
                converged = False
                strict[idx[errs > 1e3 * tol]] = True
            Ast = lg["Astar"].copy()
            Ast[idx] = A
            lg.update(Astar=Ast, sol=sol, fo=fo, L_f_e=L_f_e, knee_in=knee_in, L_foot_e=L_foot_e,
                      foot_in=foot_in, ms=ms)
        left = need(d, REACH_SLACK)
        if debug is not None:
            debug.setdefault("violation", []).append(float(np.abs(left).max()))
        if converged and not np.any(left):
            break
    # ---------------------------------------------------------------- write back
    out = np.array(ch_in)
    root = skel.joints[0]
    for k, dof in enumerate(("tx", "ty", "tz")):
        if dof in root.dofs:
            out[:, skel.channel_index(root.name, dof)] += d[:, k]
    L_full = np.empty((F, skel.n_joints, 3, 3))
    femurs = []
    for lg in legs:
        c = lg["chain"]
        idx = lg["idx"]
        if idx.size == 0:
            continue
        sol, fo, L_f_e, knee_in = lg["sol"], lg["fo"], lg["L_f_e"], lg["knee_in"]
        info = report_legs[c.side]
        L_foot_e, foot_in, ms = lg["L_foot_e"], lg["foot_in"], lg["ms"]
        # deltas at the constrained frames, eased out around them
        mask = lg["cons"]
        qf = np.tile([0.0, 0.0, 0.0, 1.0], (F, 1))
        qf[idx] = quat_from_matrix(np.matmul(np.transpose(L_f_e, (0, 2, 1)), sol.L_femur))
        allhip = G[:, c.hip]
        L_f_all = np.matmul(np.transpose(allhip, (0, 2, 1)), G[:, c.femur])
        dk = np.zeros(F)
        if c.knee_kind == "hinge":
            dk[idx] = sol.knee - knee_in
        dfo = np.zeros((F, len(c.foot_cols)))
        if c.foot is not None and c.foot_kind == "two":
            dfo[idx] = fo - foot_in
        Wl = _blend_width(mask, W, qf, L_f_all, dk, ch_in[:, c.knee_col] if c.knee_kind == "hinge" else None,
                          dfo, ch_in[:, list(c.foot_cols)] if c.foot_kind == "two" else None, fps)
        info["blend_frames"] = Wl
        qf = blend_quats(qf, mask, Wl)
        ip, wp, inx, wn = blend_weights(mask, Wl)
        touched = (wp + wn) > 0
        L_full[:, c.femur] = np.matmul(L_f_all, matrix_from_quat(qf))
        femurs.append((c.femur, touched))
        if c.knee_kind == "hinge":
            out[:, c.knee_col] = ch_in[:, c.knee_col] + blend_values(dk, mask, Wl)
        else:
            qk = np.tile([0.0, 0.0, 0.0, 1.0], (F, 1))
            qk[idx] = matrices_to_quats(np.matmul(np.transpose(knee_in, (0, 2, 1)), sol.knee))
            L_t_all = np.matmul(np.transpose(G[:, c.femur], (0, 2, 1)), G[:, c.tibia])
            L_full[:, c.tibia] = np.matmul(L_t_all, quats_to_matrices(blend_quats(qk, mask, Wl)))
            femurs.append((c.tibia, touched))
        if c.foot is not None and c.foot_kind == "two":
            out[:, list(c.foot_cols)] = ch_in[:, list(c.foot_cols)] + blend_values(dfo, mask, Wl)
        elif c.foot is not None and c.foot_kind == "ball":
            qo = np.tile([0.0, 0.0, 0.0, 1.0], (F, 1))
            qo[idx] = matrices_to_quats(np.matmul(np.transpose(L_foot_e, (0, 2, 1)), fo))
            L_o_all = np.matmul(np.transpose(G[:, c.tibia], (0, 2, 1)), G[:, c.foot])
            L_full[:, c.foot] = np.matmul(L_o_all, quats_to_matrices(blend_quats(qo, mask, Wl)))
            femurs.append((c.foot, touched))
        if ms > 0 and sol.stretch.max() > 1.0:
            for j in (c.femur, c.tibia):
                col = skel.channel_index(skel.joints[j].name, "l")
                ext = np.zeros(F)
                ext[idx] = (sol.stretch - 1.0) * skel.joints[j].length
                out[:, col] = ch_in[:, col] + blend_values(ext, mask, Wl)
    if femurs:
        joints = [j for j, _ in femurs]
        conv = channels_from_local_rotations(skel, L_full, out, joints=joints)
        for j, touched in femurs:
            o = int(skel.channel_offset[j])
            cols = [o + k for k, dof in enumerate(skel.joints[j].dofs) if dof in ("rx", "ry", "rz")]
            out[np.ix_(touched, cols)] = conv[np.ix_(touched, cols)]
    result = motion.with_channels(out)
    rep = {"legs": report_legs, "root_offset_max_m": float(_norm(d).max() * skel.metres_per_unit)
           if F else 0.0, "blend_frames": W, "stretch_stored": any(has_l.values()),
           "stretch_limit": max_stretch, "skipped_plants": skipped, "repaired_frames": [int(f) for f in np.flatnonzero(spikes.any(axis=1))] if spikes.size else []}
    return CleanupResult(result, rep, d)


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

