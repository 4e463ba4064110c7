"""Regenerate the README/docs screenshots (needs an X display: run under Xvfb).

    xvfb-run -s "-screen 0 1280x800x24" python docs/img/make_screenshots.py
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
os.environ.setdefault("XDG_CONFIG_HOME", tempfile.mkdtemp(prefix="mv_shots_"))


def main() -> int:
    from imgui_bundle.immapp import testing
    from PIL import Image

    from mocapviewer.app.viewer import App
    A = ROOT / "assets"
    app = App([(A / "07.asf", A / "07_01.amc"), (A / "07.asf", A / "07_02.amc"), (A / "09.asf", A / "09_01.amc")],
              remote=False, open_panels=False)
    raw = Path(tempfile.mkdtemp()) / "viewer.png"

    def test(ctx):
        ctx.yield_(3)
        for line in ("offset 07_02.amc 1.0 0", "offset 09_01.amc -1.5 -2.0", "select 07_01.amc",
                     "display_root_path 07_01.amc", "frame 100"):
            app.run(line)
        ctx.yield_(2)
        app.camera.yaw, app.camera.pitch = 35.0, 16.0
        app.frame_selected()
        app.camera.distance *= 1.5
        right = app.camera.view_matrix()[0, :3]
        app.camera.target = app.camera.target + 1.1 * right  # the character left of the curve window
        cw = app.new_curve_window(joint="lfemur")
        app.curves[0].dofs = {"rx", "rz"}
        ctx.yield_(5)
        testing.capture(ctx, str(raw))

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons())
    img = Image.open(raw).convert("RGB")
    small = img.resize((img.width * 3 // 4, img.height * 3 // 4), Image.LANCZOS)
    small.save(HERE / "viewer.png", optimize=True)
    print("wrote", HERE / "viewer.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
