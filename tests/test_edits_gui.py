"""The Edits panel driven with the ImGui Test Engine, as a user works it: switch a layer off,
drag a layer onto another row to reorder, remove one; each is one undoable command; a stale
blend shows it and rebuilds from its button."""
from __future__ import annotations

import pytest

from conftest import ASSETS

A07, M1 = str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc")


def test_gui_toggle_reorder_remove_and_rebuild(xdisplay, user_dirs):
    pytest.importorskip("imgui_bundle")
    from imgui_bundle.immapp import testing
    from mocapviewer.app import panel_edits as pe
    from mocapviewer.app.viewer import App

    app = App([(A07, M1)], remote=False, open_panels=False)
    seen = {}
    name = "07_01.amc"

    def kinds():
        return [x.kind for x in app.store.get(name).edits]

    def ref(i, what):
        uid = app.store.get(name).edits[i].uid
        return f"//{pe.TITLE}/##layers/layer{uid}/{what}"

    def test(ctx):
        for line in (["band_gain", name, "lowerback.ry", "6", "3"], ["root_path", name],
                     ["footskate_cleanup", name]):
            assert app.run(line)["ok"]
        x, z = app.run(["path_control_points", name])["result"][2]
        assert app.run(["move_control_point", name, "2", f"{x + 0.4}", f"{z}"])["ok"]
        app.set_panel_open(pe.TITLE, True)
        ctx.yield_(3)
        seen["start"] = kinds()
        n0 = len(app.store.history())
        ctx.item_click(ref(0, "##on"))
        ctx.yield_(2)
        seen["off"] = [x.enabled for x in app.store.get(name).edits]
        ctx.item_drag_and_drop(ref(2, "2##drag"), ref(0, "0##drag"))
        ctx.yield_(2)
        seen["moved"] = kinds()
        ctx.item_click(ref(1, "x"))
        ctx.yield_(2)
        seen["removed"] = kinds()
        seen["steps"] = len(app.store.history()) - n0
        # a blend whose target changes: stale, and the panel's button rebuilds it
        assert app.run(["load", str(ASSETS / "137.asf"), str(ASSETS / "137_16.amc")])["ok"]
        assert app.run(["average_motion", "137_16.amc", "as", "drunk"])["ok"]
        assert app.run(["blend_motion", name, "drunk", "LOWER", "0.5", "as", "b"])["ok"]
        assert app.run(["band_gain", name, "lfemur.rx", "6", "2"])["ok"]
        assert app.run(["select", "b"])["ok"]
        ctx.yield_(3)
        seen["stale"] = app.run(["edits", "b"])["result"]["stale"]
        ctx.item_click(f"//{pe.TITLE}/rebuild")
        ctx.yield_(2)
        seen["stale_after"] = app.run(["edits", "b"])["result"]["stale"]
        seen["errors"] = [t for t, k in app.console.lines if k == "err"]

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert seen["start"] == ["signal", "path", "footskate"]
    assert seen["off"] == [False, True, True]
    assert seen["moved"] == ["footskate", "signal", "path"]
    assert seen["removed"] == ["footskate", "path"]
    assert seen["steps"] == 3  # each action one undo step
    assert seen["stale"] == ["07_01.amc has changed"] and seen["stale_after"] == []
    assert not seen["errors"], seen["errors"]
