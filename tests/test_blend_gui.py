"""The Blend panel driven with the ImGui Test Engine: the ratio slider updates the preview
live (an overlay, the store untouched), "apply" runs blend_motion."""
from __future__ import annotations

import importlib.util
import numpy as np
import pytest

from conftest import ASSETS

pytestmark = pytest.mark.skipif(importlib.util.find_spec("imgui_bundle") is None, reason="imgui-bundle is not installed")


def test_gui_blend_slider_preview_and_apply(xdisplay, user_dirs):
    from imgui_bundle.immapp import testing
    from mocapviewer.app import panel_blend
    from mocapviewer.app.viewer import App

    app = App([(str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc")),
               (str(ASSETS / "137.asf"), str(ASSETS / "137_16.amc"))], remote=False)
    seen = {}

    def test(ctx):
        store = app.store
        r = app.run("average_motion 137_16.amc as drunk")
        seen["avg_ok"] = r["ok"]
        app.run("select 07_01.amc")
        panel_blend._ui.update(target="07_01.amc", averaged="drunk", part="LOWER", ratio=0.0)
        app.set_panel_open("Blend", True)
        ctx.yield_(3)
        ctx.set_ref("Blend")
        n_motions = len(store.motions)
        hist = len(store.history())
        fk0 = panel_blend._cache["fk"]
        seen["prims0"] = panel_blend.blend_preview_overlay(app)
        ctx.item_input_value("ratio##blend", 0.8)
        ctx.yield_(3)
        seen["ratio"] = panel_blend._ui["ratio"]
        seen["preview_ratio"] = panel_blend._cache["ratio"]
        fk1 = panel_blend._cache["fk"]
        seen["moved"] = (fk0 is not None and fk1 is not None
                         and float(np.abs(fk1[0] - fk0[0]).max()))
        seen["prims1"] = panel_blend.blend_preview_overlay(app)
        seen["store_untouched"] = len(store.motions) == n_motions and len(store.history()) == hist
        app.set_panel_open("Signal", True, front=True)  # another tab over the Blend panel: no preview
        ctx.yield_(4)
        seen["hidden"] = (app.panel_open("Blend"), panel_blend.blend_preview_overlay(app))
        ctx.set_ref("")
        ctx.item_click("**/Blend")  # its tab, clicked
        ctx.yield_(4)
        seen["back"] = bool(panel_blend.blend_preview_overlay(app))
        seen["showing"] = [t for t in ("Blend", "Signal") if app.panel_showing(t)]
        ctx.set_ref("Blend")
        ctx.item_click("apply##blend")
        ctx.yield_(3)
        seen["new"] = [n for n in store.motions if n.startswith("07_01+drunk")]
        seen["after_apply"] = panel_blend.blend_preview_overlay(app)  # the result shows it: no second copy
        app.run(["undo"])  # the result gone: the preview is back
        ctx.yield_(3)
        seen["undone"] = bool(panel_blend.blend_preview_overlay(app))
        app.run(["redo"])
        ctx.yield_(3)
        ctx.item_input_value("ratio##blend", 0.6)
        ctx.yield_(3)
        seen["changed"] = bool(panel_blend.blend_preview_overlay(app))
        app.run(["blend_motion", "07_01.amc", "drunk", "LOWER", "0.6", "as", "typed"])  # the same blend, typed
        ctx.yield_(3)
        seen["typed"] = panel_blend.blend_preview_overlay(app)  # ... is in the scene too: no second copy
        # a name typed is cleared once its blend is made: the next apply is not refused it
        ctx.item_input_value("name (optional)##blend", "mine")
        ctx.item_click("apply##blend")
        ctx.yield_(3)
        ctx.item_input_value("ratio##blend", 0.7)
        ctx.item_click("apply##blend")
        ctx.yield_(3)
        seen["named"] = ("mine" in store.motions, panel_blend._ui["as"], panel_blend._ui["status"])
        if seen["new"]:
            e = store.get(seen["new"][0])
            seen["src"] = dict(e.recipe.params) if e.recipe else None

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert seen["avg_ok"]
    assert seen["ratio"] == pytest.approx(0.8, abs=1e-6) and seen["preview_ratio"] == pytest.approx(0.8, abs=1e-6)
    assert seen["moved"] and seen["moved"] > 0.1  # the preview skeleton changed with the slider
    assert seen["prims0"] and seen["prims1"] and seen["prims1"][0]["kind"] == "segments"
    assert seen["store_untouched"]
    assert seen["hidden"] == (True, []) and seen["back"], (seen["hidden"], seen["showing"])
    assert seen["new"] == ["07_01+drunk"]
    assert seen["after_apply"] == [] and seen["undone"] and seen["changed"] and seen["typed"] == [], seen
    assert seen["named"][:2] == (True, "") and "already" not in seen["named"][2], seen["named"]
    assert seen["src"]["part"] == "LOWER" and seen["src"]["ratio"] == pytest.approx(0.8, abs=1e-4)


def test_the_panel_offers_a_blend_s_own_target_not_the_blend():
    """The Blend panel first shows the selected motion as its target, but for a blend the motion
    it was blended into (it offered to blend the blend again)."""
    from mocapviewer.app import panel_blend
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    c = Context(MotionStore())
    for line in (f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}", f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}",
                 "average_motion 137_16.amc as drunk", "blend_motion 07_01.amc drunk UPPER 0.5 as blendA"):
        assert run_line(c, line)["ok"], line
    names = list(c.store.motions)
    assert c.store.selected == "blendA" and panel_blend._default_target(c.store, names) == "07_01.amc"
    assert run_line(c, "select 137_16.amc")["ok"]
    assert panel_blend._default_target(c.store, names) == "137_16.amc"


def test_the_preview_is_drawn_in_a_colour_its_target_is_not():
    """Magenta over the palette's characters, but cyan over the purple one (a user could not
    see the magenta lines on it) or any colour near magenta."""
    from mocapviewer.app.panel_blend import PREVIEW_ALT, PREVIEW_COLOR, preview_color
    from mocapviewer.store.document import PALETTE
    names = [preview_color(c)[1] for c in PALETTE]
    assert names[4] == "cyan" and names.count("cyan") == 1, names  # (0.55, 0.38, 0.88): purple
    assert preview_color((1.0, 0.3, 0.85)) == (PREVIEW_ALT, "cyan")
    assert preview_color(PALETTE[0]) == (PREVIEW_COLOR, "magenta")
