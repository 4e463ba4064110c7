"""Projects in the viewer: save (Ctrl+S) and save-as, the title bar with the project's name and
an unsaved-changes mark, asking before closing with unsaved changes, the view (camera, clock)
kept in the project, and crash recovery.

Recovery: while the document has unsaved changes the viewer writes it ``AUTOSAVE_QUIET_S``
after each change (at least every ``AUTOSAVE_S`` while it keeps changing) to
``$XDG_STATE_HOME/mocapviewer/recovery-PID.mvproj`` (an ordinary project file); a clean exit
deletes it.  At start, the newest recovery file of a viewer that is no longer
running is offered: restore it (the document comes back with unsaved changes, under its own
project's name) or discard it.  Everything that changes the document still goes through
console commands (``save_project``, ``open_project``).
"""
from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
from imgui_bundle import hello_imgui, imgui

from ..io.errors import display
from ..store import project as pj
from . import plugins

MAX_CURVE_WINDOWS = 16  # a project's workspace opens at most this many curve windows

AUTOSAVE_QUIET_S = 1.0  # the recovery file is written once the document has not changed for this long
AUTOSAVE_S = 30.0  # ... and at least this often while it keeps changing (a long drag)
TITLE = "mocapviewer"


def state_dir() -> Path:
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    d = Path(base) / "mocapviewer"
    d.mkdir(parents=True, exist_ok=True)
    return d


def recovery_path(pid: int | None = None) -> Path:
    return state_dir() / f"recovery-{os.getpid() if pid is None else pid}.mvproj"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def orphaned_recovery() -> Path | None:
    """The newest recovery file left by a viewer that is no longer running, or None."""
    found = []
    for p in state_dir().glob("recovery-*.mvproj"):
        try:
            pid = int(p.stem.split("-", 1)[1])
        except ValueError:
            continue
        if pid != os.getpid() and not _alive(pid):
            found.append((p.stat().st_mtime, p))
    return max(found)[1] if found else None


RECOVERY_PEEK_BYTES = 32 << 20  # a recovery file larger than this is offered without its contents said


def _recovered_what(path: Path) -> str | None:
    """What a recovery file holds, in words: "walk.mvproj (in /data), 3 motions", or None
    when it cannot be read (the prompt then says "an untitled document")."""
    import json
    try:
        if path.stat().st_size > RECOVERY_PEEK_BYTES:  # (read whole at the start: not a large one)
            return None
        d = json.loads(path.read_text(encoding="utf-8"))
        proj = d.get("view", {}).get("project_path")
        names = [m.get("name") for m in d.get("motions", []) if isinstance(m, dict)]
    except (OSError, ValueError, AttributeError):
        return None
    where = f"{Path(proj).name} (in {Path(proj).parent})" if isinstance(proj, str) and proj else "an untitled document"
    shown = ", ".join(str(n) for n in names[:3]) + (", ..." if len(names) > 3 else "")
    return f"{where}: {len(names)} motion(s){': ' + shown if names else ''}"


def default_folder(store, recent) -> str:
    """Where an untitled project is offered to be saved: the folder of the latest project in
    the recent files, else of the first motion's file where it can be written to, else the
    home folder (not the folder the viewer was started from: often the program's own)."""
    for entry in recent or ():
        if len(entry) == 1 and entry[0].lower().endswith(pj.SUFFIX) and os.path.isdir(os.path.dirname(entry[0])):
            return os.path.dirname(entry[0])
    for e in store.motions.values():
        f = e.files.amc or e.files.bvh
        if f and os.access(os.path.dirname(f), os.W_OK):
            return os.path.dirname(f)
    return os.path.expanduser("~")


def window_title(store) -> str:
    """``name.mvproj * - mocapviewer``: the project (or "untitled"), a star while unsaved."""
    name = display(Path(store.project_path).name) if store.project_path else "untitled"
    return f"{name}{' *' if store.dirty else ''} - {TITLE}"


class ProjectUI:
    """The project state the viewer keeps (no document data: paths, timers, open dialogs)."""

    def __init__(self, app):
        self.app = app
        self.title = None
        self.last_autosave = time.monotonic()
        self.autosaved_doc = None
        self.seen_doc, self.changed_at = None, self.last_autosave  # the document last seen, and since when
        self.save_as_open = False
        self.save_as_path = ""
        self.save_as_error: str | None = None  # why the last Save there was refused (shown in it)
        self.after_save = None  # what a Save as... started from the unsaved-changes question does once saved
        self.motion_as: tuple | None = None  # (motion name, path) while "Save motion as" is open
        self.motion_error: str | None = None  # why the last Save there was refused (shown in it)
        self.confirm: tuple | None = None  # ("exit", None) or ("open", PATH): waits for the unsaved-changes answer
        self.offer: Path | None = None
        self.offer_of: str | None = None  # what the recovery file offered holds, in words
        self.recovered_from: str | None = None
        self.view_applied = False
        self.foreign_panels: list[str] = []  # a project's panels this build lacks, kept for its next save
        self._state_failed: set[str] = set()  # panels whose choices could not be kept (said once)

    # ------------------------------------------------------------ saving
    def save(self) -> bool:
        """Ctrl+S: to the project's file, or ask for one (save-as)."""
        if self.app.store.project_path:
            return bool(self.app.run(["save_project", self.app.store.project_path]).get("ok"))
        self.open_save_as()
        return False

    def open_save_as(self) -> None:
        store = self.app.store
        self.save_as_path = store.project_path or str(Path(default_folder(store, self.app.recent)) / "untitled.mvproj")
        self.save_as_open, self.save_as_error = True, None

    def _save_as_window(self) -> None:
        if not self.save_as_open:
            return
        self.save_as_path, done = _path_dialog("Save project as", "Project file (.mvproj):", "##save_as_path",
                                               self.save_as_path, self.save_as_error, 520, self._save_project_to)
        if done == "saved":
            self.save_as_open = False
            then, self.after_save = self.after_save, None
            if then is not None:
                then()
        elif done == "cancelled":
            self.save_as_open, self.after_save = False, None

    def _save_project_to(self, path: str) -> bool:
        path = path.strip()
        if path and not path.lower().endswith(pj.SUFFIX):
            path += pj.SUFFIX
        res = self.app.run(["save_project", os.path.expanduser(path)])
        self.save_as_error = None if res.get("ok") else res.get("error")
        return bool(res.get("ok"))

    def open_save_motion(self) -> None:
        """File > Save motion as: the selected motion (edits applied) as AMC (its ASF beside it
        where needed) or BVH, through the console's ``save``; offered beside its source, as
        NAME_edited (a BVH-born motion as .bvh: it keeps its own hierarchy)."""
        e = self.app.selected_entry()
        if e is None:
            return
        src = e.amc_path or e.bvh_path or ""
        folder = Path(src).parent if src else Path.cwd()
        suffix = ".bvh" if e.bvh_path else ".amc"
        self.motion_as = (e.name, str(folder / f"{Path(e.name).stem}_edited{suffix}"))
        self.motion_error = None

    def _save_motion_window(self) -> None:
        if self.motion_as is None:
            return
        name, path = self.motion_as

        def save(p: str) -> bool:
            res = self.app.run(["save", name, os.path.expanduser(p.strip())])
            self.motion_error = None if res.get("ok") else res.get("error")
            return bool(res.get("ok"))
        path, done = _path_dialog("Save motion as", f"Save {display(name)} with its edits, as .amc (its .asf "
                                  "beside it) or .bvh:", "##save_motion_path", path, self.motion_error, 560, save)
        self.motion_as = None if done else (name, path)
        if done == "cancelled":
            self.motion_error = None

    # ------------------------------------------------------------ closing, opening another project
    def request_exit(self) -> bool:
        """hello_imgui's confirm_exit (and File > Quit): True closes now; with unsaved changes
        it asks first (a modal next frame) and says no."""
        if not self._unsaved():
            return True
        self.confirm = ("exit", None)
        return False

    def open(self, path: str) -> None:
        """Open a project in place of the document (the Open box, a dropped file, File >
        Recent); with unsaved changes it asks first: Save, Don't save or Cancel."""
        if self._unsaved():
            self.confirm = ("open", path)
        else:
            self._open(path)

    def _unsaved(self) -> bool:
        return self.app.store.has_unsaved_work()

    def _open(self, path: str, discard: bool = False) -> None:
        self.app.run(["open_project", path] + (["discard"] if discard else []))

    def _exit(self) -> None:
        self.confirm = None
        hello_imgui.get_runner_params().app_shall_exit = True

    def _go_on(self, what: tuple) -> None:
        """What the unsaved-changes question held back, once saved or not to be saved."""
        self.confirm = None
        if what[0] == "exit":
            self._exit()
        else:
            self._open(what[1], discard=True)

    def _confirm_window(self) -> None:
        if self.confirm is None:
            return
        what = self.confirm
        imgui.open_popup("Unsaved changes")
        if imgui.begin_popup_modal("Unsaved changes", None, imgui.WindowFlags_.always_auto_resize)[0]:
            store = self.app.store
            name = Path(store.project_path).name if store.project_path else "this untitled document"
            doing = "closing" if what[0] == "exit" else f"opening {Path(what[1]).name}"
            imgui.text(display(f"Save the changes to {name} before {doing}?"))
            last = store.undo_label()
            if last:
                imgui.text_disabled(display(f"last change: {last}"))
            if imgui.button("Save"):
                imgui.close_current_popup()
                self.confirm = None
                if not store.project_path:  # untitled: Save as... first, then go on once it saved
                    self.after_save = lambda: self._go_on(what)
                    self.open_save_as()
                elif self.save():
                    self._go_on(what)
            imgui.same_line()
            if imgui.button("Don't save"):
                imgui.close_current_popup()
                self._go_on(what)
            imgui.same_line()
            if imgui.button("Cancel") or imgui.is_key_pressed(imgui.Key.escape):
                self.confirm = None
                imgui.close_current_popup()
            imgui.end_popup()

    def clean_exit(self, signalled: bool = False) -> None:
        """At a normal exit: the recovery file goes (nothing is lost that the user kept).  At an
        exit asked by a signal (SIGTERM at a logout, Ctrl+C: no one answered the unsaved-changes
        question) unsaved work is written to it now and kept, for the next start to offer."""
        if signalled and self.app.store.has_unsaved_work():
            self.last_autosave, self.autosaved_doc = -1e18, None  # (due now)
            self._autosave()
            return
        try:
            recovery_path().unlink()
        except OSError:
            pass

    # ------------------------------------------------------------ recovery
    def startup(self) -> None:
        self.offer = orphaned_recovery()
        self.offer_of = None if self.offer is None else _recovered_what(self.offer)

    def _autosave(self) -> None:
        store = self.app.store
        now = time.monotonic()
        if not store.dirty:
            self.clean_exit()
            self.autosaved_doc = None
            return
        if store.doc is not self.seen_doc:
            self.seen_doc, self.changed_at = store.doc, now
        if store.doc is self.autosaved_doc or (now - self.changed_at < AUTOSAVE_QUIET_S
                                               and now - self.last_autosave < AUTOSAVE_S):
            return
        self.last_autosave = now
        store.view["project_path"] = store.project_path
        try:
            pj.save_project(store, str(recovery_path()))
            self.autosaved_doc = store.doc
        except Exception as exc:  # noqa: BLE001 - recovery must never disturb the work itself
            self.app.log(f"recovery save failed: {str(exc).splitlines()[0]}", error=True)

    def _recovery_window(self) -> None:
        if self.offer is None:
            return
        imgui.open_popup("Recover unsaved work")
        if imgui.begin_popup_modal("Recover unsaved work", None, imgui.WindowFlags_.always_auto_resize)[0]:
            when = time.strftime("%Y-%m-%d %H:%M", time.localtime(self.offer.stat().st_mtime))
            imgui.text(f"The viewer closed with unsaved changes ({when}):")
            imgui.text(display(self.offer_of or "an untitled document"))
            imgui.text("Restore them?")
            if imgui.button("Restore"):
                self.restore(self.offer)
                self.offer = None
                imgui.close_current_popup()
            imgui.same_line()
            if imgui.button("Discard"):
                try:
                    self.offer.unlink()
                except OSError:
                    pass
                self.offer = None
                imgui.close_current_popup()
            imgui.end_popup()

    def restore(self, path: Path) -> None:
        """Open a recovery file: the document comes back unsaved, under its project's name."""
        store = self.app.store
        if not self.app.run(["open_project", str(path), "discard"]).get("ok"):
            return
        original = store.view.get("project_path")
        store.project_path = original if isinstance(original, str) else None
        store.mark_unsaved()
        self.recovered_from = str(path)
        try:
            path.unlink()
        except OSError:
            pass
        self.app.log(f"restored the unsaved work of {store.project_path or 'an untitled document'}")

    # ------------------------------------------------------------ every frame
    def frame(self) -> None:
        self._keep_view()
        self._title()
        self._autosave()
        self._recovery_window()
        self._confirm_window()
        self._save_as_window()
        self._save_motion_window()

    def _keep_view(self) -> None:
        app = self.app
        cam = app.camera
        app.store.view["camera"] = {"target": [float(v) for v in cam.target], "distance": float(cam.distance),
                                    "yaw": float(cam.yaw), "pitch": float(cam.pitch)}
        # the workspace too: the feature panels open, the DOF curve windows (what each shows);
        # under Scene only, those it hid (it is a passing view); a project's panels this build
        # lacks (a plugin not installed here) are kept as they came
        hidden = app.scene_only
        panels = [t for t in plugins.PANELS if app.panel_open(t)] if hidden is None else list(hidden["panels"])
        windows = [cw for cw in app.curves if cw.open] + (list(hidden["curves"]) if hidden is not None else [])
        front = app.front_tabs() if hidden is None else hidden.get("front", [])
        app.store.view["workspace"] = {
            "panels": panels + [t for t in self.foreign_panels if t not in panels],
            "front": [t for t in front if t in plugins.PANELS],  # the feature tabs in front of their docks
            "curves": [{"motion": cw.motion, "joint": (cw.wanted or (cw.joint,))[0],  # (the joint chosen)
                        "dofs": sorted(cw.wanted[1] if cw.wanted else cw.dofs), "normalize": cw.normalize}
                       for cw in windows],
            "panel_state": self._panel_states()}

    def _panel_states(self) -> dict:
        """Each feature panel's own choices (``plugins.panel(state=...)``); one that fails is left
        out, said once (this runs every frame with ``_keep_view``)."""
        out = {}
        for title, spec in plugins.PANELS.items():
            if spec.state is not None:
                try:
                    out[title] = spec.state[0](self.app)
                except Exception as exc:  # noqa: BLE001 - a panel's slip costs its own choices only
                    if title not in self._state_failed:
                        self._state_failed.add(title)
                        self.app.log(f"{title}: its choices were not kept: {exc}", error=True)
        return out

    def apply_view(self) -> None:
        """After a project opened: its camera, and its workspace (``_apply_workspace``)."""
        try:
            self._apply_workspace(self.app.store.view.get("workspace"))
        except Exception as exc:  # (read with care; a slip here must not cost the camera)
            self.app.log(f"the project's panels and curve windows were left as they were: {exc}", error=True)
        c = self.app.store.view.get("camera")
        if not isinstance(c, dict):
            return
        try:
            cam = self.app.camera
            cam.target = np.array([float(v) for v in c["target"]][:3])
            cam.distance, cam.yaw, cam.pitch = float(c["distance"]), float(c["yaw"]), float(c["pitch"])
        except (KeyError, TypeError, ValueError):
            return
        self.app._framed_once = True
        self.view_applied = True

    def _apply_workspace(self, ws) -> None:
        """The panels and DOF curve windows a project was saved with, in place of the ones open:
        a window of a motion the project does not hold is left out (one saved following the
        selection follows it); under Scene only they wait for it to end.  A project with no
        workspace (saved headless) keeps the panels, and closes the windows of motions it lacks.
        Anything malformed is left out (a project from elsewhere)."""
        app = self.app
        motions = app.store.motions
        if not isinstance(ws, dict):
            for cw in app.curves:
                if cw.motion is not None and cw.motion not in motions:
                    cw.open = False
            return
        panels = [t for t in ws.get("panels") or () if isinstance(t, str)] if isinstance(ws.get("panels"), list) else []
        self.foreign_panels = [t for t in panels if t not in plugins.PANELS]
        hidden = app.scene_only
        for title in plugins.PANELS:
            app.set_panel_open(title, title in panels and hidden is None)
        front = ws.get("front") if isinstance(ws.get("front"), list) else []
        if hidden is None:
            app.bring_to_front([t for t in front if isinstance(t, str) and t in panels])
        app.replace_curve_windows()
        for cw in app.curves:
            cw.open = False
        made = []
        for c in (ws.get("curves") if isinstance(ws.get("curves"), list) else [])[:MAX_CURVE_WINDOWS]:
            motion = c.get("motion") if isinstance(c, dict) else 0
            if not (motion is None or (isinstance(motion, str) and motion in motions)):
                continue
            joint = c.get("joint") if isinstance(c.get("joint"), str) else "root"
            cw = app.new_curve_window(motion, joint)
            dofs = c.get("dofs")
            cw.dofs = {d for d in dofs if isinstance(d, str)} if isinstance(dofs, list) else set()
            cw.normalize = c.get("normalize") is True
            made.append(cw)
        if hidden is not None:  # shown when Scene only ends (it reopens what it holds)
            for cw in made:
                cw.open = False
            hidden["panels"], hidden["curves"] = [t for t in plugins.PANELS if t in panels], made
        states = ws.get("panel_state") if isinstance(ws.get("panel_state"), dict) else {}
        for title, d in states.items():
            spec = plugins.PANELS.get(title)
            if spec is not None and spec.state is not None and isinstance(d, dict):
                try:
                    spec.state[1](app, d)
                except Exception as exc:  # noqa: BLE001 - as keeping
                    app.log(f"{title}: its choices in the project were left out: {exc}", error=True)

    def _title(self) -> None:
        t = window_title(self.app.store)
        if t == self.title:
            return
        self.title = t
        try:
            import glfw
            from imgui_bundle import glfw_utils
            glfw.set_window_title(glfw_utils.glfw_window_hello_imgui(), t)
        except Exception:  # noqa: BLE001 - no window (tests of the logic): the text is still kept
            pass


def _path_dialog(title: str, prompt: str, field: str, path: str, error: str | None, width: float,
                 save) -> tuple[str, str | None]:
    """A save dialog (a modal popup): a prompt, the path box, the last refusal, Save (or Enter)
    and Cancel (or Escape); ``save(path)`` runs the save and says whether it was done.  Returns
    (the path as typed, "saved" / "cancelled" when the dialog closed this frame, else None)."""
    imgui.open_popup(title)
    done = None
    if imgui.begin_popup_modal(title, None, imgui.WindowFlags_.always_auto_resize)[0]:
        imgui.text(prompt)
        imgui.set_next_item_width(width)
        # (a click selects the offered path, so what is typed replaces it, as in the Open box)
        entered, path = imgui.input_text(field, path, imgui.InputTextFlags_.enter_returns_true
                                         | imgui.InputTextFlags_.auto_select_all)
        _refusal(error)
        if (imgui.button("Save") or entered) and save(path):
            done = "saved"
        imgui.same_line()
        if (imgui.button("Cancel") or imgui.is_key_pressed(imgui.Key.escape)) and done is None:
            done = "cancelled"
        if done:
            imgui.close_current_popup()
        imgui.end_popup()
    return path, done


def _refusal(error: str | None) -> None:
    """A save dialog's last refusal, in it (its first line: the usage line is the console's)."""
    if error:
        imgui.push_text_wrap_pos(imgui.get_cursor_pos_x() + 560)
        imgui.text_colored(imgui.ImVec4(1.0, 0.45, 0.4, 1.0), display(error.split("\n")[0]))
        imgui.pop_text_wrap_pos()
