"""The GUI (imgui-bundle + moderngl): ``run_app(pairs)`` opens the viewer on ASF/AMC pairs.

Modules: ``viewer`` (the App and the runner callbacks), ``scene`` (camera, per-motion GPU
arrays, renderer shared with ``render``), ``render`` (EGL offscreen: ``mocapviewer render``),
``ui_panels`` / ``ui_console`` / ``ui_curves`` (the viewer's own panels), ``plugins`` (the
extension API for ``panel_*.py`` feature modules), ``config`` (per-user files).
"""
from __future__ import annotations


def run_app(pairs) -> int:
    """Open the viewer with the given (asf, amc) pairs or console commands (``["load", FILE]``,
    ``["open_project", PATH]``...); returns the exit status."""
    from ..io.loader import warm_in_background
    from .viewer import App  # imports imgui_bundle (before glfw)
    app = App(list(pairs))
    warm_in_background()  # the compiled kernels, for edits of long motions, once the viewer is up
    return app.run_forever()
