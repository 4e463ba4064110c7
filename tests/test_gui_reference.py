"""Reference images of the real viewer (Test Engine captures under Xvfb): the default layout
with four motions at 1600x900 and maximized at 1920x1080, a DOF curve window over an edited
knee, and the Path editing panel with a fitted path.  The status bar (its fps changes from run
to run) is cut off before comparing; the console shows only path-free lines.  A mismatch is
kept as ``tests/reference/NAME.actual.png``; regenerate with MOCAPVIEWER_UPDATE_REFERENCES=1
and look at the images before committing them."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from conftest import ASSETS
from test_render import compare

pytest.importorskip("imgui_bundle")

PAIRS = [(ASSETS / "07.asf", ASSETS / "07_01.amc"), (ASSETS / "07.asf", ASSETS / "07_02.amc"),
         (ASSETS / "09.asf", ASSETS / "09_01.amc"), (ASSETS / "137.asf", ASSETS / "137_16.amc")]
STATUS_H = 34  # the status bar's height, left out of the comparison


def capture(app, tmp_path, setup, name):
    """Run the app, let ``setup(app)`` prepare the scene, capture the window; returns RGB."""
    from imgui_bundle.immapp import testing
    shot = tmp_path / f"{name}.png"

    def test(ctx):
        ctx.yield_(3)
        setup(app)
        app.console.lines.clear()
        for line in ("select 07_01.amc", "frame 100"):
            app.run(line)
        ctx.yield_(8)
        vx, vy, vw, vh = app.view_rect
        ctx.mouse_move_to_pos((vx + vw - 40, vy + 30))  # the (drawn) mouse cursor in the sky
        ctx.yield_(4)
        testing.capture(ctx, str(shot))

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    img = np.asarray(Image.open(shot).convert("RGB"))
    return img[:-STATUS_H]


def four_motions(app):
    app.run("arrange")
    app.run("select 07_01.amc")
    app.frame_all()


def dof_window(app):
    four_motions(app)
    app.run("band_gain 07_01.amc ltibia 2-3 2.5")
    app.new_curve_window("07_01.amc", "ltibia")


def path_panel(app):
    four_motions(app)
    app.run("root_path 07_01.amc")  # (shown)
    app.set_panel_open("Path editing", True)


CASES = {"gui_layout_4_motions_1600x900": (four_motions, [1600, 900]),
         "gui_layout_4_motions_1920x1080": (four_motions, None),
         "gui_dof_window_1600x900": (dof_window, [1600, 900]),
         "gui_path_panel_1600x900": (path_panel, [1600, 900])}


@pytest.mark.parametrize("name", sorted(CASES))
def test_gui_matches_reference(xdisplay, user_dirs, tmp_path, name):
    from mocapviewer.app.viewer import App, display_work_area
    setup, size = CASES[name]
    if size is None and display_work_area()[2:] != (1920, 1080):
        pytest.skip("the maximized reference needs a 1920x1080 screen (tests/conftest.py's Xvfb)")
    app = App(PAIRS, remote=False, settings={"window_size": size} if size else None)
    img = capture(app, tmp_path, setup, name)
    w, h = size or (1920, 1080)
    assert img.shape == (h - STATUS_H, w, 3)
    compare(img, name)
