"""DOF curve windows (implot): a joint's DOF channels over frames, the playback cursor,
click/drag to scrub, the original curve (lighter, dashed) under an edited one, foot-plant
spans, and the plugins' curve decorators.  Rotations are in degrees on the left axis,
translations in cm on the right one.  The vertical range fits the curves whenever the motion,
the joint, the DOFs shown or the motion's edit change (and on a double-click, implot's fit).
Several windows may be open; each only remembers what it shows."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.cache import memo
from . import plugins

FOOT_COLORS = {p: (*c, 0.28) for p, c in plugins.PLANT_COLORS.items()}  # the lanes' colours, see-through
NARROW_PX = 760  # a curve window narrower than this names its plant lanes shortly in the legend
# one colour per axis whatever the joint, as the scene's axes (x red, y green, z blue);
# translations lighter, a bone's length white
DOF_COLORS = {"rx": (1.0, 0.4, 0.35, 1.0), "ry": (0.45, 0.9, 0.4, 1.0), "rz": (0.4, 0.62, 1.0, 1.0),
              "tx": (1.0, 0.72, 0.45, 1.0), "ty": (0.8, 1.0, 0.55, 1.0), "tz": (0.55, 0.9, 1.0, 1.0),
              "l": (0.9, 0.9, 0.9, 1.0)}


@dataclass
class CurveWindow:
    id: int
    motion: str | None = None  # None: follow the selection
    joint: str = "root"
    dofs: set = field(default_factory=set)
    open: bool = True
    plot_rect: tuple = (0.0, 0.0, 0.0, 0.0)  # last drawn plot area (x, y, w, h), window pixels
    drawn: dict = field(default_factory=dict)  # what the last frame showed (for tests and tools)
    fitted: tuple = ()  # what the axes were last fitted to: (motion name, frames, motion id, joint, dofs, normalize)
    normalize: bool = False  # each curve drawn over -1..1 (its own range): curves far apart read together
    gone: str | None = None  # the motion it was pinned to, closed (pinned again if it comes back)
    wanted: tuple | None = None  # (joint, dofs) chosen, while a motion without that joint is shown
    scrubbing: bool = False  # the left button went down in the plot and is held (or let go this frame)

    @property
    def title(self) -> str:
        pinned = f": {self.motion}" if self.motion else ""  # (the ### id keeps the window when it changes)
        return f"DOF curves {self.id}{pinned}###curves{self.id}"


def _cached(motion, key, make):
    """Arrays derived from an (immutable) Motion, kept beside it."""
    return memo(motion, ("curves",) + tuple(key), make)


def column(motion, idx: int, factor: float = 1.0) -> np.ndarray:
    """A contiguous copy of one channel times ``factor`` (cached per Motion: they are immutable)."""
    return _cached(motion, (idx, factor), lambda: np.ascontiguousarray(motion.channels[:, idx] * factor,
                                                                       dtype=np.float64))


def _dash(y: np.ndarray) -> np.ndarray:
    """NaN gaps in a copy of ``y`` (implot leaves a gap at a NaN): drawn as a dashed line."""
    y = y.copy()
    on = max(3, len(y) // 150)
    period = on + max(1, on // 2)
    y[np.arange(len(y)) % period >= on] = np.nan
    return y


def dashed(motion, idx: int, factor: float = 1.0) -> np.ndarray:
    """The channel, dashed."""
    return _cached(motion, ("dashed", idx, factor), lambda: _dash(column(motion, idx, factor)))


def dashed_original(entry, idx: int, factor: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) of the original under the current motion's curve: on the same frames, where a
    layer re-times the motion the original at the source frame each current frame shows
    (``store.evaluate.source_frames``), so the two compare frame by frame."""
    from ..store.evaluate import source_frames
    u = source_frames(entry)
    if u is None:
        return frames_axis(entry.original.n_frames), dashed(entry.original, idx, factor)
    orig = entry.original

    def make():
        y = np.interp(u, np.arange(orig.n_frames, dtype=np.float64), column(orig, idx, factor))
        return _dash(y)
    return frames_axis(len(u)), _cached(entry.motion, ("dashed_original", idx, factor), make)


def changed(original, motion, idx: int) -> bool:
    """Whether an edit changed this channel (the original is then drawn under it)."""
    if original is motion:
        return False
    if original.n_frames != motion.n_frames:
        return True
    return _cached(motion, ("changed", idx, original),
                   lambda: [not np.array_equal(original.channels[:, idx], motion.channels[:, idx])])[0]


_xs: dict[int, np.ndarray] = {}


def frames_axis(n: int) -> np.ndarray:
    x = _xs.get(n)
    if x is None:
        x = np.arange(n, dtype=np.float64)
        _xs[n] = x
    return x


def unit_of(dof: str) -> str:
    return "deg" if dof.startswith("r") else "cm"


def shown_joint(cw: CurveWindow, joints: list[str]) -> None:
    """The joint a window shows of a motion with ``joints``: the one chosen, or while this
    motion lacks it (a BVH's names after an ASF's, the selection passing through) the first,
    the choice kept for the next motion that has it."""
    if cw.wanted is not None and cw.wanted[0] in joints:
        (cw.joint, dofs), cw.wanted = cw.wanted, None
        cw.dofs = set(dofs)
    elif cw.joint not in joints:
        if cw.wanted is None:
            cw.wanted = (cw.joint, frozenset(cw.dofs))
        cw.joint = joints[0] if joints else ""
        cw.dofs = set()


def _choose(app, cw: CurveWindow, name: str, sk) -> list[str]:
    """The motion, joint and DOF widgets (the toggles wrap to the window's width); returns the
    joint's DOFs."""
    from imgui_bundle import imgui
    store = app.store
    imgui.set_next_item_width(160)
    label = cw.motion if cw.motion in store.motions else f"(selected) {name}"
    if imgui.begin_combo("motion", label):
        if imgui.selectable("(selected)", cw.motion is None)[0]:
            cw.motion, cw.gone = None, None
        for n in store.motions:
            if imgui.selectable(n, cw.motion == n)[0]:
                cw.motion, cw.gone = n, None
        imgui.end_combo()
    imgui.same_line()
    imgui.set_next_item_width(140)
    joints = [j.name for j in sk.joints if j.dofs]
    shown_joint(cw, joints)
    if imgui.begin_combo("joint", cw.joint):
        for jn in joints:
            if imgui.selectable(jn, jn == cw.joint)[0]:
                cw.joint, cw.wanted = jn, None
                cw.dofs = set()
        imgui.end_combo()
    jdofs = list(sk.joints[sk.index(cw.joint)].dofs) if cw.joint else []
    if not cw.dofs and jdofs:
        cw.dofs = {d for d in jdofs if d.startswith("r")} or {jdofs[0]}
    for d in jdofs:  # (the toggles wrap to the window's width)
        plugins.same_line_if_fits(imgui.get_frame_height(), d)
        changed_, on = imgui.checkbox(f"{d}##dof{cw.id}", d in cw.dofs)
        if changed_:
            (cw.dofs.add if on else cw.dofs.discard)(d)
    plugins.same_line_if_fits(imgui.get_frame_height(), "normalize")
    _, cw.normalize = imgui.checkbox(f"normalize##norm{cw.id}", cw.normalize)
    imgui.set_item_tooltip("each curve over -1..1, from its own lowest to its highest value (as Blender's "
                           "Normalize): curves hundreds of degrees apart (a root's turns) read together; "
                           "the line under the plot keeps their values")
    return jdofs


def _fit(cw: CurveWindow, name: str, entry) -> None:
    """Ask implot to fit the axes before the plot when what it shows changed: both axes for
    another motion (or length), the vertical ones for another joint, DOF set or edit."""
    from imgui_bundle import implot
    key = (name, entry.motion.n_frames, id(entry.motion), cw.joint, tuple(sorted(cw.dofs)), cw.normalize)
    if key == cw.fitted:
        return
    if key[:2] != cw.fitted[:2]:
        implot.set_next_axes_to_fit()
    else:
        implot.set_next_axis_to_fit(implot.ImAxis_.y1)
        implot.set_next_axis_to_fit(implot.ImAxis_.y2)
    cw.fitted = key


def draw_curve_window(app, cw: CurveWindow) -> None:
    from imgui_bundle import imgui, implot
    store = app.store
    name = cw.motion if cw.motion in store.motions else store.selected
    if name is None or name not in store.motions:
        imgui.text("no motion is loaded")
        return
    entry = store.motions[name]
    sk = entry.motion.skeleton
    jdofs = _choose(app, cw, name, sk)
    shown = [d for d in jdofs if d in cw.dofs]
    frame = store.frame_of(name)
    n = entry.motion.n_frames
    _fit(cw, name, entry)
    readout_h = imgui.get_text_line_height_with_spacing()
    flags = implot.Flags_.no_mouse_text
    implot.push_style_var(implot.StyleVar_.fit_padding, imgui.ImVec2(0.02, 0.08))  # fitted curves clear the frame
    opened = implot.begin_plot(f"##plot{cw.id}", imgui.ImVec2(-1, -readout_h), flags)
    if not opened:
        implot.pop_style_var()
    else:
        rots = [d for d in shown if unit_of(d) == "deg" or cw.normalize]  # (normalized: all on one axis)
        implot.setup_axis(implot.ImAxis_.x1, "frame")
        implot.setup_axis(implot.ImAxis_.y1, "normalized" if cw.normalize else
                          "degrees" if rots or not shown else "##deg")
        if len(rots) < len(shown):
            implot.setup_axis(implot.ImAxis_.y2, "cm", implot.AxisFlags_.opposite)
        implot.setup_legend(implot.Location_.north_east, implot.LegendFlags_.outside)
        cw.drawn = _draw_plot(app, cw, entry, shown, frame)
        cw.drawn["ylim"] = _limits(implot.ImAxis_.y1)
        if len(rots) < len(shown):
            cw.drawn["y2lim"] = _limits(implot.ImAxis_.y2)
        pp, ps = implot.get_plot_pos(), implot.get_plot_size()
        cw.plot_rect = (pp.x, pp.y, ps.x, ps.y)
        hover = implot.is_plot_hovered()
        mx = implot.get_plot_mouse_pos(implot.ImAxis_.x1, implot.ImAxis_.y1).x
        to = scrub_frame(cw, hover, imgui.is_mouse_clicked(0), imgui.is_mouse_down(0), mx, n)
        if to is not None:
            app.scrub_to(name, to)
        implot.end_plot()
        implot.pop_style_var()
        f = int(round(min(max(mx, 0), n - 1))) if hover else frame
        imgui.text_disabled(readout(entry, cw.joint, shown, f, app.world_scale(entry), hover))


def scrub_frame(cw: CurveWindow, hover: bool, clicked: bool, down: bool, mx: float, n: int) -> int | None:
    """The frame a left click or drag in the plot scrubs to (None: none), to where it is let go
    too: the pointer's last move and the release can come in one frame.  A press outside the
    plot that comes into it does not scrub."""
    if hover and clicked:
        cw.scrubbing = True
    to = int(round(min(max(mx, 0), n - 1))) if cw.scrubbing else None
    cw.scrubbing = cw.scrubbing and down
    return to


def normalized(entry, idx: int, factor: float) -> tuple[np.ndarray, np.ndarray | None]:
    """(the channel, the original drawn under it or None where it is unchanged), both mapped
    onto -1..1 by the channel's own range (a flat curve: onto 0), with x of the original as
    ``dashed_original`` gives it; cached beside the (immutable) motion, not read per frame."""
    m = entry.motion

    def make():
        y = column(m, idx, factor)
        lo, hi = float(np.nanmin(y)), float(np.nanmax(y))
        c, r = (lo + hi) / 2, max((hi - lo) / 2, 1e-9)
        orig = None
        if changed(entry.original, m, idx):
            ox, oy = dashed_original(entry, idx, factor)
            orig = (ox, np.ascontiguousarray((oy - c) / r))
        return np.ascontiguousarray((y - c) / r), orig
    return _cached(m, ("normalized", idx, factor), make)


def _limits(axis) -> tuple:
    from imgui_bundle import implot
    lim = implot.get_plot_limits(implot.ImAxis_.x1, axis)
    return (lim.y.min, lim.y.max)


def _draw_plot(app, cw: CurveWindow, entry, shown: list[str], frame: int) -> dict:
    """The plot's items: plant spans, originals, curves, cursor, decorators; returns what it drew."""
    from imgui_bundle import imgui, implot
    sk = entry.motion.skeleton
    n = entry.motion.n_frames
    xs = frames_axis(n)
    drawn = {"motion": entry.name, "joint": cw.joint, "curves": [], "legend": [], "spans": {}, "cursor": frame,
             "plant_labels": [], "colors": {}}
    try:
        fps_ = entry.effective_footplants()
    except Exception:
        fps_ = None
    narrow = imgui.get_content_region_avail().x < NARROW_PX
    for part, ivs in (fps_ or {}).items():
        if ivs and part in FOOT_COLORS:  # the four lanes (their drags are part of them)
            drawn["spans"][part] = len(ivs)
            drawn["plant_labels"].append(plant_label(part, narrow))
            plugins.shade_spans(ivs, FOOT_COLORS[part], drawn["plant_labels"][-1])  # (in the legend)
    cm = app.world_scale(entry) * 100.0
    for d in shown:
        idx = sk.channel_index(cw.joint, d)
        col = drawn["colors"][d] = DOF_COLORS.get(d.lower(), DOF_COLORS["l"])
        factor = 1.0 if unit_of(d) == "deg" else cm
        if cw.normalize:  # (the original under it takes the same map)
            y, orig = normalized(entry, idx, factor)
        else:
            y = column(entry.motion, idx, factor)
            orig = dashed_original(entry, idx, factor) if changed(entry.original, entry.motion, idx) else None
        implot.set_axes(implot.ImAxis_.x1, implot.ImAxis_.y1 if factor == 1.0 or cw.normalize else implot.ImAxis_.y2)
        if orig is not None:
            light = imgui.ImVec4(0.55 + 0.45 * col[0], 0.55 + 0.45 * col[1], 0.55 + 0.45 * col[2], 0.85)
            drawn["curves"].append(f"{d} original")
            implot.plot_line(f"{d}##original", *orig,
                             implot.Spec(line_color=light, line_weight=1.0, flags=implot.ItemFlags_.no_legend))
        drawn["curves"].append(d)
        drawn["legend"].append(d)
        implot.plot_line(d, xs, y, implot.Spec(line_color=imgui.ImVec4(*col), line_weight=1.6))
    implot.set_axes(implot.ImAxis_.x1, implot.ImAxis_.y1)
    implot.plot_inf_lines("##cursor", np.array([float(frame)]),
                          implot.Spec(line_color=imgui.ImVec4(1, 1, 1, 0.9), line_weight=1.5,
                                      flags=implot.ItemFlags_.no_fit))
    for fn in list(plugins.CURVE_DECORATORS):
        if getattr(fn, "_mv_disabled", False):
            continue
        try:
            fn(app, entry, cw.joint, next(iter(sorted(shown)), ""))
        except Exception as exc:
            fn._mv_disabled = True
            app.log(plugins.report_error(f"curve decorator {getattr(fn, '__name__', fn)}", exc), error=True)
    return drawn


def plant_label(part: str, narrow: bool) -> str:
    """A plant lane's name in the legend: "left heel planted", or "L heel" in a narrow window
    (two curve windows side by side), where the long names would take a third of the plot."""
    side, point = part.split("_")
    return f"{side[0].upper()} {point}" if narrow else f"{side} {point} planted"


def _unsigned_zero(v: float, digits: int) -> str:
    """``v`` to ``digits`` decimals, a value that rounds to zero without a sign ("0.00", not "-0.00")."""
    text = f"{v:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def readout(entry, joint: str, dofs: list[str], frame: int, metres_per_unit: float, hovered: bool) -> str:
    """The line under the plot: the values of the DOFs shown at a frame (the mouse's, or the
    clock's), with their units."""
    sk = entry.motion.skeleton
    vals = []
    for d in dofs:
        v = float(entry.motion.channels[frame, sk.channel_index(joint, d)])
        vals.append(f"{d} {_unsigned_zero(v, 2)} deg" if unit_of(d) == "deg"
                    else f"{d} {_unsigned_zero(v * metres_per_unit * 100, 1)} cm")
    where = "mouse at" if hovered else "clock at"
    return f"{where} frame {frame}:  " + ("   ".join(vals) or "no DOF shown")
