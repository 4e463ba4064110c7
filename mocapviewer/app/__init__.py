"""The GUI (imgui-bundle + moderngl): ``run_app(commands)`` opens the viewer on files (ASF/AMC, BVH, projects).

Modules: ``viewer`` (the App and the runner callbacks), ``scene`` (camera, per-motion GPU
arrays, renderer shared with ``render``), ``render`` (EGL offscreen: ``mocapviewer render``),
``ui_panels`` / ``ui_console`` / ``ui_curves`` (the viewer's own panels), ``plugins`` (the
extension API for ``panel_*.py`` feature modules), ``config`` (per-user files).
"""
from __future__ import annotations

import os
import sys

NO_DISPLAY = "no display (set DISPLAY, or render offscreen with mocapviewer render)"


class NoDisplayError(OSError):
    """The GUI cannot open a window (no X or Wayland display)."""


def run_app(pairs) -> int:
    """Open the viewer with the given (asf, amc) pairs or console commands (``["load", FILE]``,
    ``["open_project", PATH]``...); returns the exit status."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise NoDisplayError(NO_DISPLAY)  # said before the GUI's imports and the files, not after them
    from ..editing import footskate
    from ..io.loader import warm_in_background
    from .viewer import App  # imports imgui_bundle (before glfw)
    app = App(list(pairs))
    # the compiled kernels once the viewer is up: for edits of long motions, and the clean-up's
    # for the first path drag (compiled at install by tools/setup.sh; loaded from the cache here)
    warm_in_background(also=(footskate.warm_up,))
    return app.run_forever()
