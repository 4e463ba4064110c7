"""Path editing in the viewer (issue 7): the root path's control points as handles on the
ground, dragged with the mouse; the footskate clean-up's result per foot.

Holds no document data; every change is a console command (undoable, echoed in the console):
  * left-drag a handle (ray-ground picking): while dragging, the edited path and a preview of
    the character (bones as lines, the current frame, footskate clean-up included) follow the
    mouse; on release ``move_control_point MOTION INDEX X Z`` commits the drag (one undo step);
  * shift-click near the path adds a control point there (``add_control_point MOTION FRAME``);
  * alt-click a handle removes it (``remove_control_point MOTION INDEX``);
  * the panel: fit (``root_path MOTION DENSITY MODE``), show/hide (``display_root_path``), reset
    (``reset_path``), footskate clean-up (``footskate_cleanup``), the automatic clean-up switch
    (``auto_footskate on|off``), the control points, and each foot's slide before/after.

Coordinates: the commands take metres on the ground without the display offset (file units x
``metres_per_unit``); the scene is in metres with the motion's display offset added.
"""
from __future__ import annotations

import shlex

import numpy as np

from ..console import cmd_path
from ..store import FOOT_PARTS
from . import plugins

TITLE = "Path editing"
PICK_PX = 14.0
HANDLE = (1.0, 0.85, 0.2, 1.0)
HANDLE_ACTIVE = (1.0, 0.3, 0.2, 1.0)
CURVE = (0.95, 0.75, 0.25, 0.95)
PREVIEW = (0.3, 1.0, 0.6, 1.0)
MODES = list(cmd_path.pathm.MODES)
TURNS = list(cmd_path.pathm.TURNS)

# UI-only state: the drag in progress (with its preview), the fit options, caches by object
_ui: dict = {"drag": None, "density": cmd_path.pathm.DEFAULT_PER_SECOND, "mode": 0, "turn": 0, "fixed": {}, "arrays": {}}


# ------------------------------------------------------------------ pure helpers
def path_state(entry):
    return cmd_path.current_state(entry)


def shown(entry) -> bool:
    return bool(path_state(entry)) and entry.display.get("show_path", False) and entry.display.get("visible", True)


def handles_world(app, entry, curve=None) -> np.ndarray:
    """(n, 3) world positions (metres, display offset added) of the control points."""
    st = path_state(entry)
    c = st["curve"] if curve is None else curve
    k, off = app.world_scale(entry), app.world_offset(entry)
    xz = np.asarray(c.ctrl) * k
    return np.stack([xz[:, 0] + off[0], np.full(len(xz), 0.01), xz[:, 1] + off[2]], axis=1)


def curve_world(app, entry, curve=None, samples_per_span: int = 12) -> np.ndarray:
    st = path_state(entry)
    c = st["curve"] if curve is None else curve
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
    st = path_state(entry)
    c = st["curve"]
    u = np.linspace(0.0, c.u_max, max(200, 4 * int(c.u_max)))
    k, off = app.world_scale(entry), app.world_offset(entry)
    pts = c(u) * k + np.array([off[0], off[2]])
    d = np.hypot(pts[:, 0] - ground_xz[0], pts[:, 1] - ground_xz[1])
    i = int(np.argmin(d))
    return float(u[i]) if d[i] <= max_m else None


def _fixed_base(st):
    """The base with its capture glitches repaired (cached per base object, UI-side)."""
    base = st["base"]
    cache = _ui["fixed"]
    hit = cache.get(id(base))
    if hit is None or hit[0] is not base:
        fixed = st.get("base_fixed")
        if fixed is None:
            fixed = cmd_path.repair_glitches(base, st["plants"])[0]
        cache.clear()
        cache[id(base)] = hit = (base, fixed)
    return hit[1]


def preview_motion(app, entry, curve):
    """The motion the drag would give (path rebuild + clean-up when it is on)."""
    st = path_state(entry)
    auto = app.store.settings.get("auto_footskate", True)
    motion, info, _, _ = cmd_path.edited_motion(st, curve, auto, _fixed_base(st) if auto else None)
    return motion, info


def skeleton_segments(app, entry, motion, frame: int) -> np.ndarray:
    """(2 (J-1), 3) bone segments of ``motion`` at ``frame`` in world metres (for the preview)."""
    fk = motion.fk()
    f = int(min(max(frame, 0), motion.n_frames - 1))
    k, off = app.world_scale(entry), app.world_offset(entry)
    seg = np.empty((motion.skeleton.n_joints - 1, 2, 3))
    seg[:, 0] = fk.starts[f, 1:] * k + off
    seg[:, 1] = fk.positions[f, 1:] * k + off
    return seg.reshape(-1, 3)


def move_line(name: str, index: int, x: float, z: float) -> str:
    return f"move_control_point {shlex.quote(name)} {index} {x:.4f} {z:.4f}"


# ------------------------------------------------------------------ 3D overlay
def _cached(key, make):
    arr = _ui["arrays"].get(key)
    if arr is None:
        if len(_ui["arrays"]) > 64:
            _ui["arrays"].clear()
        arr = _ui["arrays"][key] = np.ascontiguousarray(make(), dtype=np.float32)
    return arr


@plugins.overlay
def path_overlay(app) -> list[dict]:
    out = []
    drag = _ui["drag"]
    for name, e in app.store.motions.items():
        if not shown(e):
            continue
        st = path_state(e)
        off = tuple(app.world_offset(e))
        dragging = drag is not None and drag["name"] == name and drag.get("curve") is not None
        curve = drag["curve"] if dragging else st["curve"]
        key = (id(curve), off)
        poly = _cached(("curve",) + key, lambda: curve_world(app, e, curve))
        hp = _cached(("handles",) + key, lambda: handles_world(app, e, curve))
        out.append({"kind": "lines", "points": poly, "color": CURVE, "width": 3.0, "depth": False})
        out.append({"kind": "lines", "points": hp, "color": (1.0, 1.0, 1.0, 0.35), "width": 1.0, "depth": False})
        out.append({"kind": "points", "points": hp, "color": HANDLE, "size": 12.0, "depth": False})
        if dragging:
            i = drag["index"]
            out.append({"kind": "points", "points": hp[i:i + 1], "color": HANDLE_ACTIVE, "size": 16.0,
                        "depth": False})
            pm = drag.get("motion")
            if pm is not None:
                seg = skeleton_segments(app, e, pm, app.frame_of(name))
                out.append({"kind": "segments", "points": seg.astype(np.float32), "color": PREVIEW, "width": 3.0,
                            "depth": False})
    return out


# ------------------------------------------------------------------ mouse tool
@plugins.scene_tool
def path_tool(app, ev) -> bool:
    drag = _ui["drag"]
    if ev.kind == "press" and ev.button == 0 and not ev.ctrl:
        hit = pick_handle(app, *ev.pos)
        if hit is not None and ev.alt:
            name, i = hit
            app.run(f"remove_control_point {shlex.quote(name)} {i}")
            return True
        if hit is not None:
            _ui["drag"] = {"name": hit[0], "index": hit[1], "curve": None, "motion": None, "xz": None}
            return True
        if ev.shift and ev.ground_point is not None:
            for name, e in app.store.motions.items():
                if shown(e):
                    u = nearest_frame_on_path(app, e, ev.ground_point)
                    if u is not None:
                        app.run(f"add_control_point {shlex.quote(name)} {u:.2f}")
                        return True
        return False
    if drag is None:
        return False
    e = app.store.motions.get(drag["name"])
    if e is None or not path_state(e):
        _ui["drag"] = None
        return False
    if ev.kind == "drag" and ev.ground_point is not None:
        x, z = (round(v, 4) for v in ground_to_command(app, e, ev.ground_point))  # as the command gets them
        st = path_state(e)
        k = app.world_scale(e)
        curve = st["curve"].moved(drag["index"], np.array([x, z]) / k)
        drag.update(curve=curve, xz=(x, z))
        try:
            drag["motion"], drag["info"] = preview_motion(app, e, curve)
        except Exception as exc:  # noqa: BLE001 - a preview failure must not stop the drag
            drag["motion"], drag["info"] = None, {"error": str(exc)}
        return True
    if ev.kind == "release":
        _ui["drag"] = None
        if drag.get("xz") is not None:
            app.run(move_line(drag["name"], drag["index"], *drag["xz"]))
        return True
    return True


# ------------------------------------------------------------------ the panel
def _slide_table(imgui, report) -> None:
    if not report or not isinstance(report, dict) or "slides" not in report:
        imgui.text_disabled("no clean-up yet")
        return
    sl = report["slides"]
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
            imgui.table_next_column(); imgui.text(f"{v.get('after_mm', 0.0):.2f}" if "after_mm" in v else "-")
        imgui.end_table()
    imgui.text_disabled(f"root moved at most {100 * report.get('root_offset_max_m', 0.0):.1f} cm")


def sync_choices(name: str, st, stored=None) -> None:
    """The fit options shown follow the motion's path whenever that path changes (another
    motion selected, ``root_path`` from the console, undo): the user's own choice stands
    until then, and is what "fit path" uses."""
    # the stored state object itself (a stale one is rebased anew each frame); held, so its
    # id cannot be reused by a later state
    if _ui.get("synced") is not None and _ui["synced"][0] == name and _ui["synced"][1] is stored:
        return
    _ui["synced"] = (name, stored)
    if st:
        _ui["density"] = float(st.get("per_second", _ui["density"]))
        if st.get("mode") in MODES:
            _ui["mode"] = MODES.index(st["mode"])
        if st.get("turn") in TURNS:
            _ui["turn"] = TURNS.index(st["turn"])


@plugins.panel(TITLE, menu="Edit", default_open=False)
def draw(app) -> None:
    from imgui_bundle import imgui
    e = app.selected_entry()
    if e is None:
        imgui.text_disabled("no motion selected")
        return
    name = e.name
    q = shlex.quote(name)
    st = path_state(e)
    sync_choices(name, st, e.state.get(cmd_path.KEY))
    imgui.set_next_item_width(120)
    _, _ui["density"] = imgui.slider_float("points / s", float(_ui["density"]), 0.5, 6.0, "%.1f")
    imgui.same_line()
    imgui.set_next_item_width(110)
    _, _ui["mode"] = imgui.combo("keep", _ui["mode"], MODES)
    imgui.set_next_item_width(90)
    _, _ui["turn"] = imgui.combo("turn", _ui["turn"], TURNS)
    if imgui.is_item_hovered():
        imgui.set_tooltip("follow: the root turns with the path; carry: carried along it without turning "
                          "(a dance); auto: follow when the root faces along its path")
    imgui.same_line()
    if imgui.button("fit path"):
        app.run(f"root_path {q} {_ui['density']:.2f} {MODES[_ui['mode']]} {TURNS[_ui['turn']]}")
        if not e.display.get("show_path"):
            app.run(f"display_root_path {q}")
    if st:
        imgui.same_line()
        if imgui.button("hide path" if e.display.get("show_path") else "show path"):
            app.run(f"display_root_path {q}")
        imgui.same_line()
        if imgui.button("reset path"):
            app.run(f"reset_path {q}")
    if imgui.button("footskate clean-up"):
        app.run(f"footskate_cleanup {q}")
    imgui.same_line()
    auto = bool(app.store.settings.get("auto_footskate", True))
    changed, val = imgui.checkbox("clean up after each edit", auto)
    if changed:
        app.run(f"auto_footskate {'on' if val else 'off'}")
    imgui.separator()
    if not st:
        imgui.text_disabled("no path yet: 'fit path' (root_path)")
        return
    drag = _ui["drag"]
    if drag is not None and drag["name"] == name and drag.get("info"):
        inf = drag["info"]
        imgui.text_colored(imgui.ImVec4(0.4, 1.0, 0.6, 1.0),
                           f"dragging point {drag['index']}: path {inf.get('length0_m', 0):.2f} m -> "
                           f"{inf.get('length1_m', 0):.2f} m" if "error" not in inf else inf["error"])
    imgui.text_wrapped(f"{st['curve'].n_ctrl} control points ({st['mode']} mode, turn {st.get('turn', 'auto')}: "
                       f"{cmd_path.turn_weight_of(st):.0%}) - drag a handle; shift-click the path "
                       "to add one, alt-click a handle to remove it")
    cps = np.asarray(st["curve"].ctrl) * app.world_scale(e)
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
    imgui.text("foot slide within plants (clean-up)")
    _slide_table(imgui, st.get("report"))
