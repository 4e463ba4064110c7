"""Gait events from foot-plant intervals: per step of each foot its heel strike, toe strike,
heel off and toe off (the thesis' Figure 4.1), their comparison with hand labels, and the
support phases (both feet down, both feet up) the gait-sanity tests read.

A step of a foot is a run of its merged heel and toe intervals (``footplants.stances``):
heel strike and heel off are the first and last frame of its heel intervals, toe strike and
toe off those of its toe intervals (``*_toe`` runs from toe strike to toe off, the pivot on
the toe tip included).  An event is ``None`` where the step lacks it (no heel interval: a toe
walker; no toe interval) or where the clip cuts the step (an interval starting at the clip's
first frame has no strike in the clip, one ending at its last frame no off).
"""
from __future__ import annotations

import numpy as np

from ..core import filters
from ..core.intervals import intervals_to_mask
from .footplants import stances

EVENTS = ("heel_strike", "toe_strike", "heel_off", "toe_off")
KINDS = EVENTS + ("ball_off",)  # the detector and the labels also give ball off
SIDES = ("left", "right")


def gait_events(plants: dict, n_frames: int) -> dict:
    """{side: [{"heel_strike": f, "toe_strike": f, "heel_off": f, "toe_off": f}, ...]} from
    the four interval lists (any event None where the step lacks it or the clip cuts it)."""
    out = {}
    last = int(n_frames) - 1
    for side in SIDES:
        steps = []
        for a, b in stances(plants)[side]:
            ev = dict.fromkeys(EVENTS)
            for what, on, off in (("heel", "heel_strike", "heel_off"), ("toe", "toe_strike", "toe_off")):
                ivs = [iv for iv in plants.get(f"{side}_{what}", []) if iv[1] >= a and iv[0] <= b]
                if ivs:
                    s, e = min(int(iv[0]) for iv in ivs), max(int(iv[1]) for iv in ivs)
                    ev[on] = None if s <= 0 else s
                    ev[off] = None if e >= last else e
            steps.append(ev)
        out[side] = steps
    return out


def step_span(ev: dict, n_frames: int) -> tuple[int, int]:
    """The frames a step covers: from its first strike (the clip's first frame when it has
    none) to its last off (the clip's last frame when it has none)."""
    on = [ev[k] for k in ("heel_strike", "toe_strike") if ev.get(k) is not None]
    off = [ev[k] for k in ("heel_off", "ball_off", "toe_off") if ev.get(k) is not None]
    s = min(on) if on else 0
    e = max(off) if off and (ev.get("toe_off") is not None or ev.get("toe_strike") is None) else n_frames - 1
    if off and e < s:
        e = max(off + [s])
    return s, e


def match_steps(a: list, b: list, n_frames: int) -> list[tuple[int, int]]:
    """One-to-one pairs (i, j) of steps of ``a`` and ``b`` whose spans overlap, largest
    overlap first."""
    sa = [step_span(e, n_frames) for e in a]
    sb = [step_span(e, n_frames) for e in b]
    cand = sorted(((min(x[1], y[1]) - max(x[0], y[0]) + 1, i, j) for i, x in enumerate(sa)
                   for j, y in enumerate(sb) if min(x[1], y[1]) >= max(x[0], y[0])), reverse=True)
    used_a, used_b, pairs = set(), set(), []
    for _, i, j in cand:
        if i not in used_a and j not in used_b:
            used_a.add(i)
            used_b.add(j)
            pairs.append((i, j))
    return sorted(pairs)


def compare_events(detected: dict, labelled: dict, n_frames: int, kinds=KINDS, segment=None) -> dict:
    """Per event kind, the detected events against the labelled ones: {"kind": {"errors":
    [|d - l| frames], "mean", "max", "missed" (labelled, not detected), "extra" (detected, not
    labelled)}, "steps": {"missed", "extra"}}.  Steps are matched per foot by overlap; with
    ``segment`` ([a, b]: the labelled frames) detected steps outside it are left out, and so
    are detected events outside it (a step the segment cuts has those labelled null)."""
    out = {k: {"errors": [], "missed": 0, "extra": 0} for k in kinds}
    steps = {"missed": 0, "extra": 0}
    a, b = segment if segment is not None else (0, n_frames - 1)
    for side in SIDES:
        D = [e for e in detected.get(side, []) if step_span(e, n_frames)[1] >= a and step_span(e, n_frames)[0] <= b]
        L = labelled.get(side, [])
        pairs = match_steps(D, L, n_frames)
        steps["missed"] += len(L) - len(pairs)
        steps["extra"] += len(D) - len(pairs)
        matched_d, matched_l = {i for i, _ in pairs}, {j for _, j in pairs}
        for i, j in pairs:
            for k in kinds:
                d, lab = D[i].get(k), L[j].get(k)
                if d is not None and lab is not None:
                    out[k]["errors"].append(abs(int(d) - int(lab)))
                elif lab is not None:
                    out[k]["missed"] += 1
                elif d is not None and a <= d <= b:  # beyond the segment a label cannot say
                    out[k]["extra"] += 1
        for j, ev in enumerate(L):
            if j not in matched_l:
                for k in kinds:
                    out[k]["missed"] += ev.get(k) is not None
        for i, ev in enumerate(D):
            if i not in matched_d:
                for k in kinds:
                    out[k]["extra"] += ev.get(k) is not None and a <= ev[k] <= b
    for k in kinds:
        e = out[k]["errors"]
        out[k]["mean"] = float(np.mean(e)) if e else 0.0
        out[k]["max"] = int(max(e)) if e else 0
    out["steps"] = steps
    return out


def support(plants: dict, n_frames: int, frames=None) -> dict:
    """Support phases over ``frames`` (a bool mask, default all): the shares of frames with
    both feet up ("flight") and both feet down ("double"), and the both-feet-up runs
    ([s, e] frame intervals), each foot down while any of its heel or toe intervals is."""
    n = int(n_frames)
    down = {side: intervals_to_mask(st, n) for side, st in stances(plants).items()}
    sel = np.ones(n, bool) if frames is None else np.asarray(frames, bool)
    up = ~down["left"] & ~down["right"] & sel
    both = down["left"] & down["right"] & sel
    total = max(1, int(sel.sum()))
    from ..core.intervals import mask_to_intervals
    return {"flight": float(up.sum()) / total, "double": float(both.sum()) / total,
            "flight_runs": mask_to_intervals(up), "double_runs": mask_to_intervals(both), "frames": total}


# ------------------------------------------------------------------ the knee method's opinion
KNEE_HS_AFTER = 0.04   # heel strike: this share of a stride after the other knee's full extension
EXTENSION_BEFORE = 0.45  # the terminal-stance extension lies within this share of a stride before the swing peak
DISAGREE_S = 5 / 120.0  # the two methods disagree when their events are more than this apart (s)
GROUND_NEAR = 0.25  # a knee event is a step's when the foot is low (a plant's height) within half a step of it


def knee_events(motion) -> dict:
    """{side: {"heel_strike": [frames], "toe_off": [frames]}} read from the knee curves alone
    (thesis 4.1.2; ``footplants.knee_swings`` finds each knee's swings on its low-passed
    flexion): a foot's heel strikes as the other leg stretches most -- ``KNEE_HS_AFTER`` of a
    stride after the other knee's full extension before its swing -- and its toes leave when
    its own knee has flexed half-way from that extension to its swing peak (where
    ``footplants.knee_air`` starts the foot's time in the air).  Raises KneeNotApplicable
    for motions that are no cyclic gait, and where a foot does not come down to the floor
    (its lower point within the plant height of the ground) within half a step
    (``GROUND_NEAR`` of a stride) of half or more of its knee heel strikes: knees that swing
    while the feet stay up (a swim, a cartwheel's legs overhead) tell nothing of steps."""
    from . import footplants as fp
    ang = fp.knee_angles(motion)
    f0, conc = fp.gait_frequency(ang["left"], ang["right"], motion.fps)
    if conc < 0.25:
        raise fp.KneeNotApplicable(f"no clear stride frequency ({f0:.2f} Hz holds {100 * conc:.0f} % of the knees' energy)")
    period = motion.fps / f0
    n = motion.n_frames
    ext = {s: knee_extensions(ang[s], motion.fps, f0) for s in SIDES}
    for s in SIDES:  # as the knee method (footplants.detect_knee) asks
        if len(fp.knee_swings(ang[s], motion.fps, f0)[0]) < 2:
            raise fp.KneeNotApplicable(f"fewer than two swings of the {s} knee: not a cyclic gait")
    out = {s: {"heel_strike": [], "toe_off": []} for s in SIDES}
    for side in SIDES:
        other = "right" if side == "left" else "left"
        for a, _, _ in ext[other][0]:
            f = int(round(a + KNEE_HS_AFTER * period))
            if f < n:
                out[side]["heel_strike"].append(f)
        for a, pk, half in ext[side][0]:
            out[side]["toe_off"].append(half)
    return _on_the_ground(motion, out, period)


def _on_the_ground(motion, events: dict, period: float) -> dict:
    """``events`` when the feet come down to the floor at the knees' heel strikes, else
    KneeNotApplicable (``knee_events``)."""
    from . import footplants as fp
    sig = fp.signals(motion)
    w = max(1, int(round(GROUND_NEAR * period)))
    for side, kinds in events.items():
        low = np.minimum(sig.height[f"{side}_heel"], sig.height[f"{side}_toe"])
        near = filters.minimum_filter1d(low, 2 * w + 1) <= sig.scaled.height
        hs = kinds["heel_strike"]
        up = sum(not near[f] for f in hs)
        if hs and 2 * up >= len(hs):
            raise fp.KneeNotApplicable(f"the {side} foot stays off the floor at {up} of the knees' "
                                       f"{len(hs)} heel strikes: not a gait")
    return events


def knee_extensions(angle, fps: float, f0: float):
    """([(full extension before the swing, swing peak, half-way frame), ...], low-passed
    flexion) of one knee: per significant swing (``footplants.knee_swings``), the knee's
    fullest extension in the ``EXTENSION_BEFORE`` of a stride before the swing peak (terminal
    stance; the loading-response bump lies earlier) and the first frame after it where the
    flexion is half-way up to the peak.  Swings whose window the clip cuts are left out."""
    from . import footplants as fp
    swings, filt = fp.knee_swings(angle, fps, f0)
    w = int(round(EXTENSION_BEFORE * fps / f0))
    out = []
    for _, pk, _ in swings:
        if pk - w < 1:
            continue
        a = pk - w + int(np.argmin(filt[pk - w:pk + 1]))
        half = filt[a] + 0.5 * (filt[pk] - filt[a])
        out.append((a, int(pk), a + int(np.argmax(filt[a:pk + 1] >= half))))
    return out, filt


def knee_fit(disagreements: list, knee: dict) -> str | None:
    """One line when the knee method disagrees on more than half of its own events: its rule
    is the thesis' reading of walks, so on a run or a stylized gait its bars say it does not
    fit (09_01's run: every event 14-21 frames off), not where the lanes are wrong."""
    n = sum(len(v) for k in knee.values() for v in k.values())
    bad = sum(1 for d in disagreements if d["knee"] is not None)
    if not n or 2 * bad <= n:
        return None
    return f"the knee method disagrees on {bad} of its {n} events: its rule, read from walks, does not fit this take"


def disagree_frames(fps: float) -> int:
    """``DISAGREE_S`` in frames at ``fps`` (at least one)."""
    return max(1, int(round(DISAGREE_S * fps)))


def disagreements(events: dict, knee: dict, fps: float, n_frames: int) -> list[dict]:
    """Where the knee method's events (``knee_events``) and ``events`` (``gait_events``)
    disagree by more than ``DISAGREE_S``: one entry per knee event whose nearest event of the
    same kind and foot is farther ({"side", "event", "frame": that event or None when there is
    none within half a second, "knee": the knee's frame, "difference": frames or None}), and
    per event with no knee event within half a second while the knee method covers its
    frames ("knee": None)."""
    tol = disagree_frames(fps)
    far = int(round(0.5 * fps))
    out = []
    for side in SIDES:
        for kind in ("heel_strike", "toe_off"):
            main = [e[kind] for e in events.get(side, []) if e.get(kind) is not None]
            kn = knee.get(side, {}).get(kind, [])
            for k in kn:
                d = min(main, key=lambda f: abs(f - k)) if main else None
                if d is None or abs(d - k) > far:
                    out.append({"side": side, "event": kind, "frame": None, "knee": int(k), "difference": None})
                elif abs(d - k) > tol:
                    out.append({"side": side, "event": kind, "frame": int(d), "knee": int(k), "difference": int(d - k)})
            if kn:
                for f in main:
                    if kn[0] - far <= f <= kn[-1] + far and min(abs(f - k) for k in kn) > far:
                        out.append({"side": side, "event": kind, "frame": int(f), "knee": None, "difference": None})
    return sorted(out, key=lambda r: (r["frame"] if r["frame"] is not None else r["knee"], r["side"], r["event"]))
