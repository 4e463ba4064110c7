"""Averaged stance cycles of a walking style (thesis sections 2.9 and 4.2).

A walk is cut into *steps* at the foot strikes: a **left step** runs from a left-foot strike
to the frame before the next right-foot strike (the left foot is the support foot, then the
double support), a **right step** from a right strike to the frame before the next left
strike.  Steps are what the thesis calls the left and right stance intervals: every frame of a
walk between its first and its last strike belongs to exactly one of them.

Averaging (``average_motion``): every left step is resampled onto one common length
``N_left`` (the median left step duration in frames) at the phases ``u = k / N_left``,
``k = 0..N_left`` (both ends included: sample ``N`` is the pose at the next strike, so the
averaged left step ends where the averaged right step begins), by slerp between the two
neighbouring frames; likewise the right steps.  Each joint's local rotation ``C M C^-1`` is
then averaged across the steps, sample by sample, with the quaternion mean of Markley et al.
(the unit eigenvector of the largest eigenvalue of ``sum q q^T``, which is also what
``scipy.spatial.transform.Rotation.mean`` computes), after aligning the quaternions to one
hemisphere.  The root's rotation is first expressed relative to the walk's *heading frame*
(a rotation about the vertical by the smoothed facing angle, see ``smoothed_heading``), so
that steps taken along a curved path (the CMU 137 walks turn through more than 360 degrees)
average to the style's own sway and tilt and not to the direction they were walking in.

Step statistics kept per side: the number of steps, the mean duration (frames), the mean
horizontal root travel per step (the chord from strike to strike, file units; the forward
speed is this over the duration), the mean heading change per step (degrees, positive = a
turn to the left, about +y), and the root's height above the ground per sample (file units).
The ground is the running lowest point of the body (see ``ground_height``).

Text format (``AveragedMotion.to_text`` / ``from_text``), version 1, documented in
docs/blending.md::

    mocapviewer-averaged 1
    name drunk
    source 137_16.amc
    fps 120
    metres_per_unit 0.0564444
    leg_length 17.03
    lateral 1 0 0
    joints 31 root lfemur ...
    side left
    steps 9
    duration 61.7
    step_length 11.9
    yaw_change 2.7
    samples 62
    <62 lines: height then J quaternions x y z w>
    side right
    ...
    end

Everything is vectorized over frames and steps; the only Python loops run over the two sides.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.bodyparts import body_part_joints, leg_length
from ..core.kinematics import local_rotations
from ..core.rotations import (hemisphere_align, matrices_to_quats, quat_mul, quat_slerp, rotation_mean,
                              sample_quats, yaw_angle, yaw_quats)

FORMAT = "mocapviewer-averaged"
VERSION = 1
SIDES = ("left", "right")


class AveragingError(ValueError):
    pass


# ------------------------------------------------------------------ sampling


def sample_linear(x: np.ndarray, times: np.ndarray) -> np.ndarray:
    times = np.clip(np.asarray(times, dtype=np.float64), 0, len(x) - 1)
    i0 = np.floor(times).astype(np.int64)
    i1 = np.minimum(i0 + 1, len(x) - 1)
    frac = (times - i0).reshape(times.shape + (1,) * (x.ndim - 1))
    return x[i0] * (1 - frac) + x[i1] * frac


# ------------------------------------------------------------------ skeleton / motion measures


def local_quats(motion) -> np.ndarray:
    """(F, J, 4) local rotations C M C^-1 of every joint as quaternions, sign-continuous in time."""
    return hemisphere_align(matrices_to_quats(local_rotations(motion.skeleton, motion.channels)))


def lateral_axis(skel) -> np.ndarray:
    """The character's left direction in the root's rest frame (horizontal unit vector): from
    the right leg's first bone end to the left leg's (CMU: +x)."""
    rest = skel.rest_positions()
    try:
        lj = body_part_joints(skel, "LEFT_LEG")
        rj = body_part_joints(skel, "RIGHT_LEG")
    except Exception:
        lj = rj = []
    if lj and rj:
        v = rest[lj].mean(0) - rest[rj].mean(0)
        v[1] = 0.0
        n = np.linalg.norm(v)
        if n > 1e-9:
            return v / n
    return np.array([1.0, 0.0, 0.0])


def smooth(x: np.ndarray, window: int) -> np.ndarray:
    """Moving average over ``window`` frames along axis 0, with odd reflection at the ends so
    a linear trend (a steady turn) passes unchanged."""
    from scipy import ndimage  # scipy.ndimage costs ~0.4 s to import: only where used
    x = np.asarray(x, dtype=np.float64)
    w = int(max(1, window))
    if w <= 1 or len(x) < 3:
        return x.copy()
    pad = min(w, len(x) - 1)
    padw = [(pad, pad)] + [(0, 0)] * (x.ndim - 1)
    xp = np.pad(x, padw, mode="reflect", reflect_type="odd")
    y = ndimage.uniform_filter1d(xp, size=w, axis=0, mode="nearest")
    return y[pad:pad + len(x)]


def smooth_cyclic(x: np.ndarray, period: int) -> np.ndarray:
    """Moving average over one ``period`` with the ends padded by periodic continuation plus
    the trend (x[F + k] = x[F + k - P] + (x[F-1] - x[F-1-P])): exact for a cyclic signal on
    a linear trend, so the ends carry no ramp from a half-averaged oscillation."""
    from scipy import ndimage
    x = np.asarray(x, dtype=np.float64)
    P = int(period)
    F = len(x)
    if P <= 1 or F < P + 2:
        return smooth(x, P)
    pre = x[:P] - (x[P] - x[0])
    post = x[F - P:] + (x[F - 1] - x[F - 1 - P])
    xp = np.concatenate([pre, x, post])
    y = ndimage.uniform_filter1d(xp, size=P, axis=0, mode="nearest")
    return y[P:P + F]


def smoothed_heading(yaw: np.ndarray, cycle_frames: float) -> np.ndarray:
    """The heading of the walk: the facing angle averaged over one gait cycle (removes the
    pelvis' own swing at the cycle frequency, keeps the turns of the path)."""
    return smooth_cyclic(yaw, int(round(cycle_frames)))


def ground_height(positions: np.ndarray, cycle_frames: float) -> np.ndarray:
    """(F,) ground level: the lowest joint's height, running minimum over a cycle, smoothed
    over a cycle (follows a slowly drifting floor, as in CMU 07_01)."""
    from scipy import ndimage
    low = positions[:, :, 1].min(axis=1)
    w = int(max(3, round(cycle_frames)))
    return smooth(ndimage.minimum_filter1d(low, size=w, mode="nearest"), w)


# ------------------------------------------------------------------ strikes and steps


def strikes_from_stances(st: dict) -> dict:
    """Strike frames from merged per-foot stance intervals ({"left": [[s, e]..], ...}): the
    starts of the intervals, except an interval that starts at frame 0 (the foot was already
    down: no strike was seen)."""
    return {side: [int(s) for s, _e in st.get(side, []) if int(s) > 0] for side in SIDES}


def merge_strikes(strikes: dict) -> tuple[np.ndarray, np.ndarray]:
    """(frames, sides) sorted by frame; side 0 = left, 1 = right.  A frame given for both
    feet is an error."""
    fr = [int(f) for f in strikes.get("left", [])] + [int(f) for f in strikes.get("right", [])]
    sd = [0] * len(strikes.get("left", [])) + [1] * len(strikes.get("right", []))
    fr = np.asarray(fr, dtype=np.int64)
    sd = np.asarray(sd, dtype=np.int64)
    o = np.argsort(fr, kind="stable")
    fr, sd = fr[o], sd[o]
    if len(fr) > 1 and np.any(np.diff(fr) == 0):
        dup = fr[1:][np.diff(fr) == 0][0]
        raise AveragingError(f"both feet strike at frame {dup} (a landing on both feet?): an averaged "
                             "cycle needs alternating steps")
    return fr, sd


def complete_strikes(strikes: dict) -> dict:
    """When only one foot's strikes are known, estimate the other foot's at the midpoints
    between consecutive known strikes (a symmetric gait)."""
    have = {s: sorted(int(f) for f in strikes.get(s, [])) for s in SIDES}
    for s, o in (("left", "right"), ("right", "left")):
        if have[s] and not have[o]:
            f = np.asarray(have[s], dtype=np.float64)
            have[o] = [int(round(x)) for x in 0.5 * (f[1:] + f[:-1])]
    return have


@dataclass(frozen=True)
class Step:
    side: int  # 0 left, 1 right
    start: int  # strike frame
    end: int  # next strike frame (exclusive end of the step)


def valid_steps(strikes: dict, n_frames: int, outlier: tuple[float, float] = (0.5, 2.0)) -> list[Step]:
    """Steps between consecutive strikes of opposite feet, inside the motion, whose duration
    lies within ``outlier`` times the median (a missed or a spurious strike makes a step of
    twice or half the usual length: such steps are dropped)."""
    fr, sd = merge_strikes(strikes)
    keep = (fr >= 0) & (fr < n_frames)
    fr, sd = fr[keep], sd[keep]
    if len(fr) < 2:
        return []
    ok = sd[1:] != sd[:-1]
    dur = np.diff(fr)
    if not ok.any():
        return []
    med = float(np.median(dur[ok]))
    ok &= (dur >= outlier[0] * med) & (dur <= outlier[1] * med) & (dur >= 2)
    return [Step(int(sd[i]), int(fr[i]), int(fr[i + 1])) for i in np.flatnonzero(ok)]


# ------------------------------------------------------------------ the averaged motion


@dataclass(frozen=True, eq=False)
class SideCycle:
    quats: np.ndarray  # (N+1, J, 4) local rotations; the root's relative to the heading frame
    height: np.ndarray  # (N+1,) root height above the ground, file units
    n_steps: int
    duration: float  # mean step duration, frames
    step_length: float  # mean horizontal root travel per step (chord), file units
    yaw_change: float  # mean heading change per step, degrees (+ = left turn)

    @property
    def n(self) -> int:
        """The common length N (the cycle holds N + 1 samples, phases 0..1)."""
        return int(self.quats.shape[0] - 1)

    def resampled(self, n: int) -> "SideCycle":
        x = np.linspace(0.0, self.n, n + 1)
        return SideCycle(sample_quats(self.quats, x), sample_linear(self.height, x), self.n_steps,
                         self.duration, self.step_length, self.yaw_change)


class AveragedMotion:
    """An averaged left step and right step of a style (immutable: replace, do not mutate)."""

    def __init__(self, joint_names, left: SideCycle, right: SideCycle, *, fps: float, leg_length: float,
                 metres_per_unit: float, lateral, name: str = "", source: str = ""):
        self.joint_names = tuple(joint_names)
        self.left = left
        self.right = right
        self.fps = float(fps)
        self.leg_length = float(leg_length)
        self.metres_per_unit = float(metres_per_unit)
        self.lateral = np.asarray(lateral, dtype=np.float64)
        self.name = name
        self.source = source
        for c in (left, right):
            if c.quats.ndim != 3 or c.quats.shape[1:] != (len(self.joint_names), 4):
                raise AveragingError("averaged cycle does not match its joint list")
            if c.quats.shape[0] < 2 or c.height.shape != (c.quats.shape[0],):
                raise AveragingError("averaged cycle needs at least two samples and one height per sample")

    def __deepcopy__(self, memo):
        return self

    def side(self, s) -> SideCycle:
        return self.left if s in (0, "left") else self.right

    def with_name(self, name: str) -> "AveragedMotion":
        return AveragedMotion(self.joint_names, self.left, self.right, fps=self.fps, leg_length=self.leg_length,
                              metres_per_unit=self.metres_per_unit, lateral=self.lateral, name=name,
                              source=self.source)

    def summary(self) -> dict:
        out = {"name": self.name, "source": self.source, "fps": self.fps, "joints": len(self.joint_names)}
        for s in SIDES:
            c = self.side(s)
            out[s] = {"samples": c.n + 1, "length": c.n, "steps": c.n_steps, "duration_frames": round(c.duration, 3),
                      "step_length": round(c.step_length, 4),
                      "speed_m_per_s": round(c.step_length * self.metres_per_unit / (c.duration / self.fps), 4)
                      if c.duration > 0 else 0.0,
                      "yaw_change_deg": round(c.yaw_change, 3)}
        return out

    # -------------------------------------------------------------- text format
    def to_text(self) -> str:
        lines = [f"{FORMAT} {VERSION}",
                 "# averaged stance cycles (docs/blending.md): quaternions are x y z w, scalar last,",
                 "# local rotations C M C^-1 (root: relative to the heading frame); heights in file units",
                 f"name {self.name or '-'}", f"source {self.source or '-'}", f"fps {self.fps:.17g}",
                 f"metres_per_unit {self.metres_per_unit:.17g}", f"leg_length {self.leg_length:.17g}",
                 "lateral " + " ".join(f"{v:.17g}" for v in self.lateral),
                 f"joints {len(self.joint_names)} " + " ".join(self.joint_names)]
        for s in SIDES:
            c = self.side(s)
            lines += [f"side {s}", f"steps {c.n_steps}", f"duration {c.duration:.17g}",
                      f"step_length {c.step_length:.17g}", f"yaw_change {c.yaw_change:.17g}",
                      f"samples {c.n + 1}"]
            rows = np.concatenate([c.height[:, None], c.quats.reshape(c.n + 1, -1)], axis=1)
            lines += [" ".join(f"{v:.17g}" for v in row) for row in rows]  # exact: projects reopen to the bit
        lines.append("end")
        return "\n".join(lines) + "\n"

    @classmethod
    def from_text(cls, text: str, origin: str = "<text>") -> "AveragedMotion":
        from ..io.errors import split_lines
        raw = [ln.strip() for ln in split_lines(text)]
        lines = [(i + 1, ln) for i, ln in enumerate(raw) if ln and not ln.startswith("#")]
        if not lines:
            raise AveragingError(f"{origin}: empty file")
        head = lines[0][1].split()
        if len(head) != 2 or head[0] != FORMAT:
            raise AveragingError(f"{origin}:{lines[0][0]}: not a {FORMAT} file (first line {lines[0][1]!r})")
        if head[1] != str(VERSION):
            raise AveragingError(f"{origin}: format version {head[1]} is not supported (this program reads {VERSION})")
        pos = 1
        meta: dict = {}
        sides: dict = {}

        def err(k, msg):
            return AveragingError(f"{origin}:{lines[min(k, len(lines) - 1)][0]}: {msg}")

        def number(k, tok):
            try:
                v = float(tok)
            except ValueError:
                raise err(k, f"expected a number, found {tok!r}") from None
            if not math.isfinite(v):
                raise err(k, f"expected a finite number, found {tok!r}")
            return v

        while pos < len(lines):
            ln, txt = lines[pos]
            key, _, rest = txt.partition(" ")
            if key == "end":
                break
            if key in ("name", "source"):
                meta[key] = "" if rest.strip() == "-" else rest.strip()
            elif key in ("fps", "metres_per_unit", "leg_length"):
                meta[key] = number(pos, rest.strip())
                if meta[key] <= 0:
                    raise err(pos, f"{key} must be more than 0, found {rest.strip()!r}")
            elif key == "lateral":
                vals = rest.split()
                if len(vals) != 3:
                    raise err(pos, "lateral needs 3 numbers")
                meta[key] = [number(pos, v) for v in vals]
                if not any(meta[key]):
                    raise err(pos, "lateral must be a direction, not 0 0 0")
            elif key == "joints":
                toks = rest.split()
                if not toks or not toks[0].isdigit() or int(toks[0]) != len(toks) - 1:
                    raise err(pos, "joints line must be: joints COUNT name1 name2 ...")
                meta["joints"] = toks[1:]
            elif key == "side":
                side = rest.strip()
                if side not in SIDES or "joints" not in meta:
                    raise err(pos, "side must be left or right and come after the joints line")
                vals = {}
                pos += 1
                for want in ("steps", "duration", "step_length", "yaw_change", "samples"):
                    if pos >= len(lines):
                        raise err(pos, f"file ends before '{want}'")
                    k2, _, v2 = lines[pos][1].partition(" ")
                    if k2 != want:
                        raise err(pos, f"expected '{want}', found {lines[pos][1]!r}")
                    vals[want] = number(pos, v2.strip())
                    if want in ("steps", "samples") and vals[want] != int(vals[want]):
                        raise err(pos, f"{want} must be a whole number, found {v2.strip()!r}")
                    if want in ("steps", "duration") and vals[want] <= 0:
                        raise err(pos, f"{want} must be more than 0, found {v2.strip()!r}")
                    pos += 1
                n = int(vals["samples"])
                J = len(meta["joints"])
                if n < 2 or pos + n > len(lines):
                    raise err(pos, f"expected {n} sample lines")
                rows = []
                for k in range(pos, pos + n):
                    toks = lines[k][1].split()
                    if len(toks) != 1 + 4 * J:
                        raise err(k, f"a sample line needs {1 + 4 * J} numbers, found {len(toks)}")
                    rows.append([number(k, t) for t in toks])
                rows = np.asarray(rows)
                q = rows[:, 1:].reshape(n, J, 4)
                nq = np.linalg.norm(q, axis=-1)
                if np.any(np.abs(nq - 1) > 1e-4):
                    raise err(pos, "quaternions must have unit length")
                # re-normalised only where the digits were cut (older 12-digit files): values
                # written in full come back bit for bit
                q = np.where((np.abs(nq - 1) > 1e-14)[..., None], q / nq[..., None], q)
                sides[side] = SideCycle(q, rows[:, 0].copy(), int(vals["steps"]), vals["duration"],
                                        vals["step_length"], vals["yaw_change"])
                pos += n
                continue
            else:
                raise err(pos, f"unknown key {key!r}")
            pos += 1
        else:
            raise AveragingError(f"{origin}: missing 'end' line (file truncated?)")
        for k in ("fps", "metres_per_unit", "leg_length", "lateral", "joints"):
            if k not in meta:
                raise AveragingError(f"{origin}: missing '{k}' line")
        for s in SIDES:
            if s not in sides:
                raise AveragingError(f"{origin}: missing 'side {s}' block")
        return cls(meta["joints"], sides["left"], sides["right"], fps=meta["fps"], leg_length=meta["leg_length"],
                   metres_per_unit=meta["metres_per_unit"], lateral=meta["lateral"], name=meta.get("name", ""),
                   source=meta.get("source", ""))

    def save(self, path, protect=()) -> None:
        from ..io.atomic import atomic_write_text
        atomic_write_text(path, self.to_text(), protect=protect)

    @classmethod
    def load(cls, path) -> "AveragedMotion":
        with open(path, encoding="utf-8") as fh:
            return cls.from_text(fh.read(), origin=str(path))


# ------------------------------------------------------------------ building one


@dataclass
class GaitFrames:
    """Per-frame measures of a motion used by averaging and blending (all vectorized)."""
    quats: np.ndarray  # (F, J, 4) local rotations, sign-continuous
    root_m: np.ndarray  # (F, 3, 3) root rotation
    yaw: np.ndarray  # (F,) facing angle (rad, unwrapped)
    heading: np.ndarray  # (F,) smoothed facing angle (rad)
    ground: np.ndarray  # (F,) ground level (file units)
    root_pos: np.ndarray  # (F, 3)
    lateral: np.ndarray
    cycle: float  # gait cycle (frames) used for smoothing
    local: np.ndarray | None = None  # (F, J, 3, 3) local rotation matrices


def gait_frames(motion, cycle_frames: float, positions=None) -> GaitFrames:
    skel = motion.skeleton
    L = local_rotations(skel, motion.channels)
    q = hemisphere_align(matrices_to_quats(L))
    lat = lateral_axis(skel)
    yaw = yaw_angle(L[:, 0], lat)
    head = smoothed_heading(yaw, cycle_frames)
    pos = motion.global_positions() if positions is None else positions
    return GaitFrames(q, L[:, 0], yaw, head, ground_height(pos, cycle_frames), pos[:, 0].copy(), lat,
                      float(cycle_frames), L)


def cycle_of_steps(steps: list[Step], default: float) -> float:
    if not steps:
        return default
    return 2.0 * float(np.median([s.end - s.start for s in steps]))


def average_motion(motion, strikes: dict, *, name: str = "", source: str = "",
                   outlier: tuple[float, float] = (0.5, 2.0)) -> AveragedMotion:
    """Average the left steps and the right steps of ``motion`` (see the module doc).

    ``strikes`` is {"left": [frames], "right": [frames]}: the first frames of the stances
    (foot strikes), 0-based.  Needs at least one complete step of each side.
    """
    F = motion.n_frames
    steps = valid_steps(strikes, F, outlier)
    got = {s.side for s in steps}
    if got != {0, 1}:
        missing = " and ".join(SIDES[k] for k in (0, 1) if k not in got)
        raise AveragingError(f"no complete {missing} step in {motion.name or 'the motion'}: a step runs from a "
                             f"strike of one foot to the next strike of the other foot")
    g = gait_frames(motion, cycle_of_steps(steps, motion.fps))
    # The root relative to the heading frame; the other joints as they are.
    q = g.quats.copy()
    q[:, 0] = hemisphere_align(quat_mul(yaw_quats(-g.heading), q[:, 0]))
    height = g.root_pos[:, 1] - g.ground
    cycles = {}
    for side in (0, 1):
        st = [s for s in steps if s.side == side]
        n = max(2, int(round(float(np.median([s.end - s.start for s in st])))))
        u = np.linspace(0.0, 1.0, n + 1)
        starts = np.array([s.start for s in st], dtype=np.float64)
        ends = np.array([s.end for s in st], dtype=np.float64)
        times = starts[:, None] + u[None, :] * (ends - starts)[:, None]  # (K, N+1)
        samp = sample_quats(q, times.ravel()).reshape(len(st), n + 1, q.shape[1], 4)
        mean_q = rotation_mean(samp, axis=0)
        mean_q = hemisphere_align(mean_q)
        h = sample_linear(height, times.ravel()).reshape(len(st), n + 1).mean(axis=0)
        si, ei = starts.astype(int), np.minimum(ends.astype(int), F - 1)
        chord = np.linalg.norm((g.root_pos[ei] - g.root_pos[si])[:, [0, 2]], axis=1)
        dyaw = np.degrees(g.heading[ei] - g.heading[si])
        cycles[side] = SideCycle(mean_q, h, len(st), float(np.mean(ends - starts)), float(np.mean(chord)),
                                 float(np.mean(dyaw)))
    skel = motion.skeleton
    return AveragedMotion(skel.joint_names, cycles[0], cycles[1], fps=motion.fps, leg_length=leg_length(skel),
                          metres_per_unit=skel.metres_per_unit, lateral=g.lateral, name=name,
                          source=source or motion.name)


def blend_averaged(a: AveragedMotion, b: AveragedMotion, ratio: float, name: str = "") -> AveragedMotion:
    """Mix two styles: per side, both cycles resampled to the interpolated common length,
    slerped sample by sample by ``ratio`` (0 = a, 1 = b); heights and step statistics are
    interpolated after carrying b's lengths to a's leg length."""
    if not 0.0 <= ratio <= 1.0:
        raise AveragingError(f"ratio {ratio} is outside [0, 1]")
    common = [j for j in a.joint_names if j in b.joint_names]
    if "root" not in common and a.joint_names[0] != b.joint_names[0]:
        raise AveragingError("the two averaged motions have different roots")
    if len(common) != len(a.joint_names):
        missing = [j for j in a.joint_names if j not in b.joint_names]
        raise AveragingError(f"{b.name or 'the second'} lacks joints of {a.name or 'the first'}: {', '.join(missing)}")
    bidx = [b.joint_names.index(j) for j in a.joint_names]
    k = a.leg_length / b.leg_length
    out = {}
    for s in SIDES:
        ca, cb = a.side(s), b.side(s)
        n = max(2, int(round((1 - ratio) * ca.n + ratio * cb.n)))
        ra, rb = ca.resampled(n), cb.resampled(n)
        qb = rb.quats[:, bidx]
        out[s] = SideCycle(hemisphere_align(quat_slerp(ra.quats, qb, ratio)),
                           (1 - ratio) * ra.height + ratio * k * rb.height,
                           ca.n_steps + cb.n_steps,
                           (1 - ratio) * ca.duration + ratio * cb.duration * a.fps / b.fps,
                           (1 - ratio) * ca.step_length + ratio * k * cb.step_length,
                           (1 - ratio) * ca.yaw_change + ratio * cb.yaw_change)
    return AveragedMotion(a.joint_names, out["left"], out["right"], fps=a.fps, leg_length=a.leg_length,
                          metres_per_unit=a.metres_per_unit, lateral=a.lateral, name=name,
                          source=f"{a.name or a.source}*{1 - ratio:g}+{b.name or b.source}*{ratio:g}")
