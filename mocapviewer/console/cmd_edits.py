"""The edit stack as commands: list a motion's layers, switch one off or on, remove or
reorder it, and make a derived motion (or averaged motion) again from its recipe.

Layers are numbered from 0 at the bottom (applied first, right on the source).  Every
change re-evaluates the layers from the changed one up; all of them are undoable.
"""
from __future__ import annotations

from ..io.errors import quote
from ..store import evaluate as ev
from ..store import recipes as rc
from .registry import CommandError, Reply, command, failed, to_int


def _index(entry, tok: str, what: str = "layer") -> int:
    i = to_int(tok, f"the {what} number")
    n = len(entry.edits)
    if not 0 <= i < n:
        raise CommandError(f"{entry.name} has no {what} {i}" + (f" (layers 0..{n - 1})" if n else " (no layers)"))
    return i


def layer_rows(entry) -> list[dict]:
    steps = ev.evaluate(entry).steps
    return [{"index": i, "kind": e.kind, "enabled": e.enabled, "uid": e.uid, "summary": e.describe(),
             "error": s.error} for i, (e, s) in enumerate(zip(entry.edits, steps))]


@command("edits", "edits MOTION", "List a motion's edit layers (bottom first), whether each is on, and errors.",
         "edits 07_01.amc", complete=("motion",))
def cmd_edits(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e = ctx.entry(args[0])
    rows = layer_rows(e)
    stale = rc.stale_reasons(ctx.store, e.recipe)
    data = {"motion": e.name, "layers": rows, "derived": e.recipe.kind if e.recipe else None, "stale": stale}
    lines = [f"{e.name}: " + (rc.recipe_text(ctx.store, e.recipe)
                              if e.recipe else "loaded from a file")
             + (f" (stale: {'; '.join(stale)})" if stale else "")]
    for r in rows:
        lines.append(f"  {r['index']}  [{'x' if r['enabled'] else ' '}] {r['summary']}"
                     + (f"  (error: {r['error']})" if r["error"] else ""))
    if not rows:
        lines.append("  no edit layers")
    return Reply(data, "\n".join(lines))


@command("edit_enable", "edit_enable MOTION N on|off", "Switch layer N of a motion's edit stack on or off.",
         "edit_enable 07_01.amc 0 off", mutates=True, complete=("motion",))
def cmd_edit_enable(ctx, args):
    if len(args) != 3 or args[2] not in ("on", "off"):
        raise CommandError("expected MOTION N on|off")
    e = ctx.entry(args[0])
    i = _index(e, args[1])
    ctx.store.enable_layer(e.name, i, args[2] == "on")
    return f"{e.name}: layer {i} ({e.edits[i].describe()}) {args[2]}"


@command("edit_remove", "edit_remove MOTION N", "Remove layer N of a motion's edit stack.",
         "edit_remove 07_01.amc 1", mutates=True, complete=("motion",))
def cmd_edit_remove(ctx, args):
    if len(args) != 2:
        raise CommandError("expected MOTION N")
    e = ctx.entry(args[0])
    i = _index(e, args[1])
    ctx.store.remove_layer(e.name, i)
    return f"{e.name}: removed layer {i} ({e.edits[i].describe()})"


@command("edit_move", "edit_move MOTION N TO", "Move layer N of a motion's edit stack to position TO.",
         "edit_move 07_01.amc 0 2", mutates=True, complete=("motion",))
def cmd_edit_move(ctx, args):
    if len(args) != 3:
        raise CommandError("expected MOTION N TO")
    e = ctx.entry(args[0])
    i, to = _index(e, args[1]), _index(e, args[2], "position")
    ctx.store.move_layer(e.name, i, to)
    return f"{e.name}: layer {i} ({e.edits[i].describe()}) moved to {to}"


def _first_text(first) -> str:
    return f" (its stale inputs first: {'; '.join(first)})" if first else ""


@command("rebuild", "rebuild NAME",
         "Make a derived motion (blend, transition, graph walk) or an averaged motion (its id or name) again "
         "from its recipe and its inputs as they are now, the inputs that are stale themselves rebuilt first; "
         "its own edit layers stay.",
         "rebuild 07_01+drunk", mutates=True, complete=("motion",))
def cmd_rebuild(ctx, args):
    if len(args) != 1:
        raise CommandError("expected NAME")
    name = args[0]
    try:
        if name in ctx.store.motions:
            e, first = rc.rebuild_motion(ctx.store, name)
            return Reply({"name": e.name, "frames": e.motion.n_frames, "rebuilt_first": first},
                         f"rebuilt {e.name}: {e.motion.n_frames} frames" + _first_text(first))
        try:
            a = ctx.store.get_averaged(name)
        except Exception:  # noqa: BLE001 - neither: the message names both kinds
            raise CommandError(f"no motion or averaged motion named {quote(name)}") from None
        a, first = rc.rebuild_averaged(ctx.store, a.id)
        return Reply({"id": a.id, "name": a.name, "rebuilt_first": first},
                     f"rebuilt averaged motion {a.id} ({a.name})" + _first_text(first))
    except rc.RecipeError as exc:
        raise failed(str(exc)) from None
