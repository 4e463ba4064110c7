"""Projects in the real app (ImGui Test Engine): save a project from the File menu, the title
bar's name and unsaved mark, the question before closing with unsaved changes, reopening it
from the command line (edits, camera), and restoring the recovery file after a crash."""
from __future__ import annotations

import shutil
import time

import numpy as np

from conftest import ASSETS

A07, M1 = str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc")


def _run(app, test):
    from imgui_bundle.immapp import testing
    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)


def test_gui_save_quit_question_and_reopen(xdisplay, user_dirs, tmp_path):
    from mocapviewer.app import ui_project
    from mocapviewer.app.viewer import App
    path = tmp_path / "walk.mvproj"
    app = App([(A07, M1)], remote=False, open_panels=False)
    seen = {}

    def test(ctx):
        assert app.run(["band_gain", "07_01.amc", "lowerback.ry", "6", "3"])["ok"]
        ctx.yield_(2)
        seen["title_before"] = ui_project.window_title(app.store)
        ctx.menu_click("//##MainMenuBar/File/Save project as...")
        ctx.yield_(2)
        ctx.item_input_value("//Save project as/##save_as_path", str(path.parent / "no" / "x.mvproj"))
        ctx.yield_(2)
        seen["refusal"] = app.project_ui.save_as_error  # said in the dialog, which stays open
        ctx.item_input_value("//Save project as/##save_as_path", str(path))  # typed, then Enter: saved
        ctx.yield_(2)
        seen["saved"] = path.exists() and not app.store.dirty
        seen["title_saved"] = ui_project.window_title(app.store)
        app.camera.yaw, app.camera.distance = 63.0, 7.5
        assert app.run(["root_path", "07_01.amc"])["ok"]
        x, z = app.run(["path_control_points", "07_01.amc"])["result"][2]
        assert app.run(["move_control_point", "07_01.amc", "2", f"{x + 0.3}", f"{z}"])["ok"]
        ctx.yield_(2)
        seen["title_dirty"] = ui_project.window_title(app.store)
        cw = app.new_curve_window("07_01.amc", "ltibia")  # the workspace: saved with the project
        cw.dofs = {"rx"}
        app.set_panel_open("Signal", True)
        ctx.yield_(2)
        ctx.key_press(ctx_key_ctrl_s())  # Ctrl+S: to its own file
        ctx.yield_(2)
        seen["ctrl_s"] = not app.store.dirty
        seen["channels"] = app.store.get("07_01.amc").motion.channels.copy()
        assert app.run(["band_gain", "07_01.amc", "lowerback.ry", "7", "2"])["ok"]  # unsaved again
        seen["asked"] = not app.project_ui.request_exit()  # the window's close button
        ctx.yield_(2)
        ctx.item_click("//Unsaved changes/Cancel")
        ctx.yield_(2)
        seen["still_open"] = app.project_ui.confirm is None and app.store.dirty

    _run(app, test)
    assert seen["saved"] and seen["title_before"] == "untitled * - mocapviewer"
    assert seen["title_saved"] == "walk.mvproj - mocapviewer" and seen["title_dirty"] == "walk.mvproj * - mocapviewer"
    assert seen["ctrl_s"] and seen["asked"] and seen["still_open"]
    assert "does not exist" in (seen["refusal"] or ""), seen["refusal"]
    # a new viewer opens the project given on its command line: the same motion, layers and view
    app2 = App([["open_project", str(path)]], remote=False, open_panels=False)
    got = {}

    def test2(ctx):
        ctx.yield_(3)
        e = app2.store.get("07_01.amc")
        got["kinds"] = [x.kind for x in e.edits]
        got["channels"] = e.motion.channels.copy()
        got["camera"] = (app2.camera.yaw, app2.camera.distance)
        got["title"] = ui_project.window_title(app2.store)
        got["curves"] = [(c.motion, c.joint, c.dofs) for c in app2.curves if c.open]
        got["panels"] = [t for t in ("Signal", "Foot plants", "Path editing") if app2.panel_open(t)]

    _run(app2, test2)
    assert got["curves"] == [("07_01.amc", "ltibia", {"rx"})] and got["panels"] == ["Signal"], got
    assert got["kinds"] == ["signal", "path"]
    np.testing.assert_allclose(got["channels"], seen["channels"], atol=1e-9)
    assert got["camera"] == (63.0, 7.5) and got["title"] == "walk.mvproj - mocapviewer"


def test_gui_opening_a_project_over_unsaved_changes_asks_first(xdisplay, user_dirs, tmp_path):
    """A project opened from the Open box, File > Recent or a dropped file, with unsaved
    changes: the Save / Don't save / Cancel question (Escape cancels); Don't save opens it,
    and File > Recent lists it.  A project of which a motion could not open says so in the
    Load error popup."""
    from mocapviewer.app import config
    from mocapviewer.app.viewer import App
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    for f in ("07.asf", "07_01.amc", "07_02.amc"):
        shutil.copy(ASSETS / f, tmp_path)
    other, part = tmp_path / "other.mvproj", tmp_path / "part.mvproj"
    c = Context(MotionStore())
    for line in (f"load {tmp_path / '07.asf'} {tmp_path / '07_02.amc'}", "loop off", f"save_project {other}",
                 f"load {tmp_path / '07.asf'} {tmp_path / '07_01.amc'} as gone", f"save_project {part}"):
        assert run_line(c, line)["ok"], line
    app = App([(A07, M1)], remote=False, open_panels=False)
    seen = {}

    def test(ctx):
        assert app.run(["band_gain", "07_01.amc", "lowerback.ry", "6", "3"])["ok"]
        app.open_files([str(other)])  # as a dropped file
        ctx.yield_(2)
        seen["asked"] = app.project_ui.confirm == ("open", str(other)) and "07_01.amc" in app.store.motions
        ctx.key_press(imgui_key("escape"))
        ctx.yield_(2)
        seen["escape"] = app.project_ui.confirm is None and "07_01.amc" in app.store.motions and app.store.dirty
        app.project_ui.open(str(other))  # as the Open box does
        ctx.yield_(2)
        ctx.item_click("//Unsaved changes/Don't save")
        ctx.yield_(3)
        seen["opened"] = list(app.store.motions) == ["07_02.amc"] and not app.store.dirty
        seen["loop"] = app.store.transport["loop"]
        seen["recent"] = config.load_recent()[0] == [str(other)]
        (tmp_path / "07_01.amc").rename(tmp_path / "moved.amc")
        app.project_ui.open(str(part))  # clean: no question
        ctx.yield_(3)
        seen["partial"] = (app.load_error or "", app.load_words[0], list(app.store.motions))
        ctx.key_press(imgui_key("escape"))  # closes the popup
        ctx.yield_(2)
        assert app.run(["band_gain", "07_02.amc", "lowerback.ry", "6", "3"])["ok"]
        seen["undo_item"] = app.store.undo_label()
        ctx.menu_click("//##MainMenuBar/Edit/###Undo")  # "Undo band_gain 07_02.amc ..."
        ctx.yield_(2)
        seen["undone"] = not app.store.get("07_02.amc").edits and app.store.redo_label() == seen["undo_item"]
        ctx.menu_click("//##MainMenuBar/Help/Keyboard and mouse")
        ctx.yield_(2)
        seen["keys_window"] = app.panel_open("_keys") and ctx.item_exists("//Keyboard and mouse")

    _run(app, test)
    assert seen["asked"] and seen["escape"] and seen["opened"], seen
    assert seen["loop"] is False and seen["recent"], seen  # the loop setting comes back with the project
    error, heading, motions = seen["partial"]
    assert "07_01.amc" in error and "missing" in error and "could not open" in heading and motions == ["07_02.amc"]
    assert seen["undo_item"].startswith("band_gain 07_02.amc") and seen["undone"], seen
    assert seen["keys_window"], seen
    assert config.load_recent()[0] == [str(part)]  # the project opened last comes first


def test_gui_save_then_open_and_reopen_a_kept_motion(xdisplay, user_dirs, tmp_path):
    """Opening a project over unsaved changes of an untitled document: Save asks for a file
    first, then the project opens (File > Recent's way in).  A motion of it that could not
    open: its row's reopen says why while its file is missing, and opens it with its edits
    once the file is back."""
    from mocapviewer.app import ui_files
    from mocapviewer.app.viewer import App
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    for f in ("07.asf", "07_01.amc", "07_02.amc"):
        shutil.copy(ASSETS / f, tmp_path)
    proj = tmp_path / "two.mvproj"
    c = Context(MotionStore())
    for line in (f"load {tmp_path / '07.asf'} {tmp_path / '07_02.amc'}", f"load {tmp_path / '07.asf'} {tmp_path / '07_01.amc'}",
                 "band_gain 07_01.amc lowerback.ry 6 3", f"save_project {proj}"):
        assert run_line(c, line)["ok"], line
    (tmp_path / "07_01.amc").rename(tmp_path / "hidden.amc")
    app = App([(A07, M1)], remote=False, open_panels=False)
    seen = {}
    mine = tmp_path / "mine.mvproj"

    def test(ctx):
        assert app.run(["band_gain", "07_01.amc", "lowerback.ry", "5", "2"])["ok"]
        ui_files.open_recent(app, [str(proj)])  # as File > Recent does
        ctx.yield_(2)
        ctx.item_click("//Unsaved changes/Save")
        ctx.yield_(2)
        ctx.item_input_value("//Save project as/##save_as_path", str(mine))  # typed, then Enter
        ctx.yield_(4)
        seen["saved_then_opened"] = mine.exists() and list(app.store.motions) == ["07_02.amc"]
        ctx.key_press(imgui_key("escape"))  # the Load error popup (07_01.amc is missing)
        ctx.yield_(2)
        ctx.set_ref("//Motions")
        ctx.item_click("**/reopen")
        ctx.yield_(2)
        seen["still_missing"] = (app.load_error or "", [u.name for u in app.store.doc.unopened])
        ctx.key_press(imgui_key("escape"))
        ctx.yield_(2)
        (tmp_path / "hidden.amc").rename(tmp_path / "07_01.amc")
        ctx.item_click("**/reopen")
        ctx.yield_(2)
        e = app.store.motions.get("07_01.amc")
        seen["reopened"] = (list(app.store.motions), [x.kind for x in e.edits] if e else None)

    _run(app, test)
    assert seen["saved_then_opened"], seen
    error, kept = seen["still_missing"]
    assert "missing" in error and kept == ["07_01.amc"], seen
    assert seen["reopened"] == (["07_02.amc", "07_01.amc"], ["signal"]), seen


def imgui_key(name):
    from imgui_bundle import imgui
    return getattr(imgui.Key, name)


def ctx_key_ctrl_s():
    from imgui_bundle import imgui
    return imgui.Key.mod_ctrl | imgui.Key.s


def test_gui_recovery_after_a_crash(xdisplay, user_dirs, tmp_path, monkeypatch):
    from mocapviewer.app import config, ui_project
    from mocapviewer.app.viewer import App
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    monkeypatch.setattr(ui_project, "AUTOSAVE_QUIET_S", 4.0)  # (two frames of a loaded machine stay under it)
    app = App([(A07, M1)], remote=False, open_panels=False)
    seen = {}

    def test(ctx):
        ctx.yield_(2)
        seen["clean"] = not ui_project.recovery_path().exists()  # nothing unsaved: no file
        assert app.run(["band_gain", "07_01.amc", "lowerback.ry", "6", "3"])["ok"]
        ctx.yield_(2)
        seen["at_once"] = ui_project.recovery_path().exists()  # not in the middle of a change
        t0 = time.monotonic()
        while not ui_project.recovery_path().exists() and time.monotonic() - t0 < ui_project.AUTOSAVE_S:
            ctx.yield_(1)
        seen["written"] = time.monotonic() - t0 < ui_project.AUTOSAVE_S / 2  # a second later, not 30
        seen["channels"] = app.store.get("07_01.amc").motion.channels.copy()
        # the viewer "crashes" here: its recovery file stays, under a process no longer running
        shutil.copy(ui_project.recovery_path(), crashed)

    crashed = ui_project.state_dir() / "recovery-999999.mvproj"
    _run(app, test)
    assert seen["clean"] and not seen["at_once"] and seen["written"], seen
    assert not ui_project.recovery_path().exists()  # a clean exit removes its own
    app2 = App([], remote=False, open_panels=False)
    got = {}

    def test2(ctx):
        ctx.yield_(3)
        got["offered"] = app2.project_ui.offer == crashed
        got["named"] = "untitled" in app2.project_ui.offer_of and "1 motion(s): 07_01.amc" in app2.project_ui.offer_of
        ctx.item_click("//Recover unsaved work/Restore")
        ctx.yield_(2)
        e = app2.store.motions.get("07_01.amc")
        got["restored"] = e is not None and np.allclose(e.motion.channels, seen["channels"], atol=1e-9)
        got["dirty"] = app2.store.dirty
        got["gone"] = not crashed.exists()

    _run(app2, test2)
    assert got == {"offered": True, "named": True, "restored": True, "dirty": True, "gone": True}, got
    assert all("recovery" not in e[-1] for e in config.load_recent())  # a restored recovery file is no recent file


def test_gui_save_motion_as_from_the_file_menu(xdisplay, user_dirs, tmp_path):
    """File > Save motion as: the selected motion with its edits, as AMC with its ASF beside it,
    which opens again alone; a path over its source is refused with the dialog kept open."""
    import mocapviewer as mv
    from mocapviewer.app.viewer import App
    src = tmp_path / "src"
    src.mkdir()
    for f in (A07, M1):
        shutil.copy(f, src)
    app = App([(str(src / "07.asf"), str(src / "07_01.amc"))], remote=False, open_panels=False)
    out = tmp_path / "walk.amc"
    seen = {}

    def test(ctx):
        assert app.run(["set_units", "07_01.amc", "cm"])["ok"]
        assert app.run(["band_gain", "07_01.amc", "lowerback.ry", "6", "3"])["ok"]
        ctx.yield_(2)
        ctx.menu_click("//##MainMenuBar/File/Save motion as...")
        ctx.yield_(2)
        seen["offered"] = app.project_ui.motion_as
        ctx.item_input_value("//Save motion as/##save_motion_path", str(src / "07_01.amc"))
        ctx.yield_(2)
        seen["refused_open"] = app.project_ui.motion_as is not None
        seen["said"] = app.project_ui.motion_error
        ctx.item_input_value("//Save motion as/##save_motion_path", str(out))
        ctx.yield_(2)
        seen["closed"] = app.project_ui.motion_as is None
        seen["channels"] = app.store.get("07_01.amc").motion.channels.copy()

    _run(app, test)
    assert seen["offered"] == ("07_01.amc", str(src / "07_01_edited.amc"))
    assert seen["refused_open"] and seen["closed"] and "refusing to overwrite" in (seen["said"] or "")
    assert (src / "07_01.amc").read_bytes() == (ASSETS / "07_01.amc").read_bytes()
    again = mv.load(tmp_path / "walk.asf", out)
    assert again.skeleton.metres_per_unit == 0.01
    np.testing.assert_array_equal(again.channels, seen["channels"])


def test_gui_a_project_reopens_with_its_feature_tabs_in_front(xdisplay, user_dirs, tmp_path):
    """Saved with four feature panels open and the first in front of their dock, a project
    reopens with that tab in front (it came back on whichever opened last)."""
    from mocapviewer.app import plugins
    from mocapviewer.app.viewer import App
    path = tmp_path / "w.mvproj"
    app = App([(A07, M1)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        ctx.yield_(4)
        seen["default"] = app.front_tabs()
        seen["open"] = [t for t in plugins.PANELS if app.panel_open(t)]
        for t in ("Signal", "Edits", "Path editing"):
            app.set_panel_open(t, True)
            ctx.yield_(5)
        app.set_panel_open("Foot plants", True, front=True)  # (the first opened, in front again)
        ctx.yield_(6)
        seen["chosen"] = app.front_tabs()
        assert app.run(["save_project", str(path)])["ok"]

    _run(app, test)
    assert seen["chosen"] == ["Foot plants"], seen
    app2 = App([["open_project", str(path)]], remote=False, settings={"window_size": [1600, 900]})

    def test2(ctx):
        ctx.yield_(8)
        seen["reopened"] = app2.front_tabs()

    _run(app2, test2)
    assert sorted(seen["reopened"]) == sorted(seen["chosen"]), seen


def test_a_project_s_workspace_is_read_with_care():
    """A workspace from elsewhere (hand-edited, another version): what is malformed in it is
    left out, never an error; a window of a motion the project lacks follows the selection."""
    import types
    from mocapviewer.app import panel_signal, plugins, ui_project  # (the Signal panel registered)
    from mocapviewer.app.ui_curves import CurveWindow
    assert panel_signal.TITLE in plugins.PANELS
    opened, made = {}, []

    def new_curve_window(motion, joint):
        made.append(CurveWindow(len(made), motion, joint))
        return made[-1]
    fronts = []
    app = types.SimpleNamespace(set_panel_open=lambda t, on: opened.__setitem__(t, on), bring_to_front=fronts.append,
                                curves=[CurveWindow(8, "gone.amc"), CurveWindow(9)], scene_only=None,
                                new_curve_window=new_curve_window, replace_curve_windows=lambda: None,
                                store=types.SimpleNamespace(motions={"a.amc": None}))
    ui = ui_project.ProjectUI.__new__(ui_project.ProjectUI)
    ui.app = app
    ui._apply_workspace(None)  # saved headless: the panels stay, a window of a motion gone closes
    assert not opened and [c.open for c in app.curves] == [False, True]
    for ws in (3, {"panels": "Signal", "curves": {"x": 1}}, {"curves": [1, "x", None, {"motion": ["a.amc"]}]}):
        ui._apply_workspace(ws)
    assert not made and app.curves[1].open is False  # (no windows made, the old ones closed)
    ui._apply_workspace({"panels": ["Signal", 7, "Not here"],
                         "curves": [{"motion": "gone.amc", "joint": "x"}, {"motion": None, "joint": 5, "dofs": "rx"},
                                    {"motion": "a.amc", "joint": "ltibia", "dofs": ["rx", 2]}]})
    assert [(c.motion, c.joint, c.dofs) for c in made] == [(None, "root", set()), ("a.amc", "ltibia", {"rx"})]
    assert opened.get("Signal") is True and all(not on for t, on in opened.items() if t != "Signal")
    assert set(opened) == set(plugins.PANELS) and ui.foreign_panels == ["Not here"]
    # the tabs in front: only names of panels the workspace opens (here: Signal)
    fronts.clear()
    ui._apply_workspace({"panels": ["Signal"], "front": ["Signal", 3, "Edits", "Nope"]})
    ui._apply_workspace({"panels": ["Signal"], "front": "Signal"})
    assert fronts == [["Signal"], []], fronts
    # under Scene only the project's windows wait for it to end
    made.clear()
    app.scene_only = {"panels": ["Foot plants"], "curves": [CurveWindow(7)]}
    ui._apply_workspace({"panels": ["Signal"], "curves": [{"motion": "a.amc", "joint": "lfemur"}]})
    assert opened["Signal"] is False and app.scene_only["panels"] == ["Signal"]
    assert app.scene_only["curves"] == made and [c.open for c in made] == [False]


def test_an_untitled_project_is_offered_beside_the_last_project_or_the_motions(tmp_path, monkeypatch):
    """Save project as offered untitled.mvproj in the folder the viewer was started from (the
    program's own checkout): it offers the latest recent project's folder, else the first
    motion's folder where it can be written, else home."""
    from mocapviewer.app.ui_project import default_folder
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    store = MotionStore()
    assert default_folder(store, []) == str(tmp_path / "home")
    (tmp_path / "takes").mkdir()
    shutil.copy(ASSETS / "07.asf", tmp_path / "takes")
    shutil.copy(ASSETS / "07_01.amc", tmp_path / "takes")
    assert run_line(Context(store), f"load {tmp_path / 'takes' / '07.asf'} {tmp_path / 'takes' / '07_01.amc'}")["ok"]
    assert default_folder(store, [["/x/07.asf", "/x/07_01.amc"]]) == str(tmp_path / "takes")
    (tmp_path / "projects").mkdir()
    recent = [[str(tmp_path / "gone" / "a.mvproj")], [str(tmp_path / "projects" / "b.mvproj")]]
    assert default_folder(store, recent) == str(tmp_path / "projects")


def test_a_new_curve_window_takes_the_lowest_free_number():
    """DOF curve windows are numbered 1, 2, ... with the lowest number no open window has (nor
    one Scene only hid): a project opened over windows 1-3 shows its own as 1, 2, not 4, 5."""
    import types
    from mocapviewer.app.ui_curves import CurveWindow
    from mocapviewer.app.viewer import App
    app = types.SimpleNamespace(curves=[], scene_only=None, _unplaced=set(), _focus_next={}, _bottom_seen=set())

    def new():
        return App.new_curve_window(app, None, "root").id
    assert [new(), new(), new()] == [1, 2, 3]
    app.curves[1].open = False
    assert new() == 2 and app.curves[-1].title.startswith("DOF curves 2###")
    for cw in app.curves:  # a project's workspace closes the open windows first
        cw.open = False
    assert [new(), new()] == [1, 2]
    app.curves, app.scene_only = [], {"curves": [CurveWindow(1), CurveWindow(3)]}
    assert [new(), new()] == [2, 4]


def test_gui_scene_only_keeps_the_workspace_of_a_project(xdisplay, user_dirs, tmp_path):
    """Scene only is a passing view: a project saved under it keeps the windows it hid, and one
    opened under it shows its own windows (not the old document's) when Scene only ends."""
    import json
    from mocapviewer.app.viewer import App
    app = App([(A07, M1), (A07, str(ASSETS / "07_02.amc"))], remote=False, open_panels=False)
    p1, p2 = tmp_path / "one.mvproj", tmp_path / "two.mvproj"
    seen = {}

    def test(ctx):
        app.set_panel_open("Signal", True)
        app.new_curve_window("07_01.amc", "ltibia")
        ctx.yield_(3)
        app.toggle_scene_only()
        ctx.yield_(2)
        assert app.run(["save_project", str(p1)])["ok"]
        app.toggle_scene_only()
        app.set_panel_open("Signal", False)
        app.set_panel_open("Foot plants", True)
        for cw in app.curves:
            cw.open = False
        app.new_curve_window("07_02.amc", "lfemur")
        ctx.yield_(3)
        assert app.run(["save_project", str(p2)])["ok"]
        app.set_panel_open("Foot plants", False)
        app.set_panel_open("Signal", True)
        ctx.yield_(2)
        app.toggle_scene_only()
        ctx.yield_(2)
        assert app.run(["open_project", str(p2), "discard"])["ok"]
        ctx.yield_(2)
        app.toggle_scene_only()
        ctx.yield_(3)
        seen["panels"] = [t for t in ("Signal", "Foot plants") if app.panel_open(t)]
        seen["curves"] = [(c.motion, c.joint) for c in app.curves if c.open]

    _run(app, test)
    ws = json.loads(p1.read_text())["view"]["workspace"]
    assert ws["panels"] == ["Signal"] and [(c["motion"], c["joint"]) for c in ws["curves"]] == [("07_01.amc", "ltibia")]
    assert seen["panels"] == ["Foot plants"] and seen["curves"] == [("07_02.amc", "lfemur")], seen


def test_a_signal_keeps_unsaved_work_for_the_next_start(user_dirs, tmp_path, monkeypatch):
    """SIGTERM (a logout) or Ctrl+C closes the viewer with no one asked about unsaved work: it
    is written to the recovery file and kept, where a normal exit removes that file."""
    import json
    from mocapviewer.app import ui_project
    from mocapviewer.app.viewer import App
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    app = App([], remote=False, open_panels=False)
    assert app.run(["load", A07, M1])["ok"] and app.run(["band_gain", "07_01.amc", "lowerback.ry", "6", "3"])["ok"]
    app.project_ui.clean_exit(signalled=True)
    kept = json.loads(ui_project.recovery_path().read_text())
    assert [m["name"] for m in kept["motions"]] == ["07_01.amc"] and kept["motions"][0]["edits"]
    app.project_ui.clean_exit()  # a normal exit (the question answered, or nothing unsaved)
    assert not ui_project.recovery_path().exists()
    from mocapviewer.app import config
    assert app.run(f"save_project {tmp_path / 'typed.mvproj'}")["ok"]  # typed in the console: a recent file too
    assert config.load_recent()[0] == [str(tmp_path / "typed.mvproj")]


def test_gui_a_project_keeps_the_signal_and_blend_panels_choices(xdisplay, user_dirs, tmp_path):
    """The Signal panel came back on lowerback.ry and its bands tab (the edits were there, but
    looked lost), the Blend panel on the selection: each panel's choices are kept with the
    workspace (``plugins.panel(state=...)``) and given back, a malformed value left out."""
    import json
    from mocapviewer.app import panel_blend, panel_signal
    from mocapviewer.app.viewer import App
    path = tmp_path / "choices.mvproj"
    app = App([(A07, M1), (str(ASSETS / "137.asf"), str(ASSETS / "137_16.amc"))], remote=False, open_panels=False)

    def test(ctx):
        ctx.yield_(2)
        assert app.run(["average_motion", "137_16.amc", "as", "drunk"])["ok"]
        assert app.run(["select", "07_01.amc"])["ok"]
        app.set_panel_open("Signal", True, front=True)
        ctx.yield_(2)
        panel_signal._ui["07_01.amc"].update(joint="ltibia", dof="rx")
        ctx.item_click("**/Signal/##signal_tabs/FFT")
        ctx.yield_(2)
        panel_blend._ui.update(target="07_01.amc", averaged="drunk", part="LOWER", ratio=0.7)
        ctx.yield_(2)
        assert app.run(["select", "137_16.amc"])["ok"]
        assert app.run(["save_project", str(path)])["ok"]

    _run(app, test)
    saved = json.loads(path.read_text())["view"]["workspace"]["panel_state"]
    assert saved["Signal"]["tab"] == "FFT" and saved["Signal"]["motions"]["07_01.amc"]["joint"] == "ltibia", saved
    panel_signal._ui.clear()
    panel_signal._tab.update(shown="bands", want=None)
    panel_blend._ui.update(target=None, averaged=None, part="ALL", ratio=0.5)
    app2 = App([["open_project", str(path)]], remote=False, open_panels=False)
    got = {}

    def test2(ctx):
        ctx.yield_(3)
        assert app2.run(["select", "07_01.amc"])["ok"]
        app2.set_panel_open("Signal", True, front=True)
        ctx.yield_(3)
        ui = panel_signal._ui.get("07_01.amc", {})
        got["signal"] = (ui.get("joint"), ui.get("dof"), panel_signal._tab["shown"])
        got["blend"] = tuple(panel_blend._ui[k] for k in ("target", "averaged", "part", "ratio"))

    try:
        _run(app2, test2)
    finally:  # (the panels' choices live in their modules: the next test's viewer starts afresh)
        panel_signal._ui.clear()
        panel_signal._tab.update(shown="bands", want=None)
        panel_blend._ui.update(target=None, averaged=None, part="ALL", ratio=0.5)
    assert got["signal"] == ("ltibia", "rx", "FFT"), got
    assert got["blend"] == ("07_01.amc", "drunk", "LOWER", 0.7), got


def test_gui_a_project_opened_over_itself_lays_its_curve_windows_side_by_side(xdisplay, user_dirs, tmp_path):
    """Opening a project while its curve windows are open (or restoring a recovery file over
    one) lays the new windows out as a fresh start does, one beside the other: the second
    floated over the first, which spanned the bottom dock with its legend cut off."""
    from imgui_bundle import imgui
    from mocapviewer.app.viewer import App
    M2 = str(ASSETS / "07_02.amc")
    path = tmp_path / "two.mvproj"
    app = App([(A07, M1), (A07, M2)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def rects(a):
        out = []
        for cw in a.curves:
            w = imgui.internal.find_window_by_name(cw.title)
            n = w.dock_node
            out.append((w.pos.x, w.size.x, None if n is None else n.id_, n is not None and n.visible_window is w))
        return out

    def test(ctx):
        ctx.yield_(3)
        app.new_curve_window("07_01.amc", "ltibia")
        ctx.yield_(4)
        app.new_curve_window("07_02.amc", "rtibia")
        ctx.yield_(6)
        seen["made"] = rects(app)
        assert app.run(["save_project", str(path)])["ok"]
        assert app.run(["open_project", str(path), "discard"])["ok"]
        ctx.yield_(10)
        seen["again"] = rects(app)

    _run(app, test)
    for key in ("made", "again"):
        (x1, w1, n1, front1), (x2, w2, n2, front2) = seen[key]
        assert n1 and n2 and n1 != n2 and front1 and front2, seen  # docked apart, each showing
        assert x1 + w1 <= x2 + 1 and abs(w1 - w2) < 4, seen  # side by side, halves of the dock
