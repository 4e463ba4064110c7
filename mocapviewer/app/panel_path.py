"""Path editing in the viewer: the root path's control points as handles on the ground,
dragged with the mouse; the footskate clean-up's result per foot.

It shows the motion's path layer (store/edits.py): the handles ARE that layer's control
points.  Every change is a console command given as an argument list (undoable, echoed in
the console):
  * left-drag a handle (ray-ground picking): every drag step runs ``move_control_point MOTION
    INDEX X Z`` with the drag's merge key, so the character follows live and the whole drag
    is one undo step; the command is echoed once, on release;
  * shift-click near the path adds a control point there (``add_control_point MOTION FRAME``);
  * alt-click a handle removes it (``remove_control_point MOTION INDEX``);
  * the panel: fit (``root_path MOTION DENSITY MODE TURN``), show/hide (``display_root_path``),
    reset (``reset_path``, which removes the layer), a clean-up layer (``footskate_cleanup``),
    the layer's own clean-up switch (``path_cleanup MOTION on|off``), the control points, and
    each foot's slide before/after (``path_slides``: measured once the drag ends).

Coordinates: the commands take metres on the ground without the display offset (file units x
``metres_per_unit``); the scene is in metres with the motion's display offset added.
"""
from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..core.bodyparts import FOOT_PARTS
from ..editing import path as pathm
from ..store import evaluate as ev
from . import plugins

TITLE = "Path editing"
PICK_PX = 14.0
HANDLE = (1.0, 0.85, 0.2, 1.0)
HANDLE_ACTIVE = (1.0, 0.3, 0.2, 1.0)
CURVE = (0.95, 0.75, 0.25, 0.95)
MODES = list(pathm.MODES)
TURNS = list(pathm.TURNS)

# UI-only state: the drag in progress, the fit options, the arrays handed to the overlay
_ui: dict = {"drag": None, "density": pathm.DEFAULT_PER_SECOND, "mode": 0, "turn": 0, "arrays": {}, "slides": None}
_drags = itertools.count(1)


@dataclass(frozen=True)
class PathView:
    index: int
    params: object
    fitted: object  # PathCurve, file units
    curve: object  # the edited PathCurve
    step: object


# ------------------------------------------------------------------ pure helpers
def path_state(entry) -> PathView | None:
    """The motion's path layer as the panel shows it, or None without one (or when it fails)."""
    view = ev.layer_view(entry, "path")
    if view.index is None:
        return None
    try:
        fitted, curve = ev.path_curves(view.input, view.edit.params)
    except (pathm.PathError, ev.LayerFailed):
        return None
    return PathView(view.index, view.edit.params, fitted, curve, view.step)


def shown(entry) -> bool:
    return entry.display.get("show_path", False) and entry.display.get("visible", True) and \
        path_state(entry) is not None


def handles_world(app, entry, curve=None) -> np.ndarray:
    """(n, 3) world positions (metres, display offset added) of the control points."""
    c = path_state(entry).curve if curve is None else curve
    k, off = app.world_scale(entry), app.world_offset(entry)
    xz = np.asarray(c.ctrl) * k
    return np.stack([xz[:, 0] + off[0], np.full(len(xz), 0.01), xz[:, 1] + off[2]], axis=1)


def curve_world(app, entry, curve=None, samples_per_span: int = 12) -> np.ndarray:
    c = path_state(entry).curve if curve is None else curve
    k, off = app.world_scale(entry), app.world_offset(entry)
    xz = c.polyline(samples_per_span) * k
    return np.stack([xz[:, 0] + off[0], np.full(len(xz), 0.008), xz[:, 1] + off[2]], axis=1)


def ground_to_command(app, entry, ground_xz) -> tuple[float, float]:
    """A scene ground point (x, z) -> the command's (X, Z) metres (display offset removed)."""
    off = app.world_offset(entry)
    return float(ground_xz[0] - off[0]), float(ground_xz[1] - off[2])


def pick_handle(app, x: float, y: float, px: float = PICK_PX):
    """(motion name, control index) of the handle nearest the pixel (x, y), within px."""
    best = None
    for name, e in app.store.motions.items():
        if not shown(e):
            continue
        pts = handles_world(app, e)
        scr, ok = app.project(pts)
        d = np.hypot(scr[:, 0] - x, scr[:, 1] - y)
        d = np.where(ok, d, np.inf)
        i = int(np.argmin(d))
        if d[i] <= px and (best is None or d[i] < best[0]):
            best = (float(d[i]), name, i)
    return None if best is None else (best[1], best[2])


def nearest_frame_on_path(app, entry, ground_xz, max_m: float = 0.3):
    """The path parameter (frame) nearest a ground point, or None farther than max_m."""
    c = path_state(entry).curve
    u = np.linspace(0.0, c.u_max, max(200, 4 * int(c.u_max)))
    k, off = app.world_scale(entry), app.world_offset(entry)
    pts = c(u) * k + np.array([off[0], off[2]])
    d = np.hypot(pts[:, 0] - ground_xz[0], pts[:, 1] - ground_xz[1])
    i = int(np.argmin(d))
    return float(u[i]) if d[i] <= max_m else None


def move_argv(name: str, index: int, x: float, z: float) -> list:
    return ["move_control_point", name, str(index), f"{x:.4f}", f"{z:.4f}"]


# ------------------------------------------------------------------ 3D overlay
def _cached(key, owner, make):
    """The overlay's array for ``key`` (the renderer keeps a GPU buffer per array object);
    ``owner`` is held with it so its id is not reused while the array is cached."""
    hit = _ui["arrays"].get(key)
    if hit is None or hit[0] is not owner:
        if len(_ui["arrays"]) > 64:
            _ui["arrays"].clear()
        hit = _ui["arrays"][key] = (owner, np.ascontiguousarray(make(), dtype=np.float32))
    return hit[1]


@plugins.overlay
def path_overlay(app) -> list[dict]:
    out = []
    drag = _ui["drag"]
    for name, e in app.store.motions.items():
        if not shown(e):
            continue
        curve = path_state(e).curve
        off = tuple(app.world_offset(e))
        key = (id(curve), off)
        poly = _cached(("curve",) + key, curve, lambda: curve_world(app, e, curve))
        hp = _cached(("handles",) + key, curve, lambda: handles_world(app, e, curve))
        out.append({"kind": "lines", "points": poly, "color": CURVE, "width": 3.0, "depth": False})
        out.append({"kind": "lines", "points": hp, "color": (1.0, 1.0, 1.0, 0.35), "width": 1.0, "depth": False})
        # the selected motion's handles in the handle colour, another's smaller in its character's
        mine = name == app.store.selected
        col = HANDLE if mine else tuple(e.display.get("color", HANDLE[:3]))[:3] + (0.9,)
        out.append({"kind": "points", "points": hp, "color": col, "size": 12.0 if mine else 9.0, "depth": False})
        if drag is not None and drag["name"] == name:
            i = drag["index"]
            out.append({"kind": "points", "points": hp[i:i + 1], "color": HANDLE_ACTIVE, "size": 16.0,
                        "depth": False})
    return out


# ------------------------------------------------------------------ mouse tool
@plugins.scene_tool
def path_tool(app, event) -> bool:
    drag = _ui["drag"]
    if event.kind == "press" and event.button == 0 and not event.ctrl:
        return _press(app, event)
    if drag is None:
        return False
    e = app.store.motions.get(drag["name"])
    if e is None or path_state(e) is None:
        _ui["drag"] = None
        return False
    if event.kind == "drag" and event.ground_point is not None:
        x, z = ground_to_command(app, e, event.ground_point)
        argv = move_argv(drag["name"], drag["index"], x, z)
        res = app.run(argv, echo=False, merge=drag["key"])
        drag["last"] = argv if res.get("ok") else None
        drag["info"] = res.get("result") if res.get("ok") else {"error": res.get("error", "")}
        return True
    if event.kind == "release":
        _ui["drag"] = None
        if drag.get("last"):
            app.log("> " + " ".join(drag["last"]))
        return True
    return True


def _press(app, event) -> bool:
    hit = pick_handle(app, *event.pos)
    if hit is not None and hit[0] != app.store.selected:  # another motion's path: that motion is the one edited
        app.run(["select", hit[0]], echo=False)
    if hit is not None and event.alt:
        app.run(["remove_control_point", hit[0], str(hit[1])])
        return True
    if hit is not None:
        _ui["drag"] = {"name": hit[0], "index": hit[1], "key": f"path-drag-{next(_drags)}", "last": None,
                       "info": None}
        return True
    if event.shift and event.ground_point is not None:
        for name, e in app.store.motions.items():
            if shown(e):
                u = nearest_frame_on_path(app, e, event.ground_point)
                if u is not None:
                    if name != app.store.selected:
                        app.run(["select", name], echo=False)
                    app.run(["add_control_point", name, f"{u:.2f}"])
                    return True
    return False


# ------------------------------------------------------------------ the panel
def slides_shown(entry) -> tuple[dict | None, bool]:
    """(slide table, whether it is the one measured before the drag in progress): the table
    of the path layer's clean-up (``ev.path_slides``), measured once per result; while a
    handle of this motion is dragged, the last one shown (measuring it at every drag step
    would cost a fifth of the step; it is measured anew when the drag ends)."""
    drag, last = _ui["drag"], _ui.get("slides")
    if drag is not None and drag["name"] == entry.name:
        return (last[1] if last is not None and last[0] == entry.name else None), True
    table = ev.path_slides(entry)
    _ui["slides"] = (entry.name, table)
    return table, False


def _held_above(e, index: int) -> set | None:
    """Where the motion's last clean-up lies above layer ``index``: the foot parts it lets go
    itself (``evaluate.let_go_plants``; the others it pins, whatever this layer let go); None
    where none does."""
    k = ev.last_cleanup(e)
    return None if k is None or k <= index else set(ev.let_go_plants(e))


def _slide_table(imgui, report, sl, during_drag: bool, above: set | None = None) -> None:
    """A clean-up's slides before and after per foot point, and what it let go; ``above``: the
    parts a clean-up layer above lets go too (``_held_above``): the others it holds."""
    if not isinstance(report, Mapping) or sl is None:
        plugins.note("measured when the drag ends" if during_drag and isinstance(report, Mapping) else
                            report if isinstance(report, str) else "no clean-up yet")
        return
    # a part whose plant the clean-up let go says so in its row, where its slide "after" shows
    # (the sentence below the table may be out of sight)
    gone_parts: dict = {}
    for part, a, b, why in report.get("let_go") or ():
        gone_parts.setdefault(part, []).append(f"{a}-{b} ({why})")
    if imgui.begin_table("##slides", 3, imgui.TableFlags_.borders | imgui.TableFlags_.row_bg):
        imgui.table_setup_column("foot point")
        imgui.table_setup_column("slide before (mm)")
        imgui.table_setup_column("after (mm)")
        imgui.table_headers_row()
        for p in FOOT_PARTS:
            v = sl.get(p, {})
            imgui.table_next_row()
            imgui.table_next_column(); imgui.text(p.replace("_", " "))
            imgui.table_next_column(); imgui.text(f"{v.get('before_mm', 0.0):.1f}")
            imgui.table_next_column()
            after = f"{v.get('after_mm', 0.0):.2f}" if "after_mm" in v else "-"
            if p in gone_parts and above is not None and p not in above:
                imgui.text_disabled(f"{after} (above)")  # (the column is narrow: the tooltip says it whole)
                imgui.set_item_tooltip("let go here: " + ", ".join(gone_parts[p]) + "; the clean-up layer above pins "
                                       "it (its table shows the slide left)")
            elif p in gone_parts:
                imgui.text_colored(imgui.ImVec4(1.0, 0.75, 0.3, 1.0), f"{after}  (let go)")
                if imgui.is_item_hovered():
                    imgui.set_tooltip("not held: " + ", ".join(gone_parts[p]))
            else:
                imgui.text(after)
        imgui.end_table()
    plugins.note(f"root moved at most {100 * report.get('root_offset_max_m', 0.0):.1f} cm"
                        + ("; the slides as last measured, again when the drag ends" if during_drag else ""))
    gone = ev.let_go_text(report)
    if gone and above is not None and not set(gone_parts) & above:
        plugins.note(gone + "; the clean-up layer above pins them")
    elif gone:
        imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.75, 0.3, 1.0))
        imgui.text_wrapped(gone + ("; the clean-up layer above pins those it does not list" if above is not None else ""))
        imgui.pop_style_color()


def _layer_table(imgui, e) -> None:
    """The footskate layer's own result (the "footskate clean-up layer" button's), when the
    motion has one: its slides before and after, what it let go."""
    i = e.layer_index("footskate")
    if i is None:
        return
    step = ev.evaluate(e).steps[i]
    imgui.text(f"foot slide within plants (clean-up layer {i})")
    imgui.push_id("footskate layer")
    if not step.active:
        plugins.note("the layer is off")
    else:
        _slide_table(imgui, step.error or step.info, ev.footskate_slides(e), False)
    imgui.pop_id()
    imgui.separator()


def sync_choices(name: str, view: PathView | None) -> None:
    """The fit options shown follow the motion's path layer whenever it changes (another
    motion selected, ``root_path`` from the console, undo): the user's own choice stands
    until then, and is what "fit path" uses."""
    p = view.params if view is not None else None
    if _ui.get("synced") == (name, p):
        return
    _ui["synced"] = (name, p)
    if p is not None:
        _ui["density"] = float(p.per_second)
        _ui["mode"] = MODES.index(p.mode) if p.mode in MODES else 0
        _ui["turn"] = TURNS.index(p.turn) if p.turn in TURNS else 0


def _fit_row(imgui, app, e, view) -> None:
    imgui.set_next_item_width(120)
    _, _ui["density"] = imgui.slider_float("points / s", float(_ui["density"]), 0.5, 6.0, "%.1f")
    plugins.same_line_if_fits(110, "keep")
    imgui.set_next_item_width(110)
    _, _ui["mode"] = imgui.combo("keep", _ui["mode"], MODES)
    imgui.set_next_item_width(90)
    _, _ui["turn"] = imgui.combo("turn", _ui["turn"], TURNS)
    if imgui.is_item_hovered():
        imgui.set_tooltip("follow: the root turns with the path; carry: carried along it without turning "
                          "(a dance); auto: follow when the root faces along its path")
    plugins.same_line_if_fits(button="fit path")
    if imgui.button("fit path"):
        app.run(["root_path", e.name, f"{_ui['density']:.2f}", MODES[_ui["mode"]], TURNS[_ui["turn"]]])
    if view is not None:
        plugins.same_line_if_fits(button="hide path")
        if imgui.button("hide path" if e.display.show_path else "show path"):
            app.run(["display_root_path", e.name])
        plugins.same_line_if_fits(button="reset path")
        if imgui.button("reset path"):
            app.run(["reset_path", e.name])


def _cleanup_row(imgui, app, e, view) -> None:
    if imgui.button("footskate clean-up layer"):
        app.run(["footskate_cleanup", e.name])
    if view is None:
        return
    plugins.same_line_if_fits(imgui.get_frame_height(), "clean up after the path edit")
    changed, val = imgui.checkbox("clean up after the path edit", bool(view.params.cleanup))
    if changed:
        app.run(["path_cleanup", e.name, "on" if val else "off"])


@plugins.panel(TITLE, menu="Edit", default_open=False)
def draw(app) -> None:
    from imgui_bundle import imgui
    e = app.selected_entry()
    if e is None:
        plugins.note("no motion selected")
        return
    view = path_state(e)
    sync_choices(e.name, view)
    _fit_row(imgui, app, e, view)
    _cleanup_row(imgui, app, e, view)
    imgui.separator()
    _layer_table(imgui, e)
    if view is None:
        plugins.note(f"{e.name}: no path yet: 'fit path' (root_path)")
        return
    drag = _ui["drag"]
    if drag is not None and drag["name"] == e.name and drag.get("info"):
        inf = drag["info"]
        imgui.text_colored(imgui.ImVec4(0.4, 1.0, 0.6, 1.0),
                           inf["error"] if "error" in inf else
                           f"dragging point {drag['index']}: path {inf.get('length0_m', 0):.2f} m -> "
                           f"{inf.get('length1_m', 0):.2f} m")
    p = view.params
    w = float(view.step.info.get("turn_weight", 1.0)) if view.step is not None else 1.0
    imgui.text_wrapped(f"{e.name}, layer {view.index}: {view.curve.n_ctrl} control points ({p.mode} mode, turn {p.turn}: "
                       f"{w:.0%}) - drag a handle; shift-click the path to add one, alt-click a handle to remove it")
    imgui.text("foot slide within plants (clean-up)")  # first: what an edit did, then the coordinates
    _slide_table(imgui, view.step.info.get("footskate") if view.step is not None else None, *slides_shown(e),
                 above=_held_above(e, view.index))
    _control_table(imgui, app, e, view)


def _control_table(imgui, app, e, view) -> None:
    cps = np.asarray(view.curve.ctrl) * app.world_scale(e)
    if imgui.begin_table("##cps", 3, imgui.TableFlags_.borders | imgui.TableFlags_.scroll_y,
                         imgui.ImVec2(0, min(160.0, 24.0 + 20.0 * len(cps)))):
        imgui.table_setup_column("#")
        imgui.table_setup_column("x (m)")
        imgui.table_setup_column("z (m)")
        imgui.table_headers_row()
        for i, (x, z) in enumerate(cps):
            imgui.table_next_row()
            imgui.table_next_column(); imgui.text(str(i))
            imgui.table_next_column(); imgui.text(f"{x:.3f}")
            imgui.table_next_column(); imgui.text(f"{z:.3f}")
        imgui.end_table()
    off = e.display.get("offset", (0.0, 0.0, 0.0))
    if abs(off[0]) > 1e-9 or abs(off[2]) > 1e-9:  # (the commands' coordinates; the scene adds the offset)
        plugins.note(f"the motion's own coordinates: drawn {off[0]:+.2f} m x, {off[2]:+.2f} m z away "
                            "(its offset on the ground)")
