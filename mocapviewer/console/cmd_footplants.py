"""Foot-plant console commands: detection, printing, and the user's intervals.

The plants of a motion are annotations, not edits: detection runs on the source (at the
stack's frame rate) with the motion's method, the user's intervals win over it (and calibrate
it), and layers that re-time the motion carry them to its frames (store/evaluate.py).  The
commands take and print frames of the CURRENT motion; the user's intervals are kept in the
source's frames.
"""
from __future__ import annotations

from dataclasses import replace

from ..analysis import footplants as fpm
from ..analysis import gait
from ..core.bodyparts import FOOT_PARTS, LANE_OF, PLANT_PARTS
from ..core.intervals import map_back
from ..io.errors import quote
from ..store import evaluate as ev
from .registry import CommandError, Reply, command, failed, to_float, to_frame

METHODS = fpm.METHODS


def plants_source(entry) -> str:
    """In words: where the plants of a motion come from."""
    n = entry.plants
    if n.inherited is not None:
        return f"inherited from {n.inherited_from}"
    det = ev.detection(entry)
    if det["error"]:
        return "not detected"
    used, asked = det["method"], n.method
    how = f"{asked}: {used}" if asked != used else used  # (auto says what it chose)
    return f"detected ({how}; {fpm.thresholds_text(n.params)})" if n.params else f"detected ({how})"


def result_of(entry) -> dict:
    """The printed object: effective intervals (the user's win), the method and frame count,
    the gait events of each step (from those intervals), the point that holds at each planted
    frame (``store.evaluate.contact``) and where the knee method disagrees
    with them by more than 5 frames at 120 Hz (``gait.disagreements``; empty where it does
    not apply)."""
    eff = entry.effective_footplants()
    out = {p: [[int(s), int(e)] for s, e in eff[p]] for p in PLANT_PARTS}
    det = ev.detection(entry) if entry.plants.inherited is None else None
    out["method"] = det["method"] if det else "inherited"
    out["source"] = plants_source(entry)
    out["user"] = [p for p, _ in entry.plants.overrides]
    out["thresholds"] = dict(entry.plants.params) if det else {}  # the ones the user set
    m = entry.motion
    out["frames"] = int(m.n_frames)
    out["events"] = gait.gait_events(out, m.n_frames)
    out["contact"] = ev.contact(entry)
    knee = ev.knee_opinion(entry)
    out["disagreements"] = gait.disagreements(out["events"], knee, m.fps, m.n_frames) if knee else []
    out["knee_note"] = gait.knee_fit(out["disagreements"], knee) if knee else None
    if det and det["error"]:
        out["warning"] = f"foot-plant detection failed: {det['error']}"
    return out


def _disagreement_words(d) -> str:
    what = f"{d['side']} {d['event'].replace('_', ' ')}"
    if d["knee"] is None:
        return f"{what} {d['frame']} (knee: none)"
    return f"{what} {d['frame'] if d['frame'] is not None else 'none'} (knee {d['knee']})"


def _table(e) -> Reply:
    r = result_of(e)
    text = fpm.format_table(r, e.name, tuple(r["user"]))
    if r["disagreements"]:
        fps = e.motion.fps
        # (the knee curves' own reading, beside the events above whichever method found them)
        text += (f"\nthe knee curves disagree with these events (> {gait.disagree_frames(fps)} frames at "
                 f"{fps:g} fps): "
                 + ", ".join(_disagreement_words(d) for d in r["disagreements"]))
        if r["knee_note"]:
            text += f"\n({r['knee_note']})"
    if r.get("warning"):
        text += "\nwarning: " + r["warning"]
    return Reply(r, text)


@command("detect_footplants", "detect_footplants MOTION [threshold|knee|auto] [THRESHOLD VALUE ...]",
         "Detect heel and toe plant intervals (user overrides still win); THRESHOLD VALUE pairs set the "
         f"detector's thresholds ({', '.join(fpm.TUNABLE)}: metres, m/s, frames at 120 Hz, a share, for a "
         "1.70 m skeleton; the rest keep their defaults).", "detect_footplants 07_01.amc threshold height 0.0155",
         mutates=True, complete=("motion",))
def cmd_detect(ctx, args):
    if not args:
        raise CommandError("expected MOTION [METHOD] [THRESHOLD VALUE ...]")
    e = ctx.entry(args[0])
    rest = list(args[1:])
    method = rest.pop(0) if rest and rest[0] in METHODS else "auto"
    if len(rest) % 2:  # an odd word out: the method mistyped, or a threshold without its value
        if rest[0] not in fpm.TUNABLE:
            raise CommandError(f"expected a method among {', '.join(METHODS)}, found {quote(rest[0])}")
        raise CommandError("expected THRESHOLD VALUE pairs after the method, found " + quote(" ".join(rest)))
    unknown = [k for k in rest[0::2] if k not in fpm.TUNABLE]
    if unknown:  # (said before a value of it that is no number)
        raise CommandError(f"unknown detection threshold {quote(unknown[0])} (expected one of {', '.join(fpm.TUNABLE)})")
    try:
        pairs = fpm.thresholds_of((k, to_float(v, k)) for k, v in zip(rest[0::2], rest[1::2]))
    except fpm.FootplantError as exc:
        raise CommandError(str(exc)) from None
    params = fpm.params_of(pairs)
    src = ev.source_at_fps(e)
    try:
        fpm.detect_footplants(src, method, seeds=e.plants.overrides_dict() or None, params=params)
    except fpm.KneeNotApplicable as exc:
        raise failed(f"the knee method does not apply to {e.name}: {exc} (try threshold)") from None
    except fpm.FootplantError as exc:
        raise failed(f"{e.name}: {exc}") from None
    e = ctx.store.replace(e.name, plants=replace(e.plants, method=method, params=pairs, inherited=None,
                                                  inherited_from=""))
    return _table(e)


@command("print_footplants", "print_footplants MOTION", "Print the four plant interval lists of a motion.",
         "print_footplants 07_01.amc", complete=("motion",))
def cmd_print(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    return _table(ctx.entry(args[0]))


def parse_intervals(entry, toks) -> list[list[int]]:
    """Pairs of frames of the current motion -> sorted, non-overlapping intervals."""
    if len(toks) % 2:
        raise CommandError(f"expected pairs of frames (start end), found an odd number ({len(toks)}) of bounds")
    ivs = []
    for i in range(0, len(toks), 2):
        s, e = to_frame(entry, toks[i]), to_frame(entry, toks[i + 1])
        if e < s:
            raise CommandError(f"interval {s} {e} is reversed (start after end)")
        ivs.append([s, e])
    ivs.sort()
    for a, b in zip(ivs, ivs[1:]):
        if b[0] <= a[1]:
            raise CommandError(f"intervals {a[0]} {a[1]} and {b[0]} {b[1]} overlap")
    return ivs


def to_source_frames(entry, ivs) -> list[list[int]]:
    """Intervals of the current motion -> the source frames they show (through re-timing layers)."""
    steps = ev.evaluate(entry).steps
    n_in = ev.evaluate(entry).source.n_frames
    maps = []
    for s in steps:
        if s.active and s.source_u is not None:
            maps.append((s.source_u, n_in))
        n_in = s.motion.n_frames
    for u, n in reversed(maps):
        ivs = map_back(ivs, u, n)
    return ivs


def set_lane(ctx, e, part, ivs) -> Reply:
    e = ctx.store.replace(e.name, plants=e.plants.with_override(part, to_source_frames(e, ivs)))
    shown = e.effective_footplants()[part]
    return Reply({"motion": e.name, "part": part, "intervals": shown},
                 f"{e.name} {part}: " + (" ".join(f"{s}-{t}" for s, t in shown) or "no intervals") + " (user)")


def _strikes(part):
    def fn(ctx, args):
        if not args:
            raise CommandError("expected MOTION [s1 e1 s2 e2 ...]")
        e = ctx.entry(args[0])
        if len(args) == 1:
            ivs = e.effective_footplants()[part]
            src = "user" if part in e.footplant_overrides else plants_source(e)
            return Reply({"motion": e.name, "part": part, "intervals": ivs, "source": src},
                         f"{e.name} {part}: " + (" ".join(f"{s}-{t}" for s, t in ivs) or "no intervals") + f" ({src})")
        return set_lane(ctx, e, part, parse_intervals(e, args[1:]))
    return fn


for _part in FOOT_PARTS:
    _side, _what = _part.split("_")
    _name = f"{_side}_{_what}_strikes"
    command(_name, f"{_name} MOTION [s1 e1 s2 e2 ...]",
            f"Set the {_side} {_what} plant intervals (0-based, inclusive), overriding detection; "
            "with only MOTION, print them.",
            f"{_name} 07_01.amc 0 30 105 135", mutates=lambda args: len(args) > 1, aliases=(f"{_side}_{_what}_strike",),
            complete=("motion",))(_strikes(_part))


@command("set_footplants", "set_footplants MOTION PART [s1 e1 s2 e2 ...]",
         "Set one plant lane (left_heel left_toe right_heel right_toe) to the given intervals, "
         "overriding detection; with no intervals the lane is set EMPTY (unlike the strikes commands, "
         "which print it).  Also where a lane is in contact but not held (left_drag right_drag: the "
         "forefoot slides, inside the toe lane; left_skid right_skid: the heel skids as it lands, "
         "inside the heel lane): empty, the clean-up pins the whole lane.",
         "set_footplants 07_01.amc left_toe 68 134 199 262", mutates=True,
         complete=("motion", "part"))
def cmd_set(ctx, args):
    if len(args) < 2:
        raise CommandError("expected MOTION PART [s1 e1 ...]")
    e = ctx.entry(args[0])
    part = args[1]
    if part not in PLANT_PARTS:
        raise CommandError(f"expected one of {', '.join(PLANT_PARTS)}, found {quote(part)}")
    ivs = parse_intervals(e, args[2:])
    if part not in FOOT_PARTS:
        _check_unheld(e, part, ivs)
    return set_lane(ctx, e, part, ivs)


def _check_unheld(e, part: str, ivs) -> None:
    """A drag lies inside its foot's toe lane; a skid inside its heel lane, from a strike."""
    what = part.split("_")[1]
    lane = e.effective_footplants()[LANE_OF[part]]
    for s, t in ivs:
        inside = any(a <= s and t <= b and (what == "drag" or s == a) for a, b in lane)
        if not inside:
            where = "inside its toe lane" if what == "drag" else "inside its heel lane, from one of its strikes"
            raise CommandError(f"{part} {s} {t}: a {what} lies {where} "
                               f"({' '.join(f'{a}-{b}' for a, b in lane) or 'no intervals'})")


@command("clear_strikes", "clear_strikes MOTION [PART]",
         "Drop the user's foot-plant overrides (all, or one of left_heel left_toe right_heel right_toe "
         "left_drag right_drag left_skid right_skid).",
         "clear_strikes 07_01.amc left_heel", mutates=True, complete=("motion",))
def cmd_clear_strikes(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [PART]")
    e = ctx.entry(args[0])
    if len(args) == 2 and args[1] not in PLANT_PARTS:
        raise CommandError(f"expected one of {', '.join(PLANT_PARTS)}, found {quote(args[1])}")
    part = args[1] if len(args) == 2 else None
    had = [p for p in PLANT_PARTS if p in dict(e.plants.overrides) and part in (None, p)]
    if not had:
        return f"{e.name}: no overrides of {part or 'any lane'} to clear"
    ctx.store.replace(e.name, plants=e.plants.without_overrides(part))
    return f"{e.name}: overrides of {', '.join(had)} cleared"
