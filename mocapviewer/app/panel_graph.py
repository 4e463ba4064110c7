"""The motion-graph panel: the distance matrix as a heatmap (implot) with the transitions
marked, the graph's summary, nodes and edges, and buttons that run the graph commands.

Holds no document data: the graph is ``store.graph``; every action is a console
command (``build_graph``, ``graph_walk``, ``graph_follow_path``) run through ``app.run``, so
it is undoable and echoed in the console.  The heatmap is a decimated distance matrix
(at most ``MAX_SIDE`` cells a side) computed once per graph and cached (UI-only cache).
The data functions (``heatmap_data``, ``marks``, ``build_line``) are plain and tested
without a window.
"""
from __future__ import annotations


import numpy as np

from ..analysis import graph as mg
from . import plugins

TITLE = "Motion graph"
MAX_SIDE = 320

_ui: dict = {"threshold": mg.DEFAULT_THRESHOLD, "seconds": 30.0, "show_all": False,
             "build_error": None}  # the last Build's error, shown until a Build works
_cache: dict = {}  # id(graph) -> heatmap data (UI-only)


# ------------------------------------------------------------------ data (pure)
def graph_features(g: mg.MotionGraph) -> mg.Features:
    jw = mg.joint_weights(g.skeleton.joint_names)
    return mg.concat_features([mg.cloud_features(m.global_positions(metres=True), g.window, g.samples, jw, k)
                               for k, m in enumerate(g.motions)])


def heatmap_data(g: mg.MotionGraph, max_side: int = MAX_SIDE) -> dict:
    """{"values": (n, n) float32 distances of every ``step``-th window (row 0 = first window),
    "step", "rows" (feature-row index of each cell), "row_of_motion" (first feature row of each
    motion), "n_rows" (all windows)}; cached per graph."""
    key = (id(g), max_side)
    hit = _cache.get(key)
    if hit is not None and hit["graph"] is g:
        return hit
    f = graph_features(g)
    step = max(1, int(np.ceil(f.n / max_side)))
    rows = np.arange(0, f.n, step)
    sub = f.take(rows)
    D = mg.block_distance(sub, slice(None), sub, slice(None))
    first = np.array([int(np.flatnonzero(f.motion == m)[0]) if np.any(f.motion == m) else -1
                      for m in range(len(g.motions))])
    out = {"graph": g, "values": D, "step": step, "rows": rows, "row_of_motion": first, "n_rows": f.n}
    _cache.clear()
    _cache[key] = out
    return out


def marks(g: mg.MotionGraph, hm: dict, used=None) -> dict:
    """Heatmap coordinates (x = window of B, y = window of A, in feature rows) of every kept
    transition, and of the ones in ``used`` (transition indices) separately."""
    first = hm["row_of_motion"]
    y = first[g.src_motion] + g.src_frame
    x = first[g.dst_motion] + g.dst_frame
    out = {"x": x.astype(np.float64), "y": y.astype(np.float64)}
    if used:
        u = np.asarray(list(used), int)
        out["used_x"], out["used_y"] = out["x"][u], out["y"][u]
    return out


def build_argv(names, threshold: float) -> list:
    return ["build_graph", *names, f"{threshold:g}"]


def _walk_info(entry):
    """What the command that made a graph walk recorded (None for other motions)."""
    if entry is None or entry.recipe is None or entry.recipe.kind not in ("graph_walk", "graph_follow"):
        return None
    return entry.info


# ------------------------------------------------------------------ the panel
@plugins.panel(TITLE, menu="Analysis")
def draw(app):
    from imgui_bundle import imgui, implot
    imgui.set_window_size(imgui.ImVec2(760, 520), imgui.Cond_.first_use_ever.value)
    store = app.store
    rec = store.graph
    g = rec.graph if rec is not None else None
    visible = [e.name for e in store.motions.values() if e.display.get("visible", True)
               and _walk_info(e) is None]
    imgui.push_item_width(120)
    _, _ui["threshold"] = imgui.slider_float("threshold (m)", float(_ui["threshold"]), 0.01, 0.2, "%.3f")
    imgui.pop_item_width()
    build = f"Build over {len(visible)} visible motions"
    plugins.same_line_if_fits(button=build)
    if imgui.button(build) and visible:
        res = app.run(build_argv(visible, _ui["threshold"]))
        _ui["build_error"] = None if res["ok"] else res["error"]
        g = store.graph.graph if store.graph is not None else None
    if _ui["build_error"]:  # (also in the console; here, where the button was pressed)
        imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.75, 0.3, 1.0))
        imgui.text_wrapped(f"Build failed: {_ui['build_error']}  (untick \"show\" in the Motions list for the "
                           "motions that should not take part)")
        imgui.pop_style_color()
    if g is None:
        imgui.text_wrapped("No graph yet: load motions and press Build (or run build_graph MOTION... [THRESHOLD]).")
        return
    s = g.summary()
    imgui.text_wrapped(f"{len(s['motions'])} motions, {s['frames']} frames; {s['transitions']} transitions "
               f"({s['transitions_between_motions']} between motions), {s['nodes']} nodes; "
               f"component {s['component_frames']} frames" + ("; stance-matched" if s["stance_matched"] else ""))
    imgui.push_item_width(80)
    _, _ui["seconds"] = imgui.input_float("seconds", float(_ui["seconds"]), 1.0, 5.0, "%.0f")
    imgui.pop_item_width()
    imgui.same_line()
    if imgui.button("Random walk"):
        app.run(["graph_walk", f"{max(1.0, _ui['seconds']):g}"])
    sel = app.selected_entry()
    info = _walk_info(sel)
    if sel is not None and info is None:
        imgui.same_line()
        if imgui.button(f"Follow the path of {sel.name}"):
            app.run(["graph_follow_path", sel.name])
    used = info.get("transitions") if info is not None else None
    plugins.note("red: transitions (A window -> B window), yellow: the selected walk's; "
                        "lines: motion boundaries")
    hm = heatmap_data(g)
    mk = marks(g, hm, used)
    avail = imgui.get_content_region_avail()
    side = max(160.0, min(avail.x * 0.6, avail.y - 10))
    n = float(hm["n_rows"])
    if implot.begin_plot("distance matrix##graph", imgui.ImVec2(side, side), implot.Flags_.equal.value | implot.Flags_.no_legend.value):
        implot.setup_axes("B window", "A window")
        implot.push_colormap(implot.Colormap_.viridis.value)
        vals = np.ascontiguousarray(hm["values"][::-1], dtype=np.float64)  # first window at the bottom
        implot.plot_heatmap("##dist", vals, 0.0, float(np.percentile(vals, 95)), "",
                            implot.Point(0, 0), implot.Point(n, n))
        implot.pop_colormap()
        if len(mk["x"]):
            implot.plot_scatter("transitions", mk["x"], mk["y"],
                                implot.Spec(marker=implot.Marker_.circle.value, marker_size=2.0,
                                            marker_fill_color=imgui.ImVec4(1, 0.3, 0.2, 1)))
        if "used_x" in mk and len(mk["used_x"]):
            implot.plot_scatter(f"used by {sel.name}", mk["used_x"], mk["used_y"],
                                implot.Spec(marker=implot.Marker_.diamond.value, marker_size=5.0,
                                            marker_fill_color=imgui.ImVec4(1, 1, 0.2, 1)))
        bounds = hm["row_of_motion"][hm["row_of_motion"] > 0].astype(np.float64)
        if len(bounds):
            implot.plot_inf_lines("##mx", bounds)
            implot.plot_inf_lines("##my", bounds, implot.Spec(flags=implot.InfLinesFlags_.horizontal.value))
        implot.end_plot()
    imgui.same_line()
    imgui.begin_child("##graphedges", imgui.ImVec2(0, side))
    for m in s["motions"]:
        imgui.text_wrapped(f"{m['name']}: {m['frames']} frames, {m['in_component']} in the component")
    imgui.separator()
    _, _ui["show_all"] = imgui.checkbox("all edges", _ui["show_all"])
    edges = g.edges()
    show = edges if _ui["show_all"] else edges[:200]
    for k, ed in enumerate(show):
        label = f"{ed['from'][0]}:{ed['from'][1]} -> {ed['to'][0]}:{ed['to'][1]}  {ed['distance']:.3f} m##e{k}"
        if imgui.selectable(label, bool(used) and k in used)[0]:
            e = store.motions.get(ed["from"][0])
            if e is not None:
                store.transport["time"] = ed["from"][1] / e.motion.fps
                store.notify("time", e.name)
    if len(show) < len(edges):
        imgui.text(f"... {len(edges) - len(show)} more")
    imgui.end_child()
