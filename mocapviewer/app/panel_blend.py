"""The Blend panel: target motion, averaged motion, body part, a ratio slider with a live
preview, and "apply" (``blend_motion``).

Holds no document data (the stances come from the store: ``recipes.strikes_of``).  The preview is display only: a skeleton drawn as an overlay (in the
target's place, magenta, or cyan over a target near magenta) from a ``BlendPlan`` prepared once per (target motion, averaged
motion, part, stances) and re-evaluated at the slider's ratio with ``BlendPlan.preview``
(FK straight from the blended rotations: ~3 ms for 1000 frames, within about a millimetre of
the applied result, see benchmarks/bench_blend.py); the foot-skate clean-up runs only on
"apply".
Everything that changes the store goes through console commands: ``blend_motion``,
``average_motion``, ``detect_footplants``.
"""
from __future__ import annotations

import numpy as np

from ..core.bodyparts import BODY_PARTS
from ..editing import blend as blendm
from ..store.recipes import stale_reasons, strikes_of
from . import plugins

TITLE = "Blend"
PREVIEW_COLOR = (1.0, 0.2, 0.9, 1.0)  # magenta ...
PREVIEW_ALT = (0.2, 1.0, 1.0, 1.0)    # ... or cyan, over a target drawn in a colour near magenta


def preview_color(target_rgb) -> tuple[tuple, str]:
    """(the preview skeleton's colour, its name): magenta, unless the target it is drawn over
    is near it (a purple or pink character hid the magenta lines)."""
    d = float(np.linalg.norm(np.asarray(target_rgb[:3], float) - PREVIEW_COLOR[:3]))
    return (PREVIEW_COLOR, "magenta") if d > 0.6 else (PREVIEW_ALT, "cyan")  # (the palette's purple: 0.49)
_ui: dict = {"target": None, "averaged": None, "part": "ALL", "ratio": 0.5, "preview": True, "as": "",
             "status": ""}


def keep_state(app) -> dict:
    """The panel's choices (a project keeps them)."""
    return {k: _ui[k] for k in ("target", "averaged", "part", "ratio", "preview")}


def restore_state(app, d: dict) -> None:
    """``keep_state``'s dict, from a project: what checks out."""
    st = app.store
    if d.get("target") in st.motions:
        _ui["target"] = d["target"]
    if d.get("averaged") in [a.name for a in st.averaged.values()]:
        _ui["averaged"] = d["averaged"]
    if d.get("part") in BODY_PARTS:
        _ui["part"] = d["part"]
    r = d.get("ratio")
    if isinstance(r, (int, float)) and not isinstance(r, bool) and 0.0 <= r <= 1.0:
        _ui["ratio"] = float(r)
    if isinstance(d.get("preview"), bool):
        _ui["preview"] = d["preview"]


def _settings() -> tuple:
    return _ui["target"], _ui["averaged"], _ui["part"], round(float(_ui["ratio"]), 4)


def _applied(store) -> bool:
    """Whether a motion of the store is the blend these settings make, up to date (its
    recipe says so, whoever made it: this panel, the console, a project): it is in the scene,
    so the preview would draw it twice (it comes back when a setting changes, or the result
    is undone, closed or out of date)."""
    target, averaged, part, ratio = _settings()
    try:
        a = store.get_averaged(averaged) if averaged is not None else None
    except Exception:  # noqa: BLE001 - an averaged motion just undone: nothing applied
        return False
    want = (("motion", target), ("averaged", a.id)) if a is not None else None
    return want is not None and any(
        r is not None and r.kind == "blend" and tuple(r.inputs) == want and r.param("part") == part
        and round(float(r.param("ratio")), 4) == ratio and not stale_reasons(store, r)
        for r in (e.recipe for e in store.motions.values()))
_cache: dict = {"key": None, "plan": None, "ratio": None, "fk": None, "error": None}


def _strikes(entry):
    """The stances the blend would use (the store's own answer), or None without any."""
    strikes, _ = strikes_of(entry)
    if not strikes["left"] and not strikes["right"]:
        return None
    return strikes


def preview_plan(app):
    """The BlendPlan for the current choices (cached), or None with ``_cache['error']`` set."""
    st = app.store
    e = st.motions.get(_ui["target"]) if _ui["target"] else None
    if e is None:
        _cache.update(key=None, plan=None, error="choose a target motion")
        return None
    try:
        a = st.get_averaged(_ui["averaged"]) if _ui["averaged"] is not None else None
    except Exception:
        a = None
    if a is None:
        _cache.update(key=None, plan=None, error="choose an averaged motion")
        return None
    strikes = _strikes(e)
    if strikes is None:
        _cache.update(key=None, plan=None, error=f"no stances known for {e.name}")
        return None
    key = (e.motion, a.data, _ui["part"], tuple(strikes["left"]), tuple(strikes["right"]))
    if _cache["key"] != key:
        try:
            plan = blendm.BlendPlan(e.motion, a.data, _ui["part"], strikes)
            _cache.update(key=key, plan=plan, ratio=None, fk=None, error=None)
        except Exception as exc:  # noqa: BLE001 - shown in the panel
            _cache.update(key=key, plan=None, ratio=None, fk=None, error=str(exc))
    return _cache["plan"]


def preview_fk(app):
    """(positions, starts) of the preview at the slider's ratio, file units (recomputed only
    when the ratio or the plan changes)."""
    plan = preview_plan(app)
    if plan is None:
        return None
    r = float(_ui["ratio"])
    if _cache["ratio"] != r or _cache["fk"] is None:
        _cache["fk"] = plan.preview(r)
        _cache["ratio"] = r
    return _cache["fk"]


@plugins.overlay
def blend_preview_overlay(app):
    if not (_ui["preview"] and app.panel_showing(TITLE)) or _applied(app.store):  # (its tab behind another: no preview)
        return []
    fk = preview_fk(app)
    if fk is None:
        return []
    e = app.store.motions.get(_ui["target"])
    if e is None:
        return []
    pos, starts = fk
    f = min(app.frame_of(e.name), len(pos) - 1)
    sk = e.motion.skeleton
    scale, off = app.world_scale(e), app.world_offset(e)
    kids = np.arange(1, sk.n_joints)
    seg = np.empty((2 * len(kids), 3), dtype=np.float32)
    seg[0::2] = starts[f, kids] * scale + off
    seg[1::2] = pos[f, kids] * scale + off
    color, _ = preview_color(e.display.get("color", (1, 1, 1)))
    return [{"kind": "segments", "points": seg, "color": color, "width": 4.0, "depth": False}]


def _combo(imgui, label, current, items):
    out = current
    if imgui.begin_combo(label, "" if current is None else str(current)):
        for it in items:
            if imgui.selectable(str(it), it == current)[0]:
                out = it
        imgui.end_combo()
    return out


def _default_target(st, names: list) -> str:
    """The selected motion, or where it is itself a blend, the motion it was blended into (the
    panel would offer to blend the blend again)."""
    e = st.motions.get(st.selected) if st.selected else None
    if e is None:
        return names[0]
    r = e.recipe
    if r is not None and r.kind == "blend" and r.inputs and r.inputs[0][1] in st.motions:
        return r.inputs[0][1]
    return e.name


@plugins.panel(TITLE, menu="Edit", state=(keep_state, restore_state))
def draw_blend_panel(app) -> None:
    from imgui_bundle import imgui
    st = app.store
    names = list(st.motions)
    if not names:
        imgui.text("no motion is loaded")
        return
    if _ui["target"] not in st.motions:
        _ui["target"] = _default_target(st, names)
    avg_names = [a.name for a in st.averaged.values()]
    if _ui["averaged"] not in avg_names:
        _ui["averaged"] = avg_names[0] if avg_names else None
    imgui.set_next_item_width(200)
    _ui["target"] = _combo(imgui, "target##blend", _ui["target"], names)
    imgui.set_next_item_width(200)
    if avg_names:
        _ui["averaged"] = _combo(imgui, "averaged##blend", _ui["averaged"], avg_names)
    else:
        imgui.text("no averaged motion yet:")
    sel = st.selected
    if sel and imgui.button("average the selected motion##blend"):
        app.run(["average_motion", sel])
    imgui.set_next_item_width(200)
    _ui["part"] = _combo(imgui, "body part##blend", _ui["part"], list(BODY_PARTS))
    imgui.set_next_item_width(260)
    _, r = imgui.slider_float("ratio##blend", float(_ui["ratio"]), 0.0, 1.0, "%.3f")
    _ui["ratio"] = float(min(1.0, max(0.0, r)))
    _, _ui["preview"] = imgui.checkbox("live preview##blend", bool(_ui["preview"]))
    if _ui["preview"]:
        preview_fk(app)
        if _cache["error"]:
            imgui.text_colored(imgui.ImVec4(1, .5, .3, 1), _cache["error"])
            e = st.motions.get(_ui["target"])
            if e is not None and "stances" in _cache["error"] and imgui.button("detect foot plants##blend"):
                app.run(["detect_footplants", e.name])
        else:
            e = st.motions.get(_ui["target"])
            name = preview_color(e.display.get("color", (1, 1, 1)))[1] if e is not None else "magenta"
            imgui.text_wrapped("preview hidden: applied (change a setting to preview again)" if _applied(app.store)
                               else f"preview: {name} skeleton (clean-up runs on apply)")
    imgui.set_next_item_width(200)
    _, _ui["as"] = imgui.input_text("name (optional)##blend", _ui["as"])
    if imgui.button("apply##blend") and _ui["averaged"] is not None:
        argv = ["blend_motion", _ui["target"], _ui["averaged"], _ui["part"], f"{_ui['ratio']:.4f}"]
        if _ui["as"].strip():
            argv += ["as", _ui["as"].strip()]
        res = app.run(argv)
        _ui["status"] = res["result"]["name"] if res.get("ok") else res.get("error", "").split("\n")[0]
        if res.get("ok"):
            _ui["as"] = ""  # (a name is one motion's: the next apply would be refused it)
    if _ui["status"]:
        imgui.same_line()
        imgui.text_wrapped(_ui["status"])  # (an error's explanation: wrapped, not cut at the column's edge)
