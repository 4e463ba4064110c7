"""The viewer as an animator expects it (issue 18), driven with the ImGui Test Engine under
Xvfb: the default layout (room for the scene, every window docked, reset), curves that fit,
names that show, one clock, a console that loses no key, the foot-plant method in effect,
framing, arranging, the file browser and the no-display message."""
from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ASSETS, ROOT

pytest.importorskip("imgui_bundle")

A07, A09, A137 = str(ASSETS / "07.asf"), str(ASSETS / "09.asf"), str(ASSETS / "137.asf")
M1, M2 = str(ASSETS / "07_01.amc"), str(ASSETS / "07_02.amc")
M9, M137 = str(ASSETS / "09_01.amc"), str(ASSETS / "137_16.amc")
SIZE = {"window_size": [1600, 900]}


def run_app(app, test_fn):
    from imgui_bundle.immapp import testing
    testing.run(test_function=test_fn, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)


def window(title):
    from imgui_bundle import imgui
    return imgui.internal.find_window_by_name(title)


def curve_window_state(cw):
    """A curve window's rectangle, its dock node's id (None: floating) and whether it is the
    one that node shows."""
    w = window(cw.title)
    n = w.dock_node
    return (w.pos.x, w.pos.y, w.size.x, w.size.y, None if n is None else n.id_, n is not None and n.visible_window is w)


# ------------------------------------------------------------------ layout
def docked_layout(app, seen, key):
    """Where each window is, in the last frame: its rectangle and whether it is docked."""
    from imgui_bundle import imgui
    ds = imgui.get_io().display_size
    out = {"display": (ds.x, ds.y), "view": app.view_rect,
           "window_bg_alpha": imgui.get_style().color_(imgui.Col_.window_bg).w,
           "console_lines": app.console.visible_lines}
    for title in ("Motions", "Transport", "Console", "Foot plants", "Signal", "Path editing", "Blend",
                  "Motion graph", app.curves[0].title if app.curves else ""):
        w = window(title)
        if w is not None:
            out[title.split("###")[0]] = (w.pos.x, w.pos.y, w.size.x, w.size.y, w.dock_node is not None)
    seen[key] = out


def check_layout(lay, console_below=False):
    """Every window docked where the layout has it: the column left of the scene (Motions, the
    feature tabs and, by default, the console under them), the transport and the curve windows
    (and the console, when it is under the scene, left of the curves) under the scene."""
    W, H = lay["display"]
    vx, vy, vw, vh = lay["view"]
    assert lay["window_bg_alpha"] == 1.0
    assert lay["console_lines"] >= 12
    column = ("Motions", "Foot plants", "Signal", "Path editing", "Blend", "Motion graph")
    column += () if console_below else ("Console",)
    for title in ("Motions", "Transport", "Console", "Foot plants", "Signal", "Path editing", "Blend",
                  "Motion graph", "DOF curves 1"):
        if title not in lay:
            continue
        x, y, w, h, docked = lay[title]
        assert docked, title
        if title in column:
            assert x + w <= vx + 1, title  # the column left of the scene
        else:
            assert x >= vx - 1 and y >= vy + vh - 1, title  # under the scene
    # the feature panels share one node (tabs), under Motions
    feats = {lay[t][:4] for t in ("Foot plants", "Signal", "Path editing", "Blend", "Motion graph") if t in lay}
    assert len(feats) == 1 and lay["Foot plants"][1] > lay["Motions"][1]
    if console_below:  # the console under the scene, the curves beside it (or as wide as the scene)
        cx, cy, cw, ch = lay["Console"][:4]
        assert abs(cx - vx) <= 1
        if "DOF curves 1" in lay:
            x, y, w, h = lay["DOF curves 1"][:4]
            assert x >= cx + cw - 1 and abs(y - cy) <= 1 and abs(cw + w - vw) <= 8 and cw >= 0.3 * vw
        else:
            assert cw >= vw - 1
    else:  # the console under the feature tabs, as wide as the column
        assert lay["Console"][1] > lay["Foot plants"][1] and lay["Console"][0] == lay["Motions"][0]


def check_room(lay):
    """The scene's share of the window (no curve window open): 60 % of its area."""
    W, H = lay["display"]
    vx, vy, vw, vh = lay["view"]
    assert vw * vh >= 0.6 * W * H, (lay["view"], W, H)


def test_gui_default_layout_docks_everything_and_resets(xdisplay, user_dirs):
    from mocapviewer.app import config
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2), (A09, M9), (A137, M137)], remote=False, settings=SIZE)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        docked_layout(app, seen, "start")
        for t in ("Signal", "Path editing", "Motion graph"):
            app.set_panel_open(t, True)
        ctx.yield_(3)
        app.set_panel_open("Blend", True)
        app.new_curve_window(joint="ltibia")
        ctx.yield_(6)
        docked_layout(app, seen, "default")
        seen["front"] = [window(t).dock_node.tab_bar.selected_tab_id == window(t).tab_id
                         for t in ("Blend", app.curves[0].title)]
        # pull two windows out of the layout, then View > Reset layout puts them back
        ctx.undock_window("Console")
        ctx.undock_window("Signal")
        ctx.yield_(3)
        seen["undocked"] = (window("Console").dock_node is not None, window("Signal").dock_node is not None)
        ctx.menu_click("//##MainMenuBar/View/Reset layout")
        ctx.yield_(6)
        docked_layout(app, seen, "reset")
        ctx.menu_click("//##MainMenuBar/View/Console under the scene")
        ctx.yield_(6)
        docked_layout(app, seen, "below")
        seen["below_saved"] = config.load_settings().get("console_below")
        ctx.menu_click("//##MainMenuBar/View/Console under the scene")
        ctx.yield_(6)
        docked_layout(app, seen, "column")

    run_app(app, test)
    check_room(seen["start"])
    check_layout(seen["start"])
    check_layout(seen["default"])
    assert seen["front"] == [True, True]  # a panel or curve window just opened shows its tab
    assert seen["undocked"] == (False, False)
    check_layout(seen["reset"])
    check_layout(seen["below"], console_below=True)
    assert seen["below_saved"] is True
    check_layout(seen["column"])
    settings = config.load_settings()
    assert settings["window_size"] == [1600, 900]  # remembered for the next start
    assert settings["console_below"] is False



def test_gui_seven_motions_show_in_the_list_at_1920x1080(xdisplay, user_dirs):
    """At 1920x1080 the Motions list shows seven motions without scrolling (it showed five, with
    room left under the Foot plants panel), the Foot plants panel still shows whole, and at
    1600x900 the list keeps its 20 lines."""
    from mocapviewer.app.viewer import App
    pairs = [(A07, M1), (A07, M2), (A09, M9), (A137, M137)] * 2
    seen = {}
    for size in ([1920, 1080], [1600, 900]):
        app = App(pairs[:7], remote=False, settings={"window_size": size})

        def test(ctx, size=size):
            ctx.yield_(3)
            app.run(["select", next(iter(app.store.motions))])
            ctx.yield_(6)
            w = window("Foot plants")
            seen[size[1]] = {"rows": dict(app.shown["motion_rows"]), "plants_scroll": w.scroll_max.y,
                             "motions_h": window("Motions").size.y}

        run_app(app, test)
    big, small = seen[1080], seen[900]
    assert len(big["rows"]) == 7 and all(big["rows"].values()), big
    assert big["plants_scroll"] == 0, big  # the Foot plants panel shows whole
    assert not all(small["rows"].values()) and big["motions_h"] > small["motions_h"] + 60, (big, small)


def test_gui_panel_rows_wrap_in_the_column_instead_of_running_off_it(xdisplay, user_dirs):
    """At 1600x900 the feature panels' widest rows go on to a second row rather than past the
    column's edge (a new user found Signal's part box and Motion graph's Build button cut)."""
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2), (A09, M9), (A137, M137)], remote=False, settings=SIZE)
    items = {"Foot plants": ["clear overrides", "zoom"], "Signal": ["part##sig", "clamp to limits"],
             "Path editing": ["reset path", "clean up after the path edit"],
             "Motion graph": ["Build over 4 visible motions"]}
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        app.run("select 07_01.amc")
        app.run("root_path 07_01.amc")
        for title, refs in items.items():
            app.set_panel_open(title, True)
            ctx.yield_(4)
            w = window(title)
            right = w.pos.x + w.size.x - w.scrollbar_sizes.x
            for ref in refs:
                r = ctx.item_info(f"//{title}/{ref}").rect_full
                seen[(title, ref)] = (r.max.x, right, r.min.x >= w.pos.x)

    run_app(app, test)
    for key, (x_max, right, inside) in seen.items():
        assert inside and x_max <= right + 1, (key, x_max, right)


def test_gui_every_feature_panel_s_tab_shows_at_1600x900(xdisplay, user_dirs):
    """With every feature panel open, the left column's tab bar shows all their tabs (shrunk),
    with no scroll arrows (a user found two of six pushed off its edge)."""
    from mocapviewer.app import plugins
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2)], remote=False, settings=SIZE)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        for t in plugins.PANELS:
            app.set_panel_open(t, True)
        ctx.yield_(8)
        node = window("Signal").dock_node
        bar = node.tab_bar
        seen["scrolls"] = bar.scroll_button_enabled
        seen["tabs"] = bar.tabs.size() if hasattr(bar.tabs, "size") else len(bar.tabs)

    run_app(app, test)
    assert seen["tabs"] >= 6 and not seen["scrolls"], seen


def test_gui_moving_the_console_keeps_the_tabs_in_front(xdisplay, user_dirs):
    """View > Console under the scene (and back, a layout reset) keeps in front the feature
    panel and the curve window that were (a new user saw the first curve window come to the
    front of the second)."""
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2)], remote=False, settings=SIZE)
    seen = {}

    def front(titles):
        return [window(t).dock_node.tab_bar.selected_tab_id == window(t).tab_id for t in titles]

    def test(ctx):
        ctx.yield_(3)
        app.set_panel_open("Signal", True)
        ctx.yield_(3)
        app.set_panel_open("Blend", True)
        app.new_curve_window(joint="ltibia")
        ctx.yield_(3)
        app.new_curve_window(joint="root")
        ctx.yield_(6)
        titles = ["Blend", app.curves[1].title]
        seen["before"] = front(titles)
        ctx.menu_click("//##MainMenuBar/View/Console under the scene")
        ctx.yield_(6)
        seen["below"] = front(titles)
        ctx.menu_click("//##MainMenuBar/View/Console under the scene")
        ctx.yield_(6)
        seen["back"] = front(titles)

    run_app(app, test)
    assert seen == {"before": [True, True], "below": [True, True], "back": [True, True]}, seen


def test_gui_a_second_curve_window_opens_beside_the_first_and_a_third_as_a_tab(xdisplay, user_dirs):
    """Two joints' curves read side by side: the second curve window splits the first one's
    dock; at 1600x900 a third would leave halves too narrow, so it opens as a tab beside the
    second, in front.  Each names its plant lanes shortly in the legend when narrow."""
    from mocapviewer.app.viewer import App, CURVE_MIN_W
    app = App([(A07, M1), (A07, M2)], remote=False, settings=SIZE)
    seen = {}

    def rects():
        return [curve_window_state(cw) + (tuple(cw.drawn.get("plant_labels", ())),) for cw in app.curves]

    def test(ctx):
        ctx.yield_(3)
        app.new_curve_window(joint="ltibia")
        ctx.yield_(4)
        seen["one"] = rects()
        app.new_curve_window(joint="rtibia")
        ctx.yield_(4)
        seen["two"] = rects()
        app.new_curve_window(joint="root")
        ctx.yield_(4)
        seen["three"] = rects()
        for cw in app.curves:  # all closed, then one opened again: under the scene, as the first was
            cw.open = False
        ctx.yield_(4)
        app.new_curve_window(joint="lfemur")
        ctx.yield_(4)
        seen["again"] = rects()

    run_app(app, test)
    (x0, y0, w0, h0, n0, v0, labels), = seen["one"]
    assert "left heel planted" in labels
    a, b = seen["two"]
    assert "L heel" in a[6] and "R toe" in b[6]
    assert a[5] and b[5] and a[4] != b[4]  # both shown, in two dock nodes
    assert a[1] == b[1] == y0 and abs(a[0] - x0) < 1 and abs(b[0] - (a[0] + a[2])) < 4  # the first's room, halved
    assert abs((a[2] + b[2]) - w0) < 4 and min(a[2], b[2]) >= CURVE_MIN_W
    a, b, c = seen["three"]
    assert c[4] == b[4] and c[5] and not b[5] and a[5]  # a tab over the second, the first still shown
    assert abs(c[0] - b[0]) < 1 and abs(c[2] - b[2]) < 1
    (x1, y1, w1, h1, _, v1, _), = seen["again"]
    assert v1 and abs(x1 - x0) < 1 and abs(y1 - y0) < 1 and abs(w1 - w0) < 4 and abs(h1 - h0) < 4, (seen["one"], seen["again"])


def test_gui_reset_layout_puts_the_curve_windows_back_side_by_side_in_order(xdisplay, user_dirs):
    """View > Reset layout lays the curve windows out again as they opened: the first two side
    by side, the third a tab after the second and in front, as before, one pulled out of the
    layout too; with the console under the scene (a reset too) the halves would be too narrow,
    so the three are tabs in the order they opened, one that was in front before in front (a
    reviewer saw them stacked as tabs in no set order).  A reset shows no arrangement on the
    way: every frame after it has the windows where they end (a reviewer saw five in a row as
    they were placed one a frame), and the front tabs stay, also for one the user had dragged
    out and for a reset from Scene only."""
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2)], remote=False, settings=SIZE)
    seen = {}

    def arrangement():
        out = []
        for cw in app.curves:
            st, n = curve_window_state(cw), window(cw.title).dock_node
            tabs = () if n is None or n.tab_bar is None else tuple(t.window.name for t in n.tab_bar.tabs)
            out.append(tuple(round(v) for v in st[:4]) + st[4:] + (tabs,))
        return out

    def test(ctx):
        ctx.yield_(3)
        for joint in ("ltibia", "rtibia", "root"):
            app.new_curve_window(joint=joint)
            ctx.yield_(4)
        seen["opened"] = arrangement()
        ctx.undock_window(app.curves[0].title)
        ctx.yield_(3)
        seen["undocked"] = arrangement()[0][4]
        ctx.menu_click("//##MainMenuBar/View/Reset layout")
        ctx.yield_(10)
        seen["reset"] = arrangement()
        ctx.menu_click("//##MainMenuBar/View/Reset layout")
        seen["frames"] = []
        for _ in range(8):
            ctx.yield_(1)
            seen["frames"].append(arrangement())
        app.toggle_scene_only()
        ctx.yield_(3)
        ctx.menu_click("//##MainMenuBar/View/Reset layout")
        ctx.yield_(10)
        seen["from_scene_only"] = arrangement()
        ctx.menu_click("//##MainMenuBar/View/Console under the scene")
        ctx.yield_(10)
        seen["below"] = arrangement()
        seen["view"] = app.view_rect

    run_app(app, test)
    assert seen["undocked"] is None
    for key in ("opened", "reset"):
        a, b, c = seen[key]
        assert a[5] and c[5] and not b[5], (key, seen[key])  # the first and the third shown
        assert a[4] != b[4] == c[4] and a[1] == b[1] and b[0] > a[0] + 0.5 * a[2], (key, seen[key])
        assert [t.split("##")[0] for t in b[6]] == ["DOF curves 2", "DOF curves 3"], (key, seen[key])
    assert [r[:4] for r in seen["reset"]] == [r[:4] for r in seen["opened"]], seen
    final = [r[:4] + r[5:] for r in seen["opened"]]  # (the node ids are new after a reset)
    assert all([r[:4] + r[5:] for r in f] == final for f in seen["frames"][1:]), seen["frames"]
    assert [r[:4] + r[5:] for r in seen["from_scene_only"]] == final, seen["from_scene_only"]
    vx, vy, vw, vh = seen["view"]
    a, b, c = seen["below"]
    assert a[4] == b[4] == c[4] and (a[5], b[5], c[5]) in ((True, False, False), (False, False, True)), seen["below"]
    assert [t.split("##")[0] for t in a[6]] == ["DOF curves 1", "DOF curves 2", "DOF curves 3"], seen["below"]
    assert a[1] >= vy + vh - 1 and a[0] >= vx + 0.3 * vw - 1, seen  # right of the console, under the scene


def test_gui_a_bottom_panel_opens_under_the_scene_in_a_layout_an_earlier_session_split(xdisplay, user_dirs):
    """A layout saved with curve windows side by side keeps its split bottom dock in the next
    session, with none of them open: a bottom-dock panel opened then goes under the scene, as
    wide as it (a reviewer saw it cover the scene: docked to the split node, ImGui put it in
    the central one)."""
    from imgui_bundle import hello_imgui, imgui
    from mocapviewer.app import panel_signal, ui_panels
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=False, settings=SIZE)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        did = hello_imgui.get_runner_params().docking_params.dock_space_id_from_name(ui_panels.BOTTOM)
        imgui.internal.dock_builder_split_node(did, imgui.Dir.right, 0.5)  # (as the saved layout has it)
        ctx.yield_(2)
        app.set_panel_open(panel_signal.SPECTRUM_TITLE, True)
        ctx.yield_(4)
        w = window(panel_signal.SPECTRUM_TITLE)
        seen["panel"] = (w.pos.x, w.pos.y, w.size.x, w.size.y, w.dock_node is not None)
        seen["view"] = app.view_rect

    run_app(app, test)
    x, y, w, h, docked = seen["panel"]
    vx, vy, vw, vh = seen["view"]
    assert docked and y >= vy + vh - 1 and abs(x - vx) < 1 and abs(w - vw) < 2 and vh >= 0.5 * 900, seen


SESSION_WITH_TWO_CURVE_WINDOWS = """
import sys
from imgui_bundle.immapp import testing
from mocapviewer.app.viewer import App
app = App([(sys.argv[1], sys.argv[2])], remote=False, settings={"window_size": [1600, 900]})
def test(ctx):
    ctx.yield_(3)
    for joint in ("ltibia", "rtibia"):
        app.new_curve_window(joint=joint)
        ctx.yield_(4)
testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
            run_speed=testing.TestRunSpeed.fast)
"""


def test_gui_windows_open_under_the_scene_after_a_session_that_ended_side_by_side(xdisplay, user_dirs):
    """The next session after one that ended with two curve windows side by side (the layout
    saved with its split bottom dock, each window's node in it): the first curve window opened
    goes under the scene, as wide as it, then the next beside it and the spectrum panel as a
    tab there; none floats over the scene (a reviewer saw the first float at its old half's
    place once the empty halves were merged, and the spectrum panel cover the scene before)."""
    from mocapviewer.app import panel_signal
    from mocapviewer.app.viewer import App
    r = subprocess.run([sys.executable, "-c", SESSION_WITH_TWO_CURVE_WINDOWS, A07, M1], capture_output=True,
                       text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    app = App([(A07, M1)], remote=False, settings=SIZE)
    seen = {}

    def rect(title):
        w = window(title)
        return (w.pos.x, w.pos.y, w.size.x, w.size.y, w.dock_node is not None)

    def test(ctx):
        ctx.yield_(3)
        app.new_curve_window(joint="ltibia")
        ctx.yield_(6)
        seen["one"] = rect(app.curves[0].title)
        app.new_curve_window(joint="rtibia")
        ctx.yield_(6)
        app.set_panel_open(panel_signal.SPECTRUM_TITLE, True)
        ctx.yield_(6)
        seen["two"] = [rect(cw.title) for cw in app.curves] + [rect(panel_signal.SPECTRUM_TITLE)]
        seen["view"] = app.view_rect

    run_app(app, test)
    vx, vy, vw, vh = seen["view"]
    x, y, w, h, docked = seen["one"]
    assert docked and y >= vy + vh - 1 and abs(x - vx) < 1 and abs(w - vw) < 2, seen
    (ax, ay, aw, _, ad), (bx, by, bw, _, bd), (qx, qy, qw, _, qd) = seen["two"]
    assert ad and bd and qd and ay == by == qy >= vy + vh - 1 and bx > ax + 0.4 * vw and (qx, qw) == (bx, bw), seen


def test_gui_curve_windows_beside_a_bottom_panel_close_and_reopen(xdisplay, user_dirs):
    """With a panel in the bottom dock (the Signal panel's curve and spectrum), the first curve
    window opens beside it, the second as its tab (halves would be too narrow); closed one
    after the other and opened again, the app goes on (a reviewer saw it abort there) and the
    new window shows beside the panel again, under the scene."""
    from mocapviewer.app import panel_signal
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2)], remote=False, settings=SIZE)
    seen = {}

    def rect(title):
        w = window(title)
        return (w.pos.x, w.pos.y, w.size.x, w.size.y, w.dock_node.id_ if w.dock_node else None)

    def test(ctx):
        ctx.yield_(3)
        app.set_panel_open(panel_signal.SPECTRUM_TITLE, True)
        ctx.yield_(4)
        seen["panel"] = rect(panel_signal.SPECTRUM_TITLE)
        app.new_curve_window(joint="ltibia")
        ctx.yield_(4)
        app.new_curve_window(joint="rtibia")
        ctx.yield_(4)
        seen["two"] = [rect(cw.title) for cw in app.curves] + [rect(panel_signal.SPECTRUM_TITLE)]
        for cw in list(app.curves):  # closed one after the other
            cw.open = False
            ctx.yield_(3)
        app.new_curve_window(joint="root")
        ctx.yield_(4)
        seen["again"] = [rect(app.curves[-1].title), rect(panel_signal.SPECTRUM_TITLE)]
        seen["view"] = app.view_rect

    run_app(app, test)
    px, py, pw, ph, _ = seen["panel"]
    (ax, ay, aw, ah, an), (bx, by, bw, bh, bn), (qx, qy, qw, qh, qn) = seen["two"]
    assert abs(ay - py) < 1 and abs(qx - px) < 1 and ax > qx + 0.4 * pw and an == bn != qn
    (cx, cy, cw_, ch, cn), (rx, ry, rw, rh, rn) = seen["again"]
    vx, vy, vw, vh = seen["view"]
    assert cy >= vy + vh - 1 and cn != rn and cx > rx, seen


def test_gui_scene_only_fills_the_window_and_brings_the_panels_back(xdisplay, user_dirs):
    """View > Scene only hides the panels, the console and the curve windows (the transport
    stays): the scene fills the window but the menu, status bar and transport strip; Ctrl+Space
    brings back exactly those that were showing, in the default layout; playing is untouched."""
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2), (A09, M9), (A137, M137)], remote=False, settings=SIZE)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        for t in ("Signal", "Path editing", "Motion graph", "Blend"):
            app.set_panel_open(t, True)
        app.new_curve_window(joint="ltibia")
        app.panel_state["_open_params"] = {"dir": "/tmp"}  # a widget's state beside the panels' flags
        ctx.yield_(6)
        seen["playing"] = app.store.transport["playing"]
        ctx.menu_click("//##MainMenuBar/View/Scene only")
        ctx.yield_(6)
        seen["hidden"] = {"view": app.view_rect, "display": tuple(imgui.get_io().display_size),
                          "shown": [t for t in ("Motions", "Console", "Foot plants", "Signal", "DOF curves 1")
                                    if window(t) is not None and window(t).active],
                          "transport": window("Transport") is not None and window("Transport").active}
        ctx.key_down(imgui.Key.left_ctrl)
        ctx.key_press(imgui.Key.space)
        ctx.key_up(imgui.Key.left_ctrl)
        ctx.yield_(6)
        seen["playing_after"] = app.store.transport["playing"]
        docked_layout(app, seen, "back")
        seen["back_open"] = (app.panel_open("Signal"), app.panel_open("Foot plants"), app.curves[0].open)
        seen["widget_state"] = app.panel_state.get("_open_params")

    run_app(app, test)
    h = seen["hidden"]
    W, H = h["display"]
    vx, vy, vw, vh = h["view"]
    assert h["shown"] == [] and h["transport"], h
    assert vw >= W - 2 and vh >= H - 130 and vw * vh >= 0.85 * W * H, h  # menu, status, transport
    assert seen["playing_after"] == seen["playing"]  # ctrl+space is not space
    assert seen["back_open"] == (True, True, True)
    assert seen["widget_state"] == {"dir": "/tmp"}
    check_layout(seen["back"])

def test_gui_opens_maximized_on_the_work_area(xdisplay, user_dirs):
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App, display_work_area
    app = App([(A07, M1)], remote=False, open_panels=False)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        ds = imgui.get_io().display_size
        seen["size"] = (int(ds.x), int(ds.y))
        seen["view"] = app.view_rect

    run_app(app, test)
    x, y, w, h = display_work_area()
    assert seen["size"] == (w, h)
    vx, vy, vw, vh = seen["view"]
    assert vw >= 0.6 * w and vh >= 0.6 * h


# ------------------------------------------------------------------ framing and arrange
def screen_box(app, names):
    """Pixel extent (w, h) of the named characters at their frames, in the 3D view."""
    pts = np.concatenate([app.world_position_at(app.store.motions[n]) for n in names])
    px, ok = app.project(pts)
    assert ok.all()
    return np.ptp(px[:, 0]), np.ptp(px[:, 1])


def test_gui_framing_fills_the_view_and_arrange_spreads(xdisplay, user_dirs):
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2)], remote=False, open_panels=False, settings=SIZE)
    seen = {}

    def test(ctx):
        ctx.yield_(4)
        seen["start"] = screen_box(app, ["07_01.amc", "07_02.amc"])
        seen["view"] = app.view_rect
        before = [list(e.display["offset"]) for e in app.store.motions.values()]
        ctx.menu_click("//##MainMenuBar/View/Arrange characters")
        ctx.yield_(3)
        seen["arranged"] = [list(e.display["offset"]) for e in app.store.motions.values()]
        seen["after_arrange"] = screen_box(app, ["07_01.amc", "07_02.amc"])
        ctx.mouse_move_to_pos((app.view_rect[0] + 30, app.view_rect[1] + 30))
        ctx.mouse_click(0)
        app.camera.distance *= 3  # zoomed out, then A frames all again
        ctx.key_press(imgui.Key.a)
        ctx.yield_(2)
        seen["frame_all"] = screen_box(app, ["07_01.amc", "07_02.amc"])
        ctx.key_down(imgui.Key.left_ctrl)
        ctx.key_press(imgui.Key.z)
        ctx.key_up(imgui.Key.left_ctrl)
        ctx.yield_(2)
        seen["undone"] = [list(e.display["offset"]) for e in app.store.motions.values()] == before

    run_app(app, test)
    vw, vh = seen["view"][2:]
    for key in ("start", "after_arrange", "frame_all"):
        w, h = seen[key]
        fill = max(w / vw, h / vh)
        assert 0.5 <= fill <= 0.75, (key, fill)  # about 70 % of the view (the box's corners span 70 %)
    (x1, _, z1), (x2, _, z2) = seen["arranged"]
    e1, e2 = app.store.motions.values()
    # the two walks started 2 cm apart; arranged, their starts are 1 m apart
    from dataclasses import replace
    from mocapviewer.console.cmd_arrange import start_and_travel
    e1 = replace(e1, display=replace(e1.display, offset=(x1, 0, z1)))
    e2 = replace(e2, display=replace(e2.display, offset=(x2, 0, z2)))
    assert abs(np.linalg.norm(start_and_travel(e1)[0] - start_and_travel(e2)[0]) - 1.0) < 1e-6
    assert seen["undone"]


# ------------------------------------------------------------------ DOF curves
def covers(lim, y, slack=0.3):
    """The y limits hold the curve and are not much wider than it."""
    lo, hi = float(np.min(y)), float(np.max(y))
    span = max(hi - lo, 1e-6)
    return lim[0] <= lo + 1e-6 and lim[1] >= hi - 1e-6 and (lim[1] - lim[0]) <= span * (1 + slack) + 1e-6


def test_gui_normalize_draws_each_curve_over_its_own_range(xdisplay, user_dirs):
    """HDM05's root turns sit hundreds of degrees apart (rx about 1770, rz about -360): fitted
    together each is a flat line.  "normalize" draws each over -1..1 from its own range (the
    axis fits -1..1), the readout keeps the values; off again, the degrees come back."""
    from mocapviewer.app.viewer import App
    from conftest import DATA
    app = App([(str(DATA / "HDM_mm.asf"), str(DATA / "HDM_mm_hopBothLegs1hops_031_120.amc"))], remote=False,
              open_panels=False, settings=SIZE)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        cw = app.new_curve_window(None, "root")
        cw.dofs = {"rx", "ry", "rz"}
        ctx.yield_(4)
        ctx.set_ref(window(cw.title))
        seen["raw"] = cw.drawn["ylim"]
        ctx.item_click(f"normalize##norm{cw.id}")
        ctx.yield_(4)
        seen["normalized"] = (cw.drawn["ylim"], cw.normalize)
        ctx.item_click(f"normalize##norm{cw.id}")
        ctx.yield_(4)
        seen["back"] = cw.drawn["ylim"]

    run_app(app, test)
    m = app.store.motions[next(iter(app.store.motions))].motion
    root = np.concatenate([m.channels[:, m.skeleton.channel_index("root", d)] for d in ("rx", "ry", "rz")])
    assert covers(seen["raw"], root) and seen["raw"][1] - seen["raw"][0] > 300, seen
    (lo, hi), on = seen["normalized"]
    assert on and -1.3 < lo <= -1.0 and 1.0 <= hi < 1.3, seen
    assert covers(seen["back"], root), seen


def test_gui_curves_fit_after_a_joint_change_an_edit_and_a_double_click(xdisplay, user_dirs):
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=False, open_panels=False, settings=SIZE)
    seen = {}

    def ch(joint, dof, motion=None):
        m = motion or app.store.motions["07_01.amc"].motion
        return m.channels[:, m.skeleton.channel_index(joint, dof)]

    def test(ctx):
        ctx.yield_(3)
        ctx.item_click("//Motions/DOF curves")
        ctx.yield_(4)
        cw = app.curves[0]
        ctx.set_ref(window(cw.title))
        seen["root"] = (cw.drawn["ylim"], [ch("root", d) for d in ("rx", "ry", "rz")], list(cw.drawn["legend"]))
        seen["root_colors"] = dict(cw.drawn["colors"])
        # the joint combo: root -> ltibia; the range follows the knee's 0..72 degrees
        ctx.combo_click("joint/ltibia")
        ctx.yield_(3)
        seen["ltibia_colors"] = dict(cw.drawn["colors"])
        seen["ltibia"] = (cw.drawn["ylim"], ch("ltibia", "rx"), list(cw.drawn["curves"]))
        # an edit of that joint: the range follows; the original shows, lighter, once in the legend
        app.run("band_gain 07_01.amc ltibia 2-3 2.5")
        ctx.yield_(3)
        seen["edited"] = (cw.drawn["ylim"], ch("ltibia", "rx"), list(cw.drawn["curves"]), list(cw.drawn["legend"]))
        # zoom with the wheel, then a double-click fits again
        px, py, pw, ph = cw.plot_rect
        ctx.mouse_move_to_pos((px + pw * 0.5, py + ph * 0.5))
        for _ in range(4):
            ctx.mouse_wheel_y(2)
        ctx.yield_(3)
        seen["zoomed"] = cw.drawn["ylim"]
        ctx.mouse_double_click(0)
        ctx.yield_(3)
        seen["double_click"] = cw.drawn["ylim"]
        # a translation: cm on the right axis
        ctx.combo_click("joint/root")
        ctx.yield_(2)
        ctx.item_click(f"tx##dof{cw.id}")
        ctx.yield_(3)
        seen["tx"] = (cw.drawn.get("y2lim"), ch("root", "tx") * app.world_scale(app.store.motions["07_01.amc"]) * 100)

    run_app(app, test)
    # an axis keeps its colour whatever the joint (root's rx was yellow, the knee's red)
    assert seen["ltibia_colors"]["rx"] == seen["root_colors"]["rx"], seen
    assert len({seen["root_colors"][d] for d in ("rx", "ry", "rz")}) == 3
    lim, ys, legend = seen["root"]
    assert covers(lim, np.concatenate(ys), 0.35) and legend == ["rx", "ry", "rz"]
    lim, y, curves = seen["ltibia"]
    assert covers(lim, y) and curves == ["rx"]  # one curve, no 'original' for an unedited joint
    lim, y, curves, legend = seen["edited"]
    assert covers(lim, y) and curves == ["rx original", "rx"] and legend == ["rx"]
    z = seen["zoomed"]
    assert z[1] - z[0] < 0.85 * (lim[1] - lim[0])  # the wheel zoomed in
    assert covers(seen["double_click"], y)
    y2, tx_cm = seen["tx"]
    assert y2 is not None and covers(y2, tx_cm, 0.5)


def test_gui_curve_toggles_wrap_and_readout_sits_under_the_plot(xdisplay, user_dirs):
    """A curve window 230 px wide: the six root toggles wrap inside it; the value readout is a
    line under the plot, not on the curves."""
    from imgui_bundle import imgui
    from mocapviewer.app import plugins
    from mocapviewer.app.ui_curves import CurveWindow, draw_curve_window
    from mocapviewer.app.viewer import App
    cw = CurveWindow(99, None, "root")
    rects = {}

    @plugins.panel("Narrow curves", default_open=True)
    def narrow(app):
        imgui.begin_child("narrow", imgui.ImVec2(230, 420))
        right = imgui.get_cursor_screen_pos().x + imgui.get_content_region_avail().x
        draw_curve_window(app, cw)
        rects["right"] = right
        rects["readout_top"] = imgui.get_item_rect_min().y
        imgui.end_child()

    try:
        app = App([(A07, M1)], remote=False, open_panels=False, settings=SIZE)
        app.set_panel_open("Narrow curves", True)

        def test(ctx):
            ctx.yield_(4)
            for d in ("tx", "ty", "tz", "rx", "ry", "rz"):
                info = ctx.item_info(f"//Narrow curves/**/{d}##dof99")
                rects[d] = (info.rect_full.min.x, info.rect_full.min.y, info.rect_full.max.x)

        run_app(app, test)
    finally:
        plugins.PANELS.pop("Narrow curves", None)
    assert all(rects[d][2] <= rects["right"] + 1 for d in ("tx", "ty", "tz", "rx", "ry", "rz"))
    assert len({round(rects[d][1]) for d in ("tx", "ty", "tz", "rx", "ry", "rz")}) > 1  # more than one row
    px, py, pw, ph = cw.plot_rect
    assert rects["readout_top"] >= py + ph  # under the plot area


# ------------------------------------------------------------------ Motions panel
def test_gui_motion_names_visible_marks_and_buttons_reachable(xdisplay, user_dirs):
    from mocapviewer.app.viewer import App
    pairs = [(A07, M1), (A07, M2), (A09, M9), (A137, M137)] + [(A07, M1)] * 3  # 7 motions
    app = App(pairs, remote=False, open_panels=False, settings=SIZE)
    long_name = "walk_drunk_137_16_take_two.amc"
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        app.run(["load", A137, M137, "as", long_name])
        app.run("band_gain 07_01.amc ltibia 2-3 2.5")
        ctx.yield_(3)
        seen["rows"] = dict(app.shown["motions"])
        # the buttons under the list stay reachable with 8 motions
        ctx.item_click("//Motions/Frame it (F)")
        seen["sel_at_click"] = app.store.selected
        ctx.item_click("//Motions/Curves of this motion")
        ctx.yield_(2)
        seen["curves"] = len(app.curves)
        seen["pinned"] = app.curves[-1].motion if app.curves else None
        # the last row is reached by scrolling the list (the wheel over it)
        table = [c for c in window("Motions").dc.child_windows if "motions_table" in c.name][0]
        ctx.mouse_move_to_pos((table.pos.x + table.size.x / 2, table.pos.y + table.size.y / 2))
        ctx.mouse_wheel_y(-20)
        ctx.yield_(2)
        ctx.item_click(f"//Motions/**/{long_name}/###sel")
        ctx.yield_(2)
        seen["selected"] = app.store.selected

    run_app(app, test)
    rows = seen["rows"]
    assert len(rows) == 8
    for name, r in rows.items():
        if len(name) <= len("137_16(2).amc"):
            assert r["cell"][1] - r["cell"][0] >= r["name_width"], name  # the whole name shows
    assert rows["07_01.amc"]["mark"] == "*" and rows["07_02.amc"]["mark"] == ""
    assert seen["curves"] == 1 and seen["selected"] == long_name
    assert seen["pinned"] == seen["sel_at_click"] is not None  # the window shows that motion, not the selection
    from mocapviewer.app.ui_panels import motion_tooltip
    tip = motion_tooltip(app.store, app.store.motions[long_name])
    assert tip.startswith(long_name) and "137_16.amc" in tip and "frames" in tip


# ------------------------------------------------------------------ one clock
def test_gui_clock_wraps_each_motion_and_says_one_time(xdisplay, user_dirs):
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2), (A137, M137)], remote=False, open_panels=False, settings=SIZE)
    seen = {"frames": [], "times": [], "texts": []}

    def test(ctx):
        ctx.yield_(3)
        app.run("show 137_16.amc off")  # 12.8 s, hidden: the timeline is 07_02's 3.45 s
        app.run("select 07_01.amc")
        app.run("speed 4")
        seen["duration"] = app.store.duration()
        ctx.item_click("//Transport/Play")
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < 4.0:
            ctx.yield_()
            seen["frames"].append(app.frame_of("07_01.amc"))
            seen["times"].append(app.store.transport["time"])
            seen["texts"].append((app.shown.get("transport_clock"), app.shown.get("status_clock")))
        ctx.item_click("//Transport/Pause")
        ctx.yield_(2)
        seen["paused"] = (app.shown["transport_clock"], app.shown["status_clock"])

    run_app(app, test)
    dur = seen["duration"]
    assert abs(dur - 414 / 120) < 1e-9
    t, f = np.array(seen["times"]), np.array(seen["frames"])
    assert t.max() <= dur + 1e-9 and (np.diff(t) < 0).any()  # the clock wrapped at the timeline's end
    # 07_01 (316 frames) wrapped at its own end while the clock ran on: never held on its last frame
    wrapped = (np.diff(f) < 0) & (np.diff(t) > 0)
    assert wrapped.any()
    assert np.all(f[t * 120 > 330] < 315)
    same = [a == b for a, b in seen["texts"][2:] if a and b]
    assert same and sum(same) >= 0.9 * len(same)  # Transport and status bar say the same (playing: one frame apart)
    assert seen["paused"][0] == seen["paused"][1]


# ------------------------------------------------------------------ console
def test_gui_keys_typed_right_after_enter_at_low_fps_are_kept(xdisplay, user_dirs):
    """At ~6 fps the first keys typed after Enter were lost ('help x' arrived as 'lp x'). The
    keys go into ImGui's event queue as a window system delivers them, Enter and the next
    characters together between two slow frames (the app runs without the Test Engine, which
    replaces the host's events with its own)."""
    from imgui_bundle import hello_imgui, imgui, immapp
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=False, open_panels=False, settings=SIZE)
    rp = app.runner_params()
    gui = rp.callbacks.show_gui
    frame = [0]
    seen = {}

    def keys(text):
        """A keyboard's events for ``text``: key down, the character, key up ("\n" is Enter)."""
        io = imgui.get_io()
        for c in text:
            key = {" ": imgui.Key.space, "\n": imgui.Key.enter}.get(c) or getattr(imgui.Key, c if c.isalpha() else f"_{c}")
            io.add_key_event(key, True)
            if c != "\n":
                io.add_input_character(ord(c))
            io.add_key_event(key, False)

    script = {3: lambda: setattr(app.console, "focus_input", True),
              6: lambda: keys("frame 10"),
              16: lambda: keys("\nhelp frame"),  # all between two frames
              30: lambda: keys("\nframe 20"),
              44: lambda: keys("\n"),
              50: lambda: seen.update(input=app.console.input),
              52: lambda: setattr(hello_imgui.get_runner_params(), "app_shall_exit", True)}

    def slow_gui():
        gui()
        time.sleep(0.15)  # a slow machine: ~6 fps
        script.get(frame[0], lambda: None)()
        frame[0] += 1

    rp.callbacks.show_gui = slow_gui
    immapp.run(rp, app.addons())
    cmds = [t for t, k in app.console.lines if k == "cmd"]
    assert cmds[-3:] == ["> frame 10", "> help frame", "> frame 20"], cmds
    assert app.frame_of("07_01.amc") == 20
    assert seen["input"] == ""


def test_gui_double_click_selects_at_low_fps(xdisplay, user_dirs):
    """Down, up, down: three frames, 0.6 s at 5 fps, longer than ImGui's 0.3 s double-click."""
    from imgui_bundle import imgui
    from mocapviewer.app import plugins
    from mocapviewer.app.viewer import App
    from test_gui_viewer import bone_screen_point

    @plugins.panel("Slow", default_open=True)
    def slow(app):
        time.sleep(0.2)

    try:
        app = App([(A07, M1), (A07, M2)], remote=False, open_panels=False, settings=SIZE)
        app.set_panel_open("Slow", True)
        seen = {}

        def test(ctx):
            ctx.yield_(3)
            app.run("offset 07_02.amc 1.2 0")
            app.run("select 07_01.amc")
            ctx.mouse_move_to_pos((app.view_rect[0] + 30, app.view_rect[1] + 30))
            ctx.mouse_click(0)
            ctx.key_press(imgui.Key._1)
            ctx.key_press(imgui.Key.a)
            ctx.yield_(2)
            ctx.mouse_move_to_pos(bone_screen_point(app, "07_02.amc"))
            t0 = time.perf_counter()
            ctx.mouse_double_click(0)
            seen["took"] = time.perf_counter() - t0
            ctx.yield_(2)
            seen["selected"] = app.store.selected

        run_app(app, test)
    finally:
        plugins.PANELS.pop("Slow", None)
    assert seen["took"] > 0.3 and seen["selected"] == "07_02.amc"


def test_console_scrollback_shows_a_long_answer_from_its_start(xdisplay, user_dirs):
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=False, open_panels=False, settings=SIZE)
    seen = {}

    def test(ctx):
        from imgui_bundle import imgui
        ctx.yield_(3)
        app.run("help")  # about 80 lines
        ctx.yield_(3)
        w = imgui.internal.find_window_by_name("Console")
        child = [c for c in w.dc.child_windows if "scrollback" in c.name][0]
        line_h = imgui.get_text_line_height() + 1
        anchor = max(i for i, (t, k) in enumerate(app.console.lines) if t == "> help")
        anchor = app.console.row_of[anchor]  # (its row: long lines wrap)
        seen["top_line"] = child.scroll.y / line_h
        seen["anchor"] = anchor
        # a line logged while the user reads further up does not move the view
        app.log("remote control: something happened")
        ctx.yield_(3)
        seen["after_log"] = child.scroll.y / line_h
        app.run("frame 3")  # a short answer: back to the bottom
        ctx.yield_(3)
        seen["bottom"] = (child.scroll.y, child.scroll_max.y)
        # the console's font is monospace (help's columns line up) and the console wraps by it
        from mocapviewer.app.ui_console import CONSOLE_PAD
        f = app.mono_font
        imgui.push_font(f, f.legacy_size)
        seen["widths"] = (imgui.calc_text_size("iiii").x, imgui.calc_text_size("MMMM").x)
        imgui.pop_font()
        width = child.size.x - 4 * CONSOLE_PAD - imgui.get_style().scrollbar_size
        seen["cols"] = (app.console._wrap[0], int(width // (seen["widths"][1] / 4)))

    run_app(app, test)
    assert abs(seen["top_line"] - seen["anchor"]) <= 1  # the command line at the top of the view
    assert seen["after_log"] == seen["top_line"]
    assert abs(seen["bottom"][0] - seen["bottom"][1]) <= 1
    assert seen["widths"][0] == seen["widths"][1] > 0
    assert seen["cols"][0] == seen["cols"][1], seen["cols"]


# ------------------------------------------------------------------ foot plants panel
def test_gui_footplant_method_box_shows_the_method_in_effect(xdisplay, user_dirs):
    from mocapviewer.app import panel_footplants as pf
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A137, M137)], remote=False, open_panels=False, settings=SIZE)
    app.set_panel_open(pf.TITLE, True)
    seen = {}

    def shown():
        e = app.selected_entry()
        return pf.METHOD_NAMES[pf._ui["method"]], pf.plant_source(e)

    def test(ctx):
        ctx.yield_(3)
        app.run("select 07_01.amc")
        for method in ("knee", "threshold"):
            app.run(f"detect_footplants 07_01.amc {method}")
            ctx.yield_(2)
            seen[method] = shown()
        app.run("left_heel_strikes 07_01.amc 0 30")
        ctx.yield_(2)
        seen["user"] = shown()
        app.run("average_motion 137_16.amc as drunk")
        app.run("blend_motion 07_01.amc drunk ALL 0.5 as blended.amc")
        app.run("select blended.amc")
        ctx.yield_(2)
        seen["blend"] = shown()

    run_app(app, test)
    assert seen["knee"] == ("knee", "detected (knee)")
    assert seen["threshold"] == ("threshold", "detected (threshold)")
    assert seen["user"][1] == "detected (threshold); user: left heel"
    assert seen["blend"][1].startswith("inherited from 07_01.amc")


# ------------------------------------------------------------------ files and messages
def test_gui_open_window_browses_folders_and_pairs_the_asf(xdisplay, user_dirs, monkeypatch):
    from mocapviewer.app.viewer import App
    app = App([], remote=False, open_panels=False, settings=SIZE)
    app.panel_state["_open_params"] = {"dir": str(ROOT), "picked": [], "files": str(ROOT)}
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        app.set_panel_open("_open", True)
        ctx.yield_(2)
        ctx.item_click("//Open files/**/assets\\/")
        ctx.yield_(2)
        seen["dir"] = app.panel_state["_open_params"]["dir"]
        ctx.item_click("//Open files/**/07_01.amc##file")
        ctx.item_click("//Open files/**/09_01.amc##file")
        ctx.yield_(2)
        seen["picked"] = list(app.panel_state["_open_params"]["picked"])
        ctx.item_click("//Open files/Load")
        ctx.yield_(3)
        seen["loaded"] = list(app.store.motions)
        seen["closed"] = not app.panel_open("_open")

    run_app(app, test)
    assert seen["dir"] == str(ASSETS)
    assert [os.path.basename(p) for p in seen["picked"]] == ["07_01.amc", "09_01.amc"]
    assert seen["loaded"] == ["07_01.amc", "09_01.amc"] and seen["closed"]
    assert app.store.motions["09_01.amc"].asf_path.endswith("09.asf")


def test_open_window_lists_and_pairs(tmp_path):
    from pathlib import Path

    from mocapviewer.app.ui_files import listing, loads_for
    (tmp_path / "sub").mkdir()
    (tmp_path / ".hidden").mkdir()
    for n in ("07.asf", "07_01.amc", "09_01.amc", "notes.txt"):
        (tmp_path / n).write_text("x")
    dirs, files = listing(tmp_path)
    assert [d.name for d in dirs] == ["sub"] and [f.name for f in files] == ["07.asf", "07_01.amc", "09_01.amc"]
    got = loads_for([tmp_path / "07_01.amc", tmp_path / "09_01.amc"])
    assert got == [(tmp_path / "07_01.amc", tmp_path / "07.asf"), (tmp_path / "09_01.amc", tmp_path / "07.asf")]
    (tmp_path / "09.asf").write_text("x")
    assert loads_for([tmp_path / "09_01.amc"]) == [(tmp_path / "09_01.amc", Path(tmp_path / "09.asf"))]
    assert loads_for([Path("/nowhere/16_11.amc")]) == [(Path("/nowhere/16_11.amc"), None)]


def test_load_error_popup_drops_the_usage_line():
    from mocapviewer.app.ui_panels import error_text
    assert error_text("x.asf:3: expected ':version'\nusage: load ASF AMC") == "x.asf:3: expected ':version'"
    assert error_text("x.amc:12: bad number 'a'") == "x.amc:12: bad number 'a'"
    assert error_text(None) == ""


def test_no_display_says_so_and_exits_2(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env["XDG_CONFIG_HOME"] = str(tmp_path)
    r = subprocess.run([sys.executable, "-m", "mocapviewer.cli", A07, M1], capture_output=True, text=True,
                       env=env, timeout=120)
    assert r.returncode == 2
    assert r.stderr == "error: no display (set DISPLAY, or render offscreen with mocapviewer render)\n"


def test_gui_the_selected_motion_row_stands_out_more_than_the_hovered_one(xdisplay, user_dirs):
    """The Motions list's selected row in the accent colour, the row under the mouse a faint
    grey: the theme had the hover bright blue and the selection faint grey, and a user took
    the hovered motion for the selected one."""
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2)], remote=False, open_panels=False, settings=SIZE)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        st = imgui.get_style()
        sel, hov = st.color_(imgui.Col_.header), st.color_(imgui.Col_.header_hovered)
        seen["sel"], seen["hov"] = (sel.x, sel.y, sel.z, sel.w), (hov.x, hov.y, hov.z, hov.w)
        seen["accent"] = tuple(getattr(st.color_(imgui.Col_.tab_selected), k) for k in "xyz")

    run_app(app, test)
    assert seen["sel"][:3] == pytest.approx(seen["accent"]) and seen["sel"][3] > 2 * seen["hov"][3], seen
    assert max(seen["hov"][:3]) - min(seen["hov"][:3]) < 0.05, seen  # a grey
