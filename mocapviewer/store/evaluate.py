"""Evaluating an edit stack: the current motion is the fold of the enabled layers over the
source, each layer's result cached by its input and its parameters.

A change in one layer therefore re-runs only the layers above it (their input changed); a
slider tick on the top layer costs that layer alone.  The caches are bounded by the bytes
they hold (least recently used results go first) and live beside the objects they derive
from (``core.cache``): undo steps, which are records, never hold arrays of their own.

Foot plants flow through the stack with the motion: they are found on the source (at the
stack's frame rate) with the entry's method, the user's intervals winning, or inherited by a
derived motion; a layer that re-times the motion (a path edit in speed mode) carries them to
its new frames, and a layer that uses them (a clean-up) reads the ones of its input.
"""
from __future__ import annotations

from collections.abc import Mapping

import logging
from contextlib import contextmanager
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..analysis import footplants as fpm
from ..analysis import gait
from ..core.bodyparts import PLANT_PARTS
from ..core.cache import LRU, WeakLRU, memo
from ..core.intervals import map_frame
from ..editing import path as pathm
from ..editing import signal as sig
from ..editing.footskate import FootskateError, foot_slides, footskate_cleanup, repair_glitches
from .edits import Edit
from .plants import freeze_plants, map_plants, thaw_plants, with_overrides

MotionEntry = "store.entry.MotionEntry"  # annotations only: entry.py imports this module

log = logging.getLogger(__name__)

STEPS = LRU(384 << 20)  # per-layer results
PLANTS = LRU(16 << 20)  # detections
REPAIRED = LRU(96 << 20)  # a path layer's input with its capture glitches repaired (drags reuse it)
# whole stacks by entry (its steps are STEPS' results), the entry held weakly: a drag's
# intermediate documents take theirs along at once; bounded, so the old entries that undo
# steps keep do not keep all their motions alive
EVALUATIONS = WeakLRU(768 << 20, max_items=256)


_DRAG = {"merge": None, "epoch": None}  # the drag under way: its merge key, the epoch of its last step


@contextmanager
def drag_step(merge):
    """Around a command: one step of a drag (``merge``: the key joining its undo steps) lets
    go of the per-layer results the drag's previous step computed or used and this one did
    not (each step's result is replaced by the next's, and none is asked for again); results
    used before the drag stay (its start, for undo)."""
    prev = _DRAG["epoch"] if merge is not None and merge == _DRAG["merge"] else None
    epoch = STEPS.new_epoch()
    try:
        yield
    finally:
        if prev is not None:
            STEPS.forget_epoch(prev)
        _DRAG.update(merge=merge, epoch=epoch if merge is not None else None)


@dataclass(frozen=True, eq=False)
class Step:
    """One layer's result: its output motion (its input when it is off or failed)."""
    edit: Edit
    motion: object
    info: object = field(default_factory=lambda: MappingProxyType({}))
    error: str | None = None
    source_u: np.ndarray | None = None  # input frame shown by each output frame (re-timing)
    active: bool = True

    def cache_nbytes(self) -> int:
        return self.motion.cache_nbytes() + (0 if self.source_u is None else self.source_u.nbytes)


@dataclass(frozen=True, eq=False)
class Evaluation:
    source: object  # the source at the stack's frame rate
    steps: tuple
    motion: object

    def cache_nbytes(self) -> int:
        seen = {id(m): m for m in (self.source, self.motion, *(s.motion for s in self.steps))}
        return sum(m.cache_nbytes() for m in seen.values())


class LayerFailed(Exception):
    """A layer could not be evaluated on its input (the message says why)."""


# ------------------------------------------------------------------ entry points
def evaluate(entry: MotionEntry) -> Evaluation:
    return EVALUATIONS.get(entry, lambda: _evaluate(entry))


def stack_fps(entry: MotionEntry) -> float:
    """The frame rate of the stack: its last enabled frame-rate layer's, else the source's."""
    fps = entry.source.fps
    for e in entry.edits:
        if e.enabled and e.kind == "fps":
            fps = e.params.fps
    return fps


def source_at_fps(entry: MotionEntry):
    fps = stack_fps(entry)
    src = entry.source
    return src if fps == src.fps else memo(src, ("fps", fps), lambda: src.with_fps(fps))


def base_plants(entry: MotionEntry) -> tuple:
    """The plants of the source's frames: inherited or detected, the user's intervals winning."""
    notes = entry.plants
    if notes.inherited is not None:
        d = thaw_plants(notes.inherited)
    else:
        d = detection(entry)["plants"]
    return freeze_plants(with_overrides(d, notes.overrides_dict()))


def detection(entry: MotionEntry) -> dict:
    """The detector's answer on the source: {"plants", "method" used, "steps" (its reading
    per step, ``footplants.detect_footplants``), "error" or None}."""
    src = source_at_fps(entry)
    notes = entry.plants
    key = (src, notes.method, notes.overrides, notes.params)
    return PLANTS.get(key, lambda: _detect(src, notes.method, notes.overrides_dict(), notes.params))


def _detect(motion, method: str, seeds: dict, params: tuple = ()) -> dict:
    try:
        r = fpm.detect_footplants(motion, method, seeds=seeds or None, params=fpm.params_of(params))
    except Exception as exc:  # noqa: BLE001 - a motion without plants is still a motion
        if not isinstance(exc, fpm.FootplantError):
            log.exception("foot-plant detection failed on %s", motion.name)
        return {"plants": thaw_plants(()), "method": method, "steps": {}, "error": str(exc).splitlines()[0] if str(exc)
                else type(exc).__name__}
    return {"plants": {p: r[p] for p in PLANT_PARTS}, "method": r["method"], "steps": r["steps"],
            "error": None}


def retimings(steps) -> list:
    """The re-timing maps of the active layers among ``steps`` (each maps its output frames
    onto its input's), in stack order."""
    return [s.source_u for s in steps if s.active and s.source_u is not None]


def plants_at(entry: MotionEntry, index: int) -> tuple:
    """The plants of the input of layer ``index`` (len(edits): of the current motion)."""
    ev = evaluate(entry)
    maps = retimings(ev.steps[:index])
    if not maps:
        return base_plants(entry)
    return EVALUATIONS.get((entry, "plants", index), lambda: _mapped(base_plants(entry), maps))


def source_frames(entry: MotionEntry):
    """The frame of the source (fractional) each frame of the current motion shows, through
    the layers that re-time it (a ``speed`` path edit); None when none does.  Cached whole (the
    DOF curve windows ask every frame)."""
    return EVALUATIONS.get((entry, "source_frames"), lambda: _composed(
        retimings(evaluate(entry).steps)))


def _composed(maps):
    """Output frame -> source frame through re-timing maps in stack order (each maps its
    layer's output frames onto its input's); None for no map."""
    if not maps:
        return None
    u = np.asarray(maps[-1], dtype=np.float64)
    for prev in reversed(maps[:-1]):
        u = np.interp(u, np.arange(len(prev), dtype=np.float64), prev)
    return u


def _mapped(frozen: tuple, maps) -> tuple:
    d = thaw_plants(frozen)
    for u in maps:
        d = map_plants(d, u)
    return freeze_plants(d)


def final_plants(entry: MotionEntry) -> tuple:
    return plants_at(entry, len(entry.edits))


def contact(entry: MotionEntry) -> dict:
    """Which point of each foot holds at each planted frame of the current motion
    (``footplants.contact_runs`` over its effective plants: {side: [[s, e, point], ...]}).
    The ball offs are the detector's, read on the source and carried through the layers that
    re-time; a toe interval of the user's or inherited lane holding none has its own read on
    the current motion (``footplants.toe_pivots``, what a clean-up pins); a detected interval
    holding none has none (its ball does not lift off in it)."""
    return EVALUATIONS.get((entry, "contact"), lambda: _contact(entry))


def held_plants(entry: MotionEntry) -> dict:
    """The current motion's plants as a clean-up pins them (``footplants.holds``: the toe
    lanes without their drags, the heel lanes without their skids), cached: the viewer's
    markers read them every frame."""
    return EVALUATIONS.get((entry, "holds"), lambda: fpm.holds(thaw_plants(final_plants(entry))))


def _contact(entry: MotionEntry) -> dict:
    plants = thaw_plants(final_plants(entry))
    m = entry.motion
    detected = entry.plants.inherited is None
    given = dict(ball_offs(entry, retimings(evaluate(entry).steps), final_plants(entry)) or ())
    offs = {side: list(given.get(side, ())) for side in ("left", "right")}
    user = dict(entry.plants.overrides)
    held = fpm.holds(plants)
    pts = None
    for side in offs:
        if detected and f"{side}_toe" not in user:
            continue  # the detector's own toe lane: its ball offs as it read them
        for s, e in held[f"{side}_toe"]:  # (each held part, as the clean-up reads it)
            if any(s <= b < e for b in offs[side]):
                continue
            if pts is None:
                try:
                    pts = fpm.foot_points(m, tips=True)
                except fpm.FootplantError:
                    pts = {}
            if f"{side}_tip" in pts:
                piv = fpm.toe_pivots(pts[f"{side}_toe"][:, 1], pts[f"{side}_tip"][:, 1], [(s, e)], m.skeleton, m.fps)
                offs[side].append(piv[0].ball_off)
    steps = {side: [{"ball_off": b} for b in sorted(v)] for side, v in offs.items()}
    return fpm.contact_runs(plants, steps, m.n_frames)


def knee_opinion(entry: MotionEntry) -> dict | None:
    """The knee method's events (``gait.knee_events``) read on the source, as the plants
    are, and carried through the layers that re-time it; None where it does not apply (no
    cyclic gait, no legs): a layer that bends the knees (a clean-up) changes no plant, so it
    changes no opinion of them."""
    src = source_at_fps(entry)

    def read():
        try:
            return gait.knee_events(src)
        except fpm.FootplantError:
            return None
    knee = memo(src, "knee_events", read)
    maps = retimings(evaluate(entry).steps)
    if knee is None or not maps:
        return knee
    return {side: {k: [_carried(f, maps) for f in v] for k, v in d.items()} for side, d in knee.items()}


def _carried(f: int, maps) -> int:
    """A source frame carried through the re-timing layers (``core.intervals.map_frame``)."""
    for u in maps:
        f = map_frame(f, u)
    return f


def input_of(entry: MotionEntry, index: int):
    """The motion layer ``index`` reads (the motion below it)."""
    ev = evaluate(entry)
    return ev.steps[index - 1].motion if index > 0 else ev.source


@dataclass(frozen=True, eq=False)
class LayerView:
    """What a panel shows of a motion's layer of one kind: its index (None: the motion has
    none yet), the record, its result, and the motion it reads (without the layer: the
    current motion, where a new one would go)."""
    index: int | None
    edit: Edit | None
    step: Step | None
    input: object


def layer_view(entry: MotionEntry, kind: str) -> LayerView:
    i = entry.layer_index(kind)
    if i is None:
        return LayerView(None, None, None, entry.motion)
    return LayerView(i, entry.edits[i], evaluate(entry).steps[i], input_of(entry, i))


def layer_errors(entry: MotionEntry) -> list[tuple[int, str]]:
    return [(i, s.error) for i, s in enumerate(evaluate(entry).steps) if s.error]


# ------------------------------------------------------------------ the fold
def _evaluate(entry: MotionEntry) -> Evaluation:
    src = source_at_fps(entry)
    motion, key = src, (src,)
    steps: list[Step] = []
    for i, edit in enumerate(entry.edits):
        if not edit.enabled:
            steps.append(Step(edit, motion, active=False))
            continue
        needs = _needs_plants(edit)
        plants = _plants_before(entry, steps) if needs else None
        offs = ball_offs(entry, retimings(steps), plants) if needs else None
        key = (key, edit.key, plants, offs)
        inp = motion
        step = STEPS.get(key, lambda: _run(edit, inp, plants, offs))
        steps.append(step)
        motion = step.motion
    return Evaluation(src, tuple(steps), motion)


def _plants_before(entry: MotionEntry, steps: list) -> tuple:
    maps = retimings(steps)
    return _mapped(base_plants(entry), maps) if maps else base_plants(entry)


def ball_offs(entry: MotionEntry, maps, plants: tuple) -> tuple | None:
    """The detector's ball offs read on the source, carried through the re-timing ``maps``,
    as ((side, frames), ...): where a clean-up hands a toe plant over from the ball to the toe
    tip, as ``contact`` reports it -- and, on a detected toe lane, the last frame of each held
    part of ``plants``' toe intervals (the frozen plants on those frames) holding none: the ball
    holds to its end, as ``contact`` says.  None for inherited plants (a clean-up reads its own)."""
    if entry.plants.inherited is not None:
        return None
    steps = detection(entry)["steps"]
    held = fpm.holds(thaw_plants(plants))
    user = dict(entry.plants.overrides)
    out = []
    for side in ("left", "right"):
        offs = [_carried(st["ball_off"], maps) for st in steps.get(side, []) if st.get("ball_off") is not None]
        if f"{side}_toe" not in user:  # (the user's intervals holding none: read from the heights)
            offs += [e for s, e in held[f"{side}_toe"] if not any(s <= b < e for b in offs)]
        out.append((side, tuple(sorted(offs))))
    return tuple(out)


def _needs_plants(edit: Edit) -> bool:
    return edit.kind == "footskate" or (edit.kind == "path" and edit.params.cleanup and edit.params.moved)


def _run(edit: Edit, motion, plants, offs) -> Step:
    try:
        out, info, source_u = RUN[edit.kind](motion, edit.params, plants, offs)
    except LayerFailed as exc:
        return Step(edit, motion, error=str(exc))
    except (ValueError, pathm.PathError, FootskateError, sig.ScopeError) as exc:
        return Step(edit, motion, error=str(exc).splitlines()[0] or type(exc).__name__)
    return Step(edit, out, MappingProxyType(info), None, source_u)


# ------------------------------------------------------------------ the layers
def _run_signal(motion, p, plants, offs):
    nb = sig.n_bands(motion.n_frames)
    out, clamped = sig.apply_signal(motion, p.state(nb), clamp=p.clamp)
    return out, {"clamped": clamped, "bands": nb}, None


def _run_fps(motion, p, plants, offs):
    return motion, {"fps": p.fps}, None  # the frame rate is the stack's (applied to its source)


def path_curves(motion, p):
    """(fitted curve, edited curve) of a path layer on its input ``motion``."""
    T = motion.n_frames - 1
    curve0 = memo(motion, ("path_fit", p.fit_key),
                  lambda: _fit_inserted(pathm.fit_path(motion, knots=np.asarray(p.fit_knots(), np.float64) * T),
                                        p.inserted, T))
    delta = np.asarray(p.delta, dtype=np.float64).reshape(-1, 2)
    if delta.shape != curve0.ctrl.shape:
        raise LayerFailed(f"the path layer has {len(delta)} control points, its fit {curve0.n_ctrl}")
    # the same object for the same layer (the viewer's path overlays are cached by it); one slot
    # a fit, so that a drag's steps do not pile up beside its input
    slot = memo(motion, ("path_edited", p.fit_key), dict)
    if slot.get("delta") != p.delta:
        slot.update(delta=p.delta, curve=curve0.with_ctrl(curve0.ctrl + delta))
    return curve0, slot["curve"]


def _fit_inserted(curve, inserted, T: float):
    """The fitted path with the knots added after the fit inserted (its shape unchanged)."""
    for u in inserted:
        curve = curve.inserted(u * T)
    return curve


def _run_path(motion, p, plants, offs):
    curve0, curve = path_curves(motion, p)
    info = {"mode": p.mode, "turn": p.turn, "frames": motion.n_frames}
    if not p.moved:  # the fitted path itself: the motion as it is
        info["turn_weight"] = float(_turn_weight(motion, p, curve0))
        return motion, info, None
    ed = _path_edit(motion, p, plants, curve0, curve)
    out = ed.motion
    info.update(length0_m=round(ed.info["length0_m"], 4), length1_m=round(ed.info["length1_m"], 4),
                frames=out.n_frames, turn_weight=round(float(ed.info["turn_weight"]), 3))
    source_u = ed.source_u if p.mode == "speed" else None
    if p.cleanup:
        try:
            res = footskate_cleanup(out, _path_plants(plants, source_u), repair=False, max_stretch=p.stretch,
                                    ball_offs=_offs_dict(offs, source_u))
        except FootskateError as exc:
            info["footskate"] = f"skipped: {exc}"
        else:
            info["footskate"] = cleanup_summary(res)  # the slides: path_slides, when asked
            out = res.motion
    return out, info, source_u


def _path_edit(motion, p, plants, curve0, curve):
    """The path layer's edit of its input before the clean-up (with the clean-up: of the input
    with its capture glitches repaired)."""
    base = motion
    if p.cleanup:
        base = REPAIRED.get((motion, plants), lambda: repair_glitches(motion, thaw_plants(plants))[0])
    return pathm.edit_path(base, curve0, curve, p.mode, p.turn, weight=_turn_weight(base, p, curve0))


def _turn_weight(motion, p, curve0) -> float:
    """How much the root follows the path's turns (``pathm.turn_weight``), kept with the motion
    for the layer's fit: a drag step moves the path, not its fit."""
    return memo(motion, ("turn_weight", p.fit_key, p.turn), lambda: pathm.turn_weight(motion, curve0, p.turn))


def _path_plants(plants: tuple, source_u) -> dict:
    """A path layer's input plants on its output's frames (re-timed in speed mode)."""
    d = thaw_plants(plants)
    return d if source_u is None else map_plants(d, source_u)


def _offs_dict(offs: tuple | None, source_u=None) -> dict | None:
    """``ball_offs``' tuple as the clean-up takes it ({side: frames}), on the frames of a
    re-timed output where ``source_u`` maps them (a path layer's in speed mode)."""
    if offs is None:
        return None
    return {side: [f if source_u is None else map_frame(f, source_u) for f in v] for side, v in offs}


def path_slides(entry: MotionEntry) -> dict | None:
    """{part: {"before_mm", "after_mm"}}: the worst slide of each foot point within its plants
    in the path layer's edited motion before its clean-up and after it; None without a path
    layer that cleaned up.  Measured when asked (the edit made again, both measured: ~5 ms)
    and kept with the layer's result: a drag step, which would measure every step for a
    table nobody reads until the drag ends, does not."""
    return _layer_slides(entry, "path", _measure_path_slides)


def footskate_slides(entry: MotionEntry) -> dict | None:
    """The footskate layer's slide table (as :func:`path_slides`: its input before, its output
    after), measured when asked and kept with the layer's result: a path drag below the layer
    re-runs the clean-up at every step, not the measurement.  None without a working layer."""
    return _layer_slides(entry, "footskate", _measure_footskate_slides)


def _layer_slides(entry: MotionEntry, kind: str, measure) -> dict | None:
    v = layer_view(entry, kind)
    if v.index is None or not v.step.active or v.step.error:
        return None
    steps = list(evaluate(entry).steps[:v.index])
    plants = _plants_before(entry, steps)
    return memo(v.step, "slides", lambda: measure(v, plants, ball_offs(entry, retimings(steps), plants)))


def _measure_path_slides(v: LayerView, plants: tuple, offs) -> dict | None:
    if not isinstance(v.step.info.get("footskate"), dict):  # no clean-up ran (not moved, off, skipped)
        return None
    p = v.edit.params
    before = _path_edit(v.input, p, plants, *path_curves(v.input, p)).motion
    mapped, at = _path_plants(plants, v.step.source_u), _offs_dict(offs, v.step.source_u)
    return slide_table(foot_slides(before, mapped, at), foot_slides(v.step.motion, mapped, at))


def _measure_footskate_slides(v: LayerView, plants: tuple, offs) -> dict:
    d, at = thaw_plants(plants), _offs_dict(offs)
    return slide_table(foot_slides(v.input, d, at), foot_slides(v.step.motion, d, at))


def slide_table(before: dict, after: dict) -> dict:
    """{part: {"before_mm", "after_mm"}} from two foot_slides answers (the worst plant's)."""
    out = {}
    for part, v in before.items():
        w = after.get(part, [])
        out[part] = {"before_mm": round(1000 * max(v), 2) if v else 0.0,
                     "after_mm": round(1000 * max(w), 2) if w else 0.0}
    return out


def cleanup_summary(res) -> dict:
    """What a clean-up layer keeps of the clean-up's report: the root's move, whether stretch
    was stored, and the plants it let go ([part, first, last, why]: it slides too far to pin,
    the foot spins on it, or its heel and toe targets are too far apart; docs/path.md)."""
    gone = res.report.get("skipped_plants", [])
    why = res.report.get("skipped_why", [""] * len(gone))
    return {"root_offset_max_m": res.report["root_offset_max_m"],
            "stretch_stored": res.report.get("stretch_stored", False),
            "let_go": [[part, int(s), int(e), w] for (part, (s, e)), w in zip(gone, why)]}


def let_go_plants(entry: MotionEntry) -> dict:
    """{part: [[first, last, why], ...]}: the plants the motion's last clean-up let go (it
    slides too far to pin...: not held), on the current motion's frames (carried through any
    layer above that re-times).  A clean-up below the last one pinned its input, which the
    last one pinned again: only the last one's are left unheld."""
    return EVALUATIONS.get((entry, "let_go"), lambda: _last_let_go(entry))


def last_cleanup(entry: MotionEntry) -> int | None:
    """The index of the motion's last layer whose clean-up ran (a path layer's, a clean-up
    layer's), or None: its plants let go are the ones left unheld (``let_go_plants``)."""
    ev = evaluate(entry)
    for k in range(len(ev.steps) - 1, -1, -1):
        if _cleanup_report(ev.steps[k]) is not None:
            return k
    return None


def _cleanup_report(st) -> Mapping | None:
    info = st.info if st.active and not st.error and isinstance(st.info, Mapping) else {}
    rep = info.get("footskate", info)  # a path layer's clean-up, or a clean-up layer's own
    return rep if isinstance(rep, Mapping) and "let_go" in rep else None


def _last_let_go(entry: MotionEntry) -> dict:
    k = last_cleanup(entry)
    if k is None:
        return {}
    ev = evaluate(entry)
    later = retimings(ev.steps[k + 1:])
    out: dict = {}
    for part, a, b, why in _cleanup_report(ev.steps[k])["let_go"]:
        out.setdefault(part, []).append([_carried(a, later), _carried(b, later), why])
    return out


def let_go_text(info) -> str | None:
    """One line on the plants a clean-up let go (``cleanup_summary``), or None when it kept
    every plant: their slides are not held, so the slide table's "after" shows them."""
    gone = info.get("let_go") if isinstance(info, Mapping) else None
    if not gone:
        return None
    plants = ", ".join(f"{part.replace('_', ' ')} {s}-{e} ({why})" for part, s, e, why in gone)
    return f"{len(gone)} plant{'s' if len(gone) > 1 else ''} let go, not held: {plants}"


def _run_footskate(motion, p, plants, offs):
    d = thaw_plants(plants)
    if not any(d.values()):
        raise LayerFailed("no foot plants (detect them or give *_strikes)")
    res = footskate_cleanup(motion, d, max_stretch=p.stretch, ball_offs=_offs_dict(offs))
    return res.motion, cleanup_summary(res), None  # the slides: footskate_slides, when asked


RUN = {"signal": _run_signal, "path": _run_path, "footskate": _run_footskate, "fps": _run_fps}
