"""Path-editing and footskate console commands (issue 7).  Owned by the path-editing feature.

State: ``entry.state["path"]`` = {"base": the Motion the path was fitted to, "curve0": its
fitted PathCurve, "curve": the current (edited) PathCurve, "mode": "duration"|"speed",
"per_second": control-point density, "plants": the base's foot plants, "report": the last
footskate report, "output": the motion the state produced}; a state whose output is no longer
the entry's motion is rebased on it (``current_state``), so edits of other features survive.  Curves and motions are immutable, so undo snapshots share them.

Coordinates in commands are the viewer's world units: metres for CMU skeletons (file units
times ``skeleton.metres_per_unit``), on the ground plane (x, z).  Each path edit rebuilds the
root from the base motion and, unless ``settings["auto_footskate"]`` is False, runs the
footskate clean-up on the result; the outcome replaces ``entry.motion``.
"""
from __future__ import annotations

import numpy as np

from ..core.bodyparts import FOOT_PARTS

from ..editing import path as pathm
from ..editing.footskate import FootskateError, foot_slides, footskate_cleanup, repair_glitches
from .registry import CommandError, Reply, command, to_float, to_int

KEY = "path"
MAX_COORD_M = 1000.0  # control points further than this from the origin are typing mistakes


def _mpu(entry) -> float:
    return entry.motion.skeleton.metres_per_unit


_TURN_CACHE: list = []  # [(base, curve0, turn, weight)]: holds its objects, so ids are not reused
_RETIMED: list = []  # [(edited curve, re-timed motion, its curve on the new frames)], likewise


def current_state(entry) -> dict | None:
    """The entry's path state, rebased when it is stale.

    A path state records the motion it produced (``"output"``).  When another feature (a
    signal edit, a blend, a manual clean-up) has replaced the motion since, the next path edit
    must build on that motion, not on the old base, or the other edit would be lost: the base
    becomes the current motion and the path it follows, the edited curve, becomes ``curve0``
    (so the control points stay where they are and a move is relative to them)."""
    st = entry.state.get(KEY) if entry is not None else None
    if not st:
        return None
    out = st.get("output")
    if out is None or out is entry.motion:
        return st
    plants = st["plants"] if entry.motion.n_frames == st["base"].n_frames else _plants(entry)
    curve = st["curve"]
    F = entry.motion.n_frames
    if abs(curve.u_max - (F - 1)) > 1e-9:
        # a speed-mode edit re-timed the motion (more or fewer frames) before the other
        # feature's edit: the edited curve is over the old frames.  The same curve, its
        # control points where the user put them, with each knot moved to the frame that
        # now shows that place on the path (the edit's ``path_u``); path edits are relative
        # to it, so the motion stays as it is until a point moves.  Without the map (or with
        # knots it cannot place) the path is fitted to the motion again.
        hit = _RETIMED[0] if _RETIMED else None
        if hit is not None and hit[0] is curve and hit[1] is entry.motion:
            curve = hit[2]  # the panel asks every frame: the same curve object each time
        else:
            new = _retimed(curve, st.get("path_u"), F)
            if new is None:
                try:
                    new = pathm.fit_path(entry.motion, n_ctrl=curve.n_ctrl)
                except pathm.PathError:
                    return None
            _RETIMED[:] = [(curve, entry.motion, new)]
            curve = new
    return dict(st, base=entry.motion, curve0=curve, curve=curve, base_fixed=None, frame_map=None, path_u=None,
                report=None,
                plants=plants, output=entry.motion, base_fp=_copy_fp(entry.footplants),
                base_ov=_copy_fp(entry.footplant_overrides), turn_weight=None)




def turn_weight_of(st: dict) -> float:
    """The share of the path's turns the root follows for this state (its stored value; for a
    rebased state, whose base another feature replaced, computed for the new base, once)."""
    w = st.get("turn_weight")
    if w is not None:
        return float(w)
    key = (st["base"], st["curve0"], st.get("turn", "auto"))
    hit = _TURN_CACHE[0] if _TURN_CACHE else None
    if hit is not None and hit[0] is key[0] and hit[1] is key[1] and hit[2] == key[2]:
        return hit[3]
    w = float(pathm.turn_weight(*key))
    _TURN_CACHE[:] = [(*key, w)]
    return w


def _retimed(curve, path_u, n_frames: int):
    """``curve`` with its knots at the frames of a re-timed motion that show the same path
    parameter (``path_u``: the parameter of each frame), or None when that cannot be done."""
    if path_u is None or len(path_u) != n_frames or n_frames < 2:
        return None
    pu = np.maximum.accumulate(np.asarray(path_u, dtype=np.float64))
    knots = np.interp(np.asarray(curve.knots, dtype=np.float64), pu, np.arange(n_frames, dtype=np.float64))
    k = curve.degree
    knots[:k + 1], knots[-(k + 1):] = 0.0, n_frames - 1.0
    if np.any(np.diff(knots[k:-k]) <= 0):
        return None
    try:
        return pathm.PathCurve(knots, curve.ctrl, k)
    except pathm.PathError:
        return None


def _copy_fp(fp):
    return None if fp is None else {k: ([list(iv) for iv in v] if isinstance(v, list) else v) for k, v in fp.items()}


def _state(ctx, entry) -> dict:
    st = current_state(entry)
    if not st:
        raise CommandError(f"{entry.name} has no path yet: run root_path {entry.name}")
    if st["mode"] == "duration":
        # the frames are the base's: the entry's plants (the user's corrections made since
        # root_path included) are the base's plants; refresh them
        plants = _plants(entry)
        if plants != st["plants"]:
            st = dict(st, plants=plants, base_fixed=None)
    return st


def _plants(entry) -> dict:
    try:
        from ..analysis.footplants import ensure_footplants
        fp = ensure_footplants(entry)
    except Exception:  # noqa: BLE001 - no detection available: the user's intervals only
        fp = entry.effective_footplants()
    return {p: [list(map(int, iv)) for iv in fp.get(p, [])] for p in FOOT_PARTS}


def _cp_metres(entry, curve) -> list:
    return (np.asarray(curve.ctrl) * _mpu(entry)).tolist()


def _summarise_slides(before: dict, after: dict | None) -> dict:
    out = {}
    for p, v in before.items():
        out[p] = {"before_mm": round(1000 * max(v), 2) if v else 0.0}
        if after is not None:
            a = after.get(p, [])
            out[p]["after_mm"] = round(1000 * max(a), 2) if a else 0.0
    return out


def edited_motion(st: dict, curve, auto: bool = True, base_fixed=None):
    """The motion a path state gives with ``curve``: the base rebuilt on the curve, then (when
    ``auto``) cleaned of foot skate.  Returns (motion, info, base_fixed, (report, the speed
    mode's frame map or None, the turn weight, the speed mode's path parameter of each frame
    or None)); pure (the GUI previews drags with it).
    ``base_fixed``: the base with its capture glitches near the plants repaired (computed
    when None)."""
    base = st["base"]
    if auto:
        if base_fixed is None:
            base_fixed = repair_glitches(base, st["plants"])[0]
        base = base_fixed
    try:
        ed = pathm.edit_path(base, st["curve0"], curve, st["mode"], st.get("turn", "auto"))
    except pathm.PathError as exc:
        raise CommandError(str(exc)) from None
    motion = ed.motion
    info = {"length0_m": round(ed.info["length0_m"], 4), "length1_m": round(ed.info["length1_m"], 4),
            "frames": motion.n_frames, "mode": st["mode"], "turn": st.get("turn", "auto"),
            "turn_weight": round(float(ed.info["turn_weight"]), 3)}
    report = None
    if auto:
        plants = ed.map_footplants(st["plants"])
        try:
            res = footskate_cleanup(motion, plants, repair=False)
        except FootskateError as exc:
            info["footskate"] = f"skipped: {exc}"
        else:
            report = {"slides": _summarise_slides(foot_slides(motion, plants), foot_slides(res.motion, plants)),
                      "root_offset_max_m": res.report["root_offset_max_m"]}
            info["footskate"] = report
            motion = res.motion
    speed = st["mode"] == "speed"
    return motion, info, base_fixed, (report, ed.source_u if speed else None, float(ed.info["turn_weight"]),
                                      ed.path_u if speed else None)


def _apply(ctx, entry, st: dict) -> dict:
    """Rebuild the motion from the base and the current curve (+ clean-up); store it."""
    auto = ctx.store.settings.get("auto_footskate", True)
    motion, info, fixed, (report, fmap, weight, path_u) = edited_motion(st, st["curve"], auto, st.get("base_fixed"))
    st["base_fixed"] = fixed if auto else st.get("base_fixed")
    st["frame_map"] = fmap
    st["path_u"] = path_u
    st["turn_weight"] = weight
    if report is not None:
        st["report"] = report
    out = motion.with_channels(motion.channels, name=entry.motion.name)
    st["output"] = out
    if fmap is not None:
        # speed mode re-times the motion: carry its foot plants (detected and the user's)
        # over to the new frames, so every later use (blends, the track) sees the right ones
        ed = pathm.PathEdit(out, fmap, fmap, np.zeros(len(fmap)), 0.0, 0.0, "speed")
        if st.get("base_fp") is not None:
            mapped = ed.map_footplants(st["base_fp"])
            entry.footplants = dict(st["base_fp"], **mapped, frames=out.n_frames)
        entry.footplant_overrides = ed.map_footplants(st.get("base_ov") or {})
        ctx.store.notify("footplants", entry.name)
    ctx.store.set_motion(entry.name, out)
    return info


def _new_state(ctx, entry, per_second=pathm.DEFAULT_PER_SECOND, mode="duration", turn="auto") -> dict:
    try:
        curve = pathm.fit_path(entry.motion, per_second)
    except pathm.PathError as exc:
        raise CommandError(str(exc)) from None
    st = {"base": entry.motion, "curve0": curve, "curve": curve, "mode": mode, "per_second": per_second,
          "turn": turn, "turn_weight": pathm.turn_weight(entry.motion, curve, turn),
          "plants": _plants(entry), "report": None, "frame_map": None, "base_fixed": None,
          "output": entry.motion, "base_fp": _copy_fp(entry.footplants),
          "base_ov": _copy_fp(entry.footplant_overrides)}
    entry.state[KEY] = st
    return st


@command("root_path", "root_path MOTION [PER_SECOND] [duration|speed] [auto|follow|carry]",
         "Fit the smoothed root path (cubic B-spline, PER_SECOND control points per second, default 1.5); "
         "'duration' (default) keeps the frame count when the path is edited, 'speed' keeps the speed; "
         "'follow' turns the root with the path's tangent, 'carry' only carries the motion along it (a dance), "
         "'auto' (default) follows when the root faces along its path (walks, runs) and carries otherwise.",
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
    st = _new_state(ctx, e, per, mode, turn)
    cps = _cp_metres(e, st["curve"])
    ctx.store.notify("path", e.name)
    L = pathm.arc_length_table(st["curve"], np.linspace(0, st["curve"].u_max, 400), 0.0)[-1] * _mpu(e)
    w = float(st["turn_weight"])
    how = "follows the path's turns" if w >= 0.999 else ("is carried along the path without turning" if w <= 1e-3
                                                         else f"turns by {w:.0%} of the path's turns")
    return Reply({"control_points": cps, "count": len(cps), "length_m": float(L), "mode": mode, "turn": turn,
                  "turn_weight": round(w, 3)},
                 f"{e.name}: path of {float(L):.2f} m with {len(cps)} control points ({mode} mode); "
                 f"the root {how} ({turn})")


@command("display_root_path", "display_root_path MOTION", "Toggle the display of a motion's root path "
         "(fits it first when needed).", "display_root_path 07_01.amc", mutates=True, complete=("motion",))
def cmd_display_root_path(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e = ctx.entry(args[0])
    if not e.state.get(KEY):
        _new_state(ctx, e)
    on = not bool(e.display.get("show_path", False))
    e.display["show_path"] = on
    ctx.store.notify("display", e.name)
    return Reply({"show_path": on}, f"{e.name}: root path {'shown' if on else 'hidden'}")


@command("path_control_points", "path_control_points MOTION", "Print the path's control points [x, z] (metres).",
         "path_control_points 07_01.amc", complete=("motion",))
def cmd_pcp(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e = ctx.entry(args[0])
    st = _state(ctx, e)
    cps = _cp_metres(e, st["curve"])
    return Reply(cps, "\n".join(f"{i}: {x:.4f} {z:.4f}" for i, (x, z) in enumerate(cps)))


@command("move_control_point", "move_control_point MOTION INDEX X Z",
         "Move one path control point to (X, Z) metres; the motion follows (footskate clean-up included).",
         "move_control_point 07_01.amc 2 0.5 1.0", mutates=True, complete=("motion",))
def cmd_move_cp(ctx, args):
    if len(args) != 4:
        raise CommandError("expected MOTION INDEX X Z")
    e = ctx.entry(args[0])
    i = to_int(args[1], "the index")
    x, z = to_float(args[2], "X"), to_float(args[3], "Z")
    if max(abs(x), abs(z)) > MAX_COORD_M:
        raise CommandError(f"({x:g}, {z:g}) is more than {MAX_COORD_M:g} m from the origin")
    st = _state(ctx, e)
    n = st["curve"].n_ctrl
    if not 0 <= i < n:
        raise CommandError(f"control point {i} does not exist (0..{n - 1})")
    st = dict(st)
    st["curve"] = st["curve"].moved(i, np.array([x, z]) / _mpu(e))
    e.state[KEY] = st
    info = _apply(ctx, e, st)
    ctx.store.notify("path", e.name)
    return Reply({"index": i, "control_points": _cp_metres(e, st["curve"]), **info},
                 f"{e.name}: control point {i} at ({x:.3f}, {z:.3f}); path {info['length0_m']:.2f} m -> "
                 f"{info['length1_m']:.2f} m, {info['frames']} frames")


def _with_both_curves(st: dict, change) -> dict:
    """The state with the same knot change made to the fitted and the edited curve (they share
    their knots: the edit moves control points only)."""
    try:
        return dict(st, curve0=change(st["curve0"]), curve=change(st["curve"]))
    except pathm.PathError as exc:
        raise CommandError(str(exc)) from None


@command("add_control_point", "add_control_point MOTION FRAME",
         "Add a path control point near FRAME (knot insertion: the path keeps its shape).",
         "add_control_point 07_01.amc 150", mutates=True, complete=("motion",))
def cmd_add_cp(ctx, args):
    if len(args) != 2:
        raise CommandError("expected MOTION FRAME")
    e = ctx.entry(args[0])
    f = to_float(args[1], "the frame")
    st = _with_both_curves(_state(ctx, e), lambda c: c.inserted(f))
    e.state[KEY] = st
    ctx.store.notify("path", e.name)
    return Reply({"control_points": _cp_metres(e, st["curve"]), "count": st["curve"].n_ctrl},
                 f"{e.name}: {st['curve'].n_ctrl} control points")


@command("remove_control_point", "remove_control_point MOTION INDEX",
         "Remove a path control point (the path is refitted with one knot fewer).",
         "remove_control_point 07_01.amc 2", mutates=True, complete=("motion",))
def cmd_remove_cp(ctx, args):
    if len(args) != 2:
        raise CommandError("expected MOTION INDEX")
    e = ctx.entry(args[0])
    i = to_int(args[1], "the index")
    st = _with_both_curves(_state(ctx, e), lambda c: c.removed(i))
    e.state[KEY] = st
    info = _apply(ctx, e, st)
    ctx.store.notify("path", e.name)
    return Reply({"control_points": _cp_metres(e, st["curve"]), "count": st["curve"].n_ctrl, **info},
                 f"{e.name}: {st['curve'].n_ctrl} control points")


@command("reset_path", "reset_path MOTION", "Return the path (and the motion) to what root_path fitted.",
         "reset_path 07_01.amc", mutates=True, complete=("motion",))
def cmd_reset_path(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e = ctx.entry(args[0])
    st = dict(_state(ctx, e))
    st["curve"] = st["curve0"]
    st["report"] = None
    st["frame_map"] = None
    st["path_u"] = None
    st["output"] = st["base"]
    e.state[KEY] = st
    if st["mode"] == "speed" and e.motion.n_frames != st["base"].n_frames:
        e.footplants = _copy_fp(st.get("base_fp"))  # back to the base's frames
        e.footplant_overrides = _copy_fp(st.get("base_ov")) or {}
        ctx.store.notify("footplants", e.name)
    ctx.store.set_motion(e.name, st["base"])
    ctx.store.notify("path", e.name)
    return Reply({"control_points": _cp_metres(e, st["curve"])}, f"{e.name}: path reset")


@command("footskate_cleanup", "footskate_cleanup MOTION [STRETCH]",
         "Remove foot sliding (Kovar et al. 2002) using the motion's foot plants; STRETCH (default 0.03) "
         "is the largest limb stretch, used only when the ASF has l dofs on thigh and shin.",
         "footskate_cleanup 07_01.amc 0.03", mutates=True, complete=("motion",))
def cmd_footskate(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [STRETCH]")
    e = ctx.entry(args[0])
    stretch = 0.03
    if len(args) == 2:
        stretch = to_float(args[1], "the stretch")
        if not 0.0 <= stretch <= 0.2:
            raise CommandError(f"the stretch must lie in [0, 0.2], found {args[1]}")
    st = e.state.get(KEY)
    if st and st.get("frame_map") is not None:
        fm = st["frame_map"]
        ed = pathm.PathEdit(e.motion, fm, fm, np.zeros(len(fm)), 0.0, 0.0, "speed")
        plants = ed.map_footplants(st["plants"])
    else:
        plants = _plants(e)
    if not any(plants.values()):
        raise CommandError(f"{e.name} has no foot plants (run detect_footplants or give *_strikes)")
    try:
        res = footskate_cleanup(e.motion, plants, max_stretch=stretch)
    except FootskateError as exc:
        raise CommandError(str(exc)) from None
    slides = _summarise_slides(foot_slides(e.motion, plants), foot_slides(res.motion, plants))
    ctx.store.set_motion(e.name, res.motion)
    if st:
        e.state[KEY] = dict(st, report={"slides": slides, "root_offset_max_m": res.report["root_offset_max_m"]})
    worst_b = max(v["before_mm"] for v in slides.values())
    worst_a = max(v["after_mm"] for v in slides.values())
    return Reply({"slides": slides, "root_offset_max_m": res.report["root_offset_max_m"],
                  "stretch_stored": res.report["stretch_stored"]},
                 f"{e.name}: worst planted slide {worst_b:.1f} mm -> {worst_a:.1f} mm")


def _auto_mutates(args):
    return bool(args)


@command("auto_footskate", "auto_footskate [on|off]",
         "Show or set whether path edits (and blends) run the footskate clean-up automatically.",
         "auto_footskate off", mutates=_auto_mutates)
def cmd_auto_footskate(ctx, args):
    if len(args) > 1 or (args and args[0] not in ("on", "off")):
        raise CommandError("expected on or off")
    if args:
        ctx.store.settings["auto_footskate"] = args[0] == "on"
    on = bool(ctx.store.settings.get("auto_footskate", True))
    return Reply({"auto_footskate": on}, f"automatic footskate clean-up {'on' if on else 'off'}")
