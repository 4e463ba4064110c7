"""Averaged motions, blending and transitions: console commands (thesis 4.2; docs/blending.md).

Stances of a motion (the strike frames used to cut it into left and right steps) come from,
per foot, in this order:
  1. the frames given with ``left_stances MOTION f1 f2 ...`` / ``right_stances MOTION ...``
     (kept in ``entry.state["blend"]``; each call replaces that foot's list);
  2. the motion's foot plants (detected on load or by ``detect_footplants``, with the user's
     overrides): heel and toe intervals merged per foot, each interval's first frame is a strike
     (an interval that starts at frame 0 is not one: the foot was already down);
  3. when only one foot is known at all: the midpoints between its consecutive strikes.

One averaged motion per source motion: ``left_stances`` / ``right_stances`` / ``average_motion``
create it the first time and rebuild it in place afterwards (same id, same name), from the
left steps and right steps that the combined strike list defines (a left step runs from a
left strike to the next right strike, a right step from a right strike to the next left one).
"""
from __future__ import annotations

import math
import os
from pathlib import Path

from ..core.bodyparts import BODY_PARTS
from ..editing import averaging as avgm
from ..editing import blend as blendm
from ..io.atomic import OverwriteError
from .registry import CommandError, Reply, command, to_frame, to_int, to_ratio

STATE = "blend"


def _path(ctx, p: str) -> str:
    p = os.path.expanduser(p)
    if ctx.cwd and not os.path.isabs(p):
        p = os.path.join(ctx.cwd, p)
    return p


def _stem(name: str) -> str:
    return name[:-4] if name.lower().endswith(".amc") else name


def _split_as(args):
    if len(args) >= 2 and args[-2] == "as":
        return args[:-2], args[-1]
    return args, None


def _unique_avg_name(store, name: str, keep_id=None) -> str:
    taken = {a.name for a in store.averaged.values() if a.id != keep_id}
    if name not in taken:
        return name
    k = 2
    while f"{name}_{k}" in taken:
        k += 1
    return f"{name}_{k}"


def _footplant_strikes(entry):
    """Strikes from the entry's foot plants (detected if needed); None when unavailable."""
    from ..analysis import footplants as fpm
    try:
        if entry.footplants is None and not entry.footplant_overrides:
            fp = fpm.ensure_footplants(entry)
        else:
            fp = entry.effective_footplants()
        return avgm.strikes_from_stances(fpm.stances(fp))
    except Exception:  # noqa: BLE001 - detection failing just means "unknown"
        return None


def motion_strikes(entry) -> tuple[dict, dict]:
    """({"left": [...], "right": [...]}, {"left": how, "right": how}) for a store entry."""
    given = entry.state.get(STATE, {})
    out, how = {}, {}
    for side in avgm.SIDES:
        if given.get(side):
            out[side], how[side] = [int(f) for f in given[side]], "given"
    if len(out) < 2:
        fp = _footplant_strikes(entry)
        for side in avgm.SIDES:
            if side not in out and fp and fp.get(side):
                out[side], how[side] = fp[side], "foot plants"
    if len(out) == 1:
        side = next(iter(out))
        if len(out[side]) >= 2:
            comp = avgm.complete_strikes(out)
            other = "right" if side == "left" else "left"
            out[other], how[other] = comp[other], "estimated (midpoints)"
    for side in avgm.SIDES:
        out.setdefault(side, [])
        how.setdefault(side, "unknown")
    return out, how


def _build_averaged(ctx, entry, name=None):
    strikes, how = motion_strikes(entry)
    try:
        data = avgm.average_motion(entry.motion, strikes, source=entry.name)
    except avgm.AveragingError as exc:
        raise CommandError(f"{exc} (strikes: left {how['left']}, right {how['right']})") from None
    st = entry.state.setdefault(STATE, {})
    aid = st.get("averaged")
    store = ctx.store
    if aid in store.averaged:
        a = store.averaged[aid]
        if name:
            a.name = _unique_avg_name(store, name, keep_id=aid)
        a.data = data.with_name(a.name)
        a.source = entry.name
        store.notify("averaged", None)
        verb = "updated"
    else:
        nm = _unique_avg_name(store, name or _stem(entry.name))
        a = store.add_averaged(data.with_name(nm), nm, source=entry.name)
        st["averaged"] = a.id
        verb = "created"
    s = a.data.summary()
    text = (f"averaged motion {a.id} ({a.name}) {verb} from {entry.name}: left step {s['left']['length']} "
            f"frames from {s['left']['steps']} steps, right step {s['right']['length']} frames from "
            f"{s['right']['steps']} steps (strikes: left {how['left']}, right {how['right']})")
    return Reply({"id": a.id, "name": a.name, "source": entry.name, "strikes": how,
                  "left": s["left"], "right": s["right"]}, text)


def _stances(side):
    def fn(ctx, args):
        if len(args) < 2:
            raise CommandError("expected MOTION f1 f2 ...")
        e = ctx.entry(args[0])
        frames = [to_frame(e, t) for t in args[1:]]
        if sorted(set(frames)) != frames:
            raise CommandError("stance frames must be increasing")
        other = e.state.get(STATE, {}).get("right" if side == "left" else "left", [])
        clash = sorted(set(frames) & set(other))
        if clash:
            raise CommandError(f"frame {clash[0]} is already a strike of the other foot")
        st = dict(e.state.get(STATE, {}))
        st[side] = frames
        e.state[STATE] = st
        return _build_averaged(ctx, e)
    return fn


for _side in ("left", "right"):
    command(f"{_side}_stances", f"{_side}_stances MOTION f1 f2 ...",
            f"First frames of the {_side} stances (foot strikes): creates or updates MOTION's averaged motion "
            f"and prints its id.", f"{_side}_stances 137_16.amc 376 512 621", mutates=True,
            complete=("motion",))(_stances(_side))


@command("average_motion", "average_motion MOTION [as NAME]",
         "Create or update MOTION's averaged motion from its stances (given strikes, else detected foot plants).",
         "average_motion 137_16.amc as drunk", mutates=True, complete=("motion",))
def cmd_average_motion(ctx, args):
    args, name = _split_as(args)
    if len(args) != 1:
        raise CommandError("expected MOTION [as NAME]")
    return _build_averaged(ctx, ctx.entry(args[0]), name)


def _averaged(ctx, key):
    try:
        return ctx.store.get_averaged(key)
    except Exception as exc:  # StoreError
        raise CommandError(str(exc)) from None


@command("set_name", "set_name ID NAME", "Rename an averaged motion.", "set_name 1 sad_walk", mutates=True,
         complete=("averaged",))
def cmd_set_name(ctx, args):
    if len(args) != 2:
        raise CommandError("expected ID NAME")
    a = _averaged(ctx, args[0])
    if args[1].isdigit():
        raise CommandError("a name must not be a plain number (numbers are ids)")
    if any(o.name == args[1] and o.id != a.id for o in ctx.store.averaged.values()):
        raise CommandError(f"another averaged motion is already named {args[1]!r}")
    if not args[1].strip():
        raise CommandError("the new name is empty")
    a.name = args[1]
    if isinstance(a.data, avgm.AveragedMotion):
        a.data = a.data.with_name(args[1])
    ctx.store.notify("averaged", None)
    return f"averaged motion {a.id} is now {a.name}"


@command("print_averaged_motions", "print_averaged_motions", "List the averaged motions.", "print_averaged_motions")
def cmd_print_averaged(ctx, args):
    if args:
        raise CommandError("print_averaged_motions takes no arguments")
    rows = []
    for a in ctx.store.averaged.values():
        s = a.data.summary()
        rows.append({"id": a.id, "name": a.name, "source": a.source,
                     "left": s["left"], "right": s["right"]})
    text = "\n".join(
        f"{r['id']}  {r['name']}  from {r['source'] or '-'}  left {r['left']['length']} frames "
        f"({r['left']['steps']} steps)  right {r['right']['length']} frames ({r['right']['steps']} steps)"
        for r in rows) or "no averaged motions"
    return Reply(rows, text)


def _target_footplants(entry):
    if entry.footplants is None and not entry.footplant_overrides:
        return None
    return entry.effective_footplants()


@command("blend_motion", "blend_motion MOTION AVERAGED BODY_PART RATIO [as NAME]",
         "Blend an averaged style into a motion for one body part at a ratio: a NEW motion (the original "
         "is untouched); returns its name.", "blend_motion 07_01.amc drunk ALL 0.5", mutates=True,
         complete=("motion", "averaged", "part"))
def cmd_blend_motion(ctx, args):
    args, name = _split_as(args)
    if len(args) != 4:
        raise CommandError("expected MOTION AVERAGED BODY_PART RATIO [as NAME]")
    e = ctx.entry(args[0])
    a = _averaged(ctx, args[1])
    part = args[2].upper()
    if part not in BODY_PARTS:
        raise CommandError(f"expected a body part among {', '.join(BODY_PARTS)}, found {args[2]!r}")
    ratio = to_ratio(args[3])
    strikes, how = motion_strikes(e)
    if not strikes["left"] and not strikes["right"]:
        raise CommandError(f"no stances known for {e.name}: give left_stances/right_stances or detect_footplants")
    new_name = ctx.store.unique_name(name or f"{_stem(e.name)}+{a.name}")
    if name and name in ctx.store.motions:
        raise CommandError(f"a motion named {name!r} already exists")
    try:
        res = blendm.blend(e.motion, a.data, part, ratio, strikes, footplants=_target_footplants(e),
                           cleanup=ctx.store.settings.get("auto_footskate", True), name=new_name)
    except (blendm.BlendError, avgm.AveragingError) as exc:
        raise CommandError(str(exc)) from None
    ne = ctx.store.add_motion(res.motion, new_name, asf_path=e.asf_path)
    ne.footplants = _target_footplants(e)  # same timing as the target (clean-up and re-blending)
    if e.state.get(STATE):
        ne.state[STATE] = {k: list(v) for k, v in e.state[STATE].items() if k in ("left", "right")}
    ne.state["blend_source"] = {"motion": e.name, "averaged": a.name, "part": part, "ratio": ratio}
    text = f"{new_name}: {e.name} + {a.name} ({part} at {ratio:g}), {res.motion.n_frames} frames"
    if res.messages:
        text += "\n" + "\n".join(res.messages)
    return Reply({"name": new_name, "frames": res.motion.n_frames, "part": part, "ratio": ratio,
                  "strikes": how, "messages": res.messages}, text)


@command("save_averaged", "save_averaged ID PATH",
         "Write an averaged motion to a text file (format: docs/blending.md).",
         "save_averaged drunk styles/drunk.avg", complete=("averaged", "file"))
def cmd_save_averaged(ctx, args):
    if len(args) != 2:
        raise CommandError("expected ID PATH")
    a = _averaged(ctx, args[0])
    path = _path(ctx, args[1])
    protect = tuple(p for e in ctx.store.motions.values() for p in (e.asf_path, e.amc_path) if p)
    try:
        a.data.with_name(a.name).save(path, protect=protect)
    except (OverwriteError, OSError) as exc:
        raise CommandError(str(exc)) from None
    return f"saved averaged motion {a.id} ({a.name}) to {path}"


@command("load_averaged", "load_averaged PATH [as NAME]",
         "Read an averaged motion written by save_averaged; prints its id.",
         "load_averaged styles/drunk.avg", mutates=True, complete=("file",))
def cmd_load_averaged(ctx, args):
    args, name = _split_as(args)
    if len(args) != 1:
        raise CommandError("expected PATH [as NAME]")
    path = _path(ctx, args[0])
    try:
        data = avgm.AveragedMotion.load(path)
    except (avgm.AveragingError, OSError, UnicodeDecodeError) as exc:
        raise CommandError(str(exc)) from None
    nm = _unique_avg_name(ctx.store, name or data.name or Path(path).stem)
    a = ctx.store.add_averaged(data.with_name(nm), nm, source=data.source)
    return Reply({"id": a.id, "name": a.name, "source": a.source},
                 f"loaded averaged motion {a.id} ({a.name}) from {path}")


@command("blend_averaged", "blend_averaged ID1 ID2 RATIO NAME",
         "Mix two averaged motions (0 = the first, 1 = the second) into a new averaged motion NAME.",
         "blend_averaged sad aggressive 0.5 sad_aggressive", mutates=True, complete=("averaged", "averaged"))
def cmd_blend_averaged(ctx, args):
    if len(args) != 4:
        raise CommandError("expected ID1 ID2 RATIO NAME")
    a, b = _averaged(ctx, args[0]), _averaged(ctx, args[1])
    ratio = to_ratio(args[2])
    name = args[3]
    if name.isdigit():
        raise CommandError("a name must not be a plain number (numbers are ids)")
    if any(o.name == name for o in ctx.store.averaged.values()):
        raise CommandError(f"an averaged motion is already named {name!r}")
    try:
        data = avgm.blend_averaged(a.data.with_name(a.name), b.data.with_name(b.name), ratio, name)
    except avgm.AveragingError as exc:
        raise CommandError(str(exc)) from None
    n = ctx.store.add_averaged(data, name, source=f"{a.name}+{b.name}")
    return Reply({"id": n.id, "name": n.name, "source": n.source},
                 f"averaged motion {n.id} ({n.name}) = {a.name} * {1 - ratio:g} + {b.name} * {ratio:g}")


MIN_TRANSITION_S = 0.15  # shorter blends jump (measured: 10 frames of 07_01 -> 137_33 turn joints 2.7x faster)


@command("transition", "transition MOTION_A MOTION_B FRAME_A LENGTH [as NAME]",
         "A new motion: A until FRAME_A, then a LENGTH-frame blend into B (aligned at a stance of the same foot, "
         "on the ground and in heading), then B.", "transition 07_01.amc 07_02.amc 150 40", mutates=True,
         complete=("motion", "motion"))
def cmd_transition(ctx, args):
    args, name = _split_as(args)
    if len(args) != 4:
        raise CommandError("expected MOTION_A MOTION_B FRAME_A LENGTH [as NAME]")
    ea, eb = ctx.entry(args[0]), ctx.entry(args[1])
    fa = to_frame(ea, args[2])
    length = to_int(args[3], "LENGTH")
    shortest = int(math.ceil(MIN_TRANSITION_S * ea.motion.fps))
    if length < shortest:
        raise CommandError(f"LENGTH {length} is too short to blend without a jump "
                           f"(at least {shortest} frames, {MIN_TRANSITION_S:g} s)")
    if fa + length > ea.motion.n_frames - 1:
        raise CommandError(f"{ea.name} has only {ea.motion.n_frames - 1 - fa} frames after frame {fa} "
                           f"(LENGTH {length} is longer)")
    sa, _ = motion_strikes(ea)
    sb, _ = motion_strikes(eb)
    for e, s in ((ea, sa), (eb, sb)):
        if not s["left"] and not s["right"]:
            raise CommandError(f"no stances known for {e.name}: give left_stances/right_stances or detect_footplants")
    new_name = ctx.store.unique_name(name or f"{_stem(ea.name)}>{_stem(eb.name)}")
    if name and name in ctx.store.motions:
        raise CommandError(f"a motion named {name!r} already exists")
    try:
        m, info = blendm.transition(ea.motion, eb.motion, fa, length, sa, sb, name=new_name)
    except (blendm.BlendError, avgm.AveragingError) as exc:
        raise CommandError(str(exc)) from None
    left_b = eb.motion.n_frames - 1 - float(info["frame_b"])
    if left_b < length:
        raise CommandError(f"{eb.name} has only {left_b:.0f} frames after the step it is aligned at "
                           f"(frame {info['frame_b']:.0f}); LENGTH {length} is longer")
    ctx.store.add_motion(m, new_name, asf_path=ea.asf_path)
    info = {"name": new_name, **info}
    return Reply(info, f"{new_name}: {ea.name} until frame {fa}, {length} frames into {eb.name} (its "
                       f"{info['side']} step at frame {info['frame_b']:.1f}, turned {info['yaw_deg']:.1f} deg), "
                       f"{info['frames']} frames")
