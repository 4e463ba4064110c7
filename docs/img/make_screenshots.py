"""Regenerate the README/docs screenshots (needs an X display: run under Xvfb).

    xvfb-run -s "-screen 0 1600x900x24" python docs/img/make_screenshots.py

viewer.png: the default layout at 1600x900 with four motions spread apart (`arrange`), the
knee of 07_01 edited (a band gain) in a DOF curve window, and the foot plants; shown at 3/4.
render_side.png: `mocapviewer render` of two walks from the side.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
os.environ.setdefault("XDG_CONFIG_HOME", tempfile.mkdtemp(prefix="mv_shots_"))


def viewer_png() -> None:
    from imgui_bundle.immapp import testing
    from PIL import Image

    from mocapviewer.app.viewer import App
    A = ROOT / "assets"
    pairs = [(A / "07.asf", A / "07_01.amc"), (A / "07.asf", A / "07_02.amc"), (A / "09.asf", A / "09_01.amc"),
             (A / "137.asf", A / "137_16.amc")]
    app = App(pairs, remote=False, settings={"window_size": [1600, 900]})
    raw = Path(tempfile.mkdtemp()) / "viewer.png"

    def test(ctx):
        ctx.yield_(3)
        for line in ("arrange", "select 07_01.amc", "band_gain 07_01.amc ltibia 2-3 2.5", "frame 100"):
            app.run(line)
        app.frame_all()
        app.new_curve_window("07_01.amc", "ltibia")
        ctx.yield_(8)
        vx, vy, vw, vh = app.view_rect
        ctx.mouse_move_to_pos((vx + vw - 40, vy + 30))  # hovering nothing (the engine draws its cursor)
        ctx.yield_(3)
        testing.capture(ctx, str(raw))

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons())
    img = Image.open(raw).convert("RGB")
    small = img.resize((img.width * 3 // 4, img.height * 3 // 4), Image.LANCZOS)
    small.save(HERE / "viewer.png", optimize=True)
    print("wrote", HERE / "viewer.png")


def render_side_png() -> None:
    A = ROOT / "assets"
    out = HERE / "render_side.png"
    subprocess.run([sys.executable, "-m", "mocapviewer.cli", "render", str(A / "07.asf"), str(A / "07_01.amc"),
                    str(A / "07.asf"), str(A / "07_02.amc"), "--frame", "120", "--out", str(out), "--size",
                    "640x360", "--camera", "side"], check=True)


def main() -> int:
    render_side_png()  # EGL in a child process: this one keeps GLX for the app
    viewer_png()
    return 0


if __name__ == "__main__":
    sys.exit(main())
