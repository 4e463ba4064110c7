"""Averaged motions, blending and transitions: console commands (thesis 4.2; docs/blending.md).

Stances of a motion (the strike frames that cut it into left and right steps) come from the
frames given with ``left_stances``/``right_stances`` (annotations of the motion), else from
its foot plants (store/recipes.py: ``strikes_of``).

Blends, transitions and averaged motions are derived: each keeps its recipe (inputs and
parameters), is marked stale when an input changes, and ``rebuild`` makes it again
(console/cmd_edits.py).  One averaged motion per source motion: ``left_stances`` /
``right_stances`` / ``average_motion`` create it the first time and rebuild it in place
afterwards (same id, same name).
"""
from __future__ import annotations

import math
from pathlib import Path

from ..core.bodyparts import BODY_PARTS
from ..editing import averaging as avgm
from ..io.atomic import OverwriteError
from ..io.errors import ParseError, quote, read_bytes, split_lines, words
from ..store import FootskateParams, Recipe
from ..store import recipes as rc
from ..store.edits import Edit
from .cmd_core import path_arg, split_as, store_sources
from .registry import CommandError, Reply, command, failed, to_frame, to_int, to_ratio


def _stem(name: str) -> str:
    return name[:-4] if name.lower().endswith(".amc") else name


def _unique_avg_name(store, name: str, keep_id=None) -> str:
    taken = {a.name for a in store.averaged.values() if a.id != keep_id}
    if name not in taken:
        return name
    k = 2
    while f"{name}_{k}" in taken:
        k += 1
    return f"{name}_{k}"


def averaged_of(store, motion_name: str, among=None):
    """The averaged motion made from a motion (of ``among``, default all), or None."""
    for a in store.averaged.values() if among is None else among:
        if a.recipe is not None and a.recipe.kind == "average" and a.recipe.inputs == (("motion", motion_name),):
            return a
    return None


def _named_avg(store, name: str, motion_name: str):
    """The averaged motion named ``name`` when it was made from ``motion_name`` (None when no
    averaged motion has that name); CommandError when another motion's has it."""
    a = next((o for o in store.averaged.values() if o.name == name), None)
    if a is not None and averaged_of(store, motion_name, among=[a]) is None:
        raise CommandError(f"an averaged motion is already named {quote(name)} (made from {a.source or 'elsewhere'}): "
                           "choose another name")
    return a


def _build_averaged(ctx, entry, name=None):
    store = ctx.store
    recipe = Recipe("average", (("motion", entry.name),))
    try:
        data, how = rc.build_averaged(store, recipe)
    except rc.RecipeError as exc:
        raise failed(str(exc)) from None
    recipe = rc.with_tokens(store, recipe)
    # without a name: the motion's averaged motion made again; ``as NAME``: the one of that
    # name made again, else a new one (the motion's others keep their names: scripts name them)
    a = averaged_of(store, entry.name) if name is None else _named_avg(store, name, entry.name)
    if a is not None:
        nm = a.name
        a = store.replace_averaged(a.id, name=nm, data=data.with_name(nm), source=entry.name, recipe=recipe)
        verb = "updated"
    else:
        nm = _unique_avg_name(store, name or _stem(entry.name))
        a = store.add_averaged(data.with_name(nm), nm, source=entry.name, recipe=recipe)
        verb = "created"
    s = a.data.summary()
    def steps(n):
        return f"{n} step" + ("" if n == 1 else "s")
    text = (f"averaged motion {a.id} ({a.name}) {verb} from {entry.name}: left step {s['left']['length']} "
            f"frames from {steps(s['left']['steps'])}, right step {s['right']['length']} frames from "
            f"{steps(s['right']['steps'])} (strikes: left {how['left']}, right {how['right']})")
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
        left, right = e.stances
        other = right if side == "left" else left
        clash = sorted(set(frames) & set(other))
        if clash:
            raise CommandError(f"frame {clash[0]} is already a strike of the other foot")
        stances = (tuple(frames), right) if side == "left" else (left, tuple(frames))
        e = ctx.store.replace(e.name, stances=stances)
        return _build_averaged(ctx, e)
    return fn


for _side in ("left", "right"):
    command(f"{_side}_stances", f"{_side}_stances MOTION f1 f2 ...",
            f"First frames of the {_side} stances (foot strikes): creates or updates MOTION's averaged motion "
            f"and prints its id.", f"{_side}_stances 137_16.amc 376 512 621", mutates=True,
            aliases=(f"{_side}_stance",), complete=("motion",))(_stances(_side))  # (the thesis' spelling)


@command("average_motion", "average_motion MOTION [as NAME]",
         "Create or update MOTION's averaged motion from its stances (given strikes, else detected foot plants).",
         "average_motion 137_16.amc as drunk", mutates=True, complete=("motion",))
def cmd_average_motion(ctx, args):
    args, name = split_as(args)
    if len(args) != 1:
        raise CommandError("expected MOTION [as NAME]")
    if name is not None:
        _check_name_form(name)  # (a name another motion's averaged motion has: _named_avg)
    return _build_averaged(ctx, ctx.entry(args[0]), name)


def _averaged(ctx, key):
    if key.isdigit() and not key.isascii():  # (the store would take other scripts' digits for an id)
        raise CommandError(f"expected an averaged motion's id (ASCII digits) or name, found {quote(key)}")
    try:
        return ctx.store.get_averaged(key)
    except Exception as exc:  # StoreError
        raise CommandError(str(exc)) from None


def _check_name_form(name: str) -> None:
    """An averaged motion's name: not empty, not a plain number (numbers are ids)."""
    if name.isdigit():
        raise CommandError("a name must not be a plain number (numbers are ids)")
    if not name.strip():
        raise CommandError("the new name is empty")


def _check_avg_name(ctx, name: str, keep_id=None) -> None:
    _check_name_form(name)
    if any(o.name == name and o.id != keep_id for o in ctx.store.averaged.values()):
        raise CommandError(f"an averaged motion is already named {quote(name)}")


@command("set_name", "set_name ID NAME", "Rename an averaged motion.", "set_name 1 sad_walk", mutates=True,
         complete=("averaged",))
def cmd_set_name(ctx, args):
    if len(args) != 2:
        raise CommandError("expected ID NAME")
    a = _averaged(ctx, args[0])
    _check_avg_name(ctx, args[1], keep_id=a.id)
    a = ctx.store.replace_averaged(a.id, name=args[1], data=a.data.with_name(args[1]))
    return f"averaged motion {a.id} is now {a.name}"


@command("print_averaged_motions", "print_averaged_motions", "List the averaged motions.", "print_averaged_motions")
def cmd_print_averaged(ctx, args):
    if args:
        raise CommandError("print_averaged_motions takes no arguments")
    rows = []
    for a in ctx.store.averaged.values():
        s = a.data.summary()
        rows.append({"id": a.id, "name": a.name, "source": a.source, "left": s["left"], "right": s["right"],
                     "stale": rc.stale_reasons(ctx.store, a.recipe)})
    text = "\n".join(
        f"{r['id']}  {r['name']}  from {r['source'] or '-'}  left {r['left']['length']} frames "
        f"({r['left']['steps']} steps)  right {r['right']['length']} frames ({r['right']['steps']} steps)"
        + (f"  (stale: {'; '.join(r['stale'])})" if r["stale"] else "")
        for r in rows) or "no averaged motions"
    kept = [why for _, _, why in ctx.store.doc.unopened_averaged]  # (a project's, kept for its next save)
    if kept:
        text += "\n" + "\n".join(f"-  not open, kept in the project ({why})" for why in kept)
    return Reply(rows, text)


def add_derived(ctx, recipe: Recipe, name: str, *, cleanup: bool = False, asf=None, place: bool = True):
    """Build a derived motion from its recipe and add it (with a clean-up layer when asked),
    ``place``: beside the visible characters (``cmd_arrange.beside``), else where its root is
    (a walk made to follow a path stays on it)."""
    store = ctx.store
    recipe = rc.with_tokens(store, recipe)
    try:
        built = rc.build(store, recipe)
    except rc.RecipeError as exc:
        raise failed(str(exc)) from None
    from ..store import Display, SourceFiles
    from .cmd_arrange import beside
    edits = (Edit("footskate", FootskateParams()),) if cleanup else ()
    src = built.motion.with_channels(built.motion.channels, name=name)
    display = Display(color=store.next_color(), offset=beside(store, src) if place else (0.0, 0.0, 0.0))
    files = SourceFiles.read([x.files for x in store.motions.values()], asf=asf)  # (the ASF as its inputs read it)
    e = store.add_motion(src, name, files=files, recipe=recipe, plants=built.plants,
                         info=built.info, edits=edits, display=display)
    store.selected = e.name
    return e, built


def cleanup_note(entry) -> str:
    """What the entry's clean-up layer did, in words ('' without one)."""
    from ..store import evaluate as ev
    i = entry.layer_index("footskate")
    if i is None:
        return ""
    step = ev.evaluate(entry).steps[i]
    return f"footskate clean-up failed ({step.error}); result left uncleaned" if step.error else \
        "footskate clean-up applied"


@command("blend_motion", "blend_motion MOTION AVERAGED BODY_PART RATIO [as NAME]",
         "Blend an averaged style into a motion for one body part at a ratio: a NEW motion (the original "
         "is untouched); returns its name.", "blend_motion 07_01.amc drunk ALL 0.5", mutates=True,
         complete=("motion", "averaged", "part"))
def cmd_blend_motion(ctx, args):
    args, name = split_as(args, ctx)
    if len(args) != 4:
        raise CommandError("expected MOTION AVERAGED BODY_PART RATIO [as NAME]")
    e = ctx.entry(args[0])
    a = _averaged(ctx, args[1])
    part = args[2].upper()
    if part not in BODY_PARTS:
        raise CommandError(f"expected a body part among {', '.join(BODY_PARTS)}, found {quote(args[2])}")
    ratio = to_ratio(args[3])
    new_name = ctx.store.unique_name(name or f"{_stem(e.name)}+{a.name}")
    recipe = Recipe("blend", (("motion", e.name), ("averaged", a.id)),
                    (("part", part), ("ratio", ratio), ("name", new_name)))
    lower = part in ("ALL", "LOWER", "LEFT_LEG", "RIGHT_LEG")
    cleanup = bool(ctx.store.settings.get("auto_footskate", True)) and lower and ratio > 0
    ne, built = add_derived(ctx, recipe, new_name, cleanup=cleanup, asf=e.asf_path)
    msgs = list(built.info.get("messages", [])) + ([cleanup_note(ne)] if cleanup else [])
    text = f"{ne.name}: {e.name} + {a.name} ({part} at {ratio:g}), {ne.motion.n_frames} frames"
    if msgs:
        text += "\n" + "\n".join(msgs)
    return Reply({"name": ne.name, "frames": ne.motion.n_frames, "part": part, "ratio": ratio,
                  "strikes": built.info["strikes"], "messages": msgs}, text)


@command("save_averaged", "save_averaged ID PATH",
         "Write an averaged motion to a text file (format: docs/blending.md).",
         "save_averaged drunk drunk.avg", complete=("averaged", "file"))
def cmd_save_averaged(ctx, args):
    if len(args) != 2:
        raise CommandError("expected ID PATH")
    a = _averaged(ctx, args[0])
    path = path_arg(ctx, args[1])
    try:
        a.data.with_name(a.name).save(path, protect=store_sources(ctx))
    except (OverwriteError, OSError) as exc:
        raise failed(str(exc)) from None
    return f"saved averaged motion {a.id} ({a.name}) to {path}"


MAX_AVERAGED_BYTES = 64 << 20


def _read_averaged(path: str):
    """An averaged motion file: a regular file of a plausible size, whose first line says what
    it is (a file that is something else is named, never quoted)."""
    what = "an averaged motion written by save_averaged"
    try:
        text = read_bytes(path, limit=MAX_AVERAGED_BYTES, what=what).decode("utf-8")
    except ParseError as exc:
        raise failed(str(exc)) from None
    except UnicodeDecodeError:
        raise failed(f"{path}: not a text file (expected {what})") from None
    first = next((w for w in (words(ln) for ln in split_lines(text)) if w and not w[0].startswith("#")), [])
    if first[:1] != [avgm.FORMAT]:
        raise failed(f"{path}: not a {avgm.FORMAT} file (expected {what}, whose first line is "
                     f"'{avgm.FORMAT} {avgm.VERSION}')")
    try:
        return avgm.AveragedMotion.from_text(text, origin=path)
    except avgm.AveragingError as exc:
        raise failed(str(exc)) from None


@command("load_averaged", "load_averaged PATH [as NAME]",
         "Read an averaged motion written by save_averaged; prints its id.",
         "load_averaged drunk.avg", mutates=True, complete=("file",))
def cmd_load_averaged(ctx, args):
    args, name = split_as(args)
    if len(args) != 1:
        raise CommandError("expected PATH [as NAME]")
    path = path_arg(ctx, args[0])
    data = _read_averaged(path)
    if name is not None:
        _check_name_form(name)
    own = data.name if data.name and not data.name.isdigit() else None  # (a file's plain number: no name)
    stem = Path(path).stem
    nm = _unique_avg_name(ctx.store, name or own or (f"averaged_{stem}" if stem.isdigit() else stem))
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
    _check_avg_name(ctx, name)
    recipe = rc.with_tokens(ctx.store, Recipe("blend_averaged", (("averaged", a.id), ("averaged", b.id)),
                                              (("ratio", ratio), ("name", name))))
    try:
        data, _ = rc.build_averaged(ctx.store, recipe)
    except rc.RecipeError as exc:
        raise failed(str(exc)) from None
    n = ctx.store.add_averaged(data, name, source=f"{a.name}+{b.name}", recipe=recipe)
    return Reply({"id": n.id, "name": n.name, "source": n.source},
                 f"averaged motion {n.id} ({n.name}) = {a.name} * {1 - ratio:g} + {b.name} * {ratio:g}")


MIN_TRANSITION_S = 0.15  # shorter blends jump (measured: 10 frames of 07_01 -> 137_33 turn joints 2.7x faster)


@command("transition", "transition MOTION_A MOTION_B FRAME_A LENGTH [as NAME]",
         "A new motion: A until FRAME_A, then a LENGTH-frame blend into B (aligned at a stance of the same foot, "
         "on the ground and in heading), then B.", "transition 07_01.amc 07_02.amc 150 40", mutates=True,
         complete=("motion", "motion"))
def cmd_transition(ctx, args):
    args, name = split_as(args, ctx)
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
    new_name = ctx.store.unique_name(name or f"{_stem(ea.name)}>{_stem(eb.name)}")
    recipe = Recipe("transition", (("motion", ea.name), ("motion", eb.name)),
                    (("frame_a", fa), ("length", length), ("name", new_name)))
    ne, built = add_derived(ctx, recipe, new_name, asf=ea.asf_path)
    info = {"name": ne.name, **built.info}
    return Reply(info, f"{ne.name}: {ea.name} until frame {fa}, {length} frames into {eb.name} (its "
                       f"{info['side']} step at frame {info['frame_b']:.1f}, turned {info['yaw_deg']:.1f} deg), "
                       f"{info['frames']} frames")
