"""Path-editing and footskate console commands (Gleicher 2001; Kovar et al. 2002).

A motion's path edit is ONE layer of its edit stack (``PathParams``): the root path is fitted
to the motion the layer reads (the one below it) and the control points move by the layer's
offsets, so an edit below it (a signal edit) re-evaluates the path edit on the new input.
With ``cleanup`` on (the default, ``auto_footskate``) the layer also runs the footskate
clean-up on its result with the plants of its input.  ``footskate_cleanup`` adds a clean-up
layer of its own.  ``reset_path`` removes the path layer.

Coordinates in commands are the viewer's world units: metres for CMU skeletons (file units
times ``skeleton.metres_per_unit``), on the ground plane (x, z).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..editing import path as pathm
from ..io.limits import MAX_METRES
from ..store import FootskateParams, PathParams
from ..store import evaluate as ev
from ..store.edits import MAX_STRETCH
from .registry import CommandError, Reply, command, failed, to_float, to_int

MAX_COORD_M = MAX_METRES  # (io/limits.py) further from the origin is a typing mistake


def _mpu(entry) -> float:
    return entry.source.skeleton.metres_per_unit


def path_layer(entry):
    """(index, Edit) of the motion's path layer, or (None, None)."""
    i = entry.layer_index("path")
    return (None, None) if i is None else (i, entry.edits[i])


def edited_path_layer(ctx, name):
    """(entry, index, Edit) of a motion that has a path layer; a command error otherwise."""
    e = ctx.entry(name)
    i, layer = path_layer(e)
    if layer is None:
        raise failed(f"{e.name} has no path edit")
    return e, i, layer


def path_input(entry):
    """The motion the path layer reads (or would read: the current motion)."""
    i, _ = path_layer(entry)
    return entry.motion if i is None else ev.input_of(entry, i)


def curves(entry):
    """(fitted, edited) curves of the motion's path layer, file units."""
    i, layer = path_layer(entry)
    if layer is None:
        raise CommandError(f"{entry.name} has no path yet: run root_path {entry.name}")
    try:
        return ev.path_curves(ev.input_of(entry, i), layer.params)
    except (pathm.PathError, ev.LayerFailed) as exc:
        raise failed(str(exc)) from None


def cp_metres(entry, curve) -> list:
    return (np.asarray(curve.ctrl) * _mpu(entry)).tolist()


def new_params(motion, per_second=pathm.DEFAULT_PER_SECOND, mode="duration", turn="auto",
               cleanup=True) -> PathParams:
    try:
        c = pathm.fit_path(motion, per_second)
    except pathm.PathError as exc:
        raise failed(str(exc)) from None
    knots = tuple(float(k) / (motion.n_frames - 1) for k in c.knots)
    return PathParams(knots=knots, delta=((0.0, 0.0),) * c.n_ctrl, per_second=float(per_second), mode=mode,
                      turn=turn, cleanup=bool(cleanup))


def _set_path(ctx, entry, params: PathParams):
    """Store the path layer's new values; a layer that fails on its input is refused."""
    e = ctx.store.set_layer(entry.name, "path", params)
    step = ev.evaluate(e).steps[e.layer_index("path")]
    if step.error:
        raise failed(f"{e.name}: {step.error}")
    ctx.store.notify("path", e.name)
    return e, step


def params_with_curve(fitted, edited, params: PathParams) -> PathParams:
    """The layer's values for an edited curve over ``fitted``'s knots (an unmoved path stays unmoved)."""
    T = fitted.u_max
    delta = np.asarray(edited.ctrl) - np.asarray(fitted.ctrl)
    return replace(params, knots=tuple(float(k) / T for k in fitted.knots),
                   delta=tuple((float(dx), float(dz)) for dx, dz in delta), touched=True)


@command("root_path", "root_path MOTION [PER_SECOND] [duration|speed] [auto|follow|carry]",
         "Fit the smoothed root path (cubic B-spline, PER_SECOND control points per second, default 1.5) "
         "as the motion's path layer (a fresh fit: earlier point moves are dropped); "
         "'duration' (default) keeps the frame count when the path is edited, 'speed' keeps the speed; "
         "'follow' turns the root with the path's tangent, 'carry' only carries the motion along it (a dance), "
         "'auto' (default) follows when the root faces along its path (walks, runs) and carries otherwise; "
         "the path is shown.",
         "root_path 07_01.amc", mutates=True, complete=("motion",))
def cmd_root_path(ctx, args):
    if not 1 <= len(args) <= 4:
        raise CommandError("expected MOTION [PER_SECOND] [duration|speed] [auto|follow|carry]")
    e = ctx.entry(args[0])
    per, mode, turn = pathm.DEFAULT_PER_SECOND, "duration", "auto"
    for tok in args[1:]:
        if tok in pathm.MODES:
            mode = tok
        elif tok in pathm.TURNS:
            turn = tok
        else:
            per = to_float(tok, "the control points per second")
            if not 0.05 <= per <= 30:
                raise CommandError(f"control points per second must lie in [0.05, 30], found {tok}")
    _, old = path_layer(e)
    cleanup = old.params.cleanup if old is not None else bool(ctx.store.settings.get("auto_footskate", True))
    e, step = _set_path(ctx, e, new_params(path_input(e), per, mode, turn, cleanup))
    if not e.display.show_path:  # a path fitted to be edited: shown, with its handles
        ctx.store.replace(e.name, display=replace(e.display, show_path=True))
        e = ctx.store.get(e.name)
    fitted, _ = curves(e)
    cps = cp_metres(e, fitted)
    L = pathm.arc_length_table(fitted, np.linspace(0, fitted.u_max, 400), 0.0)[-1] * _mpu(e)
    w = float(step.info.get("turn_weight", 1.0))
    how = "follows the path's turns" if w >= 0.999 else ("is carried along the path without turning" if w <= 1e-3
                                                         else f"turns by {w:.0%} of the path's turns")
    return Reply({"control_points": cps, "count": len(cps), "length_m": float(L), "mode": mode, "turn": turn,
                  "turn_weight": round(w, 3)},
                 f"{e.name}: path of {float(L):.2f} m with {len(cps)} control points ({mode} mode), shown; "
                 f"the root {how} ({turn})")


@command("display_root_path", "display_root_path MOTION", "Toggle the display of a motion's root path "
         "(fits it first when needed).", "display_root_path 07_01.amc", mutates=True, complete=("motion",))
def cmd_display_root_path(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e = ctx.entry(args[0])
    if path_layer(e)[1] is None:
        e, _ = _set_path(ctx, e, new_params(e.motion, cleanup=bool(ctx.store.settings.get("auto_footskate", True))))
    on = not e.display.show_path
    ctx.store.replace(e.name, display=replace(e.display, show_path=on))
    return Reply({"show_path": on}, f"{e.name}: root path {'shown' if on else 'hidden'}")


@command("path_control_points", "path_control_points MOTION", "Print the path's control points [x, z] (metres).",
         "path_control_points 07_01.amc", complete=("motion",))
def cmd_pcp(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e = ctx.entry(args[0])
    cps = cp_metres(e, curves(e)[1])
    return Reply(cps, "\n".join(f"{i}: {x:.4f} {z:.4f}" for i, (x, z) in enumerate(cps)))


@command("move_control_point", "move_control_point MOTION INDEX X Z",
         "Move one path control point to (X, Z) metres; the motion follows (footskate clean-up included; "
         "its slides: path_slides).",
         "move_control_point 07_01.amc 2 0.5 1.0", mutates=True, complete=("motion",))
def cmd_move_cp(ctx, args):
    if len(args) != 4:
        raise CommandError("expected MOTION INDEX X Z")
    e = ctx.entry(args[0])
    i = to_int(args[1], "the index")
    x, z = to_float(args[2], "X"), to_float(args[3], "Z")
    if max(abs(x), abs(z)) > MAX_COORD_M:
        raise CommandError(f"({x:g}, {z:g}) is more than {MAX_COORD_M:g} m from the origin")
    fitted, edited = curves(e)
    if not 0 <= i < fitted.n_ctrl:
        raise CommandError(f"control point {i} does not exist (0..{fitted.n_ctrl - 1})")
    _, layer = path_layer(e)
    new = edited.moved(i, np.array([x, z]) / _mpu(e))
    e, step = _set_path(ctx, e, params_with_curve(fitted, new, layer.params))
    info = dict(step.info)
    gone = ev.let_go_text(info.get("footskate"))
    return Reply({"index": i, "control_points": cp_metres(e, curves(e)[1]), **info},
                 f"{e.name}: control point {i} at ({x:.3f}, {z:.3f}); path {info.get('length0_m', 0):.2f} m -> "
                 f"{info.get('length1_m', 0):.2f} m, {info['frames']} frames" + (f"; clean-up: {gone}" if gone else ""))


@command("path_slides", "path_slides MOTION",
         "Each foot point's worst slide within its plants (mm) in the path edit before its clean-up and after it "
         "(measured when asked: move_control_point, run at every drag step, reports the clean-up's root move only).",
         "path_slides 07_01.amc", complete=("motion",))
def cmd_path_slides(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e, i, _ = edited_path_layer(ctx, args[0])
    table, info = ev.path_slides(e), ev.evaluate(e).steps[i].info.get("footskate")
    if table is None:
        raise failed(f"{e.name}: the path edit's clean-up was {info}" if isinstance(info, str) else
                     f"{e.name}: the path edit ran no clean-up (not moved yet, or path_cleanup {e.name} off)")
    lines = [f"{e.name}: slide within plants (mm) before -> after the path edit's clean-up"]
    lines += [f"  {part}: {v['before_mm']:.1f} -> {v['after_mm']:.2f}" for part, v in table.items()]
    gone = ev.let_go_text(info)
    lines += [f"  {gone}"] if gone else []
    return Reply({"slides": table, **info}, "\n".join(lines))


def _knot_change(ctx, e, change, inserted=None):
    """The path layer after the same knot change made to its fitted and edited curve: the
    edited path keeps its shape; the fit is made on the new knots but those ``inserted``
    (normalised 0..1: knot insertion, which keeps the fit's shape too, so the motion does not
    change); a knot removed leaves the inserted ones it was among."""
    fitted, edited = curves(e)
    _, layer = path_layer(e)
    try:
        new_edited = change(edited)
        knots = tuple(float(k) / fitted.u_max for k in new_edited.knots)
        kept = tuple(u for u in layer.params.inserted if u in knots) + ((inserted,) if inserted is not None else ())
        p = replace(layer.params, knots=knots, delta=((0.0, 0.0),) * new_edited.n_ctrl, inserted=kept)
        new_fitted, _ = ev.path_curves(path_input(e) if e.layer_index("path") is None else
                                       ev.input_of(e, e.layer_index("path")), p)
    except (pathm.PathError, ev.LayerFailed) as exc:
        raise CommandError(str(exc)) from None
    if layer.params.moved:
        p = params_with_curve(new_fitted, new_edited, p)
    return _set_path(ctx, e, p)


@command("add_control_point", "add_control_point MOTION FRAME",
         "Add a path control point near FRAME (knot insertion: the path and the motion keep their shape).",
         "add_control_point 07_01.amc 150", mutates=True, complete=("motion",))
def cmd_add_cp(ctx, args):
    if len(args) != 2:
        raise CommandError("expected MOTION FRAME")
    e = ctx.entry(args[0])
    f = to_float(args[1], "the frame")
    fitted = curves(e)[0]
    e, _ = _knot_change(ctx, e, lambda c: c.inserted(f), inserted=float(f) / fitted.u_max)
    cps = cp_metres(e, curves(e)[1])
    return Reply({"control_points": cps, "count": len(cps)}, f"{e.name}: {len(cps)} control points")


@command("remove_control_point", "remove_control_point MOTION INDEX",
         "Remove a path control point (the path is refitted with one knot fewer).",
         "remove_control_point 07_01.amc 2", mutates=True, complete=("motion",))
def cmd_remove_cp(ctx, args):
    if len(args) != 2:
        raise CommandError("expected MOTION INDEX")
    e = ctx.entry(args[0])
    i = to_int(args[1], "the index")
    e, step = _knot_change(ctx, e, lambda c: c.removed(i))
    cps = cp_metres(e, curves(e)[1])
    return Reply({"control_points": cps, "count": len(cps), **dict(step.info)},
                 f"{e.name}: {len(cps)} control points")


@command("reset_path", "reset_path MOTION", "Remove the motion's path edit (its layer); the layers above it "
         "re-evaluate on the motion below it.", "reset_path 07_01.amc", mutates=True, complete=("motion",))
def cmd_reset_path(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e, i, _ = edited_path_layer(ctx, args[0])
    ctx.store.remove_layer(e.name, i)
    e = ctx.entry(e.name)
    if e.display.show_path:
        ctx.store.replace(e.name, display=replace(e.display, show_path=False))
    ctx.store.notify("path", e.name)
    return Reply({"removed": i}, f"{e.name}: path edit removed")


@command("path_cleanup", "path_cleanup MOTION [on|off]",
         "Whether the motion's path edit runs the footskate clean-up on its result (without on|off: says it).",
         "path_cleanup 07_01.amc off", mutates=True, complete=("motion",))
def cmd_path_cleanup(ctx, args):
    if len(args) not in (1, 2) or args[1:] not in ([], ["on"], ["off"]):
        raise CommandError("expected MOTION [on|off]")
    e, _, layer = edited_path_layer(ctx, args[0])
    if len(args) == 1:
        return f"{e.name}: clean-up after the path edit {'on' if layer.params.cleanup else 'off'}"
    _set_path(ctx, e, replace(layer.params, cleanup=args[1] == "on"))
    return f"{e.name}: clean-up after the path edit {args[1]}"


@command("footskate_cleanup", "footskate_cleanup MOTION [STRETCH]",
         "Remove foot sliding (Kovar et al. 2002) with the plants of the motion below: a clean-up layer; "
         "STRETCH (default 0.03) is the largest limb stretch, used only when the ASF has l dofs on thigh and shin.",
         "footskate_cleanup 07_01.amc 0.03", mutates=True, complete=("motion",))
def cmd_footskate(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [STRETCH]")
    e = ctx.entry(args[0])
    stretch = 0.03
    if len(args) == 2:
        stretch = to_float(args[1], "the stretch")
        if not 0.0 <= stretch <= MAX_STRETCH:
            raise CommandError(f"the stretch must lie in [0, {MAX_STRETCH:g}], found {args[1]}")
    e = ctx.store.set_layer(e.name, "footskate", FootskateParams(stretch))
    step = ev.evaluate(e).steps[e.layer_index("footskate")]
    if step.error:
        raise failed(f"{e.name}: {step.error}")
    slides = ev.footskate_slides(e)
    info = {"slides": slides, **step.info}
    worst_b = max(v["before_mm"] for v in slides.values())
    worst_a = max(v["after_mm"] for v in slides.values())
    text = f"{e.name}: worst planted slide {worst_b:.1f} mm -> {worst_a:.1f} mm"
    gone = ev.let_go_text(step.info)
    if gone:
        text += f"; {gone}"
    i = e.layer_index("footskate")
    above = [x.kind for x in e.edits[i + 1:] if x.enabled]
    info["layers_above"] = above
    if above:  # the slides are those of the clean-up's own output: later layers move the feet again
        text += (f" (at layer {i}; the {', '.join(above)} layer(s) above change the motion after it: "
                 f"edit_move {e.name} {i} {len(e.edits) - 1} cleans the final motion)")
    return Reply(info, text)


@command("auto_footskate", "auto_footskate [on|off]",
         "Show or set whether NEW path edits, blends and motion-graph walks get the footskate clean-up.",
         "auto_footskate off", mutates=lambda args: bool(args))
def cmd_auto_footskate(ctx, args):
    if len(args) > 1 or (args and args[0] not in ("on", "off")):
        raise CommandError("expected on or off")
    if args:
        ctx.store.set_setting("auto_footskate", args[0] == "on")
    on = bool(ctx.store.settings.get("auto_footskate", True))
    return Reply({"auto_footskate": on}, f"automatic footskate clean-up {'on' if on else 'off'}")
