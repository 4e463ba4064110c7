"""The signal panel: FFT filter/gain, multiresolution band sliders, spectrum next to the DOF
curve, joint-limit clamping, period.

Holds no document data: everything it changes goes through console commands
(``fft_filter``, ``fft_gain``, ``band_gain``, ``reset_signal``, ``clamp_limits``, ``period``).
A slider drag is live and is ONE undo step: the first change of a drag runs the command, each
further change first undoes the drag's previous step (only if it is still the last step in the
history) and runs the command with the new value; the final command line is echoed in the
console on release.  Only UI choices (the scope being edited, slider positions not yet
committed) live here, per motion name.
"""
from __future__ import annotations

import shlex
import weakref

import numpy as np

from ..analysis.spectrum import spectrum
from ..console import cmd_signal
from ..console.cmd_signal import base_of
from ..core.bodyparts import BODY_PARTS
from ..editing import signal as sig
from . import plugins

TITLE = "Signal"
_ui: dict = {}  # motion name -> UI choices
_spec_cache: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _state(name: str) -> dict:
    return _ui.setdefault(name, {"joint": "lowerback", "dof": "ry", "part": "", "ratio": 0.1, "gain": 1.0,
                                 "drag": None, "period": ""})


def scope_of(ui: dict) -> str:
    if ui["part"]:
        return ui["part"]
    return f"{ui['joint']}.{ui['dof']}" if ui["dof"] else ui["joint"]


def _q(s: str) -> str:
    return shlex.quote(s)


def live_command(app, key: str, line: str, changed: bool, released: bool) -> None:
    """Run ``line`` while a widget ``key`` is dragged, keeping one undo step per drag."""
    ui = _ui.setdefault("__drag__", {})
    if changed:
        prev = ui.get(key)
        hist = app.store.history()
        if prev and hist and hist[-1] == prev:
            app.run("undo", echo=False)
        res = app.run(line, echo=False)
        ui[key] = line.strip() if res.get("ok") else None
        if not res.get("ok"):
            app.log(res.get("error", "error"), error=True)
    if released and ui.get(key):
        app.log("> " + ui[key])
        ui[key] = None


def _spectrum_of(motion, c: int):
    d = _spec_cache.get(motion)
    if d is None:
        d = {}
        _spec_cache[motion] = d
    if c not in d:
        x = motion.channels[:, c]
        if motion.n_frames >= 8:
            from ..analysis.spectrum import unwrap_degrees
            sp = spectrum(unwrap_degrees(x), motion.fps)
            keep = sp.freqs_hz <= 10.0  # where human motion is
            d[c] = (np.ascontiguousarray(sp.freqs_hz[keep]), np.ascontiguousarray(sp.magnitude[keep]))
        else:
            d[c] = (np.zeros(1), np.zeros(1))
    return d[c]


_fund_cache: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _fundamental_of(motion, c: int):
    d = _fund_cache.setdefault(motion, {})
    if c not in d:
        from ..analysis.spectrum import fundamental, unwrap_degrees
        x = motion.channels[:, c]
        d[c] = fundamental(unwrap_degrees(x), motion.fps) if motion.n_frames >= 8 and np.std(x) > 1e-9 else None
    return d[c]


def _scope_picker(imgui, entry, ui) -> None:
    sk = base_of(entry).skeleton
    joints = [j.name for j in sk.joints if j.dofs]
    if ui["joint"] not in joints:
        ui["joint"] = joints[0] if joints else ""
    imgui.set_next_item_width(120)
    if imgui.begin_combo("joint##sig", ui["joint"]):
        for jn in joints:
            if imgui.selectable(jn, jn == ui["joint"])[0]:
                ui["joint"], ui["part"] = jn, ""
                dofs = sk.joints[sk.index(jn)].dofs
                ui["dof"] = ui["dof"] if ui["dof"] in dofs else (dofs[0] if dofs else "")
        imgui.end_combo()
    imgui.same_line()
    dofs = list(sk.joints[sk.index(ui["joint"])].dofs) if ui["joint"] else []
    imgui.set_next_item_width(80)
    if imgui.begin_combo("dof##sig", ui["dof"] or "(all)"):
        if imgui.selectable("(all)", not ui["dof"])[0]:
            ui["dof"], ui["part"] = "", ""
        for d in dofs:
            if imgui.selectable(d, d == ui["dof"])[0]:
                ui["dof"], ui["part"] = d, ""
        imgui.end_combo()
    imgui.same_line()
    imgui.set_next_item_width(110)
    if imgui.begin_combo("part##sig", ui["part"] or "(joint)"):
        if imgui.selectable("(joint)", not ui["part"])[0]:
            ui["part"] = ""
        for p in BODY_PARTS:
            if imgui.selectable(p, p == ui["part"])[0]:
                ui["part"] = p
        imgui.end_combo()


@plugins.panel(TITLE, menu="Edit")
def draw_signal_panel(app) -> None:
    from imgui_bundle import imgui, implot
    entry = app.selected_entry()
    if entry is None:
        imgui.text("no motion is loaded")
        return
    ui = _state(entry.name)
    _scope_picker(imgui, entry, ui)
    base = base_of(entry)  # the original, or the motion as other features had edited it
    sk = base.skeleton
    scope = scope_of(ui)
    try:
        cols = sig.parse_scope(sk, scope)
    except sig.ScopeError as exc:
        imgui.text_colored(imgui.ImVec4(1, .4, .4, 1), str(exc))
        return
    label0 = sig.channel_label(sk, cols[0])
    m, s = _q(entry.name), _q(scope)
    st = cmd_signal.current_state(entry) or {}
    clamp_on = bool(app.store.settings.get("clamp_limits", True))
    imgui.same_line()
    ch, on = imgui.checkbox("clamp to limits", clamp_on)
    if ch:
        app.run(f"clamp_limits {'on' if on else 'off'}")
    imgui.text(f"scope {scope}: {len(cols)} DOF(s); sliders show {label0}")

    # ---- FFT
    imgui.separator()
    imgui.text("FFT")
    fft0 = (st.get("fft") or {}).get(label0, {})
    imgui.set_next_item_width(160)
    _, ui["ratio"] = imgui.slider_float("ratio##fft", float(ui["ratio"]), 0.0, 0.5, "%.3f")
    imgui.same_line()
    if imgui.button("filter##fft"):
        app.run(f"fft_filter {m} {s} {ui['ratio']:.4f}")
    imgui.same_line()
    if imgui.button("no filter##fft"):
        app.run(f"fft_filter {m} {s} 0")
    imgui.set_next_item_width(160)
    g0 = float(fft0.get("gain", 1.0))
    changed, g = imgui.slider_float("gain##fft", g0, 0.0, 3.0, "%.2f")
    released = imgui.is_item_deactivated_after_edit()
    live_command(app, "fft_gain", f"fft_gain {m} {s} {g:.4f}", changed and abs(g - g0) > 1e-9, released)
    imgui.same_line()
    imgui.text(f"current: ratio {fft0.get('ratio') or 0:g}, gain {g0:g}")

    # ---- bands
    imgui.separator()
    nb = sig.n_bands(base.n_frames)
    gains = list((st.get("bands") or {}).get(label0, [1.0] * nb))
    c0 = cols[0]
    energies = sig.band_energies(sig.original_bands(base)[:, :, c0])
    tot = float(energies.sum()) or 1.0
    imgui.text(f"bands (0 finest .. {nb - 1} = low-pass G{nb - 1})")
    for k in range(nb):
        if k:
            imgui.same_line()
        imgui.begin_group()
        changed, v = imgui.v_slider_float(f"##band{k}", imgui.ImVec2(26, 140), float(gains[k]), 0.0, 8.0, "%.1f")
        released = imgui.is_item_deactivated_after_edit()
        if imgui.is_item_hovered():
            imgui.set_tooltip(f"band {k}: gain {gains[k]:.3f}, energy {energies[k]:.3g} ({energies[k] / tot:.0%})")
        live_command(app, f"band{k}", f"band_gain {m} {s} {k} {v:.4f}", changed and abs(v - gains[k]) > 1e-9,
                     released)
        imgui.text(f"{k}")
        if imgui.small_button(f"R##band{k}"):
            app.run(f"band_gain {m} {s} {k} 1")
        imgui.end_group()
    if imgui.button("reset bands"):
        app.run(f"band_gain {m} {s} all 1")
    imgui.same_line()
    if imgui.button("reset all (scope)"):
        app.run(f"reset_signal {m} {s}")
    imgui.same_line()
    if imgui.button("reset motion"):
        app.run(f"reset_signal {m}")
    imgui.same_line()
    if imgui.button("period"):
        res = app.run(f"period {m}")
        if res.get("ok"):
            r = res["result"]
            p = r.get("period_frames")
            ui["period"] = ("no period" if p is None else
                            f"period {p:.1f} frames ({r['period_seconds']:.3f} s), confidence {r['confidence']:.2f}")
    if ui["period"]:
        imgui.same_line()
        imgui.text(ui["period"])

    # ---- clamping
    clamped = st.get("clamped") or {}
    if clamped:
        n = sum(len(v) for v in clamped.values())
        imgui.text_colored(imgui.ImVec4(1, .6, .3, 1), f"clamped to joint limits: {n} interval(s) on "
                           + ", ".join(sorted(clamped)))
    elif st:
        imgui.text("no clamping" if clamp_on else "clamping is off")

    # ---- DOF curve and its spectrum, side by side
    fu = _fundamental_of(entry.motion, c0)
    if fu is not None:
        imgui.text(f"fundamental of {label0}: {fu['freq_hz']:.3f} Hz = {fu['cycles']:.2f} cycles per motion "
                   f"(period {fu['period_frames']:.1f} frames)")
    f = app.frame_of(entry.name)
    n = entry.motion.n_frames
    xs = np.arange(n, dtype=np.float64)
    avail = imgui.get_content_region_avail()
    w = max(120.0, (avail.x - 8) / 2)
    h = max(120.0, avail.y)
    if implot.begin_plot(f"{label0}##sigcurve", imgui.ImVec2(w, h)):
        implot.setup_axes("frame", "value")
        spans = clamped.get(label0, [])
        if spans:
            plugins.shade_spans(spans, (1.0, 0.4, 0.1, 0.25), "clamped##sig")
        if base.n_frames == n:
            implot.plot_line("before", xs, np.ascontiguousarray(base.channels[:, c0]))
        implot.plot_line("edited", xs, np.ascontiguousarray(entry.motion.channels[:, c0]),
                         implot.Spec(line_weight=1.5))
        implot.plot_inf_lines("##sigcursor", np.array([float(f)]))
        implot.end_plot()
    imgui.same_line()
    if implot.begin_plot(f"spectrum {label0}##sigspec", imgui.ImVec2(w, h)):
        implot.setup_axes("Hz", "magnitude")
        fo, mo = _spectrum_of(base, c0)
        implot.plot_line("before", fo, mo)
        if entry.motion is not base:
            fe, me = _spectrum_of(entry.motion, c0)
            implot.plot_line("edited", fe, me, implot.Spec(line_weight=1.5))
        implot.end_plot()


@plugins.curve_decorator
def shade_clamped(app, entry, joint: str, dof: str) -> None:
    """In the DOF curve windows: shade where a signal edit was clamped to the joint limits."""
    st = cmd_signal.current_state(entry) if entry is not None else None
    if not st or not dof:
        return
    spans = (st.get("clamped") or {}).get(f"{joint}.{dof}")
    if spans:
        plugins.shade_spans(spans, (1.0, 0.4, 0.1, 0.22), "clamped##sigdec")
