"""The GUI (imgui-bundle + moderngl).  Until the viewer lands, ``run_app`` prints a summary."""
from __future__ import annotations


def run_app(pairs) -> int:
    from ..core.motion import load
    for asf, amc in pairs:
        m = load(asf, amc)
        print(f"{m.name}: {m.n_frames} frames, {m.duration:.2f} s, {m.skeleton.n_joints - 1} bones")
    return 0
