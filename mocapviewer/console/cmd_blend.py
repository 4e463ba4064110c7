"""Averaged motions and blending console commands (issue: motion blending). Owned by that feature."""
from __future__ import annotations

from ..core.bodyparts import BODY_PARTS
from .registry import CommandError, NotAvailable, Reply, command, to_frame, to_ratio


def _stances(side):
    def fn(ctx, args):
        if len(args) < 2:
            raise CommandError("expected MOTION f1 f2 ...")
        e = ctx.entry(args[0])
        frames = [to_frame(e, t) for t in args[1:]]
        if sorted(set(frames)) != frames:
            raise CommandError("stance frames must be increasing")
        raise NotAvailable("stance averaging")
    return fn


for _side in ("left", "right"):
    command(f"{_side}_stances", f"{_side}_stances MOTION f1 f2 ...",
            f"First frames of the {_side} stances (foot strikes) used to build an averaged motion.",
            f"{_side}_stances 137_16.amc 65 195 320", mutates=True, complete=("motion",))(_stances(_side))


@command("set_name", "set_name ID NAME", "Rename an averaged motion.", "set_name 1 sad_walk", mutates=True,
         complete=("averaged",))
def cmd_set_name(ctx, args):
    if len(args) != 2:
        raise CommandError("expected ID NAME")
    try:
        a = ctx.store.get_averaged(args[0])
    except Exception as exc:
        raise CommandError(str(exc)) from None
    a.name = args[1]
    ctx.store.notify("averaged", None)
    return f"averaged motion {a.id} is now {a.name}"


@command("print_averaged_motions", "print_averaged_motions", "List the averaged motions.", "print_averaged_motions")
def cmd_print_averaged(ctx, args):
    rows = [{"id": a.id, "name": a.name, "source": a.source} for a in ctx.store.averaged.values()]
    return Reply(rows, "\n".join(f"{r['id']}  {r['name']}  from {r['source']}" for r in rows) or "no averaged motions")


@command("blend_motion", "blend_motion MOTION AVERAGED BODY_PART RATIO [as NAME]",
         "Blend an averaged style into a motion, for one body part, at a ratio.",
         "blend_motion 07_01.amc drunk ALL 0.5", mutates=True, complete=("motion", "averaged", "part"))
def cmd_blend_motion(ctx, args):
    if len(args) >= 2 and args[-2] == "as":
        args = args[:-2]
    if len(args) != 4:
        raise CommandError("expected MOTION AVERAGED BODY_PART RATIO [as NAME]")
    ctx.entry(args[0])
    try:
        ctx.store.get_averaged(args[1])
    except Exception as exc:
        raise CommandError(str(exc)) from None
    if args[2].upper() not in BODY_PARTS:
        raise CommandError(f"expected a body part among {', '.join(BODY_PARTS)}, found {args[2]!r}")
    to_ratio(args[3])
    raise NotAvailable("motion blending")
