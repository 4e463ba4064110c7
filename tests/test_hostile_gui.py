"""The viewer under hostile input (issue #19), driven with the ImGui Test Engine under Xvfb: a
failure injected into each panel in turn, a remote message with a lone surrogate, a file name
that is not UTF-8.  Each time the app keeps drawing, the error is said in the console and the
error popup, and the part that failed draws again once it stops failing."""
from __future__ import annotations

import importlib.util
import os
import shutil
import threading

import pytest

from conftest import ASSETS
from test_gui_viewer import run_app, type_command

pytestmark = pytest.mark.skipif(importlib.util.find_spec("imgui_bundle") is None, reason="imgui-bundle is not installed")

A07 = str(ASSETS / "07.asf")
M1 = str(ASSETS / "07_01.amc")
M2 = str(ASSETS / "07_02.amc")


def _failing(target, name, fn, calls):
    """``fn``, except while ``target["name"] == name``: then it opens a child window, a table, an
    ID and a colour and raises halfway, as a panel with a bug does."""
    def draw(*args, **kw):
        calls[name] = calls.get(name, 0) + 1
        if target["name"] == name:
            from imgui_bundle import imgui
            imgui.begin_child(f"injected {name}")
            imgui.begin_table("injected table", 2)
            imgui.table_next_column()
            imgui.push_id("injected")
            imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1, 0, 0, 1))
            raise RuntimeError(f"injected into {name}")
        return fn(*args, **kw)
    return draw


def test_gui_survives_a_failure_in_every_panel(xdisplay, user_dirs, monkeypatch):
    from mocapviewer.app import plugins, ui_panels, viewer
    from mocapviewer.app.guard import guard_of
    app = viewer.App([(A07, M1), (A07, M2)], remote=False, open_panels=False)
    target, calls = {"name": None}, {}
    own = ["draw_motions", "draw_transport", "draw_console", "draw_popups", "show_menus", "show_status"]
    for name in own:
        monkeypatch.setattr(ui_panels, name, _failing(target, name, getattr(ui_panels, name), calls))
    monkeypatch.setattr(viewer, "draw_curve_window", _failing(target, "curves", viewer.draw_curve_window, calls))
    feature = list(plugins.PANELS)
    for title in feature:
        spec = plugins.PANELS[title]
        monkeypatch.setattr(spec, "fn", _failing(target, title, spec.fn, calls))
    report = {}

    def inject(ctx, name, show=None):
        """Make ``name`` fail for a few frames, then let it work again; record what happened."""
        g = guard_of(app)
        if show:
            show()
        for _ in range(20):  # until the part draws (a tab comes to the front a few frames after opening)
            n = calls.get(name, 0)
            ctx.yield_(1)
            if calls.get(name, 0) > n:
                break
        errors, frames, lines = g.count, app.frames_drawn, len(app.console.lines)
        target["name"] = name
        ctx.yield_(4)
        target["name"] = None
        popup = g.shown
        for spec in plugins.PANELS.values():
            spec.error = None  # the feature panel's "retry"
        n = calls.get(name, 0)
        ctx.yield_(4)
        report[name] = {"caught": g.count - errors, "frames": app.frames_drawn - frames,
                        "logged": [t for t, k in app.console.lines[lines:] if k == "err"], "popup": popup,
                        "draws_again": calls.get(name, 0) > n}
        g.shown, g.pending[:] = None, []

    def test(ctx):
        ctx.yield_(5)
        app.new_curve_window("07_01.amc", "lfemur")
        ctx.yield_(5)
        inject(ctx, "curves")
        for name in own:
            inject(ctx, name, app.focus_console if name == "draw_console" else None)
        for title in feature:
            inject(ctx, title, lambda t=title: app.set_panel_open(t, True))
            app.set_panel_open(title, False)
        # afterwards the viewer still takes commands and draws
        type_command(ctx, "frame 42", app)
        assert app.frame_of("07_02.amc") == 42
        report["end"] = app.frames_drawn

    run_app(app, test)
    assert report.get("end"), "the test function did not finish"
    for name in ["curves"] + own + feature:
        r = report[name]
        assert r["caught"] >= 1, (name, r)
        assert r["frames"] >= 6, (name, r)  # the scene kept drawing while the part failed and after
        assert any(f"injected into {name}" in t or "ImGui's stack open" in t for t in r["logged"]), (name, r)
        assert r["popup"] and (f"injected into {name}" in r["popup"] or "stack open" in r["popup"]), (name, r)
        assert r["draws_again"], (name, r)


def test_gui_remote_message_with_a_lone_surrogate(xdisplay, user_dirs):
    """Issue #19 case 1: ``{"line": "frame \\udc80"}`` is answered and the viewer goes on (it
    died on "Must call EndChild() and not End()", leaving a stale remote.json)."""
    from mocapviewer import remote
    from mocapviewer.app.guard import guard_of
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=True, open_panels=False)
    answers = []

    def send(line):
        answers.append(remote.send(line, timeout=30))

    def test(ctx):
        ctx.yield_(5)
        for line in ("frame \udc80", "load \udc80.amc", "frame 12"):
            th = threading.Thread(target=send, args=(line,), daemon=True)
            th.start()
            while th.is_alive():
                ctx.yield_(1)
        ctx.yield_(5)
        answers.append(("drawn", app.frames_drawn, remote.endpoint_file().exists()))

    run_app(app, test)
    bad_frame, bad_load, good, (_, frames, endpoint) = answers
    assert not bad_frame["ok"] and "\\x80" in bad_frame["error"] and "\n" not in bad_frame["error"].split("\nusage")[0]
    assert not bad_load["ok"] and good["ok"] and good["result"]["frame"] == 12
    assert frames > 10 and endpoint
    assert guard_of(app).count == 0  # nothing failed: the echo in the console is displayable text


def test_gui_file_name_that_is_not_utf8(xdisplay, user_dirs, tmp_path):
    """Issue #19 case 2: ``mocapviewer 07.asf $'07_\\xe9.amc'`` died on its first frame
    ("Missing EndTable()").  The motion is named with the Latin-1 character of the byte."""
    from mocapviewer.app.guard import guard_of
    from mocapviewer.app.viewer import App
    folder = os.fsencode(str(tmp_path))
    shutil.copy(A07, os.path.join(folder, b"07.asf"))
    amc = os.path.join(folder, b"07_\xe9.amc")
    shutil.copy(M1, amc)
    app = App([(os.fsdecode(os.path.join(folder, b"07.asf")), os.fsdecode(amc))], remote=False, open_panels=False)
    seen = {}

    def test(ctx):
        ctx.yield_(10)
        seen["names"] = list(app.store.motions)
        seen["frames"] = app.frames_drawn

    run_app(app, test)
    assert seen["names"] == ["07_\u00e9.amc"] and seen["frames"] >= 8
    assert guard_of(app).count == 0, guard_of(app).failing
