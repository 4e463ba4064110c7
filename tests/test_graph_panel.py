"""The motion-graph panel: its data functions, and the real panel driven in the app."""
from __future__ import annotations

import importlib.util
import numpy as np
import pytest

from mocapviewer.analysis import graph as mg
from mocapviewer.io.loader import load

from conftest import ASSETS

pytestmark = pytest.mark.skipif(importlib.util.find_spec("imgui_bundle") is None, reason="imgui-bundle is not installed")


def test_heatmap_and_marks():
    from mocapviewer.app import panel_graph as pg
    ms = [load(ASSETS / "07.asf", ASSETS / "07_01.amc"), load(ASSETS / "07.asf", ASSETS / "07_02.amc")]
    g = mg.build_graph(ms, threshold=0.08)
    hm = pg.heatmap_data(g, max_side=100)
    n = hm["n_rows"]
    assert n == sum(m.n_frames - g.window + 1 for m in ms)
    assert hm["values"].shape[0] == hm["values"].shape[1] == len(hm["rows"]) <= 100
    assert np.abs(np.diag(hm["values"])).max() < 2e-3
    assert pg.heatmap_data(g, max_side=100) is hm  # cached
    mk = pg.marks(g, hm, used=[0, 1])
    assert len(mk["x"]) == g.n_transitions and len(mk["used_x"]) == 2
    assert 0 <= mk["x"].min() and mk["x"].max() < n and mk["y"].max() < n
    # a mark sits where the full matrix is small: the distance at its (row, col) is the cost
    f = pg.graph_features(g)
    t = 0
    d = mg.block_distance(f, slice(int(mk["y"][t]), int(mk["y"][t]) + 1), f, slice(int(mk["x"][t]), int(mk["x"][t]) + 1))
    assert float(d[0, 0]) == pytest.approx(g.cost[t], abs=1e-5)
    assert pg.build_argv(["a b.amc", "c.amc"], 0.05) == ["build_graph", "a b.amc", "c.amc", "0.05"]


def test_gui_graph_panel_builds_and_walks(xdisplay, tmp_path, monkeypatch):
    cfg, run = tmp_path / "config", tmp_path / "run"
    cfg.mkdir()
    run.mkdir(mode=0o700)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(cfg))
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(run))
    from imgui_bundle.immapp import testing
    from mocapviewer.app import plugins
    from mocapviewer.app.viewer import App
    a = str(ASSETS / "07.asf")
    app = App([(a, str(ASSETS / "07_01.amc")), (a, str(ASSETS / "07_02.amc"))], remote=False, open_panels=False)
    app.set_panel_open("Motion graph", True)

    def test(ctx):
        ctx.yield_(3)
        ctx.item_click("//Motion graph/Build over 2 visible motions")
        ctx.yield_(5)
        assert app.store.graph is not None
        ctx.item_click("//Motion graph/Random walk")
        ctx.yield_(5)

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert plugins.PANELS["Motion graph"].error is None
    assert app.store.graph is not None
    walks = [e for e in app.store.motions.values() if e.recipe is not None and e.recipe.kind == "graph_walk"]
    assert len(walks) == 1 and walks[0].motion.n_frames == 30 * 120


def test_gui_graph_build_error_shows_in_the_panel(xdisplay, user_dirs):
    """Build over motions whose skeletons differ: nothing is built, and the panel (not only
    the console) says why; a Build that works clears it."""
    from imgui_bundle.immapp import testing
    from mocapviewer.app import panel_graph as pg
    from mocapviewer.app.viewer import App
    from conftest import DATA
    a = str(ASSETS / "07.asf")
    bvh = DATA / "bvh" / "cgspeed_02_01_first10.bvh"  # another channel layout (96 channels, not 62)
    app = App([(a, str(ASSETS / "07_01.amc")), (str(bvh),)], remote=False, open_panels=False)  # (a BVH: one file)
    app.set_panel_open("Motion graph", True)
    seen = {}

    def test(ctx):
        ctx.yield_(3)
        seen["loaded"] = sorted(app.store.motions)
        ctx.item_click("//Motion graph/Build over 2 visible motions")
        ctx.yield_(3)
        seen["error"], seen["graph"] = pg._ui["build_error"], app.store.graph
        app.run(["show", bvh.name, "off"])
        ctx.yield_(2)
        ctx.item_click("//Motion graph/Build over 1 visible motions")
        ctx.yield_(5)
        seen["after"], seen["graph2"] = pg._ui["build_error"], app.store.graph

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    assert seen["loaded"] == ["07_01.amc", bvh.name]
    assert seen["graph"] is None and seen["error"] and "channels" in seen["error"], seen["error"]
    assert bvh.name in seen["error"] and "96 channels, not 62" in seen["error"]
    assert seen["graph2"] is not None and seen["after"] is None
