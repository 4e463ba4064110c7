"""Path-editing panel: pure helpers, and the real app driven with the ImGui Test Engine
(drag a control-point handle on the ground: the motion follows live through
``move_control_point`` commands that make one undo step; shift-click adds a point, alt-click
removes one)."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ASSETS

from mocapviewer.app import panel_path as pp

A07 = str(ASSETS / "07.asf")
M1 = str(ASSETS / "07_01.amc")


class FakeApp:
    """Enough of the app for the helpers: a top view, 100 px per metre."""

    def __init__(self, store):
        self.store = store

    def world_scale(self, e):
        return e.motion.skeleton.metres_per_unit

    def world_offset(self, e):
        return np.asarray(e.display["offset"], float)

    def frame_of(self, name):
        return self.store.frame_of(name)

    def project(self, pts):
        pts = np.asarray(pts, float)
        return np.stack([400 + 100 * pts[:, 0], 300 + 100 * pts[:, 2]], axis=1), np.ones(len(pts), bool)

    def run(self, line, echo=True, merge=None):
        from mocapviewer.console import run_argv, run_line
        self.logged.append(line)
        return run_line(self.ctx, line) if isinstance(line, str) else run_argv(self.ctx, line, merge=merge)

    def log(self, text, error=False):
        self.logged.append(text)


def _loaded():
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    c = Context(MotionStore())
    assert run_line(c, f"load {A07} {M1}")["ok"]
    assert run_line(c, "root_path 07_01.amc")["ok"]
    assert c.store.get("07_01.amc").display.show_path  # a path fitted to be edited: shown ...
    assert len(c.store.history()) == 2  # ... in the same undo step as the fit
    app = FakeApp(c.store)
    app.ctx = c
    app.logged = []
    return c, app


def test_handles_picking_and_coordinates():
    from mocapviewer.console import run_line
    c, app = _loaded()
    assert run_line(c, "offset 07_01.amc 2.0 -1.0")["ok"]
    e = c.store.get("07_01.amc")
    h = pp.handles_world(app, e)
    cps = np.array(run_cps(c))
    assert np.allclose(h[:, [0, 2]], cps + [2.0, -1.0])  # offset added in the scene
    scr, _ = app.project(h)
    assert pp.pick_handle(app, scr[2, 0] + 3, scr[2, 1] - 4) == ("07_01.amc", 2)
    assert pp.pick_handle(app, scr[2, 0] + 60, scr[2, 1]) is None
    assert pp.ground_to_command(app, e, (h[1, 0], h[1, 2])) == pytest.approx(tuple(cps[1]))
    assert run_line(c, "display_root_path 07_01.amc")["ok"]  # hidden: no handle to pick
    assert pp.pick_handle(app, scr[2, 0], scr[2, 1]) is None


def run_cps(c):
    from mocapviewer.console import run_line
    return run_line(c, "path_control_points 07_01.amc")["result"]


def test_tool_drag_is_live_and_one_undo_step():
    from mocapviewer.app.plugins import SceneEvent
    c, app = _loaded()
    e = c.store.get("07_01.amc")
    before = e.motion
    h = pp.handles_world(app, e)
    scr, _ = app.project(h)
    ev = lambda kind, pos, g=None, **kw: SceneEvent(kind=kind, button=0, pos=pos, ray=None,  # noqa: E731
                                                    ground_point=g, **kw)
    n0 = len(c.store.history())
    assert pp.path_tool(app, ev("press", tuple(scr[2])))
    seen = []
    for k in (1, 2, 3):
        target = (h[2, 0] + 0.3 * k, h[2, 2])
        assert pp.path_tool(app, ev("drag", tuple(scr[2] + [30 * k, 0]), target))
        seen.append(c.store.get("07_01.amc").motion)
        assert run_cps(c)[2] == pytest.approx([target[0], target[1]], abs=1e-3)  # the layer follows
    assert len({id(m) for m in seen}) == 3 and seen[0] is not before  # the motion follows live
    assert len(c.store.history()) == n0 + 1  # ... as one undo step
    assert pp.path_tool(app, ev("release", tuple(scr[2] + [90, 0])))
    hist = c.store.history()
    assert len(hist) == n0 + 1 and hist[-1].startswith("move_control_point 07_01.amc 2 ")
    assert app.logged[-1].startswith("> move_control_point 07_01.amc 2 ")  # echoed once, on release
    c.store.undo()
    assert c.store.get("07_01.amc").motion is before
    c.store.redo()
    # a press away from every handle is left to the camera
    assert not pp.path_tool(app, ev("press", (5.0, 5.0), (9.0, 9.0)))
    # shift-click on the path adds a control point, alt-click on a handle removes it
    n = len(run_cps(c))
    e = c.store.get("07_01.amc")
    cw = pp.curve_world(app, e)
    mid = cw[len(cw) // 3]
    assert pp.path_tool(app, ev("press", (0.0, 0.0), (mid[0], mid[2]), shift=True))
    assert len(run_cps(c)) == n + 1
    scr, _ = app.project(pp.handles_world(app, c.store.get("07_01.amc")))
    assert pp.path_tool(app, ev("press", tuple(scr[1]), alt=True))
    assert len(run_cps(c)) == n


def test_grabbing_another_motions_handle_selects_that_motion():
    """Two paths shown: a handle of the one not selected, pressed, selects its motion (the
    Path panel then shows what the drag edits), and its handles are drawn apart."""
    from mocapviewer.app.plugins import SceneEvent
    from mocapviewer.console import run_line
    c, app = _loaded()
    assert run_line(c, f"load {A07} {ASSETS / '07_02.amc'}")["ok"] and run_line(c, "root_path 07_02.amc")["ok"]
    assert run_line(c, "offset 07_02.amc 0 3")["ok"] and c.store.selected == "07_02.amc"
    scr, _ = app.project(pp.handles_world(app, c.store.get("07_01.amc")))
    ev = SceneEvent(kind="press", button=0, pos=tuple(scr[1]), ray=None, ground_point=None)
    assert pp.path_tool(app, ev) and c.store.selected == "07_01.amc" and pp._ui["drag"]["name"] == "07_01.amc"
    pp._ui["drag"] = None
    assert run_line(c, "select 07_02.amc")["ok"]  # an alt-click there removes the point: of that motion, selected
    n = len(run_cps(c))
    assert pp.path_tool(app, SceneEvent(kind="press", button=0, pos=tuple(scr[1]), ray=None, ground_point=None,
                                        alt=True))
    assert c.store.selected == "07_01.amc" and len(run_cps(c)) == n - 1
    app.world_offset = lambda e: np.asarray(e.display["offset"], float)
    sizes = {o["size"] for o in pp.path_overlay(app) if o["kind"] == "points"}
    assert sizes == {12.0, 9.0}


def test_slide_table_is_measured_when_shown_not_at_each_drag_step():
    """The panel's slide table (ev.path_slides): measured when shown, once per result; while
    a handle of the motion is dragged the last table shown stays and no step measures one."""
    from mocapviewer.app.plugins import SceneEvent
    from mocapviewer.core.cache import _MEMO
    from mocapviewer.store import evaluate as evm
    c, app = _loaded()
    e = c.store.get("07_01.amc")
    assert pp.slides_shown(e) == (None, False)  # the path is not moved yet: no clean-up
    ev = lambda kind, pos, g=None: SceneEvent(kind=kind, button=0, pos=pos, ray=None, ground_point=g)  # noqa: E731

    def drag(k):
        h = pp.handles_world(app, c.store.get("07_01.amc"))
        scr, _ = app.project(h)
        assert pp.path_tool(app, ev("press", tuple(scr[2])))
        assert pp.path_tool(app, ev("drag", tuple(scr[2] + [30, 0]), (h[2, 0] + 0.4 * k, h[2, 2])))
        e = c.store.get("07_01.amc")
        assert "slides" not in _MEMO.get(evm.layer_view(e, "path").step, {})  # the step measured none
        return e, pp.slides_shown(e)

    e, (shown, during) = drag(1)
    assert during and shown is None  # nothing measured before this drag
    assert pp.path_tool(app, ev("release", (0.0, 0.0)))
    table, during = pp.slides_shown(e)
    assert not during and table == evm.path_slides(e)
    assert table["left_heel"]["before_mm"] > 10.0 and table["left_heel"]["after_mm"] <= 2.0
    e, (shown, during) = drag(2)
    assert during and shown == table  # the first drag's table while the second goes on
    assert pp.path_tool(app, ev("release", (0.0, 0.0)))
    again, during = pp.slides_shown(e)
    assert not during and again == evm.path_slides(e) and again != table


def test_gui_drag_a_handle(xdisplay, user_dirs):
    pytest.importorskip("imgui_bundle")
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing
    from mocapviewer.app.viewer import App

    app = App([(A07, M1)], remote=False)
    seen = {}

    def test(ctx):
        store = app.store
        name = "07_01.amc"
        app.set_panel_open(pp.TITLE, False)
        app.run(f"root_path {name}")  # (shown)
        app.set_view("top") if hasattr(app, "set_view") else None
        ctx.yield_(4)
        e = store.get(name)
        h = pp.handles_world(app, e)
        scr, ok = app.project(h)
        # a handle that no window covers
        i = None
        for j in np.argsort(np.abs(np.arange(len(scr)) - len(scr) // 2)):
            ctx.mouse_move_to_pos(imgui.ImVec2(float(scr[j, 0]), float(scr[j, 1])))
            ctx.yield_(1)
            if ok[j] and not imgui.get_io().want_capture_mouse:
                i = int(j)
                break
        seen["visible"] = i is not None
        if i is None:
            return
        seen["cp_before"] = list(np.asarray(pp.path_state(e).curve.ctrl[i]) * app.world_scale(e))
        n0 = len(store.history())
        m0 = e.motion
        x, y = float(scr[i, 0]), float(scr[i, 1])
        ctx.mouse_move_to_pos(imgui.ImVec2(x, y))
        ctx.yield_(1)
        seen["pick"] = pp.pick_handle(app, x, y)
        seen["over_ui"] = imgui.get_io().want_capture_mouse
        seen["xy"] = (x, y, app.view_rect)
        ctx.mouse_down(0)
        for k in range(1, 6):
            ctx.mouse_move_to_pos(imgui.ImVec2(x + 8 * k, y))
            ctx.yield_(1)
        seen["live"] = pp._ui["drag"] is not None and store.get(name).motion is not m0
        ctx.mouse_up(0)
        ctx.yield_(2)
        seen["steps"] = len(store.history()) - n0
        seen["cmd"] = store.history()[-1] if store.history() else ""
        seen["cp_after"] = list(np.asarray(pp.path_state(store.get(name)).curve.ctrl[i]) * app.world_scale(e))
        seen["edited"] = store.get(name).motion is not m0
        seen["index"] = i
        app.set_panel_open(pp.TITLE, True)
        ctx.yield_(2)
        ctx.set_ref(pp.TITLE)
        ctx.item_click("reset path")
        ctx.yield_(2)
        seen["reset"] = store.get(name).motion is store.get(name).original and not store.get(name).edits
        seen["errors"] = [t for t, k in app.console.lines if k == "err"]

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert seen["visible"]
    assert seen["pick"] == ("07_01.amc", seen["index"]) and not seen["over_ui"], seen
    assert seen["live"]
    assert seen["steps"] == 1 and seen["cmd"].startswith(f"move_control_point 07_01.amc {seen['index']} ")
    assert np.hypot(*(np.array(seen["cp_after"]) - seen["cp_before"])) > 0.05
    assert seen["edited"] and seen["reset"]
    assert not seen["errors"], seen["errors"]


def test_gui_the_clean_up_layer_shows_its_slides(xdisplay, user_dirs, monkeypatch):
    """The panel's "footskate clean-up layer" button adds the layer; the panel then shows that
    layer's own slide table (before any path is fitted), as the path layer's clean-up has one."""
    pytest.importorskip("imgui_bundle")
    from imgui_bundle.immapp import testing
    from mocapviewer.app.viewer import App
    from mocapviewer.store import evaluate as evm

    app = App([(A07, M1)], remote=False)
    drawn, seen, tables = [], {}, []
    real = pp._slide_table

    class Seen:  # imgui, with the tables the slide table begins recorded
        def __init__(self, im):
            self.im = im

        def __getattr__(self, name):
            return getattr(self.im, name)

        def begin_table(self, label, *a):
            tables.append(label)
            return self.im.begin_table(label, *a)
    monkeypatch.setattr(pp, "_slide_table", lambda imgui, report, sl, during: drawn.append((report, sl, during))
                        or real(Seen(imgui), report, sl, during))

    def test(ctx):
        app.set_panel_open(pp.TITLE, True)
        ctx.yield_(2)
        seen["before"] = len(drawn)
        ctx.set_ref(pp.TITLE)
        ctx.item_click("footskate clean-up layer")
        ctx.yield_(3)
        e = app.store.get("07_01.amc")
        seen["kinds"] = [x.kind for x in e.edits]
        seen["table"] = evm.footskate_slides(e)
        seen["drawn"] = drawn[-1] if drawn else None
        seen["tables"] = list(tables)
        seen["errors"] = [t for t, k in app.console.lines if k == "err"]

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert seen["before"] == 0  # no layer, no table
    assert seen["kinds"] == ["footskate"]
    report, sl, during = seen["drawn"]
    assert sl == seen["table"] and not during and report["let_go"] == [] and "root_offset_max_m" in report
    assert "##slides" in seen["tables"]  # the table drawn, not "no clean-up yet"
    assert sl["left_heel"]["before_mm"] > sl["left_heel"]["after_mm"]
    assert not seen["errors"], seen["errors"]


def test_gui_turn_choice_fits_a_carried_path(xdisplay, user_dirs, tmp_path):
    """The path panel's "turn" combo: choosing carry and pressing "fit path" issues
    ``root_path ... carry`` (one undoable command).  The screenshot command works with the panel open."""
    pytest.importorskip("imgui_bundle")
    from mocapviewer.app.viewer import App
    from imgui_bundle.immapp import testing

    app = App([(A07, M1)], remote=False)
    seen = {}
    shot = tmp_path / "path_panel.png"

    def test(ctx):
        name = "07_01.amc"
        app.set_panel_open(pp.TITLE, True)
        ctx.yield_(3)
        ctx.set_ref(pp.TITLE)
        ctx.combo_click("turn/carry")
        ctx.yield_(1)
        ctx.item_click("fit path")
        ctx.yield_(3)
        view = pp.path_state(app.store.get(name))
        seen["turn"] = view.params.turn if view else None
        seen["weight"] = view.step.info.get("turn_weight") if view else None
        seen["cmds"] = list(app.store.history())
        app.screenshot(str(shot))
        ctx.yield_(3)
        seen["errors"] = [t for t, k in app.console.lines if k == "err"]

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert seen["turn"] == "carry" and seen["weight"] == 0.0, seen
    fits = [c for c in seen["cmds"] if c.startswith("root_path 07_01.amc")]
    assert len(fits) == 1 and fits[0].endswith(" carry"), seen  # one command (the panel also shows the path)
    assert not seen["errors"], seen["errors"]
    assert shot.exists() and shot.stat().st_size > 10000


def test_fit_choices_follow_the_stored_path():
    """The panel's keep/turn choices show the motion's path after a console root_path or an
    undo, and the user's own choice stands until the path changes."""
    c, app = _loaded()
    e = c.store.get("07_01.amc")
    pp._ui.pop("synced", None)
    pp.sync_choices(e.name, pp.path_state(e))
    assert pp.TURNS[pp._ui["turn"]] == "auto" and pp.MODES[pp._ui["mode"]] == "duration"
    pp._ui["turn"] = pp.TURNS.index("follow")  # the user picks follow: it stands
    pp.sync_choices(e.name, pp.path_state(e))
    assert pp.TURNS[pp._ui["turn"]] == "follow"
    from mocapviewer.console import run_line
    assert run_line(c, "root_path 07_01.amc 2.0 speed carry")["ok"]
    e = c.store.get("07_01.amc")
    pp.sync_choices(e.name, pp.path_state(e))
    assert pp.TURNS[pp._ui["turn"]] == "carry" and pp.MODES[pp._ui["mode"]] == "speed"
    assert abs(pp._ui["density"] - 2.0) < 1e-9
    c.store.undo()
    e = c.store.get("07_01.amc")  # undo restores the entry
    pp.sync_choices(e.name, pp.path_state(e))
    assert pp.TURNS[pp._ui["turn"]] == "auto" and pp.MODES[pp._ui["mode"]] == "duration"


def test_gui_a_plant_let_go_is_said_in_its_row(xdisplay, user_dirs, monkeypatch):
    """A drag so far that the clean-up lets a plant go (07_02's left toe, 217-294, would slide
    more than 30 cm): its row's "after" says "(let go)", not only the sentence under the table,
    which is out of sight at 1600x900."""
    from imgui_bundle.immapp import testing
    from mocapviewer.app import panel_path as pp
    from mocapviewer.app.viewer import App
    app = App([(str(ASSETS / "07.asf"), str(ASSETS / "07_02.amc"))], remote=False, open_panels=False)
    coloured = []
    real = pp._slide_table

    class Seen:  # imgui, with the coloured texts recorded
        def __init__(self, im):
            self.im = im

        def __getattr__(self, name):
            return getattr(self.im, name)

        def text_colored(self, col, text):
            coloured.append(text)
            return self.im.text_colored(col, text)
    monkeypatch.setattr(pp, "_slide_table", lambda imgui, report, sl, during, **kw: real(Seen(imgui), report, sl, during, **kw))

    def test(ctx):
        assert app.run(["root_path", "07_02.amc"])["ok"]
        assert app.run(["move_control_point", "07_02.amc", "3", "2.24", "0.44"])["ok"]
        app.set_panel_open(pp.TITLE, True)
        ctx.yield_(4)

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert any(t.endswith("(let go)") for t in coloured), coloured
