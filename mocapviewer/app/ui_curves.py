"""DOF curve windows (implot): a joint's DOF channels over frames, the playback cursor,
click/drag to scrub, the original curve under the edited one, foot-plant spans, and the
plugins' curve decorators.  Several windows may be open; each only remembers what it shows."""
from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import numpy as np

from . import plugins

FOOT_COLORS = {"left_heel": (0.25, 0.55, 1.0, 0.18), "left_toe": (0.25, 0.85, 1.0, 0.14),
               "right_heel": (1.0, 0.35, 0.3, 0.18), "right_toe": (1.0, 0.7, 0.25, 0.14)}
DOF_COLORS = [(1.0, 0.45, 0.35, 1.0), (0.45, 0.9, 0.4, 1.0), (0.4, 0.65, 1.0, 1.0), (0.95, 0.85, 0.3, 1.0),
              (0.85, 0.45, 0.95, 1.0), (0.4, 0.9, 0.9, 1.0), (0.9, 0.9, 0.9, 1.0)]


@dataclass
class CurveWindow:
    id: int
    motion: str | None = None  # None: follow the selection
    joint: str = "root"
    dofs: set = field(default_factory=set)
    open: bool = True
    plot_rect: tuple = (0.0, 0.0, 0.0, 0.0)  # last drawn plot area (x, y, w, h), window pixels
    drawn: dict = field(default_factory=dict)  # what the last frame showed (for tests and tools)

    @property
    def title(self) -> str:
        return f"DOF curves {self.id}###curves{self.id}"


_columns: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def column(motion, idx: int) -> np.ndarray:
    """A contiguous copy of one channel (cached per Motion; motions are immutable)."""
    d = _columns.get(motion)
    if d is None:
        d = {}
        _columns[motion] = d
    c = d.get(idx)
    if c is None:
        c = np.ascontiguousarray(motion.channels[:, idx], dtype=np.float64)
        d[idx] = c
    return c


_xs: dict[int, np.ndarray] = {}


def frames_axis(n: int) -> np.ndarray:
    x = _xs.get(n)
    if x is None:
        x = np.arange(n, dtype=np.float64)
        _xs[n] = x
    return x


def draw_curve_window(app, cw: CurveWindow) -> None:
    from imgui_bundle import imgui, implot
    store = app.store
    name = cw.motion if cw.motion in store.motions else store.selected
    if name is None or name not in store.motions:
        imgui.text("no motion is loaded")
        return
    entry = store.motions[name]
    sk = entry.motion.skeleton
    # --- choose motion / joint / dofs
    imgui.set_next_item_width(160)
    label = cw.motion if cw.motion in store.motions else f"(selected) {name}"
    if imgui.begin_combo("motion", label):
        if imgui.selectable("(selected)", cw.motion is None)[0]:
            cw.motion = None
        for n in store.motions:
            if imgui.selectable(n, cw.motion == n)[0]:
                cw.motion = n
        imgui.end_combo()
    imgui.same_line()
    imgui.set_next_item_width(140)
    joints = [j.name for j in sk.joints if j.dofs]
    if cw.joint not in joints:
        cw.joint = joints[0] if joints else ""
        cw.dofs = set()
    if imgui.begin_combo("joint", cw.joint):
        for jn in joints:
            if imgui.selectable(jn, jn == cw.joint)[0]:
                cw.joint = jn
                cw.dofs = set()
        imgui.end_combo()
    jdofs = list(sk.joints[sk.index(cw.joint)].dofs) if cw.joint else []
    if not cw.dofs and jdofs:
        cw.dofs = {d for d in jdofs if d.startswith("r")} or {jdofs[0]}
    for d in jdofs:
        imgui.same_line()
        changed, on = imgui.checkbox(f"{d}##dof{cw.id}", d in cw.dofs)
        if changed:
            (cw.dofs.add if on else cw.dofs.discard)(d)
    frame = store.frame_of(name)
    n = entry.motion.n_frames
    # --- the plot
    if implot.begin_plot(f"##plot{cw.id}", imgui.ImVec2(-1, -1)):
        implot.setup_axes("frame", "value")
        implot.setup_legend(implot.Location_.north_east, implot.LegendFlags_.outside)
        implot.setup_axis_limits(implot.ImAxis_.x1, 0, max(1, n - 1), imgui.Cond_.once)
        xs = frames_axis(n)
        drawn = {"motion": name, "joint": cw.joint, "curves": [], "spans": {}, "cursor": frame}
        # foot-plant spans under the curves
        try:
            fps_ = entry.effective_footplants()
        except Exception:
            fps_ = None
        if fps_:
            for part, ivs in fps_.items():
                if ivs:
                    drawn["spans"][part] = len(ivs)
                    plugins.shade_spans(ivs, FOOT_COLORS.get(part, (0.5, 0.5, 0.5, 0.15)), f"##{part}")
        for k, d in enumerate(jdofs):
            if d not in cw.dofs:
                continue
            idx = sk.channel_index(cw.joint, d)
            col = DOF_COLORS[k % len(DOF_COLORS)]
            if entry.edited and entry.original.n_frames == n:
                drawn["curves"].append(f"{d} original")
                implot.plot_line(f"{d} original", xs, column(entry.original, idx),
                                 implot.Spec(line_color=imgui.ImVec4(col[0] * .5, col[1] * .5, col[2] * .5, .8)))
            drawn["curves"].append(d)
            implot.plot_line(d, xs, column(entry.motion, idx), implot.Spec(line_color=imgui.ImVec4(*col),
                                                                            line_weight=1.5))
        implot.plot_inf_lines("##cursor", np.array([float(frame)]),
                              implot.Spec(line_color=imgui.ImVec4(1, 1, 1, 0.9), line_weight=1.5))
        for fn in list(plugins.CURVE_DECORATORS):
            if getattr(fn, "_mv_disabled", False):
                continue
            try:
                fn(app, entry, cw.joint, next(iter(sorted(cw.dofs)), ""))
            except Exception as exc:
                fn._mv_disabled = True
                app.log(plugins.report_error(f"curve decorator {getattr(fn, '__name__', fn)}", exc), error=True)
        cw.drawn = drawn
        pp, ps = implot.get_plot_pos(), implot.get_plot_size()
        cw.plot_rect = (pp.x, pp.y, ps.x, ps.y)
        # click or drag with the left button scrubs the clock
        if implot.is_plot_hovered() and imgui.is_mouse_down(0):
            mx = implot.get_plot_mouse_pos().x
            f = int(round(min(max(mx, 0), n - 1)))
            app.scrub_to(name, f)
        implot.end_plot()
