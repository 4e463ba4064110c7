"""The signal panel: FFT filter/gain, multiresolution band sliders, spectrum next to the DOF
curve, joint-limit clamping, period.

It shows the motion's signal layer (store/edits.py): the sliders ARE that layer's values
(the gains in effect), and every change is a console command (``fft_filter``, ``fft_gain``,
``band_gain``, ``reset_signal``, ``clamp_limits``, ``period``) given as an argument list.  A
slider drag is live and ONE undo step: each tick runs the command with the drag's merge key,
so the store joins the ticks.  Only UI choices (the scope being edited) live here.
"""
from __future__ import annotations

import itertools

import numpy as np

from ..analysis.spectrum import fundamental, spectrum, unwrap_degrees
from ..console.cmd_signal import layer_words
from ..core.bodyparts import BODY_PARTS
from ..core.cache import memo
from ..editing import signal as sig
from ..store import SignalParams
from ..store import evaluate as ev
from . import plugins

TITLE = "Signal"
SPECTRUM_TITLE = "Signal: curve and spectrum"
_ui: dict = {}  # motion name -> UI choices
_FITTED: dict = {}  # plot key (the column's tab, the window) -> what its axes were last fitted to
_drags = itertools.count(1)


_TABS = ("bands", "FFT", "curve and spectrum")
_tab: dict = {"shown": "bands", "want": None}  # the tab in front, and one a project asks for
_KEPT = {"joint": str, "dof": str, "part": str, "ratio": float, "period": str}  # a motion's choices a project keeps


def keep_state(app) -> dict:
    """The panel's choices per motion of the store, and its tab in front (a project keeps them)."""
    return {"tab": _tab["shown"], "motions": {name: {k: ui[k] for k in _KEPT} for name, ui in _ui.items()
                                              if name in app.store.motions}}


def restore_state(app, d: dict) -> None:
    """``keep_state``'s dict, from a project: what checks out, for motions it holds."""
    if d.get("tab") in _TABS:
        _tab["want"] = d["tab"]
    motions = d.get("motions") if isinstance(d.get("motions"), dict) else {}
    for name, c in motions.items():
        e = app.store.motions.get(name)
        if e is None or not isinstance(c, dict):
            continue
        ui = _state(e)
        ui.update({k: t(c[k]) for k, t in _KEPT.items() if isinstance(c.get(k), (int, float) if t is float else t)
                   and not isinstance(c.get(k), bool)})
        _state(e)  # (a joint or DOF the skeleton lacks gives way)


def _tab_item(imgui, label: str) -> bool:
    """A tab of the panel, brought to the front once where a project asks for it."""
    flags = imgui.TabItemFlags_.set_selected if _tab["want"] == label else 0
    shown = imgui.begin_tab_item(label, None, flags)[0]
    if flags:
        _tab["want"] = None
    if shown:
        _tab["shown"] = label
    return shown


def _state(entry) -> dict:
    """The motion's panel choices, its joint and DOF made ones its skeleton has (the default,
    lowerback.ry, is a CMU joint: a BVH's Signal curve showed "unknown joint 'lowerback'")."""
    ui = _ui.setdefault(entry.name, {"joint": "lowerback", "dof": "ry", "part": "", "ratio": 0.1, "period": "",
                                     "drag": {}})
    sk = entry.source.skeleton
    joints = [j.name for j in sk.joints if j.dofs]
    if ui["joint"] not in joints:
        ui["joint"] = joints[0] if joints else ""
    dofs = list(sk.joints[sk.index(ui["joint"])].dofs) if ui["joint"] else []
    if ui["dof"] and ui["dof"] not in dofs:
        ui["dof"] = dofs[0] if dofs else ""
    return ui


def scope_of(ui: dict) -> str:
    if ui["part"]:
        return ui["part"]
    return f"{ui['joint']}.{ui['dof']}" if ui["dof"] else ui["joint"]


def live_command(app, ui: dict, key: str, argv: list, changed: bool, released: bool) -> None:
    """Run ``argv`` on every change of the dragged widget ``key``: one undo step per drag (the
    ticks share a merge key); the command is echoed in the console once, on release."""
    drag = ui["drag"]
    if changed:
        if key not in drag:
            drag[key] = (f"signal-drag-{next(_drags)}", None)
        res = app.run(argv, echo=False, merge=drag[key][0])
        drag[key] = (drag[key][0], argv if res.get("ok") else None)
        if not res.get("ok"):
            app.log(res.get("error", "error"), error=True)
    if released and key in drag:
        _, last = drag.pop(key)
        if last:
            app.log("> " + " ".join(str(a) for a in last))


def _spectrum_of(motion, c: int):
    def compute():
        if motion.n_frames < 8:
            return np.zeros(1), np.zeros(1)
        sp = spectrum(unwrap_degrees(motion.channels[:, c]), motion.fps)
        keep = sp.freqs_hz <= 10.0  # where human motion is
        return np.ascontiguousarray(sp.freqs_hz[keep]), np.ascontiguousarray(sp.magnitude[keep])
    return memo(motion, ("panel_spectrum", c), compute)


def _fundamental_of(motion, c: int):
    def compute():
        x = motion.channels[:, c]
        return fundamental(unwrap_degrees(x), motion.fps) if motion.n_frames >= 8 and np.std(x) > 1e-9 else None
    return memo(motion, ("panel_fundamental", c), compute)


def _scope_picker(imgui, app, entry, ui) -> None:
    sk = entry.source.skeleton
    joints = [j.name for j in sk.joints if j.dofs]
    # with a body part as the scope the joint and dof boxes do not choose (they say so)
    imgui.set_next_item_width(120)
    if imgui.begin_combo("joint##sig", f"(in {ui['part']})" if ui["part"] else ui["joint"]):
        for jn in joints:
            if imgui.selectable(jn, jn == ui["joint"])[0]:
                ui["joint"], ui["part"] = jn, ""
                dofs = sk.joints[sk.index(jn)].dofs
                ui["dof"] = ui["dof"] if ui["dof"] in dofs else (dofs[0] if dofs else "")
        imgui.end_combo()
    plugins.same_line_if_fits(80, "dof")
    dofs = list(sk.joints[sk.index(ui["joint"])].dofs) if ui["joint"] else []
    imgui.set_next_item_width(80)
    if imgui.begin_combo("dof##sig", "-" if ui["part"] else (ui["dof"] or "(all)")):
        if imgui.selectable("(all)", not ui["dof"])[0]:
            ui["dof"], ui["part"] = "", ""
        for d in dofs:
            if imgui.selectable(d, d == ui["dof"])[0]:
                ui["dof"], ui["part"] = d, ""
        imgui.end_combo()
    plugins.same_line_if_fits(110, "part")
    imgui.set_next_item_width(110)
    if imgui.begin_combo("part##sig", ui["part"] or "(joint)"):
        if imgui.selectable("(joint)", not ui["part"])[0]:
            ui["part"] = ""
        for p in BODY_PARTS:
            if imgui.selectable(p, p == ui["part"])[0]:
                ui["part"] = p
        imgui.end_combo()
    plugins.same_line_if_fits(button="curves")
    imgui.begin_disabled(not ui["joint"] or bool(ui["part"]))  # (kept in its place: nothing moves under the mouse)
    if imgui.button("curves##sig"):
        app.show_curves(entry.name, ui["joint"], [ui["dof"]] if ui["dof"] else dofs)
    imgui.end_disabled()
    imgui.set_item_tooltip("this joint's curves in a DOF curve window (the edit's original dashed under them)"
                           if not ui["part"] else "a joint's curves: choose a joint (the scope is a body part now)")


@plugins.panel(TITLE, menu="Edit", state=(keep_state, restore_state))
def draw_signal_panel(app) -> None:
    from imgui_bundle import imgui
    entry = app.selected_entry()
    if entry is None:
        imgui.text("no motion is loaded")
        return
    ui = _state(entry)
    _scope_picker(imgui, app, entry, ui)
    view = ev.layer_view(entry, "signal")
    scope = scope_of(ui)
    cols, label0 = _scope_columns(imgui, entry, scope)
    if cols is None:
        return
    params = view.edit.params if view.edit is not None else SignalParams()
    _layer_line(imgui, app, entry, view)
    imgui.text_wrapped(scope_line(entry.source.skeleton, ui["part"], cols, label0))
    # bands, FFT and the plots as tabs: in the column's short tab at 1600x900 the band sliders
    # show without scrolling (the DOF curve windows show the curve while a slider moves)
    if imgui.begin_tab_bar("##signal_tabs"):
        if _tab_item(imgui, "bands"):
            _band_controls(imgui, app, entry, ui, scope, params, label0, view.input, cols[0])
            _clamp_note(imgui, app, view)
            imgui.end_tab_item()
        if _tab_item(imgui, "FFT"):
            _fft_controls(imgui, app, entry, ui, scope, params, label0)
            _clamp_note(imgui, app, view)
            imgui.end_tab_item()
        if _tab_item(imgui, "curve and spectrum"):
            if imgui.small_button("under the scene"):  # (larger: the bottom dock, beside the curve windows)
                app.set_panel_open(SPECTRUM_TITLE, True, front=True)
            if imgui.is_item_hovered():
                imgui.set_tooltip("show this curve and spectrum under the scene, larger")
            imgui.same_line()
            _curve_and_spectrum(app, entry, view, label0, cols[0])
            imgui.end_tab_item()
        imgui.end_tab_bar()


def _layer_line(imgui, app, entry, view) -> None:
    """The clamping switch (beside the scope's combos when they leave room), and where the
    layer sits in the stack."""
    clamp_on = bool(app.store.settings.get("clamp_limits", True))
    plugins.same_line_if_fits(imgui.get_frame_height(), "clamp to limits")
    ch, on = imgui.checkbox("clamp to limits", clamp_on)
    if ch:
        app.run(["clamp_limits", "on" if on else "off"])
    # (the line names the motion edited: the panel follows the selection)
    if view.index is None:
        imgui.text_wrapped(f"{entry.name}: no signal layer yet (the first change adds one)")
    else:
        state = "" if view.edit.enabled else " (switched off: a change switches it on)"
        imgui.text_wrapped(f"{entry.name}: " + layer_words(view.index, len(entry.edits)) + state)


def _fft_controls(imgui, app, entry, ui, scope, params, label0) -> None:
    ratio0, g0 = params.fft_of(label0)
    imgui.text("FFT")
    imgui.set_next_item_width(160)
    _, ui["ratio"] = imgui.slider_float("ratio##fft", float(ui["ratio"]), 0.0, 0.5, "%.3f")
    imgui.same_line()
    if imgui.button("filter##fft"):
        app.run(["fft_filter", entry.name, scope, f"{ui['ratio']:.4f}"])
    imgui.same_line()
    if imgui.button("no filter##fft"):
        app.run(["fft_filter", entry.name, scope, "0"])
    imgui.set_next_item_width(160)
    changed, g = imgui.slider_float("gain##fft", float(g0), 0.0, 3.0, "%.2f")
    released = imgui.is_item_deactivated_after_edit()
    live_command(app, ui, "fft_gain", ["fft_gain", entry.name, scope, f"{g:.4f}"],
                 changed and abs(g - g0) > 1e-9, released)
    imgui.same_line()
    imgui.text(f"in effect: ratio {ratio0 or 0:g}, gain {g0:g}")


def _band_controls(imgui, app, entry, ui, scope, params, label0, base, c0) -> None:
    nb = sig.n_bands(base.n_frames)
    gains = params.gains_of(label0, nb)
    energies = sig.band_energies(sig.channel_bands(base, c0))
    tot = float(energies.sum()) or 1.0
    hz = sig.band_frequencies(nb - 1, base.fps)
    m = entry.name
    # the sliders take the height the tab has left under them for their number, reset and button
    # rows (140 px at most, 60 at least), so at 1600x900 they show without scrolling the tab;
    # what the bands are is in each slider's tooltip
    room = imgui.get_content_region_avail().y - imgui.get_text_line_height_with_spacing() \
        - 3 * imgui.get_frame_height_with_spacing()
    h = float(min(140.0, max(60.0, room)))
    bottom = 0.0
    for k in range(nb):
        if k:
            plugins.same_line_if_fits(26)
        imgui.begin_group()
        # logarithmic: the neutral 1 near the middle of the travel (0 at the bottom, 8 at the top),
        # finer about it
        changed, v = imgui.v_slider_float(f"##band{k}", imgui.ImVec2(26, h), float(gains[k]), 0.0, 8.0, "%.1f",
                                          imgui.SliderFlags_.logarithmic)
        released = imgui.is_item_deactivated_after_edit()
        if imgui.is_item_hovered():
            what = "the finest" if k == 0 else ("the low-pass rest" if k == nb - 1 else "")
            lo, hi = hz[k]
            imgui.set_tooltip(f"band {k} of 0..{nb - 1}{' (' + what + ')' if what else ''}, about "
                              f"{lo:.2g}-{hi:.2g} Hz: gain in effect "
                              f"{gains[k]:.3f}, energy {energies[k]:.3g} ({energies[k] / tot:.0%})\n"
                              "drag, or right-click to type a gain")
        if imgui.is_item_clicked(imgui.MouseButton_.right):  # (a vertical slider takes no ctrl+click typing)
            ui["typed"] = float(gains[k])
            imgui.open_popup(f"gain##band{k}")
        live_command(app, ui, f"band{k}", ["band_gain", m, scope, str(k), f"{v:.4f}"],
                     changed and abs(v - gains[k]) > 1e-9, released)
        _typed_gain(imgui, app, ui, k, ["band_gain", m, scope, str(k)])
        imgui.text(f"{k}")
        if imgui.small_button(f"R##band{k}"):
            app.run(["band_gain", m, scope, str(k), "1"])
        imgui.end_group()
        bottom = max(bottom, imgui.get_item_rect_max().y)
    if imgui.button("reset bands"):
        app.run(["band_gain", m, scope, "all", "1"])
    plugins.same_line_if_fits(button="reset all (scope)")
    if imgui.button("reset all (scope)"):
        app.run(["reset_signal", m, scope])
    plugins.same_line_if_fits(button="reset motion")
    if imgui.button("reset motion"):
        app.run(["reset_signal", m])
    plugins.same_line_if_fits(button="period")
    period = imgui.button("period")
    win = imgui.get_window_pos().y + imgui.get_window_size().y
    app.shown["signal"] = {"bands_bottom": bottom, "buttons_bottom": imgui.get_item_rect_max().y,
                           "window_bottom": win, "slider_h": h}  # (tests)
    if period:
        res = app.run(["period", m])
        if res.get("ok"):
            r = res["result"]
            p = r.get("period_frames")
            ui["period"] = ("no period" if p is None else
                            f"period {p:.1f} frames ({r['period_seconds']:.3f} s), confidence {r['confidence']:.2f}")
    if ui["period"]:
        imgui.text_wrapped(ui["period"])


def _clamp_note(imgui, app, view) -> None:
    clamped = dict(view.step.info.get("clamped", {})) if view.step is not None else {}
    if clamped:
        n = sum(len(v) for v in clamped.values())
        imgui.text_colored(imgui.ImVec4(1, .6, .3, 1), f"clamped to joint limits: {n} interval(s) on "
                           + ", ".join(sorted(clamped)))
    elif view.edit is not None:
        imgui.text("no clamping" if view.edit.params.clamp else "clamping is off")


BEFORE, EDITED = (0.45, 0.62, 0.95, 1.0), (1.0, 0.62, 0.3, 1.0)  # the curve and spectrum tab's two lines


def _typed_gain(imgui, app, ui, k: int, argv: list) -> None:
    """The popup a right-click on band ``k``'s slider opens: a gain typed, Enter sets it
    (``argv`` + the gain: one band_gain command, one undo step); Escape or a click away closes."""
    if not imgui.begin_popup(f"gain##band{k}"):
        return
    imgui.text(f"band {k} gain (0-8)")
    imgui.set_next_item_width(110)
    if imgui.is_window_appearing():
        imgui.set_keyboard_focus_here()
    go, ui["typed"] = imgui.input_float(f"##typed{k}", float(ui.get("typed", 1.0)), 0.0, 0.0, "%.3f",
                                        imgui.InputTextFlags_.enter_returns_true)
    if go:
        app.run(argv + [f"{min(max(float(ui['typed']), 0.0), 8.0):.4f}"])
        imgui.close_current_popup()
    imgui.end_popup()


def _curve_and_spectrum(app, entry, view, label0, c0, key: str = "sig") -> None:
    """The DOF's curve before and after the layer, and their spectra, side by side in the
    height left (titles that say the axes, no axis labels; the legend is the coloured words of
    the line above, and with no layer yet the one curve is the input's)."""
    from imgui_bundle import imgui, implot
    base = view.input
    out = view.step.motion if view.step is not None else base
    clamped = dict(view.step.info.get("clamped", {})) if view.step is not None else {}
    fu = _fundamental_of(out, c0)
    if out is base:
        imgui.text_colored(imgui.ImVec4(*BEFORE), "no layer yet:")
    else:
        imgui.text_colored(imgui.ImVec4(*BEFORE), "before")
        imgui.same_line()
        imgui.text_colored(imgui.ImVec4(*EDITED), "edited")
    imgui.same_line()  # (one line in the column's tab: the fundamental's whole story in its tooltip)
    imgui.text(f"f0 {fu['freq_hz']:.3f} Hz" if fu is not None else "no clear f0")
    if imgui.is_item_hovered():
        imgui.set_tooltip(f"{label0}: fundamental {fu['freq_hz']:.3f} Hz, period {fu['period_frames']:.1f} frames, "
                          f"{fu['cycles']:.2f} cycles in the motion" if fu is not None else
                          f"{label0}: no clear fundamental frequency")
    f = app.frame_of(entry.name)
    n = out.n_frames
    xs = np.arange(n, dtype=np.float64)
    curve_x = None
    avail = imgui.get_content_region_avail()
    w = max(120.0, (avail.x - imgui.get_style().item_spacing.x) / 2)
    h = max(90.0, avail.y - 1)
    flags = implot.Flags_.no_mouse_text | implot.Flags_.no_legend
    no_label = implot.AxisFlags_.no_label
    before, edited = implot.Spec(line_color=imgui.ImVec4(*BEFORE)), implot.Spec(line_color=imgui.ImVec4(*EDITED), line_weight=1.5)
    short = key == "sig"  # (in the column's tab the DOF's name is in the line above the plots)
    # the axes fit the curves again when the motion, the DOF, the frames or the layer's
    # presence change (implot fits a plot only the first time it is drawn)
    fit = (entry.name, label0, n, out is base)
    refit = _FITTED.get(key) != fit
    _FITTED[key] = fit
    if refit:
        implot.set_next_axes_to_fit()
    if implot.begin_plot(f"{'curve' if short else label0 + ' over frames'}##{key}curve", imgui.ImVec2(w, h), flags):
        implot.setup_axes("frame", "value", no_label, no_label)
        spans = clamped.get(label0, [])
        if spans:
            plugins.shade_spans(spans, (1.0, 0.4, 0.1, 0.25), f"clamped##{key}")
        if base.n_frames == n:
            implot.plot_line("before", xs, np.ascontiguousarray(base.channels[:, c0]), before)
        if out is not base:
            implot.plot_line("edited", xs, np.ascontiguousarray(out.channels[:, c0]), edited)
        implot.plot_inf_lines(f"##{key}cursor", np.array([float(f)]))
        lim = implot.get_plot_limits()
        curve_x = (lim.x.min, lim.x.max)
        implot.end_plot()
    imgui.same_line()
    if refit:
        implot.set_next_axes_to_fit()
    if implot.begin_plot(f"{'spectrum (Hz)' if short else 'spectrum of ' + label0 + ' (Hz)'}##{key}spec",
                         imgui.ImVec2(w, h), flags):
        implot.setup_axes("Hz", "magnitude", no_label, no_label)
        fo, mo = _spectrum_of(base, c0)
        implot.plot_line("before", fo, mo, before)
        if out is not base:
            fe, me = _spectrum_of(out, c0)
            implot.plot_line("edited", fe, me, edited)
        implot.end_plot()
    r0, r1 = imgui.get_item_rect_min(), imgui.get_item_rect_max()
    app.shown[f"spectrum_{key}"] = {"plot": (r0.x, r0.y, r1.x, r1.y), "label": label0, "edited": out is not base,
                                    "motion": entry.name, "curve_x": curve_x,
                                    "window_right": imgui.get_window_pos().x + imgui.get_window_size().x,
                                    "window_bottom": imgui.get_window_pos().y + imgui.get_window_size().y}  # (tests)


@plugins.panel(SPECTRUM_TITLE, menu="Edit", dock="BottomSpace")
def draw_spectrum_panel(app) -> None:
    """The Signal panel's curve and spectrum, under the scene (at 1600x900 the column's tab
    leaves them 2-3 lines high): the selected motion, the DOF the Signal panel's sliders show."""
    from imgui_bundle import imgui
    entry = app.selected_entry()
    if entry is None:
        imgui.text("no motion is loaded")
        return
    cols, label0 = _scope_columns(imgui, entry, scope_of(_state(entry)))
    if cols is not None:
        _curve_and_spectrum(app, entry, ev.layer_view(entry, "signal"), label0, cols[0], key="dock")


def scope_line(skel, part: str, cols, label0: str) -> str:
    """What the sliders act on, in a line: a body part's DOFs all take a slider's change (and
    the root's position, where the part holds it: the path and the height change too)."""
    if not part:
        return f"{len(cols)} DOF(s) in scope; the sliders show {label0}"
    o, dofs = skel.channel_offset[0], skel.joints[0].dofs  # (the root's channels, from the layout)
    root_t = [c for c in cols if o <= c < o + len(dofs) and dofs[c - o].startswith("t")]
    return (f"{part}: the sliders set its {len(cols)} DOFs alike"
            + (", the root's position too (path, height)" if root_t else "") + f"; shown: {label0}")


def _scope_columns(imgui, entry, scope: str) -> tuple:
    """(the scope's channel columns, the first one's label), or (None, None) with the scope's
    error shown in red."""
    try:
        cols = sig.parse_scope(entry.source.skeleton, scope)
    except sig.ScopeError as exc:
        imgui.text_colored(imgui.ImVec4(1, .4, .4, 1), str(exc))
        return None, None
    return cols, sig.channel_label(entry.source.skeleton, cols[0])


@plugins.curve_decorator
def shade_clamped(app, entry, joint: str, dof: str) -> None:
    """In the DOF curve windows: shade where a signal edit was clamped to the joint limits."""
    if entry is None or not dof:
        return
    view = ev.layer_view(entry, "signal")
    spans = dict(view.step.info.get("clamped", {})).get(f"{joint}.{dof}") if view.step is not None else None
    if spans:
        plugins.shade_spans(spans, (1.0, 0.4, 0.1, 0.22), "clamped##sigdec")
