"""The viewer application: imgui-bundle's runner (hello_imgui + implot) with moderngl drawing
the 3D scene behind a docking layout whose central node is transparent.

The app holds no document data: it reads the ``MotionStore`` and changes it only through
console commands (``App.run``).  It keeps UI state only (camera, open windows, console
scrollback) and GPU caches that are rebuilt when the store notifies a change.
"""
from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

# imgui_bundle must be imported before glfw (it points glfw at its own libglfw)
from imgui_bundle import hello_imgui, imgui, immapp, implot  # noqa: E402

from ..console.registry import Context, run_argv, run_line
from ..io.loader import MOTION_SUFFIXES
from ..store import MotionStore
from . import NO_DISPLAY, NoDisplayError, config, plugins
from .scene import (SELECT_COLOR, ArrayCache, Camera, CharacterDraw, SceneRenderer, characters_from_store,
                    ground_point, pick, root_path_points, scene_bounds)
from . import ui_panels, ui_project
from .ui_console import ConsoleState
from .ui_curves import CurveWindow, draw_curve_window
from . import guard

TITLE = "mocapviewer"
MONO_SIZE = 15.0  # the console's font size (the default font's)
FOCUS_FRAMES = 3  # frames a just opened window is focused (its tab brought to the front)
IDLE_FPS = 4.0
CLEAR_FRAMES = 4  # frames at most that new curve windows wait for the dock nodes closed ones held
CURVE_MIN_W = 460  # px: a new curve window opens beside the last one while each half is this wide, else as its tab
_a = np.linspace(0, 2 * np.pi, 49)
_RING = np.stack([np.cos(_a), np.zeros_like(_a), np.sin(_a)], 1).astype(np.float32)


def pair_files(paths: list[str]) -> list[list[str]]:
    """Commands for dropped/chosen files: ASF+AMCs pair up (a lone AMC finds its ASF), a BVH
    loads alone, a project opens."""
    from .ui_files import loads_for
    pairs = loads_for([Path(p) for p in paths])
    out = [["load", str(asf), str(amc)] if asf else ["load", str(amc)] for amc, asf in pairs]
    out += [["load", p] for p in paths if p.lower().endswith(".bvh")]
    out += [["open_project", p] for p in paths if p.lower().endswith(".mvproj")]
    return out


# the Load error popup's heading and closing line: a file that failed, or a project of which some failed
LOAD_WORDS = {"load": ("The file could not be loaded:", "Everything already loaded is unchanged."),
              "project": ("Part of the project could not open:",
                          "The rest opened. Saving the project keeps these as they were (close one to drop it).")}


def apart(boxes) -> list[int]:
    """Indices of the boxes (x0, y0, x1, y1, or None: not shown) kept in order, each one left
    out that would overlap one kept before it (joint names close on screen piled up)."""
    kept = []
    for k, b in enumerate(boxes):
        if b is not None and not any(b[0] < boxes[j][2] and boxes[j][0] < b[2] and b[1] < boxes[j][3]
                                     and boxes[j][1] < b[3] for j in kept):
            kept.append(k)
    return kept



def display_work_area() -> tuple[int, int, int, int] | None:
    """(x, y, width, height) of the primary monitor's work area, or None without a display
    (glfw cannot start: the runner would abort on an assertion)."""
    import glfw
    old, glfw.ERROR_REPORTING = glfw.ERROR_REPORTING, "ignore"
    try:
        if not glfw.init():
            return None
        mon = glfw.get_primary_monitor()
        return tuple(int(v) for v in glfw.get_monitor_workarea(mon)) if mon else None
    except Exception:
        return None
    finally:
        glfw.ERROR_REPORTING = old


def _wake_loop() -> None:
    """Wake the runner's frame loop from another thread (glfw allows this one call from any
    thread): a remote command is then run on the next frame, not after the idle wait."""
    import glfw
    glfw.post_empty_event()


class App:
    def __init__(self, pairs=(), *, settings: dict | None = None, remote: bool | None = None,
                 open_panels: bool | None = None):
        """``open_panels``: None opens the feature panels that ask for it, False starts them all
        closed (tests), True opens them all."""
        self.store = MotionStore()
        self.ctx = Context(self.store)
        self.settings = config.load_settings()
        if settings:
            self.settings.update(settings)
        self.want_remote = self.settings.get("remote", True) if remote is None else remote
        self.camera = Camera()
        self.cache = ArrayCache()
        self.console = ConsoleState(config.load_history())
        self.mono_font = None  # the console's monospace font (loaded with the default one)
        self.recent = config.load_recent()
        self.curves: list[CurveWindow] = []
        self._unplaced: set[int] = set()  # curve windows not shown yet: they open beside the last one
        self._curve_nodes: list = []  # the dock nodes their splits made (removed once none is open)
        self._clearing = 0  # frames left that new curve windows wait for the nodes of those they replaced
        self.renderer: SceneRenderer | None = None
        self.mgl = None
        self.remote = None
        self.load_error: str | None = None
        self.load_words = LOAD_WORDS["load"]  # the Load error popup's heading and closing line
        self._popup_pending = False
        self.frame_time = 0.0
        self.cpu_ms = 0.0  # custom_background: the whole scene draw (includes the GL driver)
        self.prep_ms = 0.0  # the app's own work for the scene: draw list, overlays, instance arrays
        self.cpu_ms_gui = 0.0  # show_gui: panels, input, clock
        self.overlay_ms = 0.0
        self._gesture = None  # (button, tool fn | "move" | None)
        self._move = None  # ctrl-drag of a character on the ground: {name, its root's floor point, grip, start offset}
        self.offset_preview: dict = {}  # name -> offset shown while dragging (committed on release)
        self._pending_pairs = list(pairs)
        self._dialog = None
        self.export = None  # ExportJob
        self._screenshot_path: str | None = None
        self._screenshot_at = 0
        self.last_screenshot: str | None = None
        self.follow = bool(self.settings.get("follow", False))
        self.show_joint_names = bool(self.settings.get("show_joint_names", False))
        self.overlay_errors: list[str] = []
        self.panel_state = {}
        self.shown: dict = {}  # what the last frame showed, by the viewer's own panels (tests and tools)
        self._framed_once = False
        self._last_t = None
        self._slow_dt = 0.0  # a decaying maximum of the frame time (double-click timing)
        self._timeline_s = 0.0  # the timeline's length at the last frame (advance: did it shrink?)
        self._panel_seen: dict = {}  # panel title -> the last frame its window was drawn
        self.exit_signalled = False  # a signal asked the viewer to close (no one was asked about unsaved work)
        self.frames_drawn = 0
        self._root_paths = {}  # (id(motion), offset tuple) -> points
        self.view_rect = (0.0, 0.0, 1280.0, 800.0)  # the 3D view (the dockspace's central node), window pixels
        self._focus_next: dict[str, int] = {}  # window title -> frames left to bring it to the front
        self._redock = 0  # frames left that dock every window but the bottom dock's again (after "reset layout")
        self._bottom_seen: set[str] = set()  # the windows docked in the bottom dock this session
        self._arrange = False  # after "reset layout": lay the bottom dock out again once it is rebuilt
        self._targets: dict[str, int] = {}  # ... the dock node each of its windows goes to, this frame
        self._refront: set[str] = set()  # ... and the tabs to bring to the front and focus then
        self._placed_at = -1  # the frame a curve window was last placed in
        self.scene_only: dict | None = None  # the windows "Scene only" hid, to bring back
        self.project_ui = ui_project.ProjectUI(self)
        self._unsub = self.store.subscribe(self._on_store)
        errs = plugins.discover()
        for mod, err in errs.items():
            self.log(f"panel module {mod} failed to import: {err}", error=True)
        for title, spec in plugins.PANELS.items():
            self.panel_state[title] = spec.default_open if open_panels is None else open_panels

    # ------------------------------------------------------------------ plugin-facing API
    def run(self, line: str | list, echo: bool = True, merge=None) -> dict:
        """Run a console command, typed text (``"offset 07_01.amc 1 0"``) or a list of
        arguments (``["offset", name, 1.0, 0]``: names are data, never re-quoted); echo it and
        its result or error in the console panel.  ``merge`` joins the undo step with the
        previous one of the same key (the ticks of one drag)."""
        if isinstance(line, (list, tuple)):
            res = run_argv(self.ctx, list(line), merge=merge)
            tok = str(line[0]) if line else ""
        else:
            res = run_line(self.ctx, line)
            tok = line.strip().split(" ", 1)[0]
        if echo:
            self.console.add_command(res["command"])
            if res["ok"]:
                txt = res.get("text", "")
                if txt:
                    self.console.add(txt, "out")
            else:
                self.console.add(res["error"], "err")
        if tok in ("load", "reopen"):
            if res["ok"]:
                e = self.store.motions.get(res["result"]["name"]) if isinstance(res.get("result"), dict) else None
                if e is not None and (e.bvh_path or (e.asf_path and e.amc_path)):
                    self.recent = config.add_recent(e.bvh_path) if e.bvh_path else \
                        config.add_recent(e.asf_path, e.amc_path)
                if len(self.store.motions) == 1:
                    self._framed_once = False
            else:
                self.load_error, self.load_words = res["error"], LOAD_WORDS["load"]
                self._popup_pending = True
        elif tok == "open_project":
            self._opened_project(res, typed=isinstance(line, str))
        elif tok == "save_project" and res["ok"]:  # (typed too: the project just saved is a recent file)
            self.recent = config.add_recent(res["result"]["path"])
        return res

    def _opened_project(self, res: dict, typed: bool) -> None:
        """A project opened (into File > Recent), or not: the motions of it that could not
        open, and its failure where a GUI action opened it (a typed command's is in the
        console), in the Load error popup, as a load's."""
        if res["ok"] and Path(res["result"]["path"]).parent != ui_project.state_dir():  # (not a recovery file)
            self.recent = config.add_recent(res["result"]["path"])
        problems = ([] if typed else [res["error"]]) if not res["ok"] else list(res["result"].get("errors") or [])
        if problems:
            self.load_error = "\n".join(problems)
            self.load_words = LOAD_WORDS["project" if res["ok"] else "load"]
            self._popup_pending = True

    def log(self, text: str, error: bool = False) -> None:
        self.console.add(text, "err" if error else "info")

    def selected_entry(self):
        s = self.store.selected
        return self.store.motions.get(s) if s else None

    def frame_of(self, name: str) -> int:
        return self.store.frame_of(name)

    def world_scale(self, entry) -> float:
        return float(entry.motion.skeleton.metres_per_unit or 1.0)

    def world_offset(self, entry) -> np.ndarray:
        if entry.name in self.offset_preview:
            return np.asarray(self.offset_preview[entry.name], dtype=np.float64).reshape(3)
        return np.asarray(entry.display.get("offset", (0, 0, 0)), dtype=np.float64).reshape(3)

    def world_positions(self, entry) -> np.ndarray:
        return self.cache.get(entry.motion).positions + self.world_offset(entry)

    def world_position_at(self, entry, frame: int | None = None) -> np.ndarray:
        """(J, 3) world positions (metres) of one frame (default: the frame shown); cheap."""
        f = self.store.frame_of(entry.name) if frame is None else frame
        return self.cache.get(entry.motion).at(f)[2] + self.world_offset(entry)

    def to_file_units(self, entry, world_xyz) -> np.ndarray:
        return (np.asarray(world_xyz, dtype=np.float64) - self.world_offset(entry)) / self.world_scale(entry)

    def focus_console(self) -> None:
        """Bring the Console's tab to the front and give its input the keyboard (Enter in the
        scene does it)."""
        try:
            hello_imgui.get_runner_params().docking_params.focus_dockable_window("Console")
        except Exception:
            pass
        self.console.focus_input = True

    def panel_open(self, title: str) -> bool:
        return bool(self.panel_state.get(title, False))

    def panel_showing(self, title: str) -> bool:
        """Open and in sight: its window was drawn in the last frame (not a tab behind another)."""
        return self.panel_open(title) and self._panel_seen.get(title, -10) >= self.frames_drawn - 1

    def set_panel_open(self, title: str, on: bool, front: bool = False) -> None:
        """Open or close a panel; opened (or, with ``front``, open already), its tab comes to
        the front of its dock."""
        if on and (front or not self.panel_state.get(title)):
            self._focus_next[title] = FOCUS_FRAMES
        self.panel_state[title] = bool(on)

    # ------------------------------------------------------------------ store and time
    def _on_store(self, kind, name) -> None:
        # motions are immutable: the array cache is keyed by Motion object, so edits simply
        # produce new cache entries; drop the derived overlay buffers
        if kind in ("edited", "removed", "undo", "redo", "changed", "display", "added"):
            self._root_paths.clear()
        if kind == "opened":
            self.project_ui.apply_view()

    def scrub_to(self, name: str, frame: int) -> None:
        e = self.store.motions.get(name)
        if e is None:
            return
        self.store.transport["time"] = frame / e.motion.fps
        self.store.notify("time", name)

    def step(self, delta: int) -> None:
        """Move the clock by ``delta`` frames of the selected motion, within the timeline."""
        e = self.selected_entry()
        if e is None:
            return
        tr = self.store.transport
        f = int(round(tr["time"] * e.motion.fps)) + delta
        last = int(round(self.store.duration() * e.motion.fps))
        tr["time"] = max(0, min(last, f)) / e.motion.fps
        self.store.notify("time", e.name)

    def go_start(self) -> None:
        self.store.transport["time"] = 0.0

    def go_end(self) -> None:
        e = self.selected_entry()
        self.store.transport["time"] = ((e.motion.n_frames - 1) / e.motion.fps) if e else self.store.duration()

    def toggle_play(self) -> None:
        self.run("pause" if self.store.transport["playing"] else "play", echo=False)

    def advance(self, dt: float) -> None:
        """Move the clock on by ``dt`` while playing; a timeline that got shorter (the longest
        motion hidden or closed) takes the clock onto it as playing past the end does, so the
        slider, the status bar and every character show the same time.  (A paused clock past
        the end otherwise stays: ``frame N`` of a hidden, longer motion puts it there.)"""
        tr = self.store.transport
        if not self.store.motions:
            return
        dur = self.store.duration()
        shrunk, self._timeline_s = dur < self._timeline_s - 1e-9, dur
        t = tr["time"] + (dt * tr["speed"] if tr["playing"] else 0.0)
        if t > dur and (tr["playing"] or shrunk):
            if tr["loop"] and dur > 0:
                t = t % dur
            else:
                t = dur
                tr["playing"] = False
        if t != tr["time"]:
            tr["time"] = t
            if not tr["playing"]:
                self.store.notify("time", self.store.selected)

    # ------------------------------------------------------------------ camera helpers
    def characters(self) -> list[CharacterDraw]:
        return characters_from_store(self.store, self.cache, offsets=self.offset_preview)

    def frame_all(self) -> None:
        """Aim at all visible characters as they stand now, filling about 70 % of the view."""
        chars = self.characters()
        self.camera.fit_box(*scene_bounds(chars), self._aspect())

    def frame_selected(self) -> None:
        e = self.selected_entry()
        if e is None or not e.display.get("visible", True):
            return self.frame_all()
        self.camera.fit_box(*self.selected_extent(e), self._aspect())

    def selected_extent(self, e) -> tuple[np.ndarray, np.ndarray]:
        """What F frames: the motion's pose now, from the floor up; with its path shown (being
        edited), its root's whole track too (a pose alone left most control points off view)."""
        p = self.world_position_at(e)
        if e.display.get("show_path", False):
            p = np.concatenate([p, self.world_positions(e)[:, 0]])
        lo, hi = p.min(0), p.max(0)
        lo[1] = 0.0
        return lo, hi

    def arrange(self) -> None:
        """Spread the characters that start at the same place (one undoable command), then
        frame them all."""
        if self.run(["arrange"])["ok"]:
            self.frame_all()

    def set_view(self, name: str) -> None:
        self.camera.set_view(name)

    def _aspect(self) -> float:
        return self.view_rect[2] / max(self.view_rect[3], 1.0)

    def _update_view_rect(self) -> None:
        io = imgui.get_io()
        rect = (0.0, 0.0, float(io.display_size.x), float(io.display_size.y))
        try:
            dsid = hello_imgui.get_runner_params().docking_params.dock_space_id_from_name("MainDockSpace")
            if dsid is not None:
                node = imgui.internal.dock_builder_get_central_node(dsid)
                if node is not None and node.size.x > 8 and node.size.y > 8:
                    rect = (float(node.pos.x), float(node.pos.y), float(node.size.x), float(node.size.y))
        except Exception:
            pass
        self.view_rect = rect

    def view_ray(self, x: float, y: float):
        vx, vy, vw, vh = self.view_rect
        return self.camera.ray(x - vx, y - vy, vw, vh)

    def project(self, pts):
        vx, vy, vw, vh = self.view_rect
        px, ok = self.camera.project(pts, vw, vh)
        return px + np.array([vx, vy]), ok

    # ------------------------------------------------------------------ overlays
    def collect_overlays(self, aids: bool = True) -> list[dict]:
        """The lines drawn over the scene: the root paths shown, and with ``aids`` the editing
        aids of the live frame (the selection ring, the panels' overlays: plant rings, path
        handles), which a video of other frames leaves out."""
        out = []
        for name, e in self.store.motions.items():
            if e.display.get("show_path") and e.display.get("visible", True):
                off = tuple(e.display.get("offset", (0, 0, 0)))
                key = (id(e.motion), off)
                pts = self._root_paths.get(key)
                if pts is None:
                    pts = root_path_points(self.cache.get(e.motion), off)
                    self._root_paths[key] = pts
                c = e.display.get("color", (1, 1, 1))
                out.append({"kind": "lines", "points": pts, "color": (c[0], c[1], c[2], 0.9), "width": 2.0})
        if not aids:
            return out
        e = self.selected_entry()
        if e is not None and e.display.get("visible", True):
            # a ring on the ground under the selected character
            p = self.world_position_at(e)[0]
            ring = _RING * 0.45 + np.array([p[0], 0.006, p[2]], dtype=np.float32)
            out.append({"kind": "lines", "points": ring, "color": (*SELECT_COLOR, 0.9), "width": 2.0})
        for fn in list(plugins.OVERLAYS):
            if getattr(fn, "_mv_disabled", False):
                continue
            try:
                prims = fn(self) or []
                out.extend(p for p in prims if isinstance(p, dict))
            except Exception as exc:
                fn._mv_disabled = True
                self.log(plugins.report_error(f"overlay {getattr(fn, '__name__', fn)}", exc), error=True)
        return out

    # ------------------------------------------------------------------ runner callbacks
    def post_init(self) -> None:
        self.project_ui.startup()
        import moderngl
        self.mgl = moderngl.create_context()
        self.renderer = SceneRenderer(self.mgl)
        self.renderer.show_shadows = bool(self.settings.get("show_shadows", True))
        io = imgui.get_io()
        io.config_flags &= ~imgui.ConfigFlags_.nav_enable_keyboard
        if io.display_size.x > 100 and io.display_size.y > 100:  # the real size, and the font's metrics
            ui_panels.apply_layout(self, hello_imgui.get_runner_params().docking_params,
                                   io.display_size.x, io.display_size.y)
        try:
            im = implot.get_input_map()
            im.pan = imgui.MouseButton_.middle
            im.select = imgui.MouseButton_.right
            im.select_cancel = imgui.MouseButton_.middle
        except Exception:
            pass
        self._install_drop()
        for item in self._pending_pairs:  # (asf, amc) pairs, (bvh,) files or console commands
            self.run(list(item) if isinstance(item, list) else ["load", *map(str, item)])
        started = bool(self._pending_pairs)
        # (a project opened with more files beside it is not the project as saved)
        from_files = started and not any(isinstance(it, list) and it[:1] == ["open_project"] for it in self._pending_pairs)
        if started:
            self.store.forget_history()  # what the session starts with is no undo step ...
        self._pending_pairs = []
        if self.want_remote:
            self.set_remote(True, save=False)
        if self.store.motions and not self.project_ui.view_applied:  # a project brings its own view
            self.frame_all()
        if from_files:
            self.store.mark_saved()  # ... and files alone are nothing to save yet (they are where they were)

    def set_remote(self, on: bool, save: bool = True) -> None:
        """Start or stop listening for ``mocapviewer send`` (the ``remote`` setting)."""
        if on and self.remote is None:
            try:
                from ..remote import RemoteServer
                self.remote = RemoteServer(lambda line, cwd=None: guard.run_remote(self, line, cwd), wake=_wake_loop)
                self.log(f"remote control on 127.0.0.1:{self.remote.port} (mocapviewer send ...)")
            except Exception as exc:
                self.log(f"remote control is off: {exc}", error=True)
        elif not on and self.remote is not None:
            self.remote.close()
            self.remote = None
            self.log("remote control off")
        if save:
            self.settings["remote"] = bool(on)
            self.save_settings()

    def save_settings(self) -> None:
        s = dict(self.settings)
        s["follow"] = self.follow
        s["show_joint_names"] = self.show_joint_names
        if self.renderer is not None:
            s["show_shadows"] = self.renderer.show_shadows
        config.save_settings(s)

    def _install_drop(self) -> None:
        try:
            import glfw
            from imgui_bundle import glfw_utils
            win = glfw_utils.glfw_window_hello_imgui()

            def on_drop(_win, paths):
                self._dropped = list(paths)
            self._dropped = None
            self._drop_cb = on_drop  # keep a reference
            glfw.set_drop_callback(win, on_drop)
        except Exception as exc:  # drag-and-drop is a convenience
            self.log(f"drag-and-drop unavailable: {exc}", error=True)

    def open_files(self, paths: list[str]) -> None:
        """Dropped or chosen files: loaded, a project opened (asking first if there are unsaved changes)."""
        for argv in pair_files(paths):
            if argv[0] == "open_project":
                self.project_ui.open(argv[1])
            else:
                self.run(argv)
        bad = [p for p in paths if not p.lower().endswith(MOTION_SUFFIXES)]
        for p in bad:
            self.log(f"not an ASF, AMC, BVH or project file: {p}", error=True)

    def before_exit(self) -> None:
        self.project_ui.clean_exit(signalled=self.exit_signalled)
        if self.scene_only is not None:  # the next start shows the windows "Scene only" hid
            self.toggle_scene_only()
        if self.remote is not None:
            self.remote.close()
            self.remote = None
        if self.export is not None:
            self.export.cancel()
        try:
            import glfw
            from imgui_bundle import glfw_utils
            ds = imgui.get_io().display_size
            self.settings["window_size"] = [int(ds.x), int(ds.y)]
            self.settings["window_maximized"] = bool(glfw.get_window_attrib(glfw_utils.glfw_window_hello_imgui(),
                                                                            glfw.MAXIMIZED))
        except Exception:
            pass
        self.save_settings()

    def custom_background(self) -> None:
        t0 = time.perf_counter()
        if self.renderer is None:
            return
        io = imgui.get_io()
        w = int(io.display_size.x * io.display_framebuffer_scale.x)
        h = int(io.display_size.y * io.display_framebuffer_scale.y)
        if w <= 0 or h <= 0:
            return
        if not self._framed_once and self.store.motions and self.frames_drawn > 1:
            self.frame_all()
            self._framed_once = True
        if self.follow:
            e = self.selected_entry()
            if e is not None:
                p = self.world_position_at(e)[0]
                self.camera.target = np.array([p[0], self.camera.target[1], p[2]])
        self.mgl.screen.use()
        t1 = time.perf_counter()
        chars = self.characters()
        t2 = time.perf_counter()
        overlays = self.collect_overlays()
        self.overlay_ms = (time.perf_counter() - t2) * 1000  # includes the feature plugins' overlays
        self.prep_ms = (t2 - t1) * 1000
        self.overlay_errors = []
        sx, sy = io.display_framebuffer_scale.x, io.display_framebuffer_scale.y
        vx, vy, vw, vh = self.view_rect
        vw, vh = max(1, int(vw * sx)), max(1, int(vh * sy))
        origin = (int(vx * sx), int(h - (vy * sy + vh)))
        self.renderer.render(self.camera, (vw, vh), chars, overlays, errors=self.overlay_errors, origin=origin)
        self.prep_ms += self.renderer.last_gather_ms
        self.frames_drawn += 1
        self.cpu_ms = (time.perf_counter() - t0) * 1000

    def before_swap(self) -> None:
        # taken two frames after it was asked for: the menu its item was clicked in has closed
        if self._screenshot_path and self.frames_drawn >= self._screenshot_at:
            path, self._screenshot_path = self._screenshot_path, None
            try:
                io = imgui.get_io()
                w = int(io.display_size.x * io.display_framebuffer_scale.x)
                h = int(io.display_size.y * io.display_framebuffer_scale.y)
                data = self.mgl.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
                _ = self.mgl.error
                from .render import save_png
                img = np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1]
                Path(path).parent.mkdir(parents=True, exist_ok=True)
                save_png(path, np.ascontiguousarray(img))
                self.last_screenshot = path
                self.log(f"screenshot saved to {path}")
            except Exception as exc:
                self.log(f"screenshot failed: {exc}", error=True)

    def screenshot(self, path: str | None = None) -> str:
        if path is None:
            d = Path(os.path.expanduser("~")) / "Pictures"
            d = d if d.is_dir() else Path(os.path.expanduser("~"))
            path = str(d / time.strftime("mocapviewer_%Y%m%d_%H%M%S.png"))
        self._screenshot_path, self._screenshot_at = path, self.frames_drawn + 2
        return path

    # ------------------------------------------------------------------ per-frame GUI
    def show_gui(self) -> None:
        t0 = time.perf_counter()
        io = imgui.get_io()
        now = time.perf_counter()
        dt = 0.0 if self._last_t is None else min(0.25, now - self._last_t)
        self._last_t = now
        self.frame_time = dt
        if self.frames_drawn <= 1:
            ui_panels.adjust_theme()  # after the runner's theme (set up after post_init)
        # a double-click spans three frames (down, up, down): at a few fps ImGui's 0.3 s would miss it
        self._slow_dt = max(dt, 0.9 * self._slow_dt)  # the slow frames of late (one fast frame must not shrink it)
        io.mouse_double_click_time = min(1.0, max(0.3, 3.5 * self._slow_dt))
        io.mouse_single_click_delay = max(0.6, io.mouse_double_click_time + 0.02)  # ImGui wants it longer
        self.advance(dt)
        try:
            hello_imgui.get_runner_params().fps_idling.enable_idling = not (
                self.store.transport["playing"] or self.export is not None)
        except Exception:
            pass
        if self.remote is not None:
            guard.guard_of(self).call("remote", self.remote.pump)
        if getattr(self, "_dropped", None):
            paths, self._dropped = self._dropped, None
            self.open_files(paths)
        self._poll_dialog()
        self._update_view_rect()
        self._keyboard(io)
        self._mouse(io)
        guard.guard_of(self).call("popups", ui_panels.draw_popups, self)
        guard.guard_of(self).draw_popup()
        guard.guard_of(self).call("project", self.project_ui.frame)
        self._draw_curve_windows()
        self._draw_panels()
        if self.export is not None:
            self.export.step(self)
        if self.show_joint_names:
            self._draw_joint_names()
        self.cpu_ms_gui = (time.perf_counter() - t0) * 1000

    def _dock_next(self, space: str, title: str | None = None) -> bool:
        """Dock the next window in a space of the layout the first time it shows (and again
        after "reset layout": the bottom dock's windows where ``_arrange_bottom`` puts them);
        False while the layout does not exist yet (the first frame): the window waits, or it
        would float for good.  A bottom-dock window is docked there the first time it shows in
        a session whatever the saved layout says: the node it was saved in may be gone
        (``_merge_empty_splits``), and it would float over the scene."""
        target = self._targets.pop(title, None)
        if target is not None:
            imgui.set_next_window_dock_id(target, imgui.Cond_.always)
            return True
        if space == ui_panels.BOTTOM and self._arrange:
            return True  # (laid out once the layout is built anew: _arrange_bottom)
        dock_id = hello_imgui.get_runner_params().docking_params.dock_space_id_from_name(space)
        node = None if dock_id is None else imgui.internal.dock_builder_get_node(dock_id)
        if node is None:
            return False
        redock = self._redock and space != ui_panels.BOTTOM
        if node.is_split_node() and not redock:  # split by curve windows: into their last half
            halves = [i for i in self._curve_nodes if (h := imgui.internal.dock_builder_get_node(i)) is not None
                      and h.is_leaf_node()]
            if not halves:  # split in an earlier session (the saved layout): docked to the split
                halves = self._merge_empty_splits(dock_id)  # node itself, it would cover the scene
                self._curve_nodes += halves  # (the leaves left, found once)
            dock_id = halves[-1] if halves else dock_id
        first = space == ui_panels.BOTTOM and title not in self._bottom_seen
        self._bottom_seen.add(title)
        imgui.set_next_window_dock_id(dock_id, imgui.Cond_.always if redock or first else imgui.Cond_.first_use_ever)
        return True

    @staticmethod
    def _merge_empty_splits(dock_id: int) -> list:
        """Remove the empty leaf nodes under a split dock node (each removal merges its sibling
        back into the parent); the ids of the leaves left, which hold windows.  The bindings
        give a node no child pointers, so the nodes are found by id: ImGui numbers the nodes it
        creates with the smallest free integers."""
        get = imgui.internal.dock_builder_get_node

        def under(n):
            p = n.parent_node
            while p is not None and p.id_ != dock_id:
                p = p.parent_node
            return p is not None

        def nodes_under():  # (ids, fetched anew after every removal: a merged sibling is freed)
            return [i for i in range(1, 4096) if (n := get(i)) is not None and under(n)]
        for _ in range(64):
            empty = [i for i in nodes_under() if get(i).is_leaf_node() and get(i).is_empty()]
            if not empty:
                break
            imgui.internal.dock_builder_remove_node(empty[0])
        return [i for i in nodes_under() if get(i).is_leaf_node()]

    def _arrange_bottom(self) -> bool:
        """After a layout reset, once the layout is built anew: the bottom dock's windows laid out
        in one frame as they open -- its open panels as tabs, then the curve windows in the order
        they opened, each beside the one before (``_beside``, as ``_place_curve_window`` opens
        them).
        Fills ``_targets``; False while the bottom dock does not exist yet."""
        dock_id = hello_imgui.get_runner_params().docking_params.dock_space_id_from_name(ui_panels.BOTTOM)
        node = None if dock_id is None else imgui.internal.dock_builder_get_node(dock_id)
        if node is None:
            return False
        panels = [t for t, spec in plugins.PANELS.items()
                  if self.panel_state.get(t) and ui_panels.panel_space(spec.dock) == ui_panels.BOTTOM]
        targets, cur, width = dict.fromkeys(panels, dock_id), dock_id, node.size.x
        for k, cw in enumerate(o for o in self.curves if o.open):
            if k or panels:
                before = cur
                cur, left = self._beside(before, width)
                if left is not None:
                    targets = {t: (left if n == before else n) for t, n in targets.items()}  # (no split node)
                    half = imgui.internal.dock_builder_get_node(cur)
                    width = half.size.x if half is not None and half.size.x > 0 else width / 2
            targets[cw.title] = cur
            self._unplaced.discard(cw.id)
        self._targets = targets
        return True

    def _beside(self, node_id: int, width: float) -> tuple:
        """Where a curve window opening beside the windows of a dock node ``width`` px wide
        goes: (the right half of that node, split in two while each half is at least
        CURVE_MIN_W wide, and its left half, which keeps the node's windows), else (the node
        itself, as a tab; None)."""
        if width < 2 * CURVE_MIN_W:
            return node_id, None
        halves = imgui.internal.dock_builder_split_node(node_id, imgui.Dir.right, 0.5)
        self._curve_nodes += [halves.id_at_opposite_dir, halves.id_at_dir]
        return halves.id_at_dir, halves.id_at_opposite_dir

    def _front_tab(self, title: str) -> None:
        """Inside a window just opened: select its tab in its dock (focusing it would not do
        when another window opens in the same frame).  After a layout reset it is focused too,
        once: a window that had the focus (one the user dragged out) would take the front of its
        new tab bar back.  A feature panel is focused on its last frame: selected only, the window
        of its dock that has the focus took the front back (a curve window a command opens leaves
        the keyboard to the console)."""
        last = self._focus_next.get(title, 0) == 1
        if self._focus(title):
            w = imgui.internal.get_current_window()
            if w.dock_node is not None and w.dock_node.tab_bar is not None:
                w.dock_node.tab_bar.next_selected_tab_id = w.tab_id
            if title in self._refront and not self._arrange:
                self._refront.discard(title)
                imgui.set_window_focus()
            elif last and w.dock_node is not None and title in plugins.PANELS:  # (a panel the user opened)
                imgui.set_window_focus()

    def _focus(self, title: str) -> bool:
        """Whether to focus a window this frame: a few frames after it opens (a new window
        joins its dock's tab bar only after its first frame)."""
        n = self._focus_next.get(title, 0)
        if n <= 1:
            self._focus_next.pop(title, None)
        else:
            self._focus_next[title] = n - 1
        return n > 0

    def _draw_curve_windows(self) -> None:
        if self._arrange and not hello_imgui.get_runner_params().docking_params.layout_reset:
            try:  # (the layout is built anew: its bottom dock laid out in this frame)
                done = self._arrange_bottom()
            except Exception as exc:  # (the docking API is imgui's internal one)
                self.log(f"bottom dock layout: {exc}", error=True)
                done = True
            if done:
                self._arrange = False
                for title in self._refront:  # the tabs that were in front
                    self._focus_next[title] = FOCUS_FRAMES
        if self._clearing and self._still_clearing():
            self.curves = [cw for cw in self.curves if cw.open]
            return
        for cw in list(self.curves):
            if not cw.open:
                self.curves.remove(cw)
                continue
            if cw.motion is not None and cw.motion not in self.store.motions:
                cw.motion, cw.gone = None, cw.motion  # its motion closed: it follows the selection, titled so
            elif cw.motion is None and cw.gone is not None and cw.gone in self.store.motions:
                cw.motion, cw.gone = cw.gone, None  # ... and is pinned again when the close is undone
            if not self._place_curve_window(cw):
                continue
            expanded, cw.open = imgui.begin(cw.title, cw.open)
            self._front_tab(cw.title)
            if expanded:
                guard.guard_of(self).draw(f"curve window {cw.title}", draw_curve_window, self, cw)
            imgui.end()

    def _place_curve_window(self, cw: CurveWindow) -> bool:
        """Dock a curve window: the first time it shows, beside the last curve window shown (or
        a panel of the bottom dock) -- that one's dock node split in two, so two joints' curves
        read side by side -- while each half is at least CURVE_MIN_W wide, else as a tab in
        that window's dock; later, as ``_dock_next`` does in the bottom dock (after a layout
        reset, where ``_arrange_bottom`` puts it).  Windows opened in the same frame are placed
        one a frame.  A docking call that fails logs and docks it as a tab."""
        if cw.id not in self._unplaced or cw.title in self._targets:
            self._unplaced.discard(cw.id)
            return self._dock_next(ui_panels.BOTTOM, cw.title)
        if self._placed_at == imgui.get_frame_count():  # one a frame: the next splits the node this one took
            w = imgui.internal.find_window_by_name(cw.title)
            return w is not None and w.dock_node is not None  # (shown where it is docked meanwhile)
        self._placed_at = imgui.get_frame_count()
        try:
            node = self._bottom_neighbour(cw)
            if node is None:
                if self.scene_only is None and all(o is cw or not o.open for o in self.curves):
                    self._drop_curve_splits()
                if not self._dock_next(ui_panels.BOTTOM, cw.title):
                    return False
            else:
                imgui.set_next_window_dock_id(self._beside(node.id_, node.size.x)[0], imgui.Cond_.always)
        except Exception as exc:  # (the docking API is imgui's internal one)
            self.log(f"curve window placement: {exc}", error=True)
            if not self._dock_next(ui_panels.BOTTOM, cw.title):
                return False
        self._unplaced.discard(cw.id)
        return True

    def _bottom_neighbour(self, cw: CurveWindow):
        """The dock node of the last curve window shown, else of an open panel of the bottom
        dock, else None."""
        titles = [t for t, spec in plugins.PANELS.items()
                  if self.panel_state.get(t) and ui_panels.panel_space(spec.dock) == ui_panels.BOTTOM]
        titles += [o.title for o in self.curves if o.open and o.id not in self._unplaced and o is not cw]
        wins = [imgui.internal.find_window_by_name(t) for t in titles]
        return next((w.dock_node for w in reversed(wins) if w is not None and w.dock_node is not None), None)

    def replace_curve_windows(self) -> None:
        """The open curve windows are about to be closed for others (a project's workspace): the
        new ones open once the dock nodes the old ones held are empty (ImGui lets go of a window
        a frame or two after it was last drawn) and merged back, one beside the other as when
        opened by hand; docked into those nodes they covered each other."""
        if any(cw.open for cw in self.curves) and self.scene_only is None:
            self._clearing = CLEAR_FRAMES

    def _still_clearing(self) -> bool:
        """Whether new curve windows still wait (``replace_curve_windows``); once they do not,
        the bottom dock's empty halves are merged back."""
        self._clearing -= 1
        get = imgui.internal.dock_builder_get_node
        held = [i for i in self._curve_nodes if (n := get(i)) is not None and n.is_leaf_node() and not n.is_empty()]
        if held and self._clearing > 0:
            return True
        self._clearing = 0
        self._drop_curve_splits()
        return False

    def _drop_curve_splits(self) -> None:
        """Once no curve window is open: merge back the bottom dock's empty halves (a split
        whose halves were both closed stays, and the bottom dock's next window would cover the
        scene); halves a panel is docked in stay."""
        dock_id = hello_imgui.get_runner_params().docking_params.dock_space_id_from_name(ui_panels.BOTTOM)
        node = None if dock_id is None else imgui.internal.dock_builder_get_node(dock_id)
        if node is not None and node.is_split_node():
            self._curve_nodes = self._merge_empty_splits(dock_id)

    def _draw_panels(self) -> None:
        """The feature panels (``plugins.PANELS``), each docked as a tab of its space."""
        for title, spec in list(plugins.PANELS.items()):
            if not self.panel_state.get(title):
                continue
            if not self._dock_next(ui_panels.panel_space(spec.dock), title):
                continue
            expanded, keep = imgui.begin(title, True)
            self._front_tab(title)
            if not keep:
                self.panel_state[title] = False
            if expanded:
                self._panel_seen[title] = self.frames_drawn  # (its tab in front: panel_showing)
                if spec.error:
                    imgui.text_colored(imgui.ImVec4(1, .4, .4, 1), spec.error)
                    if imgui.button("retry"):
                        spec.error = None
                elif not guard.guard_of(self).draw(f"panel {title}", spec.fn, self):
                    spec.error = guard.guard_of(self).failing.get(f"panel {title}")
            imgui.end()
        self._redock = max(0, self._redock - 1)
        self._targets = {}  # (a target not taken this frame: its window did not show)

    def toggle_scene_only(self) -> None:
        """View > Scene only (Ctrl+Space): hide the panels, the console and the curve windows so
        the scene fills the window (the transport, menu and status bar stay: the clock is the
        scene's); again: bring back those that were showing."""
        dp = hello_imgui.get_runner_params().docking_params
        if self.scene_only is None:
            docked = [w.label for w in dp.dockable_windows if w.is_visible and w.label != "Transport"]
            panels = [t for t in plugins.PANELS if self.panel_state.get(t) is True]  # (not the widgets' state)
            curves = [cw for cw in self.curves if cw.open]
            self.scene_only = {"docked": docked, "panels": panels, "curves": curves, "front": self.front_tabs()}
            for w in dp.dockable_windows:
                if w.label in docked:
                    w.is_visible = False
            for t in panels:
                self.panel_state[t] = False
            for cw in curves:
                cw.open = False
            return
        hid, self.scene_only = self.scene_only, None
        for w in dp.dockable_windows:
            if w.label in hid["docked"]:
                w.is_visible = True
        for t in hid["panels"]:
            self.panel_state[t] = True
        for cw in hid["curves"]:  # (a closed curve window leaves the list when drawn)
            cw.open = True
        self.curves = hid["curves"] + [cw for cw in self.curves if cw not in hid["curves"]]

    def reset_layout(self) -> None:
        """Put every window back where the default layout has it (View > Reset layout)."""
        front = self.front_tabs() if self.scene_only is None else self.scene_only["front"]
        if self.scene_only is not None:  # and bring back those "Scene only" hid
            self.toggle_scene_only()
        for title in front:  # the tabs in front stay in front
            self._focus_next[title] = FOCUS_FRAMES
        self._arrange, self._refront = True, set(front)  # the bottom dock's windows: _arrange_bottom
        io = imgui.get_io()
        dp = hello_imgui.get_runner_params().docking_params
        ui_panels.apply_layout(self, dp, io.display_size.x, io.display_size.y)
        dp.layout_reset = True
        self._redock = 2
        self._curve_nodes = []  # (the layout is built anew)

    def bring_to_front(self, titles) -> None:
        """These feature panels' tabs to the front of their docks (a project's, as saved); the
        others opened with them do not take it."""
        for t in plugins.PANELS:
            if t in titles:
                self._focus_next[t] = FOCUS_FRAMES
            else:
                self._focus_next.pop(t, None)

    def front_tabs(self) -> list[str]:
        """The titles of the curve windows and feature panels whose tab is in front of its dock."""
        out = []
        for title in [cw.title for cw in self.curves if cw.open] + [t for t in plugins.PANELS if self.panel_open(t)]:
            w = imgui.internal.find_window_by_name(title)
            bar = None if w is None or w.dock_node is None else w.dock_node.tab_bar
            if bar is not None and bar.selected_tab_id == w.tab_id:
                out.append(title)
        return out

    def _load_fonts(self) -> None:
        """The default font, and a monospace one for the console (the columns of help and of
        the tables line up); without it the console uses the default font."""
        hello_imgui.imgui_default_settings.load_default_font_with_font_awesome_icons()
        try:
            self.mono_font = hello_imgui.load_font("fonts/Inconsolata-Medium.ttf", MONO_SIZE)
        except Exception:
            self.mono_font = None

    def console_below(self) -> bool:
        """Whether the layout has the console under the scene (wide) or in the column (the default)."""
        return bool(self.settings.get("console_below", False))

    def set_console_below(self, on: bool) -> None:
        """View > Console under the scene: move the console and lay the windows out again."""
        self.settings["console_below"] = bool(on)
        self.save_settings()
        self.reset_layout()

    def _draw_joint_names(self) -> None:
        e = self.selected_entry()
        if e is None:
            return
        names, pts = self._named_pivots(e)
        px, ok = self.project(pts)
        dl = imgui.get_background_draw_list()
        h = imgui.get_text_line_height()
        boxes = [(float(x) + 4, float(y) - 6, float(x) + 4 + imgui.calc_text_size(n).x, float(y) - 6 + h) if v else None
                 for (x, y), v, n in zip(px, ok, names)]
        kept = apart(boxes)
        for k in kept:
            x0, y0, x1, y1 = boxes[k]
            dl.add_rect_filled(imgui.ImVec2(x0 - 2, y0), imgui.ImVec2(x1 + 2, y1), 0x99000000, 2.0)
            dl.add_text(imgui.ImVec2(x0, y0), 0xFFFFFFFF, names[k])
        self.shown["joint_names"] = [(names[k], tuple(float(v) for v in pts[k])) for k in kept]  # (tests)

    def _named_pivots(self, e) -> tuple[list, np.ndarray]:
        """(names, (N, 3) world points) where each joint's rotation turns: a BVH joint at its own
        position (``io.bvh.joint_points``, End Sites left out); an ASF bone at its start, where
        it hangs from its parent (the hip for lfemur: its end, the knee, is the next bone's)."""
        from ..io.bvh import bvh_layout
        _, _, ends, starts = self.cache.get(e.motion).at(self.store.frame_of(e.name))
        off = self.world_offset(e)
        lay = bvh_layout(e.motion.skeleton)
        if lay is not None:  # (its joints' own points: io.bvh.joint_points without the End Sites)
            return list(lay.names), np.asarray(ends, np.float64)[[lay.points[n] for n in lay.names]] + off
        return list(e.motion.joint_names), np.asarray(starts, np.float64) + off

    def _keyboard(self, io) -> None:
        if imgui.is_key_pressed(imgui.Key.escape, False) and imgui.is_popup_open("", imgui.PopupFlags_.any_popup_id) \
                and imgui.internal.get_top_most_popup_modal() is None:
            imgui.internal.close_popups_except_modals()  # an open menu, combo or context menu (a dialog sees Escape itself)
            return
        if io.want_text_input:
            return
        K = imgui.Key
        if imgui.is_key_pressed(K.space, False):
            self.toggle_scene_only() if io.key_ctrl else self.toggle_play()
        if imgui.is_key_pressed(K.right_arrow):
            self.step(1)
        if imgui.is_key_pressed(K.left_arrow):
            self.step(-1)
        if imgui.is_key_pressed(K.home, False):
            self.go_start()
        if imgui.is_key_pressed(K.end, False):
            self.go_end()
        if imgui.is_key_pressed(K.f, False):
            self.frame_selected()
        if imgui.is_key_pressed(K.a, False) and not io.key_ctrl:
            self.frame_all()
        for key, view in ((K._1, "front"), (K._3, "side"), (K._7, "top"),
                          (K.keypad1, "front"), (K.keypad3, "side"), (K.keypad7, "top")):
            if imgui.is_key_pressed(key, False):
                self.set_view(view)
        if io.key_ctrl and imgui.is_key_pressed(K.z, False):
            self.run("redo" if io.key_shift else "undo")
        if io.key_ctrl and imgui.is_key_pressed(K.o, False):
            self.open_dialog()
        if io.key_ctrl and imgui.is_key_pressed(K.s, False):
            if io.key_shift:
                self.project_ui.open_save_as()
            else:
                self.project_ui.save()
        if imgui.is_key_pressed(K.enter, False) or imgui.is_key_pressed(K.keypad_enter, False):
            self.focus_console()

    def scene_event(self, kind, button, io, delta=(0.0, 0.0)):
        x, y = io.mouse_pos.x, io.mouse_pos.y
        o, d = self.view_ray(x, y)
        return plugins.SceneEvent(kind=kind, button=button, pos=(x, y), ray=(o, d), ground_point=ground_point(o, d),
                                  delta=delta, shift=io.key_shift, ctrl=io.key_ctrl, alt=io.key_alt)

    def _dispatch_tools(self, ev, only=None) -> bool:
        tools = [only] if only is not None else list(plugins.SCENE_TOOLS)
        for fn in tools:
            if getattr(fn, "_mv_disabled", False):
                continue
            try:
                if fn(self, ev):
                    return fn
            except Exception as exc:
                fn._mv_disabled = True
                self.log(plugins.report_error(f"scene tool {getattr(fn, '__name__', fn)}", exc), error=True)
        return None

    def _mouse(self, io) -> None:
        over_ui = io.want_capture_mouse
        pressed = False  # a gesture starts where the button went down: the pointer's move that
        # reached it in the same frame (a slow frame, a jump of the pointer) is no drag
        if self._gesture is None and not over_ui:
            if imgui.is_mouse_double_clicked(0):
                self.pick_at(io.mouse_pos.x, io.mouse_pos.y)
            for b in (0, 1, 2):
                if imgui.is_mouse_clicked(b):
                    ev = self.scene_event("press", b, io)
                    tool = self._dispatch_tools(ev)
                    if tool is None and b == 0 and io.key_ctrl:  # (a torso may be above the horizon)
                        name = self.pick_at(io.mouse_pos.x, io.mouse_pos.y, select=False)
                        if name is not None:
                            self._move = self._grab_character(name, io)
                            tool = "move" if self._move is not None else None
                    self._gesture, pressed = (b, tool), True
                    break
            if io.mouse_wheel and self._gesture is None:
                self.camera.zoom(io.mouse_wheel)
        if self._gesture is not None:
            b, tool = self._gesture
            dx, dy = io.mouse_delta.x, io.mouse_delta.y
            if imgui.is_mouse_down(b):
                if (dx or dy) and not pressed:
                    if tool == "move":
                        self._drag_character(io)
                    elif tool is not None:
                        self._dispatch_tools(self.scene_event("drag", b, io, (dx, dy)), only=tool)
                    elif b == 2 or (b == 0 and io.key_shift) or b == 1:
                        self.camera.pan(dx, dy, self.view_rect[3])
                    else:
                        self.camera.orbit(dx, dy)
            else:
                if tool == "move":
                    self._drop_character()
                elif tool is not None:
                    self._dispatch_tools(self.scene_event("release", b, io), only=tool)
                self._gesture = None

    def _grab_character(self, name: str, io) -> dict | None:
        """A ctrl-drag's start: the character is moved by the floor point under its root, gripped
        where the pointer is (the floor under the pointer on a torso lies far behind the
        character, where a pixel is metres)."""
        e = self.store.motions[name]
        root = self.world_position_at(e)[0]
        px, ok = self.project(np.array([[root[0], 0.0, root[2]]]))
        if not ok[0]:
            return None
        grip = (io.mouse_pos.x - float(px[0, 0]), io.mouse_pos.y - float(px[0, 1]))
        g0 = ground_point(*self.view_ray(float(px[0, 0]), float(px[0, 1])))
        if g0 is None:
            return None
        return {"name": name, "g0": np.array(g0), "grip": grip, "off0": self.world_offset(e).copy()}

    def _drag_character(self, io) -> None:
        mv = self._move
        if mv is None or mv["name"] not in self.store.motions:
            return
        gx, gy = mv["grip"]
        g = ground_point(*self.view_ray(io.mouse_pos.x - gx, io.mouse_pos.y - gy))
        if g is None:
            return
        d = np.array(g) - mv["g0"]
        off = mv["off0"].copy()
        off[0] += d[0]
        off[2] += d[1]
        self.offset_preview[mv["name"]] = off

    def _drop_character(self) -> None:
        """Commit a ctrl-drag as one undoable ``offset`` command."""
        mv, self._move = self._move, None
        if mv is None:
            return
        off = self.offset_preview.pop(mv["name"], None)
        if off is not None and mv["name"] in self.store.motions and np.abs(off - mv["off0"]).max() > 1e-6:
            self.run(["offset", mv["name"], f"{off[0]:.4f}", f"{off[2]:.4f}"])

    def pick_at(self, x: float, y: float, select: bool = True) -> str | None:
        o, d = self.view_ray(x, y)
        chars, names = [], []
        for name, e in self.store.motions.items():
            if e.display.get("visible", True):
                chars.append(CharacterDraw(self.cache.get(e.motion), self.store.frame_of(name),
                                           self.world_offset(e).astype(np.float32), (1, 1, 1)))
                names.append(name)
        hit = pick(chars, names, o, d, tol=max(0.06, self.camera.distance * 0.012))
        if select and hit and hit != self.store.selected:
            self.run(["select", hit])
        return hit

    # ------------------------------------------------------------------ files
    def open_dialog(self) -> None:
        """The system file dialog (portable-file-dialogs: zenity, kdialog...), or the built-in
        'Open files' window when the system has none."""
        import shutil
        import sys
        if sys.platform.startswith("linux") and not any(
                shutil.which(t) for t in ("zenity", "kdialog", "matedialog", "qarma", "yad")):
            self.set_panel_open("_open", True)
            return
        try:
            from imgui_bundle import portable_file_dialogs as pfd
            self._dialog = pfd.open_file("Open ASF/AMC files", str(Path.cwd()),
                                         ["Motion capture (ASF, AMC, BVH), projects", "*.asf *.amc *.bvh *.mvproj *.ASF *.AMC *.BVH",
                                          "All files", "*"],
                                         pfd.opt.multiselect)
        except Exception as exc:
            self.log(f"file dialog unavailable: {exc}", error=True)
            self.set_panel_open("_open", True)

    def _poll_dialog(self) -> None:
        if self._dialog is None:
            return
        try:
            if not self._dialog.ready(0):
                return
            files = self._dialog.result()
        except Exception as exc:
            self.log(f"file dialog failed: {exc}", error=True)
            files = []
        self._dialog = None
        if files:
            self.open_files(list(files))

    def show_curves(self, motion: str, joint: str, dofs) -> CurveWindow:
        """A DOF curve window on ``joint`` of ``motion`` showing ``dofs``, in front: the open one
        already on that motion's joint (or following the selection, when it is selected), else a new one."""
        follows = motion == self.store.selected
        cw = next((c for c in self.curves if c.open and c.joint == joint
                   and (c.motion == motion or (c.motion is None and follows))), None)
        if cw is None:
            cw = self.new_curve_window(motion, joint)
        cw.dofs = set(dofs)
        self._focus_next[cw.title] = FOCUS_FRAMES
        return cw

    def new_curve_window(self, motion: str | None = None, joint: str | None = None) -> CurveWindow:
        """A new DOF curve window, numbered with the lowest number no open window (nor one that
        Scene only hid) has: a project's windows are 1, 2, ... again, as a fresh start's."""
        taken = {c.id for c in self.curves if c.open}
        taken |= {c.id for c in (self.scene_only or {}).get("curves", ())}
        cw = CurveWindow(next(k for k in range(1, len(taken) + 2) if k not in taken), motion, joint or "root")
        self.curves.append(cw)
        self._unplaced.add(cw.id)
        self._bottom_seen.discard(cw.title)  # (a new window under a closed one's title: docked anew)
        self._focus_next[cw.title] = FOCUS_FRAMES
        return cw

    # ------------------------------------------------------------------ runner setup
    def runner_params(self) -> hello_imgui.RunnerParams:
        rp = hello_imgui.RunnerParams()
        rp.app_window_params.window_title = TITLE
        self._window_geometry(rp.app_window_params.window_geometry)
        rp.app_window_params.restore_previous_geometry = False
        rp.ini_folder_type = hello_imgui.IniFolderType.absolute_path
        rp.ini_filename = str(config.ini_path())
        rp.imgui_window_params.default_imgui_window_type = \
            hello_imgui.DefaultImGuiWindowType.provide_full_screen_dock_space
        rp.imgui_window_params.enable_viewports = False
        rp.imgui_window_params.show_menu_bar = True
        rp.imgui_window_params.show_menu_app = False
        rp.imgui_window_params.show_menu_view_themes = False
        rp.imgui_window_params.show_menu_view = False
        rp.imgui_window_params.show_status_bar = True
        rp.imgui_window_params.show_status_fps = False
        rp.imgui_window_params.background_color = imgui.ImVec4(*SceneRenderer.CLEAR, 1.0)
        rp.docking_params.main_dock_space_node_flags = imgui.DockNodeFlags_.passthru_central_node
        if int(self.settings.get("layout", 0)) < ui_panels.LAYOUT_VERSION:
            rp.docking_params.layout_condition = hello_imgui.DockingLayoutCondition.application_start
            self.settings["layout"] = ui_panels.LAYOUT_VERSION  # an older saved layout gives way once
        # frames a second while nothing moves (input, a remote command and playing wake it): at 10
        # an idle viewer took half a core under a software renderer (4: a fifth)
        rp.fps_idling.fps_idle = IDLE_FPS
        try:
            rp.renderer_backend_options.open_gl_options = hello_imgui.OpenGlOptions()
            rp.renderer_backend_options.open_gl_options.anti_aliasing_samples = int(self.settings.get("msaa", 0))
        except Exception:
            pass
        ui_panels.setup_docking(self, rp)
        guard.guard_windows(self, rp)
        rp.callbacks.post_init = self.post_init
        rp.callbacks.load_additional_fonts = self._load_fonts
        rp.callbacks.custom_background = self.custom_background
        rp.callbacks.show_gui = self.show_gui
        rp.callbacks.show_menus = guard.guard_of(self).wrap("menus", lambda: ui_panels.show_menus(self))
        rp.callbacks.show_status = guard.guard_of(self).wrap("status bar", lambda: ui_panels.show_status(self))
        rp.callbacks.before_exit = self.before_exit
        rp.callbacks.confirm_exit = self.project_ui.request_exit
        rp.callbacks.before_swap = self.before_swap
        self._rp = rp  # keep it alive
        return rp

    def _window_geometry(self, g) -> None:
        """Maximized on the monitor's work area, or the size the window had when it closed."""
        area = display_work_area()
        if area is None:
            raise NoDisplayError(NO_DISPLAY)
        x, y, w, h = area
        g.window_size_measure_mode = hello_imgui.WindowSizeMeasureMode.screen_coords
        g.position_mode = hello_imgui.WindowPositionMode.from_coords
        g.position = (x, y)
        ws = self.settings.get("window_size")
        if ws and not self.settings.get("window_maximized"):
            g.size = (min(int(ws[0]), w), min(int(ws[1]), h))
        else:
            g.size = (w, h)
            g.window_size_state = hello_imgui.WindowSizeState.maximized

    @staticmethod
    def addons() -> immapp.AddOnsParams:
        return immapp.AddOnsParams(with_implot=True)

    def run_forever(self) -> int:
        import signal
        import threading
        rp = self.runner_params()
        if threading.current_thread() is threading.main_thread():
            def _quit(signum, frame):  # close cleanly (layout, settings, remote file) on Ctrl+C / SIGTERM
                self.exit_signalled = True  # (unsaved work is kept for the next start: before_exit)
                rp.app_shall_exit = True
            for sig in (signal.SIGINT, signal.SIGTERM):
                try:
                    signal.signal(sig, _quit)
                except (ValueError, OSError):
                    pass
        immapp.run(rp, self.addons())
        return 0
