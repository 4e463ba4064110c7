"""The foot-plant track: four lanes (left heel, left toe, right heel, right toe) of the
selected motion's plant intervals, with a tick at each gait event (strikes from the lane's
top, offs from its bottom), the pivot on the toe tip (after ball off) as a pale lower half of
the toe lane, where a lane is in contact but not held (the forefoot sliding on the floor,
``*_drag``; the heel skidding as it lands, ``*_skid``) a dark striped lower half, and a red
bar where the knee method disagrees with an event by more than ``gait.DISAGREE_S``
(``footplants``' "events" and "disagreements"), and a marker under each planted foot in the
3D view.
(The DOF curve windows shade the plant intervals themselves: app/ui_curves.py.)

Holds no document data.  Every change is a console command, so it is undoable and shows in
the console: dragging an interval's edge previews it and, on release, runs
``set_footplants MOTION PART s1 e1 ...`` with the lane's new list (one undo step); a
double-click on an empty stretch of a lane adds an interval there, a right-click on an
interval offers to delete it; "re-detect" runs ``detect_footplants MOTION METHOD`` and
"clear overrides" runs ``clear_strikes MOTION``.  A click on a lane (not on an edge) moves
the clock to that frame.  The editing rules are plain functions (``move_edge``,
``add_interval``, ``delete_interval``, ``lane_argv``), tested without a window.
"""
from __future__ import annotations

import numpy as np

from ..analysis import footplants as fpm
from ..analysis import gait
from ..console import cmd_footplants as cfp
from ..core.bodyparts import FOOT_PARTS, UNHELD_OF
from ..core.cache import memo
from ..store import evaluate as ev
from . import plugins

TITLE = "Foot plants"
LANE_H = 18.0      # px: a lane's height at least (more where the panel has room, up to LANE_MAX_H)
LANE_MAX_H = 34.0
BELOW_LINES = 6    # text lines under the lanes before they were first drawn (then: their height as drawn)
LABEL_W = 78.0
EDGE_PX = 5.0
USER_TINT = (1.0, 0.9, 0.3)  # lanes the user has overridden get a yellow outline
TICK = (1.0, 1.0, 1.0)       # gait-event ticks: strikes from the lane's top, offs from its bottom
DISAGREE = (1.0, 0.25, 0.25)  # where the knee method disagrees (> gait.DISAGREE_S): a red bar over the lane
PIVOT = (0.80, 0.86, 0.95)  # the pivot on the toe tip (after ball off): the toe lane's lower half
DRAG = (0.30, 0.30, 0.34)   # a drag (the forefoot slides on the floor, or the heel skids as it lands; not held): the lane's lower half
LET_GO = (1.0, 0.75, 0.3)  # a plant the clean-up let go (it slides too far to pin...): dimmed, outlined amber
LEGEND = ("ticks: strikes from the top, offs from the bottom  |  lower half: pale, the pivot on the toe tip; "
          f"striped, sliding (not held)  |  amber outline: let go by the clean-up  |  "
          f"red bar: the knee method disagrees by > {gait.DISAGREE_S:.2f} s")
MIN_RUN_PX = 10.0  # a drag or skid is drawn at least this wide (its stripes must show)
KNEE_MISFIT = "the knee method's rule does not fit this take"  # (the whole note in its tooltip)
MARKER = (1.0, 1.0, 1.0)  # the 3D markers: white, never a character's colour (store.PALETTE)
METHOD_NAMES = list(fpm.METHODS)

# UI-only state: the drag in progress, the chosen method, the zoom (no document data)
_ui: dict = {"drag": None, "method": 2, "zoom": 1.0, "geometry": {}, "pending_delete": None, "synced": None,
             "view": None}


# ------------------------------------------------------------------ editing rules (pure)
def _norm(ivs) -> list[list[int]]:
    return sorted([int(s), int(e)] for s, e in ivs)


def hit_test(ivs, frame: float, tol: float):
    """(index, "start" | "end" | "body") of the interval edge/body at ``frame`` (edges win
    within ``tol`` frames), or None."""
    best = None
    for i, (s, e) in enumerate(ivs):
        for which, f in (("start", s - 0.5), ("end", e + 0.5)):
            d = abs(frame - f)
            if d <= tol and (best is None or d < best[0]):
                best = (d, i, which)
    if best is not None:
        return best[1], best[2]
    for i, (s, e) in enumerate(ivs):
        if s - 0.5 <= frame <= e + 0.5:
            return i, "body"
    return None


def move_edge(ivs, index: int, which: str, frame: int, n_frames: int) -> list[list[int]]:
    """The lane with interval ``index``'s start or end moved to ``frame``, clamped so that it
    stays at least one frame long and does not touch its neighbours."""
    ivs = _norm(ivs)
    s, e = ivs[index]
    lo = ivs[index - 1][1] + 2 if index > 0 else 0
    hi = ivs[index + 1][0] - 2 if index + 1 < len(ivs) else n_frames - 1
    f = int(round(frame))
    if which == "start":
        s = max(lo, min(f, e))
    else:
        e = min(hi, max(f, s))
    ivs[index] = [s, e]
    return ivs


DRAG_PX = 3.0  # an edge moves once the mouse has moved this far since the press (else a click)


def edge_moved(x0: float, x: float) -> bool:
    """Whether a press on an edge has become a drag: the mouse moved ``DRAG_PX`` or more."""
    return abs(x - x0) >= DRAG_PX


def in_interval(ivs, frame: float) -> bool:
    """Whether ``frame`` lies inside one of the intervals (their edges' grab zones are not)."""
    return any(s - 0.5 <= frame <= e + 0.5 for s, e in ivs)


def add_interval(ivs, frame: int, n_frames: int, half: int = 10):
    """The lane with a new interval around ``frame`` (``half`` frames each side), shrunk to
    fit between the neighbours; None when ``frame`` is inside or next to an interval."""
    ivs = _norm(ivs)
    f = int(frame)
    if not 0 <= f < n_frames:
        return None
    lo, hi = 0, n_frames - 1
    for s, e in ivs:
        if s - 1 <= f <= e + 1:
            return None
        if e < f:
            lo = max(lo, e + 2)
        if s > f:
            hi = min(hi, s - 2)
    s, e = max(lo, f - half), min(hi, f + half)
    if s > e:
        return None
    return _norm(ivs + [[s, e]])


def delete_interval(ivs, index: int) -> list[list[int]]:
    ivs = _norm(ivs)
    del ivs[index]
    return ivs


def lane_argv(name: str, part: str, ivs) -> list:
    """The console command that sets a lane: ``set_footplants NAME PART s1 e1 ...`` (an empty
    list sets the lane empty)."""
    return ["set_footplants", name, part] + [str(f) for iv in _norm(ivs) for f in iv]


def commit(app, name: str, part: str, ivs) -> dict:
    """Run the command that sets ``part`` of motion ``name`` to ``ivs`` (one undo step)."""
    return app.run(lane_argv(name, part, ivs))


# ------------------------------------------------------------------ event ticks (pure)
LANE_EVENTS = {"heel": ("heel_strike", "heel_off"), "toe": ("toe_strike", "toe_off")}


def lane_ticks(result: dict, part: str) -> list[tuple[int, str]]:
    """(frame, event) ticks of a lane from ``footplants``' events: a heel lane shows its
    steps' heel strikes and heel offs, a toe lane their toe strikes and toe offs."""
    side, what = part.split("_")
    return sorted((int(st[k]), k) for st in result.get("events", {}).get(side, [])
                  for k in LANE_EVENTS[what] if st.get(k) is not None)


def lane_marks(result: dict, part: str) -> list[tuple[int, int]]:
    """(first, last) frames of a lane's disagreement bars: from the event to the knee
    method's frame for it (one frame where either is missing)."""
    side, what = part.split("_")
    out = []
    for d in result.get("disagreements", []):
        if d["side"] == side and d["event"] in LANE_EVENTS[what]:
            fr = [f for f in (d["frame"], d["knee"]) if f is not None]
            out.append((min(fr), max(fr)))
    return sorted(out)


def _draw_events(imgui, dl, result, part, box, frames) -> None:
    """Ticks of the lane's events and bars where the knee method disagrees."""
    x0, y0, x1, y1 = box
    f0, f1 = frames
    tick, bad = imgui.get_color_u32(imgui.ImVec4(*TICK, .95)), imgui.get_color_u32(imgui.ImVec4(*DISAGREE, .95))
    for f, k in lane_ticks(result, part):
        if f0 - 1 <= f <= f1 + 1:
            x = frame_to_x(f)
            top, bottom = (y0, y0 + 0.6 * (y1 - y0)) if k.endswith("strike") else (y1 - 0.6 * (y1 - y0), y1)
            dl.add_line(imgui.ImVec2(x, top), imgui.ImVec2(x, bottom), tick, 1.5)
    for a, b in lane_marks(result, part):
        if b >= f0 - 1 and a <= f1 + 1:
            xa, xb = max(x0, frame_to_x(a - 0.5)), min(x1, frame_to_x(b + 0.5))
            dl.add_rect_filled(imgui.ImVec2(xa, y0), imgui.ImVec2(max(xb, xa + 2.0), y0 + 3.0), bad)


# ------------------------------------------------------------------ helpers
def foot_points_at(motion, frame: int) -> dict:
    """{part: (3,)}: the foot points (file units) of one frame of a Motion: read from the whole
    take's, kept beside it, once its forward kinematics exists (a motion played); else of that
    frame alone (a drag makes a new motion at every step, and the whole take's would cost its
    forward kinematics each time)."""
    try:
        if motion.fk_cached:
            pts = memo(motion, "panel_foot_at", lambda: fpm.foot_points(motion, tips=True))
            return {p: x[frame] for p, x in pts.items()}
        pts = fpm.foot_points(motion.with_channels(motion.channels[frame:frame + 1]), tips=True)
    except fpm.FootplantError:
        return {}
    return {p: x[0] for p, x in pts.items()}


def foot_points_of(motion) -> dict:
    """Foot points (file units) of a Motion, cached beside it."""
    def compute():
        try:
            sig = fpm.signals(motion)
        except fpm.FootplantError:
            return {}
        return {"points": sig.points, "levels": sig.levels, "slope": sig.slope}
    return memo(motion, "panel_foot_points", compute)


def planted_at(fp: dict, frame: int) -> list[str]:
    """The lanes holding a point at ``frame`` (a drag holds none: ``fpm.holds``)."""
    return _held_at(fpm.holds(fp), frame)


def _held_at(held: dict, frame: int) -> list[str]:
    """The lanes of ``held`` (``fpm.holds``' form) holding a point at ``frame``."""
    return [p for p in FOOT_PARTS if any(s <= frame <= e for s, e in held[p])]


def marker_point(contact: dict, part: str, frame: int) -> str:
    """The foot point a planted lane's marker sits under at ``frame``: the heel for a heel
    lane; for a toe lane the ball, or the toe tip while the foot pivots on it (``contact``:
    ``store.evaluate.contact``)."""
    side, what = part.split("_")
    if what == "toe" and any(s <= frame <= e and pt == "tip" for s, e, pt in contact.get(side, [])):
        return f"{side}_tip"
    return part


def lane_runs(result: dict, part: str, point: str = "tip") -> list[tuple[int, int]]:
    """(first, last) frames of a lane's runs of one contact point: "tip", the pivot on the toe
    tip (a toe lane's, ``result["contact"]``), or "drag", the lane in contact but not held --
    a toe lane's ``*_drag`` (the forefoot sliding), a heel lane's ``*_skid`` (the heel
    skidding as it lands)."""
    side, what = part.split("_")
    if point == "drag":
        return [(s, e) for s, e in result.get(UNHELD_OF[part]) or []]
    if what != "toe":
        return []
    return [(s, e) for s, e, pt in result.get("contact", {}).get(side, []) if pt == point]


def view_start(prev, cur: float, span: float, n: int) -> float:
    """The first frame the lanes show: ``prev`` (the last one shown) while the clock stays in
    view, else the clock centred -- the view pages along with the clock rather than scrolling
    under the mouse (a click that moves the clock must not move the frame the next click of a
    double-click lands on)."""
    hi = max(0.0, n - span)
    if prev is not None and prev <= cur <= prev + span - 1:
        return min(max(0.0, prev), hi)
    return min(max(0.0, cur - span / 2), hi)


def _stripes(imgui, dl, a: float, b: float, top: float, bottom: float, step: float = 5.0) -> None:
    """Diagonal light stripes over [a, b] x [top, bottom] (a drag's lower half), clipped to it."""
    h = bottom - top
    col = imgui.get_color_u32(imgui.ImVec4(0.85, 0.85, 0.9, 0.8))
    dl.push_clip_rect(imgui.ImVec2(a, top), imgui.ImVec2(b, bottom), True)
    x = a - h
    while x < b:
        dl.add_line(imgui.ImVec2(x, bottom), imgui.ImVec2(x + h, top), col, 1.0)
        x += step
    dl.pop_clip_rect()


def _ring(center, radius, n=20):
    a = np.linspace(0, 2 * np.pi, n + 1)
    return np.stack([center[0] + radius * np.cos(a), np.full(n + 1, center[1]),
                     center[2] + radius * np.sin(a)], axis=1).astype(np.float32)


# ------------------------------------------------------------------ 3D overlay
@plugins.overlay
def plant_markers(app) -> list[dict]:
    """A ring on the ground under every planted heel/toe of the visible motions, now (a
    planted toe's under the toe tip while the foot pivots on it)."""
    out = []
    for name, e in app.store.motions.items():
        if not e.display.get("visible", True):
            continue
        f = app.frame_of(name)
        parts = _held_at(ev.held_plants(e), f)  # (cached holds: no interval work per frame)
        if not parts:
            continue
        # the floor read on the source (an edit moves the feet, not the floor), the feet on this
        # frame alone (a drag makes a new motion at every step)
        info, now = foot_points_of(e.original), foot_points_at(e.motion, f)
        if not info or not now:
            continue
        k, off = app.world_scale(e), app.world_offset(e)
        b, c = info["slope"]
        contact = ev.contact(e)
        for p in parts:
            x = now[marker_point(contact, p, f)]  # the tip's level is the ball's
            ground_y = info["levels"][p] + b * x[0] + c * x[2]
            w = np.array([x[0], ground_y, x[2]]) * k + off + np.array([0.0, 0.003, 0.0])
            out.append({"kind": "lines", "points": _ring(w, 0.07 if p.endswith("heel") else 0.055),
                        "color": (*MARKER, 1.0), "width": 2.5, "depth": False})
            out.append({"kind": "points", "points": w.astype(np.float32).reshape(1, 3), "color": (*MARKER, 1.0),
                        "size": 9.0, "depth": False})
    return out


# ------------------------------------------------------------------ the panel
def plant_source(entry) -> str:
    """Where the plants shown come from, in words: detected (and how), inherited from what the
    motion was made from, or set by the user, lane by lane."""
    n = entry.plants
    how = cfp.plants_source(entry)
    user = [p.replace("_", " ") for p in FOOT_PARTS if p in dict(n.overrides)]
    if len(user) == len(FOOT_PARTS):
        return "user (every lane)"
    return how + (f"; user: {', '.join(user)}" if user else "")


def _header(imgui, app, e) -> None:
    """Re-detect with a method (the box shows the motion's method), clear, zoom, and where
    the plants come from."""
    if _ui["synced"] != (e.name, e.plants.method) and e.plants.method in METHOD_NAMES:
        _ui["synced"] = (e.name, e.plants.method)
        _ui["method"] = METHOD_NAMES.index(e.plants.method)
    if imgui.button("re-detect"):
        app.run(detect_argv(e, METHOD_NAMES[_ui["method"]], dict(e.plants.params)))
    plugins.same_line_if_fits(100, "method")
    imgui.set_next_item_width(100)
    _, _ui["method"] = imgui.combo("method", _ui["method"], METHOD_NAMES)
    plugins.same_line_if_fits(button="clear overrides")
    if imgui.button("clear overrides") and e.plants.overrides:
        app.run(["clear_strikes", e.name])
    plugins.same_line_if_fits(120, "zoom")
    imgui.set_next_item_width(120)
    _, _ui["zoom"] = imgui.slider_float("zoom", float(_ui["zoom"]), 1.0, 20.0, "%.1fx",
                                        imgui.SliderFlags_.logarithmic)
    imgui.text_wrapped(f"{e.name}: plants {plant_source(e)}")
    det = ev.detection(e) if e.plants.inherited is None else None
    if det and det["error"]:
        imgui.text_colored(imgui.ImVec4(1, .5, .3, 1), f"foot-plant detection failed: {det['error']}")
    if e.plants.inherited is None and imgui.tree_node("thresholds##fp"):
        _thresholds(imgui, app, e)
        imgui.tree_pop()


def detect_argv(e, method: str, thresholds: dict) -> list:
    """The ``detect_footplants`` command of a method and the thresholds set (by name)."""
    return ["detect_footplants", e.name, method, *[w for k, v in thresholds.items() for w in (k, repr(v))]]


def _thresholds(imgui, app, e) -> None:
    """The detector's thresholds (the thesis tunes them per take): one field each, at the
    motion's value; a value typed detects again with it (one undo step), "defaults" with none."""
    now = dict(e.plants.params)
    for i, k in enumerate(fpm.TUNABLE):
        v = now.get(k, getattr(fpm.DEFAULT_PARAMS, k))
        if i % 2:  # two a row where the column is wide enough
            plugins.same_line_if_fits(80, k)
        imgui.set_next_item_width(80)
        if k == "window":
            _, new = imgui.input_int(f"{k}##fp", int(v), 0, 0)
        else:
            _, new = imgui.input_float(f"{k}##fp", float(v), 0.0, 0.0, "%.4g")
        imgui.set_item_tooltip(fpm.TUNABLE_HELP[k])
        new = new if k == "window" else float(f"{new:.6g}")  # (the field's float32 digits)
        if imgui.is_item_deactivated_after_edit() and new != v:
            app.run(detect_argv(e, e.plants.method, {**now, k: new}))
    if now and imgui.button("defaults##fp"):
        app.run(detect_argv(e, e.plants.method, {}))





def lane_geometry() -> dict:
    """{part: (x0, y0, x1, y1)} of the lanes drawn last, and "frames": (first, last) shown,
    in screen pixels (for tests and tools)."""
    return dict(_ui["geometry"])


def frame_to_x(frame: float) -> float:
    g = _ui["geometry"]
    (f0, f1), (x0, x1) = g["frames"], g["x"]
    return x0 + (frame - f0 + 0.5) / max(1e-9, f1 - f0 + 1) * (x1 - x0)


def _x_to_frame(x: float) -> float:
    g = _ui["geometry"]
    (f0, f1), (x0, x1) = g["frames"], g["x"]
    return f0 - 0.5 + (x - x0) / max(1e-9, x1 - x0) * (f1 - f0 + 1)


def lane_height(avail_y: float, below_h: float) -> float:
    """A lane's height: the panel's room under the header shared by the four lanes, after
    the text under them (``below_h`` px), between LANE_H (short plants stay grabbable) and
    LANE_MAX_H."""
    return float(min(LANE_MAX_H, max(LANE_H, (avail_y - below_h) / 4 - 3)))


def _draw_let_go(imgui, dl, gone, box, frames) -> list:
    """The plants a clean-up let go, over the lane: dimmed, outlined in amber; returns those shown."""
    (x0, y0, x1, y1), (f0, f1) = box, frames
    shown = [g for g in gone if g[1] >= f0 - 1 and g[0] <= f1 + 1]
    for a, b, _ in shown:
        xa, xb = max(x0, frame_to_x(a - 0.5)), min(x1, frame_to_x(b + 0.5))
        dl.add_rect_filled(imgui.ImVec2(xa, y0 + 2), imgui.ImVec2(xb, y1 - 2),
                           imgui.get_color_u32(imgui.ImVec4(0.1, 0.1, 0.1, 0.55)), 2.0)
        dl.add_rect(imgui.ImVec2(xa, y0 + 1), imgui.ImVec2(xb, y1 - 1),
                    imgui.get_color_u32(imgui.ImVec4(*LET_GO, 1.0)), 2.0, 2.0)
    return shown


def _lane_input(imgui, app, e, part: str, ivs, box, frames, tol: float, hover_let_go) -> None:
    """A lane's mouse: its tooltips (a plant let go), the wheel's zoom, an edge's drag (one
    ``set_footplants`` on release), a click's scrub, a double-click's new plant, a
    right-click's delete menu."""
    io, drag = imgui.get_io(), _ui["drag"]
    (x0, y0, x1, lh), (f0, f1) = box, frames
    name, n = e.name, e.motion.n_frames
    # the lane's interaction surface
    imgui.set_cursor_screen_pos(imgui.ImVec2(x0, y0))
    imgui.invisible_button(f"##lane_{part}", imgui.ImVec2(max(1.0, x1 - x0), lh))
    hovered, active = imgui.is_item_hovered(), imgui.is_item_active()
    if hovered and drag is None:
        why = [f"{a}-{b}: {w}" for a, b, w in hover_let_go if a - 0.5 <= _x_to_frame(io.mouse_pos.x) <= b + 0.5]
        if why:
            imgui.set_tooltip("let go by the clean-up, not held: " + "; ".join(why))
    if hovered and io.mouse_wheel != 0.0:  # the wheel over the lanes zooms
        _ui["zoom"] = float(min(20.0, max(1.0, _ui["zoom"] * 1.25 ** io.mouse_wheel)))
    fr = _x_to_frame(io.mouse_pos.x)
    hit = hit_test(ivs, fr, tol) if hovered else None
    if hovered and hit and hit[1] in ("start", "end"):
        imgui.set_mouse_cursor(imgui.MouseCursor_.resize_ew)
    if imgui.is_item_activated():
        if hit and hit[1] in ("start", "end"):  # an edge, grabbed: moved only once the mouse moves
            _ui["drag"] = {"part": part, "index": hit[0], "which": hit[1], "orig": ivs, "preview": ivs,
                           "x": io.mouse_pos.x, "moved": False}
        elif not (hit and hit[1] == "body"):
            app.scrub_to(name, int(min(n - 1, max(0, round(fr)))))
    if active and _ui["drag"] is not None and _ui["drag"]["part"] == part:
        d = _ui["drag"]  # (the edge stays within the frames shown: what is drawn is what is set)
        d["moved"] = d["moved"] or edge_moved(d["x"], io.mouse_pos.x)
        if d["moved"]:
            d["preview"] = move_edge(d["orig"], d["index"], d["which"], int(round(min(max(fr, f0), f1))), n)
            imgui.set_tooltip(f"{part} {d['preview'][d['index']][0]}-{d['preview'][d['index']][1]}")
    if imgui.is_item_deactivated() and _ui["drag"] is not None and _ui["drag"]["part"] == part:
        d, _ui["drag"] = _ui["drag"], None
        if d["moved"] and d["preview"] != d["orig"]:
            commit(app, name, part, d["preview"])
        elif not d["moved"]:  # a click by an edge (the grab zone is a few frames wide): the clock
            app.scrub_to(name, int(min(n - 1, max(0, round(fr)))))
    if hovered and imgui.is_mouse_double_clicked(0):
        if not in_interval(ivs, fr):  # (also by an edge, outside the interval)
            new = add_interval(ivs, int(round(fr)), n, half=max(3, int(round(0.08 * e.motion.fps))))
            if new is not None:
                commit(app, name, part, new)
    if hovered and imgui.is_mouse_clicked(1) and hit is not None:
        _ui["pending_delete"] = (name, part, hit[0], ivs)
        imgui.open_popup("##fp_interval_menu")


@plugins.panel(TITLE, menu="Analysis", default_open=True, dock="PlantsSpace")
def draw(app) -> None:
    from imgui_bundle import imgui
    e = app.selected_entry()
    if e is None:
        plugins.note("no motion selected")
        return
    name, n = e.name, e.motion.n_frames
    fp = e.effective_footplants()
    result = cfp.result_of(e)  # the events and the knee method's disagreements (cached beneath)
    _header(imgui, app, e)
    # ---- frames shown
    cur = app.frame_of(name)
    span = max(10.0, n / max(1.0, float(_ui["zoom"])))
    prev = _ui["view"]
    f0 = view_start(prev[2] if prev is not None and prev[:2] == (name, span) else None, cur, span, n)
    _ui["view"] = (name, span, f0)
    f1 = min(n - 1.0, f0 + span - 1)
    origin = imgui.get_cursor_screen_pos()
    avail = imgui.get_content_region_avail()
    x0, x1 = origin.x + LABEL_W, origin.x + max(LABEL_W + 50.0, avail.x)
    below = _ui.get("below_h") or BELOW_LINES * imgui.get_text_line_height_with_spacing()
    lh = lane_height(avail.y, below)
    _ui["geometry"] = {"frames": (f0, f1), "x": (x0, x1)}
    dl = imgui.get_window_draw_list()
    tol = EDGE_PX / max(1e-9, (x1 - x0) / (f1 - f0 + 1))
    io = imgui.get_io()
    drag = _ui["drag"]
    let_go = ev.let_go_plants(e)
    _ui["let_go"] = let_go  # (what the lanes mark: for tests and tools)
    for li, part in enumerate(FOOT_PARTS):
        y0 = origin.y + li * (lh + 3)
        y1 = y0 + lh
        _ui["geometry"][part] = (x0, y0, x1, y1)
        dl.add_text(imgui.ImVec2(origin.x, y0 + max(1.0, (lh - imgui.get_text_line_height()) / 2)),
                    imgui.get_color_u32(imgui.ImVec4(.85, .85, .85, 1)),
                    part.replace("_", " "))
        dl.add_rect_filled(imgui.ImVec2(x0, y0), imgui.ImVec2(x1, y1),
                           imgui.get_color_u32(imgui.ImVec4(.16, .16, .18, 1)))
        ivs = _norm(fp[part])
        if drag is not None and drag["part"] == part and drag.get("preview") is not None:
            ivs = drag["preview"]
        col = plugins.PLANT_COLORS[part]
        for s, t in ivs:
            if t < f0 - 1 or s > f1 + 1:
                continue
            a, b = max(x0, frame_to_x(s - 0.5)), min(x1, frame_to_x(t + 0.5))
            dl.add_rect_filled(imgui.ImVec2(a, y0 + 2), imgui.ImVec2(b, y1 - 2),
                               imgui.get_color_u32(imgui.ImVec4(*col, .85)), 2.0)
        if drag is None or drag["part"] != part:  # the pivot on the toe tip, the drags: the lane's lower half
            for point, shade in (("tip", PIVOT), ("drag", DRAG)):
                for s, t in lane_runs(result, part, point):
                    if t >= f0 - 1 and s <= f1 + 1:
                        a, b = max(x0, frame_to_x(s - 0.5)), min(x1, frame_to_x(t + 0.5))
                        if point == "drag" and b - a < MIN_RUN_PX:  # (a skid of two frames: ~7 px at 1x)
                            b = min(x1, a + MIN_RUN_PX)
                        dl.add_rect_filled(imgui.ImVec2(a, y0 + lh / 2), imgui.ImVec2(b, y1 - 2),
                                           imgui.get_color_u32(imgui.ImVec4(*shade, .9)), 2.0)
                        if point == "drag":  # striped: a state of its own, not a thinner plant
                            _stripes(imgui, dl, a, b, y0 + lh / 2, y1 - 2)
        hover_let_go = _draw_let_go(imgui, dl, let_go.get(part, ()), (x0, y0, x1, y1), (f0, f1))
        if part in dict(e.plants.overrides) or UNHELD_OF[part] in dict(e.plants.overrides):  # (its drags or skids too)
            dl.add_rect(imgui.ImVec2(x0, y0), imgui.ImVec2(x1, y1), imgui.get_color_u32(imgui.ImVec4(*USER_TINT, .9)))
        _draw_events(imgui, dl, result, part, (x0, y0, x1, y1), (f0, f1))
        _lane_input(imgui, app, e, part, ivs, (x0, y0, x1, lh), (f0, f1), tol, hover_let_go)
    # the clock
    xc = frame_to_x(cur)
    if x0 <= xc <= x1:
        y_top, y_bot = origin.y, origin.y + 4 * (lh + 3)
        dl.add_line(imgui.ImVec2(xc, y_top), imgui.ImVec2(xc, y_bot),
                    imgui.get_color_u32(imgui.ImVec4(1, 1, 1, .9)), 1.5)
    imgui.set_cursor_screen_pos(imgui.ImVec2(origin.x, origin.y + 4 * (lh + 3)))
    imgui.push_text_wrap_pos(0.0)  # (wrapped at the panel's edge: a narrow dock column cut them off)
    imgui.text_disabled(f"frames {int(f0)}-{int(f1)}  |  drag an edge, double-click to add, right-click to delete, "
                        "wheel to zoom")
    if result.get("knee_note"):  # its bars everywhere: say once, in a line, that its rule does not fit
        imgui.text_colored(imgui.ImVec4(1.0, 0.75, 0.3, 1.0), KNEE_MISFIT)  # (before the legend: it is news)
        if imgui.is_item_hovered():
            imgui.set_tooltip(result["knee_note"])
    imgui.text_disabled(LEGEND)
    imgui.pop_text_wrap_pos()
    _ui["below_h"] = imgui.get_cursor_screen_pos().y - (origin.y + 4 * (lh + 3))  # (it wraps: as drawn)
    if imgui.begin_popup("##fp_interval_menu"):
        pd = _ui["pending_delete"]
        if pd is not None:
            pname, ppart, idx, pivs = pd
            s, t = pivs[idx]
            if imgui.selectable(f"delete {ppart} {s}-{t}", False)[0]:
                commit(app, pname, ppart, delete_interval(pivs, idx))
                _ui["pending_delete"] = None
        imgui.end_popup()
