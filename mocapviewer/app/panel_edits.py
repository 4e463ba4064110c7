"""The Edits panel: the selected motion's edit stack, applied from the top row down.

Each layer is a row: a checkbox switches it on or off (``edit_enable``), the x button removes
it (``edit_remove``), dragging its handle onto another row moves it there (``edit_move``);
a layer that failed on its input shows why in red.  A derived motion (blend, transition,
graph walk) names what it was made from, is marked stale when an input changed, and has a
"rebuild" button (``rebuild``).  Everything is a console command given as an argument list;
the panel holds no document data.
"""
from __future__ import annotations

from ..store import evaluate as ev
from ..store import recipes as rc
from . import plugins

TITLE = "Edits"
PAYLOAD = "MV_EDIT_LAYER"
RED = (1.0, 0.45, 0.35, 1.0)
DIM = (0.6, 0.6, 0.6, 1.0)


def origin_text(store, entry) -> tuple[str, list[str]]:
    """What the motion was made from, in words, and why it is stale (empty: up to date)."""
    r = entry.recipe
    if r is None:
        files = [p for p in (entry.asf_path, entry.amc_path) if p]
        return "loaded from " + (", ".join(files) if files else "a file"), []
    return rc.recipe_text(store, r), rc.stale_reasons(store, r)


def _origin(imgui, app, e) -> None:
    text, stale = origin_text(app.store, e)
    imgui.text_wrapped(text)
    if stale:
        imgui.text_colored(imgui.ImVec4(*RED), "stale: " + "; ".join(stale))
        imgui.same_line()
        if imgui.small_button("rebuild"):
            app.run(["rebuild", e.name])


def _row(imgui, app, e, i: int, edit, step) -> None:
    imgui.push_id(f"layer{edit.uid}")
    imgui.table_next_row()
    imgui.table_next_column()
    imgui.button(f"{i}##drag", imgui.ImVec2(24, 0))
    if imgui.is_item_hovered():
        imgui.set_tooltip("drag onto another layer to move it there")
    if imgui.begin_drag_drop_source():
        imgui.set_drag_drop_payload_py_id(PAYLOAD, i)
        imgui.text_wrapped(f"move: {edit.describe()}")
        imgui.end_drag_drop_source()
    if imgui.begin_drag_drop_target():
        payload = imgui.accept_drag_drop_payload_py_id(PAYLOAD)
        if payload is not None and payload.data_id != i:
            app.run(["edit_move", e.name, str(payload.data_id), str(i)])
        imgui.end_drag_drop_target()
    imgui.table_next_column()
    changed, on = imgui.checkbox("##on", edit.enabled)
    if changed:
        app.run(["edit_enable", e.name, str(i), "on" if on else "off"])
    imgui.table_next_column()
    col = DIM if not edit.enabled else (1, 1, 1, 1)
    # wrapped in its column (at 1600x900 a path layer's line ran past the panel's edge)
    imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(*col))
    imgui.text_wrapped(edit.describe())
    imgui.pop_style_color()
    if step is not None and step.error:
        imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(*RED))
        imgui.text_wrapped(f"failed: {step.error}")
        imgui.pop_style_color()
    imgui.table_next_column()
    if imgui.small_button("x"):
        app.run(["edit_remove", e.name, str(i)])
    if imgui.is_item_hovered():
        imgui.set_tooltip("remove this layer (undoable)")
    imgui.pop_id()


@plugins.panel(TITLE, menu="Edit", default_open=False)
def draw(app) -> None:
    from imgui_bundle import imgui
    e = app.selected_entry()
    if e is None:
        plugins.note("no motion selected")
        return
    imgui.text(e.name)
    _origin(imgui, app, e)
    imgui.separator()
    if not e.edits:
        plugins.note("no edit layers: the motion is its source")
        return
    plugins.note("applied from the top row down")
    steps = ev.evaluate(e).steps
    flags = imgui.TableFlags_.row_bg | imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.sizing_stretch_prop
    if imgui.begin_table("##layers", 4, flags):
        imgui.table_setup_column("#", imgui.TableColumnFlags_.width_fixed, 28)
        imgui.table_setup_column("on", imgui.TableColumnFlags_.width_fixed, 28)
        imgui.table_setup_column("layer", imgui.TableColumnFlags_.width_stretch)
        imgui.table_setup_column("", imgui.TableColumnFlags_.width_fixed, 22)
        for i, (edit, step) in enumerate(zip(e.edits, steps)):
            _row(imgui, app, e, i, edit, step)
        imgui.end_table()
