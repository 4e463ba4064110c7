"""Analytic leg inverse kinematics for footskate clean-up (Kovar, Schreiner, Gleicher 2002).

A leg is hip (the femur's parent, rigid with the root) -> femur (3 rotation dofs, the hip
ball joint) -> tibia (the knee: a 1-dof hinge such as CMU's ``rx``, or 3 dofs) -> foot
(CMU: ``rx rz``) -> toes.  Given the hip position and a target for the ankle:

* the knee angle follows from the law of cosines on the hip-ankle distance, written for a
  hinge of any axis (|A - H|^2 = l1^2 + l2^2 + 2 l1 l2 (gamma + rho cos(theta - phi)));
  the solution on the input's side of the straight leg is kept (the branch nearest the
  input angle), with a dead zone of 1e-9 leg lengths so an unchanged target leaves the
  angle bit for bit;
* the hip turns by the smallest rotation that carries the ankle onto the target, which
  keeps the swivel (the knee's angle about the hip-ankle axis) of the input;
* a target still out of reach stretches both bones by the same factor, at most
  ``1 + max_stretch``;
* the foot is pointed so that its toe vector points along a wanted direction: analytic for
  a 2-dof foot (two Euler angles; the missing third dof is a twist that the caller absorbs
  by moving the ankle target), a smallest rotation for a 3-dof foot.

Everything is vectorised over frames (arrays with a leading frame axis).  Positions are in
file units, angles of channels in degrees.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core._jit import have_numba, lazy_njit
from ..core.cache import memo
from ..core.motion import Motion
from ..core.rotations import axis_angle_matrices, euler_matrices, rotate, swing_matrices

_AXIS = {"x": 0, "y": 1, "z": 2}


class IKError(ValueError):
    pass


# --------------------------------------------------------------------------- small maths
def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross for (..., 3) arrays without its per-call overhead."""
    a, b = np.broadcast_arrays(a, b)
    out = np.empty(a.shape)
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def unit(v: np.ndarray, eps: float = 1e-300) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, eps)


def wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def point_two_axis(order: str, d: np.ndarray, v: np.ndarray, ref_deg: np.ndarray) -> np.ndarray:
    """Angles (N, 2) in degrees of an extrinsic two-axis rotation R = R_q(c) R_p(a) (``order``
    = p q, p applied first) that carries the unit vector ``d`` (3,) onto the unit vectors ``v``
    (N, 3): the rotation about p keeps d's p-component, so c solves
    (R_q(-c) v)_p = d_p, then a turns d onto R_q(-c) v about p (``d`` may be one per frame,
    (N, 3)).  Of the two solutions the one
    nearest ``ref_deg`` (N, 2) is returned.  When v cannot be reached (|d_p| larger than
    what R_q can bring into the p-component) the nearest direction is used."""
    p, q = _AXIS[order[0]], _AXIS[order[1]]
    ep = np.zeros(3); ep[p] = 1.0
    eq = np.zeros(3); eq[q] = 1.0
    # (R_q(-c) v)_p = v_p cos c - ((e_q x v) . e_p) sin c   (e_p perpendicular to e_q)
    A = v[:, p]
    B = -cross(eq, v)[:, p]
    r = np.hypot(A, B)
    base = np.arctan2(B, A)
    dev = np.arccos(np.clip(d[..., p] / np.maximum(r, 1e-12), -1.0, 1.0))
    ref = np.radians(ref_deg)
    out = []
    for sgn in (1.0, -1.0):
        c = base + sgn * dev
        w = np.einsum("nij,nj->ni", axis_angle_matrices(eq, -c), v)
        # signed angle about e_p from d to w (components perpendicular to e_p)
        dperp = d - d[..., p:p + 1] * ep
        wperp = w - w[:, p:p + 1] * ep
        a = np.arctan2(np.sum(cross(dperp, wperp) * ep, axis=1), np.sum(dperp * wperp, axis=1))
        out.append(np.stack([a, c], axis=1))
    s1, s2 = out
    # branch nearest the reference (angles compared modulo 2 pi)
    e1 = np.sum(wrap(s1 - ref) ** 2, axis=1)
    e2 = np.sum(wrap(s2 - ref) ** 2, axis=1)
    sol = np.where((e1 <= e2)[:, None], s1, s2)
    sol = ref + wrap(sol - ref)
    return np.degrees(sol)


# --------------------------------------------------------------------------- leg chains
@dataclass
class LegChain:
    side: str
    hip: int          # the femur's parent (rigid with the root for CMU: lhipjoint)
    femur: int
    tibia: int
    foot: int | None
    toes: int | None
    # the foot points - ankle, in the foot's frame (world = G_foot @ offset): (3,), or (F, 3) one
    # per frame of the motion where they move on the foot (a jointed midfoot: leg_chains)
    heel_offset: np.ndarray  # the heel point
    toe_offset: np.ndarray   # the toe point (the ball)
    knee_kind: str           # "hinge" (1 rotation dof) or "ball" (3)
    knee_axis: str | None    # the hinge's dof axis letter ("x" for CMU rx)
    knee_col: int | None     # the hinge's channel index
    flex_sign: float         # which side of straight the knee bends to (from its limits)
    foot_kind: str           # "two" (2 rotation dofs), "ball" (3) or "fixed"
    foot_cols: tuple         # channel indices of the foot's rotation dofs, in rotation order
    foot_order: str
    tip_offset: np.ndarray | None = None  # the toe tip

    def lengths(self, skel):
        return skel.joints[self.femur].length, skel.joints[self.tibia].length

    def on_tip(self) -> "LegChain":
        """The chain with the toe tip as its toe point (for the frames the foot pivots on it)."""
        return replace(self, toe_offset=self.tip_offset)

    @property
    def per_frame(self) -> bool:
        """Whether the offsets are one per frame (the foot points move on the foot)."""
        return self.heel_offset.ndim == 2

    def take(self, k) -> "LegChain":
        """The chain at the frames ``k`` (indices or a mask) of its motion: per-frame offsets
        taken there, constant ones as they are."""
        if not self.per_frame:
            return self
        return replace(self, heel_offset=offset_at(self.heel_offset, k), toe_offset=offset_at(self.toe_offset, k),
                       tip_offset=offset_at(self.tip_offset, k))


def offset_at(offset: np.ndarray, k) -> np.ndarray:
    """An offset at the frames ``k``: per-frame offsets (N, 3) taken there, one (3,) as it is."""
    return offset[k] if offset.ndim == 2 else offset


def _rot_dofs(j):
    return [d for d in j.dofs if d in ("rx", "ry", "rz")]


def leg_chains(motion) -> list[LegChain]:
    """The two leg chains of a motion's skeleton, with the heel, toe (ball) and toe-tip points
    of :func:`mocapviewer.analysis.footplants.foot_points` expressed in the foot's frame:
    read off the rest pose (so they are the skeleton's, whatever motion asks first) where
    they are rigid on the foot, else one per frame of this motion (a jointed midfoot such as
    NaturalMotion's, a foot bone with a length channel: the clean-up leaves those channels
    as they are, so each frame's points stay where the input has them on the foot)."""
    skel = motion.skeleton
    chains = memo(skel, "leg_chains", lambda: _leg_chains(skel))
    if memo(skel, "leg_points_rigid", lambda: _rigid_by_construction(skel, chains)):
        return chains
    return memo(motion, "leg_chains", lambda: [_on_motion(motion, c) for c in chains])


def _joints_below(skel, j: int, top: int) -> list[int] | None:
    """The joints from ``j`` up to ``top`` (not included), or None when ``top`` is not above it."""
    out = []
    while j != top:
        if j <= 0:
            return None
        out.append(j)
        j = skel.joints[j].parent
    return out


def _rigid_by_construction(skel, chains) -> bool:
    """Whether the heel, ball and tip points are rigid in the foot's frame for any motion of
    ``skel`` (then reading them per motion, an FK and a few thousand points a drag step, would
    give the rest pose's): the heel is the ankle plus the foot's rotation of a fixed offset; the ball
    and the tip hang on the joint ``footplants.foot_points`` reads them from, which is rigid
    on the foot when it is the foot bone (or a bone below it with no dofs at all) and no bone
    from the foot down to it translates or stretches (``tx ty tz l``)."""
    from ..analysis.footplants import point_joints
    joints = point_joints(skel)
    for c in chains:
        top = c.foot if c.foot is not None else c.tibia
        for j in {joints[c.side]["toe"], joints[c.side]["tip"]}:
            below = _joints_below(skel, j, top)
            if below is None or any(skel.joints[i].dofs for i in below):  # the bones below the foot: no dofs
                return False
            if top != c.tibia and any(d not in ("rx", "ry", "rz") for d in skel.joints[top].dofs):
                return False
            if skel.joints[top].parent != c.tibia and top != c.tibia:
                return False
    return True


def _leg_chains(skel) -> list[LegChain]:
    from ..analysis.footplants import leg_joints
    try:
        legs = leg_joints(skel)
    except Exception as exc:  # noqa: BLE001
        raise IKError(str(exc)) from None
    rest = Motion(skel, np.zeros((1, skel.n_channels)))
    return [_chain(skel, side, legs[side], rest) for side in ("left", "right")]


def _foot_offsets(motion, side, tib, foot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F, 3) heel, toe (ball) and toe-tip points of one side in the frame of the foot (of the
    shin without a foot bone), relative to the ankle."""
    from ..analysis.footplants import foot_points
    pts = foot_points(motion, tips=True)
    fk = motion.fk()
    G = fk.rotations[:, foot if foot is not None else tib]
    ankle = fk.positions[:, tib]
    return tuple(np.einsum("fji,fj->fi", G, pts[f"{side}_{what}"] - ankle) for what in ("heel", "toe", "tip"))


def _on_motion(motion, c: LegChain) -> LegChain:
    """The chain ``c`` with the offsets its points have on the foot at each frame of
    ``motion``; ``c`` itself where they stay at the rest pose's (to 1e-6 of the skeleton)."""
    tol = 1e-6 * max(motion.skeleton.size(), 1e-9)
    rel = _foot_offsets(motion, c.side, c.tibia, c.foot)
    if all(np.max(np.linalg.norm(r - o, axis=1), initial=0.0) <= tol
           for r, o in zip(rel, (c.heel_offset, c.toe_offset, c.tip_offset))):
        return c
    return replace(c, heel_offset=rel[0], toe_offset=rel[1], tip_offset=rel[2])


def _chain(skel, side: str, lj: dict, rest) -> LegChain:
    tib = lj["shin"]
    feet = lj.get("foot")
    feet = [] if feet is None else ([feet] if isinstance(feet, (int, np.integer)) else list(feet))
    foot = int(feet[0]) if feet else None
    toes = lj.get("toes", feet[1] if len(feet) > 1 else None)
    femur = skel.joints[tib].parent
    if femur <= 0:
        raise IKError(f"the {side} leg has no thigh bone above its shin")
    hip = skel.joints[femur].parent
    jf, jt = skel.joints[femur], skel.joints[tib]
    if len(_rot_dofs(jf)) != 3:
        raise IKError(f"{jf.name} needs 3 rotation dofs for leg IK (it has {' '.join(jf.dofs) or 'none'})")
    if any(d in jf.dofs or d in jt.dofs for d in ("tx", "ty", "tz")):
        raise IKError("leg IK does not support translating hip or knee joints")
    rt = _rot_dofs(jt)
    if len(rt) == 1:
        kind, axis, col = "hinge", rt[0][1], skel.channel_index(jt.name, rt[0])
        lo, hi = jt.limits[jt.dofs.index(rt[0])] if len(jt.limits) else (-1.0, 1.0)
        flex = 1.0 if (np.isinf(hi) or np.isinf(lo) or hi + lo >= 0) else -1.0
    elif len(rt) == 3:
        kind, axis, col, flex = "ball", None, None, 1.0
    else:
        raise IKError(f"{jt.name}: a knee with {len(rt)} rotation dofs is not supported")
    heel, toe, tip = (x[0] for x in _foot_offsets(rest, side, tib, foot))
    if foot is not None:
        jfo = skel.joints[foot]
        order = jfo.rotation_order
        cols = tuple(skel.channel_index(jfo.name, "r" + a) for a in order)
        fkind = {2: "two", 3: "ball"}.get(len(order), "fixed")
    else:
        order, cols, fkind = "", (), "fixed"
    return LegChain(side, hip, femur, tib, foot, toes, heel, toe, kind, axis, col, flex, fkind, cols, order, tip)


# --------------------------------------------------------------------------- the leg solver
@dataclass
class LegSolution:
    L_femur: np.ndarray   # (N, 3, 3) new local femur rotations
    G_femur: np.ndarray
    knee: np.ndarray      # (N,) hinge angle (degrees) or (N, 3, 3) local knee rotation (ball)
    G_tibia: np.ndarray
    ankle: np.ndarray     # (N, 3) reached ankle position
    stretch: np.ndarray   # (N,) length factor used (1 = none)


def solve_leg(skel, ch: LegChain, G_hip, H, L_f, knee_in, T, max_stretch: float = 0.03) -> LegSolution:
    """Put the ankle of ``ch`` on targets ``T`` (N, 3) with the hip at ``H`` (N, 3).

    ``G_hip`` (N,3,3) is the femur's parent's global rotation, ``L_f`` (N,3,3) the input local
    femur rotation and ``knee_in`` the input knee (hinge angle in degrees (N,), or local
    rotation (N,3,3) for a 3-dof knee)."""
    jf, jt = skel.joints[ch.femur], skel.joints[ch.tibia]
    l1, l2 = jf.length, jt.length
    df, dt = jf.direction, jt.direction
    Ct = skel.C[ch.tibia]
    N = len(T)
    if ch.knee_kind == "hinge":
        a = np.broadcast_to(Ct[:, _AXIS[ch.knee_axis]], (N, 3))
        e = np.broadcast_to(dt, (N, 3))
        th_e = np.radians(knee_in)
    else:
        e = np.einsum("nij,j->ni", knee_in, dt)
        a = cross(np.broadcast_to(df, (N, 3)), e)
        na = np.linalg.norm(a, axis=1)
        fallback = np.broadcast_to(Ct[:, 0], (N, 3))
        a = np.where((na > 1e-9)[:, None], a / np.maximum(na, 1e-300)[:, None], fallback)
        th_e = np.zeros(N)
    ad, ae = a @ df, np.sum(a * e, axis=1)
    alpha = e @ df - ad * ae
    beta = np.sum(cross(a, e) * df, axis=1)
    gamma = ad * ae
    rho = np.maximum(np.hypot(alpha, beta), 1e-12)
    phi = np.arctan2(beta, alpha)
    K = l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * gamma
    Dmax = np.sqrt(np.maximum(K + 2.0 * l1 * l2 * rho, 0.0))
    G_f = np.matmul(G_hip, L_f)
    w = T - H
    D = np.linalg.norm(w, axis=1)
    # the input's hip-ankle distance, from the same model
    b_e = wrap(th_e - phi)
    D_e = np.sqrt(np.maximum(K + 2.0 * l1 * l2 * rho * np.cos(b_e), 0.0))
    s = np.clip(D / np.maximum(Dmax, 1e-12), 1.0, 1.0 + max_stretch)
    kap = np.clip((D * D / (s * s) - K) / (2.0 * l1 * l2 * rho), -1.0, 1.0)
    mag = np.arccos(kap)
    sgn = np.where(np.abs(b_e) > 1e-12, np.sign(b_e), ch.flex_sign)
    th_new = np.where(np.abs(D - D_e) <= 1e-9 * (l1 + l2), th_e, phi + sgn * mag)
    # keep the input's angle branch (phi + b_e == th_e up to 2 pi)
    th_new = th_e + wrap(th_new - th_e)
    # ankle vector in the femur frame with the new knee, then the smallest hip rotation
    if ch.knee_kind == "hinge":
        Lt_new = np.matmul(np.matmul(Ct[None], euler_matrices(ch.knee_axis, np.degrees(th_new)[:, None])),
                           skel.Cinv[ch.tibia][None])
    else:
        Lt_new = np.matmul(axis_angle_matrices(a, th_new), knee_in)
    v_local = l1 * df + l2 * np.einsum("nij,j->ni", Lt_new, dt)
    u = np.einsum("nij,nj->ni", G_f, v_local)
    Q = swing_matrices(u, w)
    G_f_new = np.matmul(Q, G_f)
    L_f_new = np.matmul(np.transpose(G_hip, (0, 2, 1)), G_f_new)
    G_t_new = np.matmul(G_f_new, Lt_new)
    ankle = H + s[:, None] * (l1 * G_f_new @ df + l2 * G_t_new @ dt)
    knee_out = np.degrees(th_new) if ch.knee_kind == "hinge" else Lt_new
    return LegSolution(L_f_new, G_f_new, knee_out, G_t_new, ankle, s)


def reach(skel, ch: LegChain, knee_in) -> np.ndarray:
    """(N,) the largest hip-ankle distance of the leg (straight knee; (N,) for a 3-dof knee)."""
    jf, jt = skel.joints[ch.femur], skel.joints[ch.tibia]
    l1, l2 = jf.length, jt.length
    if ch.knee_kind == "hinge":
        a = skel.C[ch.tibia][:, _AXIS[ch.knee_axis]]
        e = jt.direction
        ad, ae = a @ jf.direction, a @ e
        alpha = e @ jf.direction - ad * ae
        beta = cross(a, e) @ jf.direction
        val = np.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * (ad * ae + np.hypot(alpha, beta)))
        return np.full(len(knee_in), val)
    return np.full(len(knee_in), l1 + l2)


def solve_foot(skel, ch: LegChain, G_tibia, L_foot_in, foot_in_deg, v) -> tuple[np.ndarray, np.ndarray]:
    """Point the foot's toe vector along the unit directions v (N, 3) under the new tibia.

    Returns (new foot channel values (N, k) degrees or local rotations (N,3,3) for a 3-dof
    foot, new global foot rotations (N,3,3))."""
    if ch.foot is None or ch.foot_kind == "fixed":
        return foot_in_deg, np.matmul(G_tibia, L_foot_in)
    C, Ci = skel.C[ch.foot], skel.Cinv[ch.foot]
    dhat = unit(ch.toe_offset)
    if ch.foot_kind == "two":
        d_loc = dhat @ Ci.T
        Gt_T = np.transpose(G_tibia, (0, 2, 1))
        v_loc = np.einsum("ij,njk,nk->ni", Ci, Gt_T, v)
        ang = point_two_axis(ch.foot_order, d_loc, v_loc, foot_in_deg)
        M = euler_matrices(ch.foot_order, ang)
        L = np.matmul(np.matmul(C[None], M), Ci[None])
        return ang, np.matmul(G_tibia, L)
    G_in = np.matmul(G_tibia, L_foot_in)
    cur = rotate(G_in, dhat)
    G_new = np.matmul(swing_matrices(cur, v), G_in)
    L = np.matmul(np.transpose(G_tibia, (0, 2, 1)), G_new)
    return L, G_new


# --------------------------------------------------------------------------- compiled solver
# The clean-up's fixed-point loop (leg IK, foot pointing, ankle-target correction) for the
# common leg (1-dof hinge knee, 2-dof foot such as CMU's), compiled with numba when it is
# available: per frame a few dozen 3x3 products with no temporaries.  Same maths as
# solve_leg / solve_foot / point_two_axis above, which remain the reference (and the path
# for other legs); the tests check that both agree.  The kernels carry their own scalar
# rotation math (numba cannot call scipy).
HAVE_JIT = have_numba()  # numba is imported (about 0.3 s) at the solver's first call only
_njit = lazy_njit(globals(), fastmath=False)


# a kernel step compiled into its caller (numba's calls, once per frame and step, cost)
_njit_inline = _njit.with_options(inline="always")


@_njit
def _rot_axis(k, ang, out):
    c, s = np.cos(ang), np.sin(ang)
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.0
    if k == 0:
        out[0, 0] = 1.0
        out[1, 1] = c; out[1, 2] = -s
        out[2, 1] = s; out[2, 2] = c
    elif k == 1:
        out[1, 1] = 1.0
        out[0, 0] = c; out[0, 2] = s
        out[2, 0] = -s; out[2, 2] = c
    else:
        out[2, 2] = 1.0
        out[0, 0] = c; out[0, 1] = -s
        out[1, 0] = s; out[1, 1] = c


@_njit
def _mm(A, B, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@_njit
def _mtm(A, B, out):  # A^T B
    for i in range(3):
        for j in range(3):
            out[i, j] = A[0, i] * B[0, j] + A[1, i] * B[1, j] + A[2, i] * B[2, j]


@_njit
def _mv(A, x, out):
    for i in range(3):
        out[i] = A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2]


@_njit
def _mtv(A, x, out):
    for i in range(3):
        out[i] = A[0, i] * x[0] + A[1, i] * x[1] + A[2, i] * x[2]


@_njit
def _wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@_njit
def _swing(a, b, out):
    na = np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    nb = np.sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2])
    ax, ay, az = a[0] / max(na, 1e-300), a[1] / max(na, 1e-300), a[2] / max(na, 1e-300)
    bx, by, bz = b[0] / max(nb, 1e-300), b[1] / max(nb, 1e-300), b[2] / max(nb, 1e-300)
    vx, vy, vz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    c = ax * bx + ay * by + az * bz
    f = 1.0 / max(1.0 + c, 1e-12)
    # R = I + K + K^2 f,  K = [v]x,  K^2 = v v^T - |v|^2 I
    vv = vx * vx + vy * vy + vz * vz
    out[0, 0] = 1.0 + (vx * vx - vv) * f
    out[0, 1] = -vz + vx * vy * f
    out[0, 2] = vy + vx * vz * f
    out[1, 0] = vz + vy * vx * f
    out[1, 1] = 1.0 + (vy * vy - vv) * f
    out[1, 2] = -vx + vy * vz * f
    out[2, 0] = -vy + vz * vx * f
    out[2, 1] = vx + vz * vy * f
    out[2, 2] = 1.0 + (vz * vz - vv) * f


@_njit
def _point2(p, q, d, v, ref0, ref1, tmp, w, out):
    """Scalar point_two_axis: angles (a about p first, c about q) in radians -> out[0:2]."""
    # e_q x v, p-component
    if q == 0:
        exv = (0.0, -v[2], v[1])
    elif q == 1:
        exv = (v[2], 0.0, -v[0])
    else:
        exv = (-v[1], v[0], 0.0)
    A = v[p]
    B = -exv[p]
    r = np.sqrt(A * A + B * B)
    base = np.arctan2(B, A)
    x = d[p] / max(r, 1e-12)
    x = min(1.0, max(-1.0, x))
    dev = np.arccos(x)
    best = 1e300
    for k in range(2):
        sgn = 1.0 if k == 0 else -1.0
        c = base + sgn * dev
        _rot_axis(q, -c, tmp)
        _mv(tmp, v, w)
        # signed angle about e_p from d_perp to w_perp
        dp0, dp1, dp2 = d[0], d[1], d[2]
        wp0, wp1, wp2 = w[0], w[1], w[2]
        if p == 0:
            dp0 = 0.0; wp0 = 0.0
        elif p == 1:
            dp1 = 0.0; wp1 = 0.0
        else:
            dp2 = 0.0; wp2 = 0.0
        cx, cy, cz = dp1 * wp2 - dp2 * wp1, dp2 * wp0 - dp0 * wp2, dp0 * wp1 - dp1 * wp0
        cp = cx if p == 0 else (cy if p == 1 else cz)
        a = np.arctan2(cp, dp0 * wp0 + dp1 * wp1 + dp2 * wp2)
        e = _wrap(a - ref0) ** 2 + _wrap(c - ref1) ** 2
        if e < best:  # first branch wins ties, as in point_two_axis
            best = e
            out[0] = ref0 + _wrap(a - ref0)
            out[1] = ref1 + _wrap(c - ref1)


@_njit_inline
def _knee_model(Ct, kax, df, dt, l1, l2):
    """(phi, rho, K, Dmax) of the hinge's law of cosines, as in solve_leg:
    |A - H|^2 = K + 2 l1 l2 rho cos(theta - phi)."""
    a0, a1, a2 = Ct[0, kax], Ct[1, kax], Ct[2, kax]
    ad = a0 * df[0] + a1 * df[1] + a2 * df[2]
    ae = a0 * dt[0] + a1 * dt[1] + a2 * dt[2]
    alpha = dt[0] * df[0] + dt[1] * df[1] + dt[2] * df[2] - ad * ae
    cx, cy, cz = a1 * dt[2] - a2 * dt[1], a2 * dt[0] - a0 * dt[2], a0 * dt[1] - a1 * dt[0]
    beta = cx * df[0] + cy * df[1] + cz * df[2]
    gamma = ad * ae
    rho = max(np.sqrt(alpha * alpha + beta * beta), 1e-12)
    phi = np.arctan2(beta, alpha)
    K = l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * gamma
    return phi, rho, K, np.sqrt(max(K + 2.0 * l1 * l2 * rho, 0.0))


@_njit_inline
def _input_knee(knee_deg, flex, phi, rho, K, l1, l2):
    """(angle in radians, hip-ankle distance, side of straight: +-1) of the input knee."""
    th_e = np.radians(knee_deg)
    b_e = _wrap(th_e - phi)
    D_e = np.sqrt(max(K + 2.0 * l1 * l2 * rho * np.cos(b_e), 0.0))
    sgn = flex
    if abs(b_e) > 1e-12:
        sgn = 1.0 if b_e > 0 else -1.0
    return th_e, D_e, sgn


@_njit_inline
def _knee_angle(D, th_e, D_e, sgn, phi, rho, K, Dmax, l1, l2, ms):
    """(knee angle in radians, stretch) putting the ankle at distance D from the hip; the
    input's angle th_e (at distance D_e) where D is D_e, on the input's side of straight."""
    s = min(max(D / max(Dmax, 1e-12), 1.0), 1.0 + ms)
    kap = (D * D / (s * s) - K) / (2.0 * l1 * l2 * rho)
    kap = min(1.0, max(-1.0, kap))
    if abs(D - D_e) <= 1e-9 * (l1 + l2):
        th = th_e
    else:
        th = phi + sgn * np.arccos(kap)
    return th_e + _wrap(th - th_e), s


@_njit_inline
def _target_miss(f, mh, mt, Th, Tt, heel, toe, u):
    """Distance of the held heel and toe of frame f from their targets; the ankle's
    correction (the heel's miss where it is held, else the toe's) into u."""
    e2 = 0.0
    for i in range(3):
        eh = Th[f, i] - heel[i] if mh[f] else 0.0
        et = Tt[f, i] - toe[i] if mt[f] else 0.0
        e2 += eh * eh + et * et
        u[i] = eh if mh[f] else et
    return np.sqrt(e2)


@_njit_inline
def _reaim(f, Tt, tl, AA, vv, x3):
    """The ankle target AA back on the toe target Tt[f]'s sphere (radius tl), the toe
    direction vv towards the toe target."""
    for i in range(3):
        x3[i] = Tt[f, i] - AA[i]
    nx = np.sqrt(x3[0] ** 2 + x3[1] ** 2 + x3[2] ** 2)
    for i in range(3):
        vv[i] = x3[i] / max(nx, 1e-300)
        AA[i] = Tt[f, i] - tl * vv[i]


@_njit_inline
def _needed_place(f, both, Tt, tl, ank, u, AA, x3):
    """Where the targets were not met: the place the ankle needs, the last solved ankle plus
    its correction (on the toe target's sphere when heel and toe are held)."""
    for i in range(3):
        AA[i] = ank[i] + u[i]
    if both:
        for i in range(3):
            x3[i] = Tt[f, i] - AA[i]
        nx = np.sqrt(x3[0] ** 2 + x3[1] ** 2 + x3[2] ** 2)
        for i in range(3):
            AA[i] = Tt[f, i] - tl * x3[i] / max(nx, 1e-300)


@_njit_inline
def _store_step(f, it, th, s, ang, hipR, Gf, T1, L_out, knee_out, foot_out, stretch_out, it_out):
    """The outputs of frame f after step it (local femur from the global one)."""
    _mtm(hipR, Gf, T1)
    for i in range(3):
        for j in range(3):
            L_out[f, i, j] = T1[i, j]
    knee_out[f] = np.degrees(th)
    foot_out[f, 0] = np.degrees(ang[0])
    foot_out[f, 1] = np.degrees(ang[1])
    stretch_out[f] = s
    it_out[f] = it + 1


@_njit
def fixed_point_kernel(hipR, H, Gfe, knee_in_deg, foot_in_deg, A0, v0, mh, mt, aim, Th, Tt,
                       l1, l2, df, dt, Ct, Cti, kax, flex, Cf, Cfi, p, q, o_h, o_t,
                       ms, tol, iterations,
                       L_out, knee_out, foot_out, stretch_out, err_out, A_out, it_out):
    """:func:`fixed_point` frame by frame (hinge knee about axis kax of the tibia's frame Ct,
    2-dof foot with axes p, q of the foot's frame Cf); outputs into the ``*_out`` arrays.
    Each step: the knee angle for the hip-ankle distance, the hip's smallest rotation onto
    the ankle target, the foot pointed along vv, the heel and toe's miss.  The leg and foot
    poses stay written out here: as helpers their twenty-odd array arguments cost reference
    counting, 10-30 % of the kernel's time (measured)."""
    phi, rho, K, Dmax = _knee_model(Ct, kax, df, dt, l1, l2)
    tl = np.sqrt(o_t[0] ** 2 + o_t[1] ** 2 + o_t[2] ** 2)
    dloc = np.empty(3)
    _mv(Cfi, o_t / max(tl, 1e-300), dloc)
    R = np.empty((3, 3)); Lt = np.empty((3, 3)); T1 = np.empty((3, 3)); Q = np.empty((3, 3))
    Gf = np.empty((3, 3)); Gt = np.empty((3, 3)); Gfo = np.empty((3, 3)); M = np.empty((3, 3))
    x3 = np.empty(3); y3 = np.empty(3); w = np.empty(3); u = np.empty(3); vl = np.empty(3)
    ank = np.empty(3); heel = np.empty(3); toe = np.empty(3); vv = np.empty(3); AA = np.empty(3)
    ang = np.empty(2)
    for f in range(H.shape[0]):
        th_e, D_e, sgn = _input_knee(knee_in_deg[f], flex, phi, rho, K, l1, l2)
        for i in range(3):
            AA[i] = A0[f, i]
            vv[i] = v0[f, i]
        err = 0.0
        for it in range(iterations):
            for i in range(3):
                w[i] = AA[i] - H[f, i]
            D = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
            th, s = _knee_angle(D, th_e, D_e, sgn, phi, rho, K, Dmax, l1, l2, ms)
            _rot_axis(kax, th, R)  # the leg: knee at th, hip turned onto w
            _mm(Ct, R, T1)
            _mm(T1, Cti, Lt)
            _mv(Lt, dt, x3)
            for i in range(3):
                vl[i] = l1 * df[i] + l2 * x3[i]
            _mv(Gfe[f], vl, u)
            _swing(u, w, Q)
            _mm(Q, Gfe[f], Gf)
            _mm(Gf, Lt, Gt)
            _mv(Gf, df, x3)
            _mv(Gt, dt, y3)
            for i in range(3):
                ank[i] = H[f, i] + s * (l1 * x3[i] + l2 * y3[i])
            _mtv(Gt, vv, x3)  # the foot: its toe vector along vv under the new tibia
            _mv(Cfi, x3, y3)
            _point2(p, q, dloc, y3, np.radians(foot_in_deg[f, 0]), np.radians(foot_in_deg[f, 1]), T1, x3, ang)
            _rot_axis(p, ang[0], R)
            _rot_axis(q, ang[1], T1)
            _mm(T1, R, M)
            _mm(Cf, M, T1)
            _mm(T1, Cfi, M)
            _mm(Gt, M, Gfo)
            _mv(Gfo, o_h, x3)
            _mv(Gfo, o_t, y3)
            for i in range(3):
                heel[i] = ank[i] + x3[i]
                toe[i] = ank[i] + y3[i]
            err = _target_miss(f, mh, mt, Th, Tt, heel, toe, u)
            _store_step(f, it, th, s, ang, hipR[f], Gf, T1, L_out, knee_out, foot_out, stretch_out, it_out)
            if err <= tol:
                break
            for i in range(3):
                AA[i] += u[i]
            if aim[f]:
                _reaim(f, Tt, tl, AA, vv, x3)
        if err > tol:
            _needed_place(f, aim[f], Tt, tl, ank, u, AA, x3)
        for i in range(3):
            A_out[f, i] = AA[i]
        err_out[f] = err


# --------------------------------------------------------------------------- the fixed-point loop
@dataclass
class LegInput:
    """A leg's input joints at N frames: what the solvers start from."""
    hipR: np.ndarray      # (N, 3, 3) global rotation of the femur's parent
    G_femur: np.ndarray   # (N, 3, 3) global femur rotation
    L_femur: np.ndarray   # (N, 3, 3) local femur rotation
    knee: np.ndarray      # hinge angle (N,) in degrees, or local knee rotation (N, 3, 3)
    L_foot: np.ndarray    # (N, 3, 3) local foot rotation (the tibia's, without a foot)
    foot: np.ndarray      # (N, k) foot rotation channels, degrees

    @classmethod
    def at(cls, ch: LegChain, G: np.ndarray, channels: np.ndarray, idx: np.ndarray) -> "LegInput":
        """From the global rotations G (F, J, 3, 3) and channels of a motion at frames idx."""
        hipR, Gfe, Gte = G[idx, ch.hip], G[idx, ch.femur], G[idx, ch.tibia]
        L_f = np.matmul(np.transpose(hipR, (0, 2, 1)), Gfe)
        knee = channels[idx, ch.knee_col] if ch.knee_kind == "hinge" else np.matmul(np.transpose(Gfe, (0, 2, 1)), Gte)
        G_foot = G[idx, ch.foot if ch.foot is not None else ch.tibia]
        L_foot = np.matmul(np.transpose(Gte, (0, 2, 1)), G_foot)
        foot = channels[idx][:, list(ch.foot_cols)] if ch.foot_cols else np.zeros((idx.size, 0))
        return cls(hipR, Gfe, L_f, knee, L_foot, foot)

    def take(self, k: np.ndarray) -> "LegInput":
        """The input at the rows ``k`` of these frames."""
        return LegInput(self.hipR[k], self.G_femur[k], self.L_femur[k], self.knee[k], self.L_foot[k], self.foot[k])


@dataclass
class FixedPoint:
    """What :func:`fixed_point` ends on, per frame."""
    sol: LegSolution      # the leg (the compiled kernel fills L_femur, knee and stretch only)
    foot: np.ndarray      # foot channels (N, 2) degrees, or local foot rotations (N, 3, 3)
    err: np.ndarray       # (N,) distance left between the held points and their targets
    ankle: np.ndarray     # (N, 3) the last step's ankle target; where missed, the place needed
    iterations: int

    @classmethod
    def combine(cls, parts: list, n: int) -> "FixedPoint":
        """One result for N = ``n`` frames from ``parts`` [(rows, FixedPoint of those rows)]."""
        def gather(get):
            vals = [(k, get(r)) for k, r in parts]
            if vals[0][1] is None:
                return None
            out = np.empty((n,) + vals[0][1].shape[1:])
            for k, x in vals:
                out[k] = x
            return out

        sol = LegSolution(*(gather(lambda r, f=f: getattr(r.sol, f)) for f in
                            ("L_femur", "G_femur", "knee", "G_tibia", "ankle", "stretch")))
        return cls(sol, gather(lambda r: r.foot), gather(lambda r: r.err), gather(lambda r: r.ankle),
                   max(r.iterations for _, r in parts))


def foot_pose(skel, ch: LegChain, legin: LegInput, H, fp: FixedPoint) -> tuple[np.ndarray, np.ndarray]:
    """(ankle (N, 3), global foot rotation (N, 3, 3)) of the leg ``fp`` solved, hips at H."""
    jf, jt = skel.joints[ch.femur], skel.joints[ch.tibia]
    G_f = np.matmul(legin.hipR, fp.sol.L_femur)
    if ch.knee_kind == "hinge":
        Lt = np.matmul(np.matmul(skel.C[ch.tibia][None], euler_matrices(ch.knee_axis, fp.sol.knee[:, None])),
                       skel.Cinv[ch.tibia][None])
    else:
        Lt = fp.sol.knee
    G_t = np.matmul(G_f, Lt)
    ankle = H + fp.sol.stretch[:, None] * (jf.length * G_f @ jf.direction + jt.length * G_t @ jt.direction)
    if ch.foot is None or ch.foot_kind == "fixed":
        L = legin.L_foot
    elif ch.foot_kind == "two":
        L = np.matmul(np.matmul(skel.C[ch.foot][None], euler_matrices(ch.foot_order, fp.foot)), skel.Cinv[ch.foot][None])
    else:
        L = fp.foot
    return ankle, np.matmul(G_t, L)


def fixed_point(skel, ch: LegChain, legin: LegInput, H, A, v, mh, mt, Th, Tt, max_stretch: float,
                tol: float, iterations: int, jit: bool = True) -> FixedPoint:
    """Put the held heel (``mh``) and toe (``mt``) of leg ``ch`` on their targets Th, Tt (N, 3)
    with the hip at H: solve the leg for the ankle target A, point the foot along v (unit),
    move A by the heel's miss (else the toe's) and repeat, up to ``iterations`` steps or until
    within ``tol``.  With heel and toe both held the ankle target stays on the toe target's
    sphere and the foot is re-aimed at it.  Where the targets stay out of reach the returned
    ankle target is the place the ankle needs (the steps' sum drifts one miss further each
    step).  The toe point is the chain's (``ch.on_tip()``: the toe tip).  The compiled kernel
    runs for a hinge knee and a 2-dof foot whose points are rigid on it (``jit``)."""
    if HAVE_JIT and ch.knee_kind == "hinge" and ch.foot_kind == "two" and not ch.per_frame and jit:
        return _fixed_point_jit(skel, ch, legin, H, A, v, mh, mt, Th, Tt, max_stretch, tol, iterations)
    return _fixed_point_numpy(skel, ch, legin, H, A, v, mh, mt, Th, Tt, max_stretch, tol, iterations)


def _fixed_point_numpy(skel, ch, legin, H, A, v, mh, mt, Th, Tt, ms, tol, iterations) -> FixedPoint:
    """:func:`fixed_point` with solve_leg / solve_foot, each step on the frames still missing."""
    both = mh & mt
    tl = np.broadcast_to(np.linalg.norm(ch.toe_offset, axis=-1), (len(H),))[:, None]
    act = np.arange(len(H))
    sol, fo, its = None, None, 0
    errs = np.zeros(len(H))
    A_need = A.copy()
    for it in range(iterations):
        sl = solve_leg(skel, ch, legin.hipR[act], H[act], legin.L_femur[act], legin.knee[act], A[act], ms)
        ca = ch.take(act)
        fa, Ga = solve_foot(skel, ca, sl.G_tibia, legin.L_foot[act], legin.foot[act], v[act])
        if sol is None:
            sol, fo = sl, fa
        else:
            for name in ("L_femur", "G_femur", "knee", "G_tibia", "ankle", "stretch"):
                getattr(sol, name)[act] = getattr(sl, name)
            fo[act] = fa
        heel = sl.ankle + rotate(Ga, ca.heel_offset)
        toe = sl.ankle + rotate(Ga, ca.toe_offset)
        mha, mta, ba = mh[act], mt[act], both[act]
        eh = np.where(mha[:, None], Th[act] - heel, 0.0)
        et = np.where((mta & ~mha)[:, None], Tt[act] - toe, 0.0)
        eb = np.where(ba[:, None], Tt[act] - toe, 0.0)
        e2 = np.sqrt(np.sum(eh * eh + et * et + eb * eb, axis=1))
        errs[act] = e2
        A_need[act] = sl.ankle + eh + et  # where the ankle needs to be for this step's foot
        its = it + 1
        keep = e2 > tol
        if not keep.any():
            break
        act, eh, et, ba = act[keep], eh[keep], et[keep], ba[keep]
        A[act] = A[act] + eh + et
        if ba.any():
            k = act[ba]
            A[k] = Tt[k] - tl[k] * unit(Tt[k] - A[k])
            v[k] = unit(Tt[k] - A[k])
    miss = errs > tol
    if miss.any():
        A[miss] = A_need[miss]
        k = np.flatnonzero(miss & both)
        A[k] = Tt[k] - tl[k] * unit(Tt[k] - A[k])
    return FixedPoint(sol, fo, errs, A, its)


def _zero_nan(x) -> np.ndarray:
    """Targets (finite, NaN where not held) with 0 for NaN, float64 and contiguous for the kernel
    (np.nan_to_num's answer there, without its overhead)."""
    x = np.asarray(x, dtype=np.float64)
    return np.ascontiguousarray(np.where(np.isnan(x), 0.0, x))


def _fixed_point_jit(skel, ch, legin, H, A, v, mh, mt, Th, Tt, ms, tol, iterations) -> FixedPoint:
    """:func:`fixed_point` through the compiled kernel (hinge knee, 2-dof foot)."""
    n = len(H)
    L = np.empty((n, 3, 3)); knee = np.empty(n); fo = np.empty((n, 2)); st = np.empty(n)
    err = np.empty(n); Aout = np.empty((n, 3)); its = np.zeros(n, dtype=np.int64)
    jf, jt = skel.joints[ch.femur], skel.joints[ch.tibia]
    f64 = lambda x: np.ascontiguousarray(x, dtype=np.float64)  # noqa: E731
    fixed_point_kernel(f64(legin.hipR), f64(H), f64(legin.G_femur), f64(legin.knee), f64(legin.foot), f64(A),
                       f64(v), np.ascontiguousarray(mh), np.ascontiguousarray(mt), np.ascontiguousarray(mh & mt),
                       _zero_nan(Th), _zero_nan(Tt), float(jf.length), float(jt.length),
                       f64(jf.direction), f64(jt.direction), f64(skel.C[ch.tibia]), f64(skel.Cinv[ch.tibia]),
                       "xyz".index(ch.knee_axis), float(ch.flex_sign), f64(skel.C[ch.foot]), f64(skel.Cinv[ch.foot]),
                       "xyz".index(ch.foot_order[0]), "xyz".index(ch.foot_order[1]), f64(ch.heel_offset),
                       f64(ch.toe_offset), float(ms), float(tol), iterations, L, knee, fo, st, err, Aout, its)
    return FixedPoint(LegSolution(L, None, knee, None, None, st), fo, err, Aout, int(its.max()) if n else 0)

