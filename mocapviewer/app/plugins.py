"""The viewer's extension API: feature panels, 3D overlays, scene mouse tools, curve decorations.

This module is the CONTRACT between the viewer (``mocapviewer/app/``) and the feature panels
written by other engineers in their own files ``mocapviewer/app/panel_<feature>.py``.  The app
imports every ``mocapviewer/app/panel_*.py`` module at start-up (``discover()``, pkgutil); a module
registers what it provides with the decorators below at import time.  A module that fails to
import, or a function that raises while drawing, never crashes the app: the error is shown in
the console panel (and the failing panel shows it in its window; a failing overlay, tool or
decorator is disabled after its first error until the next ``reload``).

Rules for feature code
----------------------
* The GUI holds no data.  Read ``app.store`` (the ``MotionStore``) freely; change it ONLY by
  running console commands, given as a LIST of arguments: ``app.run(["offset", name, 1.5,
  0])`` (``registry.run_argv``: every item is one argument, so a motion name with blanks or
  quotes needs no quoting; numbers are turned into text).  ``app.run`` also takes a typed
  line, ``app.run("frame 120")`` (split like the console, shell-like quoting): keep that for
  text a person typed.  It echoes the command and its result (or its error, in red) in the
  console panel and returns the dict ``{"command", "ok", "result" | "error", "text"}``.  (The
  transport clock ``app.store.transport["time"]`` is not undoable and may be set directly.)
* The clock: ``transport["time"]`` in seconds runs over the timeline (``store.duration()``,
  the longest visible motion); with loop on each motion wraps at its own end, so always ask
  ``app.frame_of(name)`` for the frame a motion shows.
* Coordinates: the 3D scene is in METRES, y up.  A motion's file units become world metres by
  ``world = file_units * app.world_scale(entry) + app.world_offset(entry)``;
  ``app.world_positions(entry)`` gives the (F, J, 3) joint positions already in world metres
  (cached; the root position and each bone's end point, like ``Motion.global_positions``).
* Frames are 0-based; ``app.frame_of(name)`` is the frame a motion shows now.

Registering things
------------------
``@panel(title, menu="Edit", default_open=False, dock=None)``
    ``fn(app)`` is called every frame inside its own ImGui window titled ``title`` (the app
    calls ``imgui.begin``/``imgui.end``; just emit widgets).  The window is toggled from the
    main menu ``menu`` (created if needed, e.g. "Edit", "Analysis") and from View > Panels.
    ``app.panel_open(title)`` / ``app.set_panel_open(title, bool, front=False)`` read and set the
    toggle (opening, or ``front``, brings its tab to the front).  Every panel docks as a tab: by default in the
    feature column under Motions ("FeatureSpace"); ``dock="MotionsSpace"`` puts it beside
    Motions, ``dock="BottomSpace"`` beside the DOF curves under the scene (and the Console,
    when it is there).  The column is about 370 px wide and, at 1600x900, the feature tabs
    about 275 px high: lay widgets out to wrap (``same_line_if_fits``), and do not move or
    size the window yourself (the layout does; View > Reset layout puts every window back).

``@overlay``
    ``fn(app) -> list[dict]`` is called every frame; each dict is one primitive drawn in the
    3D scene::

        {"kind": "lines",    # a polyline through the points (consecutive points joined)
         "points": (N, 3) float array, world metres,
         "color": (r, g, b, a) floats 0..1,
         "width": 2.0}       # pixels (optional)
        {"kind": "segments", ...}  # like lines but pairs (p0,p1), (p2,p3)... (N even)
        {"kind": "points", "points": (N, 3), "color": (...), "size": 8.0}  # size in pixels

    Optional ``"depth": False`` draws on top of the characters.  Cache-friendly: the renderer
    keeps the GPU buffer of a primitive as long as you return the SAME numpy array object
    (identity), so keep your arrays around (e.g. in a dict keyed by motion) instead of
    rebuilding them every frame.

``@scene_tool``
    ``fn(app, event: SceneEvent) -> bool`` receives the mouse events of the 3D view (not the
    ones over ImGui windows) BEFORE the camera; return True to consume the event (the camera
    then ignores it, and after a consumed "press" the tool receives the "drag"s and the
    "release" of that gesture).  See ``SceneEvent`` for the fields (``ray`` and
    ``ground_point`` are in world metres; use ``app.to_file_units(entry, xyz)`` to go back).

``@curve_decorator``
    ``fn(app, entry, joint: str, dof: str)`` is called inside every DOF curve plot (between
    ``implot.begin_plot`` and ``implot.end_plot``) after the curves are drawn.  The plot's x
    axis is the frame index (0-based); the left axis y1 (current when called) is rotations in
    degrees, the right one y2 translations in cm (file units x ``app.world_scale(entry)`` x
    100; ``implot.set_axes(implot.ImAxis_.x1, implot.ImAxis_.y2)`` to draw there).
    ``shade_spans(spans, color, label)`` below draws shaded vertical spans; any implot call
    works.  Give items that span the plot (bands, lines at the limits) the flag
    ``implot.ItemFlags_.no_fit``, or the vertical fit keeps the old range.

``@menu_item(menu, label)``
    ``fn(app)`` is called when the main-menu item ``menu > label`` is chosen.

The app object (what ``app`` is in all callbacks)
-------------------------------------------------
``app.store`` MotionStore, ``app.ctx`` the console Context (``Context(store, gui=app)``),
``app.run(argv_list | line) -> dict``, ``app.log(text, error=False)`` (a line in the console panel),
``app.selected_entry() -> MotionEntry | None``, ``app.frame_of(name) -> int``,
``app.world_scale(entry) -> float`` (metres per file unit), ``app.world_offset(entry) ->
np.ndarray (3,)`` (metres), ``app.world_positions(entry) -> (F, J, 3)`` (the whole clip),
``app.world_position_at(entry, frame=None) -> (J, 3)`` (one frame; cheap while a long motion is edited),
``app.to_file_units(entry, world_xyz) -> array``, ``app.camera`` (``Camera``: ``target``,
``distance``, ``yaw``, ``pitch``; ``view_matrix()``, ``proj_matrix(aspect)``),
``app.panel_open(title)``, ``app.set_panel_open(title, on)``, ``app.frame_time`` (s),
``app.scrub_to(name, frame)`` (move the clock to a frame of a motion), ``app.view_ray(x, y)``
and ``app.project(points) -> (pixels, visible)`` (window pixels <-> world, for tools),
``app.new_curve_window(motion=None, joint=None)``.

The curve decorator's ``dof`` is the first (alphabetical) DOF shown in that window; the plot may
show several.  Everything here is called on the GUI thread, once per frame: keep it cheap
(cache per ``entry.motion`` object: Motions are immutable, an edit makes a new one).
"""
from __future__ import annotations

import importlib
import pkgutil
import traceback
from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass
class PanelSpec:
    title: str
    fn: Callable
    menu: str = "Edit"
    default_open: bool = False
    dock: str | None = None  # None: the feature column; "MotionsSpace" or "BottomSpace" (see panel())
    module: str = ""
    error: str | None = None  # last drawing error (shown in the panel window)
    state: tuple | None = None  # (keep(app) -> dict, restore(app, dict)): its choices, kept in a project


@dataclass
class SceneEvent:
    """A mouse event in the 3D view.

    kind: "press" | "drag" | "release" | "double_click" | "move"
    button: 0 left, 1 right, 2 middle
    pos: (x, y) mouse position in window pixels (origin top-left)
    delta: (dx, dy) since the last event (for "drag")
    ray: (origin (3,), direction (3,) unit) in world metres
    ground_point: (x, z) where the ray meets the ground y=0, or None when it points up
    shift, ctrl, alt: modifier keys held
    """
    kind: str
    button: int
    pos: tuple
    ray: tuple
    ground_point: tuple | None
    delta: tuple = (0.0, 0.0)
    shift: bool = False
    ctrl: bool = False
    alt: bool = False


# the four foot-plant lanes' colours, wherever plants are drawn (the Foot plants lanes, the
# DOF curve windows' spans): the left foot blue, the right orange, the toe the darker
PLANT_COLORS = {"left_heel": (0.30, 0.75, 0.95), "left_toe": (0.20, 0.55, 0.85),
                "right_heel": (0.95, 0.60, 0.25), "right_toe": (0.85, 0.40, 0.15)}
PANELS: dict[str, PanelSpec] = {}
OVERLAYS: list[Callable] = []
SCENE_TOOLS: list[Callable] = []
CURVE_DECORATORS: list[Callable] = []
MENU_ITEMS: list[tuple[str, str, Callable]] = []
LOAD_ERRORS: dict[str, str] = {}  # module name -> traceback text


def panel(title: str, menu: str = "Edit", default_open: bool = False, dock: str | None = None,
          state: tuple | None = None):
    """Register ``fn(app)`` as the body of an ImGui window ``title`` (toggle in menu ``menu``).

    ``dock`` names the dock space where its tab first appears: None (or the old "PlantsSpace",
    "LeftSpace") the feature column under Motions, "MotionsSpace" beside Motions,
    "BottomSpace" beside the Console and the DOF curves.  ``state``: (``keep(app) -> dict``,
    ``restore(app, dict)``), the panel's own choices (plain JSON) a project keeps with its
    workspace and gives back when opened (``restore`` gets what ``keep`` made, or a project's
    from elsewhere: check every value)."""
    def deco(fn):
        PANELS[title] = PanelSpec(title, fn, menu, default_open, dock=dock, module=getattr(fn, "__module__", ""),
                                  state=state)
        return fn
    return deco


def overlay(fn):
    """Register ``fn(app) -> list[dict]`` drawing lines/points in the 3D scene (see module doc)."""
    if fn not in OVERLAYS:
        OVERLAYS.append(fn)
    return fn


def scene_tool(fn):
    """Register ``fn(app, event) -> bool`` handling 3D-view mouse events before the camera."""
    if fn not in SCENE_TOOLS:
        SCENE_TOOLS.append(fn)
    return fn


def curve_decorator(fn):
    """Register ``fn(app, entry, joint, dof)`` drawing inside each DOF curve plot (implot)."""
    if fn not in CURVE_DECORATORS:
        CURVE_DECORATORS.append(fn)
    return fn


def menu_item(menu: str, label: str):
    """Register ``fn(app)`` run when the main-menu item ``menu > label`` is chosen."""
    def deco(fn):
        MENU_ITEMS.append((menu, label, fn))
        return fn
    return deco


def discover(package: str = "mocapviewer.app") -> dict[str, str]:
    """Import every ``<package>.panel_*`` module; returns {module: error text} of the failures."""
    pkg = importlib.import_module(package)
    for info in pkgutil.iter_modules(pkg.__path__):
        if not info.name.startswith("panel_"):
            continue
        modname = f"{package}.{info.name}"
        try:
            importlib.import_module(modname)
            LOAD_ERRORS.pop(modname, None)
        except BaseException as exc:  # noqa: BLE001  (a broken panel must not stop the app)
            if isinstance(exc, KeyboardInterrupt):
                raise
            LOAD_ERRORS[modname] = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    return dict(LOAD_ERRORS)


# ------------------------------------------------------------------ helpers for feature code
def shade_spans(spans, color=(0.2, 0.8, 0.3, 0.25), label: str = "##spans", y_range=None) -> None:
    """Inside an implot plot: shade each [start, end] frame span (inclusive) as a vertical band.

    ``y_range`` (lo, hi) defaults to the plot's current y limits; the spans never take part in
    the plot's fit."""
    from imgui_bundle import implot
    spans = [s for s in spans if s is not None and len(s) == 2]
    if not spans:
        return
    if y_range is None:
        lim = implot.get_plot_limits()
        lo, hi = lim.y.min, lim.y.max
    else:
        lo, hi = y_range
    from imgui_bundle import imgui
    spec = implot.Spec(fill_color=imgui.ImVec4(*color[:3], 1.0), fill_alpha=float(color[3]) if len(color) > 3 else 0.25,
                       flags=implot.ItemFlags_.no_fit)  # spans reach the limits: they must not hold them
    for s, e in spans:
        xs = np.array([s - 0.5, e + 0.5], dtype=np.float64)
        implot.plot_shaded(label, xs, np.array([hi, hi], dtype=np.float64), np.array([lo, lo], dtype=np.float64),
                           spec)


def note(text: str) -> None:
    """A line of greyed text wrapped at the panel's edge (``text_disabled`` runs off a narrow
    dock column: a reviewer read "no path yet: 'fit path" and half a Path note)."""
    from imgui_bundle import imgui
    imgui.push_text_wrap_pos(0.0)
    imgui.text_disabled(text)
    imgui.pop_text_wrap_pos()


def same_line_if_fits(width: float = 0.0, label: str = "", button: str = "") -> None:
    """Put the next widget on the current row when it fits in what is left there, else on
    the next row: a panel's row wraps in the narrow column instead of running off its edge.
    The widget: ``width`` pixels (a slider's or combo's item width, a checkbox's frame
    height) and its ``label`` beside it, or a ``button`` with that text."""
    from imgui_bundle import imgui
    st = imgui.get_style()
    if label:
        width += st.item_inner_spacing.x + imgui.calc_text_size(label.split("##")[0]).x
    if button:
        width += imgui.calc_text_size(button.split("##")[0]).x + 2 * st.frame_padding.x
    imgui.same_line()
    if imgui.get_content_region_avail().x < width:
        imgui.new_line()


def polyline_dict(points, color=(1.0, 1.0, 0.0, 1.0), width: float = 2.0, kind: str = "lines") -> dict:
    """Convenience: an overlay primitive dict (points converted to float32 (N, 3))."""
    return {"kind": kind, "points": np.ascontiguousarray(points, dtype=np.float32).reshape(-1, 3),
            "color": tuple(color), "width": width}


def report_error(where: str, exc: BaseException) -> str:
    """One-line description of a plugin error (the app logs it in the console)."""
    return f"{where}: {type(exc).__name__}: {exc}"


__all__ = ["panel", "overlay", "scene_tool", "curve_decorator", "menu_item", "discover", "shade_spans",
           "polyline_dict", "SceneEvent", "PanelSpec", "PANELS", "OVERLAYS", "SCENE_TOOLS",
           "CURVE_DECORATORS", "MENU_ITEMS", "LOAD_ERRORS"]
