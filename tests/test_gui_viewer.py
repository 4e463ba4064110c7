"""GUI tests: the real viewer driven like a person with the ImGui Test Engine under Xvfb.

Each test starts the app (imgui-bundle runner + moderngl on llvmpipe), runs a test function
that clicks, drags, types and presses keys, and asserts on the store and the camera.
"""
from __future__ import annotations

import importlib.util
import threading

import numpy as np
import pytest

from conftest import ASSETS

pytestmark = pytest.mark.skipif(importlib.util.find_spec("imgui_bundle") is None, reason="imgui-bundle is not installed")

A07 = str(ASSETS / "07.asf")
M1 = str(ASSETS / "07_01.amc")
M2 = str(ASSETS / "07_02.amc")


def run_app(app, test_fn):
    from imgui_bundle.immapp import testing
    testing.run(test_function=test_fn, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)


def type_command(ctx, line, app=None):
    """Type a line into the console and press Enter (with ``app``, first bring the Console's
    tab to the front: a DOF curve window may hide it)."""
    from imgui_bundle import imgui
    if app is not None:
        app.focus_console()
        ctx.yield_(2)
    ctx.item_click("//Console/##console_input")
    ctx.key_chars(line)
    ctx.key_press(imgui.Key.enter)
    ctx.yield_(2)


def bone_screen_point(app, name, joint="lfemur"):
    """Window pixel of the middle of a bone of a character at its current frame."""
    e = app.store.motions[name]
    arr = app.cache.get(e.motion)
    f = app.store.frame_of(name)
    j = e.motion.skeleton.index(joint)
    mid = (arr.starts[f, j] + arr.positions[f, j]) / 2 + app.world_offset(e)
    px, ok = app.project(mid[None])
    assert ok[0]
    return float(px[0, 0]), float(px[0, 1])


def test_gui_the_files_a_session_starts_with_are_no_undo_step(xdisplay, user_dirs, tmp_path):
    """Ctrl+Z right after start unloaded the files given on the command line, one a press
    ("Undo load ..."): they are the session's start, as an opened project is (nothing unsaved:
    the title had a '*' and Quit asked to save an untouched session); what is done after them
    is undoable as before."""
    from mocapviewer.app.viewer import App
    from imgui_bundle import imgui
    app = App([(A07, M1), (A07, M2)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        seen["start"] = (list(app.store.motions), app.store.history())
        seen["unsaved"] = app.store.has_unsaved_work()  # nothing done yet: nothing to ask about at quit
        ctx.mouse_move("//##MainMenuBar")  # (the keys go to the app, not a text box)
        ctx.key_press(imgui.Key.mod_ctrl | imgui.Key.z)
        ctx.yield_(2)
        seen["after_ctrl_z"] = list(app.store.motions)
        app.run(["band_gain", "07_01.amc", "ALL", "2", "1.5"])
        ctx.yield_(1)
        app.run(["undo"])
        ctx.yield_(1)
        seen["undone"] = (list(app.store.motions), app.store.get("07_01.amc").edits)

    run_app(app, test)
    assert seen["start"] == (["07_01.amc", "07_02.amc"], []) and seen["unsaved"] is False, seen
    # a project opened with a file beside it is not the project as saved: unsaved
    assert app.run(["save_project", str(tmp_path / "p.mvproj")])["ok"]
    app2 = App([["open_project", str(tmp_path / "p.mvproj")], (str(ASSETS / "09.asf"), str(ASSETS / "09_01.amc"))], remote=False,
               settings={"window_size": [1600, 900]})
    got = {}

    def test2(ctx):
        ctx.yield_(3)
        got["motions"], got["unsaved"] = list(app2.store.motions), app2.store.has_unsaved_work()

    run_app(app2, test2)
    assert got == {"motions": ["07_01.amc", "07_02.amc", "09_01.amc"], "unsaved": True}, got
    assert seen["after_ctrl_z"] == ["07_01.amc", "07_02.amc"], seen
    assert seen["undone"] == (["07_01.amc", "07_02.amc"], ()), seen


def test_gui_a_curve_window_of_a_closed_motion_says_it_follows_the_selection(xdisplay, user_dirs):
    """A window pinned to a motion that is closed showed the selection's curves under the closed
    motion's name ("DOF curves 1: 07_01.amc" over 07_02's): it follows the selection, titled so."""
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        cw = app.show_curves("07_01.amc", "ltibia", ["rx"])
        ctx.yield_(3)
        seen["pinned"] = cw.title
        app.run(["close", "07_01.amc"])
        ctx.yield_(3)
        seen["after"] = (cw.title, cw.drawn.get("motion"), app.store.selected)
        app.run(["undo"])  # the close undone: pinned to it again
        ctx.yield_(3)
        seen["undone"] = (cw.motion, cw.title)

    run_app(app, test)
    assert seen["pinned"].startswith("DOF curves 1: 07_01.amc###"), seen
    title, drawn, selected = seen["after"]
    assert title.startswith("DOF curves 1###") and selected == "07_02.amc", seen
    assert drawn == "07_02.amc", seen
    assert seen["undone"][0] == "07_01.amc" and seen["undone"][1].startswith("DOF curves 1: 07_01.amc###"), seen


def test_gui_f_in_the_top_view_frames_the_path_being_edited(xdisplay, user_dirs):
    """F with the selected motion's path shown (root_path: being edited) frames its whole
    root track, so every control point is in view from the top (a pose alone left all but one
    handle off view); without the path, the pose as before."""
    from mocapviewer.app.viewer import App
    from mocapviewer.app import panel_path
    from imgui_bundle import imgui
    app = App([(A07, M1)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def in_view(pts):
        px, ok = app.project(pts)
        x, y, w, h = app.view_rect
        return int(np.sum(ok & (px[:, 0] >= x) & (px[:, 0] <= x + w) & (px[:, 1] >= y) & (px[:, 1] <= y + h)))

    def test(ctx):
        ctx.yield_(3)
        app.run(["root_path", "07_01.amc"])
        app.set_view("top")
        ctx.yield_(2)
        ctx.mouse_move_to_pos(imgui.ImVec2(app.view_rect[0] + app.view_rect[2] / 2, app.view_rect[1] + app.view_rect[3] / 2))
        ctx.key_press(imgui.Key.f)
        ctx.yield_(3)
        hp = panel_path.handles_world(app, app.store.get("07_01.amc"))
        seen["path"] = (in_view(hp), len(hp))
        app.run(["display_root_path", "07_01.amc"])  # hidden: F frames the pose
        ctx.yield_(2)
        ctx.key_press(imgui.Key.f)
        ctx.yield_(3)
        seen["pose"] = in_view(hp)

    run_app(app, test)
    n_in, n = seen["path"]
    assert n >= 4 and n_in == n, seen
    assert seen["pose"] < n, seen


def names_of(app):
    return list(app.store.motions)


def test_gui_the_motions_list_scrolls_to_the_motion_selected(xdisplay, user_dirs):
    """Nine motions in a short Motions panel: the one selected last (loaded, or picked) is
    scrolled into view (a new user's sixth motion sat below the list's end, selected)."""
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)] * 9, remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        ctx.yield_(4)
        names = list(app.store.motions)
        for name in (names[-1], names[0], names[-1]):
            app.run(["select", name])
            ctx.yield_(4)
            rows = app.shown.get("motion_rows", {})
            seen[len(seen)] = (name, rows.get(name), sum(rows.values()), len(rows))

        # a click on a row in view selects it and scrolls nothing: a double-click stays on it
        app.run(["select", names[-1]])  # (the list at its end; a row near its top is clicked)
        ctx.yield_(4)
        target = [n for n in names if app.shown["motion_rows"].get(n)][1]
        seen["target"] = target
        row = app.shown["motions"][target]
        ctx.mouse_move_to_pos((row["cell"][0] + 20, row["y"]))
        ctx.mouse_click(0)
        ctx.yield_(3)
        seen["clicked"] = (app.store.selected, app.shown["motions"][target]["y"] == row["y"])
        ctx.mouse_double_click(0)
        ctx.yield_(3)
        seen["double"] = app.store.selected

    run_app(app, test)
    clicked, double, target = seen.pop("clicked"), seen.pop("double"), seen.pop("target")
    for name, visible, n_visible, n in seen.values():
        assert visible, seen
    assert min(v[2] for v in seen.values()) < 9, seen  # (the list is short: some rows are hidden)
    assert clicked == (target, True) and double == target, (clicked, double, target)


def test_gui_a_frame_typed_in_the_transport_is_gone_to(xdisplay, user_dirs):
    """The Transport's frame field: a number typed and Enter go to that frame of the selected
    motion (kept within it); the field then shows the frame the clock is at."""
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        app.run(["select", "07_02.amc"])
        ctx.yield_(2)
        for typed in ("123", "9999"):
            ctx.item_input_value("//Transport/##frame", typed)
            ctx.yield_(3)
            seen[typed] = app.store.frame_of("07_02.amc")
        app.run(["play"])  # typed by hand while playing: click, the digits, Enter
        ctx.yield_(2)
        ctx.set_ref("")
        ctx.item_click("//Transport/##frame")
        ctx.key_chars("100")
        ctx.key_press(imgui.Key.enter)
        ctx.yield_(2)
        seen["typing"] = imgui.get_io().want_text_input  # the field let go of the keyboard after Enter
        ctx.key_press(imgui.Key.space)  # so Space pauses, as in the scene
        ctx.yield_(2)
        seen["playing"] = app.store.transport["playing"]
        type_command(ctx, "frame 7", app)  # the console keeps its line active after Enter ...
        seen["console"] = (imgui.get_io().want_text_input, app.store.frame_of("07_02.amc"))
        ctx.set_ref("")
        ctx.item_click("//Transport/##frame")  # ... and the frame field still lets go after it
        ctx.key_chars("50")
        ctx.key_press(imgui.Key.enter)
        ctx.yield_(2)
        seen["again"] = (imgui.get_io().want_text_input, app.store.frame_of("07_02.amc"))

    run_app(app, test)
    assert {k: seen[k] for k in ("123", "9999")} == {"123": 123, "9999": 414}, seen
    assert seen["typing"] is False and seen["playing"] is False, seen
    assert seen["console"] == (True, 7) and seen["again"] == (False, 50), seen


def test_gui_escape_closes_an_open_menu(xdisplay, user_dirs):
    """Escape closes an open menu (Edit, View) as it closes the dialogs; it had to be clicked
    again.  Escape with nothing open changes nothing."""
    from imgui_bundle import imgui
    from imgui_bundle.imgui.test_engine import TestAction
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        for menu in ("Edit", "View"):
            ctx.menu_action(TestAction.open, f"//##MainMenuBar/{menu}")
            ctx.yield_(2)
            seen[menu] = [imgui.is_popup_open("", imgui.PopupFlags_.any_popup_id)]
            ctx.key_press(imgui.Key.escape)
            ctx.yield_(2)
            seen[menu].append(imgui.is_popup_open("", imgui.PopupFlags_.any_popup_id))
        ctx.key_press(imgui.Key.escape)
        ctx.yield_(2)
        seen["motions"] = list(app.store.motions)

    run_app(app, test)
    assert seen["Edit"] == [True, False] and seen["View"] == [True, False], seen
    assert seen["motions"] == ["07_01.amc"]


def test_gui_joint_names_sit_where_the_joints_turn(xdisplay, user_dirs):
    """A joint's name sits at its pivot, as in MotionBuilder and Blender: an ASF bone at its
    start (lfemur at the hip, where lhipjoint ends; it sat at the knee), a BVH joint at its own
    position (LeftUpLeg at the hip, LeftLeg at the knee), End Sites unnamed."""
    from conftest import DATA
    from mocapviewer.app.viewer import App
    from mocapviewer.io.bvh import joint_points
    bvh = str(DATA / "bvh" / "cgspeed_02_01_first10.bvh")
    app = App([(A07, M1), (bvh,)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        for name in ("07_01.amc", "cgspeed_02_01_first10.bvh"):
            e = app.store.motions[name]
            seen[name] = (app._named_pivots(e), app.world_positions(e)[app.store.frame_of(name)], e)

    run_app(app, test)
    (names, pts), ends, e = seen["07_01.amc"]
    sk = e.motion.skeleton
    assert names == list(e.motion.joint_names)
    np.testing.assert_allclose(pts[names.index("lfemur")], ends[sk.index("lhipjoint")], atol=1e-5)
    np.testing.assert_allclose(pts[names.index("ltibia")], ends[sk.index("lfemur")], atol=1e-5)  # the knee
    (names, pts), ends, e = seen["cgspeed_02_01_first10.bvh"]
    points = dict(joint_points(e.motion.skeleton))
    assert "LeftUpLeg" in names and not any(n.endswith("_end") for n in names), names
    for n in ("LeftUpLeg", "LeftLeg", "Hips"):
        np.testing.assert_allclose(pts[names.index(n)], ends[points[n]], atol=1e-5)


def test_joint_names_that_would_overlap_are_left_out():
    """The joint-name labels: a box overlapping one kept before it is left out, a box just
    beside one is kept, unshown joints (None) are skipped (names of close joints piled up)."""
    from mocapviewer.app.viewer import apart
    boxes = [(0, 0, 40, 10), (30, 5, 70, 15), None, (40, 0, 80, 10), (0, 10, 40, 20), (35, 8, 45, 12)]
    assert apart(boxes) == [0, 3, 4]
    assert apart([None, None]) == [] and apart([(0, 0, 1, 1)] * 3) == [0]


def test_gui_transport_scrub_keys_console(xdisplay, user_dirs):
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=False, open_panels=False)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        store = app.store
        assert list(store.motions) == ["07_01.amc"]
        # open a second motion by typing the command into the console
        type_command(ctx, f"load {A07} {M2}", app)
        assert list(store.motions) == ["07_01.amc", "07_02.amc"]
        assert store.selected == "07_02.amc"
        # play, then pause
        ctx.item_click("//Transport/Play")
        ctx.yield_(15)
        assert store.transport["playing"]
        t_play = store.transport["time"]
        assert t_play > 0
        ctx.item_click("//Transport/Pause")
        assert not store.transport["playing"]
        t_paused = store.transport["time"]
        ctx.yield_(5)
        assert store.transport["time"] == t_paused
        # scrub with the clock slider: a real mouse drag, then a typed time (seconds)
        ctx.item_click("//Transport/|<")
        assert store.transport["time"] == 0
        ctx.item_drag_with_delta("//Transport/##clock", (300, 0))
        f_drag = app.frame_of("07_02.amc")
        assert 0 < f_drag < 415
        ctx.item_input_value("//Transport/##clock", 100 / 120)
        assert app.frame_of("07_02.amc") == 100
        # step with the keys (the mouse over the 3D view, nothing focused)
        ctx.mouse_move_to_pos((app.view_rect[0] + 40, app.view_rect[1] + 40))
        ctx.mouse_click(0)
        ctx.key_press(imgui.Key.right_arrow)
        ctx.key_press(imgui.Key.right_arrow)
        ctx.key_press(imgui.Key.right_arrow)
        assert app.frame_of("07_02.amc") == 103
        ctx.key_press(imgui.Key.left_arrow)
        assert app.frame_of("07_02.amc") == 102
        ctx.key_press(imgui.Key.end)
        assert app.frame_of("07_02.amc") == 414
        ctx.key_press(imgui.Key.home)
        assert app.frame_of("07_02.amc") == 0
        ctx.key_press(imgui.Key.space)
        ctx.yield_(3)
        assert store.transport["playing"]
        ctx.key_press(imgui.Key.space)
        assert not store.transport["playing"]
        # a typed command changes the store; a bad one is red and changes nothing
        type_command(ctx, "frame 42", app)
        assert app.frame_of("07_02.amc") == 42
        # the pointer moved over the scene after a command: its keys act there (Space played
        # nothing, F typed an "f" into the console's line) ...
        ctx.mouse_move_to_pos((app.view_rect[0] + 60, app.view_rect[1] + 60))
        ctx.yield_(2)
        ctx.key_press(imgui.Key.space)
        ctx.yield_(2)
        assert store.transport["playing"] and app.console.input == "", app.console.input
        ctx.key_press(imgui.Key.space)
        ctx.yield_(1)
        # ... but a line being typed keeps them, wherever the pointer goes
        ctx.item_click("//Console/##console_input")
        ctx.key_chars("fra")
        ctx.mouse_move_to_pos((app.view_rect[0] + 90, app.view_rect[1] + 70))
        ctx.key_chars("me 41")
        ctx.key_press(imgui.Key.enter)
        ctx.yield_(2)
        assert app.frame_of("07_02.amc") == 41 and not store.transport["playing"]
        # Enter in the scene gives the console the keys, and they stay there as the pointer moves
        ctx.mouse_move_to_pos((app.view_rect[0] + 60, app.view_rect[1] + 60))
        ctx.mouse_click(0)
        ctx.key_press(imgui.Key.enter)
        ctx.yield_(2)
        ctx.mouse_move_to_pos((app.view_rect[0] + 75, app.view_rect[1] + 60))
        ctx.key_chars("frame 5")
        ctx.key_press(imgui.Key.enter)
        ctx.yield_(2)
        assert app.frame_of("07_02.amc") == 5, app.console.input
        type_command(ctx, "offset 07_01.amc 1.5 -0.5", app)
        assert store.motions["07_01.amc"].display["offset"] == [1.5, 0.0, -0.5]
        before = list(store.motions)
        type_command(ctx, "close no_such.amc", app)
        assert list(store.motions) == before
        assert app.console.lines[-1][1] == "err" or any(k == "err" for _, k in app.console.lines[-3:])
        type_command(ctx, "undo", app)
        assert store.motions["07_01.amc"].display["offset"] == [0.0, 0.0, 0.0]
        # tab completion of a command name, then of a motion name; history with the up arrow
        ctx.item_click("//Console/##console_input")
        ctx.key_chars("sel")
        ctx.key_press(imgui.Key.tab)
        ctx.yield_(1)
        seen["completed"] = app.console.input
        ctx.key_chars("07_0")
        ctx.key_press(imgui.Key.tab)  # ambiguous: lists the candidates
        ctx.key_chars("1")
        ctx.key_press(imgui.Key.tab)
        ctx.yield_(1)
        seen["completed2"] = app.console.input
        ctx.key_press(imgui.Key.enter)
        ctx.yield_(2)
        assert store.selected == "07_01.amc"
        ctx.item_click("//Console/##console_input")
        ctx.key_press(imgui.Key.up_arrow)
        ctx.yield_(1)
        seen["history"] = app.console.input
        ctx.key_press(imgui.Key.escape)

    run_app(app, test)
    assert seen["completed"] == "select "
    assert seen["completed2"] == "select 07_01.amc "
    assert seen["history"].strip() == "select 07_01.amc"
    from mocapviewer.app import config
    hist = config.load_history()
    assert "frame 42" in hist and hist[-1] == "select 07_01.amc"  # kept for the next run
    assert (user_dirs[0] / "mocapviewer" / "mocapviewer.ini").exists()


def test_gui_pick_orbit_curves_and_broken_file(xdisplay, user_dirs, tmp_path):
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App
    bad = tmp_path / "broken.asf"
    bad.write_text(":version 1.10\n:name x\n:units\n  mass 1\n:root\n  order TX TY\n:bonedata\n begin\n id\n")
    app = App([(A07, M1), (A07, M2)], remote=False, open_panels=False)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        store = app.store
        type_command(ctx, "offset 07_02.amc 1.2 0", app)
        type_command(ctx, "select 07_01.amc", app)
        # front view, frame all, then double-click the second character
        ctx.mouse_move_to_pos((app.view_rect[0] + 30, app.view_rect[1] + 30))
        ctx.mouse_click(0)
        ctx.key_press(imgui.Key._1)
        ctx.key_press(imgui.Key.a)
        ctx.yield_(2)
        assert app.camera.yaw == 0.0
        x, y = bone_screen_point(app, "07_02.amc")
        ctx.mouse_move_to_pos((x, y))
        ctx.mouse_double_click(0)
        ctx.yield_(2)
        seen["picked"] = store.selected
        x, y = bone_screen_point(app, "07_01.amc", "rfemur")
        ctx.mouse_move_to_pos((x, y))
        ctx.mouse_double_click(0)
        ctx.yield_(2)
        seen["picked2"] = store.selected
        # ctrl + drag a character along the ground: one undoable offset command on release
        x, y = bone_screen_point(app, "07_02.amc")
        ctx.mouse_move_to_pos((x, y))
        ctx.key_down(imgui.Key.left_ctrl)
        ctx.mouse_drag_with_delta((80, 0))
        ctx.key_up(imgui.Key.left_ctrl)
        ctx.yield_(2)
        seen["moved"] = list(store.motions["07_02.amc"].display["offset"])
        seen["yaw_after_move"] = app.camera.yaw
        type_command(ctx, "undo", app)
        seen["moved_undone"] = list(store.motions["07_02.amc"].display["offset"])
        # orbit with a left drag over empty ground: the camera turns, nothing is selected
        yaw0, pitch0 = app.camera.yaw, app.camera.pitch
        vx, vy, vw, vh = app.view_rect
        ctx.mouse_move_to_pos((vx + vw * 0.85, vy + vh * 0.8))
        ctx.mouse_drag_with_delta((120, -40))
        ctx.yield_(2)
        seen["orbit"] = (yaw0, app.camera.yaw, pitch0, app.camera.pitch)
        assert store.selected == "07_01.amc"
        # a click where the pointer has just jumped to (its move and the press in one frame) is
        # no drag: the camera stays; dragging far upwards stops a little under the floor's level
        cam0 = (app.camera.yaw, app.camera.pitch)
        ctx.mouse_move_to_pos((vx + vw * 0.2, vy + vh * 0.3))
        real = app._mouse

        class Jumped:  # the io of the press frame as glfw gives it in a slow frame: the pointer's
            def __init__(self, io):  # jump to the press in its delta (the Test Engine trickles them)
                self.io, self.mouse_delta = io, imgui.ImVec2(400, -400)

            def __getattr__(self, k):
                return getattr(self.io, k)

        app._mouse = lambda io: real(Jumped(io) if imgui.is_mouse_clicked(0) else io)
        ctx.mouse_click(0)
        ctx.yield_(2)
        app._mouse = real
        seen["jump_click"] = (cam0, (app.camera.yaw, app.camera.pitch))
        ctx.mouse_move_to_pos((vx + vw * 0.5, vy + vh * 0.9))
        ctx.mouse_drag_with_delta((0, -vh * 0.8))
        ctx.yield_(2)
        seen["low"] = app.camera.pitch
        # wheel zoom
        d0 = app.camera.distance
        ctx.mouse_wheel_y(2)
        ctx.yield_(2)
        seen["zoom"] = (d0, app.camera.distance)
        # open a DOF curve window and drag in its plot: the clock follows the mouse
        ctx.item_click("//Motions/DOF curves")
        ctx.yield_(3)
        px, py, pw, ph = app.curves[0].plot_rect
        assert pw > 100 and ph > 50
        cx, cy = px + pw * 0.3, py + ph * 0.5
        f0 = app.frame_of("07_01.amc")
        ctx.mouse_move_to_pos((cx, cy))
        ctx.mouse_down(0)
        ctx.yield_(2)
        f_press = app.frame_of("07_01.amc")
        ctx.mouse_move_to_pos((cx + 150, cy))
        ctx.yield_(2)
        f_drag = app.frame_of("07_01.amc")
        ctx.mouse_up(0)
        seen["curve"] = (f0, f_press, f_drag)
        # a second curve window may be open at the same time
        ctx.item_click("//Motions/DOF curves")
        ctx.yield_(2)
        seen["n_curves"] = len(app.curves)
        # load a broken file: an error popup, everything else untouched
        motions = {n: e.motion for n, e in store.motions.items()}
        type_command(ctx, f"load {bad} {M1}", app)
        ctx.yield_(3)
        seen["popup"] = ctx.item_exists("//Load error/OK")
        assert {n: e.motion for n, e in store.motions.items()} == motions
        ctx.item_click("//Load error/OK")
        ctx.yield_(2)
        seen["popup_after"] = ctx.item_exists("//Load error/OK")
        type_command(ctx, f"load {bad} {M1}", app)  # again: Escape closes it too
        ctx.yield_(3)
        seen["popup_again"] = ctx.item_exists("//Load error/OK")
        ctx.key_press(imgui.Key.escape)
        ctx.yield_(2)
        seen["popup_escaped"] = ctx.item_exists("//Load error/OK")
        # close a motion from its panel row
        ctx.item_click("//Motions/**/07_02.amc/x")
        ctx.yield_(2)
        seen["after_close"] = list(store.motions)

    run_app(app, test)
    assert seen["picked"] == "07_02.amc"
    assert seen["picked2"] == "07_01.amc"
    mx, my_, mz = seen["moved"]
    assert mx > 1.2 + 0.1 and abs(mz) < 0.15 and my_ == 0.0  # front view: screen right = +x
    assert seen["yaw_after_move"] == 0.0  # the camera did not orbit
    assert seen["moved_undone"] == [1.2, 0.0, 0.0]
    yaw0, yaw1, p0, p1 = seen["orbit"]
    assert abs(((yaw1 - yaw0 + 180) % 360) - 180) > 10 and p1 != p0
    assert seen["jump_click"][0] == seen["jump_click"][1]
    from mocapviewer.app.scene import MIN_PITCH
    assert seen["low"] == MIN_PITCH
    assert seen["zoom"][1] < seen["zoom"][0]
    f0, f_press, f_drag = seen["curve"]
    assert f_press != f0 or f_drag != f0
    assert f_drag > f_press  # dragging to the right moves later in time
    assert seen["n_curves"] == 2
    assert seen["popup"] and not seen["popup_after"]
    assert seen["popup_again"] and not seen["popup_escaped"]
    assert app.load_error is None
    errs = [t for t, k in app.console.lines if k == "err"]
    assert any("broken.asf" in t or "asf" in t.lower() for t in errs)
    assert seen["after_close"] == ["07_01.amc"]


def test_gui_plugins_never_crash_the_app(xdisplay, user_dirs):
    from mocapviewer.app import plugins
    from mocapviewer.app.viewer import App
    calls = {"panel": 0, "overlay": 0, "tool": [], "bad": 0}

    @plugins.panel("Test panel", menu="Analysis", default_open=True)
    def good_panel(app):
        from imgui_bundle import imgui
        calls["panel"] += 1
        if imgui.button("run frame 10"):
            app.run("frame 10")

    @plugins.panel("Broken panel", default_open=True)
    def broken_panel(app):
        calls["bad"] += 1
        raise ValueError("boom in draw")

    pts = np.array([[0, 0.01, 0], [1, 0.01, 0], [1, 0.01, 1]], dtype=np.float32)

    @plugins.overlay
    def good_overlay(app):
        calls["overlay"] += 1
        return [{"kind": "lines", "points": pts, "color": (1, 1, 0, 1), "width": 3},
                {"kind": "points", "points": pts, "color": (1, 0, 0, 1), "size": 8}]

    @plugins.overlay
    def broken_overlay(app):
        raise RuntimeError("overlay boom")

    @plugins.scene_tool
    def tool(app, ev):
        calls["tool"].append((ev.kind, ev.ground_point is not None, ev.shift))
        return ev.shift  # consume shift-drags only

    plugins.LOAD_ERRORS["mocapviewer.app.panel_fake"] = "ImportError: no module named fake_dependency"
    try:
        app = App([(A07, M1)], remote=False, open_panels=False)
    finally:
        plugins.LOAD_ERRORS.pop("mocapviewer.app.panel_fake", None)
    app.set_panel_open("Test panel", True)
    app.set_panel_open("Broken panel", True)

    def test(ctx):
        ctx.yield_(5)
        ctx.window_focus("//Test panel")  # a tab beside the broken panel: bring it to the front
        ctx.yield_(2)
        ctx.item_click("//Test panel/run frame 10")
        assert app.frame_of("07_01.amc") == 10
        vx, vy, vw, vh = app.view_rect
        yaw0 = app.camera.yaw
        from imgui_bundle import imgui
        ctx.mouse_move_to_pos((vx + vw * 0.5, vy + vh * 0.85))
        ctx.key_down(imgui.Key.left_shift)
        ctx.mouse_drag_with_delta((60, 0))
        ctx.key_up(imgui.Key.left_shift)
        calls["yaw_after_tool"] = (yaw0, app.camera.yaw)
        ctx.yield_(3)

    try:
        run_app(app, test)
    finally:
        for t in ("Test panel", "Broken panel"):
            plugins.PANELS.pop(t, None)
        for fn in (good_overlay, broken_overlay):
            plugins.OVERLAYS.remove(fn)
        plugins.SCENE_TOOLS.remove(tool)
    assert calls["panel"] > 3 and calls["overlay"] > 3
    assert calls["bad"] == 1  # failed once, then shows its error instead of running again
    errs = "\n".join(t for t, k in app.console.lines if k == "err")
    assert "boom in draw" in errs and "overlay boom" in errs
    assert "panel_fake failed to import" in errs and "fake_dependency" in errs
    kinds = [k for k, _, _ in calls["tool"]]
    assert "press" in kinds and "drag" in kinds and "release" in kinds
    assert all(g for _, g, _ in calls["tool"] if _ is not None)
    y0, y1 = calls["yaw_after_tool"]
    assert y0 == y1  # the tool consumed the shift-drag; the camera did not orbit


def test_gui_remote_send(xdisplay, user_dirs):
    from mocapviewer import remote
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=True, open_panels=False)
    res = {}

    def test(ctx):
        ctx.yield_(3)
        th = threading.Thread(target=lambda: res.update(ok=remote.send("frame 77"), bad=remote.send("frame 99999"),
                                                        refused=remote.send("frame 5", token="wrong")))
        th.start()
        for _ in range(400):
            if not th.is_alive():
                break
            ctx.yield_()
        th.join(5)
        res["frame"] = app.frame_of("07_01.amc")

    run_app(app, test)
    assert res["ok"]["ok"] and res["ok"]["result"]["frame"] == 77
    assert not res["bad"]["ok"] and "outside" in res["bad"]["error"]
    assert not res["refused"]["ok"] and "refused" in res["refused"]["error"]
    assert res["frame"] == 77
    assert any("> frame 77" in t for t, _ in app.console.lines)  # echoed in the console
    assert not remote.endpoint_file().exists()  # removed when the viewer closed


def test_gui_files_screenshot_export_and_curves(xdisplay, user_dirs, tmp_path, monkeypatch):
    import shutil

    from imgui_bundle import imgui
    from mocapviewer.app import config
    from mocapviewer.app.viewer import App
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.setenv("PATH", "/usr/bin:/bin")  # whatever the machine has; the fallback is tested below
    no_dialog = not any(shutil.which(t) for t in ("zenity", "kdialog", "matedialog", "qarma", "yad"))
    (tmp_path / "sub").mkdir()
    for f in ("09.asf", "09_01.amc"):
        shutil.copy(ASSETS / f, tmp_path / "sub" / f)
    app = App([(A07, M1)], remote=False, open_panels=False)
    app.panel_state["_export_params"] = {"path": str(tmp_path / "clip.mp4"), "a": 0, "b": 23, "fps": 30.0,
                                         "w": 320, "h": 180}
    seen = {}

    def wait_export(ctx, n=600):
        for _ in range(n):
            if app.export is None:
                return
            ctx.yield_()

    def test(ctx):
        ctx.yield_(3)
        store = app.store
        # files dropped on the window: an ASF+AMC pair loads, anything else is reported
        app._drop_cb(None, [A07, M2, str(tmp_path / "notes.txt")])
        ctx.yield_(3)
        seen["after_drop"] = list(store.motions)
        # the open window (the fallback when the system has no file dialog program)
        if no_dialog:
            ctx.item_click("//Motions/Open...")
            ctx.yield_(2)
            ctx.item_input_value("//Open files/##open_paths", f"{tmp_path / 'nope'}/")  # no such folder
            ctx.yield_(2)
            seen["open_missing"] = (app.panel_open("_open"), app.console.lines[-1])
            ctx.item_input_value("//Open files/##open_paths", str(tmp_path))  # a folder: browsed
            ctx.yield_(2)
            ctx.item_input_value("//Open files/##open_paths", "sub")  # a folder in the one shown
            ctx.yield_(2)
            seen["open_dir"] = app.panel_state["_open_params"]["dir"]
            ctx.item_input_value("//Open files/##open_paths", "09_01.amc")  # a name in it, typed + Enter
            ctx.yield_(3)
            seen["open_closed"] = not app.panel_open("_open")
            seen["after_open"] = list(store.motions)
        type_command(ctx, "select 07_01.amc", app)
        # curves: foot-plant spans, the cursor following playback, the original under an edit
        ctx.item_click("//Motions/DOF curves")
        ctx.yield_(3)
        cw = app.curves[0]
        app.run("left_heel_strikes 07_01.amc 0 30 100 130")  # typed, it would bring the Console tab over the curves
        ctx.yield_(2)
        seen["spans"] = dict(cw.drawn["spans"])
        app.run("frame 57")  # typed, it would bring the Console tab over the curves
        ctx.yield_(2)
        seen["cursor"] = cw.drawn["cursor"]
        seen["curves_before"] = list(cw.drawn["curves"])
        app.run("fft_gain 07_01.amc root.rx 1.5")  # an edit of the curves shown (typed, the Console tab would hide them)
        ctx.yield_(3)
        seen["curves_after"] = list(cw.drawn["curves"])
        # views from the keyboard
        ctx.mouse_move_to_pos((app.view_rect[0] + 30, app.view_rect[1] + 30))
        ctx.mouse_click(0)
        ctx.key_press(imgui.Key._3)
        seen["side"] = app.camera.yaw
        ctx.key_press(imgui.Key._7)
        seen["top"] = app.camera.pitch
        ctx.key_press(imgui.Key.f)
        ctx.yield_(2)
        seen["framed"] = np.array(app.camera.target)
        # joint names and follow from the View menu
        ctx.menu_click("//##MainMenuBar/View/Joint names")
        ctx.menu_click("//##MainMenuBar/View/Follow selected")
        ctx.yield_(2)
        seen["names_follow"] = (app.show_joint_names, app.follow)
        seen["names_drawn"] = app.shown.get("joint_names")
        app.run("frame 200")  # typed, it would bring the Console tab over the curves
        ctx.yield_(2)
        seen["follow_target"] = np.array(app.camera.target)
        ctx.menu_click("//##MainMenuBar/View/Follow selected")
        # screenshot from the File menu
        ctx.menu_click("//##MainMenuBar/File/Screenshot (PNG)")
        ctx.yield_(4)
        seen["shot"] = app.last_screenshot
        app.screenshot(str(tmp_path / "plain.png"))  # the same view, asked with no menu open
        ctx.yield_(4)
        seen["plain"] = app.last_screenshot
        ds = imgui.get_io().display_size
        seen["window"] = (int(ds.y), int(ds.x))
        # video export with progress, then one cancelled
        ctx.menu_click("//##MainMenuBar/File/Export video...")
        ctx.yield_(2)
        ctx.item_click("//Export video/Export")
        seen["export_overlays"] = list(app.export.overlays) if app.export is not None else None
        seen["live_overlays"] = len(app.collect_overlays())
        wait_export(ctx)
        app.panel_state["_export_params"].update(path=str(tmp_path / "long.mp4"), b=300, fps=0.0)
        ctx.item_click("//Export video/Export")
        ctx.yield_(3)
        seen["progress"] = app.export.progress if app.export is not None else None
        ctx.item_click("//Export video/Cancel")
        wait_export(ctx)
        seen["cancel_done"] = app.export is None

    run_app(app, test)
    assert seen["after_drop"] == ["07_01.amc", "07_02.amc"]
    assert any("notes.txt" in t for t, k in app.console.lines if k == "err")
    if no_dialog:
        assert seen["after_open"][-1] == "09_01.amc" and seen["open_closed"]
        assert seen["open_dir"] == str((tmp_path / "sub").resolve())
        still_open, (line, kind) = seen["open_missing"]
        assert still_open and kind == "err" and "no such folder" in line and "nope" in line
    assert seen["spans"].get("left_heel") == 2
    assert seen["cursor"] == 57
    assert "rx" in seen["curves_before"] and "rx original" not in seen["curves_before"]
    assert "rx original" in seen["curves_after"]
    assert seen["side"] == 90.0 and seen["top"] > 80
    # F framed the selected character: the target is near its pelvis at frame 57
    e = app.store.motions["07_01.amc"]
    root = app.world_positions(e)[57, 0]
    assert np.linalg.norm(seen["framed"][[0, 2]] - root[[0, 2]]) < 0.6
    assert seen["names_follow"] == (True, True)
    assert seen["names_drawn"] and seen["names_drawn"][0][0] == "root", seen["names_drawn"]
    root200 = app.world_positions(e)[200, 0]
    assert np.allclose(seen["follow_target"][[0, 2]], root200[[0, 2]], atol=1e-6)
    from PIL import Image
    img = np.asarray(Image.open(seen["shot"]))
    assert img.shape[:2] == seen["window"] and img.std() > 10
    # not in the frame the File menu was still open in: under the menu, the same as a
    # screenshot asked with no menu (the panels there hold still)
    plain = np.asarray(Image.open(seen["plain"])).astype(int)
    menu_area = (slice(22, 140), slice(0, 240))  # the menu's first items (a row's tooltip comes lower)
    assert np.abs(img.astype(int)[menu_area] - plain[menu_area]).mean() < 2.0
    # the video leaves out the live frame's aids (the selection ring stood still in it)
    assert seen["export_overlays"] == [] and seen["live_overlays"] >= 1
    assert seen["shot"].startswith(str(home))
    assert seen["progress"] is not None and 0 < seen["progress"] < 1
    import imageio_ffmpeg
    rd = imageio_ffmpeg.read_frames(str(tmp_path / "clip.mp4"))
    meta = next(rd)
    assert meta["size"] == (320, 180) and sum(1 for _ in rd) == 6
    assert seen["cancel_done"]
    assert any("cancelled" in t for t, _ in app.console.lines)
    assert [p[1] for p in config.load_recent()][:2] == [str(tmp_path / "sub" / "09_01.amc") if no_dialog else M2,
                                                         M2 if no_dialog else M1]


def test_gui_remote_can_be_turned_off_from_the_menu(xdisplay, user_dirs):
    from mocapviewer import remote
    from mocapviewer.app import config
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=True, open_panels=False)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        seen["listening"] = remote.endpoint_file().exists()
        ctx.menu_click("//##MainMenuBar/View/Settings/Remote control (mocapviewer send)")
        ctx.yield_(2)
        seen["after_off"] = remote.endpoint_file().exists()
        try:
            remote.send("frame 3", timeout=2)
            seen["send"] = "answered"
        except remote.RemoteError as exc:
            seen["send"] = str(exc)

    run_app(app, test)
    assert seen["listening"] and not seen["after_off"]
    assert "no running viewer" in seen["send"]
    assert config.load_settings()["remote"] is False  # remembered for the next start
    assert App([], open_panels=False).want_remote is False


def test_gui_with_nothing_loaded(xdisplay, user_dirs):
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App
    app = App([], remote=False, open_panels=False)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        ctx.mouse_move_to_pos((app.view_rect[0] + 50, app.view_rect[1] + 50))
        ctx.mouse_click(0)
        for key in (imgui.Key.space, imgui.Key.right_arrow, imgui.Key.left_arrow, imgui.Key.home, imgui.Key.end,
                    imgui.Key.f, imgui.Key.a, imgui.Key._7):
            ctx.key_press(key)
        ctx.mouse_double_click(0)
        ctx.mouse_drag_with_delta((30, 10))
        ctx.item_click("//Motions/DOF curves")
        ctx.yield_(3)
        seen["empty_ok"] = app.store.motions == {}
        type_command(ctx, f"load {A07} {M1}", app)
        seen["loaded"] = list(app.store.motions)
        ctx.item_click("//Motions/**/07_01.amc/x")
        ctx.yield_(3)
        seen["closed"] = list(app.store.motions)

    run_app(app, test)
    assert seen["empty_ok"] and seen["loaded"] == ["07_01.amc"] and seen["closed"] == []
    assert not [t for t, k in app.console.lines if k == "err" and "internal" in t]


def test_gui_a_character_dragged_by_its_torso_moves_under_the_pointer(xdisplay, user_dirs):
    """Ctrl+drag by the torso: the character's floor point under its root follows the pointer
    on screen (it was moved by the floor under the pointer, which for a torso lies far behind
    the character: a 40 px drag flung it 4.7 m)."""
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, M2)], remote=False, open_panels=False, settings={"window_size": [1600, 900]})
    seen = {}

    def root_floor_px(name):  # (from the motion's own FK, in file units)
        e = app.store.motions[name]
        root = e.motion.global_positions()[app.store.frame_of(name), 0] * app.world_scale(e) + app.world_offset(e)
        px, ok = app.project(np.array([[root[0], 0.0, root[2]]]))
        return np.array(px[0]), bool(ok[0])

    def test(ctx):
        ctx.yield_(3)
        type_command(ctx, "offset 07_02.amc 1.2 0", app)
        type_command(ctx, "frame 300 07_02.amc", app)  # (its root far from its start)
        ctx.mouse_move_to_pos((app.view_rect[0] + 30, app.view_rect[1] + 30))
        ctx.mouse_click(0)
        ctx.key_press(imgui.Key._1)  # the front view: the floor seen at a low angle
        ctx.key_press(imgui.Key.a)
        ctx.yield_(40)  # (the camera eases to the framing)
        for delta in ((0, 40), (35, 0)):
            before, _ = root_floor_px("07_02.amc")
            x, y = bone_screen_point(app, "07_02.amc", "upperback")
            ctx.mouse_move_to_pos((x, y))
            seen[("picks", delta)] = app.pick_at(x, y, select=False)
            ctx.key_down(imgui.Key.left_ctrl)
            ctx.mouse_drag_with_delta(delta)
            ctx.key_up(imgui.Key.left_ctrl)
            ctx.yield_(2)
            after, ok = root_floor_px("07_02.amc")
            seen[delta] = (after - before, ok, list(app.store.motions["07_02.amc"].display["offset"]))

    run_app(app, test)
    assert seen[("picks", (0, 40))] == seen[("picks", (35, 0))] == "07_02.amc", seen
    for delta in ((0, 40), (35, 0)):
        moved, ok, off = seen[delta]
        assert ok and np.abs(moved - np.array(delta)).max() <= 4.0, seen


def test_gui_overlay_lines_are_drawn_as_wide_as_asked(xdisplay, user_dirs, tmp_path):
    """An overlay line 8 px wide covers about 8 px across in the real app's scene (a
    core-profile GL draws no line wider than one: the blend preview's and the path's lines
    showed one pixel wide); one 1 px wide stays thin."""
    from imgui_bundle.immapp import testing
    from PIL import Image
    from mocapviewer.app import plugins
    from mocapviewer.app.viewer import App
    app = App([(str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"))], remote=False, open_panels=False,
              settings={"window_size": [1280, 800]})
    seen, shots = {"width": 8.0}, {}

    def lines(app_):
        t = app_.camera.target
        a, b = np.array([t[0] - 1.0, 0.02, t[2]]), np.array([t[0] + 1.0, 0.02, t[2]])
        return [{"kind": "segments", "points": np.array([a, b], np.float32), "color": (0.0, 1.0, 0.0, 1.0),
                 "width": seen["width"], "depth": False}]

    def test(ctx):
        ctx.yield_(3)
        app.run(["show", "07_01.amc", "off"])
        for w in (8.0, 1.0):
            seen["width"] = w
            ctx.yield_(4)
            shots[w] = str(tmp_path / f"w{w:g}.png")
            testing.capture(ctx, shots[w])

    plugins.overlay(lines)
    try:
        run_app(app, test)
    finally:
        plugins.OVERLAYS.remove(lines)

    def thickness(path):
        img = np.asarray(Image.open(path).convert("RGB")).astype(int)
        green = (img[..., 1] > 200) & (img[..., 0] < 80) & (img[..., 2] < 80)
        cols = green.any(axis=0)
        return green.sum() / max(1, cols.sum())
    assert thickness(shots[8.0]) >= 6.0, thickness(shots[8.0])
    assert thickness(shots[1.0]) <= 2.0, thickness(shots[1.0])
