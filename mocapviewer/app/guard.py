"""The GUI never dies of a panel.

Every panel, curve window, popup, menu and remote command runs inside ``Guard.draw`` (or
``Guard.call``).  Before it runs, ImGui's stacks are noted (``ErrorRecoveryState``: windows,
child windows, tables, IDs, styles, popups, groups...); afterwards, whether it returned or
raised, they are put back as they were (``End``/``EndChild``/``EndTable``/``PopID``...), so a
panel that raises halfway never leaves a ``Begin`` without its ``End`` (which ImGui turns into
an assertion that ends the app).  The error is said once per place in the console and in a
popup; the panel shows it in its own window while it keeps failing.
"""
from __future__ import annotations

import os
import traceback

from imgui_bundle import imgui

from ..io.errors import one_line

POPUP = "Something went wrong###guard"
MAX_MESSAGE = 300


def _flags(io, on: bool | None = None):
    """ImGui's error-recovery reporting (assert, debug log, tooltip): read, or all set to ``on``."""
    names = ("config_error_recovery_enable_assert", "config_error_recovery_enable_debug_log",
             "config_error_recovery_enable_tooltip")
    old = tuple(getattr(io, n) for n in names)
    if on is not None:
        for n in names:
            setattr(io, n, on)
    return names, old


def _sizes(state) -> tuple:
    return tuple(getattr(state, n) for n in dir(state) if n.startswith("size_of_"))


def snapshot():
    """ImGui's stacks now, the current table and tab bar (the sizes do not show them) and
    whether the current window is appending to its menu bar (hello_imgui's menus callback)."""
    st = imgui.internal.ErrorRecoveryState()
    imgui.internal.error_recovery_store_state(st)
    w = imgui.internal.get_current_window()
    return st, _open_things(), bool(w is not None and w.dc.menu_bar_appending)


def _open_things() -> tuple:
    ctx = imgui.get_current_context()
    if ctx is None:
        return None, None
    table, tab_bar = ctx.current_table, ctx.current_tab_bar
    return (table.id_ if table is not None else None), (tab_bar.id_ if tab_bar is not None else None)


def _pop_ids_inside_table() -> None:
    """IDs pushed inside the current window's table (a row's push_id): ImGui's EndTable wants the
    table's own ID on top, and its recovery closes tables before it pops IDs."""
    t, w = imgui.internal.get_current_table(), imgui.internal.get_current_window()
    if t is None or w is None or t.inner_window is None or t.inner_window.id_ != w.id_:
        return
    own = imgui.internal.table_get_instance_id(t, t.instance_current)
    while len(w.id_stack) > 1 and w.id_stack[len(w.id_stack) - 1] != own:
        imgui.pop_id()


def _close_windows(depth: int) -> None:
    """End the child windows and windows opened above ``depth`` (tables first, their row IDs
    first of all), one level at a time."""
    ctx = imgui.get_current_context()
    for _ in range(256):
        if len(ctx.current_window_stack) <= depth:
            return
        _pop_ids_inside_table()
        w, t = imgui.internal.get_current_window(), imgui.internal.get_current_table()
        if w.flags & imgui.WindowFlags_.child_window:
            if t is not None and t.inner_window is not None and t.inner_window.id_ == w.id_:
                imgui.end_table()
            else:
                imgui.end_child()
        else:
            imgui.end()


def restore(snap) -> bool:
    """Put ImGui's stacks back to a snapshot; True when something had been left open."""
    st, things, menu_bar = snap
    now = imgui.internal.ErrorRecoveryState()
    imgui.internal.error_recovery_store_state(now)
    if _sizes(now) == _sizes(st) and _open_things() == things:
        return False
    io = imgui.get_io()
    names, old = _flags(io, False)  # recovering on purpose: no assertion, no log, no tooltip
    try:
        try:
            _close_windows(st.size_of_window_stack)
            if _open_things()[0] != things[0]:
                _pop_ids_inside_table()
        except RuntimeError:  # an ImGui assertion on the way: ImGui's own recovery finishes the job
            pass
        w = imgui.internal.get_current_window()
        keep = menu_bar and w is not None and w.dc.menu_bar_appending
        if keep:  # ImGui would close the menu bar its caller opened (it closes the window's whole state)
            w.dc.menu_bar_appending = False
        try:
            imgui.internal.error_recovery_try_to_recover_state(st)
        finally:
            if keep:
                w.dc.menu_bar_appending = True
    finally:
        for n, v in zip(names, old):
            setattr(io, n, v)
    return True


def _where_raised(exc: BaseException | None) -> str:
    """`` (at FILE:LINE in FUNCTION)`` of the innermost frame of the error's traceback."""
    frames = traceback.extract_tb(exc.__traceback__) if exc is not None else []
    if not frames:
        return ""
    f = frames[-1]
    return f" (at {os.path.basename(f.filename)}:{f.lineno} in {f.name})"


class Guard:
    """Runs the GUI's parts so that none of them can end the app (see the module doc)."""

    def __init__(self, log=None):
        self.log = log or (lambda text, error=True: None)
        self.failing: dict[str, str] = {}  # place -> its error while it keeps failing
        self.pending: list[str] = []  # errors the popup has still to show
        self.shown: str | None = None  # the error the popup shows
        self.count = 0  # errors caught so far (tests)

    def draw(self, where: str, fn, *args) -> bool:
        """Call ``fn(*args)`` inside the current window; on an error put ImGui's stacks back,
        report it and show it in the window.  Returns True when ``fn`` ran cleanly."""
        snap = snapshot()
        try:
            fn(*args)
        except Exception as exc:  # noqa: BLE001 - the point: nothing a panel raises ends the app
            restore(snap)
            self.report(where, exc)
            imgui.text_colored(imgui.ImVec4(1, .4, .4, 1), self.failing[where])
            return False
        if restore(snap):
            self.report(where, None)
            return False
        self.failing.pop(where, None)
        return True

    def call(self, where: str, fn, *args):
        """``fn(*args)`` outside any window (a remote command, a menu action): its result, or
        None after reporting the error."""
        snap = snapshot()
        try:
            result = fn(*args)
        except Exception as exc:  # noqa: BLE001
            restore(snap)
            self.report(where, exc)
            return None
        if restore(snap):
            self.report(where, None)
        else:
            self.failing.pop(where, None)
        return result

    def wrap(self, where: str, fn):
        """``fn`` as a callback that draws through ``draw`` (hello_imgui's dockable windows, menus)."""
        def guarded():
            self.draw(where, fn)
        guarded.__wrapped__ = fn
        return guarded

    def report(self, where: str, exc: BaseException | None) -> None:
        """Say an error in the console and the popup, once per place and message."""
        self.count += 1
        what = ("it left ImGui's stack open (a Begin without its End)" if exc is None
                else f"{type(exc).__name__}: {exc}")
        msg = one_line(f"{where}: {what}")
        msg = msg if len(msg) <= MAX_MESSAGE else msg[:MAX_MESSAGE] + "..."
        if self.failing.get(where) == msg:
            return
        self.failing[where] = msg
        self.log(f"error in {msg}" + _where_raised(exc), error=True)
        if msg not in self.pending and msg != self.shown:
            self.pending.append(msg)

    def draw_popup(self) -> None:
        """The error popup (call once per frame, outside any window): a small window in front,
        not modal, so the rest of the viewer stays usable; OK shows the next error, if any."""
        if self.shown is None and self.pending:
            self.shown = self.pending.pop(0)
        if self.shown is None:
            return
        vp = imgui.get_main_viewport()
        imgui.set_next_window_pos(imgui.ImVec2(vp.work_pos.x + vp.work_size.x * 0.5, vp.work_pos.y + 40),
                                  imgui.Cond_.always, imgui.ImVec2(0.5, 0.0))
        imgui.set_next_window_size(imgui.ImVec2(520, 0), imgui.Cond_.always)
        flags = (imgui.WindowFlags_.no_docking | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_saved_settings
                 | imgui.WindowFlags_.no_focus_on_appearing | imgui.WindowFlags_.always_auto_resize
                 | imgui.WindowFlags_.no_move)
        imgui.begin(POPUP, None, flags)
        imgui.text_colored(imgui.ImVec4(1, .45, .4, 1), "A part of the viewer failed; the rest goes on:")
        imgui.push_text_wrap_pos(500)
        imgui.text_unformatted(self.shown)
        imgui.pop_text_wrap_pos()
        imgui.text_disabled("The console has the details." + (f" ({len(self.pending)} more)" if self.pending else ""))
        if imgui.button("OK", imgui.ImVec2(120, 0)):
            self.shown = None
        imgui.end()


def guard_of(app) -> Guard:
    """The app's guard (made on first use; its errors go to the app's console)."""
    g = app.__dict__.get("_guard")
    if g is None:
        g = app.__dict__["_guard"] = Guard(lambda text, error=True: app.log(text, error=error))
    return g


def run_remote(app, line, cwd: str | None = None) -> dict:
    """A command from ``mocapviewer send``, run like a typed one but through the guard: a
    failure anywhere (the console's echo, the load popup) is an error answer, never the end.
    Its relative paths are in the sender's folder ``cwd``."""
    with app.ctx.in_folder(cwd):
        res = guard_of(app).call("remote command", app.run, line)
    if res is None:
        where = guard_of(app).failing.get("remote command", "remote command: failed")
        return {"command": one_line(str(line))[:200], "ok": False, "error": f"internal error in {where}"}
    return res


def guard_windows(app, rp) -> None:
    """Put hello_imgui's dockable windows (Motions, Transport, Console) inside the guard; a
    window that makes its own Begin/End (``call_begin_end`` off) is guarded from outside."""
    g = guard_of(app)
    for w in rp.docking_params.dockable_windows:
        fn = w.gui_function
        if w.call_begin_end:
            w.gui_function = g.wrap(f"window {w.label}", fn)
        else:
            w.gui_function = (lambda fn=fn, where=f"window {w.label}": g.call(where, fn))
