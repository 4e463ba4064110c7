"""Blending an averaged style into a motion, and transitions between two motions (thesis 2.9, 4.2).

``blend(motion, averaged, part, ratio, strikes)``
    For every step of MOTION (from a strike of one foot to the next strike of the other foot,
    see ``mocapviewer.editing.averaging``) the averaged step of the same side is mapped onto it
    in time: frame ``f`` of a step ``[s, e)`` has the phase ``u = (f - s) / (e - s)`` and takes
    the averaged pose at sample ``u * N`` (slerp between the two neighbouring samples).  This
    gives a *style track* covering every frame; before the first and after the last strike the
    steps are extrapolated with the median step duration (alternating feet), and a missed
    strike (two strikes of the same foot in a row) gets one of the other foot at the midpoint.
    At every step boundary the small jump between the end of one averaged step and the start
    of the next one is spread over a few frames on both sides (``seam`` frames, smoothstep),
    so the track has no pops.  Each joint of BODY_PART is then slerped from MOTION's local
    rotation towards the track by RATIO.  Joints outside BODY_PART keep their channels exactly.

    The root (part ALL or LOWER):
      * rotation: the track's root rotation is relative to the style's heading frame; it is
        placed in MOTION's heading frame (MOTION's facing angle smoothed over a gait cycle),
        slerped with MOTION's root rotation, and finally turned about the vertical by the
        difference between MOTION's smoothed heading and the result's, so that the result
        faces along MOTION's path on average (no drift) while keeping the style's sway
        (``heading="frame"``: the difference on every frame, as the thesis does); the tilt is
        never touched by the vertical turn (no tilt artefacts);
      * height above the ground: interpolated towards the style's (scaled by the ratio of
        the leg lengths), then the whole body is shifted vertically so that its lowest point
        follows MOTION's (smoothed over a quarter step): no feet in the floor, none floating;
      * travel on the ground: MOTION's per-frame horizontal displacement, scaled per step by
        ``1 + RATIO * (L_style / L_motion - 1)`` (the two motions' step lengths, the style's
        carried to MOTION's leg length), so the feet neither run ahead of nor lag behind the
        body; the path keeps its shape and direction.
    Afterwards, when the lower body took part and the ratio is not 0, the foot-skate clean-up
    (``mocapviewer.editing.footskate``) runs on the result with MOTION's foot plants.

``transition(a, b, frame_a, length, strikes_a, strikes_b)``
    Plays A until FRAME_A, then blends into B over LENGTH frames (smoothstep weights from A
    to B), then plays B.  B is aligned in time at a step of the same foot as the one A is in
    at FRAME_A, at the same phase (never a left step into a right one; among the candidates,
    steps between two observed strikes first, the one whose pose is closest to A's), and
    both clips advance through the window with a common phase rate that eases from A's step
    rate to B's (a time warp, thesis 2.9).  B is
    aligned in space on the ground: rotated about the vertical so its heading at the aligned
    frame equals A's at FRAME_A, and moved so its root's ground position continues A's
    (the root's horizontal velocity is blended, then integrated).  Played on A's skeleton (B
    of another subject, the same joints: CMU 35_01 after 07_01), B's root is raised or lowered
    by how much lower its poses reach on B's own bones than on A's (the ground levels of both,
    ``averaging.ground_height``), so its feet meet the floor as they did in B.

Everything is vectorized over frames; Python loops run over joints, seams and strikes only.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..core.bodyparts import BODY_PARTS, body_part_joints, leg_length
from ..core.kinematics import channels_from_local_rotations, forward_kinematics
from ..core.motion import Motion
from ..core.rotations import (quat_conj, quat_exp, quat_log, quat_mul, quat_slerp, quats_to_matrices,
                              sample_quats, yaw_angle, yaw_matrices, yaw_quats)
from .averaging import AveragedMotion, gait_frames, merge_strikes, sample_linear, smooth, smoothed_heading
from .path import resample_motion

SEAM_FRAMES = 6


class BlendError(ValueError):
    pass


# ------------------------------------------------------------------ step phase of a motion


@dataclass
class Phase:
    strikes: np.ndarray  # (S,) float strike frames, extended past both ends of the motion
    sides: np.ndarray  # (S,) 0 left, 1 right
    real: np.ndarray  # (S,) bool: given (True) or extrapolated / inserted (False)
    side: np.ndarray  # (F,) side of the step each frame is in
    u: np.ndarray  # (F,) phase in [0, 1) inside its step
    step: np.ndarray  # (F,) index of the step (into strikes) each frame is in

    def continuous(self, f) -> np.ndarray:
        """Continuous phase (step index + u) at (fractional) frames."""
        return np.interp(f, self.strikes, np.arange(len(self.strikes), dtype=np.float64))

    def frame_at(self, phi) -> np.ndarray:
        return np.interp(phi, np.arange(len(self.strikes), dtype=np.float64), self.strikes)


def step_phase(strikes: dict, n_frames: int, default_step: float | None = None) -> Phase:
    """Cut ``n_frames`` into steps at the strikes; see the module doc for the extrapolation."""
    fr, sd = merge_strikes(strikes)
    keep = (fr >= 0) & (fr < n_frames)
    fr, sd = fr[keep].astype(np.float64), sd[keep]
    if len(fr) == 0:
        raise BlendError("no foot strike inside the motion: give left_stances/right_stances or detect its foot plants")
    real = np.ones(len(fr), dtype=bool)
    if len(fr) >= 2:
        # Missed strikes: a gap of about m+1 median steps gets m strikes, equally spaced, with
        # the parity that makes the feet alternate (two strikes of one foot in a row: m odd).
        gaps = np.diff(fr)
        alt = sd[1:] != sd[:-1]
        d0 = float(np.median(gaps[alt])) if alt.any() else float(np.median(gaps))
        want = gaps / max(d0, 1.0) - 1.0
        m = np.where(alt, 2 * np.round(want / 2), 2 * np.round((want - 1) / 2) + 1)
        m = np.maximum(m, np.where(alt, 0, 1)).astype(int)
        if m.any():
            nf, ns, nr = [fr[:1]], [sd[:1]], [real[:1]]
            for i in range(len(gaps)):  # a loop over the strikes, not the frames
                if m[i]:
                    t = fr[i] + gaps[i] * np.arange(1, m[i] + 1) / (m[i] + 1)
                    nf.append(t)
                    ns.append((sd[i] + np.arange(1, m[i] + 1)) % 2)
                    nr.append(np.zeros(m[i], bool))
                nf.append(fr[i + 1:i + 2])
                ns.append(sd[i + 1:i + 2])
                nr.append(real[i + 1:i + 2])
            fr, sd, real = np.concatenate(nf), np.concatenate(ns).astype(np.int64), np.concatenate(nr)
    d = float(np.median(np.diff(fr))) if len(fr) >= 2 else float(default_step or 60.0)
    d = max(d, 2.0)
    n_pre = int(math.ceil(fr[0] / d)) + 1
    n_post = int(math.ceil((n_frames - fr[-1]) / d)) + 1
    pre = fr[0] - d * np.arange(n_pre, 0, -1)
    post = fr[-1] + d * np.arange(1, n_post + 1)
    pre_s = (sd[0] + np.arange(n_pre, 0, -1)) % 2
    post_s = (sd[-1] + np.arange(1, n_post + 1)) % 2
    strikes_all = np.concatenate([pre, fr, post])
    sides_all = np.concatenate([pre_s, sd, post_s]).astype(np.int64)
    real_all = np.concatenate([np.zeros(n_pre, bool), real, np.zeros(n_post, bool)])
    f = np.arange(n_frames, dtype=np.float64)
    i = np.searchsorted(strikes_all, f, side="right") - 1
    u = (f - strikes_all[i]) / (strikes_all[i + 1] - strikes_all[i])
    return Phase(strikes_all, sides_all, real_all, sides_all[i], u, i)


def _smoothstep(t):
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


# ------------------------------------------------------------------ the style track


def style_track(avg: AveragedMotion, phase: Phase, seam: int = SEAM_FRAMES):
    """(quats (F, Ja, 4), heights (F,)) of the averaged motion mapped onto the steps."""
    cyc = (avg.left, avg.right)
    cat_q = np.concatenate([c.quats for c in cyc], axis=0)
    cat_h = np.concatenate([c.height for c in cyc])
    off = np.array([0, cyc[0].n + 1])
    nn = np.array([cyc[0].n, cyc[1].n])
    x = phase.u * nn[phase.side]
    i0 = np.floor(x).astype(np.int64)
    i0 = np.minimum(i0, nn[phase.side] - 1)
    frac = x - i0
    g0 = off[phase.side] + i0
    q = quat_slerp(cat_q[g0], cat_q[g0 + 1], frac[:, None])
    h = cat_h[g0] * (1 - frac) + cat_h[g0 + 1] * frac
    F = len(phase.u)
    if seam > 0 and F > 2:
        # Seams: the first frame b of every step (inside the motion, after frame 0).
        bounds = np.flatnonzero(np.diff(phase.step) != 0) + 1
        for b in bounds:
            prev = phase.side[b - 1]
            # what the previous averaged step would give at frame b (its end sample)...
            pred_q = cat_q[off[prev] + nn[prev]]
            pred_h = cat_h[off[prev] + nn[prev]]
            # ...against what the new step gives there; spread the difference over +-w frames
            dv = quat_log(quat_mul(quat_conj(pred_q), q[b]))  # (Ja, 3), q[b] = pred_q exp(dv)
            dh = h[b] - pred_h
            i = phase.step[b]
            n_prev = phase.strikes[i] - phase.strikes[i - 1]  # step durations (frames)
            n_next = phase.strikes[i + 1] - phase.strikes[i]
            w = int(max(1, min(seam, n_prev // 3, n_next // 3)))  # at most a third of either step
            lo, hi = max(0, b - w), min(F, b + w)
            fr = np.arange(lo, hi)
            c = _smoothstep((fr - (b - w) + 0.5) / (2 * w))  # 0 .. 0.5 at b .. 1
            k = np.where(fr < b, c, c - 1.0)  # before b: +c*dv ; from b on: -(1-c)*dv
            corr = quat_exp(k[:, None, None] * dv[None])
            q[lo:hi] = quat_mul(q[lo:hi], corr)
            h[lo:hi] = h[lo:hi] + k * dh
    return q, h


# ------------------------------------------------------------------ blending


def _joint_map(motion_joints, avg: AveragedMotion, part_joints):
    names = list(motion_joints)
    idx = {n: i for i, n in enumerate(avg.joint_names)}
    mj, aj, missing = [], [], []
    for j in part_joints:
        n = names[j]
        if n in idx:
            mj.append(j)
            aj.append(idx[n])
        else:
            missing.append(n)
    return np.array(mj, dtype=np.int64), np.array(aj, dtype=np.int64), missing


class BlendPlan:
    """Everything of a blend that does not depend on the ratio, so that a ratio slider only
    pays for the slerps and the write-back (``channels(ratio)``)."""

    def __init__(self, motion: Motion, avg: AveragedMotion, part: str, strikes: dict, *, seam: int = SEAM_FRAMES,
                 heading: str = "cycle"):
        part = part.upper()
        if heading not in ("cycle", "frame"):
            raise BlendError(f"heading must be 'cycle' or 'frame', got {heading!r}")
        self.heading_mode = heading
        if part not in BODY_PARTS:
            raise BlendError(f"unknown body part {part!r} (expected one of {', '.join(BODY_PARTS)})")
        self.motion = motion
        self.avg = avg
        self.part = part
        skel = motion.skeleton
        F = motion.n_frames
        if F < 2:
            raise BlendError("the motion needs at least two frames")
        self.phase = step_phase(strikes, F, default_step=0.5 * (avg.left.duration + avg.right.duration))
        ph = self.phase
        real_steps = np.diff(ph.strikes)[ph.real[:-1] & ph.real[1:]]
        cycle = 2.0 * float(np.median(real_steps)) if len(real_steps) else 2.0 * float(np.median(np.diff(ph.strikes)))
        self.cycle = cycle
        joints = body_part_joints(skel, part)
        rot_joints = [j for j in joints if skel.joints[j].rotation_order]
        self.mj, self.aj, self.missing = _joint_map(skel.joint_names, avg, rot_joints)
        if rot_joints and len(self.mj) == 0:  # (a blend that changes nothing is not a success)
            raise BlendError(f"none of {part}'s joints ({', '.join(self.missing[:4])}"
                             f"{', ...' if len(self.missing) > 4 else ''}) is in the averaged motion: "
                             "blend a style averaged on a skeleton with the same joint names")
        self.with_root = 0 in joints
        if self.with_root and (len(self.mj) == 0 or self.mj[0] != 0):
            raise BlendError("the averaged motion has no root joint matching the motion's")
        pos = motion.global_positions()
        g = gait_frames(motion, cycle, positions=pos)
        self.g = g
        self.low_m = pos[:, :, 1].min(axis=1)
        q_track, h_track = style_track(avg, ph, seam)
        self.q_m = g.quats[:, self.mj]
        T = q_track[:, self.aj]
        if self.with_root:
            T[:, 0] = quat_mul(yaw_quats(g.heading), T[:, 0])
        # hemisphere-align the track to the motion (shorter arcs; slerp picks them anyway)
        s = np.sum(T * self.q_m, axis=-1, keepdims=True)
        self.T = np.where(s < 0, -T, T)
        self.template = motion.channels
        self.k = leg_length(skel) / avg.leg_length  # style lengths -> this skeleton
        if self.with_root:
            root = skel.joints[0]
            self.tcols = {d: int(skel.channel_offset[0] + root.dofs.index(d)) for d in ("tx", "ty", "tz")
                          if d in root.dofs}
            self.h_m = g.root_pos[:, 1] - g.ground
            self.h_s = self.k * h_track
            # step lengths: the motion's chords per real step, the style's per side
            S = ph.strikes
            si = np.clip(np.round(S[:-1]).astype(int), 0, F - 1)
            ei = np.clip(np.round(S[1:]).astype(int), 0, F - 1)
            chord = np.linalg.norm((g.root_pos[ei] - g.root_pos[si])[:, [0, 2]], axis=1)
            inside = (S[:-1] >= 0) & (S[1:] <= F - 1)
            med = float(np.median(chord[inside])) if inside.any() else float(np.median(chord))
            chord = np.where(inside, chord, med)
            style_len = self.k * np.array([avg.left.step_length, avg.right.step_length])[ph.sides[:-1]]
            eps = 1e-3 * leg_length(skel)
            q_ratio = np.where(chord > eps, style_len / np.maximum(chord, eps), 1.0)
            centres = 0.5 * (S[:-1] + S[1:])
            fm = np.arange(F - 1) + 0.5
            self.step_ratio = np.interp(fm, centres, q_ratio)  # (F-1,) per inter-frame displacement
            p = g.root_pos
            self.dxz = np.diff(p[:, [0, 2]], axis=0)
        self.rot_ids = [int(j) for j in self.mj]

    def quats(self, ratio: float) -> np.ndarray:
        q = quat_slerp(self.q_m, self.T, ratio)
        if self.with_root:
            # turn about the vertical so the result's smoothed heading is the motion's
            R0 = quats_to_matrices(q[:, 0])
            yaw = yaw_angle(R0, self.g.lateral)
            if self.heading_mode == "frame":  # the thesis' per-key-frame correction
                drift = self.g.yaw - yaw
            else:
                drift = self.g.heading - smoothed_heading(yaw, self.cycle)
            q[:, 0] = quat_mul(yaw_quats(drift), q[:, 0])
        return q

    def _root_xyz(self, ratio: float) -> np.ndarray:
        """(F, 3) blended root translation before the ground fix: height towards the style's,
        travel scaled per step along MOTION's path."""
        p = self.g.root_pos
        F = len(p)
        out = np.empty((F, 3))
        out[:, 1] = p[:, 1] + ratio * (self.h_s - self.h_m)
        scale = 1.0 + ratio * (self.step_ratio - 1.0)
        out[0, [0, 2]] = p[0, [0, 2]]
        out[1:, [0, 2]] = p[0, [0, 2]] + np.cumsum(self.dxz * scale[:, None], axis=0)
        return out

    def _fast_ok(self) -> bool:
        return not any(d in ("tx", "ty", "tz", "l") for j in self.motion.skeleton.joints[1:] for d in j.dofs)

    def _fk(self, mats: np.ndarray, root_xyz: np.ndarray):
        """(positions, starts) (F, J, 3) from the blended local rotation matrices of the part's
        joints (no Euler round trip; skeletons without bone translation or length dofs)."""
        skel = self.motion.skeleton
        if getattr(self, "_local_jm", None) is None:  # joint-major: contiguous (F, 3, 3) blocks
            self._local_jm = np.ascontiguousarray(self.g.local.transpose(1, 0, 2, 3))
        L = self._local_jm.copy()
        L[self.mj] = mats.transpose(1, 0, 2, 3)
        J, F = L.shape[:2]
        G = np.empty((J, F, 3, 3))
        pos = np.empty((J, F, 3))
        start = np.empty((J, F, 3))
        G[0] = L[0]
        pos[0] = root_xyz
        start[0] = root_xyz
        for i in range(1, J):  # a loop over the joints, each step over all frames
            par = skel.parents[i]
            np.matmul(G[par], L[i], out=G[i])
            start[i] = pos[par]
            pos[i] = pos[par] + G[i] @ skel.offsets[i]
        return pos.transpose(1, 0, 2), start.transpose(1, 0, 2)

    def _ground_fix(self, positions: np.ndarray) -> np.ndarray:
        """(F,) vertical shift so the blend's lowest point follows MOTION's (smoothed over a
        quarter step): the feet neither sink into the floor nor float above it."""
        low = positions[:, :, 1].min(axis=1)
        return smooth(self.low_m - low, max(3, int(round(self.cycle / 8))))

    def channels(self, ratio: float) -> np.ndarray:
        if not 0.0 <= ratio <= 1.0:
            raise BlendError(f"ratio {ratio} is outside [0, 1]")
        skel = self.motion.skeleton
        F = self.motion.n_frames
        q = self.quats(ratio)
        mats = quats_to_matrices(q)
        L = np.empty((F, skel.n_joints, 3, 3))
        L[:, self.mj] = mats
        out = channels_from_local_rotations(skel, L, self.template, joints=self.rot_ids)
        if self.with_root and self.tcols:
            xyz = self._root_xyz(ratio)
            cols = [self.tcols.get(d) for d in ("tx", "ty", "tz")]
            for k, c in enumerate(cols):
                if c is not None:
                    out[:, c] = xyz[:, k]
            if cols[1] is not None:
                if self._fast_ok():
                    pos, _ = self._fk(mats, xyz)
                else:
                    pos = forward_kinematics(skel, out).positions
                out[:, cols[1]] += self._ground_fix(pos)
        return out

    def preview(self, ratio: float):
        """(positions, starts), each (F, J, 3) in file units: forward kinematics straight from
        the blended local rotations, without the Euler write-back (for a live slider: a
        fraction of the cost of ``channels``).  Equal to the FK of ``channels(ratio)`` except
        that 1- and 2-dof bones are not yet projected onto their dofs (about a millimetre).
        Skeletons with bone translation or length dofs take the exact path."""
        if not self._fast_ok():
            fk = self.motion.with_channels(self.channels(ratio)).fk()
            return fk.positions, fk.starts
        q = self.quats(ratio)
        xyz = self._root_xyz(ratio) if (self.with_root and self.tcols) else self.g.root_pos
        pos, starts = self._fk(quats_to_matrices(q), xyz)
        if self.with_root and "ty" in self.tcols:
            d = self._ground_fix(pos)
            pos = pos.copy()
            starts = starts.copy()
            pos[:, :, 1] += d[:, None]
            starts[:, :, 1] += d[:, None]
        return pos, starts

    def motion_at(self, ratio: float, name: str | None = None) -> Motion:
        return self.motion.with_channels(self.channels(ratio), name=name)


def footskate_cleanup(motion: Motion, footplants: dict | None):
    """The foot-skate clean-up of a blend (editing.footskate.cleanup_or_keep): (motion, message)."""
    from .footskate import cleanup_or_keep
    out, _, msg = cleanup_or_keep(motion, footplants)
    return out, msg


@dataclass
class BlendResult:
    motion: Motion
    messages: list
    plan: BlendPlan
    seconds: float


def blend(motion: Motion, avg: AveragedMotion, part: str, ratio: float, strikes: dict, *,
          footplants: dict | None = None, cleanup: bool = True, name: str | None = None,
          heading: str = "cycle") -> BlendResult:
    """Blend ``avg`` into ``motion`` for ``part`` at ``ratio`` (see the module doc).  The
    foot-skate clean-up runs when the lower body took part, ``ratio > 0`` and ``cleanup``.
    ``heading``: "cycle" (default) pins the result's facing, averaged over a gait cycle, to
    MOTION's and keeps the style's pelvis swing; "frame" pins it on every frame (the thesis'
    per-key-frame correction: the style's swing about the vertical is dropped)."""
    t0 = time.perf_counter()
    if not 0.0 <= ratio <= 1.0:
        raise BlendError(f"ratio {ratio} is outside [0, 1]")
    plan = BlendPlan(motion, avg, part, strikes, heading=heading)
    out = plan.motion_at(ratio, name=name)
    msgs = []
    if plan.missing:
        msgs.append("not in the averaged motion (left unchanged): " + ", ".join(plan.missing))
    lower = part.upper() in ("ALL", "LOWER", "LEFT_LEG", "RIGHT_LEG")
    if cleanup and lower and ratio > 0:
        out, msg = footskate_cleanup(out, footplants)
        msgs.append(msg)
        if name is not None and out.name != name:  # a new Motion named so: Motions are not renamed
            out = out.with_channels(out.channels, name=name)
    return BlendResult(out, msgs, plan, time.perf_counter() - t0)


# ------------------------------------------------------------------ transitions


def _height_on(skel, b: Motion, gb) -> np.ndarray:
    """(F,) how much higher B's root must be for its poses on ``skel``'s bones to reach the
    ground B's own reach (file units): 0 on B's own bones (another file of B's subject too)."""
    def bones(sk):  # what the poses' forward kinematics reads of a skeleton
        return [np.array([j.direction for j in sk.joints]) * np.array([j.length for j in sk.joints])[:, None],
                sk.C, sk.root_position, sk.root_orientation]
    if skel is b.skeleton or all(np.array_equal(x, y) for x, y in zip(bones(skel), bones(b.skeleton))):
        return np.zeros(b.n_frames)
    from .averaging import ground_height
    on = forward_kinematics(skel, b.channels).positions
    return gb.ground - ground_height(on, gb.cycle)


def _at_rate(b: Motion, strikes: dict, fps: float) -> tuple[Motion, dict]:
    """B sampled at ``fps`` over its own duration (a transition plays it at A's rate: taken
    frame for frame, a 60 fps B played at twice its speed), its strike frames with it."""
    r = b.fps / fps
    n = int(np.floor((b.n_frames - 1) / r + 1e-9)) + 1
    out = resample_motion(b, np.arange(n) * r).with_fps(fps)
    return out, {side: [f / r for f in frames] for side, frames in strikes.items()}


def transition(a: Motion, b: Motion, frame_a: int, length: int, strikes_a: dict, strikes_b: dict,
               name: str | None = None) -> tuple[Motion, dict]:
    """A until ``frame_a``, a ``length``-frame blend into B, then B (see the module doc).
    Returns the new motion and a dict describing the alignment."""
    if a.skeleton.joint_names != b.skeleton.joint_names or a.skeleton.n_channels != b.skeleton.n_channels:
        raise BlendError("the two motions must use the same skeleton layout (joint and channel lists)")
    Fa, Fb = a.n_frames, b.n_frames
    if not 0 <= frame_a < Fa:
        raise BlendError(f"frame {frame_a} is outside the first motion (frames 0..{Fa - 1})")
    if length < 1:
        raise BlendError("the transition needs at least one frame")
    back = b.fps / a.fps  # B's own frames per frame of the result (B resampled to A's rate)
    if abs(back - 1.0) > 1e-9:
        b, strikes_b = _at_rate(b, strikes_b, a.fps)
        Fb = b.n_frames
    pa = step_phase(strikes_a, Fa)
    pb = step_phase(strikes_b, Fb)
    side = int(pa.side[frame_a])
    u0 = float(pa.u[frame_a])
    ga = gait_frames(a, 2.0 * float(np.median(np.diff(pa.strikes))))
    gb = gait_frames(b, 2.0 * float(np.median(np.diff(pb.strikes))))
    # candidates: every step of B of the same foot, at the same phase, inside B
    cand = np.flatnonzero(pb.sides[:-1] == side)
    fb = pb.strikes[cand] + u0 * (pb.strikes[cand + 1] - pb.strikes[cand])
    ok = (fb >= 0) & (fb <= Fb - 1)
    real = pb.real[cand] & pb.real[cand + 1]  # steps between two observed strikes first
    if np.any(ok & real):
        ok &= real
    cand, fb = cand[ok], fb[ok]
    if len(cand) == 0:
        raise BlendError(f"the second motion has no {('left', 'right')[side]} step to align with")
    dur_a = float(pa.strikes[pa.step[frame_a] + 1] - pa.strikes[pa.step[frame_a]])
    dur_b = pb.strikes[cand + 1] - pb.strikes[cand]
    room = (Fb - 1 - fb) >= length * dur_b / dur_a
    # pose distance (all joints but the root) between A at frame_a and B at each candidate
    qa = ga.quats[frame_a, 1:]
    qb = sample_quats(gb.quats[:, 1:], fb)
    dist = np.sum(np.abs(np.sum(qb * qa[None], axis=-1)) * -1.0, axis=1)  # -sum |cos(half angle)|
    score = np.where(room, dist, dist + 1e6 - (Fb - fb))
    pick = int(np.argmin(score))
    jb, frame_b = int(cand[pick]), float(fb[pick])
    # common phase through the window: rate eases from A's step rate to B's
    k = np.arange(length + 1, dtype=np.float64)
    w = _smoothstep((k + 1.0) / (length + 1.0))
    w[-1] = 1.0
    rate = (1 - w) / dur_a + w / float(dur_b[pick])
    dphi = np.concatenate([[0.0], np.cumsum(rate[:-1])])
    phi_a0 = float(pa.continuous(frame_a))
    phi_b0 = float(pb.continuous(frame_b))
    ta = np.clip(pa.frame_at(phi_a0 + dphi), 0, Fa - 1)
    tb = np.clip(pb.frame_at(phi_b0 + dphi), 0, Fb - 1)
    # land the window's end on a whole frame of B (a sub-frame warp spread over the window),
    # so the tail plays B's own frames, exactly
    t_end = float(min(np.round(tb[-1]), Fb - 1))
    tb = np.clip(tb + (t_end - tb[-1]) * k / length, 0, Fb - 1)
    # the tail plays B from the frame the window ends on (the window's frames sample B up to just
    # before it): starting one later dropped a frame of B at the seam, a pop of the swinging foot
    tail = t_end + np.arange(0, int(Fb - 1 - t_end) + 1, dtype=np.float64)
    # spatial alignment of B: heading and ground position at the aligned frames
    dyaw = float(np.interp(frame_a, np.arange(Fa), ga.heading) - np.interp(frame_b, np.arange(Fb), gb.heading))
    rq = yaw_quats(np.array(dyaw))
    Ry = yaw_matrices(dyaw)
    pa0 = sample_linear(ga.root_pos, np.array([float(frame_a)]))[0]
    pb0 = sample_linear(gb.root_pos, np.array([frame_b]))[0]
    lift = _height_on(a.skeleton, b, gb)  # (Fb,) B's root raised so its poses stand on A's bones

    def b_pos(t):
        p = sample_linear(gb.root_pos, t) - pb0
        p = p @ Ry.T
        p[:, 0] += pa0[0]
        p[:, 2] += pa0[2]
        p[:, 1] += pb0[1] + np.interp(t, np.arange(Fb, dtype=np.float64), lift)
        return p

    qA = sample_quats(ga.quats, ta[:-1])
    qB = sample_quats(gb.quats, tb[:-1])
    qB[:, 0] = quat_mul(rq, qB[:, 0])
    ww = w[:-1]
    q_win = quat_slerp(qA, qB, ww[:, None])
    pA = sample_linear(ga.root_pos, ta)
    pB = b_pos(tb)
    vA, vB = np.diff(pA, axis=0), np.diff(pB, axis=0)
    v = (1 - ww)[:, None] * vA + ww[:, None] * vB
    p_win = np.empty((length, 3))
    p_win[0] = pA[0]
    p_win[1:] = pA[0] + np.cumsum(v[:-1], axis=0)
    p_win[:, 1] = (1 - ww) * pA[:-1, 1] + ww * pB[:-1, 1]
    p_next = p_win[-1] + v[-1]  # where the root goes after the window
    q_tail = sample_quats(gb.quats, tail)
    if len(tail):
        q_tail[:, 0] = quat_mul(rq, q_tail[:, 0])
        p_tail = b_pos(tail)
        p_tail[:, [0, 2]] += p_next[[0, 2]] - b_pos(np.array([tail[0]]))[0, [0, 2]]
    else:
        p_tail = np.zeros((0, 3))
    q_new = np.concatenate([q_win, q_tail], axis=0)
    p_new = np.concatenate([p_win, p_tail], axis=0)
    skel = a.skeleton
    L = quats_to_matrices(q_new)
    # templates for the angle branches: A's channels in the window, B's in the tail
    tmpl = np.concatenate([a.channels[np.round(ta[:-1]).astype(int)], b.channels[np.round(tail).astype(int)]])
    new = channels_from_local_rotations(skel, L, tmpl)
    root = skel.joints[0]
    for kk, d in enumerate(("tx", "ty", "tz")):
        if d in root.dofs:
            new[:, skel.channel_offset[0] + root.dofs.index(d)] = p_new[:, kk]
    out = np.concatenate([a.channels[:frame_a], new], axis=0)
    # keep every rotation channel continuous with A (branches of 360 degrees)
    rot_cols = [int(skel.channel_offset[i] + jj.dofs.index(dd)) for i, jj in enumerate(skel.joints)
                for dd in jj.dofs if dd in ("rx", "ry", "rz")]
    if frame_a > 0:
        un = np.degrees(np.unwrap(np.radians(out[frame_a - 1:, rot_cols]), axis=0))
        out[frame_a - 1:, rot_cols] = un
        out[:frame_a] = a.channels[:frame_a]
    info = {"side": ("left", "right")[side], "phase": round(u0, 4), "frame_b": round(frame_b * back, 3),
            "b_step": [float(pb.strikes[jb]) * back, float(pb.strikes[jb + 1]) * back],
            "yaw_deg": round(math.degrees(dyaw), 3), "frames": int(len(out)),
            "window_end_b": round(float(t_end) * back, 3)}  # (B's frames: its own rate)
    return Motion(skel, out, fps=a.fps, name=name or f"{a.name}>{b.name}", source=None), info
