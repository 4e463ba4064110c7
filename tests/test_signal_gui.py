"""The signal panel driven with the ImGui Test Engine: a band-slider drag is live and one undo
step, reset buttons, the clamp switch, the period button."""
from __future__ import annotations

import importlib.util
import numpy as np
import pytest

from conftest import ASSETS

pytestmark = pytest.mark.skipif(importlib.util.find_spec("imgui_bundle") is None, reason="imgui-bundle is not installed")

A07 = str(ASSETS / "07.asf")
M1 = str(ASSETS / "07_01.amc")


def test_gui_band_slider_drag_is_live_and_one_undo_step(xdisplay, user_dirs):
    from imgui_bundle.immapp import testing
    from mocapviewer.app import panel_signal  # noqa: F401  (registers the panel)
    from mocapviewer.app.viewer import App

    app = App([(A07, M1)], remote=False)
    seen = {}

    def test(ctx):
        store = app.store
        name = "07_01.amc"
        app.set_panel_open("Signal", True)
        ctx.yield_(3)
        ctx.set_ref("Signal")
        n0 = len(store.history())
        c = store.get(name).original.skeleton.channel_index("lowerback", "ry")
        motions = []
        ctx.mouse_move("**/##band5")  # (in the panel's "bands" tab)
        ctx.mouse_down(0)
        ctx.yield_(2)
        e = store.get(name)
        i = e.layer_index("signal")  # a press mid-way sets about the neutral gain (logarithmic travel)
        seen["at_centre"] = 1.0 if i is None else e.edits[i].params.gains_of("lowerback.ry", 9)[5]
        for _ in range(4):
            pos = ctx.ui_context.io.mouse_pos
            ctx.mouse_move_to_pos((pos.x, pos.y - 12))  # drag the slider up: a higher gain
            ctx.yield_(2)
            motions.append(store.get(name).motion)
        ctx.mouse_up(0)
        ctx.yield_(2)
        seen["distinct_during_drag"] = len({id(m) for m in motions})
        e = store.get(name)
        i = e.layer_index("signal")
        seen["gain"] = e.edits[i].params.gains_of("lowerback.ry", 9)[5] if i is not None else None
        seen["steps"] = len(store.history()) - n0
        seen["changed"] = not np.array_equal(store.get(name).motion.channels[:, c],
                                             store.get(name).original.channels[:, c])
        # a right-click on a slider opens a box to type the gain; Enter sets it, one step
        n1 = len(store.history())
        ctx.mouse_move("**/##band3")
        ctx.mouse_click(1)
        ctx.yield_(2)
        ctx.key_chars_replace_enter("1.3")
        ctx.yield_(2)
        e = store.get(name)
        seen["typed"] = (e.edits[e.layer_index("signal")].params.gains_of("lowerback.ry", 9)[3],
                         len(store.history()) - n1)
        ctx.item_click("**/reset all (scope)")
        ctx.yield_(2)
        seen["reset"] = store.get(name).motion is store.get(name).original
        ctx.item_click("clamp to limits")
        ctx.yield_(2)
        seen["clamp_after_click"] = store.settings["clamp_limits"]
        ctx.item_click("**/period")
        ctx.yield_(2)
        seen["period_log"] = [t for t, k in app.console.lines if "period" in t]
        ctx.item_click("**/curves##sig")  # the joint's curves in a DOF curve window; again: the same one
        ctx.yield_(3)
        ctx.item_click("**/curves##sig")
        ctx.yield_(3)
        seen["curves"] = [(c.motion, c.joint, sorted(c.dofs)) for c in app.curves if c.open]

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert seen["gain"] is not None and seen["gain"] > 1.0
    assert 0.6 < seen["at_centre"] < 1.6, seen["at_centre"]  # (a linear 0..8 set 4 there)
    assert seen["distinct_during_drag"] >= 2  # the motion updated while the slider moved
    assert seen["steps"] == 1  # the whole drag is one undo step
    assert seen["changed"]
    assert seen["typed"][0] == pytest.approx(1.3) and seen["typed"][1] == 1, seen["typed"]
    assert seen["reset"]
    assert seen["clamp_after_click"] is False
    assert seen["period_log"]
    assert seen["curves"] == [("07_01.amc", "lowerback", ["ry"])], seen["curves"]


def test_gui_band_sliders_show_without_scrolling_at_1600x900(xdisplay, user_dirs):
    """In the default layout at 1600x900 (the Signal tab between Motions and the console) the
    band sliders, their numbers and reset buttons and the row of reset/period buttons fit in the
    tab: the sliders' height follows the room left (60-140 px)."""
    from imgui_bundle.immapp import testing
    from mocapviewer.app import panel_signal  # noqa: F401  (registers the panel)
    from mocapviewer.app.viewer import App

    app = App([(A07, M1)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        app.set_panel_open("Signal", True)
        ctx.yield_(4)
        ctx.item_click("//Signal/**/bands")  # (the tab, selected by default)
        ctx.yield_(2)
        seen.update(app.shown.get("signal", {}))

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert seen, "the Signal panel was not drawn"
    assert seen["bands_bottom"] <= seen["buttons_bottom"] <= seen["window_bottom"], seen  # the reset/period row too
    assert 60 <= seen["slider_h"] <= 140


def _on_the_spectrum_tab(then, motions=None) -> dict:
    """The real app at 1600x900 with two motions, the Signal panel open on its "curve and
    spectrum" tab; ``then(ctx, app, seen)`` goes on from there.  Returns ``seen``."""
    from imgui_bundle.immapp import testing
    from mocapviewer.app import panel_signal  # noqa: F401  (registers the panels)
    from mocapviewer.app.viewer import App

    app = App(motions or [(A07, M1), (A07, M1)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        app.set_panel_open("Signal", True)
        ctx.yield_(4)
        ctx.item_click("//Signal/**/curve and spectrum")
        ctx.yield_(3)
        then(ctx, app, seen)

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    return seen


def test_gui_curve_and_spectrum_fit_the_tab_at_1600x900(xdisplay, user_dirs):
    """The "curve and spectrum" tab at 1600x900 with two motions loaded: both plots inside the
    Signal tab, side by side, taller than a few lines (no scroll bar hides their axes)."""
    from imgui_bundle import imgui

    def then(ctx, app, seen):
        seen.update(app.shown.get("spectrum_sig", {}))
        seen["scroll"] = imgui.internal.find_window_by_name("Signal").scroll_max.y

    seen = _on_the_spectrum_tab(then)
    assert seen.get("plot"), "the curve and spectrum tab was not drawn"
    x0, y0, x1, y1 = seen["plot"]
    assert seen["scroll"] == 0 and y1 <= seen["window_bottom"] and x1 <= seen["window_right"], seen
    assert y1 - y0 >= 90, seen


def test_gui_the_curve_fits_each_motion_selected(xdisplay, user_dirs):
    """The curve plot's frames axis fits the motion selected: 137_16's 1532 frames after 07_01's
    316 (implot fitted a plot only once: the longer curve was cut at frame 316)."""
    def then(ctx, app, seen):
        for name in ("07_01.amc", "137_16.amc", "07_01.amc"):
            app.run(["select", name])
            ctx.yield_(4)
            sh = app.shown.get("spectrum_sig", {})
            seen[len(seen)] = (sh.get("motion"), sh.get("curve_x"))

    seen = _on_the_spectrum_tab(then, [(A07, M1), (str(ASSETS / "137.asf"), str(ASSETS / "137_16.amc"))])
    assert [m for m, _ in seen.values()] == ["07_01.amc", "137_16.amc", "07_01.amc"], seen
    for (m, (x0, x1)), n in zip(seen.values(), (316, 1532, 316)):
        assert x0 <= 0.0 and n - 1 <= x1 <= 1.2 * n, (m, x0, x1, n)


def test_gui_the_curve_and_spectrum_open_larger_under_the_scene(xdisplay, user_dirs):
    """The tab's "under the scene" button opens the same curve and spectrum in the bottom dock
    (beside the DOF curve windows), at 1600x900 twice as tall as in the tab or more; with no
    signal layer it draws the input's curve alone (no "edited" line over it), after a gain
    change both."""
    from imgui_bundle import imgui
    from mocapviewer.app import panel_signal

    def then(ctx, app, seen):
        ctx.item_click("//Signal/**/under the scene")
        ctx.yield_(6)
        seen["tab"], seen["dock"] = dict(app.shown["spectrum_sig"]), dict(app.shown["spectrum_dock"])
        w = imgui.internal.find_window_by_name(panel_signal.SPECTRUM_TITLE)
        seen["window"] = (w.pos.y, w.size.y, w.dock_node is not None)
        seen["view"] = app.view_rect
        app.run(["fft_gain", app.selected_entry().name, "lowerback.ry", "1.5"])
        ctx.yield_(4)
        seen["edited"] = app.shown["spectrum_dock"]["edited"]

    seen = _on_the_spectrum_tab(then)
    tab, dock = seen["tab"], seen["dock"]
    assert tab["label"] == dock["label"] and not tab["edited"] and not dock["edited"] and seen["edited"]
    y, h, docked = seen["window"]
    vx, vy, vw, vh = seen["view"]
    assert docked and y >= vy + vh - 1  # under the scene, not over it
    assert dock["plot"][3] - dock["plot"][1] >= 2 * (tab["plot"][3] - tab["plot"][1]), (tab, dock)


def test_the_scope_line_says_what_a_body_part_slider_moves():
    """With a body part as the scope, the line under the boxes says that the sliders set all its
    DOFs, and for LOWER that the root's position is among them (its path and height change)."""
    import mocapviewer as mv
    from mocapviewer.app.panel_signal import scope_line
    from mocapviewer.editing import signal as sig
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    lower, upper = sig.parse_scope(m.skeleton, "LOWER"), sig.parse_scope(m.skeleton, "UPPER")
    assert scope_line(m.skeleton, "LOWER", lower, "root.tx").startswith(f"LOWER: the sliders set its {len(lower)} DOFs")
    assert "the root's position too" in scope_line(m.skeleton, "LOWER", lower, "root.tx")
    assert "root" not in scope_line(m.skeleton, "UPPER", upper, "lowerback.rx")
    assert scope_line(m.skeleton, "", [5], "lowerback.ry") == "1 DOF(s) in scope; the sliders show lowerback.ry"


def test_the_curve_and_spectrum_of_a_bvh_read_its_own_joints():
    """The Signal choices of a motion start at lowerback.ry, a CMU joint: the curve and
    spectrum under the scene, drawn before the Signal panel had checked them, showed
    "unknown joint 'lowerback'" for a BVH.  Checked where they are read: the BVH's first
    joint with DOFs, and a DOF it has."""
    from mocapviewer.app import panel_signal as ps
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    from conftest import DATA
    c = Context(MotionStore())
    assert run_line(c, f"load {DATA / 'bvh' / 'cgspeed_02_01_first10.bvh'}")["ok"]
    e = c.store.get(c.store.selected)
    ps._ui.pop(e.name, None)
    ui = ps._state(e)
    sk = e.source.skeleton
    assert ui["joint"] == next(j.name for j in sk.joints if j.dofs) and ui["dof"] in sk.joints[sk.index(ui["joint"])].dofs
    from mocapviewer.editing import signal as sig
    assert sig.parse_scope(sk, ps.scope_of(ui))  # (a scope the skeleton has: no error line)
